"""The clips under test: for every method, one generated clip per committed evaluation pair
(benchmarks/pairs.json, held-out s_0 -> s_L) and seed (480 frames, 3 references, seeds 0..N-1), and
real mocap: every held-out (D_R) walk, whatever the pairs. `cosmo` is COSMO as it ships (the improved
variant, cleaned up), `cosmo-paper` the paper-faithful generator (`--variant paper`); each composition
and raw-transition rival runs as published and, as `<method>-improved`, with the whole improved variant
(benchmarks.lib.rows). Generated clips are cached by the hash of the dataset, the method's weights, the
method, its variant and clean-up settings, the seed and the pair's states.
"""

from __future__ import annotations

from pathlib import Path

from benchmarks.lib.common import evenly_spread
from benchmarks.lib.pairs import Pair
from benchmarks.lib.rows import ROWS
from benchmarks.plausibility.stages import digest

#: The generators under test (benchmarks.lib.rows): every method row but zero-velocity's (a still pose
#: between the references: no motion for a body to perform).
METHODS = tuple(name for name in ROWS if ROWS[name].method != "zero-velocity")


def make_clips(methods: list[str], pairs: list[Pair], seeds: int, data: Path, models: Path, cache: Path,
               mocap_clips: int | None = None) -> list[dict]:
    """Job specs {method, pair, seed, clip} of every method's clips (each pair x seeds 0..seeds-1) and of
    the mocap row (pair None): every held-out walk, or `mocap_clips` of them spread over the styles."""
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
        for index, pair in enumerate(pairs):
            for seed in range(seeds):
                path = out / f"{method}_p{index:02d}_{seed}-{digest(data_key, method, seed, pair.start, pair.end, *key, *weights)}.npz"
                if not path.is_file():
                    config = GenerateConfig(start=pair.start, end=pair.end, data=data, models=models, method=generator,
                                            variant=variant, seed=seed)
                    save_clip(path, generate(config))
                specs.append({"method": method, "pair": index, "seed": seed, "clip": str(path)})
    ds = load_dataset(data)
    walks = [i for i in ds.indices("ref") if ds.content[i] == "walk"]
    n = len(walks) if mocap_clips is None else mocap_clips
    if not 1 <= n <= len(walks):
        raise ValueError(f"{data} has {len(walks)} held-out (D_R) walks; the mocap row asks for {n}")
    # spread evenly over the held-out walks, which are ordered by style: every style, not the first one's takes
    ref = [walks[k] for k in evenly_spread(len(walks), n)]
    for k, i in enumerate(ref):
        path = out / f"mocap_{k}-{digest(data_key, str(ds.names[i]))}.npz"
        if not path.is_file():
            save_clip(path, ds.to_clip(int(i), str(data)))
        specs.append({"method": "mocap", "pair": None, "seed": k, "clip": str(path)})
    return specs
