"""Margins of roll and pitch with the horizontal loop, the arm and the reference filters closed.

The certificate's margins (:mod:`.margins`) are those of eq30: six
decoupled double integrators, each driven by its own ν.  The vehicle has no
horizontal actuator: x and y are realised by tilting, and with compensation
off (or without the ``ω̇_b`` terms, ``compensate_angular_acceleration =
False``) the arm's inertia is not cancelled.  Here each tilt loop is closed
the way the core runs it, linearised at hover with the arm still at ``q``
(docs/reality.md#delay-margin):

- plant about O (Σ_B, small angles, roll; pitch is the same loop with
  ``x → −x``): ``φ̈ = b u`` with the authority ``b`` of the controller's
  inertia rule (``options["whole_inertia"]``,
  docs/derivations.md#whole-inertia): 1 when eq28 multiplies ν2 by the whole
  vehicle's inertia ``I_C`` about its centre of mass (the default when the
  rotors lag), ``I_b / I_C`` when by the UAV's ``I_b`` only;
  ``ÿ_O = g φ + h φ̈`` (O sits ``h = r_oc,z`` above that centre: the lever
  of the tilt);
- the controller: ``ν1 = k_p y + k_d ẏ`` (K's rows of x, y), the desired
  tilt ``φ_d = ν1 / g`` (eq24), its rate from ``ν̇1 = k_p ẏ + k_d v̇`` with
  ``v̇`` the estimated acceleration through the low-pass ``accel_tau``, its
  acceleration by the filtered difference ``derivative_tau`` (the core's
  ``ReferenceFilters``), and ``u = k_a (φ − φ_d) + k_da (φ̇ − φ̇_d) + φ̈_d + a_φ``;
- the tilt integral (``options["tilt_integral"]``, the core's
  ``control/integral.rs``, docs/derivations.md#tilt-integral): a state
  ``ȧ_φ = −k_I (φ − φ_d)`` with ``k_I = ratio · k_a k_da`` of the attitude
  row, ``ratio`` the core's ``tilt_integral_ratio`` option (both negative in K: k_I >
  0), added to ``u``; continuous here, the core's forward Euler step
  ``a ← a − k_I dt e`` (used in the next step's ν2) differs by a fraction
  of a sample; its clamp ``integral_limit`` and its freeze on saturation
  are not linear and are left out;
- the rotor lag, the hold and the computation delay of
  :func:`.margins.loop_margins`, the lag being the effective one of the
  controller (``options["rotor_time_constant_effective"]``: the rotor lead's
  ``rotor_lead_tau`` when it is on, exact when truth = model,
  docs/derivations.md#lead), the loop broken at the roll (pitch) torque
  input, which is also the only input of that lateral axis: its delay
  margin is the delay of every measurement of the axis the loop tolerates.

Left out: the position integral of x and y (``integral_gain``; its corner
``k_I / k_p = integral_gain · k_d`` is 1 rad/s for the 50 ms design, the
tilt crossover 12 rad/s), the estimator's prediction of the rotor speeds and
its fusion, and the unmodelled-wrench observer (``reject_unmodelled``,
``unmodelled_torque_fraction``), which is not linear in the loop's states:
the margins here are of the controller without it.  What the observer does to
the delay margin is measured in MuJoCo only (docs/reality.md#delay-margin):
with the arm still the whole controller settles at 64 ms of extra latency and
is lost at 79 ms; with the arm moving it flies 50 ms and is lost at 64 ms
with the observer, and flies 64 ms without it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .margins import Margins, loop_margins

if TYPE_CHECKING:
    from ..model import Model

FloatArray = NDArray[np.float64]

#: Tilt axis → (row of ν1, its position and velocity columns, the attitude
#: row and its angle and rate columns, inertia index, sign of the lateral axis).
TILT = {"roll": (1, 1, 4, 3, 6, 9, 0, 1.0), "pitch": (0, 0, 3, 4, 7, 10, 1, -1.0)}


def tilt_loop(
    pd: tuple[float, float],
    attitude: tuple[float, float],
    gravity: float,
    lever: float,
    authority: float,
    derivative_tau: float,
    accel_tau: float,
    integral: float = 0.0,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(A, B, K)`` of one tilt loop (module docs) for :func:`loop_margins`:
    states ``(y, ẏ, φ, φ̇, v̇ filtered, φ̇_d filtered)`` and, with the tilt
    integral, its ``a_φ`` (rad/s²); input the torque's angular acceleration
    ν (rad/s²), ``u = K ξ``.  ``pd``, ``attitude``: the (k_p, k_d) of K
    (negative, eq30 sign); ``lever`` h (m), ``authority`` b, the time
    constants in s (> 0); ``integral``: the tilt integral's gain relative to
    ``k_a k_da`` (the core's ``tilt_integral_ratio``; 0 = none: the six
    states alone; like the core, no integral without a positive PD pair)."""
    kp, kd = pd
    ka, kda = attitude
    g, h, b, td, ta = gravity, lever, authority, derivative_tau, accel_tau
    k_i = integral * ka * kda if integral > 0.0 and ka < 0.0 and kda < 0.0 else 0.0
    A = np.zeros((6, 6))
    B = np.zeros((6, 1))
    A[0, 1] = 1.0
    A[1, 2] = g
    B[1, 0] = h * b
    A[2, 3] = 1.0
    B[3, 0] = b
    # the estimated acceleration ÿ_O = g φ + h b u through the low-pass
    A[4, 2] = g / ta
    A[4, 4] = -1.0 / ta
    B[4, 0] = h * b / ta
    rate_d = np.array([0.0, kp, 0.0, 0.0, kd, 0.0]) / g  # φ̇_d
    angle_d = np.array([kp, kd, 0.0, 0.0, 0.0, 0.0]) / g  # φ_d
    e = np.eye(6)
    A[5] = rate_d / td
    A[5, 5] -= 1.0 / td
    accel_d = (rate_d - e[5]) / td  # φ̈_d, the filtered difference
    K = ka * (e[2] - angle_d) + kda * (e[3] - rate_d) + accel_d
    if k_i > 0.0:
        # ȧ_φ = −k_I (φ − φ_d), u += a_φ (the core's update_tilt)
        row = -k_i * (e[2] - angle_d)
        A = np.block([[A, np.zeros((6, 1))], [row[None, :], np.zeros((1, 1))]])
        B = np.vstack([B, np.zeros((1, 1))])
        K = np.append(K, 1.0)
    return A, B, K[None, :]


def tilt_parameters(
    model: Model, q: Any = None, whole_inertia: bool = False
) -> dict[str, tuple[float, float]]:
    """``(lever h, authority b)`` of roll and pitch at the arm pose ``q``
    (rad; default 0): h the distance of O above the centre of mass along
    z_b (m), b = I_b / I_C about that axis, or 1 with ``whole_inertia``
    (eq28 with I_C, docs/derivations.md#whole-inertia)."""
    n = model.n_links
    qv = np.zeros(n) if q is None else np.asarray(q, dtype=float)
    ip = model.inertia_params(qv, np.zeros(n))
    r = np.asarray(ip.r_oc, dtype=float)
    i_o = np.asarray(model.uav_inertia, dtype=float) + np.asarray(ip.I_man, dtype=float)
    i_b = np.asarray(model.uav_inertia, dtype=float)
    m = model.mass_total
    out = {}
    for name, (*_, k, _sign) in TILT.items():
        i_c = i_o[k, k] - m * (float(r @ r) - r[k] ** 2)
        out[name] = (float(r[2]), 1.0 if whole_inertia else float(i_b[k, k] / i_c))
    return out


def whole_loop_margins(
    model: Model,
    K: Any,
    derivative_tau: float,
    accel_tau: float,
    tau_rotor: float | None = None,
    dt: float = 1e-3,
    delay_steps: int = 1,
    q: Any = None,
    whole_inertia: bool = False,
    integral: float = 0.0,
) -> Margins:
    """Margins of roll and pitch (module docs) for the gain ``K`` (6×12) on
    ``model`` at arm pose ``q``; ``tau_rotor`` (the actuator lag seen by the
    loop, s) defaults to the model's ``rotors.time_constant``;
    ``whole_inertia``: the authority rule (:func:`tilt_parameters`);
    ``integral``: the tilt integral's relative gain (:func:`tilt_loop`).
    Raises :class:`.margins.MarginsError` if a loop is unstable."""
    if tau_rotor is None:
        tau_rotor = model.rotors.time_constant
    par = tilt_parameters(model, q, whole_inertia)
    return _margins(
        K, par, model.gravity, derivative_tau, accel_tau, tau_rotor, dt, delay_steps, integral
    )


def whole_loop_from(
    K: Any,
    lever: float,
    authority: tuple[float, float],
    derivative_tau: float,
    accel_tau: float,
    tau_rotor: float,
    dt: float = 1e-3,
    delay_steps: int = 1,
    gravity: float = 9.81,
    integral: float = 0.0,
) -> Margins:
    """:func:`whole_loop_margins` from the tilt parameters themselves (lever
    h, m; ratio b of roll and of pitch; gravity m/s²; the tilt integral's
    relative gain): what a gains file stores and :func:`aerman.load_gains`
    checks again."""
    par = {"roll": (lever, authority[0]), "pitch": (lever, authority[1])}
    return _margins(
        K, par, gravity, derivative_tau, accel_tau, tau_rotor, dt, delay_steps, integral
    )


def _margins(
    K: Any,
    par: dict[str, tuple[float, float]],
    gravity: float,
    derivative_tau: float,
    accel_tau: float,
    tau_rotor: float,
    dt: float,
    delay_steps: int,
    integral: float = 0.0,
    lead: tuple[float, float] | None = None,
) -> Margins:
    Kf = np.asarray(K, dtype=float)
    axes = []
    spectral = 0.0
    for name, (r, cp, cv, ra, ca, cav, _k, _sign) in TILT.items():
        h, b = par[name]
        A, B, Kl = tilt_loop(
            (float(Kf[r, cp]), float(Kf[r, cv])),
            (float(Kf[ra, ca]), float(Kf[ra, cav])),
            gravity,
            h,
            b,
            derivative_tau,
            accel_tau,
            integral,
        )
        mg = loop_margins(A, B, Kl, dt, tau_rotor, delay_steps, names=[name], lead=lead)
        axes.append(mg.axes[0])
        spectral = max(spectral, mg.spectral_radius)
    return Margins(
        axes=tuple(axes),
        dt=float(dt),
        tau_rotor=float(tau_rotor),
        delay_steps=delay_steps,
        spectral_radius=spectral,
    )


def controller_tilt(model: Model, K: Any, **options: Any) -> dict[str, Any]:
    """What the whole tilt loop needs of the core controller built on
    ``model`` with ``options`` (every option left out: its defaults for the
    model; one source): ``derivative_tau``, ``accel_tau`` (s),
    ``whole_inertia`` (the authority rule), ``tau_effective`` (s, the
    lag the delivered rotor speeds follow the allocated ones with),
    ``rotor_lead_tau`` (s, 0 = no lead) and ``tilt_integral`` (the tilt
    integral's gain relative to ``k_a k_da``, the core's
    ``tilt_integral_ratio``: 0 when it does not act)."""
    from .. import _core

    opts = _core.Controller(model, np.asarray(K, dtype=float), **options).options
    return {
        "derivative_tau": float(opts["derivative_tau"]),
        "accel_tau": float(opts["accel_tau"]),
        "whole_inertia": bool(opts["whole_inertia"]),
        "tau_effective": float(opts["rotor_time_constant_effective"]),
        "rotor_lead_tau": float(opts["rotor_lead_tau"]),
        "tilt_integral": float(opts["tilt_integral_ratio"]),
    }


def controller_whole_loop(
    model: Model,
    K: Any,
    tau_rotor: float | None = None,
    dt: float = 1e-3,
    delay_steps: int = 1,
    **options: Any,
) -> Margins:
    """:func:`whole_loop_margins` of the core controller as built
    (:func:`controller_tilt`: its filters, its inertia rule, its effective
    rotor lag) for rotors of ``tau_rotor`` (s; default the model's own).  A
    model without a lag keeps its controller (no lead) and the loop sees
    ``tau_rotor``; a lagged model is taken with ``rotors.time_constant =
    tau_rotor`` (the controller built for those rotors: truth = model, so
    its lead is exact)."""
    tau_model = model.rotors.time_constant
    if tau_rotor is not None and tau_rotor != tau_model and tau_model > 0.0:
        data = model.to_dict()
        data["rotors"]["time_constant"] = float(tau_rotor)
        model = type(model)(data)
    c = controller_tilt(model, K, **options)
    if tau_rotor is not None and tau_model == 0.0:
        c["tau_effective"] = float(tau_rotor)
    return whole_loop_margins(
        model,
        K,
        c["derivative_tau"],
        c["accel_tau"],
        c["tau_effective"],
        dt,
        delay_steps,
        whole_inertia=c["whole_inertia"],
        integral=c["tilt_integral"],
    )


def mismatch_whole_loop(
    model: Model,
    K: Any,
    tau_truth: float,
    dt: float = 1e-3,
    delay_steps: int = 1,
    **options: Any,
) -> Margins:
    """The whole tilt loop of the controller built on ``model`` (its filters,
    inertia rule and rotor lead on its own rotor model of
    ``rotors.time_constant``) flying rotors of ``tau_truth`` (s): the lead,
    its internal model and the true lag as separate states
    (:func:`.margins.sampled_loop` ``lead``), so truth ≠ model is evaluated;
    with truth = model it equals :func:`controller_whole_loop` (the lead is
    exact).  ``Margins.tau_rotor`` is the truth's."""
    c = controller_tilt(model, K, **options)
    par = tilt_parameters(model, None, c["whole_inertia"])
    lead = (float(model.rotors.time_constant), c["rotor_lead_tau"])
    return _margins(
        K,
        par,
        model.gravity,
        c["derivative_tau"],
        c["accel_tau"],
        tau_truth,
        dt,
        delay_steps,
        c["tilt_integral"],
        lead,
    )
