"""Textbook Kalman filter for the disturbance estimator (test oracle, not shipped).

Over 400 lines because it is the whole estimator written independently:
chains, measurement models and the rigid-body pseudo-measurement together.

Written from the filter's equations, not from the Rust code
(``crates/aerman-core/src/kalman.rs`` runs per-axis scalar updates on shared
covariances; this file runs whole-vector updates on stacked states):

* **Process model.** Each axis is the continuous integrator chain
  ``ẋ = A x + G w`` with ``x = [x, ẋ, ẍ]`` driven by white jerk ``w`` of PSD
  ``s`` (and, on the body-rate and NED-position axes, a fourth state, a
  random-walk bias ``b`` of the model-predicted acceleration with PSD
  ``s_b``). ``F = expm(A T)`` (a finite series: ``A`` is nilpotent) and
  ``Q = ∫₀ᵀ expm(A τ) G S Gᵀ expm(A τ)ᵀ dτ``, integrated by Gauss-Legendre
  quadrature (exact for the polynomial integrand). Axes are stacked into one
  state per group (3 body rates, 3 NED axes, n joints) with block-diagonal
  ``F`` and ``Q``.
* **Predict.** ``x⁺ = F x``, ``P⁺ = F P Fᵀ + Q`` (P is kept symmetric as
  ``(P + Pᵀ)/2`` after each step).
* **Update.** All of a group's measurements of one step at once,
  ``z = H x + v``, ``v ~ N(0, R)``: ``S = H P Hᵀ + R``,
  ``K = P Hᵀ S⁻¹`` (Cholesky solve), ``x⁺ = x + K (z − H x)``, and the Joseph
  form ``P⁺ = (I − K H) P (I − K H)ᵀ + K R Kᵀ``. With a diagonal ``R`` this
  equals any sequence of scalar updates in exact arithmetic, so the Rust
  filter and this one differ by round-off only.
* **Measurements.** Body rates: the gyro ``ω`` and, with rotor speeds, the
  model's ``ω̇`` as a measurement of ``ω̇ − b``. NED axes: motion capture
  ``p``, ``v``, the accelerometer ``v̇ = R f + g e3`` when given, and the
  model's ``v̇`` as a measurement of ``v̇ − b``. Joints: encoders ``q``,
  ``q̇`` and the planner's ``q̈`` when given (variance 1e-12, and then used
  as given). The model is the coupled Newton-Euler equations about O with the
  exact arm momentum, solved for ``(v̇_n, ω̇_b)`` from the eq22 rotor wrench
  at the measured ``ω_b`` and the joints' posterior; so the joint group is
  updated first.
* **Initialisation.** ``P₀ = 100 I`` (bias variance 1); on the first step each
  axis starts at the measured value and rate, zero acceleration and zero bias.
* F̂_dis and τ̂_dis from the posterior by eq20/eq21 (:class:`reference.RefModel`).

The rotor layout is typed here from the eq22 table of
``docs/derivations.md#eq22``; the only thing shared with the Rust code is the
documented algorithm.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from math import factorial
from typing import Any

import numpy as np
from scipy.linalg import block_diag, cho_factor, cho_solve

from reference import E3, RefModel, euler_zyx, skew

P0_DIAG = 100.0
P0_BIAS = 1.0
QDD_KNOWN_VARIANCE = 1e-12

NOISE_KEYS = (
    "gyro",
    "accel",
    "position",
    "velocity",
    "encoder",
    "joint_rate",
    "model_omega_dot",
    "model_v_dot",
    "jerk_angular",
    "jerk_linear",
    "jerk_joint",
    "bias_angular",
    "bias_linear",
)

# docs/derivations.md#eq22: (x_i / d, y_i / d, s_i); thrust along −z_B.
S3 = np.sqrt(3.0) / 2.0
ROTOR_LAYOUT = np.array(
    [
        [0.0, 1.0, -1.0],
        [0.0, -1.0, 1.0],
        [S3, -0.5, -1.0],
        [-S3, 0.5, 1.0],
        [S3, 0.5, 1.0],
        [-S3, -0.5, -1.0],
    ]
)


def mixer(arm_length: float, thrust_coeff: float, torque_coeff: float) -> np.ndarray:
    """eq22 as a 4×6 matrix: ``[F_t, τx, τy, τz] = M ω²`` with
    ``τx = −Σ y f``, ``τy = Σ x f``, ``τz = Σ s c_τ ω²``."""
    x, y, s = ROTOR_LAYOUT.T * np.array([[arm_length], [arm_length], [1.0]])
    return np.vstack(
        [
            thrust_coeff * np.ones(6),
            -thrust_coeff * y,
            thrust_coeff * x,
            torque_coeff * s,
        ]
    )


# ---------------------------------------------------------------------------
# process model from the continuous system
# ---------------------------------------------------------------------------
def continuous_axis(bias: bool) -> tuple[np.ndarray, np.ndarray]:
    """``(A, G)`` of one axis: ``d/dt [x, ẋ, ẍ(, b)] = A x + G w``; ``w`` =
    (jerk(, bias rate))."""
    n = 4 if bias else 3
    a = np.zeros((n, n))
    a[0, 1] = a[1, 2] = 1.0
    g = np.zeros((n, 2 if bias else 1))
    g[2, 0] = 1.0
    if bias:
        g[3, 1] = 1.0
    return a, g


def _expm_nilpotent(a: np.ndarray, t: float) -> np.ndarray:
    """``expm(A t)`` for nilpotent ``A`` (``Aⁿ = 0``): the finite series."""
    n = a.shape[0]
    out = np.zeros_like(a)
    term = np.eye(n)
    for k in range(n):
        out = out + term * t**k / factorial(k)
        term = term @ a
    assert not np.any(term), "A is not nilpotent"
    return out


def discretise(
    a: np.ndarray, g: np.ndarray, psd: np.ndarray, dt: float, nodes: int = 6
) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order discretisation of ``ẋ = A x + G w``, ``E[w wᵀ] = S δ``:
    ``F = expm(A T)``, ``Q = ∫₀ᵀ expm(Aτ) G S Gᵀ expm(Aτ)ᵀ dτ`` by
    Gauss-Legendre quadrature with ``nodes`` points (exact for polynomial
    integrands of degree < 2·nodes)."""
    f = _expm_nilpotent(a, dt)
    xs, ws = np.polynomial.legendre.leggauss(nodes)
    gsg = g @ psd @ g.T
    q = np.zeros_like(a)
    for x, w in zip(xs, ws, strict=True):
        tau = 0.5 * dt * (x + 1.0)
        e = _expm_nilpotent(a, tau)
        q = q + 0.5 * dt * w * (e @ gsg @ e.T)
    return f, 0.5 * (q + q.T)


def chain_matrices(
    dt: float, jerk_psd: float, bias_psd: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``(F, Q)`` of one axis (white-jerk chain, optional bias random walk)."""
    a, g = continuous_axis(bias_psd is not None)
    psd = np.diag([jerk_psd] if bias_psd is None else [jerk_psd, bias_psd])
    return discretise(a, g, psd, dt)


# ---------------------------------------------------------------------------
# the filter
# ---------------------------------------------------------------------------
class KalmanFilter:
    """A linear Kalman filter: ``x⁺ = F x``, ``P⁺ = F P Fᵀ + Q``; vector
    updates with the gain ``K = P Hᵀ (H P Hᵀ + R)⁻¹`` and the Joseph form."""

    def __init__(self, f: np.ndarray, q: np.ndarray, p0: np.ndarray):
        self.f, self.q, self.p0 = f, q, p0
        self.n = f.shape[0]
        self.x = np.zeros(self.n)
        self.p = p0.copy()

    def predict(self) -> None:
        self.x = self.f @ self.x
        p = self.f @ self.p @ self.f.T + self.q
        self.p = 0.5 * (p + p.T)

    def correct(self, h: np.ndarray, z: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Update with ``z = H x + v``, ``cov(v) = R``; returns the gain ``K``."""
        h = np.atleast_2d(np.asarray(h, float))
        z = np.atleast_1d(np.asarray(z, float))
        r = np.atleast_2d(np.asarray(r, float))
        s = h @ self.p @ h.T + r
        # K = P Hᵀ S⁻¹, i.e. Kᵀ = S⁻¹ H P (S symmetric positive definite).
        k = cho_solve(cho_factor(s), h @ self.p).T
        self.x = self.x + k @ (z - h @ self.x)
        a = np.eye(self.n) - k @ h
        p = a @ self.p @ a.T + k @ r @ k.T
        self.p = 0.5 * (p + p.T)
        return k


class Chain(KalmanFilter):
    """One axis ``[x, ẋ, ẍ]`` (plus a bias ``b`` if ``bias_psd`` is given)."""

    def __init__(self, dt: float, jerk_psd: float, bias_psd: float | None = None):
        f, q = chain_matrices(dt, jerk_psd, bias_psd)
        p0 = np.diag([P0_DIAG] * 3 + ([] if bias_psd is None else [P0_BIAS]))
        super().__init__(f, q, p0)

    def update(self, idx: int, z: float, r: float) -> None:
        """Scalar measurement of state ``idx`` with variance ``r``."""
        h = np.zeros((1, self.n))
        h[0, idx] = 1.0
        self.correct(h, [z], [[r]])


class AxisGroup(KalmanFilter):
    """``m`` identical axes stacked: state ``[axis 0, axis 1, ...]``."""

    def __init__(self, m: int, dt: float, jerk_psd: float, bias_psd: float | None = None):
        f, q = chain_matrices(dt, jerk_psd, bias_psd)
        self.per_axis = f.shape[0]
        self.m = m
        p0 = np.diag([P0_DIAG] * 3 + ([] if bias_psd is None else [P0_BIAS]))
        super().__init__(block_diag(*[f] * m), block_diag(*[q] * m), block_diag(*[p0] * m))

    def start(self, value: np.ndarray, rate: np.ndarray) -> None:
        """Measured value and rate, zero acceleration and bias, ``P = P₀``."""
        self.x = np.zeros(self.n)
        self.x[0 :: self.per_axis] = value
        self.x[1 :: self.per_axis] = rate
        self.p = self.p0.copy()

    def rows(self, weights: Sequence[float]) -> np.ndarray:
        """``H`` (m × n) measuring ``Σ weights[i] x_i`` on every axis."""
        w = np.zeros(self.per_axis)
        w[: len(weights)] = weights
        return np.kron(np.eye(self.m), w)

    def component(self, i: int) -> np.ndarray:
        return self.x[i :: self.per_axis].copy()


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
    model_inputs: dict[str, Any] | None
    model_body_rate_dot: np.ndarray | None
    model_v_dot: np.ndarray | None


def model_accelerations(
    ref: RefModel,
    uav_inertia: np.ndarray,
    st: Any,
    rot: np.ndarray,
    omega: np.ndarray,
    thrust: float,
    torque: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Newton-Euler of the whole system about O (exact arm momentum), solved
    for ``(v̇_n, ω̇_b)`` given the rotor wrench: returns (v̇_n, ω̇_b)."""
    ms = ref.mass_total
    w = omega
    r = st.r_oc
    g_b = rot.T @ (ref.gravity * E3)
    sr = ms * skew(r)
    m = np.zeros((6, 6))
    m[:3, :3] = ms * np.eye(3)
    m[:3, 3:] = -sr
    m[3:, :3] = sr
    m[3:, 3:] = uav_inertia + st.I_man
    rhs1 = (
        np.array([0.0, 0.0, -thrust])
        + ms * g_b
        - ms * (np.cross(w, np.cross(w, r)) + 2.0 * np.cross(w, st.r_oc_dot) + st.r_oc_ddot)
    )
    rhs2 = (
        torque
        - np.cross(w, uav_inertia @ w)
        - np.cross(w, st.I_man @ w)
        - st.I_man_dot @ w
        + ms * np.cross(r, g_b)
        - np.cross(w, st.L_man)
        - st.L_man_dot
    )
    sol = np.linalg.solve(m, np.concatenate([rhs1, rhs2]))
    return rot @ sol[:3], sol[3:]


class RefEstimator:
    """The disturbance estimator as three textbook Kalman filters (see the
    module docstring)."""

    def __init__(
        self,
        data: Mapping[str, Any],
        noise: Mapping[str, float],
        dt: float = 1e-3,
        exact: bool = False,
    ):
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
        nz = self.noise
        self.rate = AxisGroup(3, dt, nz["jerk_angular"], nz["bias_angular"])
        self.pos = AxisGroup(3, dt, nz["jerk_linear"], nz["bias_linear"])
        self.joint = AxisGroup(self.ref.n, dt, nz["jerk_joint"])
        self.initialised = False

    def reset(self) -> None:
        self.initialised = False

    @staticmethod
    def _stack(
        parts: list[tuple[np.ndarray, np.ndarray, float]],
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        h = np.vstack([p[0] for p in parts])
        z = np.concatenate([p[1] for p in parts])
        r = np.diag(np.concatenate([np.full(len(p[1]), p[2]) for p in parts]))
        return h, z, r

    def update(
        self,
        position: Any,
        velocity: Any,
        euler: Any,
        body_rate: Any,
        q: Any,
        qd: Any,
        qdd: Any = None,
        specific_force: Any = None,
        rotor_speeds: Any = None,
    ) -> RefEstimate:
        nz = self.noise
        position, velocity, euler, body_rate, q, qd = (
            np.asarray(a, float) for a in (position, velocity, euler, body_rate, q, qd)
        )
        rot = euler_zyx(euler)
        if not self.initialised:
            self.rate.start(body_rate, np.zeros(3))
            self.pos.start(position, velocity)
            self.joint.start(q, qd)
            self.initialised = True
        for flt in (self.rate, self.pos, self.joint):
            flt.predict()

        # joints first: the model below is evaluated at their posterior
        known = None if qdd is None else np.asarray(qdd, float)
        parts = [
            (self.joint.rows([1.0]), q, nz["encoder"] ** 2),
            (self.joint.rows([0.0, 1.0]), qd, nz["joint_rate"] ** 2),
        ]
        if known is not None:
            parts.append((self.joint.rows([0.0, 0.0, 1.0]), known, QDD_KNOWN_VARIANCE))
        self.joint.correct(*self._stack(parts))
        qf, qdf = self.joint.component(0), self.joint.component(1)
        qddf = known.copy() if known is not None else self.joint.component(2)
        st = self.ref.state(qf, qdf, qddf)

        model_inputs = model_wd = model_vd = None
        if rotor_speeds is not None:
            wrench = self.mix @ np.asarray(rotor_speeds, float) ** 2
            model_inputs = {
                "q": qf,
                "qd": qdf,
                "qdd": qddf,
                "euler": euler.copy(),
                "body_rate": body_rate.copy(),
                "thrust": wrench[0],
                "torque": wrench[1:].copy(),
            }
            model_vd, model_wd = model_accelerations(
                self.ref, self.uav_inertia, st, rot, body_rate, wrench[0], wrench[1:]
            )

        rate_parts = [(self.rate.rows([1.0]), body_rate, nz["gyro"] ** 2)]
        if model_wd is not None:
            rate_parts.append(
                (self.rate.rows([0.0, 1.0, 0.0, -1.0]), model_wd, nz["model_omega_dot"] ** 2)
            )
        self.rate.correct(*self._stack(rate_parts))

        pos_parts = [
            (self.pos.rows([1.0]), position, nz["position"] ** 2),
            (self.pos.rows([0.0, 1.0]), velocity, nz["velocity"] ** 2),
        ]
        if specific_force is not None:
            accel_n = rot @ np.asarray(specific_force, float) + self.ref.gravity * E3
            pos_parts.append((self.pos.rows([0.0, 0.0, 1.0]), accel_n, nz["accel"] ** 2))
        if model_vd is not None:
            pos_parts.append(
                (self.pos.rows([0.0, 0.0, 1.0, -1.0]), model_vd, nz["model_v_dot"] ** 2)
            )
        self.pos.correct(*self._stack(pos_parts))

        omega, omega_dot = self.rate.component(0), self.rate.component(1)
        v_dot = self.pos.component(2)
        f_dis, tau_dis = self.ref.disturbance(
            qf, qdf, qddf, euler, omega, omega_dot, v_dot, exact=self.exact
        )
        return RefEstimate(
            body_rate=omega,
            body_rate_dot=omega_dot,
            v_dot=v_dot,
            q=qf,
            qd=qdf,
            qdd=qddf,
            r_oc_ddot=st.r_oc_ddot,
            F_dis=f_dis,
            tau_dis=tau_dis,
            model_inputs=model_inputs,
            model_body_rate_dot=model_wd,
            model_v_dot=model_vd,
        )
