"""Shared pieces of the experiments: a progress bar, tables, figures."""

from __future__ import annotations

import contextlib
import csv
import io
import multiprocessing
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path
from typing import Any, NoReturn, TypeVar

from tqdm import tqdm

from ..logio import write_text_atomic


def progress(total: int, label: str, enabled: bool = True) -> tqdm[NoReturn]:
    """A ``tqdm`` bar on stderr for ``total`` steps; off when ``enabled`` is false
    and, by ``disable=None``, whenever stderr is not a terminal (a log file
    gets no carriage-return clutter)."""
    return tqdm(
        total=max(int(total), 1),
        desc=f"{label:<28}",
        file=sys.stderr,
        disable=None if enabled else True,
        mininterval=0.5,
        unit="step",
        unit_scale=True,
        leave=True,
    )


J = TypeVar("J")
R = TypeVar("R")


#: The thread-count variables of the BLAS/OpenMP libraries, all pinned to 1
#: for worker processes (the experiments' and the campaigns').
BLAS_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "BLIS_NUM_THREADS": "1",
    "VECLIB_MAXIMUM_THREADS": "1",
    "NUMEXPR_NUM_THREADS": "1",
}


@contextmanager
def environ(extra: dict[str, str]) -> Iterator[None]:
    """``os.environ`` with ``extra`` set inside the block, restored after it."""
    old = {k: os.environ.get(k) for k in extra}
    os.environ.update(extra)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def one_blas_thread() -> contextlib.AbstractContextManager[None]:
    """Pin BLAS/OpenMP to one thread in the spawned workers (they inherit the environment)."""
    return environ(BLAS_ENV)


def map_jobs(
    fn: Callable[[J], R], jobs: Sequence[J], workers: int, label: str, enabled: bool = True
) -> list[R]:
    """``fn`` over ``jobs``, results in job order: in this process for
    ``workers <= 1``, else in ``workers`` spawned processes with BLAS on one
    thread each (``fn`` and the jobs must pickle); a progress bar (``progress``)."""
    bar = progress(len(jobs), label, enabled)
    results: list[R] = []
    if workers <= 1:
        for j in jobs:
            results.append(fn(j))
            bar.update(1)
    else:
        ctx = multiprocessing.get_context("spawn")
        with one_blas_thread(), ProcessPoolExecutor(workers, mp_context=ctx) as pool:
            for r in pool.map(fn, jobs):
                results.append(r)
                bar.update(1)
    bar.close()
    return results


def markdown_table(
    header: Sequence[str], rows: Sequence[Sequence[Any]], floatfmt: str = ".4g"
) -> str:
    """A Markdown table; floats formatted with ``floatfmt``."""

    def cell(v: Any) -> str:
        return format(v, floatfmt) if isinstance(v, float) else str(v)

    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows]
    return "\n".join(out) + "\n"


def write_table(
    stem: Path,
    header: Sequence[str],
    rows: Sequence[Sequence[Any]],
    title: str = "",
    note: str = "",
) -> None:
    """``stem.md`` (Markdown, with title and note) and ``stem.csv`` (floats exact)."""
    md = (f"# {title}\n\n" if title else "") + markdown_table(header, rows)
    md += f"\n{note}\n" if note else ""
    write_text_atomic(stem.with_suffix(".md"), md)
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(header)
    for r in rows:
        w.writerow([repr(v) if isinstance(v, float) else v for v in r])
    write_text_atomic(stem.with_suffix(".csv"), buf.getvalue())


def pyplot() -> Any:
    """matplotlib with the headless Agg backend."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: Path) -> None:
    """Save a PNG through a temporary file and rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")
    try:
        fig.savefig(tmp, dpi=120)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
