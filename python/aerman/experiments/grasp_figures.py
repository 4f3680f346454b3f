"""The figures of the grasp experiment (:mod:`.grasp`, docs/grasp.md)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .common import pyplot, save_figure
from .grasp import COM_TOL, CONTROLLERS, IDENTIFY_BY, MASS_TOL, T_GRASP, payload_of

if TYPE_CHECKING:
    from .grasp import Flight

COLORS = {
    "off": "C3",
    "nominal": "C1",
    "identify": "C0",
    "oracle": "C2",
    "nominal+dob": "C4",
    "identify+dob": "C9",
    "oracle+dob": "C8",
}


def figures(flights: Sequence[Flight], out: Path, stem: str, tag: str) -> list[Path]:
    """``stem_estimate.png`` (mass and CoM error of (c) against time),
    ``stem_position.png`` (|e_xy| per controller and payload) and
    ``stem_tau.png`` (torque residual: bias states versus identified model)."""
    plt = pyplot()
    paths = [out / f"{stem}_{k}.png" for k in ("estimate", "position", "tau")]
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for f in (f for f in flights if f.job.controller == "identify"):
        mass, com = payload_of(f.job.payload)
        dt = f.t - T_GRASP
        keep = dt >= 0
        lab = f"{mass:g} kg"
        axes[0].plot(dt[keep], 100 * np.abs(f.mass_hat[keep] - mass) / mass, lw=0.9, label=lab)
        c_err = 1e3 * np.linalg.norm(f.com_hat[keep] - np.array(com), axis=1)
        axes[1].plot(dt[keep], c_err, lw=0.9, label=lab)
    axes[0].axhline(100 * MASS_TOL, color="k", ls="--", lw=0.8)
    axes[1].axhline(1e3 * COM_TOL, color="k", ls="--", lw=0.8)
    for ax in axes:
        ax.axvline(IDENTIFY_BY, color="k", ls=":", lw=0.8)
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("|m̂ − m| / m (%)")
    axes[1].set_ylabel("|ĉ − c| (mm)")
    axes[1].set_xlabel("time after the grasp (s)")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Payload identification (c) ({tag})")
    fig.tight_layout()
    save_figure(fig, paths[0])
    plt.close(fig)
    payloads = sorted({f.job.payload for f in flights if f.job.payload is not None})
    fig, axes = plt.subplots(1, len(payloads), figsize=(5 * len(payloads), 4), squeeze=False)
    for ax, p in zip(axes[0], payloads, strict=True):
        for f in (f for f in flights if f.job.payload == p):
            exy = np.hypot(f.error[:, 0], f.error[:, 1])
            ax.plot(f.t, exy, lw=0.7, color=COLORS[f.job.controller], label=f.job.controller)
        ax.axvline(T_GRASP, color="k", ls=":", lw=0.8)
        ax.set_title(f"payload {payload_of(p)[0]:g} kg")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("|e_xy| (m)")
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(f"Horizontal position error, grasp at {T_GRASP:g} s ({tag})")
    fig.tight_layout()
    save_figure(fig, paths[1])
    plt.close(fig)
    heavy = max(payloads)
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    t0 = T_GRASP + IDENTIFY_BY
    for f in flights:
        if f.job.payload != heavy or f.job.controller == "off":
            continue
        keep = (f.t >= t0) & (f.t <= t0 + 6.0)
        style = {"lw": 0.8, "color": COLORS[f.job.controller], "label": f.job.controller}
        axes[0].plot(f.t[keep], 1e3 * f.error[keep, 0], **style)
        axes[1].plot(f.t[keep], 1e3 * f.error[keep, 1], **style)
        if not CONTROLLERS[f.job.controller][3]:  # τ̂ of the model only (see statistics)
            axes[2].plot(f.t[keep], f.tau_residual[keep, 1], **style)
    axes[0].set_ylabel("e_x (mm)")
    axes[1].set_ylabel("e_y (mm)")
    axes[2].set_ylabel("τ_dis,y − τ̂_y (N m)")
    axes[2].set_xlabel("t (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, ncol=3)
    axes[2].legend(fontsize=8, ncol=3)
    fig.suptitle(
        f"Payload {payload_of(heavy)[0]:g} kg, arm moving: position error and the "
        f"torque the model misses ({tag})"
    )
    fig.tight_layout()
    save_figure(fig, paths[2])
    plt.close(fig)
    return paths
