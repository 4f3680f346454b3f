"""PX4's rotor geometry parameters ↔ a model's ``[rotors]`` table
(docs/platforms.md#px4).

PX4 (control allocator, ``ActuatorEffectivenessRotors``) describes rotor i
(0-based) by ``CA_ROTORi_PX, PY, PZ`` (position, FRD body frame, m),
``CA_ROTORi_AX, AY, AZ`` (thrust axis), ``CA_ROTORi_CT`` (thrust at full
normalised command, N) and ``CA_ROTORi_KM`` (moment-to-thrust ratio, m, its
sign the spin: positive = counter-clockwise seen from above); the
effectiveness of one rotor per unit command is thrust ``CT a`` and moment
``CT p × a − CT KM a``. PX4's body frame is FRD like Σ_B, so positions and
axes are copied, and with the normalised command ``u = ω²/ω_max²``:

    CT = c_T ω_max²,    KM = s c_τ / c_T,
    c_T = CT / ω_max²,  c_τ = |KM| c_T,  s = sign(KM).

``ω_max`` (``rotors.max_speed``) is not a PX4 parameter: reading a file needs
it (and ``min_speed``) from the caller.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from . import _core
from .urdf.toml import _table

__all__ = ["from_params", "parse_params", "rotors_toml", "to_params"]

_FIELDS = ("PX", "PY", "PZ", "AX", "AY", "AZ", "CT", "KM")


def to_params(model: Any) -> str:
    """A PX4 parameter file (QGroundControl's tab-separated format: vehicle id,
    component id, name, value, type; 6 = int32, 9 = float) of ``model``'s rotors."""
    g = _core.rotor_geometry(model)
    wmax2 = float(model.rotors.max_speed) ** 2
    n = len(g["spin"])
    lines = [
        f"# PX4 rotor geometry of the aerman model {model.name!r} (docs/platforms.md#px4):",
        "# CT = c_T max_speed^2, KM = spin c_tau / c_T,"
        f" max_speed = {model.rotors.max_speed!r} rad/s",
        "# Vehicle-Id\tComponent-Id\tName\tValue\tType",
        f"1\t1\tCA_ROTOR_COUNT\t{n}\t6",
    ]
    for i in range(n):
        ct = float(g["thrust_coeff"][i])
        vals = [
            *map(float, g["position"][i]),
            *map(float, g["axis"][i]),
            ct * wmax2,
            float(g["spin"][i]) * float(g["torque_coeff"][i]) / ct,
        ]
        for f, v in zip(_FIELDS, vals, strict=True):
            lines.append(f"1\t1\tCA_ROTOR{i}_{f}\t{v!r}\t9")
    return "\n".join(lines) + "\n"


def parse_params(text: str, source: str = "<params>") -> dict[str, float]:
    """Name → value of a PX4 parameter file: QGroundControl's format
    (``vehicle component NAME VALUE type``) or ``param set NAME VALUE``
    lines; ``#`` comments and blank lines skipped."""
    out: dict[str, float] = {}
    for k, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        parts = line.split()
        if parts[:2] == ["param", "set"] and len(parts) >= 4:
            name, value = parts[2], parts[3]
        elif len(parts) >= 4:
            name, value = parts[2], parts[3]
        else:
            raise ValueError(f"{source}: line {k}: not a parameter line: {raw!r}")
        try:
            out[name] = float(value)
        except ValueError:
            raise ValueError(f"{source}: line {k}: {name}: not a number: {value!r}") from None
    return out


def from_params(
    params: Mapping[str, float], max_speed: float, min_speed: float, source: str = "<params>"
) -> dict[str, Any]:
    """The ``[rotors]`` table of PX4's ``CA_ROTOR*`` parameters with the given
    speed range (rad/s): shared coefficients when every rotor has the same,
    per-rotor ones otherwise."""
    if not (math.isfinite(max_speed) and max_speed > 0.0):
        raise ValueError(f"max_speed: must be a positive number of rad/s, got {max_speed!r}")
    if "CA_ROTOR_COUNT" not in params:
        raise ValueError(f"{source}: CA_ROTOR_COUNT: missing")
    n = int(params["CA_ROTOR_COUNT"])
    if n != params["CA_ROTOR_COUNT"] or not 4 <= n <= _core.MAX_ROTORS:
        raise ValueError(
            f"{source}: CA_ROTOR_COUNT: must be an integer from 4 to {_core.MAX_ROTORS}, "
            f"got {params['CA_ROTOR_COUNT']!r}"
        )
    wmax2 = max_speed**2
    rows = []
    for i in range(n):
        v = {}
        for f in _FIELDS:
            name = f"CA_ROTOR{i}_{f}"
            if name not in params:
                raise ValueError(f"{source}: {name}: missing")
            v[f] = float(params[name])
        if not v["CT"] > 0.0:
            raise ValueError(f"{source}: CA_ROTOR{i}_CT: must be positive, got {v['CT']!r}")
        if v["KM"] == 0.0:
            raise ValueError(f"{source}: CA_ROTOR{i}_KM: must not be 0 (its sign is the spin)")
        axis = np.array([v["AX"], v["AY"], v["AZ"]])
        norm = float(np.linalg.norm(axis))
        if not norm > 0.0:
            raise ValueError(f"{source}: CA_ROTOR{i}_AX..AZ: the axis is zero")
        ct = v["CT"] / wmax2
        rows.append(
            {
                "position": [v["PX"], v["PY"], v["PZ"]],
                "axis": (axis / norm).tolist(),  # PX4 normalises the axis too
                "spin": 1 if v["KM"] > 0.0 else -1,
                "thrust_coeff": ct,
                "torque_coeff": abs(v["KM"]) * ct,
            }
        )
    table: dict[str, Any] = {}
    for k in ("thrust_coeff", "torque_coeff"):
        vals = {r[k] for r in rows}
        table[k] = rows[0][k]
        if len(vals) == 1:
            for r in rows:
                del r[k]
    table["min_speed"] = float(min_speed)
    table["max_speed"] = float(max_speed)
    table["rotor"] = rows
    return table


def rotors_toml(table: Mapping[str, Any], source: str) -> str:
    """The ``[rotors]`` table as TOML text (``[[rotors.rotor]]`` entries)."""
    out = [f"# [rotors] from the PX4 parameters of {source} (docs/platforms.md#px4)."]
    _table("rotors", table, out, "[rotors]")
    return "\n".join(out) + "\n"
