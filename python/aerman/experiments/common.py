"""Shared pieces of the experiments: a progress bar, tables, figures."""

from __future__ import annotations

import csv
import io
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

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
