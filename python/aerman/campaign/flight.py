"""One run: one sample flown with one controller, and its metrics.

The controller gets the nominal model and the campaign's gains ``K``; the
plant (MuJoCo) gets the sample's perturbed model, payload, sensor noise and
latency. Metric definitions are in ``docs/campaigns.md#metrics``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .. import _core
from .. import trajectories as tr
from ..model import Model
from .sampling import noise_seed, perturbed_model_dict
from .spec import CampaignSpec, ControllerSpec, Scenario

#: Sensor noise at level 1 (standard deviations): motion capture 1 mm and
#: 1 mrad, gyro 5e-3 rad/s, accelerometer 0.05 m/s², encoders 5e-4 rad and
#: 0.01 rad/s (the hover experiment's noise option), velocity 0.01 m/s.
NOISE_LEVEL_1 = {
    "position": 1e-3,
    "attitude": 1e-3,
    "velocity": 0.01,
    "gyro": 5e-3,
    "accelerometer": 0.05,
    "encoder": 5e-4,
    "joint_rate": 0.01,
}

METRICS = (
    "survived",
    "max_e_p",
    "mean_e_x",
    "mean_e_y",
    "mean_e_z",
    "mean_e_yaw",
    "saturation_s",
    "settle_s",
    "flown_s",
)


@dataclass
class Series:
    """Time series of one flight (truth): t, e_p (NED, m), yaw error, saturation."""

    t: np.ndarray
    e_p: np.ndarray
    e_yaw: np.ndarray
    saturated: np.ndarray
    setpoint: np.ndarray


def effective_scenario(spec: CampaignSpec, values: dict[str, float]) -> Scenario:
    """The scenario with the sample's drawn scenario keys put in."""
    s = spec.scenario
    v = {p.name: values[p.name] for p in spec.parameters if p.target == "scenario"}
    step = list(s.step)
    for i, a in enumerate("xyz"):
        step[i] = v.get(f"setpoint.step_{a}", step[i])
    return replace(
        s,
        payload_mass=v.get("payload.mass", s.payload_mass),
        payload_time=v.get("payload.time", s.payload_time),
        noise=v.get("sensors.noise", s.noise),
        latency_steps=int(v.get("sensors.latency_steps", s.latency_steps)),
        sensor_seed=int(v.get("sensors.seed", s.sensor_seed)),
        step_time=v.get("setpoint.step_time", s.step_time),
        step=(step[0], step[1], step[2]),
    )


def arm_trajectory(arm: str, duration: float, n_joints: int) -> Any:
    """The scenario's joint reference (``aerman.trajectories``)."""
    if arm == "period1":
        return tr.hover_period1(duration=duration)
    if arm == "period2":
        return tr.hover_period2(duration=duration)
    if arm == "hover":
        return tr.hover_experiment(period1=duration / 2, period2=duration / 2)
    return tr.JointTrajectory([tr.Constant(0.0) for _ in range(n_joints)], duration, "hold")


def _lump_payload(data: dict[str, Any], mass: float) -> None:
    """A point mass at the origin of the last DH frame, lumped into the last link
    (parallel-axis theorem), in place."""
    lk = data["arm"]["links"][-1]
    m, c, inertia = float(lk["mass"]), np.array(lk["com"], float), np.array(lk["inertia"], float)
    mt = m + mass
    c_new = m * c / mt

    def shift(mm: float, r: np.ndarray) -> np.ndarray:
        return np.asarray(mm * (r @ r * np.eye(3) - np.outer(r, r)))

    lk["inertia"] = (inertia + shift(m, c - c_new) + shift(mass, -c_new)).tolist()
    lk["mass"], lk["com"] = mt, c_new.tolist()


def tip_position(model: Model, q: np.ndarray) -> np.ndarray:
    """Origin of the last DH frame in Σ_B, m (standard DH after ``^B T_0``)."""
    rot = np.array(model.base_rotation, float)
    pos = np.array(model.base_position, float)
    for lk, qj in zip(model.links, q, strict=True):
        th = float(qj) + lk.theta_offset
        ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(lk.alpha), math.sin(lk.alpha)
        pos = pos + rot @ np.array([lk.a * ct, lk.a * st, lk.d])
        rot = rot @ np.array([[ct, -st * ca, st * sa], [st, ct * ca, -ct * sa], [0.0, sa, ca]])
    return pos


def _sensor_noise(level: float) -> Any:
    if level <= 0.0:
        return None
    from ..sim import SensorNoise

    n = {k: v * level for k, v in NOISE_LEVEL_1.items()}
    return SensorNoise(
        position=n["position"],
        attitude=n["attitude"],
        velocity=n["velocity"],
        gyro=n["gyro"],
        accelerometer=n["accelerometer"],
        encoder=n["encoder"],
        joint_rate=n["joint_rate"],
    )


def _estimator_noise(level: float) -> dict[str, Any]:
    if level <= 0.0:
        return {}
    n = {k: v * level for k, v in NOISE_LEVEL_1.items()}
    return {
        "gyro": max(n["gyro"], 1e-4),
        "accel": max(n["accelerometer"], 1e-3),
        "position": max(n["position"], 1e-4),
        "velocity": max(n["velocity"], 1e-3),
        "encoder": max(n["encoder"], 1e-5),
        "joint_rate": max(n["joint_rate"], 1e-4),
    }


class _BaselineAdapter:
    """``aerman.Baseline`` behind the call of ``_core.Controller.step``."""

    def __init__(self, nominal: Model, choice: str, dt: float) -> None:
        from ..baseline import Baseline, published_gains

        self._ctrl = Baseline(nominal, published_gains(nominal, choice), dt=dt)
        self.saturated = False

    def step(
        self,
        position: np.ndarray,
        velocity: np.ndarray,
        euler: np.ndarray,
        body_rate: np.ndarray,
        q: np.ndarray,
        qd: np.ndarray,
        setpoint_position: np.ndarray,
        setpoint_yaw: float,
        **_: Any,
    ) -> np.ndarray:
        w = self._ctrl.step(
            position, velocity, euler, body_rate, setpoint_position, setpoint_yaw, q=q, qd=qd
        )
        last = self._ctrl.last
        sat = last.saturation if last is not None else {}
        self.saturated = bool(int(sat.get("rotors_at_limit", 0)) > 0)
        return np.asarray(w)


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.asarray((a + np.pi) % (2 * np.pi) - np.pi)


def fly(
    spec: CampaignSpec,
    controller: ControllerSpec,
    values: dict[str, float],
    seed: int,
    K: np.ndarray,
    nominal: Model | None = None,
) -> tuple[str, str, Series]:
    """Fly one run; returns ``(status, error text, series)``.

    ``status`` is ``ok`` (flown to the end, airborne throughout) or ``lost``
    (``|e_p|`` reached the loss radius or the state stopped being finite).
    Exceptions (a sampled model the core refuses, ...) propagate.
    """
    from ..sim import Plant

    sc = effective_scenario(spec, values)
    nominal = nominal if nominal is not None else spec.nominal_model()
    data = perturbed_model_dict(spec, values)
    if sc.payload_mass > 0.0 and sc.payload_time <= 0.0:
        _lump_payload(data, sc.payload_mass)
    plant_model = Model(data, source=f"{spec.model_path} (sample)")
    noise = _sensor_noise(sc.noise)
    nseed = sc.sensor_seed if sc.sensor_seed >= 0 else noise_seed(seed)
    dt = spec.dt
    traj = arm_trajectory(sc.arm, spec.duration, nominal.n_links)
    plant = Plant(plant_model, dt=dt, noise=noise, seed=nseed)
    state = plant.reset(reference=traj)
    comp = controller.compensate
    baseline = (
        _BaselineAdapter(nominal, str(controller.options["gains"]), dt)
        if controller.kind == "baseline"
        else None
    )
    ctrl: Any = (
        baseline
        if baseline is not None
        else _core.Controller(
            nominal,
            K,
            dt=dt,
            compensate=comp != "off",
            exact=comp == "exact",
            **controller.options,
            **_estimator_noise(sc.noise),
        )
    )
    n = round(spec.duration / dt)
    sp0 = np.array(sc.setpoint, float)
    sp1 = sp0 + np.array(sc.step, float)
    step_k = round(sc.step_time / dt) if sc.step_time >= 0.0 else n + 1
    pick_k = round(sc.payload_time / dt) if sc.payload_mass > 0.0 and sc.payload_time > 0 else n + 1
    weight = np.array([0.0, 0.0, sc.payload_mass * plant_model.gravity])
    t = np.empty(n)
    e_p = np.empty((n, 3))
    e_yaw = np.empty(n)
    sat = np.zeros(n, bool)
    sps = np.empty((n, 3))
    queue = [state] * sc.latency_steps  # the measurement of step k is the state of k − latency
    status, error = "ok", ""
    radius = spec.metrics.loss_radius
    k_end = n
    for k in range(n):
        queue.append(state)
        s = queue.pop(0)
        sp = sp1 if k >= step_k else sp0
        w = ctrl.step(**s.controller_inputs(), setpoint_position=sp, setpoint_yaw=0.0)
        if baseline is not None:
            ctrl_sat = baseline.saturated
        else:
            last = ctrl.last
            ctrl_sat = bool(last is not None and last.saturated)
        truth = state.truth
        t[k] = state.t
        e_p[k] = truth.position - sp
        e_yaw[k] = truth.euler[2]
        sps[k] = sp
        sat[k] = ctrl_sat or bool(truth.saturated)
        dist = float(np.linalg.norm(e_p[k]))
        if not math.isfinite(dist) or dist >= radius:
            status = "lost"
            error = (
                "non-finite state"
                if not math.isfinite(dist)
                else f"|e_p| = {dist:.3g} m >= {radius:g} m at t = {t[k]:.3f} s"
            )
            if spec.metrics.stop_on_loss or not math.isfinite(dist):
                k_end = k + 1
                break
        if k + 1 >= pick_k:
            r_tip = tip_position(plant_model, truth.q)
            f_b = truth.rotation.T @ weight
            plant.set_external_wrench(force=weight, torque=np.cross(r_tip, f_b))
        state = plant.step(w)
    series = Series(t[:k_end], e_p[:k_end], _wrap(e_yaw[:k_end]), sat[:k_end], sps[:k_end])
    return status, error, series


def metrics(spec: CampaignSpec, sc: Scenario, status: str, series: Series) -> dict[str, float]:
    """The run's metrics (``docs/campaigns.md#metrics``) from its time series."""
    m = spec.metrics
    t, e = series.t, series.e_p
    dist = np.linalg.norm(e, axis=1)
    keep = t >= m.skip - 1e-12
    if not keep.any():
        keep = np.ones_like(t, dtype=bool)
    fin = np.isfinite(dist)
    ae = np.abs(e[keep & fin]) if (keep & fin).any() else np.full((1, 3), np.nan)
    out: dict[str, float] = {
        "survived": float(status == "ok"),
        "max_e_p": float(np.max(np.where(fin, dist, np.inf))),
        "mean_e_x": float(ae[:, 0].mean()),
        "mean_e_y": float(ae[:, 1].mean()),
        "mean_e_z": float(ae[:, 2].mean()),
        "mean_e_yaw": float(np.abs(series.e_yaw[keep & fin]).mean())
        if (keep & fin).any()
        else math.nan,
        "saturation_s": float(series.saturated.sum() * spec.dt),
        "flown_s": float(len(t) * spec.dt),
    }
    t_ref = sc.step_time if sc.step_time >= 0.0 else 0.0
    settle = math.nan
    if status == "ok":
        after = t >= t_ref - 1e-12
        outside = np.nonzero(after & (dist >= m.settle_band))[0]
        if len(outside) == 0:
            settle = 0.0
        elif outside[-1] + 1 < len(t):
            settle = float(t[outside[-1] + 1] - t_ref)
    out["settle_s"] = settle
    return out
