#!/usr/bin/env bash
# Set up (if needed), lint (ruff, configured in pyproject.toml) and run the test suite. Real mocap
# is read from ../shared/mocap (or $COSMO_MOCAP). Extra arguments go to pytest.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$repo/scripts/setup.sh"
cd "$repo"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
.venv/bin/python -m ruff check .
# --durations: the 15 slowest tests in the log; --timeout: no test hangs CI (pytest-timeout, seconds)
exec .venv/bin/python -m pytest -q --durations=15 --timeout=900 "$@"
