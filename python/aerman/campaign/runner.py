"""Running a campaign: every run (one sample, one controller) is one task.

Executors: local processes (``concurrent.futures.ProcessPoolExecutor``, spawn
start method, the default) or Ray (``ray_address``; Ray is imported only
then). Every worker has BLAS pinned to one thread: the ``*_NUM_THREADS``
variables are set in the environment the workers start with (before they
import numpy) and, where ``threadpoolctl`` is installed, again in the worker.
Each finished run is stored at once (``storage.write_run``); a run that raises
is stored with status ``error`` and its message, and the campaign goes on.
"""

from __future__ import annotations

import atexit
import contextlib
import importlib
import multiprocessing
import os
import secrets
import shutil
import socket
import sys
import tempfile
import time
import traceback
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..experiments.common import BLAS_ENV, environ
from . import storage
from .flight import METRICS, effective_scenario, fly, metrics
from .sampling import sample_values
from .spec import CampaignSpec

#: Test hook: a run of this sample index raises inside the worker (``AERMAN_CAMPAIGN_FAIL``).
FAIL_ENV = "AERMAN_CAMPAIGN_FAIL"


@dataclass
class Summary:
    """What one ``run_campaign`` call did."""

    total: int  # runs in the campaign (within --limit)
    skipped: int  # already stored (resume)
    done: int  # flown now
    lost: int
    errors: int
    wall_s: float


# ---------------------------------------------------------------------------
# one task
# ---------------------------------------------------------------------------
_CACHE: dict[str, Any] = {}


def execute(spec: CampaignSpec, K: np.ndarray, index: int, controller: str) -> dict[str, Any]:
    """Fly run ``(index, controller)`` and return its row (never raises)."""
    t0 = time.perf_counter()
    seed, values = sample_values(spec, index)
    row: dict[str, Any] = {"sample": index, "controller": controller, "seed": seed}
    row.update({storage.param_column(k): v for k, v in values.items()})
    try:
        if os.environ.get(FAIL_ENV, "") == str(index):
            raise RuntimeError(f"{FAIL_ENV}: injected failure of sample {index}")
        nominal = _CACHE.get(spec.spec_hash)
        if nominal is None:
            nominal = _CACHE[spec.spec_hash] = spec.nominal_model()
        status, error, series = fly(spec, spec.controller(controller), values, seed, K, nominal)
        row.update(metrics(spec, effective_scenario(spec, values), status, series))
        row["survived"] = bool(row["survived"])
    except Exception as e:  # recorded, the campaign goes on
        status = "error"
        error = "".join(traceback.format_exception_only(type(e), e)).strip()
        row.update({m: (False if m == "survived" else float("nan")) for m in METRICS})
    row.update(
        status=status,
        error=error,
        wall_s=time.perf_counter() - t0,
        host=socket.gethostname(),
        worker=f"pid{os.getpid()}",
    )
    return row


def _pin_blas() -> None:
    for k, v in BLAS_ENV.items():
        os.environ[k] = v
    with contextlib.suppress(ImportError):  # optional: pins BLAS already loaded, too
        importlib.import_module("threadpoolctl").threadpool_limits(1)


_WORKER: dict[str, Any] = {}


def _init_worker(spec: CampaignSpec, K: np.ndarray) -> None:
    _pin_blas()
    _WORKER["spec"], _WORKER["K"] = spec, K


def _local_task(index: int, controller: str) -> dict[str, Any]:
    return execute(_WORKER["spec"], _WORKER["K"], index, controller)


# ---------------------------------------------------------------------------
# executors: each yields finished rows
# ---------------------------------------------------------------------------
def _run_local(
    spec: CampaignSpec, K: np.ndarray, tasks: list[tuple[int, str]], workers: int
) -> Iterator[dict[str, Any]]:
    ctx = multiprocessing.get_context("spawn")
    window = 4 * workers
    with environ(BLAS_ENV):
        pool = ProcessPoolExecutor(
            max_workers=workers, mp_context=ctx, initializer=_init_worker, initargs=(spec, K)
        )
        try:
            it = iter(tasks)
            running: set[Future[dict[str, Any]]] = set()
            for task in it:
                running.add(pool.submit(_local_task, *task))
                if len(running) >= window:
                    break
            while running:
                done, running = wait(running, return_when=FIRST_COMPLETED)
                for f in done:
                    try:
                        row = f.result()
                    except BrokenProcessPool as e:  # execute() never raises: a worker died
                        raise RuntimeError(
                            "a worker process died (a crash in the plant, or out of memory?); "
                            "the runs stored so far are kept, run again to resume"
                        ) from e
                    yield row
                    nxt = next(it, None)
                    if nxt is not None:
                        running.add(pool.submit(_local_task, *nxt))
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


LOOPBACK_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


def _is_loopback(address: str) -> bool:
    host = address.removeprefix("ray://").rsplit(":", 1)[0].strip("[]")
    return host in ("127.0.0.1", "localhost", "::1")


def _ray_init(address: str, workers: int | None) -> Callable[[], None]:
    """Connect to (or, for ``auto`` without a cluster, start) Ray; returns the cleanup.

    For ``auto`` and a loopback address this process's node must be on
    127.0.0.1 too: ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0``, which Ray reads
    when it is imported (without it Ray maps 127.0.0.1 to the external address).
    """
    if address == "auto" or _is_loopback(address):
        if "ray" in sys.modules and os.environ.get(LOOPBACK_ENV) != "0":
            raise RuntimeError(
                f"ray was imported before {LOOPBACK_ENV}=0 was set: set it in "
                "the environment to keep a local cluster on 127.0.0.1"
            )
        os.environ[LOOPBACK_ENV] = "0"
    import ray

    renv = {"env_vars": dict(BLAS_ENV)}
    if address != "auto":
        ray.init(address=address, runtime_env=renv, log_to_driver=False)
        return ray.shutdown
    try:
        ray.init(address="auto", runtime_env=renv, log_to_driver=False)
        return ray.shutdown
    except ConnectionError:
        pass
    # no cluster running: a private one on loopback with a fresh token
    extra: dict[str, str] = {}
    if "RAY_AUTH_TOKEN" not in os.environ and "RAY_AUTH_TOKEN_PATH" not in os.environ:
        extra["RAY_AUTH_TOKEN_PATH"] = str(_token_file())
    os.environ.update(extra)
    ray.init(
        num_cpus=workers or os.cpu_count() or 1,
        include_dashboard=False,
        _node_ip_address="127.0.0.1",
        runtime_env=renv,
        log_to_driver=False,
    )

    def cleanup() -> None:
        ray.shutdown()
        for k in extra:
            os.environ.pop(k, None)

    return cleanup


_TOKEN: list[Path] = []


def _token_file() -> Path:
    """A random token in a private file, one per process (Ray caches the token it
    read first, so a second cluster started by this process must use the same)."""
    if not _TOKEN:
        tmp = Path(tempfile.mkdtemp(prefix="aerman-ray-"))
        atexit.register(shutil.rmtree, tmp, True)
        tok = tmp / "token"
        tok.write_text(secrets.token_hex(32))
        tok.chmod(0o600)
        _TOKEN.append(tok)
    return _TOKEN[0]


def _run_ray(
    spec: CampaignSpec,
    K: np.ndarray,
    tasks: list[tuple[int, str]],
    address: str,
    workers: int | None,
) -> Iterator[dict[str, Any]]:
    cleanup = _ray_init(address, workers)
    import ray

    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(_ray_task)
        spec_ref, k_ref = ray.put(spec), ray.put(K)
        cpus = int(ray.cluster_resources().get("CPU", 1))
        window = 4 * max(cpus, 1)
        it = iter(tasks)
        running: list[Any] = []
        for task in it:
            running.append(remote.remote(spec_ref, k_ref, *task))
            if len(running) >= window:
                break
        while running:
            done, running = ray.wait(running, num_returns=1)
            for ref in done:
                try:
                    row = ray.get(ref)
                except Exception as e:  # execute() never raises: Ray itself failed
                    raise RuntimeError(
                        f"a Ray task failed outside the flight (is aerman installed on the "
                        f"cluster's nodes?): {e}"
                    ) from e
                yield row
                nxt = next(it, None)
                if nxt is not None:
                    running.append(remote.remote(spec_ref, k_ref, *nxt))
    finally:
        cleanup()


def _ray_task(spec: CampaignSpec, K: np.ndarray, index: int, controller: str) -> dict[str, Any]:
    _pin_blas()
    row = execute(spec, K, index, controller)
    with contextlib.suppress(Exception):
        import ray

        row["worker"] = f"{row['worker']}@{ray.get_runtime_context().get_node_id()[:8]}"
    return row


# ---------------------------------------------------------------------------
# the campaign
# ---------------------------------------------------------------------------
def campaign_gains(spec: CampaignSpec, out: Path) -> np.ndarray:
    """The gains ``K`` of the campaign: DIR's ``gains.toml`` if there (resume or
    the spec's ``gains``), else synthesised for the nominal model and saved there."""
    from ..gains import load_gains

    nominal = spec.nominal_model()
    path = out / "gains.toml"
    if not path.exists():
        from ..synthesis import synthesize

        synthesize(nominal).save(path)
    return np.array(load_gains(path, model=nominal).K, dtype=float)


def task_list(spec: CampaignSpec, limit: int | None = None) -> list[tuple[int, str]]:
    """Every run of the campaign (the first ``limit`` samples), sample-major."""
    n = spec.samples if limit is None else min(limit, spec.samples)
    return [(i, c.name) for i in range(n) for c in spec.controllers]


def run_campaign(
    spec: CampaignSpec,
    out: str | Path,
    workers: int | None = None,
    ray_address: str | None = None,
    limit: int | None = None,
    new: bool = False,
    progress: bool = True,
) -> Summary:
    """Fly the campaign into ``out``, skipping runs already stored there."""
    from tqdm import tqdm

    out = Path(out)
    t0 = time.perf_counter()
    storage.prepare(out, spec, new)
    K = campaign_gains(spec, out)
    have = storage.finished(out)
    every = task_list(spec, limit)
    tasks = [t for t in every if t not in have]
    nworkers = workers if workers is not None else max(1, min(os.cpu_count() or 1, len(tasks)))
    lost = errors = 0
    tty = sys.stderr.isatty()
    bar = tqdm(
        total=len(every),
        initial=len(every) - len(tasks),
        desc=f"campaign {spec.name}",
        unit="run",
        file=sys.stderr,
        disable=not progress,
        dynamic_ncols=tty,
        mininterval=0.5 if tty else 10.0,
        ascii=not tty,
    )
    if tasks:
        rows = (
            _run_ray(spec, K, tasks, ray_address, workers)
            if ray_address
            else _run_local(spec, K, tasks, nworkers)
        )
        try:
            for row in rows:
                storage.write_run(out, spec, row)
                lost += row["status"] == "lost"
                errors += row["status"] == "error"
                bar.set_postfix(lost=lost, errors=errors, refresh=False)
                bar.update(1)
        finally:
            bar.close()
    else:
        bar.close()
    return Summary(
        len(every), len(every) - len(tasks), len(tasks), lost, errors, time.perf_counter() - t0
    )
