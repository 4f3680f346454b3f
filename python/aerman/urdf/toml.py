"""A self-contained model file (TOML text) from a :class:`UrdfPlatform`: the
``[uav]`` and ``[arm]`` tables with the placements written out, and a
``[rotors]`` table copied in when one is given (a URDF has none).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from .platform import UrdfPlatform


def _value(v: Any, where: str) -> str:
    """One TOML value: numbers exactly (``repr``), strings, arrays, inline tables."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"{where}: {v!r} is not finite")
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, Mapping):
        inner = ", ".join(f"{k} = {_value(x, f'{where}.{k}')}" for k, x in v.items())
        return "{ " + inner + " }"
    if isinstance(v, Sequence):
        return "[" + ", ".join(_value(x, f"{where}[{i}]") for i, x in enumerate(v)) + "]"
    raise ValueError(f"{where}: {type(v).__name__} cannot be written to TOML")


def _table(name: str, table: Mapping[str, Any], out: list[str], header: str) -> None:
    """``header`` (``[name]`` or ``[[name]]``), then the scalars, then sub-tables and
    arrays of tables."""
    out.append(header)
    nested: list[tuple[str, Any, bool]] = []
    for k, v in table.items():
        if isinstance(v, Mapping) and k != "placement":
            nested.append((k, v, False))
        elif isinstance(v, list) and v and all(isinstance(x, Mapping) for x in v):
            nested.append((k, v, True))
        else:
            out.append(f"{k} = {_value(v, f'{name}.{k}')}")
    for k, v, many in nested:
        if many:
            for row in v:
                _table(f"{name}.{k}", row, out, f"[[{name}.{k}]]")
        else:
            _table(f"{name}.{k}", v, out, f"[{name}.{k}]")


def to_toml(platform: UrdfPlatform, rotors: Mapping[str, Any] | None = None) -> str:
    """The model file of ``platform`` (docs/platforms.md#urdf); ``rotors`` is the
    ``[rotors]`` table to copy in, or None for a file without one (it says so)."""
    d = platform.to_model_dict()
    out = [
        f"# Written from the URDF {platform.file} (base link {platform.base_link!r}).",
        "# Σ_B: the base link's axes with y and z negated (FLU → FRD), origin O at the CoM of",
        f"# the UAV's rigid body ({', '.join(platform.uav_links)}), which sits at",
        f"# {platform.origin_in_base_link.tolist()} m in the base link's frame.",
        "# Each link: placement (joint frame in the previous one, Σ_B for the first) then a",
        "# rotation q about the local z, with the URDF's sign of q.",
    ]
    if platform.dropped_joints:
        out.append(f"# Left out (no mass below them): {', '.join(platform.dropped_joints)}.")
    out.append(f"name = {_value(d['name'], 'name')}")
    out.append("")
    _table("uav", d["uav"], out, "[uav]")
    out.append("")
    if rotors is None:
        out.append("# No [rotors] table: a URDF does not give the rotors; add one before use.")
    else:
        _table("rotors", rotors, out, "[rotors]")
    for lk, row in zip(platform.links, d["arm"]["links"], strict=True):
        out.append("")
        out.append(f"# joint {lk.joint!r}: links {', '.join(lk.urdf_links)}")
        _table("arm.links", row, out, "[[arm.links]]")
    return "\n".join(out) + "\n"
