"""MJCF (MuJoCo XML) for an :class:`aerman.Model`.

World frame
    MuJoCo's world frame *is* Σ_I, NED: gravity is ``0 0 +g`` (``<option
    gravity>``), so the free joint's position is the NED position of O and
    its quaternion is ``^I R_B`` (eq18).  Nothing in MuJoCo assumes z-up
    except the default gravity and the viewer's camera.

Bodies
    ``uav``
        Free joint ``uav_free`` at the body origin.  The body frame is Σ_B
        (FRD, origin O = the UAV's own CoM): ``<inertial pos="0 0 0">`` with
        mass ``m_b`` and ``fullinertia`` ``I_b``.  The free joint's velocity
        is ``(v_b in NED, ω_b in Σ_B)``.
    ``arm_base``
        Welded child of ``uav`` at ``^B T_0`` (``arm.base_position``,
        ``arm.base_rotation``); massless.  Carries the site ``mount`` (frame 0)
        on which the ``force``/``torque`` sensors ``mount_force`` and
        ``mount_torque`` read the wrench between the UAV and the whole arm.
    ``link1 .. linkn``
        Standard DH: the frame of body j is DH frame j-1 turned by ``q_j``
        about its z axis (hinge ``joint<j>``, axis ``0 0 1`` at the body
        origin, ``qpos = q_j``).  Body j+1 sits in body j at the constant part
        of the DH transform, ``Rz(θ_off) Tz(d) Tx(a) Rx(α)``, so body j carries
        DH frame j (site ``frame<j>``) at that pose.  Link j's mass, CoM and
        inertia, given in frame j, are moved into body j's coordinates
        (``pos = p_j + R_j c_j``, ``fullinertia = R_j I_j R_jᵀ``).

Actuators
    ``rotor1 .. rotor6``
        Site actuators at the rotor positions of eq22 (NOTES.md rotor table),
        gear ``0 0 -1 0 0 s_i c_τ/c_T`` in Σ_B orientation; ``ctrl = c_T ω_i²``
        (the rotor's thrust, N) gives a force along −z_B at the rotor and the
        yaw torque ``s_i c_τ ω_i²``.  Summed about O this is eq22 exactly.
    ``motor1 .. motorn``
        Joint torque motors (gear 1, unlimited), driven by the plant's
        computed-torque servo.

Sensors
    ``mount_force``, ``mount_torque`` (site ``mount``), and a ``gyro`` and an
    ``accelerometer`` at site ``imu`` (= O, Σ_B axes).

Contacts are disabled; geoms are visual only (no mass: ``inertiafromgeom``
is false, every body's inertia comes from the model file).
"""

from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

import numpy as np

#: Rotor layout of eq22 (NOTES.md): (x_i / d, y_i / d, yaw sign s_i).
ROTOR_LAYOUT: tuple[tuple[float, float, float], ...] = (
    (0.0, 1.0, -1.0),
    (0.0, -1.0, 1.0),
    (math.sqrt(3.0) / 2.0, -0.5, -1.0),
    (-math.sqrt(3.0) / 2.0, 0.5, 1.0),
    (math.sqrt(3.0) / 2.0, 0.5, 1.0),
    (-math.sqrt(3.0) / 2.0, -0.5, -1.0),
)

INTEGRATORS = {"euler": "Euler", "implicitfast": "implicitfast", "implicit": "implicit"}


def _f(x: float) -> str:
    x = float(x)
    if x == 0.0:
        return "0"
    return f"{x:.17g}"


def _v(v) -> str:
    return " ".join(_f(x) for x in np.asarray(v, dtype=float).ravel())


def _quat(rot: np.ndarray) -> np.ndarray:
    """(w, x, y, z) of a proper rotation matrix (Shepperd's method)."""
    r = np.asarray(rot, dtype=float)
    tr = np.trace(r)
    if tr > 0.0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = [(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
    elif r[1, 1] > r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        q = [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        q = [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    return q / np.linalg.norm(q)


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def dh_constant(a: float, alpha: float, d: float, theta_offset: float) -> tuple[np.ndarray, np.ndarray]:
    """Position and rotation of DH frame j in body j: ``Rz(θ_off) Tz(d) Tx(a) Rx(α)``."""
    rz = _rz(theta_offset)
    return rz @ np.array([a, 0.0, d]), rz @ _rx(alpha)


def _fullinertia(i: np.ndarray) -> str:
    i = 0.5 * (i + i.T)
    return _v([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]])


def build_mjcf(model, timestep: float = 0.001, integrator: str = "euler") -> str:
    """MJCF XML of ``model`` (an :class:`aerman.Model`); see the module docstring.

    ``timestep`` is MuJoCo's integration step (s); ``integrator`` one of
    ``euler``, ``implicitfast``, ``implicit``.
    """
    if not (isinstance(timestep, (int, float)) and math.isfinite(timestep) and timestep > 0):
        raise ValueError(f"timestep: must be a positive finite number of seconds, got {timestep!r}")
    key = str(integrator).lower()
    if key not in INTEGRATORS:
        raise ValueError(f"integrator: {integrator!r} is not one of {', '.join(INTEGRATORS)}")
    rot = model.rotors
    d = rot.arm_length
    n = model.n_links
    reach = d + sum(abs(lk.a) + abs(lk.d) for lk in model.links) + float(np.abs(model.base_position).max())
    out: list[str] = []
    w = out.append
    w(f"<mujoco model={quoteattr(str(model.name))}>")
    w('  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>')
    w(f'  <option timestep="{_f(timestep)}" gravity="0 0 {_f(model.gravity)}" '
      f'integrator="{INTEGRATORS[key]}" density="0" viscosity="0" wind="0 0 0">')
    w('    <flag contact="disable"/>')
    w("  </option>")
    w(f'  <statistic center="0 0 0" extent="{_f(max(reach, 0.5))}"/>')
    w("  <default>")
    w('    <geom contype="0" conaffinity="0" group="1" density="0"/>')
    w('    <site group="4"/>')
    w("  </default>")
    w("  <worldbody>")
    w('    <body name="uav" pos="0 0 0">')
    w('      <freejoint name="uav_free"/>')
    w(f'      <inertial pos="0 0 0" mass="{_f(model.mass_uav)}" '
      f'fullinertia="{_fullinertia(model.uav_inertia)}"/>')
    w('      <site name="imu" pos="0 0 0"/>')
    w(f'      <geom name="uav_hub" type="cylinder" size="{_f(0.2 * d)} {_f(0.02 * d)}" rgba="0.3 0.3 0.35 1"/>')
    for i, (x, y, _s) in enumerate(ROTOR_LAYOUT, start=1):
        p = np.array([x * d, y * d, 0.0])
        w(f'      <site name="rotor{i}" pos="{_v(p)}"/>')
        w(f'      <geom name="boom{i}" type="capsule" fromto="0 0 0 {_v(p)}" size="{_f(0.015 * d)}" '
          'rgba="0.3 0.3 0.35 1"/>')
        w(f'      <geom name="prop{i}" type="cylinder" pos="{_v(p - [0, 0, 0.05 * d])}" '
          f'size="{_f(0.3 * d)} {_f(0.005 * d)}" rgba="0.8 0.8 0.9 0.4"/>')
    w(f'      <body name="arm_base" pos="{_v(model.base_position)}" quat="{_v(_quat(model.base_rotation))}">')
    w('        <site name="mount" pos="0 0 0"/>')
    indent = "        "
    pos, quat = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
    for j, lk in enumerate(model.links, start=1):
        # body j = DH frame j-1 (the pose of frame j-1 in body j-1), turned by q_j about z
        w(f'{indent}<body name="link{j}" pos="{_v(pos)}" quat="{_v(quat)}">')
        w(f'{indent}  <joint name="joint{j}" type="hinge" axis="0 0 1" pos="0 0 0"/>')
        p, r = dh_constant(lk.a, lk.alpha, lk.d, lk.theta_offset)
        com = p + r @ lk.com
        inertia = r @ lk.inertia @ r.T
        w(f'{indent}  <inertial pos="{_v(com)}" mass="{_f(lk.mass)}" fullinertia="{_fullinertia(inertia)}"/>')
        w(f'{indent}  <site name="frame{j}" pos="{_v(p)}" quat="{_v(_quat(r))}"/>')
        w(f'{indent}  <site name="com{j}" pos="{_v(com)}"/>')
        if float(np.linalg.norm(p)) > 1e-9:
            w(f'{indent}  <geom name="link{j}_geom" type="capsule" fromto="0 0 0 {_v(p)}" '
              f'size="{_f(0.02)}" rgba="0.85 0.45 0.1 1"/>')
        else:
            w(f'{indent}  <geom name="link{j}_geom" type="sphere" size="{_f(0.025)}" rgba="0.85 0.45 0.1 1"/>')
        pos, quat = p, _quat(r)
        indent += "  "
    for j in range(n, 0, -1):
        indent = indent[:-2]
        w(f"{indent}</body>")
    w("      </body>")
    w("    </body>")
    w("  </worldbody>")
    w("  <actuator>")
    ratio = rot.torque_coeff / rot.thrust_coeff
    for i, (_x, _y, s) in enumerate(ROTOR_LAYOUT, start=1):
        w(f'    <general name="rotor{i}" site="rotor{i}" gear="0 0 -1 0 0 {_f(s * ratio)}"/>')
    for j in range(1, n + 1):
        w(f'    <motor name="motor{j}" joint="joint{j}" gear="1"/>')
    w("  </actuator>")
    w("  <sensor>")
    w('    <force name="mount_force" site="mount"/>')
    w('    <torque name="mount_torque" site="mount"/>')
    w('    <gyro name="gyro" site="imu"/>')
    w('    <accelerometer name="accelerometer" site="imu"/>')
    w("  </sensor>")
    w("</mujoco>")
    return "\n".join(out) + "\n"
