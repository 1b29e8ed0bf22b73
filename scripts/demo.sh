#!/usr/bin/env bash
# The end-to-end demo: set up, then build the dataset from the real mocap and print its summary.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$repo/scripts/setup.sh"
cd "$repo"
mocap="${COSMO_MOCAP:-$repo/../shared/mocap}"
out="${COSMO_OUT:-$repo/out}"
mkdir -p "$out" data
echo "[demo] 1/2 building the dataset from $mocap/bandai_namco_2"
.venv/bin/python -m cosmo.data build "$mocap/bandai_namco_2" --out data/bandai2.npz
echo "[demo] 2/2 generating a 480-frame COSMO sequence between two held-out states"
.venv/bin/python -m cosmo.generate --data data/bandai2.npz --models models \
    --start dataset-2_walk_normal_004:30 --end dataset-2_walk_active_004:60 --refs 3 --seed 0 \
    --out "$out/generated.npz"
