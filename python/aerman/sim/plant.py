"""The MuJoCo plant: the aerial manipulator as physics nobody here wrote.

:class:`Plant` steps the model of :func:`aerman.sim.build_spec` at the
control period ``dt`` (optionally in ``substeps`` integrator steps).  The
arm's joints follow a reference on an exact computed-torque servo: at every
integrator step the joint torques are solved from MuJoCo's own mass matrix
and bias forces so that ``q̈ = q̈_ref + k_d (q̇_ref − q̇) + k_p (q_ref − q)``
holds with the UAV free, the rotor forces applied and (if set) an external
wrench.  A callable reference is evaluated at every integrator step
(:mod:`aerman.sim.reference`).

Timing of the truth (docs/derivations.md#timing)
    After :meth:`Plant.reset` and after every :meth:`Plant.step` the plant
    evaluates the instant ``t`` it has reached: MuJoCo's forward dynamics at
    the current ``qpos, qvel`` with the rotor speeds delivered at ``t`` (the
    last command with ideal rotors) and the joint reference at ``t``.  Every
    field of :meth:`Plant.state`, the accelerations (``qacc``), the sensors
    (mount force/torque, gyro, accelerometer) and the disturbances, belongs to
    that one evaluation: there is no mid-step sampling.  The rotor commands
    are held over each control period (zero-order hold); ideal rotors deliver
    them at once, lagged ones approach them within the period
    (docs/plant.md#rotor-dynamics).  The truth at ``t`` is the left limit: the
    next ``step`` applies new speeds from ``t`` on and the accelerations jump
    by the change of rotor wrench.

Disturbances reported (docs/derivations.md#mount)
    ``tau_dis = I_b ω̇ + ω × I_b ω − τ_rotors`` (Σ_B, about O) and
    ``F_dis = m_s v̇ + F_t R e3 − m_s g e3`` (NED, eq19) from the body's own
    accelerations; and the same from the mount sensor, ``τ_mount + p_0 × F_mount``
    and ``R F_mount + m_man (v̇ − g e3)``.  They agree unless an external wrench
    or the rotor drag is set (which the first pair contains and the mount pair
    does not).

Realism options (docs/plant.md), all off by default (the plant is then the
model exactly): rotor lag and slew limit (``rotors``, from the model's
``rotors.time_constant`` / ``rotors.slew_rate``), linear rotor drag
(``rotor_drag``) and the sensors of :class:`SensorNoise` (:mod:`.sensing`).
The module is over 400 lines because the servo, the rotor lag and the drag
all act inside one integrator loop that must stay in one place.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from ._checks import FloatArray, cross, vec
from .frames import euler_zyx, quaternion, rotation_zyx
from .mjcf import build_spec
from .reference import JointReference, Reference, Triple, evaluate
from .rotors import (
    RotorDynamics,
    allocation_matrix,
    check_dynamics,
    hover_rotor_speeds,
    lag_step,
    thrust_coeffs,
)
from .rotors import rotor_dynamics as model_rotor_dynamics
from .sensing import Sensors
from .sensors import PlantState, SensorNoise, Truth

INTEGRATORS = ("euler", "implicitfast", "rk4")


def _positive(name: str, v: Any) -> float:
    if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
        raise ValueError(f"{name}: must be positive, got {v!r}")
    return float(v)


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
    rotors : :class:`RotorDynamics` ``(time_constant s, slew_rate rad/s²)`` of the
        plant's rotors; None (default) takes them from ``model``
        (:func:`aerman.sim.rotor_dynamics`; absent fields = ideal rotors).
        Definition and timing: docs/plant.md#rotor-dynamics.
    rotor_drag : linear rotor drag ``k_d`` (s/m, >= 0): the force
        ``−k_d F_t (v_x, v_y, 0)`` in Σ_B at O (docs/plant.md#rotor-drag).
    """

    def __init__(
        self,
        model: Any,
        dt: float = 0.001,
        substeps: int = 1,
        integrator: str = "euler",
        servo_frequency: float = 60.0,
        servo_damping: float = 1.0,
        noise: SensorNoise | None = None,
        seed: int | None = 0,
        clip_rotors: bool = True,
        rotors: RotorDynamics | None = None,
        rotor_drag: float = 0.0,
    ):
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt: must be a positive number of seconds, got {dt!r}")
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise ValueError(f"substeps: must be an integer >= 1, got {substeps!r}")
        key = str(integrator).lower()
        if key not in INTEGRATORS:
            raise ValueError(f"integrator: {integrator!r} is not one of {', '.join(INTEGRATORS)}")
        wn = _positive("servo_frequency", servo_frequency)
        zeta = _positive("servo_damping", servo_damping)
        if noise is not None and not isinstance(noise, SensorNoise):
            raise ValueError(f"noise: expected a SensorNoise or None, got {type(noise).__name__}")
        self.model = model
        self.dt = float(dt)
        self.substeps = substeps
        self.integrator = key
        self.noise = noise
        self.clip_rotors = bool(clip_rotors)
        dyn = model_rotor_dynamics(model) if rotors is None else check_dynamics(rotors)
        self.rotor_dynamics: RotorDynamics = dyn
        if not (
            isinstance(rotor_drag, (int, float)) and math.isfinite(rotor_drag) and rotor_drag >= 0.0
        ):
            raise ValueError(f"rotor_drag: must be a finite number of s/m >= 0, got {rotor_drag!r}")
        self.rotor_drag = float(rotor_drag)
        self.sensors = Sensors(noise, self.dt)
        self.rng = np.random.default_rng(seed)
        self.kp = wn**2
        self.kd = 2.0 * zeta * wn
        self.n = model.n_links
        self.spec = build_spec(
            model,
            timestep=self.dt / substeps,
            integrator="implicitfast" if key == "implicitfast" else "euler",
        )
        self.mj_model = self.spec.compile()
        self.mj_data = mujoco.MjData(self.mj_model)
        m = self.mj_model
        obj = mujoco.mjtObj

        def ident(kind: Any, name: str) -> int:
            return int(mujoco.mj_name2id(m, kind, name))

        self._uav = ident(obj.mjOBJ_BODY, "uav")
        self._nv = m.nv
        self._motor = np.array(
            [ident(obj.mjOBJ_ACTUATOR, f"motor{j}") for j in range(1, self.n + 1)]
        )
        self._nr = len(allocation_matrix(model)[0])  # number of rotors
        self._rotor = np.array(
            [ident(obj.mjOBJ_ACTUATOR, f"rotor{i}") for i in range(1, self._nr + 1)]
        )

        def adr(name: str) -> int:
            return int(m.sensor_adr[ident(obj.mjOBJ_SENSOR, name)])

        self._s_force, self._s_torque = adr("mount_force"), adr("mount_torque")
        self._s_gyro, self._s_acc = adr("gyro"), adr("accelerometer")
        self._rhs = np.zeros((1 + self.n, m.nv))
        for j in range(self.n):
            self._rhs[1 + j, 6 + j] = 1.0  # S: the joint torque directions
        self._sol = np.zeros_like(self._rhs)
        self._alloc = allocation_matrix(model)
        self._gear_yaw = m.actuator_gear[self._rotor, 5].copy()
        self._thrust_scale = np.ones(self._nr)
        self._ct = thrust_coeffs(model)
        self._last_ref: Triple | None = None
        self._I_b = np.array(model.uav_inertia, dtype=float)
        self._p0 = np.array(model.base_position, dtype=float)
        self._R0 = np.array(model.base_rotation, dtype=float)
        self._g = float(model.gravity)
        self._ms = float(model.mass_total)
        self._mman = float(model.mass_arm)
        self._ext_force = np.zeros(3)
        self._ext_torque = np.zeros(3)
        self._has_ext = False
        self._reference = JointReference(self.n)
        self._speeds = hover_rotor_speeds(model)  # delivered (after the lag), rad/s
        self._command = self._speeds.copy()  # last command (after clipping), rad/s
        self._drag = np.zeros(3)
        self._saturated = False
        self._state: PlantState | None = None
        self.reset()

    # ---- set-up ------------------------------------------------------------
    def reset(
        self,
        position: Any = (0.0, 0.0, 0.0),
        euler: Any = (0.0, 0.0, 0.0),
        velocity: Any = (0.0, 0.0, 0.0),
        body_rate: Any = (0.0, 0.0, 0.0),
        q: Any = None,
        qd: Any = None,
        reference: Reference | None = None,
        rotor_speeds: Any = None,
        seed: int | None = None,
    ) -> PlantState:
        """Put the vehicle at ``position`` (NED), ``euler`` (Z-Y-X), at time 0.

        The joints start at ``q, qd`` (default: the reference at t = 0 if
        ``reference`` is given, else zero).  ``reference`` (callable
        ``t -> (q, qd, qdd)``) is the joint reference used when ``step`` gets
        none; without it the start pose is held.  ``rotor_speeds`` (the
        delivered speeds and the command at t = 0) default to
        :func:`hover_rotor_speeds`.  ``seed`` re-seeds the noise generator;
        the sensors start a new run (biases drawn, delays filled).
        """
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        m, d = self.mj_model, self.mj_data
        mujoco.mj_resetData(m, d)
        pos = vec(position, 3, "position")
        eul = vec(euler, 3, "euler")
        vel = vec(velocity, 3, "velocity")
        rate = vec(body_rate, 3, "body_rate")
        if reference is not None and not callable(reference):
            raise ValueError("reference: expected a callable t -> (q, qd, qdd)")
        if q is None and reference is not None:
            q0, qd0, _ = evaluate(reference, 0.0, self.n)
            q = q0
            if qd is None:
                qd = qd0
        qv = np.zeros(self.n) if q is None else vec(q, self.n, "q")
        qdv = np.zeros(self.n) if qd is None else vec(qd, self.n, "qd")
        if reference is None:
            self._reference.hold(qv)
        else:
            self._reference.follow(reference)
        d.qpos[0:3] = pos
        d.qpos[3:7] = quaternion(rotation_zyx(eul))
        d.qpos[7:] = qv
        d.qvel[0:3] = vel
        d.qvel[3:6] = rate
        d.qvel[6:] = qdv
        d.time = 0.0
        w0 = self._command_speeds(
            hover_rotor_speeds(self.model) if rotor_speeds is None else rotor_speeds
        )
        self._speeds = w0
        self._apply(w0)
        return self._instant(first=True)

    def set_rotor_thrust_scale(self, scale: Any) -> None:
        """Scale each rotor's thrust coefficient (a fault: e.g. ``[0.7, 1, 1, 1, 1, 1]``)
        while its drag torque ``c_τ ω²`` stays as modelled. The truth's rotor
        wrench (``thrust``, ``torque``, hence ``tau_dis``, ``F_dis``) follows."""
        sc = vec(scale, self._nr, "scale")
        if np.any(sc <= 0.0):
            raise ValueError(
                f"scale: every rotor's factor must be a positive finite number, got {sc}"
            )
        self._thrust_scale = sc
        self.mj_model.actuator_gear[self._rotor, 5] = self._gear_yaw / sc
        alloc = allocation_matrix(self.model)
        alloc[:3, :] *= sc
        self._alloc = alloc
        r = self.model.rotors
        w = self._speeds
        self._saturated = bool(np.any(w < r.min_speed) or np.any(w > r.max_speed))
        self._apply(w)
        self._instant(first=True)

    def set_external_wrench(
        self, force: Any = (0.0, 0.0, 0.0), torque: Any = (0.0, 0.0, 0.0)
    ) -> None:
        """An extra wrench on the UAV at O: ``force`` in NED (N), ``torque`` in Σ_B (N m),
        held until changed (e.g. a gust). It shows in ``truth.tau_dis`` / ``F_dis``
        (body accelerations), not in the mount-sensor pair."""
        self._ext_force = vec(force, 3, "force")
        self._ext_torque = vec(torque, 3, "torque")
        self._has_ext = bool(self._ext_force.any() or self._ext_torque.any())

    def grasp(self, mass: float, com: Any, link: int | None = None) -> None:
        """The arm closes on a payload: from the next :meth:`step` on, link
        ``link`` (1-based, default the last) carries a point mass ``mass`` (kg)
        at ``com`` (m, in the frame of the link's ``com``, Σ_j), folded in by
        the parallel-axis theorem (:mod:`.grasp`, docs/grasp.md#plant).
        :attr:`model` becomes the folded model (the truth's ``m_s``, ``m_man``
        follow); :meth:`state` keeps the instant before (the left limit).
        :meth:`reset` keeps the payload."""
        from .grasp import fold_payload, link_index, set_link_inertial

        j = link_index(self.model, link)
        folded = fold_payload(self.model, mass, com, j)
        set_link_inertial(self.mj_model, folded, j)
        self.model = folded
        self._ms = float(folded.mass_total)
        self._mman = float(folded.mass_arm)
        self._last_ref = None  # the next step evaluates its first instant anew

    # ---- stepping ----------------------------------------------------------
    @property
    def t(self) -> float:
        """Simulated time, s."""
        return float(self.mj_data.time)

    @property
    def rotor_speeds(self) -> FloatArray:
        """The delivered rotor speeds at ``t`` (rad/s): the per-step lag of
        docs/plant.md#rotor-dynamics; with ideal rotors the last command."""
        return self._speeds.copy()

    def step(
        self, rotor_speeds: Any, q_ref: Any = None, qd_ref: Any = None, qdd_ref: Any = None
    ) -> PlantState:
        """Advance one control period with the command ``rotor_speeds`` (rad/s, eq22
        order) held; the delivered speeds follow it through the rotor lag.

        Joint reference: a callable ``q_ref(t) -> (q, qd, qdd)`` (evaluated at
        every integrator step and kept for later steps), or arrays
        ``q_ref, qd_ref, qdd_ref`` held over the period (``qd_ref``, ``qdd_ref``
        default to zero), or nothing (the last reference continues).
        Returns :meth:`state` at the end of the period.
        """
        ref_changed = q_ref is not None
        if callable(q_ref):
            if qd_ref is not None or qdd_ref is not None:
                raise ValueError(
                    "qd_ref, qdd_ref: give them only with an array q_ref, not a callable"
                )
            self._reference.follow(q_ref)
        elif q_ref is not None:
            self._reference.hold(q_ref, qd_ref, qdd_ref)
        elif qd_ref is not None or qdd_ref is not None:
            raise ValueError("q_ref: missing (qd_ref/qdd_ref need it)")
        w_c = self._command_speeds(rotor_speeds)
        dyn = self.rotor_dynamics
        lo, hi = self._range()
        w0 = self._speeds
        w_end = w_c if dyn.ideal else lag_step(w0, w_c, self.dt, dyn, lo, hi)
        m, d = self.mj_model, self.mj_data
        t0 = float(d.time)
        h = self.dt / self.substeps
        for k in range(self.substeps):
            if k == 0 or not dyn.ideal:
                # each substep applies the lag at its end; the last one is the step's value
                last = k == self.substeps - 1
                self._apply(w_end if last else lag_step(w0, w_c, (k + 1) * h, dyn, lo, hi))
            # at k = 0 the state is the instant already evaluated: only the rotors changed
            self._compute(t0 + k * h, reuse=(k == 0 and not ref_changed))
            if self.integrator == "rk4":
                mujoco.mj_RungeKutta(m, d, 4)
            elif self.integrator == "implicitfast":
                mujoco.mj_implicit(m, d)
            else:
                mujoco.mj_Euler(m, d)
            d.time = t0 + (k + 1) * h  # no drift from repeated += h
        self._speeds = w_end
        return self._instant()

    def state(self) -> PlantState:
        """The instant the plant is at (same object until the next step/reset)."""
        assert self._state is not None  # set by __init__ through reset()
        return self._state

    # ---- internals ---------------------------------------------------------
    def _range(self) -> tuple[float, float]:
        r = self.model.rotors
        return (r.min_speed, r.max_speed) if self.clip_rotors else (-math.inf, math.inf)

    def _command_speeds(self, rotor_speeds: Any) -> FloatArray:
        """The checked command, clipped (``clip_rotors``); sets the saturation flag."""
        w = vec(rotor_speeds, self._nr, "rotor_speeds")
        r = self.model.rotors
        self._saturated = bool(np.any(w < r.min_speed) or np.any(w > r.max_speed))
        if self.clip_rotors:
            w = np.clip(w, r.min_speed, r.max_speed)
        self._command = w
        return w

    def _apply(self, w: FloatArray) -> None:
        """Rotor thrusts ``c_T ω²`` (per rotor, N) of the speeds ``w`` into MuJoCo."""
        self.mj_data.ctrl[self._rotor] = self._thrust_scale * self._ct * w * w

    def _compute(self, t: float, sensors: bool = False, reuse: bool = False) -> FloatArray:
        """Forward dynamics at the current state with the servo solved at time ``t``;
        returns the servo's joint torques (N m).

        ``reuse``: the state and ``t`` are those of the last call (only the
        rotor commands changed), so the position/velocity stages, the
        reference and the servo's target acceleration are kept.
        """
        m, d = self.mj_model, self.mj_data
        if not reuse or self._last_ref is None:
            self._last_ref = self._reference(t)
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
        if self._has_ext or self.rotor_drag > 0.0:
            ext = np.zeros(self._nv)
            rot = d.xmat[self._uav].reshape(3, 3)
            force = self._ext_force.copy()
            if self.rotor_drag > 0.0:
                # docs/plant.md#rotor-drag: −k_d F_t (v_x, v_y, 0) in Σ_B, F_t = Σ c_T ω²
                v_b = rot.T @ d.qvel[0:3]
                k = -self.rotor_drag * float(d.ctrl[self._rotor].sum())
                self._drag = rot @ np.array([k * v_b[0], k * v_b[1], 0.0])
                force = force + self._drag
            mujoco.mj_applyFT(
                m,
                d,
                force,
                rot @ self._ext_torque,
                d.xipos[self._uav].copy(),
                self._uav,
                ext,
            )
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
        return tau

    def _instant(self, first: bool = False) -> PlantState:
        """Evaluate the instant ``t`` and measure it (``first``: a new sensor run)."""
        d = self.mj_data
        t = float(d.time)
        tau_j = self._compute(t, sensors=True)
        assert self._last_ref is not None  # set by _compute
        rot = d.xmat[self._uav].reshape(3, 3).copy()
        v_dot = d.qacc[0:3].copy()
        w_dot = d.qacc[3:6].copy()
        w = d.qvel[3:6].copy()
        g_n = np.array([0.0, 0.0, self._g])
        wrench = self._alloc @ (self._speeds * self._speeds)
        thrust, torque = float(wrench[0]), wrench[1:]
        I_b = self._I_b
        # MuJoCo's force/torque sensors read the wrench the parent (UAV) exerts on
        # the child subtree (the arm) at the site, in the site frame (frame 0); the
        # arm's wrench on the UAV is minus that (checked: at rest F_mount = +m_man g e3).
        sd = d.sensordata
        mount_force = -(self._R0 @ sd[self._s_force : self._s_force + 3])
        mount_torque = -(self._R0 @ sd[self._s_torque : self._s_torque + 3])
        truth = Truth(
            t=t,
            position=d.qpos[0:3].copy(),
            velocity=d.qvel[0:3].copy(),
            euler=euler_zyx(rot),
            rotation=rot,
            body_rate=w,
            q=d.qpos[7:].copy(),
            qd=d.qvel[6:].copy(),
            qdd=d.qacc[6:].copy(),
            v_dot=v_dot,
            body_rate_dot=w_dot,
            specific_force=rot.T @ (v_dot - g_n),
            rotor_speeds=self._speeds.copy(),
            thrust=thrust,
            torque=torque,
            joint_torque=np.array(tau_j, dtype=float),
            tau_dis=I_b @ w_dot + cross(w, I_b @ w) - torque,
            F_dis=self._ms * v_dot + thrust * rot[:, 2] - self._ms * g_n,
            mount_force=mount_force,
            mount_torque=mount_torque,
            tau_dis_mount=mount_torque + cross(self._p0, mount_force),
            F_dis_mount=rot @ mount_force + self._mman * (v_dot - g_n),
            gyro=sd[self._s_gyro : self._s_gyro + 3].copy(),
            accelerometer=sd[self._s_acc : self._s_acc + 3].copy(),
            saturated=self._saturated,
            rotor_command=self._command.copy(),
            drag_force=self._drag.copy(),
        )
        sense = self.sensors.reset if first else self.sensors
        self._state = sense(truth, self._last_ref, self.rng)
        return self._state


def _solve_small(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a x = b`` for the servo's small SPD system (closed form up to 2×2)."""
    n = b.shape[0]
    if n == 1:
        one: FloatArray = b / a[0, 0]
        return one
    if n == 2:
        det = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
        return np.array(
            [(a[1, 1] * b[0] - a[0, 1] * b[1]) / det, (a[0, 0] * b[1] - a[1, 0] * b[0]) / det]
        )
    return np.asarray(np.linalg.solve(a, b), dtype=float)
