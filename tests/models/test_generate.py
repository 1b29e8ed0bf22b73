"""Generation with the shipped default weights, on the real Bandai bank."""

import shutil

import numpy as np
import pytest

from cosmo.data.clip import load_clip
from cosmo.data.dataset import load_dataset
from cosmo.generate import main
from cosmo.models.features import root_xy

START = "dataset-2_walk_normal_004:30"
END = "dataset-2_walk_active_004:60"


def gen(data, models, out, *extra):
    return main(["--data", str(data), "--models", str(models), "--start", START, "--end", END, "--out", str(out), *extra])


@pytest.fixture(scope="module")
def two_seeds(bandai_dataset_path, models_dir, tmp_path_factory):
    d = tmp_path_factory.mktemp("gen")
    outs = []
    for name, seed in (("a", 0), ("b", 0), ("c", 1)):
        assert gen(bandai_dataset_path, models_dir, d / f"{name}.npz", "--seed", str(seed)) == 0
        outs.append(load_clip(d / f"{name}.npz"))
    return outs


@pytest.mark.slow
def test_480_frames_from_s0_to_sL(two_seeds, bandai_dataset_path):
    a = two_seeds[0]
    assert a.n_frames == 480 and a.method == "cosmo" and a.fps == 30.0
    ds = load_dataset(bandai_dataset_path)
    s0 = ds.clip_positions(ds.clip_index(START.split(":")[0]))[30]
    np.testing.assert_allclose(a.positions[0], s0, atol=1e-5)  # starts at s_0, in place
    end_pose = ds.clip_positions(ds.clip_index(END.split(":")[0]))[60]
    # ends at s_L's pose, placed by the end offset: compare each in its own ground frame
    from cosmo.models.features import frame_at

    last = a.positions[-1:].astype(np.float64)
    ref = end_pose[None].astype(np.float64)
    np.testing.assert_allclose(frame_at(last).to_local(last), frame_at(ref).to_local(ref), atol=1e-4)
    meta = a.meta
    assert len(meta["references"]) == 3 and all(r["clip"] for r in meta["references"])
    assert sum(meta["transition_frames"]) + 3 * 120 + 2 == 480
    assert meta["seed"] == 0 and "sha256" in meta["models"]["local"]
    assert meta["seconds"] > 0  # recorded; speed is the benchmarks' business, not a test's


def test_references_come_from_the_held_out_bank(two_seeds, bandai_dataset_path):
    ds = load_dataset(bandai_dataset_path)
    for r in two_seeds[0].meta["references"]:
        assert ds.split[ds.clip_index(r["clip"])] == "ref"


def test_fixed_seed_is_deterministic_and_seeds_differ(two_seeds):
    a, b, c = two_seeds
    np.testing.assert_array_equal(a.positions, b.positions)
    assert a.meta["references"] == b.meta["references"]
    assert not np.allclose(a.positions, c.positions)
    assert [r["clip"] for r in a.meta["references"]] != [r["clip"] for r in c.meta["references"]] or a.meta["styles"] != c.meta["styles"]


def planted_slide_mm(clip) -> float:
    """Mean horizontal slide (mm/frame) of a foot's slower joint (ankle or toe) over the frame
    pairs the clip labels as that foot's contact: what a planted foot should not do."""
    from cosmo.data.skeletons import FOOT_JOINTS

    p = clip.positions.astype(np.float64)
    slides = []
    for side, joints in enumerate(FOOT_JOINTS.values()):
        on = clip.contacts[1:, side] & clip.contacts[:-1, side]
        d = np.linalg.norm(np.diff(p[:, list(joints), :2], axis=0), axis=-1).min(axis=1)
        slides.append(d[on].mean() * 1e3)
    return float(max(slides))


def bone_range_mm(clip) -> float:
    """Largest change of any bone's length within the clip (mm)."""
    from cosmo.cleanup.bones import bone_lengths

    lengths = bone_lengths(clip.positions.astype(np.float64))[:, 1:]
    return float(np.ptp(lengths, axis=0).max() * 1e3)


@pytest.mark.slow
def test_the_improved_variant_keeps_bones_and_planted_feet(two_seeds, bandai_dataset_path, models_dir, tmp_path):
    improved = two_seeds[0]
    assert improved.meta["variant"] == "improved" and improved.meta["cleanup"]["config"]["feet"] is True
    assert bone_range_mm(improved) < 5.0
    assert planted_slide_mm(improved) < 5.0
    # the paper's generator, same seed: bones stretch and planted feet slide (the check can fail)
    assert gen(bandai_dataset_path, models_dir, tmp_path / "paper.npz", "--variant", "paper") == 0
    paper = load_clip(tmp_path / "paper.npz")
    assert paper.meta["variant"] == "paper" and "cleanup" not in paper.meta
    assert bone_range_mm(paper) > 20.0 and planted_slide_mm(paper) > 5.0
    np.testing.assert_array_equal(paper.positions[[0, -1]], improved.positions[[0, -1]])  # same s_0 and s_L
    # parts can be switched off one by one, and the clip says which ran
    assert gen(bandai_dataset_path, models_dir, tmp_path / "nofeet.npz", "--no-cleanup", "feet") == 0
    cfg = load_clip(tmp_path / "nofeet.npz").meta["cleanup"]["config"]
    assert cfg["feet"] is False and cfg["bones"] is True and cfg["smooth"] is True
    # a rival runs as published unless asked
    assert gen(bandai_dataset_path, models_dir, tmp_path / "lin.npz", "--method", "linear") == 0
    assert load_clip(tmp_path / "lin.npz").meta["variant"] == "paper"


def test_transitions_meet_the_goal(two_seeds, bandai_dataset_path):
    ds = load_dataset(bandai_dataset_path)
    name, frame = END.split(":")
    recorded = ds.clip_positions(ds.clip_index(name))[int(frame)].astype(np.float64)
    for clip in (two_seeds[0], two_seeds[2]):
        p = clip.positions.astype(np.float64)
        # the last frame is the recorded end state, moved rigidly (every joint as far from the pelvis as recorded)
        np.testing.assert_allclose(np.linalg.norm(p[-1] - p[-1, 0], axis=-1), np.linalg.norm(recorded - recorded[0], axis=-1), atol=1e-5)
        # and the generated motion walks into it: the step into s_L is no longer than two typical frame steps
        step = np.linalg.norm(np.diff(p, axis=0), axis=-1).mean(axis=1)
        assert step[-1] < 2.0 * np.median(step), (step[-1], np.median(step))


@pytest.mark.slow
def test_route_mode_over_1500_frames(bandai_dataset_path, models_dir, tmp_path):
    out = tmp_path / "r.npz"
    assert main(["--data", str(bandai_dataset_path), "--models", str(models_dir), "--start", START,
                 "--route", "R", "--route-height-m", "16", "--out", str(out)]) == 0
    clip = load_clip(out)
    assert clip.n_frames > 1500
    # the root path follows the route: the character passes every waypoint within 2 m, and within 0.6 m
    # on average (measured 0.31-0.43 m over seeds 0-1 with and without gait-phase retrieval; the worst
    # waypoint 1.1-1.8 m: references are placed with a sideways jitter and walk their own curves)
    from cosmo.models.features import frame_at
    from cosmo.routes import letter_route

    s0 = frame_at(clip.positions[:1].astype(np.float64))
    route = letter_route("R", 16.0)
    route_w = s0.to_world(np.concatenate([route, np.zeros((len(route), 1))], 1))[:, :2]
    xy = root_xy(clip.positions.astype(np.float64))
    misses = np.array([np.min(np.linalg.norm(xy - p, axis=1)) for p in route_w])
    assert misses.max() < 2.0 and misses.mean() < 0.6, misses.round(2)


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--start", "dataset-2_walk_normal_999:10"], "no clip named 'dataset-2_walk_normal_999'"),
        (["--start", "dataset-2_walk_normal_004:2"], "out of range for a start state"),
        (["--end", "dataset-2_walk_active_004:100000"], "out of range for an end state"),
        (["--end-offset-m", "400,0"], "cannot be covered"),
        (["--start", "nocolon"], "a state is CLIP:FRAME"),
        (["--variant", "paper", "--no-cleanup", "feet"], "--no-cleanup needs --variant improved"),
        # beyond the longest gap the network was trained on (40): 45-frame fills perform 6 % of their
        # starts in physics against 36 % at 30 (experiments/results/transition_length.md)
        (["--transition", "45"], "up to 45 frames, beyond the global network's longest trained gap of 40; use a --length of at most 522"),
        (["--length", "600"], "up to 60 frames, beyond the global network's longest trained gap of 40"),
    ],
)
@pytest.mark.slow
def test_bad_generation_inputs(bandai_dataset_path, models_dir, tmp_path, capsys, extra, message):
    args = ["--data", str(bandai_dataset_path), "--models", str(models_dir), "--start", START, "--end", END,
            "--out", str(tmp_path / "x.npz"), *extra]
    assert main(args) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "x.npz").exists()


@pytest.mark.slow
def test_corrupt_checkpoint(bandai_dataset_path, models_dir, tmp_path, capsys):
    bad = tmp_path / "models"
    shutil.copytree(models_dir / "local", bad / "local", ignore=shutil.ignore_patterns("checkpoint.pt"))
    (bad / "global").mkdir()
    (bad / "global" / "model.pt").write_bytes(b"\x00not a checkpoint" * 10)
    assert gen(bandai_dataset_path, bad, tmp_path / "x.npz") == 2
    assert "not a readable model file" in capsys.readouterr().err


@pytest.mark.slow
def test_start_and_end_states_are_held_out(bandai_dataset_path):
    ds = load_dataset(bandai_dataset_path)
    for spec in (START, END):
        assert ds.split[ds.clip_index(spec.split(":")[0])] == "ref"


@pytest.mark.slow
def test_style_from_a_clip(bandai_dataset_path, models_dir, tmp_path):
    out = tmp_path / "s.npz"
    assert gen(bandai_dataset_path, models_dir, out, "--style-from", "dataset-2_walk_elderly_003") == 0
    clip = load_clip(out)
    assert clip.meta["styles"] == ["given"] * 3 and clip.meta["style_from"] == "dataset-2_walk_elderly_003"
    coeffs = np.array(clip.meta["style_coefficients"])
    np.testing.assert_allclose(coeffs, coeffs[:1].repeat(3, 0))


@pytest.mark.slow
def test_the_shipped_bank_generates_without_any_mocap(two_seeds, models_dir, tmp_path):
    """models/bank/bank.npz is the D_R of the Bandai build: no --data gives the very same motion."""
    out = tmp_path / "nomocap.npz"
    assert main(["--models", str(models_dir), "--start", START, "--end", END, "--out", str(out)]) == 0
    clip = load_clip(out)
    assert clip.meta["dataset"].endswith("bank/bank.npz")
    np.testing.assert_array_equal(clip.positions, two_seeds[0].positions)
    bank = load_dataset(models_dir / "bank" / "bank.npz")
    assert set(bank.split) == {"ref"} and bank.n_clips > 50
    assert (models_dir / "bank" / "bank.npz").stat().st_size < 8e6


@pytest.mark.slow
def test_residual_style_transfer_keeps_the_recorded_motion(bandai_dataset_path, models_dir):
    """The improved variant re-styles a reference by the style's change alone: in its own style a
    reference comes out as recorded (as smooth as mocap), and in a bank style it jitters far less
    than the network's decode (the paper's style transfer) of the same reference."""
    from benchmarks.lib.generation_metrics import jerk_mm
    from cosmo.generate import CLEANUP_PARTS, GenerateConfig, generate

    def composed(variant, style="bank"):
        return generate(GenerateConfig(start=START, end=END, data=bandai_dataset_path, models=models_dir, variant=variant,
                                       style=style, no_cleanup=CLEANUP_PARTS if variant == "improved" else (),
                                       phase_match=0, heading_tolerance_deg=0.0))  # (the paper's retrieval for both: the same references

    paper, residual, own = composed("paper"), composed("improved"), composed("improved", "own")
    assert paper.meta["config"]["style_transfer"] == "decode" and residual.meta["config"]["style_transfer"] == "residual"
    assert paper.meta["references"] == residual.meta["references"]  # the same layout and references
    a, b = paper.meta["seams"][1:3]  # R_1
    jerk = {name: float(jerk_mm(c.positions[a:b].astype(np.float64)).mean()) for name, c in
            (("paper", paper), ("residual", residual), ("own", own))}
    assert jerk["own"] < 6.0, jerk  # mocap's own jerk is about 4 mm/frame^3
    assert jerk["residual"] < 0.7 * jerk["paper"], jerk
    from cosmo.generate import IMPROVED_STYLE_CHANGE_SIGMA_FRAMES

    assert residual.meta["config"]["style_change_sigma_frames"] == IMPROVED_STYLE_CHANGE_SIGMA_FRAMES > 0
    assert paper.meta["config"]["style_change_sigma_frames"] == 0.0
    assert residual.meta["config"]["style_keeps_path"] is True and paper.meta["config"]["style_keeps_path"] is False


def test_a_path_kept_style_change_moves_the_body_about_the_recorded_path() -> None:
    from cosmo.compose import path_kept

    rng = np.random.default_rng(4)
    change = rng.normal(0.0, 0.02, (2, 60, 21, 3))
    out = path_kept(change)
    root_xy = out[:, :, 0, :2]
    np.testing.assert_allclose(root_xy, np.broadcast_to(change[:, :, 0, :2].mean(axis=1, keepdims=True), root_xy.shape), atol=1e-12)
    # the pose's change about the pelvis and every vertical change stay
    np.testing.assert_allclose(out - out[:, :, :1], change - change[:, :, :1], atol=1e-12)
    np.testing.assert_array_equal(out[..., 2], change[..., 2])


def test_the_style_change_is_low_passed_not_dropped() -> None:
    """The improved variant's style change keeps its slow part (posture, timing) and loses its
    frame-to-frame part (the network's jitter)."""
    from cosmo.compose import ComposeConfig, low_passed

    t = np.arange(120, dtype=np.float64)
    slow = 0.03 * np.sin(2 * np.pi * t / 60.0)  # a 2 s sway: style
    jitter = 0.01 * (-1.0) ** t  # frame-to-frame: noise
    change = np.broadcast_to((slow + jitter)[None, :, None, None], (2, 120, 21, 3)).copy()
    out = low_passed(change, 3.0)
    np.testing.assert_allclose(out[0, 10:-10, 0, 0], slow[10:-10], atol=2e-3)  # the sway kept (within 2 mm)...
    assert np.abs(np.diff(out[0, :, 0, 0], 2)).max() < 0.05 * np.abs(np.diff(change[0, :, 0, 0], 2)).max()  # ...the jitter gone
    assert low_passed(change, 0.0) is change
    with pytest.raises(ValueError, match="style_change_sigma_frames"):
        ComposeConfig(style_change_sigma_frames=-1.0)


@pytest.mark.slow
def test_retrieval_by_heading_places_references_facing_along_the_path(bandai_dataset_path, models_dir):
    """--heading-tolerance-deg: every reference starts and ends facing within the tolerance of the
    (straight) path; by length alone (0) some do not (the bank holds turns)."""
    from cosmo.cleanup.trunk import hip_heading
    from cosmo.generate import GenerateConfig, generate

    worst = {}
    for tol in (0.0, 20.0):
        mismatch = []
        for seed in range(4):
            clip = generate(GenerateConfig(start=START, end=END, data=bandai_dataset_path, models=models_dir, seed=seed,
                                           heading_tolerance_deg=tol, no_cleanup=("warp",)))
            assert clip.meta["config"]["heading_tolerance_deg"] == (tol or None)  # the resolved setting: None, by length alone
            p = clip.positions.astype(np.float64)
            path = np.arctan2(*(p[-1, 0, :2] - p[0, 0, :2])[::-1])
            seams = clip.meta["seams"]
            ends = [f for a, b in zip(seams[1::2], seams[2::2]) for f in (a, b - 1)]  # each reference's first and last frame
            mismatch.extend(np.degrees(np.abs(np.angle(np.exp(1j * (hip_heading(p[ends]) - path))))))
        worst[tol] = max(mismatch)
    assert worst[20.0] < 20.0 + 15.0  # the tolerance, plus the gait's and the style change's sway
    assert worst[0.0] > worst[20.0] + 10.0


def test_the_improved_variant_retrieves_by_heading_by_default_and_the_paper_variant_does_not() -> None:
    from cosmo.errors import ConfigError
    from cosmo.generate import IMPROVED_HEADING_TOLERANCE_DEG, resolve_heading_tolerance

    assert resolve_heading_tolerance(None, improved=True) == IMPROVED_HEADING_TOLERANCE_DEG
    assert resolve_heading_tolerance(None, improved=False) is None
    assert resolve_heading_tolerance(0.0, improved=True) is None and resolve_heading_tolerance(12.0, improved=False) == 12.0
    with pytest.raises(ConfigError, match="--heading-tolerance-deg must be >= 0.*got -5"):
        resolve_heading_tolerance(-5.0, improved=True)


@pytest.mark.slow
def test_the_improved_variant_retrieves_by_gait_phase_and_the_paper_variant_does_not(bandai_dataset_path, models_dir):
    """The default (improved) draws each reference among the 3 best phase matches to the recorded
    take before its gap: its first reference's phase is nearer that take's continuation than by
    length alone (--phase-match 0), which the paper variant keeps."""
    from cosmo.compose import ComposeConfig
    from cosmo.data.dataset import load_dataset
    from cosmo.gait_phase import continuation, phase_cost
    from cosmo.generate import GenerateConfig, generate, parse_state

    ds = load_dataset(bandai_dataset_path)
    start = parse_state(ds, START, is_start=True)
    costs = {}
    for label, extra in (("default", {}), ("off", {"phase_match": 0})):
        costs[label] = []
        for seed in range(3):
            clip = generate(GenerateConfig(start=START, end=END, data=bandai_dataset_path, models=models_dir, seed=seed, **extra))
            meta = clip.meta
            assert meta["config"]["phase_match"] == (3 if label == "default" else None)
            assert ("gait phase matched" in meta["references"][0]["search"]) == (label == "default")
            ref = meta["references"][0]
            recorded = ds.clip_positions(ds.clip_index(ref["clip"])).astype(np.float64)
            first = recorded[ref["start_frame"] : ref["start_frame"] + 2]
            costs[label].append(phase_cost(first[None], continuation(start.beyond_w, meta["transition_frames"][0]), 30.0)[0])
    assert np.mean(costs["default"]) < np.mean(costs["off"])
    paper = generate(GenerateConfig(start=START, end=END, data=bandai_dataset_path, models=models_dir, variant="paper"))
    assert paper.meta["config"]["phase_match"] is None
    with pytest.raises(ValueError, match="phase-match must be >= 0"):
        generate(GenerateConfig(start=START, end=END, data=bandai_dataset_path, models=models_dir, phase_match=-1))
    assert ComposeConfig().phase_match is None  # the composition itself defaults to the paper's retrieval


@pytest.mark.slow
def test_foot_min_swing_reaches_the_clean_up_and_needs_the_improved_variant(bandai_dataset_path, models_dir):
    from cosmo.generate import GenerateConfig, cleanup_config, generate

    assert cleanup_config("improved", []).min_swing_s == 0.2
    assert cleanup_config("improved", [], 0.0).min_swing_s == 0.0
    with pytest.raises(ValueError, match="--foot-min-swing-s needs --variant improved"):
        cleanup_config("paper", [], 0.1)
    clip = generate(GenerateConfig(start=START, end=END, data=bandai_dataset_path, models=models_dir, foot_min_swing_s=0.0))
    assert clip.meta["cleanup"]["config"]["min_swing_s"] == 0.0


@pytest.mark.slow
def test_content_restricts_retrieval_and_names_a_bad_content(bandai_dataset_path, models_dir):
    from cosmo.data.errors import MotionDataError
    from cosmo.generate import GenerateConfig, generate

    walks = "walk,walk-turn-left,walk-turn-right"
    drawn = set()
    for seed in range(4):
        clip = generate(GenerateConfig(start=START, end=END, data=bandai_dataset_path, models=models_dir, seed=seed, content=walks))
        assert clip.meta["content"] == walks
        drawn |= {r["content"] for r in clip.meta["references"]}
    assert drawn <= set(walks.split(",")) and drawn
    only_walk = generate(GenerateConfig(start=START, end=END, data=bandai_dataset_path, models=models_dir, content="walk"))
    assert {r["content"] for r in only_walk.meta["references"]} == {"walk"}
    with pytest.raises(MotionDataError, match=r"unknown reference content\(s\) \['wakl'\]; the bank has \[.*'walk'"):
        generate(GenerateConfig(start=START, end=END, data=bandai_dataset_path, models=models_dir, content="walk,wakl"))
    with pytest.raises(ValueError, match="the vae retrieves none"):
        generate(GenerateConfig(start=START, end=END, data=bandai_dataset_path, models=models_dir, method="vae", content="walk"))


def sideways_speed_in_transitions(clip) -> float:
    """The largest sideways speed (m/s, across the pelvis' heading, both smoothed over about a
    step) over the clip's transitions."""
    from scipy.ndimage import gaussian_filter1d

    from cosmo.cleanup.trunk import hip_heading

    p = clip.positions.astype(np.float64)
    heading = gaussian_filter1d(np.unwrap(hip_heading(p)), 8.0)
    v = np.gradient(gaussian_filter1d(p[:, 0, :2], 8.0, axis=0), axis=0) * clip.fps
    side = -np.sin(heading) * v[:, 0] + np.cos(heading) * v[:, 1]
    seams = clip.meta["seams"]
    return max(float(np.abs(side[a:b]).max()) for a, b in zip(seams[0::2], seams[1::2]))


@pytest.mark.slow
def test_a_bent_path_makes_the_transitions_sidestep_less(bandai_dataset_path, models_dir):
    """--jitter-path smooth bends the path through the references' sideways draws; shifting each
    reference by its own draw (the paper's 'offset', the default) leaves the transitions to sidestep
    the difference. Same seeds, same references; the transitions' sideways speed is lower."""
    from cosmo.generate import GenerateConfig, generate

    speeds = {}
    for mode in ("offset", "smooth"):
        speeds[mode] = []
        for seed in range(4):
            clip = generate(GenerateConfig(start=START, end=END, data=bandai_dataset_path, models=models_dir, seed=seed, jitter_path=mode))
            assert clip.meta["config"]["jitter_path"] == mode
            speeds[mode].append(sideways_speed_in_transitions(clip))
            refs = [(r["clip"], r["start_frame"]) for r in clip.meta["references"]]
            if mode == "offset":
                speeds.setdefault("refs", []).append(refs)
            else:
                assert refs == speeds["refs"][seed]  # the same retrieval: only the placement differs
    assert np.mean(speeds["smooth"]) < 0.8 * np.mean(speeds["offset"])
    default = generate(GenerateConfig(start=START, end=END, data=bandai_dataset_path, models=models_dir))
    assert default.meta["config"]["jitter_path"] == "offset"  # the tracker fell no less on the bent path (jitter_path.md)


@pytest.mark.slow
def test_style_donors_of_the_same_content(bandai_dataset_path, models_dir):
    """--style-donors same-content: every reference takes its style from a window of its own content;
    the default draws from the whole bank (seed 0 gives a walk the style of raising both hands)."""
    from cosmo.compose import ComposeConfig
    from cosmo.generate import GenerateConfig, generate

    for seed in range(3):
        clip = generate(GenerateConfig(start=START, end=END, data=bandai_dataset_path, models=models_dir, seed=seed,
                                       style_donors="same-content"))
        assert clip.meta["config"]["style_donors"] == "same-content"
        assert [s["content"] for s in clip.meta["styles"]] == [r["content"] for r in clip.meta["references"]]
    paper = generate(GenerateConfig(start=START, end=END, data=bandai_dataset_path, models=models_dir, seed=0))
    assert paper.meta["config"]["style_donors"] == "any"
    assert [s["content"] for s in paper.meta["styles"]] != [r["content"] for r in paper.meta["references"]]
    with pytest.raises(ValueError, match=r"style_donors must be one of \('any', 'same-content'\), got 'same'"):
        ComposeConfig(style_donors="same")
