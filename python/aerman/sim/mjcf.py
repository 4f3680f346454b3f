"""The MuJoCo model of an :class:`aerman.Model`, built with ``mujoco.MjSpec``.

World frame
    MuJoCo's world frame *is* Σ_I, NED: gravity is ``(0, 0, +g)``, so the free
    joint's position is the NED position of O and its quaternion is ``^I R_B``
    (eq18).  Nothing in MuJoCo assumes z-up except the default gravity and the
    viewer's camera.

Bodies
    ``uav``
        Free joint ``uav_free`` at the body origin.  The body frame is Σ_B
        (FRD, origin O = the UAV's own CoM): explicit inertial at the origin
        with mass ``m_b`` and full inertia ``I_b``.  The free joint's velocity
        is ``(v_b in NED, ω_b in Σ_B)``.
    ``arm_base``
        Welded child of ``uav`` at ``^B T_0`` (``arm.base_position``,
        ``arm.base_rotation``); massless.  Carries the site ``mount`` (frame 0)
        on which the ``force``/``torque`` sensors ``mount_force`` and
        ``mount_torque`` read the wrench between the UAV and the whole arm
        (docs/derivations.md#mount).
    ``link1 .. linkn``
        Standard DH: the frame of body j is DH frame j-1 turned by ``q_j``
        about its z axis (hinge ``joint<j>``, axis z at the body origin,
        ``qpos = q_j``).  Body j+1 sits in body j at the constant part of the
        DH transform, ``Rz(θ_off) Tz(d) Tx(a) Rx(α)``, so body j carries DH
        frame j (site ``frame<j>``) at that pose.  Link j's mass, CoM and
        inertia, given in frame j, are moved into body j's coordinates
        (``pos = p_j + R_j c_j``, ``I = R_j I_j R_jᵀ``).

Actuators
    ``rotor1 .. rotorn``
        One site actuator per rotor at its hub (:func:`aerman._core.rotor_geometry`:
        eq22's layout or the rotor entries, docs/platforms.md#rotors), site axes
        = Σ_B, gear ``(a_i, −s_i (c_τ,i/c_T,i) a_i)`` for the thrust axis ``a_i``
        (for ``a_i = −z_B``: ``(0, 0, −1, 0, 0, s_i c_τ/c_T)``); ``ctrl = c_T,i ω_i²``
        (the rotor's thrust, N) gives the force ``c_T,i ω_i² a_i`` at the hub and
        the reaction torque ``−s_i c_τ,i ω_i² a_i``.  Summed about O this is the
        core's effectiveness matrix exactly.
    ``motor1 .. motorn``
        Joint torque motors (gear 1, unlimited), driven by the plant's
        computed-torque servo.

Sensors
    ``mount_force``, ``mount_torque`` (site ``mount``), and a ``gyro`` and an
    ``accelerometer`` at site ``imu`` (= O, Σ_B axes).

Contacts are disabled; geoms are visual only (no mass: inertia from geoms is
off, every body's inertia comes from the model file).
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from .. import _core
from ._checks import FloatArray
from .frames import quaternion

INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
}

_GREY = [0.3, 0.3, 0.35, 1.0]
_PROP = [0.8, 0.8, 0.9, 0.4]
_LINK = [0.85, 0.45, 0.1, 1.0]


def dh_constant(
    a: float, alpha: float, d: float, theta_offset: float
) -> tuple[FloatArray, FloatArray]:
    """Position (m) and rotation of DH frame j in body j: ``Rz(θ_off) Tz(d) Tx(a) Rx(α)``."""
    rz = np.asarray(_core.rotation_zyx([0.0, 0.0, theta_offset]), dtype=float)
    rot = np.asarray(_core.rotation_zyx([alpha, 0.0, theta_offset]), dtype=float)  # Rz(θ) Rx(α)
    return rz @ np.array([a, 0.0, d]), rot


def _fullinertia(i: ArrayLike) -> list[float]:
    m = np.asarray(i, dtype=float)
    m = 0.5 * (m + m.T)
    return [m[0, 0], m[1, 1], m[2, 2], m[0, 1], m[0, 2], m[1, 2]]


def _inertial(body: Any, pos: ArrayLike, mass: float, inertia: ArrayLike) -> None:
    body.explicitinertial = True
    body.ipos = np.asarray(pos, dtype=float)
    body.mass = float(mass)
    body.fullinertia = _fullinertia(inertia)


def build_spec(model: Any, timestep: float = 0.001, integrator: str = "euler") -> mujoco.MjSpec:
    """``mujoco.MjSpec`` of ``model`` (an :class:`aerman.Model`); see the module docstring.

    ``timestep`` is MuJoCo's integration step (s); ``integrator`` one of
    ``euler``, ``implicitfast``, ``implicit``.
    """
    if not (isinstance(timestep, (int, float)) and math.isfinite(timestep) and timestep > 0):
        raise ValueError(f"timestep: must be a positive finite number of seconds, got {timestep!r}")
    key = str(integrator).lower()
    if key not in INTEGRATORS:
        raise ValueError(f"integrator: {integrator!r} is not one of {', '.join(INTEGRATORS)}")
    geo = _core.rotor_geometry(model)
    hubs = np.asarray(geo["position"], dtype=float)  # (n, 3), m, Σ_B
    axes = np.asarray(geo["axis"], dtype=float)  # (n, 3), unit, Σ_B
    spins = np.asarray(geo["spin"], dtype=float)
    ratios = np.asarray(geo["torque_coeff"], dtype=float) / np.asarray(
        geo["thrust_coeff"], dtype=float
    )
    d = float(np.max(np.linalg.norm(hubs[:, :2], axis=1)))  # largest hub radius, m (visuals)
    reach = d + sum(abs(lk.a) + abs(lk.d) for lk in model.links)
    reach += float(np.abs(model.base_position).max())

    spec = mujoco.MjSpec()
    spec.modelname = str(model.name)
    spec.compiler.degree = False
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.autolimits = True
    opt = spec.option
    opt.timestep = float(timestep)
    opt.gravity = [0.0, 0.0, float(model.gravity)]
    opt.integrator = INTEGRATORS[key]
    opt.density = 0.0
    opt.viscosity = 0.0
    opt.wind = [0.0, 0.0, 0.0]
    opt.disableflags = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    spec.stat.center = [0.0, 0.0, 0.0]
    spec.stat.extent = max(reach, 0.5)
    spec.default.geom.contype = 0
    spec.default.geom.conaffinity = 0
    spec.default.geom.group = 1
    spec.default.geom.density = 0.0
    spec.default.site.group = 4

    uav = spec.worldbody.add_body(name="uav")
    uav.add_freejoint(name="uav_free")
    _inertial(uav, [0.0, 0.0, 0.0], model.mass_uav, model.uav_inertia)
    uav.add_site(name="imu")
    uav.add_geom(
        name="uav_hub",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[0.2 * d, 0.02 * d, 0.0],
        rgba=_GREY,
    )
    for i, p in enumerate(hubs, start=1):
        uav.add_site(name=f"rotor{i}", pos=p)
        uav.add_geom(
            name=f"boom{i}",
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[0.0, 0.0, 0.0, *p],
            size=[0.015 * d, 0.0, 0.0],
            rgba=_GREY,
        )
        uav.add_geom(
            name=f"prop{i}",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            pos=p - [0.0, 0.0, 0.05 * d],
            size=[0.3 * d, 0.005 * d, 0.0],
            rgba=_PROP,
        )
    parent = uav.add_body(
        name="arm_base",
        pos=np.asarray(model.base_position, dtype=float),
        quat=quaternion(model.base_rotation),
    )
    parent.add_site(name="mount")
    pos, quat = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
    frame_p, frame_r = np.zeros(3), np.eye(3)  # link frame j-1 in body j-1
    for j, lk in enumerate(model.links, start=1):
        # body j = link frame j-1 (its pose in body j-1), then the link's fixed
        # placement when it has one (docs/platforms.md#joints), turned by q_j about z
        if lk.rotation is not None and lk.translation is not None:
            pos = frame_p + frame_r @ np.asarray(lk.translation, dtype=float)
            quat = quaternion(frame_r @ np.asarray(lk.rotation, dtype=float))
        body = parent.add_body(name=f"link{j}", pos=pos, quat=quat)
        body.add_joint(name=f"joint{j}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0])
        p, r = dh_constant(lk.a, lk.alpha, lk.d, lk.theta_offset)
        com = p + r @ lk.com
        _inertial(body, com, lk.mass, r @ lk.inertia @ r.T)
        body.add_site(name=f"frame{j}", pos=p, quat=quaternion(r))
        body.add_site(name=f"com{j}", pos=com)
        if float(np.linalg.norm(p)) > 1e-9:
            body.add_geom(
                name=f"link{j}_geom",
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                fromto=[0.0, 0.0, 0.0, *p],
                size=[0.02, 0.0, 0.0],
                rgba=_LINK,
            )
        else:
            body.add_geom(
                name=f"link{j}_geom",
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[0.025, 0.0, 0.0],
                rgba=_LINK,
            )
        pos, quat = p, quaternion(r)
        frame_p, frame_r = p, r
        parent = body

    for i, (a, s, ratio) in enumerate(zip(axes, spins, ratios, strict=True), start=1):
        tq = -s * ratio * a
        if a[0] == 0.0 and a[1] == 0.0 and a[2] == -1.0:
            tq = np.array([0.0, 0.0, s * ratio])  # eq22's gear, bit for bit
        spec.add_actuator(
            name=f"rotor{i}",
            target=f"rotor{i}",
            trntype=mujoco.mjtTrn.mjTRN_SITE,
            gear=[*a.tolist(), *tq.tolist()],
        )
    for j in range(1, model.n_links + 1):
        spec.add_actuator(
            name=f"motor{j}",
            target=f"joint{j}",
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gear=[1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        )
    sens = mujoco.mjtSensor
    for name, kind, site in (
        ("mount_force", sens.mjSENS_FORCE, "mount"),
        ("mount_torque", sens.mjSENS_TORQUE, "mount"),
        ("gyro", sens.mjSENS_GYRO, "imu"),
        ("accelerometer", sens.mjSENS_ACCELEROMETER, "imu"),
    ):
        spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site)
    return spec


def build_model(model: Any, timestep: float = 0.001, integrator: str = "euler") -> mujoco.MjModel:
    """The compiled ``mujoco.MjModel`` of :func:`build_spec`."""
    return build_spec(model, timestep, integrator).compile()


def build_mjcf(model: Any, timestep: float = 0.001, integrator: str = "euler") -> str:
    """MJCF XML of :func:`build_spec`, for a viewer: MuJoCo's writer rounds the
    numbers (6 significant digits); the plant compiles the spec itself."""
    spec = build_spec(model, timestep, integrator)
    spec.compile()
    return str(spec.to_xml())
