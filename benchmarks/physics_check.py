"""What rejection sampling by a physics tracker buys (python -m imitation.generate).

For every (start, end) pair and seed, COSMO composes the clip as shipped (no check) and with
imitation.generate --tracker TRACKER --candidates K, and the same again with every reference in its own style
(--style own: the references as recorded, no re-styling): each reference drawn again until the tracker, rolled out
from frame 0, tracks the clip to the end of that reference. Both clips are then judged from frame 0
over the whole clip by the independent judge (--judge, default models/judge: a policy that took no part
in the selection), whose figure is the headline, and by the selecting tracker itself (a clip chosen by
one policy may suit that policy alone, so its own figure is reported second, as self-assessed). The
pairs are the first --pairs of the committed evaluation pairs (benchmarks/pairs.json), none used while tuning.

    python benchmarks/physics_check.py [--pairs 5] [--seeds 2] [--candidates 16] [--backtracks 3] [--perturbed-rollouts 0] [--judge RUN]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from benchmarks.lib.common import RESULTS, header, provenance, publish, table_head
from benchmarks.lib.pairs import PROTOCOL, PairsError, first_pairs
from cosmo.cli import deprecated_alias
from cosmo.generate import GenerateConfig, generate
from imitation.generate import CheckConfig, generate_checked

#: (row label, GenerateConfig settings): COSMO as shipped, and without its re-styling.
VARIANTS = (("COSMO", {}), ("COSMO, own styles", {"style": "own"}))


def judged(judges: dict, clip) -> dict:
    """{judge name: frames tracked from frame 0 over the whole clip}."""
    return {name: judge.verdict(clip).frames_tracked for name, judge in judges.items()}


def run(pairs: list[tuple[str, str]], seeds: int, candidates: int, backtracks: int, tracker: Path, judge: Path, data: Path,
        models: Path, perturbed: int = 0, noise_radps: float = 0.02) -> dict:
    from imitation.judge import TrackerJudge

    judges = {"independent": TrackerJudge(judge), "selecting": TrackerJudge(tracker)}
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
    return {"tracker": str(tracker), "judge": str(judge), "protocol": PROTOCOL, "candidates": candidates, "backtracks": backtracks,
            "check_perturbed": perturbed, "check_noise_radps": noise_radps, "pairs": pairs, "seeds": seeds, "clips": clips, "summary": summary}


def draws(clip: dict) -> str:
    """The draws of each reference visit, '*' marking one given up (a backtrack)."""
    given_up = clip.get("given_up", [False] * len(clip["draws"]))
    return "[" + ", ".join(f"{d}*" if g else str(d) for d, g in zip(clip["draws"], given_up)) + "]"


def markdown(r: dict) -> str:
    names = {"independent": f"independent judge ({r['judge']})", "selecting": f"selecting tracker ({r['tracker']}), self-assessed"}
    lines = ["# Rejection sampling by a physics tracker (`--physics-check`)", "", provenance(r) + ".", "",
             f"Benchmark protocol {r['protocol']}: {len(r['clips']) // len(VARIANTS)} compositions per variant ({len(r['pairs'])} of the "
             f"committed evaluation pairs x {r['seeds']} seeds), "
             f"480 frames each; --candidates {r['candidates']} --backtracks {r['backtracks']} --perturbed-rollouts {r['check_perturbed']}"
             f" (--start-velocity-noise-radps {r['check_noise_radps']}). Each clip judged from frame 0 over the whole clip "
             "(deterministic policy, early termination as in training).", "",
             f"## Headline: the independent judge ({r['judge']}), which took no part in the selection", ""]
    lines += table_head("generator", "mean frames tracked (of 479)", "past the first reference (150)", "whole clip", "generation (s)")
    for variant, _ in VARIANTS:
        for row, how in (("plain", "no check"), ("checked", f"--physics-check, {r['candidates']} draws")):
            s = r["summary"][variant][row]
            j = s["independent"]
            lines.append(f"| {variant}, {how} | {j['mean_frames_tracked']:.0f} | {j['past_first_reference']:.0%} | {j['whole_clip']:.0%} | "
                         f"{s['seconds_per_clip']:.1f} |")
    lines += ["", "## Both judges (the selecting tracker chose the draws: its figure is not a verdict)", ""]
    lines += table_head("generator", "judge", "mean frames tracked (of 479)", "past the first reference (150)", "whole clip")
    for variant, _ in VARIANTS:
        for row, how in (("plain", "no check"), ("checked", f"--physics-check, {r['candidates']} draws")):
            s = r["summary"][variant][row]
            for j in ("independent", "selecting"):
                lines.append(f"| {variant}, {how} | {names[j]} | {s[j]['mean_frames_tracked']:.0f} | {s[j]['past_first_reference']:.0%} | "
                             f"{s[j]['whole_clip']:.0%} |")
    lines += ["", "Per clip (frames tracked, independent judge / selecting tracker, plain -> checked; draws of each reference in the "
              "order they were made, * where none passed and the reference before was given up and drawn again):", ""]
    lines += table_head("generator", "start", "end", "seed", "no check", "checked", "draws", "check passed")
    for c in r["clips"]:
        lines.append(f"| {c['variant']} | {c['start']} | {c['end']} | {c['seed']} | {c['plain']['independent']} / {c['plain']['selecting']} | "
                     f"{c['checked']['independent']} / {c['checked']['selecting']} | {draws(c)} | {'yes' if c['check_passed'] else 'no'} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", type=Path, default=Path("data/bandai2.npz"))
    p.add_argument("--models", type=Path, default=Path("models"))
    p.add_argument("--tracker", type=Path, default=Path("models/tracker"), help="the policy that selects (imitation.generate --tracker)")
    p.add_argument("--judge", type=Path, default=Path("models/judge"),
                   help="the independent judge: a tracking policy's run folder that took no part in the selection (the headline)")
    p.add_argument("--pairs", type=int, default=5, help="the first N of the committed evaluation pairs (benchmarks/pairs.json)")
    p.add_argument("--seeds", type=int, default=2)
    p.add_argument("--candidates", type=int, default=16)
    p.add_argument("--backtracks", type=int, default=CheckConfig.backtracks, help="imitation.generate --backtracks")
    p.add_argument("--perturbed-rollouts", dest="check_perturbed", type=int, default=CheckConfig.perturbed_rollouts, help="imitation.generate --perturbed-rollouts")
    p.add_argument("--start-velocity-noise-radps", dest="check_noise_radps", type=float, default=CheckConfig.start_velocity_noise_radps, help="imitation.generate --start-velocity-noise-radps")
    deprecated_alias(p, "--check-perturbed", "--perturbed-rollouts")
    deprecated_alias(p, "--check-noise-radps", "--start-velocity-noise-radps")
    p.add_argument("--out", type=Path, default=RESULTS)
    p.add_argument("--name", default="physics_check",
                   help="the page's name: <out>/<name>.md and .json (physics_check_perturbed: the run with --perturbed-rollouts)")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    try:
        pairs = first_pairs(args.pairs)
    except PairsError as exc:
        p.error(str(exc))
    record = {**header(), **run(pairs, args.seeds, args.candidates, args.backtracks, args.tracker, args.judge, args.data, args.models,
                                 args.check_perturbed, args.check_noise_radps)}
    record["seconds"] = time.perf_counter() - t0
    publish(args.name, record, markdown(record), args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
