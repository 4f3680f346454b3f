"""Shared pieces of the experiments: a progress bar, tables, figures."""

from __future__ import annotations

import csv
import io
import os
import sys
import time
from pathlib import Path
from typing import Sequence

from ..logio import write_text_atomic


class Progress:
    """A plain text progress bar on stderr (no dependency); silent if disabled."""

    def __init__(self, total: int, label: str, enabled: bool = True, width: int = 30):
        self.total = max(int(total), 1)
        self.label = label
        self.enabled = enabled
        self.width = width
        self.start = time.perf_counter()
        self._last = -1
        self.tty = sys.stderr.isatty()

    def update(self, done: int) -> None:
        if not self.enabled:
            return
        pct = int(100 * done / self.total)
        step = 1 if self.tty else 10
        if pct // step == self._last // step and done < self.total:
            return
        self._last = pct
        filled = int(self.width * done / self.total)
        el = time.perf_counter() - self.start
        bar = "#" * filled + "-" * (self.width - filled)
        end = "\r" if self.tty and done < self.total else "\n"
        sys.stderr.write(f"{self.label:<28} [{bar}] {pct:3d}% {el:6.1f}s{end}")
        sys.stderr.flush()

    def close(self) -> None:
        self.update(self.total)


def markdown_table(header: Sequence[str], rows: Sequence[Sequence], floatfmt: str = ".4g") -> str:
    def cell(v):
        return format(v, floatfmt) if isinstance(v, float) else str(v)

    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows]
    return "\n".join(out) + "\n"


def write_table(stem: Path, header: Sequence[str], rows: Sequence[Sequence], title: str = "",
                note: str = "") -> None:
    """``stem.md`` (Markdown, with title and note) and ``stem.csv``."""
    md = (f"# {title}\n\n" if title else "") + markdown_table(header, rows) + (f"\n{note}\n" if note else "")
    write_text_atomic(stem.with_suffix(".md"), md)
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(header)
    for r in rows:
        w.writerow([repr(v) if isinstance(v, float) else v for v in r])
    write_text_atomic(stem.with_suffix(".csv"), buf.getvalue())


def pyplot():
    """matplotlib with the headless Agg backend."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: Path) -> None:
    """Save a PNG through a temporary file and rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")
    try:
        fig.savefig(tmp, dpi=120)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
