"""COSMO against its rivals on held-out real motion (issue: Baselines, paper section 4).

    python benchmarks/generation_quality.py [--quick] [--data data/bandai2.npz] [--out benchmarks/results]

Sections (all in one run, one machine):
  1. diversity against the fraction of training data (10/30/50/100 %) for COSMO, VAE
     and GAN: the paper's averaged joint std, and APD over K samples sharing s_0, s_L;
  2. transition error on held-out D_R gaps of P = 40: COSMO vs Baseline1-3 vs
     linear / SLERP / zero-velocity: mean joint error (mm), L2P, NPSS;
  3. non-linearity: right-foot height over a COSMO transition with the second clip
     rotated by 0, 45, 90, 135, 180 degrees (plot);
  4. style space: t-SNE of style features of D_T against D_R (plot);
  5. kinematic plausibility of whole generated sequences (480 frames, 3 references;
     the same s_0, s_L and seeds for every method): foot skate, skating ratio,
     penetration, float, goal reach, seam jerk, with held-out mocap as the reference row.
Trained models are cached under runs/generation_quality/ (keyed by their resolved training config);
the shipped COSMO weights are used as they are.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import shutil
import time
from pathlib import Path

import numpy as np
import torch
from matplotlib.figure import Figure

from benchmarks.common import REPO, RESULTS, header, write_results
from benchmarks.generation_metrics import apd, diversity_std, jerk_mm, junctions_of, l2p, npss, seam_jerk
from cosmo.data.dataset import MotionDataset, load_dataset
from cosmo.data.skeletons import JOINT_INDEX
from cosmo.dataclass_cli import from_dict
from cosmo.generate import GenerateConfig
from cosmo.generate import generate as generate_clip
from cosmo.models.baselines.classical import ClassicalFill
from cosmo.models.batches import window_arrays
from cosmo.models.features import frame_at
from cosmo.models.loaded import LocalModel, TransitionNet
from cosmo.models.transition import CONTEXT
from cosmo.train import TrainRun, settings, train_network
from cosmo.training.config import TrainConfig
from cosmo.training.local_task import LocalTrainConfig
from cosmo.training.recurrent_task import RecurrentTrainConfig
from cosmo.training.transition_task import BASELINE_SWITCHES, TransitionTrainConfig, baseline_options
from sim.metrics.kinematic import joint_metrics

START = "dataset-2_walk_normal_004:30"
END = "dataset-2_walk_active_004:60"
FRACTIONS = (0.1, 0.3, 0.5, 1.0)
TRANSITION_METHODS = ("cosmo", "baseline1", "baseline2", "baseline3")
PLAUSIBILITY_METHODS = ("cosmo", "vae", "gan", "baseline1", "baseline2", "baseline3", "copy-paste", "linear", "slerp", "zero-velocity")


@dataclasses.dataclass(frozen=True)
class Budget:
    """How much training and sampling a run does."""

    local_epochs: int
    """Epochs of the local network at 100 % of the data (diversity study; scaled by 1 / fraction)."""
    recurrent_epochs: int
    """Epochs of the VAE and GAN at 100 % of the data (scaled by 1 / fraction)."""
    transition_epochs: int
    """Epochs of Baseline1-3; 0 = the shipped COSMO global model's own (its config.json)."""
    max_steps: int
    """Cap on optimisation steps per training (0 = none; the quick run's smoke budget)."""
    samples: int
    """Generated sequences per method (seeds 0..samples-1)."""
    fractions: tuple[float, ...]
    """Fractions of the training data in the diversity study."""
    tsne_points: int
    """Style windows per split in the t-SNE."""
    gap_stride: int
    """Frames between the held-out transition gaps."""


FULL = Budget(local_epochs=10, recurrent_epochs=10, transition_epochs=0, max_steps=0, samples=10, fractions=FRACTIONS, tsne_points=1500, gap_stride=20)
QUICK = Budget(local_epochs=1, recurrent_epochs=1, transition_epochs=1, max_steps=15, samples=3, fractions=(0.3, 1.0), tsne_points=200, gap_stride=60)
#: Settings of the shipped COSMO global model (its config.json) that the Baseline1-3 runs copy.
TRANSITION_SETTINGS = ("epochs", "lr", "beta1", "beta2", "batch_size", "stride", "mirror", "seed", "gap", "gap_min",
                       "feature_dim", "hidden", "coefficient", "train_split", "data_fraction")  # fmt: skip


def transition_rival(shipped_global: Path, data: Path, name: str, budget: Budget) -> TrainRun:
    """The training of global-composition rival `name` (a BASELINE_SWITCHES key) with the shipped
    COSMO model's own training settings (its config.json); budget.transition_epochs > 0 overrides
    the epochs (the quick run)."""
    config = json.loads((shipped_global / "config.json").read_text())
    shipped = {k: config[k] for k in TRANSITION_SETTINGS if k in config}
    train_fields = {f.name for f in dataclasses.fields(TrainConfig)}
    train = from_dict(TrainConfig, {k: v for k, v in shipped.items() if k in train_fields})
    arch = from_dict(TransitionTrainConfig, {k: v for k, v in shipped.items() if k not in train_fields})
    train = dataclasses.replace(train, data=data, max_steps=budget.max_steps, epochs=budget.transition_epochs or train.epochs)
    return TrainRun("global", train, baseline_options(name, arch))


def cache_key(run: TrainRun) -> str:
    """12 hex digits of the hash of what `run` trains (its network and resolved settings)."""
    return hashlib.sha256(json.dumps({"network": run.network, **settings(run)}, sort_keys=True).encode()).hexdigest()[:12]


def earlier_run(cache: Path, name: str, run: TrainRun) -> Path | None:
    """A finished run folder <name>-* in `cache` whose config.json records what `run` trains,
    whatever its key: the runs cached under their command line's hash before the cache keyed
    resolved configs stay valid. A setting the recorded config.json predates counts as equal when
    `run` leaves it at its default; `kind` is then the model file's."""
    wanted = settings(run)
    defaults = settings(TrainRun(run.network, TrainConfig(), type(run.arch)()))
    for folder in sorted(cache.glob(f"{name}-*")):
        model, config = folder / "model.pt", folder / "config.json"
        if not model.is_file() or not config.is_file():
            continue
        recorded = json.loads(config.read_text())
        if "kind" in wanted and "kind" not in recorded:
            recorded["kind"] = torch.load(model, map_location="cpu", weights_only=True)["kind"]
        if all(recorded[k] == v if k in recorded else v == defaults[k] for k, v in wanted.items()):
            return folder
    return None


def train_cached(cache: Path, run: TrainRun, name: str) -> Path:
    """Train once per resolved config (cache_key) into the folder <name>-<key> of `cache`, unless an
    earlier run trained the same (earlier_run); returns the model file."""
    out = cache / f"{name}-{cache_key(run)}"
    if not (out / "model.pt").is_file():
        earlier = earlier_run(cache, name, run)
        if earlier is not None:
            return earlier / "model.pt"
        print(f"[train] {run.network} {name} {settings(run)}")
        train_network(dataclasses.replace(run, train=dataclasses.replace(run.train, out=out, progress=False)))
    return out / "model.pt"


def models_folder(cache: Path, name: str, files: dict[str, Path]) -> Path:
    """A --models folder <cache>/models/<name> for cosmo.generate with the given <method>/model.pt files."""
    folder = cache / "models" / name
    for method, f in files.items():
        (folder / method).mkdir(parents=True, exist_ok=True)
        shutil.copyfile(f, folder / method / "model.pt")
        (folder / method / "source.json").write_text(json.dumps({"run": str(Path(f).resolve().parent)}) + "\n")
    return folder


def generate(data: Path, models: Path, method: str, seed: int, variant: str | None = None) -> dict:
    """One sequence between START and END (cosmo.generate.generate; the method's default variant unless given)."""
    c = generate_clip(GenerateConfig(start=START, end=END, data=data, models=models, method=method, seed=seed, variant=variant))
    return {"positions": c.positions.astype(np.float64), "meta": c.meta}


def fraction_dataset(ds: MotionDataset, fraction: float, path: Path) -> Path:
    """The dataset with only a seeded `fraction` of each split's clips (D_T and D_R alike)."""
    rng = np.random.default_rng(0)
    keep = np.zeros(ds.n_clips, bool)
    for split in ("train", "ref"):
        idx = ds.indices(split)
        keep[rng.choice(idx, size=max(1, int(round(fraction * len(idx)))), replace=False)] = True
    for spec in (START, END):  # the shared states stay available
        keep[ds.clip_index(spec.split(":")[0])] = True
    idx = np.flatnonzero(keep)
    lengths = ds.clip_lengths()[idx]
    frames = np.concatenate([np.arange(ds.clip_starts[i], ds.clip_starts[i + 1]) for i in idx])
    sub = MotionDataset(ds.positions[frames], ds.contacts[frames], np.concatenate([[0], np.cumsum(lengths)]),
                        ds.names[idx], ds.content[idx], ds.style[idx], ds.split[idx], ds.fps,
                        {**ds.meta, "clips": [ds.meta["clips"][i] for i in idx], "fraction": fraction})  # fmt: skip
    return sub.save(path)


# -- 1. diversity ------------------------------------------------------------------------
def fraction_models(cache: Path, ds: MotionDataset, f: float, budget: Budget) -> tuple[Path, Path, Path, Path]:
    """(dataset, local, VAE, GAN model files) trained (cached) on a fraction `f` of the data, with
    the same number of optimisation steps at every fraction (epochs scaled by 1 / f)."""
    fdata = fraction_dataset(ds, f, cache / f"data_{int(f * 100)}.npz")
    base = TrainConfig(data=fdata, max_steps=budget.max_steps)
    local_epochs = int(np.ceil(budget.local_epochs / f))
    recurrent = dataclasses.replace(base, epochs=int(np.ceil(budget.recurrent_epochs / f)), train_split="all", batch_size=64)
    local = train_cached(cache, TrainRun("local", dataclasses.replace(base, epochs=local_epochs), LocalTrainConfig()), f"local_{int(f * 100)}")
    vae = train_cached(cache, TrainRun("vae", recurrent, RecurrentTrainConfig()), f"vae_{int(f * 100)}")
    gan = train_cached(cache, TrainRun("gan", dataclasses.replace(recurrent, lr=5e-5), RecurrentTrainConfig()), f"gan_{int(f * 100)}")
    return fdata, local, vae, gan


def transition_rivals(cache: Path, data: Path, shipped: Path, budget: Budget) -> dict[str, Path]:
    """Baseline1-3 model files, trained (cached) with the shipped COSMO model's settings."""
    return {name: train_cached(cache, transition_rival(shipped / "global", data, name, budget), name) for name in BASELINE_SWITCHES}


def rival_models(cache: Path, ds: MotionDataset, data: Path, shipped: Path, budget: Budget) -> Path:
    """A --models folder for cosmo.generate holding every method's weights: the shipped COSMO
    local and global models, Baseline1-3, and the VAE and GAN trained on all the data."""
    cache.mkdir(parents=True, exist_ok=True)
    baselines = transition_rivals(cache, data, shipped, budget)
    _, _, vae, gan = fraction_models(cache, ds, 1.0, budget)
    return models_folder(cache, "full", {"local": shipped / "local" / "model.pt", "global": shipped / "global" / "model.pt",
                                  **baselines, "vae": vae, "gan": gan})  # fmt: skip


def training_summary(models: Path) -> dict[str, dict]:
    """Per model of a --models folder: what it was trained on and how far (from the config.json
    and loss.csv beside its model file, where the run left them)."""
    rows = {}
    for method in sorted(p.name for p in models.iterdir() if (p / "model.pt").is_file()):
        source = (models / method / "model.pt").resolve()
        run = json.loads((models / method / "source.json").read_text())["run"] if (models / method / "source.json").is_file() else str(source.parent)
        config_path, loss_path = Path(run) / "config.json", Path(run) / "loss.csv"
        if not config_path.is_file() or not loss_path.is_file():
            continue
        config = json.loads(config_path.read_text())
        lines = loss_path.read_text().strip().splitlines()
        last = dict(zip(lines[0].split(","), lines[-1].split(",")))
        val = {k: round(float(v), 1) for k, v in last.items() if k.startswith("val_")}
        seconds = sum(float(dict(zip(lines[0].split(","), line.split(",")))["seconds"]) for line in lines[1:])
        rows[method] = {"epochs": config["epochs"], "steps": int(last["step"]), "train_split": config["train_split"],
                        "stride": config["stride"], "final_validation": val, "train_minutes": seconds / 60}  # fmt: skip
    return rows


def default_cache(quick: bool) -> Path:
    """Where trained rivals are cached by default: runs/generation_quality, or ..._quick for --quick runs."""
    return REPO / "runs" / ("generation_quality_quick" if quick else "generation_quality")


def diversity_study(cache: Path, ds: MotionDataset, data: Path, budget: Budget, shipped: Path) -> dict:
    """Every model gets the same number of optimisation steps at every fraction (epochs scaled
    by 1 / fraction, fraction_models), so that smaller data is not also less training."""
    rows = {}
    for f in budget.fractions:
        fdata, local, vae, gan = fraction_models(cache, ds, f, budget)
        folder = models_folder(cache, f"fraction_{int(f * 100)}", {"local": local, "global": shipped / "global" / "model.pt", "vae": vae, "gan": gan})
        row = {}
        for method in ("cosmo", "vae", "gan"):
            seqs = [generate(fdata, folder, method, s)["positions"] for s in range(budget.samples)]
            row[method] = {"diversity_std_m": diversity_std(seqs), "apd_m": apd(seqs)}
        rows[f"{int(f * 100)}%"] = row
        print(f"[diversity] {int(f * 100)}%: {row}")
    train_idx = ds.indices("train")
    real = [ds.clip_positions(i).astype(np.float64) for i in train_idx]
    rows["training data (D_T)"] = {"mocap": {"diversity_std_m": diversity_std(real), "apd_m": float("nan")}}
    return rows


def plot_diversity(rows: dict, path: Path) -> None:
    fracs = [k for k in rows if k.endswith("%")]
    x = [int(k[:-1]) for k in fracs]
    fig = Figure(figsize=(10, 3.6))
    axes = fig.subplots(1, 2)
    for method in ("cosmo", "vae", "gan"):
        axes[0].plot(x, [rows[k][method]["diversity_std_m"] * 100 for k in fracs], marker="o", label=method.upper())
        axes[1].plot(x, [rows[k][method]["apd_m"] * 100 for k in fracs], marker="o", label=method.upper())
    d_t = rows["training data (D_T)"]["mocap"]["diversity_std_m"] * 100
    axes[0].axhline(d_t, color="k", ls="--", label="training data")
    axes[0].set_title("averaged joint std (cm)")
    axes[1].set_title("APD over samples sharing s_0, s_L (cm)")
    for ax in axes:
        ax.set_xlabel("% of training data")
        ax.grid(alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)


# -- 2. transitions -----------------------------------------------------------------------
def transition_study(ds: MotionDataset, nets: dict[str, object], stride: int, gap: int = 40) -> dict:
    win, _, _ = window_arrays(ds, "ref", 2 * CONTEXT + gap, stride=stride)
    truth = win[:, CONTEXT : CONTEXT + gap]
    tr, _, _ = window_arrays(ds, "train", 2 * CONTEXT + gap, stride=20)
    mean, std = tr.reshape(-1, 63).mean(0), tr.reshape(-1, 63).std(0) + 1e-6
    rows = {}
    for name, net in nets.items():
        pred = net.fill_many(win[:, :CONTEXT], win[:, CONTEXT + gap :], gap)
        rows[name] = {
            "mean_joint_error_mm": float(np.linalg.norm(pred - truth, axis=-1).mean() * 1000),
            "l2p": l2p(pred.reshape(len(win), gap, 63), truth.reshape(len(win), gap, 63), mean, std),
            "npss": npss(pred.reshape(len(win), gap, 63), truth.reshape(len(win), gap, 63)),
        }
    return {"gaps": int(len(win)), "P": gap, "rows": rows}


# -- 3. non-linearity -----------------------------------------------------------------------
def nonlinearity_study(ds: MotionDataset, net: TransitionNet, path: Path, gap: int = 40) -> dict:
    win, _, _ = window_arrays(ds, "ref", 120, stride=60)
    a, b = win[0], win[min(5, len(win) - 1)]
    before = a[-CONTEXT:]
    anchor = frame_at(a, len(a) - 1)
    r_foot = JOINT_INDEX["r_ankle"]
    fig = Figure(figsize=(7, 3.5))
    ax = fig.subplots()
    out = {}
    for deg in (0, 45, 90, 135, 180):
        # place b after a as the next piece: start where a ends (plus its speed), turned by deg
        frame = anchor.then(type(anchor)(np.array([0.0, 0.0]), np.radians(deg)))
        after = frame.to_world(frame_at(b, 0).to_local(b[:CONTEXT]))
        fill = net.fill(before, after, gap)
        seq = np.concatenate([before, fill, after])
        h = seq[:, r_foot, 2] * 100
        out[str(deg)] = h.round(2).tolist()
        ax.plot(np.arange(len(seq)) - CONTEXT, h, label=f"{deg} deg")
    ax.axvline(0, color="k", lw=0.8)
    ax.axvline(gap - 1, color="k", lw=0.8)
    ax.set_xlabel("frame of the transition (black: its first and last)")
    ax.set_ylabel("right ankle height (cm)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    return out


# -- 4. style space -------------------------------------------------------------------------
def style_space_study(ds: MotionDataset, local: LocalModel, points: int, path: Path) -> dict:
    from sklearn.manifold import TSNE

    rng = np.random.default_rng(0)
    feats, labels = [], []
    for split in ("train", "ref"):
        w, c, _ = window_arrays(ds, split, 120, stride=10)
        pick = rng.choice(len(w), size=min(points, len(w)), replace=False)
        coeffs = local.style_coefficients(w[pick], c[pick])
        with torch.no_grad():
            feats.append(local.net.style_feature(coeffs).numpy())
        labels += [split] * len(pick)
    x = np.concatenate(feats)
    emb = TSNE(n_components=2, perplexity=30, init="pca", random_state=0).fit_transform(x)
    labels = np.array(labels)
    fig = Figure(figsize=(5, 5))
    ax = fig.subplots()
    for split, color, name in (("train", "tab:purple", "D_T (training)"), ("ref", "tab:green", "D_R (held-out bank)")):
        m = labels == split
        ax.scatter(emb[m, 0], emb[m, 1], s=4, c=color, label=name, alpha=0.6)
    ax.legend()
    ax.set_title("t-SNE of style features")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    # how well D_T covers D_R: mean distance from each D_R point to its nearest D_T point,
    # relative to the same within D_T
    from scipy.spatial import cKDTree

    tr, rf = x[labels == "train"], x[labels == "ref"]
    d_rt = cKDTree(tr).query(rf)[0].mean()
    d_tt = cKDTree(tr).query(tr, k=2)[0][:, 1].mean()
    return {"points": {"train": int(len(tr)), "ref": int(len(rf))}, "ref_to_train_nn": float(d_rt), "train_to_train_nn": float(d_tt)}


# -- 5. plausibility of whole sequences --------------------------------------------------------
def plausibility_study(data: Path, folder: Path, ds: MotionDataset, samples: int) -> dict:
    rows = {}
    for method in PLAUSIBILITY_METHODS:
        per = []
        for s in range(samples):
            g = generate(data, folder, method, s)
            m = joint_metrics(g["positions"], 30.0)
            reach = g["meta"]["goal_reach"]["end"] if "goal_reach" in g["meta"] else {}
            m["goal_root_mm"] = reach["root_mm"] if reach else float("nan")
            m["goal_heading_deg"] = reach["heading_deg"] if reach else float("nan")
            m["seam_jerk_mm"] = seam_jerk(g["positions"], junctions_of(g["meta"], len(g["positions"])))
            per.append(m)
        rows[method] = {k: float(np.mean([p[k] for p in per])) for k in per[0]} | {k + "_std": float(np.std([p[k] for p in per])) for k in per[0]}
        print(f"[plausibility] {method}: {rows[method]}")
    real = []
    for i in ds.indices("ref"):
        p = ds.clip_positions(i).astype(np.float64)
        if len(p) < 120:
            continue
        m = joint_metrics(p, 30.0)
        m["goal_root_mm"] = m["goal_heading_deg"] = float("nan")
        m["seam_jerk_mm"] = float(jerk_mm(p).mean())
        real.append(m)
    rows["mocap (D_R)"] = {k: float(np.mean([p[k] for p in real])) for k in real[0]} | {k + "_std": float(np.std([p[k] for p in real])) for k in real[0]}
    return rows


def fmt(v: float, nd: int = 1) -> str:
    return "—" if not np.isfinite(v) else f"{v:.{nd}f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="reduced budget for CI (< 5 minutes)")
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--models", type=Path, default=REPO / "models", help="the shipped COSMO weights")
    ap.add_argument("--out", type=Path, help="results folder (default benchmarks/results; runs/results_quick for --quick: CI-size runs are not results)")
    ap.add_argument("--cache", type=Path, help="trained-model cache (default runs/generation_quality, or ..._quick for --quick)")
    ap.add_argument("--fractions", type=float, nargs="+", help="override the data fractions of the diversity study")
    args = ap.parse_args()
    if args.out is None:
        args.out = REPO / "runs" / "results_quick" if args.quick else RESULTS
    budget = QUICK if args.quick else FULL
    if args.fractions:
        budget = dataclasses.replace(budget, fractions=tuple(args.fractions))
    args.cache = args.cache or default_cache(args.quick)
    args.cache.mkdir(parents=True, exist_ok=True)
    args.out.mkdir(parents=True, exist_ok=True)  # the plots are written before the tables
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    ds = load_dataset(args.data)
    local = LocalModel.load(args.models / "local" / "model.pt")
    cosmo_net = TransitionNet.load(args.models / "global" / "model.pt")

    # global-composition rivals, trained with COSMO's settings
    baselines = transition_rivals(args.cache, args.data, args.models, budget)
    nets = {"COSMO (shipped)": cosmo_net}
    for k, p in baselines.items():  # labelled by what each run recorded it trained for
        epochs = json.loads((p.parent / "config.json").read_text())["epochs"]
        nets[f"Baseline{k[-1]} ({epochs} epochs, COSMO's settings)"] = TransitionNet.load(p, kinds=(k,))
    nets.update({"linear": ClassicalFill("linear"), "SLERP": ClassicalFill("slerp"), "zero-velocity": ClassicalFill("zero-velocity")})

    record = {**header(), "quick": args.quick, "budget": dataclasses.asdict(budget), "start": START, "end": END}
    suffix = "_quick" if args.quick else ""
    timing = {}
    t = time.perf_counter()
    record["transition"] = transition_study(ds, nets, budget.gap_stride)
    print("[transition]", record["transition"]["rows"])
    timing["transition"] = time.perf_counter() - t
    t = time.perf_counter()
    record["nonlinearity_r_ankle_cm"] = nonlinearity_study(ds, cosmo_net, args.out / f"generation_quality{suffix}_nonlinearity.png")
    record["style_space"] = style_space_study(ds, local, budget.tsne_points, args.out / f"generation_quality{suffix}_style_tsne.png")
    timing["nonlinearity_and_style"] = time.perf_counter() - t
    t = time.perf_counter()
    record["diversity"] = diversity_study(args.cache, ds, args.data, budget, args.models)
    plot_diversity(record["diversity"], args.out / f"generation_quality{suffix}_diversity.png")
    timing["diversity"] = time.perf_counter() - t
    t = time.perf_counter()
    full_folder = rival_models(args.cache, ds, args.data, args.models, budget)
    record["plausibility"] = plausibility_study(args.data, full_folder, ds, budget.samples)
    record["training"] = training_summary(full_folder)
    timing["plausibility"] = time.perf_counter() - t
    record["section_seconds"] = timing
    record["wall_seconds"] = time.perf_counter() - t0
    write_results("generation_quality" + ("_quick" if args.quick else ""), record, markdown(record), args.out)
    print(markdown(record))


def markdown(r: dict) -> str:
    tr = r["transition"]
    sfx = "_quick" if r["quick"] else ""
    lines = [
        "# Generation quality: COSMO against its rivals" + (" (quick run)" if r["quick"] else ""),
        "",
        f"`{r['command']}` — {r['date']}, commit {r['commit']}, {r['machine']['cpu']}, {r['machine']['cores']} cores, "
        f"wall time {r['wall_seconds'] / 60:.1f} min. Budget: {r['budget']}.",
        "",
        f"## Transition error on held-out D_R gaps (P = {tr['P']}, {tr['gaps']} gaps)",
        "| method | mean joint error (mm) | L2P | NPSS |",
        "|---|---|---|---|",
    ]
    best = min(tr["rows"], key=lambda k: tr["rows"][k]["mean_joint_error_mm"])
    for name, row in tr["rows"].items():
        mark = " **(best)**" if name == best else ""
        lines.append(f"| {name}{mark} | {row['mean_joint_error_mm']:.1f} | {row['l2p']:.3f} | {row['npss']:.4f} |")
    lines += ["", "## Diversity against the fraction of training data (K samples sharing s_0, s_L)",
              "| data | COSMO std (cm) | VAE std (cm) | GAN std (cm) | COSMO APD (cm) | VAE APD (cm) | GAN APD (cm) |",
              "|---|---|---|---|---|---|---|"]  # fmt: skip
    for k, row in r["diversity"].items():
        if "mocap" in row:
            lines.append(f"| {k} | {row['mocap']['diversity_std_m'] * 100:.1f} (mocap) | | | | | |")
            continue
        lines.append(
            f"| {k} | " + " | ".join(f"{row[m]['diversity_std_m'] * 100:.1f}" for m in ("cosmo", "vae", "gan"))
            + " | " + " | ".join(f"{row[m]['apd_m'] * 100:.1f}" for m in ("cosmo", "vae", "gan")) + " |"
        )
    lines += ["", f"![diversity](generation_quality{sfx}_diversity.png)", "",
              "## Kinematic plausibility of whole sequences (480 frames, 3 references, same s_0, s_L, seeds)",
              "| method | foot skate (mm/frame) | skating ratio | penetration (mm) | float (mm) | goal root error (mm) | goal heading error (deg) | seam jerk (mm/frame³) |",
              "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for name, row in r["plausibility"].items():
        lines.append(
            f"| {name} | {fmt(row['skate_mm_per_frame'], 2)} | {fmt(row['skating_ratio'], 3)} | {fmt(row['penetration_mm'], 1)} | "
            f"{fmt(row['float_mm'], 1)} | {fmt(row['goal_root_mm'], 0)} | {fmt(row['goal_heading_deg'], 1)} | {fmt(row['seam_jerk_mm'], 2)} |"
        )
    ss = r["style_space"]
    lines += ["", "## How each model was trained", "",
              "COSMO's local and global networks and Baseline1-3 train on D_T only (D_R is the held-out bank the studies use);",
              "the VAE and GAN train on D_T and D_R, as the paper did for fairness (they have no memory bank to draw D_R from).",
              "Baseline1-3 copy the shipped COSMO global model's training settings (epochs, stride, batch, lr, gap).", "",
              "Training time: this machine, from each run's loss.csv (models are cached between benchmark runs, so the",
              "wall time above does not include it); the machine was shared with other jobs while they trained, so these", "are upper bounds.", "",
              "| model | data | epochs | steps | window stride | training (min) | final validation (mm) |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    for name, t in r.get("training", {}).items():
        split = "D_T + D_R" if t["train_split"] == "all" else "D_T"
        val = ", ".join(f"{k.removeprefix('val_')} {v}" for k, v in t["final_validation"].items())
        lines.append(f"| {name} | {split} | {t['epochs']} | {t['steps']} | {t['stride']} | {t.get('train_minutes', float('nan')):.1f} | {val} |")
    lines += [
        "",
        "Goal errors: the last generated frame against s_L (the clip then ends on s_L itself); the VAE and GAN do not see",
        "s_L (as in the paper), so their error is how far free-running generation ends from it. Seam jerk: at the junctions",
        "of composed pieces (chunk boundaries for VAE/GAN); for mocap, over all frames.",
        "",
        "## Non-linearity of transitions (right ankle height, second clip rotated)",
        f"![nonlinearity](generation_quality{sfx}_nonlinearity.png)",
        "",
        "## Style space",
        f"t-SNE of style features, {ss['points']['train']} D_T and {ss['points']['ref']} D_R windows. Mean nearest-D_T distance of a "
        f"D_R feature: {ss['ref_to_train_nn']:.3f} (D_T to D_T: {ss['train_to_train_nn']:.3f}).",
        "",
        f"![style t-SNE](generation_quality{sfx}_style_tsne.png)",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
