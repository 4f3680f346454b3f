"""Re-fly one stored run from the results directory alone and write its time series.

The run is rebuilt from ``DIR``'s own copies of the spec, model and gains, so
it flies exactly as in the campaign; :func:`replay` says whether the metrics
it gets equal the stored ones (they must, bit for bit).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import storage
from .flight import METRICS, Series, effective_scenario, fly, metrics
from .runner import campaign_gains
from .sampling import sample_values


@dataclass
class Replay:
    sample: int
    controller: str
    status: str
    error: str
    metrics: dict[str, float]
    stored: dict[str, Any] | None  # the stored row, if the run is in DIR
    matches: bool | None  # metrics equal to the stored row's (None: not stored)
    csv: Path
    figure: Path | None


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b)


def write_series(path: Path, series: Series) -> None:
    """Time series CSV: t, e_x e_y e_z (NED, m), e_yaw (rad), saturated, set point."""
    data = np.column_stack(
        [series.t, series.e_p, series.e_yaw, series.saturated.astype(float), series.setpoint]
    )
    head = "t,e_x,e_y,e_z,e_yaw,saturated,sp_x,sp_y,sp_z"
    tmp = path.with_name(f".{path.name}.tmp")
    np.savetxt(tmp, data, delimiter=",", header=head, comments="", fmt="%.17g")
    os.replace(tmp, path)


def _figure(path: Path, series: Series, title: str) -> None:
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 1, figsize=(7, 7), sharex=True)
    for i, lab in enumerate(("e_x (m)", "e_y (m)", "e_z (m)")):
        axes[i].plot(series.t, series.e_p[:, i], lw=0.8)
        axes[i].set_ylabel(lab)
        axes[i].grid(alpha=0.3)
    axes[3].plot(series.t, series.e_yaw, lw=0.8)
    axes[3].set_ylabel("e_ψ (rad)")
    axes[3].set_xlabel("t (s)")
    axes[3].grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)
    plt.close(fig)


def replay_run(
    out: str | Path, sample: int, controller: str | None = None, figures: bool = True
) -> list[Replay]:
    """Re-fly ``sample`` with ``controller`` (default: every controller of the spec);
    writes ``DIR/replay/sNNNNNNN-NAME.csv`` (and ``.png``)."""
    out = Path(out)
    spec = storage.load_spec(out)
    if not 0 <= sample < spec.samples:
        raise ValueError(f"sample: {sample} is not in 0..{spec.samples - 1}")
    names = [spec.controller(controller).name] if controller else [c.name for c in spec.controllers]
    K = campaign_gains(spec, out)
    stored_rows: dict[str, dict[str, Any]] = {}
    if storage.finished(out):
        for r in storage.read_runs(out, spec).to_pylist():
            if r["sample"] == sample:
                stored_rows[r["controller"]] = r
    seed, values = sample_values(spec, sample)
    nominal = spec.nominal_model()
    dest = out / "replay"
    dest.mkdir(exist_ok=True)
    res = []
    for name in names:
        status, error, series = fly(spec, spec.controller(name), values, seed, K, nominal)
        m = metrics(spec, effective_scenario(spec, values), status, series)
        m["survived"] = bool(m["survived"])
        stem = f"s{sample:07d}-{name}"
        csv = dest / f"{stem}.csv"
        write_series(csv, series)
        fig = None
        if figures:
            fig = dest / f"{stem}.png"
            _figure(fig, series, f"sample {sample}, {name}: {status}")
        st = stored_rows.get(name)
        matches = None if st is None else all(_same(m[k], st[k]) for k in METRICS)
        res.append(Replay(sample, name, status, error, m, st, matches, csv, fig))
    return res
