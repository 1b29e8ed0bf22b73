"""Long-range composition along a path (COSMO paper, appendix 6, steps 1-3).

Layout along a path of arc length S from the start state to the end state:

    s_0 | T_1 | R_1 | T_2 | R_2 | ... | R_N | T_{N+1} | s_L

Each reference R_i (T frames from the bank) covers its own root translation
d_i; each transition T_k (P_k frames, filled by the global network) covers
about its neighbours' mean speed x P_k / fps. Step 1 samples target lengths
d_i (Dirichlet proportions of the path, each within [t_min, t_max] of the
bank; otherwise UnreachableError names the feasible range), and places a mid
location pair [a_i, b_i] for each on the path (with a seeded lateral jitter).
Step 2 retrieves for each pair a valid bank window whose |tau| is within
sigma_t of d_i, rotates and translates it onto [a_i, b_i], and re-styles it
(local composition). Step 3 fills every gap with the bi-directional
transition network and concatenates. The output's first frame is s_0 and its
last s_L exactly.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Protocol

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.ndimage import gaussian_filter1d

from cosmo.errors import ConfigError
from cosmo.gait_phase import continuation, phase_cost
from cosmo.models.features import Frame2D, frame_at, heading_angle, root_xy, wrap_angle
from cosmo.models.loaded import LocalModel
from cosmo.models.transition import CONTEXT
from cosmo.search import ReferenceBank, UnreachableError

STYLE_MODES = ("bank", "own", "basis")
STYLE_TRANSFERS = ("decode", "residual")
JITTER_PATHS = ("offset", "smooth")
STYLE_DONORS = ("any", "same-content")


def path_kept(change: np.ndarray) -> np.ndarray:
    """(N, T, 21, 3) per-window changes with the pelvis' ground-plane change held at its mean over
    each window: every joint's change minus the pelvis' horizontal deviation from that mean."""
    root_xy = change[:, :, 0, :2]
    out = change.copy()
    out[..., :2] -= (root_xy - root_xy.mean(axis=1, keepdims=True))[:, :, None, :]
    return out


def low_passed(change: np.ndarray, sigma_frames: float) -> np.ndarray:
    """(N, T, 21, 3) per-window changes smoothed along time by a Gaussian of std `sigma_frames`
    (edges held); unchanged for 0."""
    if sigma_frames <= 0:
        return change
    return gaussian_filter1d(change, sigma_frames, axis=1, mode="nearest")


@dataclass(frozen=True)
class ComposeConfig:
    """How a long sequence is laid out and composed."""

    refs: int = 3
    """N_R: number of bank references."""
    length: int = 480
    """Total frames (s_0 and s_L included); transitions take what the references leave."""
    tolerance_m: float = 0.3
    """sigma_t: how far a reference's translation may be from its target length."""
    lateral_jitter_m: float = 0.3
    """Std of the seeded sideways offset of each reference's placement."""
    jitter_path: str = "offset"
    """How the sideways offsets place the references. 'offset': each reference shifted sideways by its
    own draw (the paper); two neighbours' draws differ by 0.42 m std (at the default jitter), which the
    transition between them must cover sideways in about a second, a lurch no walker makes. 'smooth':
    the path bent through the draws (lateral_offsets: a monotone cubic along the arc length through
    each reference's draw at its middle, zero at s_0 and s_L); each reference is placed on the bent
    path (its ends on it, facing along its chord), so its transitions walk on along the curve."""
    style: str = "bank"
    """'bank': the style of another random bank window; 'own': keep each reference's
    style; 'basis': a new style sampled on the simplex of the style bases."""
    style_donors: str = "any"
    """With style 'bank', which windows may give a reference its style: 'any' valid bank window (the
    paper; a walk may take the style of a clip of raising both hands), or 'same-content': only
    windows of clips of the reference's own content (a walk's style from another walk)."""
    style_concentration: float = 0.3
    """Dirichlet concentration for 'basis' styles."""
    style_transfer: str = "decode"
    """How a reference takes its new style. 'decode': the local network's output under the new style
    (the paper). 'residual': the reference as recorded plus the style's change, decode(new style) -
    decode(own style); the network's reconstruction error (its frame-to-frame jitter and drift)
    cancels, and the recorded motion's detail is kept (the improved variant)."""
    style_change_sigma_frames: float = 0.0
    """Residual transfer only: the style's change, decode(new style) - decode(own style), low-passed
    in time (Gaussian std, frames) before it is added. A style changes posture and timing; the
    change's frame-to-frame part is the network's jitter, which the humanoid would need non-physical
    root force to follow. 0: the change as decoded."""
    style_keeps_path: bool = False
    """Residual transfer only: the style's change to the pelvis' ground position is held at its
    mean over the window (and every joint moves with it), so the re-styled reference walks the
    recorded path and the style changes the body about it. The change's sway of the whole body
    over planted feet needs horizontal force that the feet cannot give: in the physical benchmark
    keeping the path cut COSMO's residual root force by about 0.01-0.02 m·g, while the style
    judge's p(target style) stayed within 0.001."""
    heading_tolerance_deg: float | None = None
    """Retrieval (step 2) also by heading: among the windows within tolerance_m of a target
    length, only those whose start and end headings, placed on their span, are within this many
    degrees of the path's direction there (the closest in heading when none is). None: by length
    alone (the paper). A turning window on a straight path starts facing away from it, and the
    transition before it has to make the turn."""
    phase_match: int | None = None
    """Retrieval (step 2) also by gait phase (cosmo.gait_phase): each reference is drawn among the
    `phase_match` windows (of those within the length and heading tolerances) whose first frames
    best match the frame where the recorded take of the piece before the gap would be when the
    reference starts (for the last reference, also whose last frames match the take of s_L that
    many frames before it), so that the transition need not re-time the steps. None: no phase
    preference (the paper). Where no recording goes on far enough, that reference is drawn as
    without it (its search note says so)."""
    max_tries: int = 200
    """Attempts at sampling a feasible layout before giving up."""
    fps: float = 30.0

    def __post_init__(self) -> None:
        if self.style not in STYLE_MODES:
            raise ConfigError(f"style must be one of {STYLE_MODES}, got {self.style!r}")
        if self.style_change_sigma_frames < 0:
            raise ConfigError(f"style_change_sigma_frames must be >= 0, got {self.style_change_sigma_frames}")
        if self.style_donors not in STYLE_DONORS:
            raise ConfigError(f"style_donors must be one of {STYLE_DONORS}, got {self.style_donors!r}")
        if self.jitter_path not in JITTER_PATHS:
            raise ConfigError(f"jitter_path must be one of {JITTER_PATHS}, got {self.jitter_path!r}")
        if self.style_transfer not in STYLE_TRANSFERS:
            raise ConfigError(f"style_transfer must be one of {STYLE_TRANSFERS}, got {self.style_transfer!r}")
        if self.heading_tolerance_deg is not None and not self.heading_tolerance_deg > 0:
            raise ConfigError(f"heading_tolerance_deg must be > 0 or None, got {self.heading_tolerance_deg}")
        if self.phase_match is not None and self.phase_match < 1:
            raise ConfigError(f"phase_match must be >= 1 or None, got {self.phase_match}")
        if self.refs < 1:
            raise ConfigError(f"refs must be at least 1, got {self.refs}")


@dataclass
class State:
    """A start or end state: the state frame and its 4 neighbours (context) in world."""

    context_w: np.ndarray
    """(5, 21, 3): for a start, the frames ending at s_0; for an end, those starting at s_L."""
    label: str
    """Where it came from, e.g. 'dataset-2_walk_normal_001:40'."""
    is_start: bool
    beyond_w: np.ndarray | None = None
    """(M, 21, 3) the recorded frames beyond the context, in time order: after s_0 for a start,
    before s_L (ending just before it) for an end; None when unknown. Gait-phase retrieval
    (ComposeConfig.phase_match) reads the take's continuation from them."""

    @property
    def state(self) -> np.ndarray:
        return self.context_w[-1] if self.is_start else self.context_w[0]

    @property
    def speed_mps(self) -> float:
        xy = root_xy(self.context_w)
        return float(np.linalg.norm(xy[-1] - xy[0]) / ((len(xy) - 1) / 30.0))

    def placed(self, frame: Frame2D) -> State:
        """The same state moved so its state frame sits at `frame` (origin, yaw)."""
        own = frame_at(self.context_w, -1 if self.is_start else 0)
        beyond = None if self.beyond_w is None else frame.to_world(own.to_local(self.beyond_w))
        return State(frame.to_world(own.to_local(self.context_w)), self.label, self.is_start, beyond)


@dataclass
class Composition:
    positions: np.ndarray
    """(L, 21, 3) world positions."""
    meta: dict = field(default_factory=dict)


def _normal(direction: np.ndarray) -> np.ndarray:
    """The ground-plane unit vector 90 degrees to the left of `direction`."""
    return np.array([-direction[1], direction[0]])


def lateral_offsets(spans: list[tuple[float, float]], jitters: list[float], path_length_m: float) -> PchipInterpolator:
    """The sideways offset of a bent path along the arc length s (ComposeConfig.jitter_path 'smooth'):
    a monotone cubic (PCHIP: no overshoot beyond the draws) through 0 at s = 0, each reference's draw
    at its span's middle, and 0 at the path's end."""
    knots = [0.0, *[(s0 + s1) / 2 for s0, s1 in spans], path_length_m]
    if np.any(np.diff(knots) <= 0):
        raise ValueError(f"reference spans must lie in order strictly inside the path (0, {path_length_m:.3f} m), got {spans}")
    return PchipInterpolator(knots, [0.0, *jitters, 0.0])


def style_donors(bank: ReferenceBank, chosen: list[int], which: str, rng: np.random.Generator) -> np.ndarray:
    """(N,) the bank windows whose styles the chosen references take (ComposeConfig.style_donors):
    any valid window, or one of the reference's own content."""
    valid = np.flatnonzero(bank.valid)
    if which == "any":
        return rng.choice(valid, size=len(chosen))
    content = bank.window_content
    return np.array([rng.choice(valid[content[valid] == content[i]]) for i in chosen])


def split_lengths(total: int, parts: int) -> list[int]:
    base, extra = divmod(total, parts)
    return [base + (1 if k < extra else 0) for k in range(parts)]


class Path2D:
    """A ground polyline parameterised by arc length."""

    def __init__(self, points: np.ndarray):
        self.points = np.asarray(points, dtype=np.float64)
        seg = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        keep = np.concatenate([[True], seg > 1e-9])
        self.points = self.points[keep]
        self.cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(self.points, axis=0), axis=1))])

    @property
    def length(self) -> float:
        return float(self.cum[-1])

    def at(self, s: float) -> np.ndarray:
        s = float(np.clip(s, 0.0, self.length))
        k = int(np.clip(np.searchsorted(self.cum, s, side="right") - 1, 0, len(self.points) - 2))
        t = (s - self.cum[k]) / max(self.cum[k + 1] - self.cum[k], 1e-12)
        return (1 - t) * self.points[k] + t * self.points[k + 1]

    def direction(self, s: float) -> np.ndarray:
        a, b = self.at(max(s - 0.25, 0.0)), self.at(min(s + 0.25, self.length))
        d = b - a
        return d / max(np.linalg.norm(d), 1e-9)


def refs_for_length(path_length_m: float, bank: ReferenceBank, transition_frames: int, fps: float = 30.0) -> int:
    """How many references a path needs: its length over a typical reference + transition."""
    return max(1, int(round(path_length_m / natural_distance(bank, 1, transition_frames, fps))))


def natural_distance(bank: ReferenceBank, refs: int, gap_frames: int, fps: float = 30.0) -> float:
    """How far `refs` typical (moving) references and `gap_frames` of transitions at their
    speed carry the character."""
    d = bank.typical_distance_m()
    return refs * d + gap_frames / fps * d / (bank.window / fps)


def _gap_coefficients(weights: np.ndarray, gaps: list[int], window: int, v0: float, v1: float, fps: float):
    """Arc length as a + b * s for reference lengths d = s * weights (speeds from d / window)."""
    n = len(weights)
    b = float(weights.sum())
    a = gaps[0] / fps * v0 / 2 + gaps[-1] / fps * v1 / 2
    b += gaps[0] / (2 * window) * weights[0] + gaps[-1] / (2 * window) * weights[-1]
    for k in range(1, n):
        b += gaps[k] / (2 * window) * (weights[k - 1] + weights[k])
    return a, b


def sample_targets(path: Path2D, bank: ReferenceBank, gaps: list[int], v0: float, v1: float, cfg: ComposeConfig,
                   rng: np.random.Generator) -> np.ndarray:
    """Step 1: (N,) target lengths d (Dirichlet proportions of the path), each within the bank's range;
    UnreachableError names the feasible path lengths when no draw fits."""
    n = cfg.refs
    t_min, t_max = bank.distance_range()
    for _ in range(cfg.max_tries):
        w = rng.dirichlet(np.full(n, 8.0))
        a, b = _gap_coefficients(w, gaps, bank.window, v0, v1, cfg.fps)
        s = (path.length - a) / b
        d = s * w
        if s > 0 and np.all(d >= t_min) and np.all(d <= t_max):
            return d
    a, b = _gap_coefficients(np.ones(n) / n, gaps, bank.window, v0, v1, cfg.fps)
    feasible = (a + b * t_min * n, a + b * t_max * n)
    raise UnreachableError(
        f"a path of {path.length:.2f} m cannot be covered by {n} reference(s) of {t_min:.2f}-{t_max:.2f} m "
        f"(the bank's range) with transitions of {gaps} frames; feasible about "
        f"{feasible[0]:.2f}-{feasible[1]:.2f} m. Change --refs, --length or the end placement."
    )


@dataclass(frozen=True)
class RetrievalContext:
    """What step 2 retrieves each reference against: the path, the target lengths and the recordings
    either side (sample_layout's arguments, kept so a reference can be drawn again)."""

    path: Path2D
    bank: ReferenceBank
    gaps: list[int]
    targets: np.ndarray
    cfg: ComposeConfig
    heading_cost: list[np.ndarray] | None
    start_beyond_w: np.ndarray | None
    end_beyond_w: np.ndarray | None

    @classmethod
    def build(cls, path: Path2D, bank: ReferenceBank, gaps: list[int], targets: np.ndarray, v0: float, v1: float, cfg: ComposeConfig,
              start_beyond_w: np.ndarray | None, end_beyond_w: np.ndarray | None) -> RetrievalContext:
        heading_cost = None
        if cfg.heading_tolerance_deg is not None:
            approx = _spans(path.length, targets, gaps, v0, v1, bank.window, cfg.fps)
            heading_cost = [_heading_mismatch_deg(bank, path, s0, s1) for s0, s1 in approx]
        return cls(path, bank, gaps, targets, cfg, heading_cost, start_beyond_w, end_beyond_w)

    def pool(self, k: int, chosen: list[int]) -> tuple[np.ndarray, str, bool]:
        """Reference k's candidate windows given the references before it (`chosen`, k of them):
        (windows, search note, whether to draw among them; False: the one fallback window)."""
        bank, cfg, target = self.bank, self.cfg, float(self.targets[k])
        pool = bank.candidates(target, cfg.tolerance_m)
        if not pool.size:
            return np.array([bank.closest(target)]), f"no window within {cfg.tolerance_m} m: closest used", False
        note = "within tolerance"
        if self.heading_cost is not None:
            fits = pool[self.heading_cost[k][pool] <= cfg.heading_tolerance_deg]
            if not fits.size:
                closest = int(pool[np.argmin(self.heading_cost[k][pool])])
                return np.array([closest]), f"within tolerance; no heading within {cfg.heading_tolerance_deg:g} deg: the closest heading used", False
            pool, note = fits, note + ", heading within tolerance"
        if cfg.phase_match is not None:
            pool, matched = _phase_matched(bank, pool, cfg.phase_match, self.gaps, k, len(self.targets), chosen,
                                           self.start_beyond_w, self.end_beyond_w, cfg.fps)
            note += matched
        return pool, note, True

    def draw(self, k: int, chosen: list[int], rng: np.random.Generator) -> tuple[int, str]:
        """Reference k's window, drawn from its pool given the references before it, and its search note."""
        pool, note, draw = self.pool(k, chosen)
        return (int(rng.choice(pool)) if draw else int(pool[0])), note

    def draw_all(self, rng: np.random.Generator) -> tuple[list[int], list[str]]:
        """Every reference's window in turn (each pool given the ones before it) and their search notes."""
        chosen, notes = [], []
        for k in range(len(self.targets)):
            window, note = self.draw(k, chosen, rng)
            chosen.append(window)
            notes.append(note)
        return chosen, notes


def sample_layout(path: Path2D, bank: ReferenceBank, gaps: list[int], v0: float, v1: float, cfg: ComposeConfig, rng: np.random.Generator,
                  start_beyond_w: np.ndarray | None = None, end_beyond_w: np.ndarray | None = None):
    """Step 1 + 2: target lengths, retrieved references and their arc positions. start_beyond_w /
    end_beyond_w: the recordings after s_0 and before s_L (State.beyond_w), for phase_match."""
    d = sample_targets(path, bank, gaps, v0, v1, cfg, rng)
    chosen, notes = RetrievalContext.build(path, bank, gaps, d, v0, v1, cfg, start_beyond_w, end_beyond_w).draw_all(rng)
    spans = _spans(path.length, bank.distance[chosen], gaps, v0, v1, bank.window, cfg.fps)
    return chosen, d, spans, notes


def _phase_matched(bank: ReferenceBank, cand: np.ndarray, keep: int, gaps: list[int], k: int, n: int, chosen: list[int],
                   start_beyond_w: np.ndarray | None, end_beyond_w: np.ndarray | None, fps: float) -> tuple[np.ndarray, str]:
    """The `keep` candidates for reference k whose gait phase best matches the recorded motion
    either side (ComposeConfig.phase_match), and a note for its search record."""
    if k == 0:
        before = continuation(start_beyond_w, gaps[0])
    else:
        clip, first = (int(v) for v in bank.index[chosen[-1]])
        before = continuation(bank.ds.clip_positions(clip), first + bank.window + gaps[k])
    after = None
    if k == n - 1 and end_beyond_w is not None:
        after = continuation(end_beyond_w, len(end_beyond_w) - gaps[k + 1] - 2)
    cost = np.zeros(len(cand))
    sides = []
    if before is not None:
        cost += phase_cost(bank.local[cand, :2], before, fps)
        sides.append("start")
    if after is not None:
        cost += phase_cost(bank.local[cand, -2:], after, fps)
        sides.append("end")
    if not sides:
        return cand, "; no recording goes on past the gap: no phase match"
    return cand[np.argsort(cost, kind="stable")[:keep]], f", gait phase matched at its {' and '.join(sides)}"


def _spans(path_length_m: float, distances: np.ndarray, gaps: list[int], v0: float, v1: float, window: int, fps: float,
           kept: tuple[tuple[float, float], ...] = ()) -> list[tuple[float, float]]:
    """Arc-length spans of references covering `distances`, the slack shared among the gaps by
    their expected coverage (each gap at its neighbours' mean speed). kept: the spans of the first
    references, as they are; the slack left after the last of them is shared among the gaps after it."""
    n, k = len(distances), len(kept)
    speeds = distances / (window / fps)
    est_gaps = [gaps[0] / fps * (v0 + speeds[0]) / 2]
    est_gaps += [gaps[j] / fps * (speeds[j - 1] + speeds[j]) / 2 for j in range(1, n)]
    est_gaps += [gaps[-1] / fps * (speeds[-1] + v1) / 2]
    est_gaps = np.array(est_gaps)[k:]
    start = kept[-1][1] if k else 0.0
    slack = path_length_m - start - float(np.sum(distances[k:]))
    scaled = est_gaps * (slack / est_gaps.sum()) if est_gaps.sum() > 1e-9 else np.full(len(est_gaps), slack / len(est_gaps))
    scaled = np.maximum(scaled, 0.0)
    pos, spans = start, [(float(a), float(b)) for a, b in kept]
    for i in range(k, n):
        pos += scaled[i - k]
        spans.append((pos, pos + float(distances[i])))
        pos += float(distances[i])
    return spans


def _heading_mismatch_deg(bank: ReferenceBank, path: Path2D, s0: float, s1: float) -> np.ndarray:
    """(N,) for every bank window placed on the arc span [s0, s1] (its chord along the path's):
    the larger of its start heading's and its end heading's angle to the path's direction there
    (degrees). A window that starts facing 60 deg off the path leaves the transition before it a
    60-deg turn in one second, which the global network does not make (the warp then spins the
    whole body, planted feet included)."""
    a, b = path.at(s0), path.at(s1)
    chord = float(np.arctan2(*(b - a)[::-1]))
    tau = np.arctan2(bank.translation[:, 1], bank.translation[:, 0])
    placed_start = chord + heading_angle(bank.local[:, 0]) - tau
    placed_end = chord + heading_angle(bank.local[:, -1]) - tau
    ds, de = path.direction(s0), path.direction(s1)
    err_s = np.abs(wrap_angle(placed_start - np.arctan2(ds[1], ds[0])))
    err_e = np.abs(wrap_angle(placed_end - np.arctan2(de[1], de[0])))
    moving = bank.distance > 0.2  # a standing window is placed facing along the path (compose)
    return np.where(moving, np.degrees(np.maximum(err_s, err_e)), 0.0)


class Filler(Protocol):
    kind: str
    max_gap: int | None
    """The longest gap it fills (a network: the longest it was trained on); None: any."""

    def fill(self, before_w: np.ndarray, after_w: np.ndarray, steps: int) -> np.ndarray: ...


COPY_PASTE = "copy-paste"


@dataclass(frozen=True)
class Plan:
    """Every draw of one composition (steps 1-2) that Composer.realize turns into motion."""

    retrieval: RetrievalContext
    """Step 1's target lengths and what each reference is retrieved against (to draw one again)."""
    chosen: tuple[int, ...]
    """The bank window of each reference."""
    notes: tuple[str, ...]
    """Each reference's search record."""
    jitters: tuple[float, ...]
    """Each reference's sideways placement draw (m)."""
    donors: tuple[int, ...] | None = None
    """Style 'bank': the bank window that gives each reference its style; None for other styles."""
    basis: np.ndarray | None = None
    """Style 'basis': (N, K) the sampled style coefficients; None for other styles."""
    kept: tuple[tuple[tuple[float, float], Frame2D], ...] = ()
    """The arc span and placement of each of the first references as a check accepted them
    (Composer.checked): drawing a later one again leaves their motion where it was; the references
    after them are laid out on the rest of the path."""


class ReferenceCheck(Protocol):
    """A verdict on a composition so far (compose's `check`): whether its motion up to a frame can be
    performed, e.g. by a physics tracker (imitation.judge.TrackerJudge)."""

    candidates: int
    """The most draws of one reference to try (each time it is drawn)."""
    backtracks: int
    """How many times, in all, an accepted reference may be given up and drawn again because no draw
    of the next one passes (0: never)."""

    def __call__(self, composition: Composition, until_frame: int) -> dict:
        """{"passed": bool, "frames_tracked": int, ...}: whether frames 0..until_frame were performed."""
        ...


class Composer:
    """One composition's fixed inputs (s_0, s_L, the path, the bank, the networks, the layout's gap
    lengths) and the steps that draw and realize its references."""

    def __init__(self, start: State, end: State, path: Path2D, bank: ReferenceBank, local: LocalModel | None, transition: Filler | str,
                 cfg: ComposeConfig, seed: int, style_window: tuple[np.ndarray, np.ndarray] | None = None):
        n, T = cfg.refs, bank.window
        gap_total = cfg.length - 2 - n * T
        if gap_total < (n + 1) * 2:
            raise UnreachableError(
                f"length {cfg.length} leaves {gap_total} frames for {n + 1} transitions after {n} references of {T}; "
                f"use --length of at least {n * T + 2 + 2 * (n + 1)} or fewer --refs"
            )
        self.gaps = split_lengths(gap_total, n + 1)
        limit = None if isinstance(transition, str) else transition.max_gap
        if limit is not None and max(self.gaps) > limit:
            raise UnreachableError(
                f"length {cfg.length} with {n} references leaves transitions of up to {max(self.gaps)} frames, beyond the "
                f"{transition.kind} network's longest trained gap of {limit}; use a --length of at most "
                f"{n * T + 2 + (n + 1) * limit}, a --transition of at most {limit} or more --refs"
            )
        self.start, self.end, self.path, self.bank = start, end, path, bank
        self.local, self.transition, self.cfg, self.seed, self.style_window = local, transition, cfg, seed, style_window

    def draw(self, rng: np.random.Generator) -> Plan:
        """Step 1 (target lengths) and every reference's draws, in the order the paper's layout makes them."""
        cfg = self.cfg
        v0, v1 = self.start.speed_mps, self.end.speed_mps
        targets = sample_targets(self.path, self.bank, self.gaps, v0, v1, cfg, rng)
        retrieval = RetrievalContext.build(self.path, self.bank, self.gaps, targets, v0, v1, cfg, self.start.beyond_w, self.end.beyond_w)
        chosen, notes = retrieval.draw_all(rng)
        jitters = [self._jitter(rng) for _ in chosen]
        donors, basis = None, None
        if self.local is not None and self.style_window is None and cfg.style == "bank":
            donors = tuple(int(i) for i in style_donors(self.bank, chosen, cfg.style_donors, rng))
        elif self.local is not None and self.style_window is None and cfg.style == "basis":
            basis = self.local.net.sample_coefficients(cfg.refs, rng, cfg.style_concentration)
        return Plan(retrieval, tuple(chosen), tuple(notes), tuple(jitters), donors, basis)

    def _jitter(self, rng: np.random.Generator) -> float:
        j = self.cfg.lateral_jitter_m
        return float(np.clip(rng.normal(0.0, j), -2 * j, 2 * j))

    def redraw(self, plan: Plan, k: int, rng: np.random.Generator) -> Plan:
        """`plan` with reference k drawn again: its window (from its pool given the references before
        it), its sideways jitter and its style donor (or basis coefficients); the others kept."""
        window, note = plan.retrieval.draw(k, list(plan.chosen[:k]), rng)
        chosen, notes, jitters = list(plan.chosen), list(plan.notes), list(plan.jitters)
        chosen[k], notes[k], jitters[k] = window, note, self._jitter(rng)
        donors, basis = plan.donors, plan.basis
        if donors is not None:
            donors = tuple(int(i) if j != k else int(style_donors(self.bank, [window], self.cfg.style_donors, rng)[0]) for j, i in enumerate(donors))
        if basis is not None:
            basis = basis.clone()
            basis[k] = self.local.net.sample_coefficients(1, rng, self.cfg.style_concentration)[0]
        return Plan(plan.retrieval, tuple(chosen), tuple(notes), tuple(jitters), donors, basis, plan.kept)

    def checkpoint(self, k: int, composition: Composition) -> int:
        """The frame up to which reference k's draw decides the motion: the end of R_k (the transition
        after it depends on the next reference), or the clip's last frame for the last reference."""
        if k == self.cfg.refs - 1:
            return len(composition.positions) - 1
        return composition.meta["seams"][2 * k + 2] - 1

    def checked(self, plan: Plan, check: ReferenceCheck, rng: np.random.Generator) -> Composition:
        """Each reference in turn drawn up to check.candidates times until the check passes the motion
        up to its checkpoint (the first draw that passes is kept: rejection sampling, so that a clip whose
        plain draw passes is left as it was). When no draw of R_k passes and check.backtracks allows, the
        accepted R_k-1 is given up and drawn again (its end may be what no next draw can follow: every
        draw of the demo's R_2 fell in the transition after the accepted R_1), then R_k afresh. When no
        draw passes and no backtrack is left, the furthest composition judged is kept and the later
        references are not checked (the motion already fails before them)."""
        drawn = plan
        accepted = [plan]  # accepted[k]: the plan with references 0..k-1 accepted (kept)
        record, furthest, backtracks = [], None, check.backtracks
        visits = [0] * self.cfg.refs
        k = 0
        while k < self.cfg.refs:
            base, tries, best = accepted[k], [], None
            plain = visits[k] == 0 and base.chosen[:k] == drawn.chosen[:k]  # (drawn again, R_k is always redrawn)
            visits[k] += 1
            for c in range(check.candidates):
                candidate = base if c == 0 and plain else self.redraw(base, k, rng)
                composition = self.realize(candidate)
                until = self.checkpoint(k, composition)
                verdict = check(composition, until)
                tries.append(int(verdict["frames_tracked"]))
                if best is None or verdict["frames_tracked"] > best[2]["frames_tracked"]:
                    best = (candidate, composition, verdict)
                if verdict["passed"]:
                    break
            if furthest is None or best[2]["frames_tracked"] >= furthest[2]["frames_tracked"]:
                furthest = best
            passed = bool(best[2]["passed"])
            record.append({"reference": k, "until_frame": until, "draws": len(tries), "frames_tracked": tries, "passed": passed})
            if passed:
                spans, frames = self.layout(best[0])
                accepted[k + 1 :] = [replace(best[0], kept=tuple(zip(spans[: k + 1], frames[: k + 1])))]
                k += 1
            elif k > 0 and backtracks > 0:
                backtracks -= 1
                record[-1]["backtrack"] = True
                del accepted[k:]
                k -= 1
            else:
                break
        composition = furthest[1]
        composition.meta["physics_check"] = {
            "candidates": check.candidates,
            "backtracks": check.backtracks,
            "passed": len(record) > 0 and record[-1]["passed"] and record[-1]["reference"] == self.cfg.refs - 1,
            "references": record,
            "verdict": dict(furthest[2]),
        }
        return composition

    def layout(self, plan: Plan) -> tuple[list[tuple[float, float]], list[Frame2D]]:
        """Step 2's placement: each reference's arc span on the path and its ground frame (plan.kept's as
        they are, the others from their draws)."""
        cfg, bank, path = self.cfg, self.bank, self.path
        chosen, kept = list(plan.chosen), plan.kept
        spans_args = (path.length, bank.distance[chosen], self.gaps, self.start.speed_mps, self.end.speed_mps, bank.window, cfg.fps)
        spans = _spans(*spans_args)
        kept_spans = [span for span, _ in kept]
        if spans[: len(kept)] != kept_spans:  # where the kept references are not where these draws put them anyway
            spans = _spans(*spans_args, tuple(kept_spans))  # (when they are, the plain layout, to the bit)
        offset = lateral_offsets(spans, list(plan.jitters), path.length) if cfg.jitter_path == "smooth" else None
        frames = [frame for _, frame in kept]
        for i, (s0, s1), jitter in list(zip(chosen, spans, plan.jitters))[len(kept):]:
            side = path.direction((s0 + s1) / 2)
            if offset is not None:
                a, b = path.at(s0) + offset(s0) * _normal(path.direction(s0)), path.at(s1) + offset(s1) * _normal(path.direction(s1))
            else:
                a, b = path.at(s0) + jitter * _normal(side), path.at(s1) + jitter * _normal(side)
            tau = bank.translation[i]
            chord = b - a
            if np.linalg.norm(tau) > 0.2 and np.linalg.norm(chord) > 0.2:
                yaw = float(np.arctan2(chord[1], chord[0]) - np.arctan2(tau[1], tau[0]))
            else:  # a standing reference keeps facing along the path
                yaw = float(np.arctan2(side[1], side[0]))
            frames.append(Frame2D(a, yaw))
        return spans, frames

    def realize(self, plan: Plan, reached: dict[int, np.ndarray] | None = None) -> Composition:
        """Steps 2-3 for one plan: each reference placed on its span (with its jitter) and re-styled,
        every gap filled, the whole concatenated.

        reached: {k: (5, 21, 3) world frames}: gap k (1..N; gap 0 starts at s_0) filled from these
        frames, the state a performer actually reached at the end of R_k, in place of R_k's own last
        frames; the composition's frames stay the plan's (a closed loop, imitation.perform, splices
        in what was performed). Plan the next piece from this state."""
        reached = checked_contexts(reached, self.cfg.refs)
        cfg, bank, path, local = self.cfg, self.bank, self.path, self.local
        start, end, gaps, n = self.start, self.end, self.gaps, cfg.refs
        chosen = list(plan.chosen)
        spans, frames = self.layout(plan)
        placed_local = np.stack([bank.local[i] for i in chosen])
        contacts = np.stack([bank.contacts[i] for i in chosen])

        # local composition: re-style every reference in one batch
        if local is None:
            coeffs = None
            style_info = ["none (references as recorded)"] * n
        elif self.style_window is not None:
            coeffs = local.style_coefficients(self.style_window[0][None], self.style_window[1][None]).repeat(n, 1)
            style_info = ["given"] * n
        elif cfg.style == "own":
            coeffs = local.style_coefficients(placed_local, contacts)
            style_info = ["own"] * n
        elif cfg.style == "basis":
            coeffs = plan.basis
            style_info = ["basis sample"] * n
        else:
            donors = np.asarray(plan.donors)
            coeffs = local.style_coefficients(bank.local[donors], bank.contacts[donors])
            style_info = [bank.describe(int(k)) for k in donors]
        if local is None:
            restyled = placed_local
        elif cfg.style_transfer == "residual":
            change = local.restyle(placed_local, contacts, coeffs) - local.reconstruct(placed_local, contacts)
            change = low_passed(change, cfg.style_change_sigma_frames)
            restyled = placed_local + (path_kept(change) if cfg.style_keeps_path else change)
        else:
            restyled = local.restyle(placed_local, contacts, coeffs)
        pieces = [f.to_world(p) for f, p in zip(frames, restyled)]

        # Step 3: transitions between consecutive pieces
        befores = [start.context_w] + [reached.get(k, p[-CONTEXT:]) for k, p in enumerate(pieces, start=1)]
        afters = [p[:CONTEXT] for p in pieces] + [end.context_w]
        out = [start.state[None]]
        transitions = []
        for k in range(n + 1):
            if self.transition == COPY_PASTE:
                t = copy_paste_gap(bank, chosen, frames, k, gaps[k], befores[k])
            else:
                t = self.transition.fill(befores[k], afters[k], gaps[k])
            transitions.append(t)
            out.append(t)
            if k < n:
                out.append(pieces[k])
        out.append(end.state[None])
        positions = np.concatenate(out).astype(np.float64)
        seams = np.cumsum([len(piece) for piece in out])[:-1].tolist()  # first frame of every piece after s_0
        own, how = own_state_at_goal(positions, COPY_PASTE if self.transition == COPY_PASTE else self.transition.kind)
        meta = {
            "layout": "s_0 | T_1 | R_1 | ... | R_N | T_N+1 | s_L",
            "references": [
                {**bank.describe(i), "target_m": float(tg), "arc_m": [float(s0), float(s1)], "search": note,
                 "placement": {"origin_xy": [float(v) for v in fr.origin_xy], "yaw_deg": float(np.degrees(fr.yaw))}}
                for i, tg, (s0, s1), note, fr in zip(chosen, plan.retrieval.targets, spans, plan.notes, frames)
            ],
            "styles": style_info,
            "style_coefficients": None if coeffs is None else coeffs.numpy().round(4).tolist(),
            "transition": self.transition if isinstance(self.transition, str) else self.transition.kind,
            "transition_frames": gaps,
            "seams": [int(k) for k in seams],
            "path_length_m": path.length,
            "config": asdict(cfg),
            "seed": self.seed,
            "goal_reach": goal_reach(positions, transitions[-1][-1], end.state, transitions[0][0], start.state),
            "goal_error": goal_error(own, end.state, how),
            "state_context_w": {"before_s0": np.round(start.context_w[:-1], 6).tolist(), "after_sL": np.round(end.context_w[1:], 6).tolist()},
        }
        return Composition(positions, meta)


def checked_contexts(reached: dict[int, np.ndarray] | None, refs: int) -> dict[int, np.ndarray]:
    """Composer.realize's `reached` as float64 arrays; a ConfigError names a gap out of 1..refs or a
    context of the wrong shape or with NaN."""
    out = {}
    for k, ctx in ({} if reached is None else reached).items():
        if not 1 <= k <= refs:
            raise ConfigError(f"reached contexts are for gaps 1..{refs} (each after a reference), got gap {k}")
        ctx = np.asarray(ctx, dtype=np.float64)
        if ctx.shape != (CONTEXT, 21, 3) or not np.all(np.isfinite(ctx)):
            raise ConfigError(f"the reached context of gap {k} must be ({CONTEXT}, 21, 3) finite positions, got shape {list(ctx.shape)}")
        out[k] = ctx
    return out


def compose(
    start: State,
    end: State,
    path: Path2D,
    bank: ReferenceBank,
    local: LocalModel | None,
    transition: Filler | str,
    cfg: ComposeConfig,
    seed: int,
    style_window: tuple[np.ndarray, np.ndarray] | None = None,
    check: ReferenceCheck | None = None,
) -> Composition:
    """Compose s_0 ... s_L along `path` (which runs from s_0's root to s_L's root).

    local: the local composition network, or None to paste the references as they are.
    transition: a gap filler (the global network, a baseline) or "copy-paste" (real
    frames of the neighbouring references' clips with hard cuts).
    check: with it, each reference is drawn again (up to check.candidates times) until the check
    passes the motion up to the end of that reference, an accepted one given up and drawn again (up
    to check.backtracks times in all) when no draw of the next passes (Composer.checked); its record
    is in meta["physics_check"].
    """
    composer = Composer(start, end, path, bank, local, transition, cfg, seed, style_window)
    rng = np.random.default_rng(seed)
    plan = composer.draw(rng)
    if check is None:
        return composer.realize(plan)
    return composer.checked(plan, check, rng)


def copy_paste_gap(bank: ReferenceBank, chosen: list[int], frames: list[Frame2D], k: int, steps: int, before_w: np.ndarray) -> np.ndarray:
    """Real frames for gap k, with hard cuts: the previous reference's clip continued
    past its window, else the next reference's clip before its window, else a hold."""
    T = bank.window
    if k > 0:  # continue the previous reference
        c, s0 = bank.index[chosen[k - 1]]
        clip = bank.ds.clip_positions(c).astype(np.float64)
        if s0 + T + steps <= len(clip):
            own = frame_at(clip, s0)
            return frames[k - 1].to_world(own.to_local(clip[s0 + T : s0 + T + steps]))
    if k < len(chosen):  # lead into the next reference
        c, s0 = bank.index[chosen[k]]
        clip = bank.ds.clip_positions(c).astype(np.float64)
        if s0 - steps >= 0:
            own = frame_at(clip, s0)
            return frames[k].to_world(own.to_local(clip[s0 - steps : s0]))
    return np.repeat(before_w[-1:], steps, axis=0)


#: Transitions that interpolate onto the frame after the gap: their own state at that frame is it, by construction.
INTERPOLATING = ("linear", "slerp")


def goal_error(own_at_l: np.ndarray | None, s_l: np.ndarray, how: str) -> dict:
    """docs/DESIGN.md's goal error: the state the method itself produced at the time of s_L (`own_at_l`,
    (21, 3) world) against s_L, before the layout, a seam step or a clean-up puts s_L in place: root
    position (ground plane, mm), mean joint (mm) and heading (deg) errors, and `how` that state was
    found. None for `own_at_l`: the method lands on s_L by construction; the errors are then None."""
    if own_at_l is None:
        return {"root_mm": None, "joints_mm": None, "heading_deg": None, "how": how, "by_construction": True}
    return {**state_errors(own_at_l, s_l), "how": how, "by_construction": False}


def state_errors(a: np.ndarray, b: np.ndarray) -> dict:
    """Two (21, 3) world states apart: root position on the ground (mm), mean joint (mm) and heading (deg)."""
    return {
        "root_mm": float(np.linalg.norm(root_xy(a) - root_xy(b)) * 1000),
        "joints_mm": float(np.linalg.norm(a - b, axis=-1).mean() * 1000),
        "heading_deg": float(np.degrees(np.abs(wrap_angle(heading_angle(a) - heading_angle(b))))),
    }


def own_state_at_goal(positions: np.ndarray, transition_kind: str) -> tuple[np.ndarray | None, str]:
    """A composition's own state at s_L's time (its last frame is s_L, laid in place): the last two
    generated frames before it extrapolated one frame at their velocity, so a method that arrives at
    s_L's pose and place in step lands on it (a walk's one-frame step, ~45 mm, is not an error); None for
    an interpolating transition (INTERPOLATING), whose extrapolation is s_L by construction."""
    if transition_kind in INTERPOLATING:
        return None, f"{transition_kind} interpolates onto s_L: it reaches it by construction"
    return 2.0 * positions[-2] - positions[-3], "the last two generated frames before s_L, extrapolated one frame"


def goal_reach(positions: np.ndarray, last_generated: np.ndarray, s_l: np.ndarray, first_generated: np.ndarray, s_0: np.ndarray) -> dict:
    """The seam steps at the fixed states: root position (mm), mean joint (mm) and heading (deg)
    differences between the generated frame next to s_L (and s_0) and that state, next to the
    sequence's typical frame-to-frame joint motion. A step, not the goal error (goal_error): one frame
    of walking is ~45 mm however well the state is reached."""
    step = np.linalg.norm(np.diff(positions, axis=0), axis=-1).mean(axis=1)
    return {"end": state_errors(last_generated, s_l), "start": state_errors(first_generated, s_0),
            "median_frame_step_mm": float(np.median(step) * 1000)}
