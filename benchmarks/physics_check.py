"""What rejection sampling by a physics tracker buys (python -m imitation.generate).

For every (start, end) pair and seed, COSMO composes the clip as shipped (no check) and with
imitation.generate --tracker TRACKER --candidates K, and the same again with every reference in its own style
(--style own: the references as recorded, no re-styling): each reference drawn again until the tracker, rolled out
from frame 0, tracks the clip to the end of that reference. Both clips are then judged from frame 0
over the whole clip by the selecting tracker and, when --judge is given, by another policy that
took no part in the selection (the independent figure: a clip chosen by one policy may suit that
policy alone). The pairs are the demo's and experiments/phase_retrieval.py's held-out walk pairs.

    python benchmarks/physics_check.py [--pairs 6] [--seeds 2] [--candidates 16] [--backtracks 3] [--perturbed-rollouts 0] [--judge RUN]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from benchmarks.cleanup_ablation import draw_pairs
from benchmarks.lib.common import RESULTS, header, provenance, publish, table_head
from cosmo.cli import deprecated_alias
from cosmo.data.dataset import load_dataset
from cosmo.generate import GenerateConfig, generate
from imitation.generate import CheckConfig, generate_checked

DEMO_PAIR = ("dataset-2_walk_normal_004:30", "dataset-2_walk_active_004:60")
#: (row label, GenerateConfig settings): COSMO as shipped, and without its re-styling.
VARIANTS = (("COSMO", {}), ("COSMO, own styles", {"style": "own"}))


def judged(judges: dict, clip) -> dict:
    """{judge name: frames tracked from frame 0 over the whole clip}."""
    return {name: judge.verdict(clip).frames_tracked for name, judge in judges.items()}


def run(pairs: list[tuple[str, str]], seeds: int, candidates: int, backtracks: int, tracker: Path, judge: Path | None, data: Path,
        models: Path, perturbed: int = 0, noise_radps: float = 0.02) -> dict:
    from imitation.judge import TrackerJudge

    judges = {"selecting": TrackerJudge(tracker)}
    if judge is not None:
        judges["independent"] = TrackerJudge(judge)
    clips = []
    for (label, settings), (start, end), seed in ((v, p, s) for v in VARIANTS for p in pairs for s in range(seeds)):
        base = GenerateConfig(start=start, end=end, data=data, models=models, seed=seed, **settings)
        t0 = time.perf_counter()
        plain = generate(base)
        t1 = time.perf_counter()
        checked = generate_checked(base, CheckConfig(tracker=tracker, candidates=candidates, backtracks=backtracks,
                                                     perturbed_rollouts=perturbed, start_velocity_noise_radps=noise_radps))
        t2 = time.perf_counter()
        record = checked.meta["physics_check"]
        clips.append({
            "variant": label, "start": start, "end": end, "seed": seed, "frames": plain.n_frames - 1,
            "plain": judged(judges, plain), "checked": judged(judges, checked),
            "check_passed": record["passed"], "draws": [r["draws"] for r in record["references"]],
            "given_up": [bool(r.get("backtrack", False)) for r in record["references"]],
            "seconds": {"plain": t1 - t0, "checked": t2 - t1},
        })
        print(label, start, end, seed, clips[-1]["plain"], clips[-1]["checked"], clips[-1]["draws"], flush=True)
    summary = {}
    for label, _ in VARIANTS:
        mine = [c for c in clips if c["variant"] == label]
        summary[label] = {}
        for row in ("plain", "checked"):
            summary[label][row] = {
                name: {
                    "mean_frames_tracked": float(np.mean([c[row][name] for c in mine])),
                    "whole_clip": float(np.mean([c[row][name] >= c["frames"] for c in mine])),
                    "past_first_reference": float(np.mean([c[row][name] >= 150 for c in mine])),
                }
                for name in judges
            }
            summary[label][row]["seconds_per_clip"] = float(np.mean([c["seconds"][row] for c in mine]))
    return {"tracker": str(tracker), "judge": None if judge is None else str(judge), "candidates": candidates, "backtracks": backtracks,
            "check_perturbed": perturbed, "check_noise_radps": noise_radps, "pairs": pairs, "seeds": seeds, "clips": clips, "summary": summary}


def draws(clip: dict) -> str:
    """The draws of each reference visit, '*' marking one given up (a backtrack)."""
    given_up = clip.get("given_up", [False] * len(clip["draws"]))
    return "[" + ", ".join(f"{d}*" if g else str(d) for d, g in zip(clip["draws"], given_up)) + "]"


def markdown(r: dict) -> str:
    judges = ["selecting"] + (["independent"] if r["judge"] else [])
    names = {"selecting": f"selecting tracker ({r['tracker']})", "independent": f"independent judge ({r['judge']})"}
    lines = ["# Rejection sampling by a physics tracker (`--physics-check`)", "", provenance(r) + ".", "",
             f"{len(r['clips']) // len(VARIANTS)} compositions per variant ({len(r['pairs'])} pairs x {r['seeds']} seeds: the demo's pair first, then held-out walk pairs), "
             f"480 frames each; --candidates {r['candidates']} --backtracks {r['backtracks']} --perturbed-rollouts {r['check_perturbed']}"
             f" (--start-velocity-noise-radps {r['check_noise_radps']}). Each clip judged from frame 0 over the whole clip "
             "(deterministic policy, early termination as in training).", ""]
    lines += table_head("generator", "judge", "mean frames tracked (of 479)", "past the first reference (150)", "whole clip", "generation (s)")
    for variant, _ in VARIANTS:
        for row, how in (("plain", "no check"), ("checked", f"--physics-check, {r['candidates']} draws")):
            s = r["summary"][variant][row]
            for j in judges:
                lines.append(f"| {variant}, {how} | {names[j]} | {s[j]['mean_frames_tracked']:.0f} | {s[j]['past_first_reference']:.0%} | "
                             f"{s[j]['whole_clip']:.0%} | {s['seconds_per_clip']:.1f} |")
    lines += ["", "Per clip (frames tracked by the selecting tracker, plain -> checked; draws of each reference in the order "
              "they were made, * where none passed and the reference before was given up and drawn again):", ""]
    lines += table_head("generator", "start", "end", "seed", "no check", "checked", "draws", "check passed")
    for c in r["clips"]:
        lines.append(f"| {c['variant']} | {c['start']} | {c['end']} | {c['seed']} | {c['plain']['selecting']} | {c['checked']['selecting']} | "
                     f"{draws(c)} | {'yes' if c['check_passed'] else 'no'} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", type=Path, default=Path("data/bandai2.npz"))
    p.add_argument("--models", type=Path, default=Path("models"))
    p.add_argument("--tracker", type=Path, default=Path("models/tracker"), help="the policy that selects (imitation.generate --tracker)")
    p.add_argument("--judge", type=Path, default=None, help="another tracking policy's run folder that judges both clips")
    p.add_argument("--pairs", type=int, default=6, help="held-out walk pairs besides the demo's")
    p.add_argument("--seeds", type=int, default=2)
    p.add_argument("--pair-seed", type=int, default=1)
    p.add_argument("--candidates", type=int, default=16)
    p.add_argument("--backtracks", type=int, default=CheckConfig.backtracks, help="imitation.generate --backtracks")
    p.add_argument("--perturbed-rollouts", dest="check_perturbed", type=int, default=CheckConfig.perturbed_rollouts, help="imitation.generate --perturbed-rollouts")
    p.add_argument("--start-velocity-noise-radps", dest="check_noise_radps", type=float, default=CheckConfig.start_velocity_noise_radps, help="imitation.generate --start-velocity-noise-radps")
    deprecated_alias(p, "--check-perturbed", "--perturbed-rollouts")
    deprecated_alias(p, "--check-noise-radps", "--start-velocity-noise-radps")
    p.add_argument("--out", type=Path, default=RESULTS)
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    pairs = [DEMO_PAIR, *draw_pairs(load_dataset(args.data), args.pairs, seed=args.pair_seed)]
    record = {**header(), **run(pairs, args.seeds, args.candidates, args.backtracks, args.tracker, args.judge, args.data, args.models,
                                 args.check_perturbed, args.check_noise_radps)}
    record["seconds"] = time.perf_counter() - t0
    publish("physics_check", record, markdown(record), args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
