"""Model files: the TOML schema, its validation, and the :class:`Model` wrapper.

A model file is validated completely before anything is built; every refusal
raises :class:`ModelError` naming the file and the field (``arm.links[1].mass``).
Physical checks (positive masses, symmetric positive-definite inertias, a proper
base rotation) are made again by the Rust core's constructor.
"""

from __future__ import annotations

import hashlib
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import _core

ModelError = _core.ModelError
MAX_LINKS: int = _core.MAX_LINKS

_TOP_KEYS = {"name": False, "gravity": False, "uav": True, "rotors": True, "arm": True}
_UAV_KEYS = {"mass": True, "inertia": True}
_ROTOR_KEYS = {
    "arm_length": True,
    "thrust_coeff": True,
    "torque_coeff": True,
    "min_speed": True,
    "max_speed": True,
}
_ARM_KEYS = {"base_position": True, "base_rotation": True, "links": True}
_LINK_KEYS = {"dh": True, "mass": True, "com": True, "inertia": True}
_DH_KEYS = {"a": True, "alpha": True, "d": True, "theta_offset": False}


@dataclass(frozen=True)
class Rotors:
    """eq22 hex-rotor parameters (layout in NOTES.md / README)."""

    arm_length: float
    thrust_coeff: float
    torque_coeff: float
    min_speed: float
    max_speed: float


@dataclass(frozen=True)
class Link:
    """One revolute link: standard DH row and rigid-body inertia in Σ_j."""

    a: float
    alpha: float
    d: float
    theta_offset: float
    mass: float
    com: np.ndarray  # (3,), m, in Σ_j
    inertia: np.ndarray  # (3, 3), kg m², about the link CoM, in Σ_j


class _Checker:
    def __init__(self, source: str):
        self.source = source

    def fail(self, field: str, msg: str) -> ModelError:
        return ModelError(f"{self.source}: {field}: {msg}")

    def table(self, value: Any, field: str, keys: Mapping[str, bool]) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            raise self.fail(field, f"expected a table, got {type(value).__name__}")
        for k in value:
            if k not in keys:
                allowed = ", ".join(sorted(keys))
                raise self.fail(_join(field, k), f"unknown key (allowed: {allowed})")
        for k, required in keys.items():
            if required and k not in value:
                raise self.fail(_join(field, k), "missing required field")
        return value

    def number(self, value: Any, field: str, *, positive: bool = False,
               nonneg: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(field, f"expected a number, got {type(value).__name__}")
        x = float(value)
        if not math.isfinite(x):
            raise self.fail(field, f"must be finite, got {value!r}")
        if positive and not x > 0.0:
            raise self.fail(field, f"must be positive, got {value!r}")
        if nonneg and x < 0.0:
            raise self.fail(field, f"must be non-negative, got {value!r}")
        return x

    def vector(self, value: Any, field: str, n: int) -> np.ndarray:
        if not isinstance(value, list) or len(value) != n:
            got = f"length {len(value)}" if isinstance(value, list) else type(value).__name__
            raise self.fail(field, f"expected an array of {n} numbers, got {got}")
        return np.array([self.number(v, f"{field}[{i}]") for i, v in enumerate(value)])

    def matrix3(self, value: Any, field: str, *, inertia: bool = False) -> np.ndarray:
        if not isinstance(value, list) or len(value) != 3:
            got = f"{len(value)} rows" if isinstance(value, list) else type(value).__name__
            raise self.fail(field, f"expected a 3x3 array, got {got}")
        m = np.array([self.vector(r, f"{field}[{i}]", 3) for i, r in enumerate(value)])
        if inertia:
            scale = max(float(np.abs(m).max()), np.finfo(float).tiny)
            if float(np.abs(m - m.T).max()) > 1e-9 * scale:
                raise self.fail(field, "inertia must be symmetric")
            eig = np.linalg.eigvalsh(0.5 * (m + m.T))
            if eig.min() <= 0.0:
                raise self.fail(field, f"inertia must be positive definite (eigenvalues {eig})")
            if eig.sum() < 2.0 * eig.max() * (1.0 - 1e-12):
                raise self.fail(
                    field,
                    f"principal moments {eig} violate the triangle inequality "
                    "(no rigid body has this inertia)",
                )
        return m


def _join(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


class Model:
    """A validated platform: UAV, hex-rotor and arm.

    Holds the parameters as numpy arrays and the Rust core's model
    (:attr:`core`); the kinematic and disturbance methods run in Rust.
    """

    def __init__(self, data: Mapping[str, Any], source: str = "<dict>",
                 sha256: str | None = None):
        c = _Checker(source)
        top = c.table(data, "", _TOP_KEYS)
        name = top.get("name", Path(source).stem if source != "<dict>" else "unnamed")
        if not isinstance(name, str):
            raise c.fail("name", f"expected a string, got {type(name).__name__}")
        self.name: str = name
        self.source: str = source
        self.gravity: float = c.number(top.get("gravity", 9.81), "gravity", positive=True)
        uav = c.table(top["uav"], "uav", _UAV_KEYS)
        self.mass_uav: float = c.number(uav["mass"], "uav.mass", positive=True)
        self.uav_inertia: np.ndarray = c.matrix3(uav["inertia"], "uav.inertia", inertia=True)
        r = c.table(top["rotors"], "rotors", _ROTOR_KEYS)
        self.rotors = Rotors(
            arm_length=c.number(r["arm_length"], "rotors.arm_length", positive=True),
            thrust_coeff=c.number(r["thrust_coeff"], "rotors.thrust_coeff", positive=True),
            torque_coeff=c.number(r["torque_coeff"], "rotors.torque_coeff", positive=True),
            min_speed=c.number(r["min_speed"], "rotors.min_speed", nonneg=True),
            max_speed=c.number(r["max_speed"], "rotors.max_speed", positive=True),
        )
        if self.rotors.max_speed <= self.rotors.min_speed:
            raise c.fail("rotors.max_speed", "must be greater than rotors.min_speed")
        arm = c.table(top["arm"], "arm", _ARM_KEYS)
        self.base_position: np.ndarray = c.vector(arm["base_position"], "arm.base_position", 3)
        rot = c.matrix3(arm["base_rotation"], "arm.base_rotation")
        if np.abs(rot.T @ rot - np.eye(3)).max() > 1e-9 or np.linalg.det(rot) < 0:
            raise c.fail("arm.base_rotation", "must be a proper rotation (orthonormal, det +1)")
        self.base_rotation: np.ndarray = rot
        links = arm["links"]
        if not isinstance(links, list) or not links:
            raise c.fail("arm.links", "expected a non-empty array of tables [[arm.links]]")
        if len(links) > MAX_LINKS:
            raise c.fail("arm.links", f"{len(links)} links, more than MAX_LINKS = {MAX_LINKS}")
        self.links: list[Link] = []
        for j, raw in enumerate(links):
            f = f"arm.links[{j}]"
            lk = c.table(raw, f, _LINK_KEYS)
            dh = c.table(lk["dh"], f"{f}.dh", _DH_KEYS)
            self.links.append(
                Link(
                    a=c.number(dh["a"], f"{f}.dh.a"),
                    alpha=c.number(dh["alpha"], f"{f}.dh.alpha"),
                    d=c.number(dh["d"], f"{f}.dh.d"),
                    theta_offset=c.number(dh.get("theta_offset", 0.0), f"{f}.dh.theta_offset"),
                    mass=c.number(lk["mass"], f"{f}.mass", positive=True),
                    com=c.vector(lk["com"], f"{f}.com", 3),
                    inertia=c.matrix3(lk["inertia"], f"{f}.inertia", inertia=True),
                )
            )
        try:
            self.core: _core.Model = _core.Model(
                gravity=self.gravity,
                uav_mass=self.mass_uav,
                uav_inertia=self.uav_inertia,
                arm_length=self.rotors.arm_length,
                thrust_coeff=self.rotors.thrust_coeff,
                torque_coeff=self.rotors.torque_coeff,
                min_speed=self.rotors.min_speed,
                max_speed=self.rotors.max_speed,
                base_position=self.base_position,
                base_rotation=self.base_rotation,
                dh=self.dh_table,
                link_mass=np.array([lk.mass for lk in self.links]),
                link_com=np.array([lk.com for lk in self.links]),
                link_inertia=np.array([lk.inertia for lk in self.links]),
            )
        except ModelError as e:  # the core's own physical checks
            raise ModelError(f"{source}: {e}") from None
        self.sha256: str = sha256 if sha256 is not None else hashlib.sha256(
            repr(sorted(_flatten(data))).encode()).hexdigest()

    # ---- mass properties -------------------------------------------------
    @property
    def n_links(self) -> int:
        return len(self.links)

    @property
    def mass_arm(self) -> float:
        return self.core.mass_arm

    @property
    def mass_total(self) -> float:
        return self.core.mass_total

    @property
    def dh_table(self) -> np.ndarray:
        """(n, 4): a, alpha, d, theta_offset per link."""
        return np.array([[lk.a, lk.alpha, lk.d, lk.theta_offset] for lk in self.links])

    # ---- kinematics and variable inertia parameters (Rust) ---------------
    def inertia_params(self, q, qd, qdd=None) -> _core.InertiaParams:
        """eq15-eq17: r_oc, ṙ_oc, r̈_oc (None without qdd), I_man, İ_man in Σ_B about O."""
        return self.core.inertia_params(q, qd, qdd)

    def link_coms(self, q) -> np.ndarray:
        """^B p_cj for each link, (n, 3), m."""
        return self.core.link_coms(q)

    def com_jacobians(self, q) -> np.ndarray:
        """eq14 ^B J_cj, (n, 6, n): rows linear velocity then angular velocity."""
        return self.core.com_jacobians(q)

    def disturbance(self, q, qd, qdd, euler, body_rate, body_rate_dot, v_dot,
                    exact: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """eq20/eq21: (F_dis in NED [N], τ_dis in Σ_B about O [N m]).

        ``v_dot`` is the UAV's acceleration in NED, not the accelerometer's
        specific force. ``exact=True`` uses the exact angular momentum of the
        arm instead of the eq9 approximation.
        """
        return self.core.disturbance(q, qd, qdd, euler, body_rate, body_rate_dot, v_dot, exact)

    def __repr__(self) -> str:
        return (f"Model(name={self.name!r}, n_links={self.n_links}, "
                f"mass_total={self.mass_total:.4g} kg)")


def _flatten(d: Any, prefix: str = "") -> list[tuple[str, str]]:
    if isinstance(d, Mapping):
        out: list[tuple[str, str]] = []
        for k, v in d.items():
            out += _flatten(v, f"{prefix}.{k}")
        return out
    if isinstance(d, list):
        out = []
        for i, v in enumerate(d):
            out += _flatten(v, f"{prefix}[{i}]")
        return out
    return [(prefix, repr(d))]


_KEY_LINE = re.compile(r"^\s*([A-Za-z0-9_\-]+)\s*=")
_TABLE_LINE = re.compile(r"^\s*(\[\[?)\s*([A-Za-z0-9_.\-]+)\s*\]\]?")
_AT_LINE = re.compile(r"at line (\d+)")


def _field_at_error(text: str, message: str) -> str:
    """The schema path (``arm.links[1].inertia``) of the key on the line a
    TOML syntax error points at (the last key for "end of document")."""
    lines = text.splitlines()
    m = _AT_LINE.search(message)
    upto = int(m.group(1)) if m else len(lines)
    table, counts, field = "", {}, ""
    for line in lines[:upto]:
        code = line.split("#", 1)[0]
        t = _TABLE_LINE.match(code)
        if t:
            name = t.group(2)
            if t.group(1) == "[[":
                counts[name] = counts.get(name, -1) + 1
                table = f"{name}[{counts[name]}]"
            else:
                table = name
            field = table
            continue
        k = _KEY_LINE.match(code)
        if k:
            field = f"{table}.{k.group(1)}" if table else k.group(1)
    return field


def load_model(path: str | Path) -> Model:
    """Load and validate a model TOML file (schema in the README)."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as e:
        raise ModelError(f"{p}: cannot read model file: {e.strerror or e}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ModelError(f"{p}: not UTF-8 text ({e.reason} at byte {e.start})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        where = _field_at_error(text, str(e))
        where = f"{where}: " if where else ""
        raise ModelError(f"{p}: {where}invalid TOML: {e}") from None
    return Model(data, source=str(p), sha256=hashlib.sha256(raw).hexdigest())
