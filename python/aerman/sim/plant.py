"""The MuJoCo plant: the aerial manipulator as physics nobody here wrote.

:class:`Plant` steps the MJCF of :func:`aerman.sim.build_mjcf` at the control
period ``dt`` (optionally in ``substeps`` integrator steps).  The arm's joints
follow a reference on an exact computed-torque servo: at every integrator step
the joint torques are solved from MuJoCo's own mass matrix and bias forces so
that ``q̈ = q̈_ref + k_d (q̇_ref − q̇) + k_p (q_ref − q)`` holds with the UAV free,
the rotor forces applied and (if set) an external wrench.  References given as
a callable ``ref(t) -> (q, qd, qdd)`` are evaluated at every integrator step,
so a 1 kHz staircase never reaches the servo (NOTES.md, Experiments).

Timing of the truth
    After :meth:`Plant.reset` and after every :meth:`Plant.step` the plant
    evaluates the instant ``t`` it has reached: MuJoCo's forward dynamics at
    the current ``qpos, qvel`` with the rotor speeds last commanded and the
    joint reference at ``t``.  Every field of :meth:`Plant.state`, the
    accelerations (``qacc``), the sensors (mount force/torque, gyro,
    accelerometer) and the disturbances, belongs to that one evaluation: there
    is no mid-step sampling.  The rotor speeds are held over each control
    period (zero-order hold), so the truth at ``t`` is the left limit: the next
    ``step`` applies new speeds from ``t`` on and the accelerations jump by
    the change of rotor wrench.

Disturbances reported (NOTES.md, Experiments)
    ``tau_dis = I_b ω̇ + ω × I_b ω − τ_rotors`` (Σ_B, about O) and
    ``F_dis = m_s v̇ + F_t R e3 − m_s g e3`` (NED, eq19) from the body's own
    accelerations; and the same from the mount sensor, ``τ_mount + p_0 × F_mount``
    and ``R F_mount + m_man (v̇ − g e3)``.  They agree unless an external wrench
    is set (which the first pair contains and the mount pair does not).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import mujoco
import numpy as np

from .mjcf import ROTOR_LAYOUT, build_mjcf

Reference = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]

INTEGRATORS = ("euler", "implicitfast", "rk4")


# ---------------------------------------------------------------------------
# eq22: rotor speeds <-> (F_t, τ)
# ---------------------------------------------------------------------------
def allocation_matrix(model) -> np.ndarray:
    """eq22's 4×6 matrix ``A``: ``(F_t, τx, τy, τz) = A (ω_1², …, ω_6²)``."""
    r = model.rotors
    d, ct, cq = r.arm_length, r.thrust_coeff, r.torque_coeff
    a = np.empty((4, 6))
    for i, (x, y, s) in enumerate(ROTOR_LAYOUT):
        a[:, i] = (ct, -ct * y * d, ct * x * d, cq * s)
    return a


def rotor_wrench(model, rotor_speeds) -> tuple[float, np.ndarray]:
    """eq22: total thrust ``F_t`` (N, along −z_B) and body torque ``τ`` (Σ_B, N m)."""
    w = _vec(rotor_speeds, 6, "rotor_speeds")
    out = allocation_matrix(model) @ (w * w)
    return float(out[0]), out[1:]


_PINV: dict[int, tuple[object, np.ndarray]] = {}


def _pinv(model) -> np.ndarray:
    """eq22's minimum-norm right inverse ``Aᵀ (A Aᵀ)⁻¹`` (6×4), cached per model."""
    hit = _PINV.get(id(model))
    if hit is not None and hit[0] is model:
        return hit[1]
    a = allocation_matrix(model)
    pinv = np.linalg.solve(a @ a.T, a).T  # (A Aᵀ)⁻¹ A, transposed
    _PINV[id(model)] = (model, pinv)
    return pinv


def hover_rotor_speeds(model) -> np.ndarray:
    """Equal rotor speeds whose thrust carries ``m_s g`` (rad/s, (6,))."""
    r = model.rotors
    w = math.sqrt(model.mass_total * model.gravity / (6.0 * r.thrust_coeff))
    return np.full(6, w)


def allocate(model, thrust: float, torque) -> tuple[np.ndarray, bool]:
    """Rotor speeds for a demanded ``(F_t, τ)`` by eq22's minimum-norm inverse.

    Within ``[min_speed, max_speed]``: when the exact solution does not fit,
    the yaw torque is scaled down first (the hex-rotor's yaw authority is
    small, NOTES.md), then whatever is still out of range is clipped.
    Returns ``(speeds, saturated)``.
    """
    r = model.rotors
    tau = _vec(torque, 3, "torque")
    if not math.isfinite(thrust):
        raise ValueError(f"thrust: must be finite, got {thrust!r}")
    pinv = _pinv(model)
    lo, hi = r.min_speed ** 2, r.max_speed ** 2
    base = pinv[:, 0] * thrust + pinv[:, 1] * tau[0] + pinv[:, 2] * tau[1]
    yaw_dir = pinv[:, 3]
    w2 = base + tau[2] * yaw_dir
    saturated = bool(np.any(w2 < lo) or np.any(w2 > hi))
    if saturated and np.all(base >= lo) and np.all(base <= hi):
        # largest k in [0, 1] with base + k τz yaw_dir inside the box
        step = tau[2] * yaw_dir
        k = 1.0
        for b, s in zip(base, step):
            if s > 0.0:
                k = min(k, (hi - b) / s)
            elif s < 0.0:
                k = min(k, (lo - b) / s)
        w2 = base + max(k, 0.0) * step
    w2 = np.clip(w2, lo, hi)
    return np.sqrt(w2), saturated


# ---------------------------------------------------------------------------
# sensor noise
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class SensorNoise:
    """White Gaussian measurement noise (standard deviations, per sample).

    ``position`` m and ``attitude`` rad (motion capture, on each Euler angle),
    ``velocity`` m/s, ``gyro`` rad/s, ``accelerometer`` m/s² (on the
    specific force), ``encoder`` rad (q), ``joint_rate`` rad/s (q̇).
    """

    position: float = 0.0
    attitude: float = 0.0
    velocity: float = 0.0
    gyro: float = 0.0
    accelerometer: float = 0.0
    encoder: float = 0.0
    joint_rate: float = 0.0

    def __post_init__(self):
        for k, v in self.__dict__.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
                raise ValueError(f"SensorNoise.{k}: must be a finite standard deviation >= 0, got {v!r}")

    @classmethod
    def estimator_experiment(cls) -> "SensorNoise":
        """Issue 3's "noise of a real vehicle": gyro 0.003 rad/s, accelerometer
        0.02 m/s², encoders 5e-4 rad, joint rates 0.01 rad/s (no motion-capture noise)."""
        return cls(gyro=0.003, accelerometer=0.02, encoder=5e-4, joint_rate=0.01)

    @classmethod
    def hover_experiment(cls) -> "SensorNoise":
        """Issue 4's noise option: motion capture 1 mm and 1 mrad, gyro 5e-3 rad/s,
        accelerometer 0.05 m/s², encoders 5e-4 rad and joint rates 0.01 rad/s
        (the encoder figures of issue 3; issue 4 names no value). Velocity is
        left noise-free (issue 4 names none)."""
        return cls(position=1e-3, attitude=1e-3, gyro=5e-3, accelerometer=0.05,
                   encoder=5e-4, joint_rate=0.01)

    @property
    def any(self) -> bool:
        return any(v > 0.0 for v in self.__dict__.values())


# ---------------------------------------------------------------------------
# state records
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Truth:
    """The simulator's own values at one instant (module docstring: timing)."""

    t: float
    position: np.ndarray  # NED, m (O)
    velocity: np.ndarray  # NED, m/s
    euler: np.ndarray  # (roll, pitch, yaw) Z-Y-X, rad
    rotation: np.ndarray  # ^I R_B
    body_rate: np.ndarray  # ω_b, Σ_B, rad/s
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray  # MuJoCo's joint accelerations
    v_dot: np.ndarray  # NED acceleration of O, m/s²
    body_rate_dot: np.ndarray  # ω̇_b, Σ_B, rad/s²
    specific_force: np.ndarray  # f = Rᵀ(v̇ − g e3), Σ_B, m/s²
    rotor_speeds: np.ndarray  # applied (after clipping), rad/s
    thrust: float  # F_t, N
    torque: np.ndarray  # rotor torque τ, Σ_B, N m
    joint_torque: np.ndarray  # servo torques, N m
    tau_dis: np.ndarray  # I_b ω̇ + ω × I_b ω − τ, Σ_B about O
    F_dis: np.ndarray  # m_s v̇ + F_t R e3 − m_s g e3, NED
    mount_force: np.ndarray  # force of the arm on the UAV at the mount, Σ_B
    mount_torque: np.ndarray  # torque of the arm on the UAV about the mount point, Σ_B
    tau_dis_mount: np.ndarray  # τ_mount + p_0 × F_mount: the mount wrench moved to O, Σ_B
    F_dis_mount: np.ndarray  # R F_mount + m_man (v̇ − g e3), NED
    gyro: np.ndarray  # MuJoCo's gyro sensor at O (= body_rate)
    accelerometer: np.ndarray  # MuJoCo's accelerometer at O (= specific_force)
    saturated: bool  # the commanded rotor speeds were clipped


@dataclass(frozen=True)
class PlantState:
    """What the vehicle measures (noisy if the plant has :class:`SensorNoise`),
    the arm planner's reference, and the :class:`Truth`."""

    t: float
    position: np.ndarray
    velocity: np.ndarray
    euler: np.ndarray
    body_rate: np.ndarray
    specific_force: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    qdd_ref: np.ndarray
    truth: Truth = field(repr=False)

    def log_row(self) -> np.ndarray:
        """One row in the column order of ``aerman.logio.log_header(n)`` (all groups):
        the measured ``t, x y z, vx vy vz, roll pitch yaw, wx wy wz, q, qd``, the
        planner's ``qdd`` (``qdd_ref``), the measured specific force ``ax ay az``,
        the rotor speeds in effect up to ``t`` (``truth.rotor_speeds``) and the
        "measured" disturbance ``tau_x..`` = ``truth.tau_dis``, ``F_x..`` = ``truth.F_dis``."""
        T = self.truth
        return np.concatenate([[self.t], self.position, self.velocity, self.euler, self.body_rate,
                               self.q, self.qd, self.qdd_ref, self.specific_force,
                               T.rotor_speeds, T.tau_dis, T.F_dis])


# ---------------------------------------------------------------------------
# the plant
# ---------------------------------------------------------------------------
class Plant:
    """MuJoCo simulation of ``model`` stepped at the control period ``dt``.

    Parameters
    ----------
    model : aerman.Model
    dt : control period, s (rotor speeds are held over it).
    substeps : integrator steps per control period (timestep ``dt / substeps``).
    integrator : ``"euler"`` (semi-implicit, default), ``"implicitfast"`` or
        ``"rk4"``.  With ``rk4`` the servo torque is held over each integrator
        step (MuJoCo's RK4 stages keep ``ctrl``); with the others the servo law
        holds exactly at every step.
    servo_frequency, servo_damping : the joint error dynamics
        ``ë + 2ζω_n ė + ω_n² e = 0`` (rad/s, -).
    noise : :class:`SensorNoise` or None; ``seed`` seeds its numpy Generator.
    clip_rotors : clip commanded speeds to ``[min_speed, max_speed]``
        (``truth.saturated`` tells when it happened).
    """

    def __init__(self, model, dt: float = 0.001, substeps: int = 1, integrator: str = "euler",
                 servo_frequency: float = 60.0, servo_damping: float = 1.0,
                 noise: SensorNoise | None = None, seed: int | None = 0,
                 clip_rotors: bool = True):
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt: must be a positive number of seconds, got {dt!r}")
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise ValueError(f"substeps: must be an integer >= 1, got {substeps!r}")
        key = str(integrator).lower()
        if key not in INTEGRATORS:
            raise ValueError(f"integrator: {integrator!r} is not one of {', '.join(INTEGRATORS)}")
        for name, v in (("servo_frequency", servo_frequency), ("servo_damping", servo_damping)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name}: must be positive, got {v!r}")
        if noise is not None and not isinstance(noise, SensorNoise):
            raise ValueError(f"noise: expected a SensorNoise or None, got {type(noise).__name__}")
        self.model = model
        self.dt = float(dt)
        self.substeps = substeps
        self.integrator = key
        self.noise = noise
        self.clip_rotors = bool(clip_rotors)
        self.rng = np.random.default_rng(seed)
        self.kp = float(servo_frequency) ** 2
        self.kd = 2.0 * float(servo_damping) * float(servo_frequency)
        self.n = model.n_links
        h = self.dt / substeps
        self.xml = build_mjcf(model, timestep=h,
                              integrator="implicitfast" if key == "implicitfast" else "euler")
        self.mj_model = mujoco.MjModel.from_xml_string(self.xml)
        self.mj_data = mujoco.MjData(self.mj_model)
        m = self.mj_model
        self._uav = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "uav")
        self._nv = m.nv
        self._motor = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"motor{j}")
                                for j in range(1, self.n + 1)])
        self._rotor = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"rotor{i}")
                                for i in range(1, 7)])
        adr = lambda name: int(m.sensor_adr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, name)])
        self._s_force, self._s_torque = adr("mount_force"), adr("mount_torque")
        self._s_gyro, self._s_acc = adr("gyro"), adr("accelerometer")
        self._rhs = np.zeros((1 + self.n, m.nv))
        for j in range(self.n):
            self._rhs[1 + j, 6 + j] = 1.0  # S: the joint torque directions
        self._sol = np.zeros_like(self._rhs)
        self._alloc = allocation_matrix(model)
        self._thrust_scale = np.ones(6)
        self._last_ref = None
        self._I_b = np.array(model.uav_inertia, dtype=float)
        self._p0 = np.array(model.base_position, dtype=float)
        self._R0 = np.array(model.base_rotation, dtype=float)
        self._g = float(model.gravity)
        self._ms = float(model.mass_total)
        self._mman = float(model.mass_arm)
        self._ext_force = np.zeros(3)
        self._ext_torque = np.zeros(3)
        self._has_ext = False
        self._reference: Reference | None = None
        self._held: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._speeds = hover_rotor_speeds(model)
        self._saturated = False
        self._state: PlantState | None = None
        self.reset()

    # ---- set-up ------------------------------------------------------------
    def reset(self, position=(0.0, 0.0, 0.0), euler=(0.0, 0.0, 0.0), velocity=(0.0, 0.0, 0.0),
              body_rate=(0.0, 0.0, 0.0), q=None, qd=None, reference: Reference | None = None,
              rotor_speeds=None, seed: int | None = None) -> PlantState:
        """Put the vehicle at ``position`` (NED), ``euler`` (Z-Y-X), at time 0.

        The joints start at ``q, qd`` (default: the reference at t = 0 if
        ``reference`` is given, else zero).  ``reference`` (callable
        ``t -> (q, qd, qdd)``) is the joint reference used when ``step`` gets
        none.  ``rotor_speeds`` default to :func:`hover_rotor_speeds`.
        ``seed`` re-seeds the noise generator.
        """
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        m, d = self.mj_model, self.mj_data
        mujoco.mj_resetData(m, d)
        pos = _vec(position, 3, "position")
        eul = _vec(euler, 3, "euler")
        vel = _vec(velocity, 3, "velocity")
        rate = _vec(body_rate, 3, "body_rate")
        if reference is not None and not callable(reference):
            raise ValueError("reference: expected a callable t -> (q, qd, qdd)")
        self._reference = reference
        self._held = None
        if q is None and reference is not None:
            q0, qd0, _ = self._eval_reference(reference, 0.0)
            q = q0
            if qd is None:
                qd = qd0
        qv = np.zeros(self.n) if q is None else _vec(q, self.n, "q")
        qdv = np.zeros(self.n) if qd is None else _vec(qd, self.n, "qd")
        if reference is None:
            self._held = (qv.copy(), np.zeros(self.n), np.zeros(self.n))
        d.qpos[0:3] = pos
        d.qpos[3:7] = _quat_from_rotation(rotation_zyx(eul))
        d.qpos[7:] = qv
        d.qvel[0:3] = vel
        d.qvel[3:6] = rate
        d.qvel[6:] = qdv
        d.time = 0.0
        self._set_rotors(hover_rotor_speeds(self.model) if rotor_speeds is None else rotor_speeds)
        self._instant()
        return self._state

    def set_rotor_thrust_scale(self, scale) -> None:
        """Scale each rotor's thrust coefficient (a fault: e.g. ``[0.7, 1, 1, 1, 1, 1]``)
        while its drag torque ``c_τ ω²`` stays as modelled. The truth's rotor
        wrench (``thrust``, ``torque``, hence ``tau_dis``, ``F_dis``) follows."""
        sc = _vec(scale, 6, "scale")
        if np.any(sc <= 0.0) or not np.all(np.isfinite(sc)):
            raise ValueError(f"scale: every rotor's factor must be a positive finite number, got {sc}")
        self._thrust_scale = sc
        ratio = self.model.rotors.torque_coeff / self.model.rotors.thrust_coeff
        for i, (aid, (_x, _y, sgn)) in enumerate(zip(self._rotor, ROTOR_LAYOUT)):
            self.mj_model.actuator_gear[aid, 5] = sgn * ratio / sc[i]
        alloc = allocation_matrix(self.model)
        alloc[:3, :] *= sc
        self._alloc = alloc
        self._set_rotors(self._speeds)
        self._instant()

    def set_external_wrench(self, force=(0.0, 0.0, 0.0), torque=(0.0, 0.0, 0.0)) -> None:
        """An extra wrench on the UAV at O: ``force`` in NED (N), ``torque`` in Σ_B (N m),
        held until changed (e.g. a gust). It shows in ``truth.tau_dis`` / ``F_dis``
        (body accelerations), not in the mount-sensor pair."""
        self._ext_force = _vec(force, 3, "force")
        self._ext_torque = _vec(torque, 3, "torque")
        self._has_ext = bool(self._ext_force.any() or self._ext_torque.any())

    # ---- stepping ----------------------------------------------------------
    @property
    def t(self) -> float:
        return float(self.mj_data.time)

    def step(self, rotor_speeds, q_ref=None, qd_ref=None, qdd_ref=None) -> PlantState:
        """Advance one control period with ``rotor_speeds`` (rad/s, eq22 order) held.

        Joint reference: a callable ``q_ref(t) -> (q, qd, qdd)`` (evaluated at
        every integrator step and kept for later steps), or arrays
        ``q_ref, qd_ref, qdd_ref`` held over the period (``qd_ref``, ``qdd_ref``
        default to zero), or nothing (the last reference continues).
        Returns :meth:`state` at the end of the period.
        """
        ref_changed = q_ref is not None
        if callable(q_ref):
            if qd_ref is not None or qdd_ref is not None:
                raise ValueError("qd_ref, qdd_ref: give them only with an array q_ref, not a callable")
            self._reference, self._held = q_ref, None
        elif q_ref is not None:
            self._reference = None
            self._held = (
                _vec(q_ref, self.n, "q_ref"),
                np.zeros(self.n) if qd_ref is None else _vec(qd_ref, self.n, "qd_ref"),
                np.zeros(self.n) if qdd_ref is None else _vec(qdd_ref, self.n, "qdd_ref"),
            )
        elif qd_ref is not None or qdd_ref is not None:
            raise ValueError("q_ref: missing (qd_ref/qdd_ref need it)")
        self._set_rotors(rotor_speeds)
        m, d = self.mj_model, self.mj_data
        t0 = float(d.time)
        h = self.dt / self.substeps
        for k in range(self.substeps):
            # at k = 0 the state is the instant already evaluated: only the rotors changed
            self._compute(t0 + k * h, reuse=(k == 0 and not ref_changed))
            if self.integrator == "rk4":
                mujoco.mj_RungeKutta(m, d, 4)
            elif self.integrator == "implicitfast":
                mujoco.mj_implicit(m, d)
            else:
                mujoco.mj_Euler(m, d)
            d.time = t0 + (k + 1) * h  # no drift from repeated += h
        self._instant()
        return self._state

    def state(self) -> PlantState:
        """The instant the plant is at (same object until the next step/reset)."""
        return self._state

    # ---- internals ---------------------------------------------------------
    def _set_rotors(self, rotor_speeds) -> None:
        w = _vec(rotor_speeds, 6, "rotor_speeds")
        r = self.model.rotors
        sat = bool(np.any(w < r.min_speed) or np.any(w > r.max_speed))
        if self.clip_rotors:
            w = np.clip(w, r.min_speed, r.max_speed)
        self._speeds = w
        self._saturated = sat
        self.mj_data.ctrl[self._rotor] = self._thrust_scale * self.model.rotors.thrust_coeff * w * w

    def _eval_reference(self, ref: Reference, t: float):
        try:
            out = ref(t)
            q, qd, qdd = out
        except (TypeError, ValueError) as e:
            raise ValueError(f"reference: must return (q, qd, qdd) at t = {t}: {e}") from None
        return (_vec(q, self.n, "reference q"), _vec(qd, self.n, "reference qd"),
                _vec(qdd, self.n, "reference qdd"))

    def _ref(self, t: float):
        if self._reference is not None:
            return self._eval_reference(self._reference, t)
        return self._held

    def _compute(self, t: float, sensors: bool = False, reuse: bool = False):
        """Forward dynamics at the current state with the servo solved at time ``t``.

        ``reuse``: the state and ``t`` are those of the last call (only the
        rotor commands changed), so the position/velocity stages, the
        reference and the servo's target acceleration are kept.
        """
        m, d = self.mj_model, self.mj_data
        if not reuse:
            self._last_ref = self._ref(t)
            mujoco.mj_fwdPosition(m, d)
            if sensors:
                mujoco.mj_sensorPos(m, d)
            mujoco.mj_fwdVelocity(m, d)
            if sensors:
                mujoco.mj_sensorVel(m, d)
        q_r, qd_r, qdd_r = self._last_ref
        n6 = 6
        d.ctrl[self._motor] = 0.0
        mujoco.mj_fwdActuation(m, d)  # rotors only (the motors are at zero)
        rhs = self._rhs
        rhs[0] = d.qfrc_actuator + d.qfrc_passive - d.qfrc_bias
        if self._has_ext:
            ext = np.zeros(self._nv)
            rot = d.xmat[self._uav].reshape(3, 3)
            mujoco.mj_applyFT(m, d, self._ext_force.copy(), rot @ self._ext_torque,
                              d.xipos[self._uav].copy(), self._uav, ext)
            d.qfrc_applied[:] = ext
            rhs[0] += ext
        else:
            d.qfrc_applied[:] = 0.0
        # M x = [f, S]: the joint accelerations without joint torque, and S^T M^-1 S
        mujoco.mj_solveM(m, d, self._sol, rhs)
        qdd_free = self._sol[0, n6:]
        gram = self._sol[1:, n6:]
        qdd_c = qdd_r + self.kd * (qd_r - d.qvel[n6:]) + self.kp * (q_r - d.qpos[7:])
        tau = _solve_small(gram, qdd_c - qdd_free)
        d.ctrl[self._motor] = tau
        mujoco.mj_forwardSkip(m, d, int(mujoco.mjtStage.mjSTAGE_VEL), 0 if sensors else 1)
        return q_r, qd_r, qdd_r, tau

    def _instant(self) -> None:
        d = self.mj_data
        t = float(d.time)
        q_r, qd_r, qdd_r, tau_j = self._compute(t, sensors=True)
        rot = d.xmat[self._uav].reshape(3, 3).copy()
        pos = d.qpos[0:3].copy()
        vel = d.qvel[0:3].copy()
        w = d.qvel[3:6].copy()
        q = d.qpos[7:].copy()
        qd = d.qvel[6:].copy()
        v_dot = d.qacc[0:3].copy()
        w_dot = d.qacc[3:6].copy()
        qdd = d.qacc[6:].copy()
        g_n = np.array([0.0, 0.0, self._g])
        f_spec = rot.T @ (v_dot - g_n)
        wrench = self._alloc @ (self._speeds * self._speeds)
        thrust, torque = float(wrench[0]), wrench[1:]
        I_b = self._I_b
        tau_dis = I_b @ w_dot + _cross(w, I_b @ w) - torque
        F_dis = self._ms * v_dot + thrust * rot[:, 2] - self._ms * g_n
        # MuJoCo's force/torque sensors read the wrench the parent (UAV) exerts on
        # the child subtree (the arm) at the site, in the site frame (frame 0); the
        # arm's wrench on the UAV is minus that (checked: at rest F_mount = +m_man g e3).
        sd = d.sensordata
        mount_force = -(self._R0 @ sd[self._s_force:self._s_force + 3])
        mount_torque = -(self._R0 @ sd[self._s_torque:self._s_torque + 3])
        tau_mount_o = mount_torque + _cross(self._p0, mount_force)
        F_dis_mount = rot @ mount_force + self._mman * (v_dot - g_n)
        euler = euler_zyx(rot)
        truth = Truth(
            t=t, position=pos, velocity=vel, euler=euler, rotation=rot, body_rate=w,
            q=q, qd=qd, qdd=qdd, v_dot=v_dot, body_rate_dot=w_dot, specific_force=f_spec,
            rotor_speeds=self._speeds.copy(), thrust=thrust, torque=torque,
            joint_torque=np.array(tau_j, dtype=float),
            tau_dis=tau_dis, F_dis=F_dis, mount_force=mount_force, mount_torque=mount_torque,
            tau_dis_mount=tau_mount_o, F_dis_mount=F_dis_mount,
            gyro=sd[self._s_gyro:self._s_gyro + 3].copy(),
            accelerometer=sd[self._s_acc:self._s_acc + 3].copy(),
            saturated=self._saturated,
        )
        meas = [pos, vel, euler, w, f_spec, q, qd]
        nz = self.noise
        if nz is not None and nz.any:
            g = self.rng
            stds = (nz.position, nz.velocity, nz.attitude, nz.gyro, nz.accelerometer,
                    nz.encoder, nz.joint_rate)
            meas = [x + std * g.standard_normal(x.shape) if std > 0.0 else x.copy()
                    for x, std in zip(meas, stds)]
        else:
            meas = [x.copy() for x in meas]
        self._state = PlantState(t, *meas, q_r.copy(), qd_r.copy(), qdd_r.copy(), truth)


def _solve_small(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x = b`` for the servo's small SPD system (closed form up to 2×2)."""
    n = b.shape[0]
    if n == 1:
        return b / a[0, 0]
    if n == 2:
        det = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
        return np.array([(a[1, 1] * b[0] - a[0, 1] * b[1]) / det,
                         (a[0, 0] * b[1] - a[1, 0] * b[0]) / det])
    return np.linalg.solve(a, b)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


# ---------------------------------------------------------------------------
# a simple hover controller (plain Python, not the project's controller)
# ---------------------------------------------------------------------------
class HoverController:
    """PID on position and Euler attitude with gravity feed-forward.

    Outer loop: ``a = −k_p e_p − k_d v − k_i ∫e_p``; thrust vector
    ``f = m_s (g e3 − a)`` gives ``F_t = ‖f‖`` and the desired roll/pitch
    (NOTES.md, eq27 derived) with the tilt limited to ``max_tilt``.  Inner loop:
    ``τ = I_b (−k_pa e_Φ − k_da ω − k_ia ∫e_Φ) + ω × I_b ω − tau_ff``.
    Allocation by :func:`allocate` (yaw desaturated first).  It holds the
    vehicle near a set point while the arm moves; the integral terms take up
    the static moment of an offset arm.
    """

    def __init__(self, model, position=(0.0, 0.0, 0.0), yaw: float = 0.0, dt: float = 0.001,
                 pos_frequency: float = 2.0, att_frequency: float = 15.0, damping: float = 0.9,
                 pos_integral: float = 0.5, att_integral: float = 2.0,
                 max_tilt: float = math.radians(30.0)):
        self.model = model
        self.position = _vec(position, 3, "position")
        self.yaw = float(yaw)
        self.dt = float(dt)
        wp, wa = float(pos_frequency), float(att_frequency)
        self.kp, self.kd, self.ki = wp * wp, 2.0 * damping * wp, float(pos_integral)
        self.kpa, self.kda, self.kia = wa * wa, 2.0 * damping * wa, float(att_integral)
        self.max_tilt = float(max_tilt)
        self.saturated = False
        self.reset()

    def reset(self) -> None:
        self._ip = np.zeros(3)
        self._ia = np.zeros(3)

    def __call__(self, state: PlantState, force_ff=None, tau_ff=None) -> np.ndarray:
        """Rotor speeds for the measured ``state``; ``force_ff`` (NED, N) is
        subtracted from the thrust vector and ``tau_ff`` (Σ_B, N m) from the
        torque (pass F̂_dis, τ̂_dis to compensate)."""
        m = self.model
        ms, g = m.mass_total, m.gravity
        e_p = state.position - self.position
        self._ip += e_p * self.dt
        a = -self.kp * e_p - self.kd * state.velocity - self.ki * self._ip
        f = ms * (np.array([0.0, 0.0, g]) - a)
        if force_ff is not None:
            f = f - _vec(force_ff, 3, "force_ff")
        # tilt limit: keep the vertical component, shrink the horizontal one
        horiz = math.hypot(f[0], f[1])
        lim = max(f[2], 0.1 * ms * g) * math.tan(self.max_tilt)
        if horiz > lim:
            f[:2] *= lim / horiz
        f[2] = max(f[2], 0.1 * ms * g)
        ft = float(np.linalg.norm(f))
        b = f / ft
        sy, cy = math.sin(self.yaw), math.cos(self.yaw)
        phi_d = math.asin(max(-1.0, min(1.0, b[0] * sy - b[1] * cy)))
        theta_d = math.atan2(b[0] * cy + b[1] * sy, b[2])
        e_a = state.euler - np.array([phi_d, theta_d, self.yaw])
        e_a = (e_a + math.pi) % (2.0 * math.pi) - math.pi
        self._ia += e_a * self.dt
        w = state.body_rate
        I_b = m.uav_inertia
        tau = I_b @ (-self.kpa * e_a - self.kda * w - self.kia * self._ia) + _cross(w, I_b @ w)
        if tau_ff is not None:
            tau = tau - _vec(tau_ff, 3, "tau_ff")
        speeds, self.saturated = allocate(m, ft, tau)
        return speeds


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------
def rotation_zyx(euler) -> np.ndarray:
    """eq18: ``R = Rz(ψ) Ry(θ) Rx(φ)`` for ``euler = (φ, θ, ψ)``."""
    phi, theta, psi = _vec(euler, 3, "euler")
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array([
        [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
        [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
        [-st, ct * sf, ct * cf],
    ])


def euler_zyx(rot: np.ndarray) -> np.ndarray:
    """(φ, θ, ψ) of ``R = Rz(ψ) Ry(θ) Rx(φ)``."""
    r = np.asarray(rot, dtype=float)
    return np.array([
        math.atan2(r[2, 1], r[2, 2]),
        math.asin(max(-1.0, min(1.0, -r[2, 0]))),
        math.atan2(r[1, 0], r[0, 0]),
    ])


def _quat_from_rotation(rot: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(rot, dtype=float).ravel())
    return q


def _vec(x, n: int, name: str) -> np.ndarray:
    try:
        v = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected {n} numbers, got {x!r}") from None
    if v.shape != (n,):
        raise ValueError(f"{name}: expected shape ({n},), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name}: must be finite, got {v}")
    return v.copy()


__all__ = [
    "HoverController",
    "Plant",
    "PlantState",
    "SensorNoise",
    "Truth",
    "allocate",
    "allocation_matrix",
    "euler_zyx",
    "hover_rotor_speeds",
    "rotation_zyx",
    "rotor_wrench",
]
