"""The campaign report: survival, metric quantiles, paired ratios, sensitivities.

Written under ``DIR``: ``report.md`` and the figures ``cdf_max_e_p.png``
(CDF of max |e_p| per controller) and ``max_e_p_vs_parameters.png``.
Quantiles are over the runs that did not raise (status ``ok`` or ``lost``);
the paired ratios divide a controller's metric by the reference controller's
(the first in the spec) on the same sample; the sensitivity is Spearman's rank
correlation of a metric with a parameter's drawn value over one controller's runs.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from . import storage
from .flight import METRICS
from .spec import CampaignSpec

QUANTILES = (0.5, 0.9, 0.99)
#: Metrics tabulated (``survived`` is the survival rate, ``flown_s`` is left out).
TABLE_METRICS = tuple(m for m in METRICS if m not in ("survived", "flown_s"))
RATIO_METRICS = ("max_e_p", "mean_e_x", "mean_e_y", "mean_e_z", "mean_e_yaw")
WORST = 10


def _columns(out: Path, spec: CampaignSpec) -> dict[str, np.ndarray]:
    table = storage.read_runs(out, spec)
    cols: dict[str, np.ndarray] = {}
    for name in table.column_names:
        vals = table.column(name).to_pylist()
        if name in ("controller", "status", "error", "host", "worker"):
            cols[name] = np.array(vals, dtype=object)
        elif name == "survived":
            cols[name] = np.array(vals, dtype=bool)
        else:
            cols[name] = np.array([math.nan if v is None else v for v in vals], dtype=float)
    return cols


def spearman(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rank correlation (average ranks for ties); NaN if undefined."""
    from scipy.stats import rankdata

    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3:
        return math.nan
    rx, ry = rankdata(x[ok]), rankdata(y[ok])
    if rx.std() == 0.0 or ry.std() == 0.0:
        return math.nan
    return float(np.corrcoef(rx, ry)[0, 1])


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "–" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def _table(header: list[str], rows: list[list[Any]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(_fmt(v) for v in r) + " |" for r in rows]
    return "\n".join(out) + "\n"


def summarise(out: Path, spec: CampaignSpec | None = None) -> dict[str, Any]:
    """The report's numbers (also used by the tests)."""
    spec = spec if spec is not None else storage.load_spec(out)
    c = _columns(out, spec)
    names = [k.name for k in spec.controllers]
    res: dict[str, Any] = {"controllers": {}, "ratios": {}, "spearman": {}}
    for name in names:
        sel = c["controller"] == name
        flown = sel & (c["status"] != "error")
        row: dict[str, Any] = {
            "runs": int(sel.sum()),
            "errors": int((sel & ~flown).sum()),
            "lost": int((sel & (c["status"] == "lost")).sum()),
            "survival": float(c["survived"][sel].mean()) if sel.any() else math.nan,
        }
        for m in TABLE_METRICS:
            v = c[m][flown]
            v = v[np.isfinite(v)]
            for q in QUANTILES:
                row[f"{m}_p{round(q * 100)}"] = float(np.quantile(v, q)) if len(v) else math.nan
            row[f"{m}_max"] = float(v.max()) if len(v) else math.nan
        res["controllers"][name] = row
        res["spearman"][name] = {
            (m, p.name): spearman(c[storage.param_column(p.name)][flown], c[m][flown])
            for m in TABLE_METRICS
            for p in spec.parameters
        }
    ref = names[0]
    by_key = {
        (int(s), str(k)): i
        for i, (s, k) in enumerate(zip(c["sample"], c["controller"], strict=True))
    }
    for name in names[1:]:
        pairs = [
            (by_key[(s, name)], by_key[(s, ref)])
            for (s, k) in by_key
            if k == name and (s, ref) in by_key
        ]
        ratios: dict[str, dict[str, float]] = {}
        for m in RATIO_METRICS:
            a = np.array([c[m][i] for i, _ in pairs])
            b = np.array([c[m][j] for _, j in pairs])
            ok = np.isfinite(a) & np.isfinite(b) & (b > 0)
            r = a[ok] / b[ok]
            ratios[m] = {
                "pairs": int(ok.sum()),
                "p10": float(np.quantile(r, 0.1)) if len(r) else math.nan,
                "p50": float(np.quantile(r, 0.5)) if len(r) else math.nan,
                "p90": float(np.quantile(r, 0.9)) if len(r) else math.nan,
                "better": float((r < 1.0).mean()) if len(r) else math.nan,
            }
        res["ratios"][name] = ratios
    order = np.argsort(-np.where(np.isfinite(c["max_e_p"]), c["max_e_p"], np.inf), kind="stable")
    res["worst"] = [
        {
            "sample": int(c["sample"][i]),
            "controller": str(c["controller"][i]),
            "status": str(c["status"][i]),
            "max_e_p": float(c["max_e_p"][i]),
            "error": str(c["error"][i]),
            **{p.name: float(c[storage.param_column(p.name)][i]) for p in spec.parameters},
        }
        for i in order[:WORST]
    ]
    res["reference"] = ref
    res["columns"] = c
    return res


def _figures(out: Path, spec: CampaignSpec, res: dict[str, Any]) -> list[str]:
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = res["columns"]
    made = []
    fig, ax = plt.subplots(figsize=(6, 4))
    for k in spec.controllers:
        v = np.sort(c["max_e_p"][(c["controller"] == k.name) & np.isfinite(c["max_e_p"])])
        if len(v):
            ax.step(v, np.arange(1, len(v) + 1) / len(v), where="post", label=k.name)
    ax.axvline(spec.metrics.loss_radius, color="k", lw=0.8, ls="--", label="loss radius")
    ax.set_xscale("log")
    ax.set_xlabel("max |e_p| (m)")
    ax.set_ylabel("fraction of runs")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"campaign {spec.name}: CDF of max |e_p|")
    fig.tight_layout()
    _save(fig, out / "cdf_max_e_p.png")
    plt.close(fig)
    made.append("cdf_max_e_p.png")
    if spec.parameters:
        n = len(spec.parameters)
        cols = min(n, 3)
        rows = math.ceil(n / cols)
        fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
        for a, p in zip(axes.flat, spec.parameters, strict=False):
            for k in spec.controllers:
                sel = c["controller"] == k.name
                a.plot(
                    c[storage.param_column(p.name)][sel], c["max_e_p"][sel], ".", ms=3, label=k.name
                )
            a.set_xlabel(p.name)
            a.set_ylabel("max |e_p| (m)")
            a.set_yscale("log")
            a.grid(alpha=0.3)
        for a in list(axes.flat)[n:]:
            a.set_visible(False)
        axes[0][0].legend(fontsize=7)
        fig.tight_layout()
        _save(fig, out / "max_e_p_vs_parameters.png")
        plt.close(fig)
        made.append("max_e_p_vs_parameters.png")
    return made


def _save(fig: Any, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)


def write_report(out: str | Path, figures: bool = True) -> Path:
    """Write ``DIR/report.md`` (and the figures); returns its path."""
    out = Path(out)
    spec = storage.load_spec(out)
    res = summarise(out, spec)
    names = [k.name for k in spec.controllers]
    total = sum(r["runs"] for r in res["controllers"].values())
    md = [
        f"# Campaign {spec.name}\n",
        f"{total} runs stored of {spec.samples * len(names)} "
        f"({spec.samples} samples x {len(names)} controllers), {spec.duration:g} s flights "
        f"at {1 / spec.dt:g} Hz. Spec hash `{spec.spec_hash[:16]}`.\n",
        "## Survival and metric quantiles\n",
        f"Survival: airborne with |p − p_d| < {spec.metrics.loss_radius:g} m throughout. "
        f"Quantiles over the runs that did not raise; statistics from t = "
        f"{spec.metrics.skip:g} s; settle band {spec.metrics.settle_band:g} m.\n",
    ]
    header = ["controller", "runs", "survival", "lost", "errors"]
    rows = [
        [n, r["runs"], r["survival"], r["lost"], r["errors"]] for n, r in res["controllers"].items()
    ]
    md.append(_table(header, rows))
    for m in TABLE_METRICS:
        header = ["controller", *[f"p{round(q * 100)}" for q in QUANTILES], "max"]
        rows = [
            [n, *[r[f"{m}_p{round(q * 100)}"] for q in QUANTILES], r[f"{m}_max"]]
            for n, r in res["controllers"].items()
        ]
        md.append(f"\n**{m}**\n\n" + _table(header, rows))
    if res["ratios"]:
        md.append(f"\n## Paired comparison against `{res['reference']}` (same samples)\n")
        md.append(
            "Ratio = metric of the controller / metric of the reference on one sample; "
            "`better` = fraction of samples with ratio < 1.\n"
        )
        header = ["controller", "metric", "pairs", "p10", "p50", "p90", "better"]
        rows = [
            [n, m, v["pairs"], v["p10"], v["p50"], v["p90"], v["better"]]
            for n, rs in res["ratios"].items()
            for m, v in rs.items()
        ]
        md.append(_table(header, rows))
    if spec.parameters:
        md.append("\n## Sensitivity (Spearman rank correlation with each parameter)\n")
        for n in names:
            header = ["metric", *[f"`{p.name}`" for p in spec.parameters]]
            rows = [
                [m, *[res["spearman"][n][(m, p.name)] for p in spec.parameters]]
                for m in TABLE_METRICS
            ]
            md.append(f"\n**{n}**\n\n" + _table(header, rows))
    md.append(f"\n## Worst {WORST} runs by max |e_p|\n")
    header = [
        "sample",
        "controller",
        "status",
        "max_e_p",
        *[p.name for p in spec.parameters],
        "error",
    ]
    rows = [
        [
            w["sample"],
            w["controller"],
            w["status"],
            w["max_e_p"],
            *[w[p.name] for p in spec.parameters],
            w["error"][:80],
        ]
        for w in res["worst"]
    ]
    md.append(_table(header, rows))
    md.append("\nReplay one: `aerman campaign replay DIR SAMPLE --controller NAME`.\n")
    if figures and total:
        md.append("\n## Figures\n")
        md += [f"\n![{f}]({f})\n" for f in _figures(out, spec, res)]
    path = out / "report.md"
    tmp = path.with_name(".report.md.tmp")
    tmp.write_text("\n".join(md))
    os.replace(tmp, path)
    return path
