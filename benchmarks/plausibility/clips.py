"""The clips under test: N generated clips per method between the same held-out s_0 and s_L
(480 frames, 3 references, seeds 0..N-1), and N held-out real walks of D_R (`mocap`), spread
evenly over them (they are ordered by style). `cosmo` is COSMO as it ships (the improved variant, cleaned up), `cosmo-paper` the paper-faithful
generator (`--variant paper`); the rivals run as published. Generated clips are cached by the hash
of the dataset, the method's weights, the method, its variant and clean-up settings, the seed and
the end states."""

from __future__ import annotations

from pathlib import Path

from benchmarks.generation.sequences import END, START
from benchmarks.lib.common import evenly_spread
from benchmarks.lib.rows import ROWS
from benchmarks.plausibility.stages import digest

#: The generators under test (benchmarks.lib.rows): every method row but zero-velocity.
METHODS = tuple(name for name in ROWS if name != "zero-velocity")


def make_clips(methods: list[str], n: int, data: Path, models: Path, cache: Path) -> list[dict]:
    """Job specs {method, seed, clip} of every method's clips and of the mocap row."""
    import dataclasses
    import json

    from cosmo.cleanup import CleanupConfig
    from cosmo.data.clip import save_clip
    from cosmo.data.dataset import load_dataset
    from cosmo.generate import GenerateConfig, generate

    # the improved variant's clips change with the clean-up's settings and code, with its style
    # transfer and retrieval (compose.py, gait_phase.py) and the settings generate.py gives it
    cosmo_dir = Path(__file__).resolve().parents[2] / "cosmo"
    cleanup_key = (json.dumps(dataclasses.asdict(CleanupConfig()), sort_keys=True),
                   *sorted((cosmo_dir / "cleanup").glob("*.py")), cosmo_dir / "compose.py", cosmo_dir / "gait_phase.py",
                   cosmo_dir / "generate.py")

    out = cache / "clips"
    out.mkdir(parents=True, exist_ok=True)
    data_key = digest(data)
    specs = []
    for method in methods:
        row = ROWS[method]
        weights = [models / w / "model.pt" for w in row.weights]
        missing = [str(w) for w in weights if not w.is_file()]
        if missing:
            raise FileNotFoundError(f"method {method!r} needs {missing} in --models {models}")
        generator, variant = row.method, row.variant
        key = (variant, *cleanup_key) if variant == "improved" else (variant,)
        for seed in range(n):
            path = out / f"{method}_{seed}-{digest(data_key, method, seed, START, END, *key, *weights)}.npz"
            if not path.is_file():
                config = GenerateConfig(start=START, end=END, data=data, models=models, method=generator, variant=variant, seed=seed)
                save_clip(path, generate(config))
            specs.append({"method": method, "seed": seed, "clip": str(path)})
    ds = load_dataset(data)
    walks = [i for i in ds.indices("ref") if ds.content[i] == "walk"]
    if len(walks) < n:
        raise ValueError(f"{data} has {len(walks)} held-out (D_R) walks; --clips {n} needs {n}")
    # spread evenly over the held-out walks, which are ordered by style: every style, not the first one's takes
    ref = [walks[k] for k in evenly_spread(len(walks), n)]
    for k, i in enumerate(ref):
        path = out / f"mocap_{k}-{digest(data_key, str(ds.names[i]))}.npz"
        if not path.is_file():
            save_clip(path, ds.to_clip(int(i), str(data)))
        specs.append({"method": "mocap", "seed": k, "clip": str(path)})
    return specs
