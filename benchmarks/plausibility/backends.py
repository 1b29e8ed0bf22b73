"""Where the clip jobs run: a local process pool (one process per clip) or a Ray cluster (each
retarget / train / evaluate stage a Ray task, chained by object references). Both run the same
cached stages (benchmarks.plausibility.stages) against the same cache, so they give the same
results and share finished work."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

from tqdm import tqdm

from benchmarks.plausibility.stages import JobSettings, assemble, clip_job, evaluate_stage, retarget_stage, train_stage
from cosmo.errors import ConfigError

BACKENDS = ("process", "ray")


class BackendError(ConfigError):
    """An unknown backend, or options that do not fit it."""


def run_jobs(specs: list[dict], settings: JobSettings, backend: str, workers: int, address: str | None = None,
             max_retries: int = 3) -> list[dict]:
    """Results of every clip job, in the order of `specs`. A job whose worker process dies (killed,
    out of memory, a lost node) is run again, at most `max_retries` times; its finished stages
    come from the cache, so only the unfinished work is redone."""
    if backend not in BACKENDS:
        raise BackendError(f"unknown backend {backend!r}; choose one of {list(BACKENDS)}")
    if address is not None and backend != "ray":
        raise BackendError("--address is the Ray cluster's address; it needs --backend ray")
    if workers < 1:
        raise BackendError(f"--workers must be >= 1, got {workers}")
    if max_retries < 0:
        raise BackendError(f"--max-retries must be >= 0, got {max_retries}")
    if backend == "process":
        return _process_pool(specs, settings, workers, max_retries)
    return _ray(specs, settings, workers, address, max_retries)


def _process_pool(specs: list[dict], settings: JobSettings, workers: int, max_retries: int) -> list[dict]:
    results: list[dict | None] = [None] * len(specs)
    attempts = [0] * len(specs)
    todo = list(range(len(specs)))
    with tqdm(total=len(specs), desc="clips (process pool)", unit="clip") as bar:
        while todo:
            broken: list[int] = []
            with ProcessPoolExecutor(max_workers=workers) as pool:
                futures = {pool.submit(clip_job, specs[i], settings): i for i in todo}
                for fut in as_completed(futures):
                    i = futures[fut]
                    try:
                        results[i] = fut.result()
                        bar.update()
                    except BrokenProcessPool:  # a worker died: this job (and the pool's others) run again
                        broken.append(i)
            for i in broken:
                attempts[i] += 1
                if attempts[i] > max_retries:
                    raise BackendError(f"the job of {specs[i]['clip']} lost its worker process {attempts[i]} time(s); "
                                       f"--max-retries {max_retries} exhausted")
            todo = broken
    return results  # type: ignore[return-value]


def _ray(specs: list[dict], settings: JobSettings, workers: int, address: str | None, max_retries: int) -> list[dict]:
    try:
        import ray
    except ImportError as exc:  # pragma: no cover - ray is a declared dependency
        raise BackendError("--backend ray needs the `ray` package (pip install 'ray>=2.40')") from exc
    started = not ray.is_initialized()
    if started:
        if address is not None:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    try:
        # max_retries: Ray runs a task again when its worker process or node dies
        retarget = ray.remote(num_cpus=1, max_retries=max_retries)(retarget_stage)
        train = ray.remote(num_cpus=1, max_retries=max_retries)(train_stage)
        evaluate = ray.remote(num_cpus=1, max_retries=max_retries)(evaluate_stage)
        join = ray.remote(num_cpus=0)(assemble)
        refs = []
        for spec in specs:
            r = retarget.remote(spec["clip"], settings)
            refs.append(join.remote(spec, r, evaluate.remote(train.remote(r, settings), r, settings)))
        index = {ref: i for i, ref in enumerate(refs)}
        results: list[dict | None] = [None] * len(specs)
        pending = list(refs)
        lost = (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError)
        with tqdm(total=len(refs), desc="clips (ray)", unit="clip") as bar:
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                for ref in ready:
                    try:
                        results[index[ref]] = ray.get(ref)
                    except lost as exc:  # Ray retried the stage max_retries times already
                        raise BackendError(f"a stage of the job of {specs[index[ref]]['clip']} lost its Ray worker or node "
                                           f"{max_retries + 1} time(s); --max-retries {max_retries} exhausted") from exc
                    bar.update(1)
        return results  # type: ignore[return-value]
    finally:
        if started:
            ray.shutdown()
