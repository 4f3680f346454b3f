"""Numpy reference of the disturbance estimator (test oracle, not shipped).

Mirrors, step for step, what ``crates/aerman-core/src/kalman.rs`` and
``estimator.rs`` document, so that the Rust filter can be compared with it to
round-off:

* one filter per axis (3 body rates, 3 NED positions, n joints) on the chain
  ``[x, ẋ, ẍ]`` driven by white jerk of PSD ``s``, discretised exactly for
  ``dt``: ``F = [[1, T, T²/2], [0, 1, T], [0, 0, 1]]``,
  ``Q = s [[T⁵/20, T⁴/8, T³/6], [T⁴/8, T³/3, T²/2], [T³/6, T²/2, T]]``;
* the body-rate and NED-position chains carry a fourth state, a random-walk
  bias ``b`` of the model-predicted acceleration (PSD ``bias_angular`` /
  ``bias_linear``: ``F`` gets a 1 and ``Q`` the entry ``s_b T``);
* initial covariance ``100 I`` (bias variance 1); on the first update each
  chain is seeded with the measured value and rate and zero acceleration
  ``[x, ẋ, 0]`` (and zero bias);
* every step: predict all chains, then sequential scalar Joseph-form updates
  ``P⁺ = (I − k h) P (I − k h)ᵀ + r k kᵀ`` in this order: gyro on each body
  rate; per NED axis position, velocity, then the accelerometer's
  ``v̇ = R f + g e3`` (when given); per joint angle, rate, then a known q̈
  (variance 1e-12, when given);
* with rotor speeds: the eq22 wrench and the coupled Newton-Euler equations
  about O (exact arm momentum) solved for ``(v̇_n, ω̇_b)`` at the measured
  ``ω_b`` and the filtered joint state, fed back as pseudo-measurements of ``ω̇_b − b``
  (``h = [0, 1, 0, −1]`` on the rate chains) and ``v̇_n − b``
  (``h = [0, 0, 1, −1]`` on the position chains);
* F̂_dis and τ̂_dis from the filtered state by eq20/eq21 (numpy model of
  ``reference.py``).

The inertia parameters come from :class:`reference.RefModel` (numpy, written
from the paper), the rotor layout from the table in NOTES.md, so the only
thing shared with the Rust code is the documented algorithm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from reference import E3, RefModel, euler_zyx

P0_DIAG = 100.0
QDD_KNOWN_VARIANCE = 1e-12

NOISE_KEYS = ("gyro", "accel", "position", "velocity", "encoder", "joint_rate",
              "model_omega_dot", "model_v_dot", "jerk_angular", "jerk_linear", "jerk_joint",
              "bias_angular", "bias_linear")

# NOTES.md, "Rotor layout implied by eq22": (x_i / d, y_i / d, s_i).
S3 = np.sqrt(3.0) / 2.0
ROTOR_LAYOUT = np.array([
    [0.0, 1.0, -1.0],
    [0.0, -1.0, 1.0],
    [S3, -0.5, -1.0],
    [-S3, 0.5, 1.0],
    [S3, 0.5, 1.0],
    [-S3, -0.5, -1.0],
])


def mixer(arm_length: float, thrust_coeff: float, torque_coeff: float) -> np.ndarray:
    """eq22 as a 4×6 matrix: ``[F_t, τx, τy, τz] = M ω²`` (NOTES.md table)."""
    x, y, s = ROTOR_LAYOUT.T * np.array([[arm_length], [arm_length], [1.0]])
    return np.vstack([
        thrust_coeff * np.ones(6),
        -thrust_coeff * y,
        thrust_coeff * x,
        torque_coeff * s,
    ])


def chain_matrices(dt: float, jerk_psd: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of the white-jerk chain: (F, Q)."""
    t = dt
    f = np.array([[1.0, t, 0.5 * t * t], [0.0, 1.0, t], [0.0, 0.0, 1.0]])
    q = jerk_psd * np.array([
        [t**5 / 20.0, t**4 / 8.0, t**3 / 6.0],
        [t**4 / 8.0, t**3 / 3.0, t**2 / 2.0],
        [t**3 / 6.0, t**2 / 2.0, t],
    ])
    return f, q


class Chain:
    """One axis ``[x, ẋ, ẍ]`` (plus a bias ``b`` if ``bias_psd`` is given)
    with its covariance."""

    def __init__(self, dt: float, jerk_psd: float, bias_psd: float | None = None):
        f, q = chain_matrices(dt, jerk_psd)
        self.p0 = P0_DIAG * np.eye(3)
        if bias_psd is not None:
            f4, q4 = np.eye(4), np.zeros((4, 4))
            f4[:3, :3], q4[:3, :3] = f, q
            q4[3, 3] = bias_psd * dt
            f, q = f4, q4
            self.p0 = np.diag([P0_DIAG] * 3 + [1.0])
        self.f, self.q = f, q
        self.n = f.shape[0]
        self.x = np.zeros(self.n)
        self.p = self.p0.copy()

    def seed(self, x: float, xd: float) -> None:
        self.x = np.zeros(self.n)
        self.x[:2] = (x, xd)
        self.p = self.p0.copy()

    def predict(self) -> None:
        self.x = self.f @ self.x
        p = self.f @ self.p @ self.f.T + self.q
        self.p = 0.5 * (p + p.T)

    def update(self, idx: int, z: float, r: float) -> None:
        """Joseph-form update with a direct measurement of state ``idx``."""
        s = self.p[idx, idx] + r
        k = self.p[:, idx] / s
        self.x = self.x + k * (z - self.x[idx])
        a = np.eye(self.n)
        a[:, idx] -= k
        p = a @ self.p @ a.T + r * np.outer(k, k)
        self.p = 0.5 * (p + p.T)

    def update_row(self, h: np.ndarray, z: float, r: float) -> None:
        """Joseph-form update with a scalar measurement ``z = h x``."""
        ph = self.p @ h
        s = h @ ph + r
        k = ph / s
        self.x = self.x + k * (z - h @ self.x)
        a = np.eye(self.n) - np.outer(k, h)
        p = a @ self.p @ a.T + r * np.outer(k, k)
        self.p = 0.5 * (p + p.T)


@dataclass
class RefEstimate:
    body_rate: np.ndarray
    body_rate_dot: np.ndarray
    v_dot: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    r_oc_ddot: np.ndarray
    F_dis: np.ndarray
    tau_dis: np.ndarray
    # what the model pseudo-measurement used and gave (None without rotor speeds)
    model_inputs: dict | None
    model_body_rate_dot: np.ndarray | None
    model_v_dot: np.ndarray | None


def model_accelerations(ref: RefModel, uav_inertia: np.ndarray, st, rot: np.ndarray,
                        omega: np.ndarray, thrust: float, torque: np.ndarray):
    """Newton-Euler of the whole system about O (exact arm momentum), solved
    for ``(v̇_n, ω̇_b)`` given the rotor wrench: returns (v̇_n, ω̇_b)."""
    ms = ref.mass_total
    w = omega
    r = st.r_oc
    g_b = rot.T @ (ref.gravity * E3)
    sr = ms * np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    m = np.zeros((6, 6))
    m[:3, :3] = ms * np.eye(3)
    m[:3, 3:] = -sr
    m[3:, :3] = sr
    m[3:, 3:] = uav_inertia + st.I_man
    rhs1 = (np.array([0.0, 0.0, -thrust]) + ms * g_b
            - ms * (np.cross(w, np.cross(w, r)) + 2.0 * np.cross(w, st.r_oc_dot) + st.r_oc_ddot))
    rhs2 = (torque - np.cross(w, uav_inertia @ w) - np.cross(w, st.I_man @ w) - st.I_man_dot @ w
            + ms * np.cross(r, g_b) - np.cross(w, st.L_man) - st.L_man_dot)
    sol = np.linalg.solve(m, np.concatenate([rhs1, rhs2]))
    return rot @ sol[:3], sol[3:]


class RefEstimator:
    """The estimator of ``estimator.rs`` in numpy (see the module docstring)."""

    def __init__(self, data: Mapping, noise: Mapping[str, float], dt: float = 1e-3,
                 exact: bool = False):
        """``data``: the model dict (TOML schema); ``noise``: every key of
        NOISE_KEYS (e.g. ``DisturbanceEstimator.noise``)."""
        self.ref = RefModel.from_dict(data)
        self.uav_inertia = np.asarray(data["uav"]["inertia"], float)
        r = data["rotors"]
        self.mix = mixer(r["arm_length"], r["thrust_coeff"], r["torque_coeff"])
        self.dt = dt
        self.exact = exact
        self.noise = dict(noise)
        missing = [k for k in NOISE_KEYS if k not in self.noise]
        if missing:
            raise KeyError(f"noise parameters missing: {missing}")
        n = self.ref.n
        nz = self.noise
        self.rate = [Chain(dt, nz["jerk_angular"], nz["bias_angular"]) for _ in range(3)]
        self.pos = [Chain(dt, nz["jerk_linear"], nz["bias_linear"]) for _ in range(3)]
        self.joint = [Chain(dt, nz["jerk_joint"]) for _ in range(n)]
        self.initialised = False

    def reset(self) -> None:
        self.initialised = False

    def update(self, position, velocity, euler, body_rate, q, qd, qdd=None,
               specific_force=None, rotor_speeds=None) -> RefEstimate:
        nz = self.noise
        position, velocity, euler, body_rate, q, qd = (
            np.asarray(a, float) for a in (position, velocity, euler, body_rate, q, qd))
        rot = euler_zyx(euler)
        if not self.initialised:
            for c, w in zip(self.rate, body_rate):
                c.seed(w, 0.0)
            for c, p, v in zip(self.pos, position, velocity):
                c.seed(p, v)
            for c, a, b in zip(self.joint, q, qd):
                c.seed(a, b)
            self.initialised = True
        for c in self.rate + self.pos + self.joint:
            c.predict()
        for c, w in zip(self.rate, body_rate):
            c.update(0, w, nz["gyro"] ** 2)
        accel_n = None
        if specific_force is not None:
            accel_n = rot @ np.asarray(specific_force, float) + self.ref.gravity * E3
        for i, (c, p, v) in enumerate(zip(self.pos, position, velocity)):
            c.update(0, p, nz["position"] ** 2)
            c.update(1, v, nz["velocity"] ** 2)
            if accel_n is not None:
                c.update(2, accel_n[i], nz["accel"] ** 2)
        known = None if qdd is None else np.asarray(qdd, float)
        for j, c in enumerate(self.joint):
            c.update(0, q[j], nz["encoder"] ** 2)
            c.update(1, qd[j], nz["joint_rate"] ** 2)
            if known is not None:
                c.update(2, known[j], QDD_KNOWN_VARIANCE)
        qf = np.array([c.x[0] for c in self.joint])
        qdf = np.array([c.x[1] for c in self.joint])
        qddf = known.copy() if known is not None else np.array([c.x[2] for c in self.joint])
        st = self.ref.state(qf, qdf, qddf)
        # The model is evaluated at the measured body rate (estimator.rs).
        omega = body_rate.copy()
        model_inputs = model_wd = model_vd = None
        if rotor_speeds is not None:
            u = np.asarray(rotor_speeds, float) ** 2
            wrench = self.mix @ u
            model_inputs = {"q": qf, "qd": qdf, "qdd": qddf, "euler": euler.copy(),
                            "body_rate": omega.copy(), "thrust": wrench[0],
                            "torque": wrench[1:].copy()}
            model_vd, model_wd = model_accelerations(
                self.ref, self.uav_inertia, st, rot, omega, wrench[0], wrench[1:])
            for c, z in zip(self.rate, model_wd):
                c.update_row(np.array([0.0, 1.0, 0.0, -1.0]), z, nz["model_omega_dot"] ** 2)
            for c, z in zip(self.pos, model_vd):
                c.update_row(np.array([0.0, 0.0, 1.0, -1.0]), z, nz["model_v_dot"] ** 2)
        omega = np.array([c.x[0] for c in self.rate])
        omega_dot = np.array([c.x[1] for c in self.rate])
        v_dot = np.array([c.x[2] for c in self.pos])
        f_dis, tau_dis = self.ref.disturbance(qf, qdf, qddf, euler, omega, omega_dot, v_dot,
                                              exact=self.exact)
        return RefEstimate(
            body_rate=omega, body_rate_dot=omega_dot, v_dot=v_dot, q=qf, qd=qdf, qdd=qddf,
            r_oc_ddot=st.r_oc_ddot, F_dis=f_dis, tau_dis=tau_dis, model_inputs=model_inputs,
            model_body_rate_dot=model_wd, model_v_dot=model_vd,
        )
