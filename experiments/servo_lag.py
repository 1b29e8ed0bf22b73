"""How far do the humanoid's PD servos lag a walk on their own, with and without velocity feed-forward?

The tracking env drives each hinge with a position servo whose target is the reference's next angle
plus the policy's residual (at most residual_scale_rad). The servo's damping (actuator kv plus the
joint's passive damping) pulls towards rest, so a joint moving at qdot settles about
lead_s x qdot behind its target, lead_s = (kv + damping) / kp (imitation.env.servo_lead_s). This
benchmark measures, on the retargeted D_T walks, per style and side by side in one run:

* the share of (frame, hinge) pairs whose damping lag lead_s x |qdot_ref| exceeds the residual range
  (the lag the policy cannot take out with its residual), over all hinges and at the knees;
* the hinge-angle error of the servos alone, no policy: the root is put on the reference at every
  control step (its free joint's qpos/qvel), contacts are off, and every actuator targets the
  reference's next angle (EnvConfig.velocity_feedforward off) or that angle led by the lag (on);
  the error is the mean |q - q_ref| of the actuated hinges at the end of each control step, against
  the reference, not against the targets;
* beside them, optionally, each style's mean normalized return of trackers on the same walks from
  frame 0 (read from a tracker_selection page; no rollout).

    python experiments/servo_lag.py [--every 3] [--returns-page tracker_selection_ff]
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

import mujoco
import numpy as np

from benchmarks.lib.common import DEFAULT_MOCAP, REPO, header, provenance, publish
from cosmo.data.build import ensure_dataset
from cosmo.data.clip import Clip
from experiments import RESULTS
from imitation.config import EnvConfig
from imitation.env import control_substeps, servo_lead_s
from imitation.library import ClipFilter, gather_clips, load_library
from imitation.selection import selection_library
from sim import humanoid


def style_of(name: str, styles: dict[str, str]) -> str:
    """The style label of a clip by name, from the dataset's labels (`styles`, name -> style)."""
    if name not in styles:
        raise ValueError(f"clip {name!r} is not among the {len(styles)} clips measured (e.g. {sorted(styles)[:3]})")
    return styles[name]


def servo_model(physics_hz: int = EnvConfig.physics_hz) -> mujoco.MjModel:
    """The scene's humanoid at the env's physics rate, contacts off (the servos alone)."""
    model = humanoid.load_model(scene=True)
    model.opt.timestep = 1.0 / physics_hz
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    return model


def lag_share(clip: Clip, model: mujoco.MjModel, residual_scale_rad: float = EnvConfig.residual_scale_rad) -> dict[str, float]:
    """Share of the clip's (frame, actuated hinge) pairs, and of the knees' frames, whose damping lag
    servo_lead_s x |qdot_ref| exceeds the residual range."""
    dofs = humanoid.actuator_qvel_adr(model)
    over = servo_lead_s(model) * np.abs(clip.qvel[:, dofs]) > residual_scale_rad
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in range(model.nu)]
    knees = [i for i, n in enumerate(names) if "knee" in n]
    if not knees:
        raise ValueError(f"the humanoid has no knee actuator; actuators: {names}")
    return {"all": float(over.mean()), "knees": float(over[:, knees].mean())}


def servo_error_rad(clip: Clip, model: mujoco.MjModel, feedforward: bool) -> float:
    """Mean |q - q_ref| (rad) of the actuated hinges at the end of each control step, the servos
    alone tracking the clip's retargeted qpos with the root put on the reference (module docstring)."""
    if clip.qpos is None or clip.qvel is None:
        raise ValueError("the clip has no qpos/qvel: retarget it first (sim.retarget.retarget_clip)")
    data = mujoco.MjData(model)
    qadr, dofs = humanoid.actuator_qpos_adr(model), humanoid.actuator_qvel_adr(model)
    lead = servo_lead_s(model) if feedforward else np.zeros(model.nu)
    low, high = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    substeps = control_substeps(clip.fps, model.opt.timestep)
    data.qpos[:], data.qvel[:] = clip.qpos[0], clip.qvel[0]
    errors = []
    for t in range(clip.n_frames - 1):
        data.qpos[:7], data.qvel[:6] = clip.qpos[t, :7], clip.qvel[t, :6]
        data.ctrl[:] = np.clip(clip.qpos[t + 1, qadr] + lead * clip.qvel[t + 1, dofs], low, high)
        mujoco.mj_step(model, data, substeps)
        errors.append(np.abs(data.qpos[qadr] - clip.qpos[t + 1, qadr]).mean())
    return float(np.mean(errors))


def measure(clips: list[tuple[str, Clip]], model: mujoco.MjModel, styles: dict[str, str]) -> dict[str, dict]:
    """Per style (`styles`: name -> style label): clips, lag shares and the servo error without and with feed-forward (means over its clips)."""
    rows: dict[str, list[dict]] = defaultdict(list)
    for name, clip in clips:
        rows[style_of(name, styles)].append({**{f"lag_share_{k}": v for k, v in lag_share(clip, model).items()},
                                     "error_rad_plain": servo_error_rad(clip, model, False),
                                     "error_rad_feedforward": servo_error_rad(clip, model, True)})
    return {s: {"clips": len(r), **{k: float(np.mean([x[k] for x in r])) for k in r[0]}} for s, r in sorted(rows.items())}


def style_returns(page: Path, styles: dict[str, str]) -> dict[str, dict[str, float]]:
    """{tracker label: {style: mean normalized return}} of a tracker_selection page's candidates
    (`styles`: name -> style label of every clip the page names)."""
    record = json.loads(page.read_text())
    if "candidates" not in record:
        raise SystemExit(f"--returns-page: {page} is not a tracker_selection page (no 'candidates')")
    out = {}
    for label, c in record["candidates"].items():
        by: dict[str, list[float]] = defaultdict(list)
        for name, r in c["per_clip"].items():
            by[style_of(name, styles)].append(r["normalized_return"] if isinstance(r, dict) else r)
        out[label] = {s: float(np.mean(v)) for s, v in sorted(by.items())}
    return out


def markdown(record: dict) -> str:
    styles, returns = record["styles"], record.get("returns", {})
    lead = record["lead_s"]
    lines = ["# Servo lag on the D_T walks, with and without velocity feed-forward", "", provenance(record), "",
             f"{sum(r['clips'] for r in styles.values())} retargeted D_T walks{f' (every {n}-th)' if (n := record['every']) > 1 else ''}. Lag: the share of "
             f"(frame, hinge) pairs whose damping lag lead_s x |qdot_ref| exceeds the residual range ({record['residual_scale_rad']} rad); "
             f"lead_s = (kv + damping) / kp, {lead['min']:.3f}-{lead['max']:.3f} s over the actuators. Servo error: mean |q - q_ref| "
             "of the actuated hinges, the servos alone with the root on the reference and contacts off, targets the next "
             "reference angle (plain) or that angle led by the lag (feed-forward)."
             + (f" Return: each tracker's mean normalized return on the same style's D_T walks from frame 0 (`{record['returns_page']}`)." if returns else ""), "",
             "| style | walks | lag > residual, all hinges | lag > residual, knees | servo error, plain (rad) | "
             "servo error, feed-forward (rad) | ratio |" + "".join(f" return `{t}` |" for t in returns),
             "|---|---:|---:|---:|---:|---:|---:|" + "---:|" * len(returns)]
    for style, r in styles.items():
        ratio = r["error_rad_feedforward"] / r["error_rad_plain"]
        lines.append(f"| {style} | {r['clips']} | {r['lag_share_all']:.1%} | {r['lag_share_knees']:.1%} | {r['error_rad_plain']:.4f} | "
                     f"{r['error_rad_feedforward']:.4f} | {ratio:.2f} |" + "".join(f" {t[style]:.3f} |" for t in returns.values()))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP)
    ap.add_argument("--content", default="walk", help="comma-separated contents of the D_T clips measured")
    ap.add_argument("--every", type=int, default=1, help="measure every N-th clip (1: all)")
    ap.add_argument("--returns-page", default="tracker_selection_ff", help="tracker_selection page read for the returns ('' : none)")
    ap.add_argument("--results", type=Path, default=RESULTS, help="folder the returns page is read from")
    ap.add_argument("--work", type=Path, default=REPO / "runs" / "tracker_selection", help="folder of the retargeted clip library")
    ap.add_argument("--out", type=Path, default=RESULTS)
    ap.add_argument("--name", default="servo_lag")
    args = ap.parse_args(argv)
    if args.every < 1:
        raise SystemExit(f"--every must be >= 1, got {args.every}")
    page = args.results / f"{args.returns_page}.json"
    if args.returns_page and not page.is_file():
        raise SystemExit(f"--returns-page: no results file {page}")
    ensure_dataset(args.data, args.mocap)
    selection = ClipFilter(content=tuple(args.content.split(",")), split="train")
    styles = {name: str(clip.meta["style"]) for name, clip in gather_clips([args.data], selection)}
    returns = style_returns(page, styles) if args.returns_page else {}
    library, _ = selection_library(args.data, selection, args.every, args.work)
    clips = load_library(library)
    model = servo_model()
    lead = servo_lead_s(model)
    record = {**header(), "content": args.content, "every": args.every, "residual_scale_rad": EnvConfig.residual_scale_rad,
              "lead_s": {"min": float(lead.min()), "max": float(lead.max())}, "styles": measure(clips, model, styles),
              "returns_page": args.returns_page, "returns": returns}
    publish(args.name, record, markdown(record), args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
