#!/usr/bin/env bash
# Set up COSMO-Phys on a fresh machine: a virtual environment in .venv with the project
# and its dependencies (torch from its CPU wheel index where reachable, else the default index), plus the Debian libraries that
# headless MuJoCo rendering needs (and xvfb, so the viewer can be tested without a display). Idempotent: a second run only checks.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"

need_apt=()
for lib in libEGL.so.1 libOSMesa.so.8 libGL.so.1; do
  ldconfig -p 2>/dev/null | grep -q "$lib" || need_apt+=("$lib")
done
command -v xvfb-run >/dev/null 2>&1 || need_apt+=("xvfb-run")
if [ ${#need_apt[@]} -gt 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "[setup] installing rendering libraries (missing: ${need_apt[*]})"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq >/dev/null
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq libegl1 libosmesa6 libgl1 xvfb xauth >/dev/null
fi

if [ ! -x .venv/bin/python ]; then
  echo "[setup] creating .venv"
  python3.11 -m venv .venv 2>/dev/null || python3 -m venv .venv
fi
stamp=.venv/.cosmo-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  echo "[setup] installing the project and its dependencies into .venv (first time: a few minutes)"
  .venv/bin/python -m pip install -q --upgrade pip
  # torch's own CPU wheel index first (a CPU build wherever it is reachable); where it cannot be
  # reached, the default index, whose build is whatever it serves (CPU-only on PyPI for some
  # platforms, CUDA-enabled for others). The version is pyproject.toml's pin.
  torch_pin="$(grep -o '"torch==[^"]*"' pyproject.toml | tr -d '"')"
  if ! .venv/bin/python -c "import torch" 2>/dev/null; then
    if .venv/bin/python -m pip install -q --timeout 20 --retries 1 "$torch_pin" --index-url https://download.pytorch.org/whl/cpu 2>/dev/null; then
      echo "[setup] $torch_pin with torch's CPU wheel index as the index"
    else
      echo "[setup] torch's CPU wheel index cannot be reached: $torch_pin from the default index"
      .venv/bin/python -m pip install -q "$torch_pin"
    fi
  fi
  .venv/bin/python -m pip install -q -e ".[dev]"
  touch "$stamp"
fi
.venv/bin/python -c "import cosmo, sim, imitation, torch, mujoco, mink; build = 'CPU build' if torch.version.cuda is None else f'CUDA {torch.version.cuda} build'; print(f'[setup] ok: torch {torch.__version__} ({build}), mujoco {mujoco.__version__}')"
