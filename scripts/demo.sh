#!/usr/bin/env bash
# The end-to-end demo: set up; build the dataset from real mocap (when ../shared/mocap or
# COSMO_MOCAP has it; otherwise the reference bank shipped in models/bank is used); generate a COSMO sequence with
# the shipped weights; retarget it onto the humanoid; print its plausibility metrics; track it
# with the shipped performer (models/performer, the tracker stage that performs generated motion
# furthest; zero-shot); fine-tune it on the clip when that does not
# perform the whole clip (COSMO_DEMO_FINETUNE: "auto", the default, 500k samples then, 10-20 min
# here; a number of samples to fine-tune anyway; 0 never); and write a video of the simulated humanoid
# beside the reference (the fine-tune's best evaluation, or the performer's); then compose a shorter request
# (2 references, 330 frames) in a closed loop with the simulated humanoid (imitation.perform) and film what it
# performed. The generation draws each reference again until the performer performs the clip up
# to that reference's end, giving up an accepted one when no draw of the next passes (imitation.generate,
# --backtracks 3 by default; the zero-shot figure is therefore not independent of it).
# Outputs go to out/ (COSMO_OUT overrides); the fine-tuned policy to runs/demo.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
finetune="${COSMO_DEMO_FINETUNE:-auto}"
case "$finetune" in
  auto) ;;
  '' | *[!0-9]*) echo "COSMO_DEMO_FINETUNE must be auto, 0 or a number of samples, got '$finetune'" >&2; exit 2 ;;
esac
bash "$repo/scripts/setup.sh"
cd "$repo"
mocap="${COSMO_MOCAP:-$repo/../shared/mocap}"
out="${COSMO_OUT:-$repo/out}"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
py=.venv/bin/python
mkdir -p "$out" data
t0=$(date +%s)
if [ -d "$mocap/bandai_namco_2" ]; then
  echo "[demo] 1/7 building the dataset from $mocap/bandai_namco_2 (its D_R is the reference bank)"
  $py -m cosmo.data build "$mocap/bandai_namco_2" --out data/bandai2.npz
  data=(--data data/bandai2.npz)
else
  echo "[demo] 1/7 no mocap at $mocap: generating from the reference bank shipped in models/bank"
  data=()
fi
echo "[demo] 2/7 generating a 480-frame COSMO sequence between two held-out states, each reference drawn"
echo "       again (up to 64 times, an accepted one again when no next draw passes) until the shipped performer"
echo "       performs the clip to its end (imitation.generate; 1-5 min)"
$py -m imitation.generate "${data[@]}" --models models \
    --start dataset-2_walk_normal_004:30 --end dataset-2_walk_active_004:60 --refs 3 --seed 0 \
    --tracker models/performer --candidates 64 --out "$out/generated.npz"
echo "[demo] 3/7 retargeting it onto the humanoid (IK with mink)"
$py -m sim.retarget "$out/generated.npz" --out "$out/generated_qpos.npz"
echo "[demo] 4/7 plausibility metrics"
$py -m sim.metrics "$out/generated_qpos.npz" --json "$out/generated_metrics.json"
echo "[demo] 5/7 tracking it with the shipped performer (models/performer), zero-shot"
$py -m imitation.evaluate models/performer --clip "$out/generated_qpos.npz" --episodes 1 --json "$out/tracker_eval.json"
if [ "$finetune" = auto ]; then
  if $py -c 'import json, sys; sys.exit(json.load(open(sys.argv[1]))["summary"]["success_rate"] < 1.0)' "$out/tracker_eval.json"; then
    echo "[demo]     the shipped performer performs the whole clip zero-shot: no fine-tune (COSMO_DEMO_FINETUNE=500000 runs one)"
    finetune=0
  else
    finetune=500000
  fi
fi
if [ "$finetune" -gt 0 ]; then
  echo "[demo] 6/7 fine-tuning the performer on the clip ($finetune samples), then the video (policy left, reference right)"
  rm -rf runs/demo
  $py -m imitation.train --clip "$out/generated_qpos.npz" --init models/performer --timesteps "$finetune" --out runs/demo \
      --seed 0 --no-progress-bar
  # the best of the fine-tune's frame-0 evaluations (at 0 samples, the performer, then every 20k), as its best/ keeps it
  $py -m imitation.evaluate runs/demo --model best --episodes 1 --video "$out/demo.mp4" --json "$out/demo_eval.json"
else
  echo "[demo] 6/7 the video of the performer on the clip (policy left, reference right)"
  $py -m imitation.evaluate models/performer --clip "$out/generated_qpos.npz" --episodes 1 --video "$out/demo.mp4" \
      --json "$out/demo_eval.json"
fi
echo "[demo] 7/7 composing a shorter request (2 references, 330 frames) in a closed loop with the humanoid: each"
echo "       transition planned from the state it reached, a piece that falls or strays drawn again (imitation.perform;"
echo "       the 480-frame requests are not performed whole yet, docs/results.md); then the video of what it performed"
rm -f "$out/performed.npz" "$out/performed.plan.npz" "$out/performed.mp4"
# exit status 1: the loop gave up before the end and wrote the frames it performed; the demo goes on and films them
$py -m imitation.perform "${data[@]}" --models models \
    --start dataset-2_walk_normal_004:30 --end dataset-2_walk_active_004:60 --refs 2 --content walk --jitter-m 0 \
    --seed 0 --candidates 4 --backtracks 1 --out "$out/performed.npz" || [ $? -eq 1 ]
$py -m sim.play "$out/performed.npz" --ref none --video "$out/performed.mp4"
echo "[demo] done in $(( $(date +%s) - t0 )) s: $out/generated.npz, $out/generated_qpos.npz, $out/demo.mp4, $out/performed.npz, $out/performed.mp4"
