"""Error measures of an estimated disturbance against a measured one.

MAPD is the paper's index (Table 1): mean |(est − meas) / meas| × 100 %. It
divides by the measured value and blows up where the signal crosses zero, so
it is reported with a masked MAPD (samples with |meas| below a fraction of the
axis RMS are skipped) and NRMSE = rms(est − meas) / rms(meas).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

#: One row of :func:`axis_table`: ``axis`` (str), ``mapd_pct``,
#: ``masked_mapd_pct`` (%) and ``nrmse`` (floats).
AxisRow = dict[str, Any]


def mapd(est: np.ndarray, meas: np.ndarray) -> float:
    """Mean absolute percentage deviation, %, as the paper defines it."""
    est, meas = np.asarray(est, float), np.asarray(meas, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.abs((est - meas) / meas)
    return float(np.mean(r) * 100.0)


def masked_mapd(est: np.ndarray, meas: np.ndarray, fraction: float = 0.1) -> float:
    """MAPD over the samples where |meas| ≥ fraction × rms(meas), %."""
    est, meas = np.asarray(est, float), np.asarray(meas, float)
    rms = np.sqrt(np.mean(meas**2))
    keep = (np.abs(meas) >= fraction * rms) & (meas != 0.0)
    if not keep.any():
        return float("nan")
    return float(np.mean(np.abs((est[keep] - meas[keep]) / meas[keep])) * 100.0)


def nrmse(est: np.ndarray, meas: np.ndarray) -> float:
    """rms(est − meas) / rms(meas)."""
    est, meas = np.asarray(est, float), np.asarray(meas, float)
    den = np.sqrt(np.mean(meas**2))
    return float(np.sqrt(np.mean((est - meas) ** 2)) / den) if den > 0 else float("nan")


def axis_table(
    est: np.ndarray, meas: np.ndarray, names: Sequence[str] = ("x", "y", "z")
) -> list[AxisRow]:
    """Per-axis MAPD, masked MAPD and NRMSE for (N, 3) arrays."""
    rows = []
    for i, name in enumerate(names):
        rows.append(
            {
                "axis": name,
                "mapd_pct": mapd(est[:, i], meas[:, i]),
                "masked_mapd_pct": masked_mapd(est[:, i], meas[:, i]),
                "nrmse": nrmse(est[:, i], meas[:, i]),
            }
        )
    return rows


def format_table(title: str, rows: list[AxisRow]) -> str:
    """A Markdown table of :func:`axis_table` rows."""
    out = [f"{title}", "", "| axis | MAPD (%) | masked MAPD (%) | NRMSE |", "|---|---|---|---|"]
    for r in rows:
        out.append(
            f"| {r['axis']} | {r['mapd_pct']:.2f} | {r['masked_mapd_pct']:.2f} | {r['nrmse']:.4f} |"
        )
    return "\n".join(out)
