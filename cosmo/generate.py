"""`python -m cosmo.generate`: long-range motion between two states, or along a route.

    python -m cosmo.generate --data data/bandai2.npz --models models \
        --start CLIP:FRAME --end CLIP:FRAME --refs 3 --seed 0 --out generated.npz
    python -m cosmo.generate ... --route R            (or --route waypoints.json)
    python -m cosmo.generate ... --style-from CLIP    (every reference in that clip's style)

CLIP is a clip of the dataset (its source file's stem) or a clip .npz file;
FRAME its frame. The start stays where it is in its clip; the end is placed
--end-offset-m X Y metres from it (in the start's ground frame: x forward, y left;
default: straight ahead at the distance the references naturally cover) and
turned --end-heading-deg degrees. The references come from the held-out bank D_R.
The output is a clip file (docs/DESIGN.md) with method 'cosmo' and the references,
seeds and settings in its meta.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Literal, Protocol, get_args

import numpy as np

from cosmo.cleanup import CleanupConfig, clean_up
from cosmo.cleanup.foot_lock import FootLockStatistics
from cosmo.cleanup.pipeline import state_context
from cosmo.cli import cli_main
from cosmo.compose import (
    COPY_PASTE,
    ComposeConfig,
    Composer,
    Path2D,
    ReferenceCheck,
    State,
    compose,
    goal_error,
    goal_reach,
    natural_distance,
    refs_for_length,
)
from cosmo.data.clip import Clip, load_clip, save_clip
from cosmo.data.contacts import foot_contacts
from cosmo.data.dataset import MotionDataset, load_dataset
from cosmo.data.errors import DatasetError
from cosmo.dataclass_cli import COMMA_LIST, add_arguments, from_namespace, renamed
from cosmo.errors import ConfigError
from cosmo.methods import LOCAL, METHODS, MethodName, Variant, method
from cosmo.models.baselines.classical import ClassicalFill
from cosmo.models.baselines.loaded import RecurrentModel
from cosmo.models.features import Frame2D, frame_at
from cosmo.models.loaded import MODEL_FILE, LocalModel, TransitionNet, sha256
from cosmo.models.transition import CONTEXT
from cosmo.routes import load_route
from cosmo.search import ReferenceBank

DEFAULT_TRANSITION = 30
#: The improved variant's low-pass of the style's change (ComposeConfig.style_change_sigma_frames).
#: 3 frames first cut the re-styled reference frames' residual root force from 0.34 to 0.21 m·g.
#: 5 frames, with the path kept (ComposeConfig.style_keeps_path), the legs projected onto the
#: generated feet (CleanupConfig.bones_keep_feet) and the references' own lock speed
#: (CleanupConfig.reference_lock_speed_mps), took the physical benchmark's 10 sequences from 0.288
#: to 0.237 m·g (linear seams 0.249); over the 7 styles of the held-out walks, the style judge
#: (benchmarks/generation/style_judge.py) found the target style 0.160 probable against 0.166 with
#: 3 frames alone (no re-styling: 0.143, chance 1/7).
IMPROVED_STYLE_CHANGE_SIGMA_FRAMES = 5.0
#: The improved variant retrieves each reference among the 3 windows whose gait phase best matches
#: the recorded take before its gap (ComposeConfig.phase_match). Over 6 held-out walk pairs x 3
#: seeds the shipped tracker performed 42 % of the transitions' first frames for 2 s against 25 %
#: by length alone, 54 % of all probe starts against 45 %, and the residual root force fell from
#: 0.234 to 0.209 m·g (README, "Gait-phase retrieval").
IMPROVED_PHASE_MATCH = 3
#: The improved variant retrieves references whose start and end headings, placed on their span, are within
#: this many degrees of the path: a turning take placed by length alone starts up to 50-90 deg off the path and
#: leaves its transitions a turn that no tracker follows. On the tuning requests (the demo's pair and
#: benchmarks.cleanup_ablation.draw_pairs(seed 0)'s first five, 2 seeds each, walking content) models/judge
#: followed 139 of 479 frames on average from frame 0 against 53 by length alone, past the first reference on 6
#: of 12 against 1 (10 deg: 107 frames; walks only, no turns: 92); models/performer 115 against 43.
IMPROVED_HEADING_TOLERANCE_DEG = 30.0
#: The reference bank shipped beside the weights (python -m cosmo.data bank), relative to --models.
BANK_FILE = Path("bank") / "bank.npz"
VARIANTS = get_args(Variant)
CLEANUP_PARTS = ("warp", "trunk", "smooth", "seams", "bones", "feet")
CleanupPart = Literal["warp", "trunk", "smooth", "seams", "bones", "feet"]
StyleMode = Literal["bank", "own", "basis"]
JitterPath = Literal["offset", "smooth"]
StyleDonors = Literal["any", "same-content"]
assert get_args(CleanupPart) == CLEANUP_PARTS and COPY_PASTE in METHODS


def resolve_variant(name: str, variant: str | None) -> str:
    """The variant a method runs as: as asked, else its default (cosmo.methods: improved for COSMO,
    paper for its rivals)."""
    if variant is None:
        return method(name).default_variant
    if variant not in VARIANTS:
        raise ConfigError(f"variant must be one of {VARIANTS}, got {variant!r}")
    return variant


def cleanup_config(variant: str, switched_off: list[str], foot_min_swing_s: float | None = None) -> CleanupConfig:
    """The clean-up of a variant: none for 'paper'; every part but `switched_off` for 'improved'
    (with CleanupConfig.min_swing_s = `foot_min_swing_s` when given)."""
    unknown = sorted(set(switched_off) - set(CLEANUP_PARTS))
    if unknown:
        raise ConfigError(f"unknown clean-up part(s) {unknown}; valid: {list(CLEANUP_PARTS)}")
    if variant == "paper":
        if switched_off:
            raise ConfigError("--no-cleanup needs --variant improved (the paper variant has no clean-up)")
        if foot_min_swing_s is not None:
            raise ConfigError("--foot-min-swing-s needs --variant improved (the paper variant has no clean-up)")
        return CleanupConfig.off()
    swing = {} if foot_min_swing_s is None else {"min_swing_s": foot_min_swing_s}
    return CleanupConfig(**{part: False for part in switched_off}, **swing)


def finish(positions: np.ndarray, meta: dict, args: GenerateConfig, start: State, end_state: np.ndarray | None,
           foot_lock: FootLockStatistics | None = None) -> tuple[np.ndarray, dict]:
    """The variant's clean-up of a generated sequence, recorded in its meta (goal reach re-measured);
    the foot lock's statistics `foot_lock` when given (a check pins them at its first verdict)."""
    variant = resolve_variant(args.method, args.variant)
    config = cleanup_config(variant, list(args.no_cleanup), args.foot_min_swing_s)
    meta = {**meta, "variant": variant}
    if variant == "paper":
        return positions, meta
    cleaned, record = clean_up(positions, 30.0, meta.get("seams", []), config, state_context(meta), foot_lock)
    meta["cleanup"] = record
    if end_state is not None:
        meta["goal_reach"] = goal_reach(cleaned, cleaned[-2], end_state, cleaned[1], start.state)
    return cleaned, meta


def clip_frames(ds: MotionDataset, name: str) -> tuple[np.ndarray, np.ndarray, str]:
    """Positions and contacts of a dataset clip or a clip file."""
    if name.endswith(".npz"):
        clip = load_clip(name)
        contacts = clip.contacts if clip.contacts is not None else foot_contacts(clip.positions.astype(np.float64), clip.fps)
        return clip.positions.astype(np.float64), contacts, name
    i = ds.clip_index(name)
    return ds.clip_positions(i).astype(np.float64), ds.clip_contacts(i), name


BEYOND_FRAMES = 150
"""Recorded frames kept past a start state (before an end state) for gait-phase retrieval."""


def parse_state(ds: MotionDataset, spec: str, is_start: bool) -> State:
    name, sep, frame_s = spec.rpartition(":")
    if not sep or not name:
        raise DatasetError(f"a state is CLIP:FRAME, got {spec!r}")
    try:
        frame = int(frame_s)
    except ValueError as exc:
        raise DatasetError(f"frame of {spec!r} must be an integer") from exc
    pos, _, _ = clip_frames(ds, name)
    n = len(pos)
    lo, hi = (CONTEXT - 1, n - 1) if is_start else (0, n - CONTEXT)
    if not lo <= frame <= hi:
        which = "a start" if is_start else "an end"
        raise DatasetError(
            f"frame {frame} of {name} is out of range for {which} state: {name} has {n} frames and {which} "
            f"state needs {CONTEXT - 1} frames {'before' if is_start else 'after'} it (valid: {lo}..{hi})"
        )
    ctx = pos[frame - CONTEXT + 1 : frame + 1] if is_start else pos[frame : frame + CONTEXT]
    beyond = pos[frame + 1 : frame + 1 + BEYOND_FRAMES] if is_start else pos[max(0, frame - BEYOND_FRAMES) : frame]
    return State(ctx, spec, is_start, beyond if len(beyond) else None)


def style_window(ds: MotionDataset, spec: str, window: int) -> tuple[np.ndarray, np.ndarray]:
    from cosmo.models.batches import to_window_frame

    pos, contacts, _ = clip_frames(ds, spec)
    if len(pos) < window:
        raise DatasetError(f"--style-from {spec}: needs at least {window} frames, has {len(pos)}")
    s = (len(pos) - window) // 2
    return to_window_frame(pos[None, s : s + window])[0], contacts[s : s + window]


#: Fields renamed for a unit suffix or one name per concept across the commands (issue 49); the old
#: names (options, keys, keywords, attributes) still work and warn (cosmo.dataclass_cli.renamed).
RENAMED_FIELDS = {"tolerance": "tolerance_m", "jitter": "jitter_m", "end_offset": "end_offset_m", "end_heading": "end_heading_deg",
                  "route_height": "route_height_m", "heading_tolerance": "heading_tolerance_deg"}


@renamed(**RENAMED_FIELDS)
@dataclass(frozen=True)
class GenerateConfig:
    """What `generate` composes (each field is a `python -m cosmo.generate` option)."""

    start: str
    """Start state CLIP:FRAME: a clip of the bank (its source file's stem) or a clip .npz file."""
    end: str | None = None
    """End state CLIP:FRAME (route mode: default the start pose)."""
    data: Path | None = None
    """Dataset file whose D_R is the reference bank (default: the bank shipped beside the weights, MODELS/bank/bank.npz)."""
    models: Path = Path("models")
    """Folder with local/model.pt and global/model.pt (and the rivals' weights)."""
    method: MethodName = "cosmo"
    """Generator: COSMO, a global-composition rival (baseline1-3 with COSMO's local composition; linear, slerp,
    zero-velocity, copy-paste on the raw references) or a parametric rival (vae, gan)."""
    variant: Variant | None = None
    """'improved': the references re-styled by the style's change alone (residual style transfer) and the composed
    motion cleaned up (cosmo.cleanup: transitions warped to meet their neighbours, their trunks interpolated, jitter filtered, seams inertialized,
    bones kept constant, planted feet locked); 'paper': as the paper composes it. Default: improved for cosmo, paper for every rival."""
    no_cleanup: tuple[CleanupPart, ...] = ()
    """With the improved variant, the clean-up parts to switch off (warp, trunk, smooth, seams, bones, feet)."""
    foot_min_swing_s: float | None = None
    """With the improved variant's foot locking: a foot lifted for less than this (s) between two planted runs
    beside a transition slid rather than stepped, and is held as one footprint (CleanupConfig.min_swing_s; default
    0.2; 0: every gap is a step)."""
    refs: int | None = None
    """N_R references (default 3; route mode: from the route length)."""
    seed: int = 0
    """Seed of the layout, the retrieval and the styles."""
    length: int | None = None
    """Total frames, s_0 and s_L included (default: refs x 120 + (refs + 1) x transition: 480 for 3 references)."""
    transition: int = DEFAULT_TRANSITION
    """Frames per transition when length is not given. A transition network fills gaps up to the longest it was
    trained on (40 frames for the shipped weights); a longer one is an error (45-frame fills performed 6 % of their
    starts in physics against 36 % at 30: experiments/results/transition_length.md)."""
    end_offset_m: str | None = field(default=None, metadata={COMMA_LIST: True})
    """X Y (or X,Y) metres of the end from the start, in the start's ground frame (default: straight ahead at the distance
    the references naturally cover)."""
    end_heading_deg: float = 0.0
    """End heading, degrees from the start's."""
    route: str | None = None
    """Waypoints JSON file or a letter (R, S, O, L) drawn as the route."""
    route_height_m: float = 12.0
    """Height of a letter route, metres."""
    style_from: str | None = None
    """Give every reference the style of this CLIP (name or .npz)."""
    style: StyleMode = "bank"
    """Style source when style_from is absent."""
    style_donors: StyleDonors = "any"
    """With --style bank, which windows give the references their styles (ComposeConfig.style_donors): 'any'
    valid window of the bank (the paper), or 'same-content': a window of the reference's own content."""
    tolerance_m: float = 0.3
    """sigma_t: reference translation tolerance, metres."""
    jitter_m: float = 0.3
    """Sideways placement jitter of references, metres."""
    jitter_path: JitterPath = "offset"
    """How the jitter places the references (ComposeConfig.jitter_path): 'offset', each shifted sideways by its own
    draw, so that the transition between two of them sidesteps their difference (the paper); 'smooth', the path bent
    through the draws and each reference placed on the curve. The bent path cut the transitions'
    sideways speed but not the tracker's falls there (experiments/results/jitter_path.md: 29 % of transition starts
    performed against 36 %, 28 % with no jitter at all), so it is an option."""
    heading_tolerance_deg: float | None = None
    """Retrieve references by heading as well as length: only windows whose start and end headings, placed on
    their span, are within this many degrees of the path (ComposeConfig.heading_tolerance_deg); 0: by length alone.
    Default: IMPROVED_HEADING_TOLERANCE_DEG with the improved variant, by length alone with the paper variant (as
    published)."""
    content: str | None = field(default=None, metadata={COMMA_LIST: True})
    """Retrieve references (and 'bank' style donors) of these contents only: several, or comma-separated (e.g.
    walk walk-turn-left walk-turn-right); default: any content that covers the distance (the paper), runs for a
    walk included."""
    phase_match: int | None = None
    """Retrieve references by gait phase too: each among this many windows whose first frames best match where the
    recorded take before the gap would be by then (ComposeConfig.phase_match); 0: by length alone. Default: 3 with
    the improved variant, by length alone with the paper variant (as published)."""


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m cosmo.generate", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, required=True, help="clip file to write (.npz)")
    add_arguments(p, GenerateConfig, required=("start",), group=False, bool_defaults=False)
    return p


def load_method(models: Path, name: str):
    """(local network or None, transition filler) of a composition or raw-transition method."""
    spec = method(name)
    if spec.kind == "raw-transition":
        return None, (COPY_PASTE if name == COPY_PASTE else ClassicalFill(name))
    local = LocalModel.load(models / LOCAL / MODEL_FILE)
    return local, TransitionNet.load(models / spec.model / MODEL_FILE, kinds=(spec.model,))


def total_length(args: GenerateConfig, refs: int, window: int) -> int:
    """--length, or refs x window + (refs + 1) x --transition (480 for 3 references)."""
    return args.length or (refs * window + (refs + 1) * args.transition)


def end_ahead(args: GenerateConfig, bank: ReferenceBank, s0: Frame2D, refs: int) -> Frame2D:
    """Where s_L goes: --end-offset-m X Y from s_0 (its frame), else straight ahead at the distance
    `refs` references and their transitions naturally cover; turned by --end-heading-deg."""
    if args.end_offset_m:
        try:
            dx, dy = (float(v) for v in args.end_offset_m.split(","))
        except ValueError as exc:
            raise DatasetError(f"--end-offset-m must be X Y (or X,Y) in metres, got {args.end_offset_m!r}") from exc
    else:
        gap_frames = total_length(args, refs, bank.window) - 2 - refs * bank.window
        dx, dy = natural_distance(bank, refs, gap_frames), 0.0
    end_xy = s0.to_world(np.array([dx, dy, 0.0]))[:2]
    return Frame2D(end_xy, s0.yaw + np.radians(args.end_heading_deg))


def resolve_heading_tolerance(given: float | None, improved: bool) -> float | None:
    """ComposeConfig.heading_tolerance_deg from --heading-tolerance-deg: the variant's default when not given,
    None (by length alone) for 0."""
    if given is not None and not (np.isfinite(given) and given >= 0):
        raise ConfigError(f"--heading-tolerance-deg must be >= 0 (0: by length alone), got {given}")
    value = given if given is not None else (IMPROVED_HEADING_TOLERANCE_DEG if improved else 0.0)
    return value or None


def resolve_phase_match(given: int | None, improved: bool) -> int | None:
    """ComposeConfig.phase_match from --phase-match: the variant's default when not given, None for 0."""
    if given is not None and given < 0:
        raise ConfigError(f"--phase-match must be >= 0 (0: by length alone), got {given}")
    value = given if given is not None else (IMPROVED_PHASE_MATCH if improved else 0)
    return value or None


class CompositionCheck(ReferenceCheck, Protocol):
    """A check of the composition as it is drawn (compose's ReferenceCheck) that also finishes the
    output: `generate(config, check)` makes the clip with `finished_clip` and adds `record()` to its
    meta["physics_check"]. A physics tracker's (imitation.generate) is one; cosmo defines only the
    protocol, so that it imports no physics."""

    def finished_clip(self, positions: np.ndarray, meta: dict) -> Clip:
        """The output clip of a composition's positions (T, 21, 3) and meta, finished as it was judged."""
        ...

    def record(self) -> dict:
        """What the check adds to the output's meta["physics_check"] (e.g. the tracker, its settings)."""
        ...


CheckFactory = Callable[["GenerateConfig", State], CompositionCheck]
"""Builds the check of one generation from its config and its parsed start state."""


@dataclass(frozen=True)
class Setup:
    """Everything a composition of one GenerateConfig is made from (`setup`): what `generate` composes
    in one go, and what a closed loop (imitation.perform) composes piece by piece."""

    args: GenerateConfig
    """The config with --data resolved."""
    ds: MotionDataset
    bank: ReferenceBank
    local: LocalModel | None
    transition: TransitionNet | ClassicalFill | str
    start: State
    end: State
    """s_L, placed where the path ends."""
    path: Path2D
    cfg: ComposeConfig
    style_window: tuple[np.ndarray, np.ndarray] | None

    def composer(self) -> Composer:
        """The composer of this setup (cosmo.compose.Composer), seeded by --seed."""
        return Composer(self.start, self.end, self.path, self.bank, self.local, self.transition, self.cfg, self.args.seed, self.style_window)

    def meta(self, composition_meta: dict, t0: float) -> dict:
        """A composition's meta with the request's settings and the models' hashes added."""
        args, local, transition = self.args, self.local, self.transition
        meta = {
            **composition_meta,
            "generator": args.method,
            "start": args.start,
            "end": args.end,
            "route": args.route,
            "style_from": args.style_from,
            "dataset": str(args.data),
            "content": args.content,
            "models": {
                "local": None if local is None else f"{local.path} sha256:{sha256(local.path)}",
                "transition": transition if isinstance(transition, str) else getattr(transition, "path", transition.kind),
            },
            "seconds": time.perf_counter() - t0,
        }
        if isinstance(transition, TransitionNet):
            meta["models"]["transition"] = f"{transition.path} sha256:{sha256(transition.path)}"
        return meta


def route_path_w(start: State, route: str, height_m: float) -> np.ndarray:
    """(K, 2) the route (a letter or a waypoints file, cosmo.routes) placed in the world at the start
    state: its origin at s_0's root, its x axis along s_0's heading (m)."""
    route_local = load_route(route, height_m)
    s0 = frame_at(start.context_w, -1)
    return s0.to_world(np.concatenate([route_local, np.zeros((len(route_local), 1))], axis=1))[:, :2]


def setup(config: GenerateConfig) -> Setup:
    """Load the bank and models of a composition or raw-transition method and place s_0, s_L and the
    path (module docstring); a ConfigError for a parametric method (it composes nothing)."""
    args = replace(config, data=config.data if config.data is not None else config.models / BANK_FILE)
    if method(args.method).kind == "parametric":
        raise ConfigError(f"the {args.method} rolls forward from s_0 and composes no references; "
                          f"composing methods: {[m for m in METHODS if method(m).kind != 'parametric']}")
    ds = load_dataset(args.data)
    local, transition = load_method(args.models, args.method)
    bank = ReferenceBank.build(ds, "ref", window=120 if local is None else local.net.cfg.window)
    if args.content is not None:
        bank = bank.of_contents([c.strip() for c in args.content.split(",") if c.strip()])
    start = parse_state(ds, args.start, is_start=True)
    end = parse_state(ds, args.end if args.end else f"{args.start.rpartition(':')[0]}:0", is_start=False)
    s0 = frame_at(start.context_w, -1)
    if args.route:
        path = Path2D(route_path_w(start, args.route, args.route_height_m))
        refs = args.refs or refs_for_length(path.length, bank, args.transition)
        d = path.direction(path.length)
        end_frame = Frame2D(path.points[-1], float(np.arctan2(d[1], d[0]) + np.radians(args.end_heading_deg)))
    else:
        refs = args.refs or 3
        end_frame = end_ahead(args, bank, s0, refs)
        path = Path2D(np.stack([s0.origin_xy, end_frame.origin_xy]))
    length = total_length(args, refs, bank.window)
    improved = resolve_variant(args.method, args.variant) == "improved"
    cfg = ComposeConfig(refs=refs, length=length, tolerance_m=args.tolerance_m, lateral_jitter_m=args.jitter_m, style=args.style,
                        style_transfer="residual" if improved else "decode",
                        style_change_sigma_frames=IMPROVED_STYLE_CHANGE_SIGMA_FRAMES if improved else 0.0,
                        style_keeps_path=improved,
                        jitter_path=args.jitter_path, style_donors=args.style_donors,
                        heading_tolerance_deg=resolve_heading_tolerance(args.heading_tolerance_deg, improved), phase_match=resolve_phase_match(args.phase_match, improved))
    sw = style_window(ds, args.style_from, bank.window) if args.style_from and local is not None else None
    return Setup(args, ds, bank, local, transition, start, end.placed(end_frame), path, cfg, sw)


def generate(config: GenerateConfig, check_factory: CheckFactory | None = None) -> Clip:
    """Compose one sequence (module docstring); the clip, with every setting in its meta. With
    `check_factory`, each reference is drawn again until its check passes (Composer.checked)."""
    t0 = time.perf_counter()
    if method(config.method).kind == "parametric":
        args = replace(config, data=config.data if config.data is not None else config.models / BANK_FILE)
        if args.content is not None:
            raise ConfigError(f"--content chooses the references retrieved; the {args.method} retrieves none")
        if check_factory is not None:
            raise ConfigError(f"a physics check draws references again; the {args.method} retrieves none")
        return run_parametric(args, load_dataset(args.data), t0)
    s = setup(config)
    args, start = s.args, s.start
    check = None if check_factory is None else check_factory(args, start)
    result = compose(start, s.end, s.path, s.bank, s.local, s.transition, s.cfg, args.seed, s.style_window, check)
    if check is not None:
        result.meta["physics_check"].update(check.record())
    meta = s.meta(result.meta, t0)
    if check is not None:
        clip = check.finished_clip(result.positions, meta)
        clip.meta["seconds"] = time.perf_counter() - t0
        return clip
    positions, meta = finish(result.positions, meta, args, start, result.positions[-1])
    meta["seconds"] = time.perf_counter() - t0
    return Clip(positions.astype(np.float32), 30.0, args.method, meta, contacts=foot_contacts(positions, 30.0))


def run_parametric(args: GenerateConfig, ds: MotionDataset, t0: float) -> Clip:
    """VAE / GAN: roll forward from s_0 for the whole length (they do not see s_L)."""
    model = RecurrentModel.load(args.models / method(args.method).model / MODEL_FILE, args.method)
    start = parse_state(ds, args.start, is_start=True)
    refs = args.refs or 3
    length = total_length(args, refs, 120)
    rng = np.random.default_rng(args.seed)
    positions = model.generate(start.context_w, length, rng)
    meta = {"generator": args.method, "start": args.start, "end": args.end, "seed": args.seed, "dataset": str(args.data),
            "models": {args.method: f"{model.path} sha256:{sha256(model.path)}"}, "goal_conditioned": False}
    if args.end:
        end = parse_state(ds, args.end, is_start=False)
        placed = end.placed(end_ahead(args, ReferenceBank.build(ds, "ref"), frame_at(start.context_w, -1), refs))
        meta["goal_reach"] = goal_reach(positions, positions[-1], placed.state, positions[1], start.state)
        meta["goal_error"] = goal_error(positions[-1], placed.state, "its own last frame, at s_L's time (it does not see s_L)")
    positions, meta = finish(positions, meta, args, start, placed.state if args.end else None)
    meta["seconds"] = time.perf_counter() - t0
    return Clip(positions.astype(np.float32), 30.0, args.method, meta, contacts=foot_contacts(positions, 30.0))


def parse_command_line(p: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace:
    """The namespace of a generation command line (`parser()`'s options, or a parser built on it);
    argparse's error when --start is missing."""
    ns = p.parse_args(argv)
    if "start" not in vars(ns):
        p.error("--start CLIP:FRAME is required")
    return ns


@cli_main
def main(argv: list[str] | None = None) -> int:
    ns = parse_command_line(parser(), argv)
    config = from_namespace(GenerateConfig, ns, "cosmo.generate")
    clip = generate(config)
    save_clip(ns.out, clip)
    print(summary(ns.out, clip))
    return 0


def summary(out: Path, clip: Clip) -> str:
    """The line the command prints: frames, references, path length, end seam and seconds."""
    line = f"wrote {out}: {clip.n_frames} frames by {clip.method}"
    if "references" in clip.meta:
        line += f", {len(clip.meta['references'])} references, path {clip.meta['path_length_m']:.1f} m"
    if "goal_error" in clip.meta:
        g = clip.meta["goal_error"]
        line += (", reaches s_L by construction" if g["by_construction"] else
                 f", goal error {g['root_mm']:.0f} mm / {g['heading_deg']:.1f} deg")
    return line + f", {clip.meta['seconds']:.2f} s"


if __name__ == "__main__":
    sys.exit(main())
