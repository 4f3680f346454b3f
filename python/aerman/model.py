"""Model files: the TOML schema and the :class:`Model` wrapper.

This module checks the schema and the types of a model file (known keys,
required fields, finite numbers, array shapes) with the shared reader of
:mod:`aerman.schema`.  An arm's links are DH rows (``dh``) or general joints
(``placement``), docs/platforms.md#joints; a ``[urdf]`` table reads the UAV
and the arm from a URDF file instead (docs/platforms.md#urdf).  The physical
checks (positive UAV mass and parameters, non-negative link masses,
symmetric positive-definite inertias with the triangle inequality, proper
rotations, the rotor speed range) are made once, by the Rust core's
constructor.  Every refusal raises :class:`ModelError` naming the file and
the field (``arm.links[1].mass``).
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _core
from .schema import Reader, read_toml

Mat = npt.NDArray[np.float64]

ModelError = _core.ModelError
MAX_LINKS: int = _core.MAX_LINKS

_TOP_KEYS = {
    "name": False,
    "gravity": False,
    "uav": False,
    "rotors": True,
    "arm": False,
    "urdf": False,
}
_URDF_KEYS = {"file": True, "base_link": False}
_UAV_KEYS = {"mass": True, "inertia": True}
_ROTOR_KEYS = {
    "arm_length": False,
    "rotor": False,
    "thrust_coeff": True,
    "torque_coeff": True,
    "min_speed": True,
    "max_speed": True,
    "time_constant": False,
    "slew_rate": False,
}
#: The shared parameters among the rotor keys (the core's constructor takes them).
_ROTOR_SHARED = ("thrust_coeff", "torque_coeff", "min_speed", "max_speed")
_ROTOR_ENTRY_KEYS = {
    "position": True,
    "axis": False,
    "spin": True,
    "thrust_coeff": False,
    "torque_coeff": False,
}
#: Largest number of rotors the core holds (fixed-size arrays).
MAX_ROTORS: int = _core.MAX_ROTORS


@dataclass(frozen=True)
class Rotor:
    """One ``[[rotors.rotor]]`` entry (docs/platforms.md#rotors): hub position
    (Σ_B, m), unit thrust direction (Σ_B), spin ±1 (the sign of the reaction
    torque as eq22's s_i), and optional own coefficients (None = shared)."""

    position: tuple[float, float, float]
    spin: float
    axis: tuple[float, float, float] = (0.0, 0.0, -1.0)
    thrust_coeff: float | None = None
    torque_coeff: float | None = None

    def table(self) -> dict[str, Any]:
        """The entry's ``[[rotors.rotor]]`` table."""
        out: dict[str, Any] = {
            "position": list(self.position),
            "axis": list(self.axis),
            "spin": self.spin,
        }
        for k in ("thrust_coeff", "torque_coeff"):
            v = getattr(self, k)
            if v is not None:
                out[k] = v
        return out


def _rotor_entry(c: Reader, raw: Any, i: int) -> Rotor:
    f = f"rotors.rotor[{i}]"
    e = c.table(raw, f, _ROTOR_ENTRY_KEYS)
    pos = c.vector(e["position"], f"{f}.position", 3)
    axis = c.vector(e.get("axis", [0.0, 0.0, -1.0]), f"{f}.axis", 3)
    spin = c.number(e["spin"], f"{f}.spin")
    if spin not in (1.0, -1.0):
        raise c.fail(f"{f}.spin", f"must be +1 or -1, got {e['spin']!r}")
    norm = math.sqrt(sum(v * v for v in axis))
    if abs(norm - 1.0) > 1e-6:
        raise c.fail(f"{f}.axis", f"must be a unit vector, got norm {norm:.6g}")
    coeff = {
        k: c.number(e[k], f"{f}.{k}", positive=True)
        for k in ("thrust_coeff", "torque_coeff")
        if k in e
    }
    return Rotor(
        position=(float(pos[0]), float(pos[1]), float(pos[2])),
        spin=spin,
        axis=(float(axis[0]), float(axis[1]), float(axis[2])),
        **coeff,
    )


_ARM_KEYS = {"base_position": False, "base_rotation": False, "links": True}
_LINK_KEYS = {"dh": False, "placement": False, "mass": True, "com": True, "inertia": True}
_PLACEMENT_KEYS = {"rotation": True, "translation": True}
_DH_KEYS = {"a": True, "alpha": True, "d": True, "theta_offset": False}


@dataclass(frozen=True)
class Rotors:
    """Rotor parameters: the eq22 hexarotor of ``arm_length`` (m; layout:
    docs/derivations.md#eq22) or the ``rotor`` entries (4 to MAX_ROTORS, one
    :class:`Rotor` each, docs/platforms.md#rotors); thrust and torque
    coefficients (N s², N m s²) shared by every rotor without its own, rotor
    speed range (rad/s).

    Optional rotor dynamics (docs/margins.md#lag): ``time_constant`` (s), the
    first-order lag of each rotor's speed, 0 = ideal rotors; ``slew_rate``
    (rad/s²), a limit on the rate of change of each rotor's speed, None =
    unlimited.  Their physical ranges are checked by the core.
    """

    arm_length: float | None
    thrust_coeff: float
    torque_coeff: float
    min_speed: float
    max_speed: float
    time_constant: float = 0.0
    slew_rate: float | None = None
    rotor: tuple[Rotor, ...] = ()

    def table(self) -> dict[str, Any]:
        """The ``[rotors]`` table of a model file."""
        out: dict[str, Any] = {}
        if self.arm_length is not None:
            out["arm_length"] = self.arm_length
        for k in (*_ROTOR_SHARED, "time_constant", "slew_rate"):
            v = getattr(self, k)
            if v is not None:
                out[k] = v
        if self.rotor:
            out["rotor"] = [r.table() for r in self.rotor]
        return out


@dataclass(frozen=True)
class Link:
    """One revolute link and its rigid-body inertia in Σ_j: a DH row
    (``rotation`` None) or a general joint (``rotation``, ``translation``: the
    placement in Σ_{j−1}, Σ_B for the first link, the DH row zero);
    docs/platforms.md#joints."""

    a: float
    alpha: float
    d: float
    theta_offset: float
    mass: float
    com: Mat  # (3,), m, in Σ_j
    inertia: Mat  # (3, 3), kg m², about the link CoM, in Σ_j
    rotation: Mat | None = None  # (3, 3), the placement's rotation
    translation: Mat | None = None  # (3,), m, the placement's translation

    def table(self) -> dict[str, Any]:
        """The link's ``[[arm.links]]`` table of a model file."""
        joint: dict[str, Any]
        if self.rotation is not None and self.translation is not None:
            joint = {
                "placement": {
                    "rotation": self.rotation.tolist(),
                    "translation": self.translation.tolist(),
                }
            }
        else:
            joint = {
                "dh": {
                    "a": self.a,
                    "alpha": self.alpha,
                    "d": self.d,
                    "theta_offset": self.theta_offset,
                }
            }
        return joint | {
            "mass": self.mass,
            "com": self.com.tolist(),
            "inertia": self.inertia.tolist(),
        }


class Model:
    """A validated platform: UAV, hex-rotor and arm.

    Holds the parameters as numpy arrays and the Rust core's model
    (:attr:`core`); the kinematic and disturbance methods run in Rust.
    """

    def __init__(self, data: Mapping[str, Any], source: str = "<dict>", sha256: str | None = None):
        c = Reader(source, ModelError)
        top = c.table(data, "", _TOP_KEYS)
        default_name = Path(source).stem if source != "<dict>" else "unnamed"
        self.name: str = c.string(top.get("name", default_name), "name")
        self.source: str = source
        self.gravity: float = c.number(top.get("gravity", 9.81), "gravity")
        #: The URDF file the UAV and the arm were read from, or None.
        self.urdf_file: Path | None = None
        urdf_sha = ""
        if "urdf" in top:
            top, self.urdf_file = _from_urdf(c, top, source)
            urdf_sha = hashlib.sha256(self.urdf_file.read_bytes()).hexdigest()
        for k in ("uav", "arm"):
            if k not in top:
                raise c.fail(k, "missing required field (or give a [urdf] table)")
        uav = c.table(top["uav"], "uav", _UAV_KEYS)
        self.mass_uav: float = c.number(uav["mass"], "uav.mass")
        self.uav_inertia: Mat = c.matrix(uav["inertia"], "uav.inertia", (3, 3))
        self.rotors = _rotors(c, top["rotors"])
        arm = c.table(top["arm"], "arm", _ARM_KEYS)
        # The core holds at most MAX_LINKS links (fixed-size arrays): a bound of the schema.
        links = c.array(
            arm["links"], "arm.links", min_len=1, max_len=MAX_LINKS, what="tables [[arm.links]]"
        )
        self.links: list[Link] = [_link(c, raw, j) for j, raw in enumerate(links)]
        placed = [lk.rotation is not None for lk in self.links]
        if any(placed) and not all(placed):
            j = placed.index(not placed[0])
            raise c.fail(
                f"arm.links[{j}]",
                "every link has a dh row, or every link a placement (not a mix)",
            )
        #: True when the links are general joints (placements; base at Σ_B).
        self.placements: bool = all(placed)
        if self.placements:
            for k in ("base_position", "base_rotation"):
                if k in arm:
                    raise c.fail(
                        f"arm.{k}",
                        "not allowed with placements: the first link's placement is in Σ_B",
                    )
            self.base_position: Mat = np.zeros(3)
            self.base_rotation: Mat = np.eye(3)
        else:
            for k in ("base_position", "base_rotation"):
                if k not in arm:
                    raise c.fail(f"arm.{k}", "missing required field (an arm of dh rows)")
            self.base_position = np.array(c.vector(arm["base_position"], "arm.base_position", 3))
            self.base_rotation = c.matrix(arm["base_rotation"], "arm.base_rotation", (3, 3))
        place: dict[str, Any] = {}
        if self.placements:
            place = {
                "placement_rotation": np.array([lk.rotation for lk in self.links]),
                "placement_translation": np.array([lk.translation for lk in self.links]),
            }
        try:
            self.core: _core.Model = _core.Model(
                gravity=self.gravity,
                uav_mass=self.mass_uav,
                uav_inertia=self.uav_inertia,
                arm_length=self.rotors.arm_length or 0.0,
                thrust_coeff=self.rotors.thrust_coeff,
                torque_coeff=self.rotors.torque_coeff,
                min_speed=self.rotors.min_speed,
                max_speed=self.rotors.max_speed,
                time_constant=self.rotors.time_constant,
                slew_rate=self.rotors.slew_rate,
                base_position=self.base_position,
                base_rotation=self.base_rotation,
                dh=self.dh_table,
                link_mass=np.array([lk.mass for lk in self.links]),
                link_com=np.array([lk.com for lk in self.links]),
                link_inertia=np.array([lk.inertia for lk in self.links]),
                **place,
                **_rotor_args(self.rotors),
            )
        except ModelError as e:  # the physical checks: the core names the field
            raise ModelError(f"{source}: {e}") from None
        self.sha256: str = (
            sha256
            if sha256 is not None
            else hashlib.sha256(repr(sorted(_flatten(data))).encode()).hexdigest()
        )
        if urdf_sha:  # the model's identity covers the URDF it reads
            self.sha256 = hashlib.sha256((self.sha256 + urdf_sha).encode()).hexdigest()

    # ---- mass properties -------------------------------------------------
    @property
    def n_links(self) -> int:
        return len(self.links)

    @property
    def n_rotors(self) -> int:
        """Number of rotors (6 for the eq22 hexarotor)."""
        return len(self.rotors.rotor) if self.rotors.rotor else 6

    @property
    def max_thrust(self) -> float:
        """Thrust along −z_B of every rotor at ``max_speed`` (N): ``n c_T ω_max²``
        when the rotors share ``c_T`` and are vertical, else the sum."""
        r = self.rotors
        tilted = any(abs(e.axis[2] + 1.0) > 0.0 for e in r.rotor)
        own = any(e.thrust_coeff is not None for e in r.rotor)
        if not (tilted or own):
            return float(self.n_rotors) * float(r.thrust_coeff) * float(r.max_speed) ** 2
        m = np.asarray(_core.effectiveness(self), dtype=float)
        return float(m[0].sum()) * float(r.max_speed) ** 2

    @property
    def mass_arm(self) -> float:
        return self.core.mass_arm

    @property
    def mass_total(self) -> float:
        return self.core.mass_total

    def to_dict(self) -> dict[str, Any]:
        """The model file's tables for these parameters (``[urdf]`` written out
        as ``[uav]`` and ``[arm]``): ``Model(m.to_dict())`` is the same model.
        Variants (payloads, perturbed truths) edit a copy and load it again,
        so the core validates them like any file."""
        return {
            "name": self.name,
            "gravity": self.gravity,
            "uav": {"mass": self.mass_uav, "inertia": self.uav_inertia.tolist()},
            "rotors": self.rotors.table(),
            "arm": self.arm_table(),
        }

    def with_payload(self, mass: float, com: npt.ArrayLike, link: int | None = None) -> Model:
        """This model with a point mass ``mass`` (kg) at ``com`` (m, (3,), in the
        frame of link ``link``'s ``com``) folded into that link (1-based, None =
        the last): new mass, CoM and parallel-axis inertia, computed by the core
        (docs/derivations.md#payload) and loaded again like a model file."""
        heavy = self.core.with_payload(mass, com, link)
        j = (self.n_links if link is None else link) - 1
        m, c, inertia = heavy.link_inertia(j + 1)
        data = self.to_dict()
        data["arm"]["links"][j].update(mass=m, com=c.tolist(), inertia=inertia.tolist())
        return Model(data, source=f"{self.source} (payload {mass:g} kg on link {j + 1})")

    def arm_table(self) -> dict[str, Any]:
        """The ``[arm]`` table of a model file with these links (base fields only
        for an arm of DH rows)."""
        links = [lk.table() for lk in self.links]
        if self.placements:
            return {"links": links}
        return {
            "base_position": self.base_position.tolist(),
            "base_rotation": self.base_rotation.tolist(),
            "links": links,
        }

    @property
    def dh_table(self) -> Mat:
        """(n, 4): a, alpha, d, theta_offset per link (zero for placements)."""
        return np.array([[lk.a, lk.alpha, lk.d, lk.theta_offset] for lk in self.links])

    # ---- kinematics and variable inertia parameters (Rust) ---------------
    def inertia_params(
        self, q: npt.ArrayLike, qd: npt.ArrayLike, qdd: npt.ArrayLike | None = None
    ) -> _core.InertiaParams:
        """eq15-eq17: r_oc, ṙ_oc, r̈_oc (None without qdd), I_man, İ_man in Σ_B about O."""
        return self.core.inertia_params(q, qd, qdd)

    def link_coms(self, q: npt.ArrayLike) -> Mat:
        """^B p_cj for each link, (n, 3), m."""
        return self.core.link_coms(q)

    def com_jacobians(self, q: npt.ArrayLike) -> Mat:
        """eq14 ^B J_cj, (n, 6, n): rows linear velocity then angular velocity."""
        return self.core.com_jacobians(q)

    def disturbance(
        self,
        q: npt.ArrayLike,
        qd: npt.ArrayLike,
        qdd: npt.ArrayLike,
        euler: npt.ArrayLike,
        body_rate: npt.ArrayLike,
        body_rate_dot: npt.ArrayLike,
        v_dot: npt.ArrayLike,
        exact: bool = True,
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """eq20/eq21: (F_dis in NED [N], τ_dis in Σ_B about O [N m]).

        ``v_dot`` is the UAV's acceleration in NED, not the accelerometer's
        specific force. ``exact=True`` uses the exact angular momentum of the
        arm instead of the eq9 approximation.
        """
        return self.core.disturbance(q, qd, qdd, euler, body_rate, body_rate_dot, v_dot, exact)

    def __repr__(self) -> str:
        return (
            f"Model(name={self.name!r}, n_links={self.n_links}, "
            f"mass_total={self.mass_total:.4g} kg)"
        )


def _link(c: Reader, raw: Any, j: int) -> Link:
    """``arm.links[j]``: a ``dh`` row or a ``placement``, then the inertia."""
    f = f"arm.links[{j}]"
    lk = c.table(raw, f, _LINK_KEYS)
    mass = c.number(lk["mass"], f"{f}.mass")
    com = np.array(c.vector(lk["com"], f"{f}.com", 3))
    inertia = c.matrix(lk["inertia"], f"{f}.inertia", (3, 3))
    if ("dh" in lk) == ("placement" in lk):
        raise c.fail(f, "give exactly one of dh (a DH row) and placement (a general joint)")
    if "placement" in lk:
        pl = c.table(lk["placement"], f"{f}.placement", _PLACEMENT_KEYS)
        return Link(
            a=0.0,
            alpha=0.0,
            d=0.0,
            theta_offset=0.0,
            rotation=c.matrix(pl["rotation"], f"{f}.placement.rotation", (3, 3)),
            translation=np.array(c.vector(pl["translation"], f"{f}.placement.translation", 3)),
            mass=mass,
            com=com,
            inertia=inertia,
        )
    dh = c.table(lk["dh"], f"{f}.dh", _DH_KEYS)
    return Link(
        a=c.number(dh["a"], f"{f}.dh.a"),
        alpha=c.number(dh["alpha"], f"{f}.dh.alpha"),
        d=c.number(dh["d"], f"{f}.dh.d"),
        theta_offset=c.number(dh.get("theta_offset", 0.0), f"{f}.dh.theta_offset"),
        mass=mass,
        com=com,
        inertia=inertia,
    )


def _from_urdf(c: Reader, top: Mapping[str, Any], source: str) -> tuple[dict[str, Any], Path]:
    """``top`` with its ``[urdf]`` table replaced by the URDF's ``[uav]`` and
    ``[arm]`` (the file relative to the model file's directory), and the file."""
    from .urdf import UrdfError, read_urdf

    for k in ("uav", "arm"):
        if k in top:
            raise c.fail(k, "not allowed with [urdf] (the URDF gives the UAV and the arm)")
    u = c.table(top["urdf"], "urdf", _URDF_KEYS)
    name = c.string(u["file"], "urdf.file")
    base_link = c.string(u["base_link"], "urdf.base_link") if "base_link" in u else None
    base = Path(source).parent if source != "<dict>" else Path.cwd()
    path = base / name
    if not path.is_file():
        raise c.fail("urdf.file", f"no such file: {path}")
    try:
        platform = read_urdf(path, base_link=base_link)
    except UrdfError as e:
        raise c.fail("urdf.file", str(e)) from None
    d = platform.to_model_dict()
    out = {k: v for k, v in top.items() if k != "urdf"}
    return out | {"uav": d["uav"], "arm": d["arm"]}, path


def _rotors(c: Reader, raw: Any) -> Rotors:
    """The ``[rotors]`` table: ``arm_length`` (eq22) or ``[[rotors.rotor]]``."""
    r = c.table(raw, "rotors", _ROTOR_KEYS)
    if ("arm_length" in r) == ("rotor" in r):
        raise c.fail(
            "rotors",
            "give arm_length (the eq22 hexarotor) or [[rotors.rotor]] entries, exactly one",
        )
    entries: tuple[Rotor, ...] = ()
    if "rotor" in r:
        raw_entries = c.array(
            r["rotor"],
            "rotors.rotor",
            min_len=4,
            max_len=MAX_ROTORS,
            what="tables [[rotors.rotor]]",
        )
        entries = tuple(_rotor_entry(c, e, i) for i, e in enumerate(raw_entries))
    return Rotors(
        arm_length=c.number(r["arm_length"], "rotors.arm_length") if "arm_length" in r else None,
        **{k: c.number(r[k], f"rotors.{k}") for k in _ROTOR_SHARED},
        time_constant=c.number(r.get("time_constant", 0.0), "rotors.time_constant"),
        slew_rate=(None if "slew_rate" not in r else c.number(r["slew_rate"], "rotors.slew_rate")),
        rotor=entries,
    )


def _rotor_args(r: Rotors) -> dict[str, Any]:
    """The per-rotor arrays of ``_core.Model`` (none for eq22); a rotor without
    its own coefficient gets the shared one."""
    if not r.rotor:
        return {}
    return {
        "rotor_position": np.array([e.position for e in r.rotor], dtype=float),
        "rotor_axis": np.array([e.axis for e in r.rotor], dtype=float),
        "rotor_spin": np.array([e.spin for e in r.rotor], dtype=float),
        "rotor_thrust_coeff": np.array(
            [r.thrust_coeff if e.thrust_coeff is None else e.thrust_coeff for e in r.rotor]
        ),
        "rotor_torque_coeff": np.array(
            [r.torque_coeff if e.torque_coeff is None else e.torque_coeff for e in r.rotor]
        ),
    }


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


def load_model(path: str | Path) -> Model:
    """Load and validate a model TOML file (schema in the README)."""
    data, raw = read_toml(path, ModelError, "model file")
    return Model(data, source=str(Path(path)), sha256=hashlib.sha256(raw).hexdigest())
