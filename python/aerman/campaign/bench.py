"""Throughput of a campaign on local processes and Ray's per-task overhead.

``python -m aerman.campaign.bench SPEC.toml [--workers 1 2] [--ray]`` flies the
spec into fresh temporary directories with each worker count (and on a Ray
instance started here on loopback) and prints runs per second; ``--ray`` also
times no-op Ray tasks, one at a time (latency) and all at once (throughput).
A benchmark, not a test: the figures depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from .runner import _ray_init, campaign_gains, run_campaign
from .spec import read_spec, spec_from_dict
from .storage import read_runs


def _noop(x: int) -> int:
    return x


def ray_overhead(n: int = 200) -> dict[str, float]:
    """Seconds per no-op task on the connected Ray: one at a time and pipelined."""
    import ray

    task = ray.remote(num_cpus=1)(_noop)
    ray.get([task.remote(i) for i in range(8)])  # warm the workers
    t0 = time.perf_counter()
    for i in range(n):
        ray.get(task.remote(i))
    serial = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    ray.get([task.remote(i) for i in range(n)])
    pipelined = (time.perf_counter() - t0) / n
    return {"serial_s": serial, "pipelined_s": pipelined}


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m aerman.campaign.bench")
    p.add_argument("spec")
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    p.add_argument("--limit", type=int)
    p.add_argument("--ray", action="store_true", help="also on a local Ray instance")
    args = p.parse_args(argv)
    spec = read_spec(args.spec)
    results = []
    with tempfile.TemporaryDirectory(prefix="aerman-bench-") as tmp:
        base = Path(tmp)
        # the gains once, outside the timing
        gains = base / "gains.toml"
        campaign_gains(spec, base)
        spec = spec_from_dict(dict(spec.raw, gains=str(gains)), spec.source, spec.base_dir)
        runs: list[tuple[str, int, str | None]] = [
            (f"local, {w} worker(s)", w, None) for w in args.workers
        ]
        if args.ray:
            w = max(args.workers)
            runs.append((f"Ray (started here), {w} CPUs", w, "auto"))
        for name, w, address in runs:
            out = base / name.split(",")[0].split()[0] / str(w)
            s = run_campaign(
                spec, out, workers=w, ray_address=address, limit=args.limit, progress=False
            )
            per_run = sum(read_runs(out, spec).column("wall_s").to_pylist()) / s.done
            results.append((name, s.done, s.wall_s, per_run))
    for name, n, wall, per_run in results:
        print(
            f"{name:32s} {n:5d} runs  {wall:8.2f} s wall  {n / wall:7.2f} runs/s  "
            f"{per_run:.3f} s per run in the worker"
        )
    if args.ray:
        cleanup = _ray_init("auto", max(args.workers))
        try:
            o = ray_overhead()
        finally:
            cleanup()
        print(
            f"Ray no-op task: {o['serial_s'] * 1e3:.2f} ms one at a time, "
            f"{o['pipelined_s'] * 1e3:.2f} ms each pipelined"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
