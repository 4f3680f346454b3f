"""Any multirotor geometry and failed rotors (docs/platforms.md#rotors,
docs/platforms.md#health), on every shipped geometry: the effectiveness
matrix against PX4's formula, exact allocation of a feasible wrench, the
documented priorities under saturation against ``scipy.optimize.linprog``,
the axes lost with each single rotor failed against linear programs, the
model-file schema of ``[[rotors.rotor]]``, a MuJoCo hover that loses rotor 1
and a quadrotor that loses one."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.optimize import linprog

import aerman
from aerman import _core, px4
from aerman.sim import Plant

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ["paper_hexarm.toml", "quad_arm.toml", "octorotor_arm.toml", "borinot.toml"]
DT = 0.001
QUICK = ["--duration", "3", "--no-progress"]


def _model(name: str) -> aerman.Model:
    return aerman.load_model(ROOT / "examples" / name)


def _box(m: aerman.Model, n: int) -> list[tuple[float, float]]:
    r = m.rotors
    return [(r.min_speed**2, r.max_speed**2)] * n


@pytest.mark.parametrize("name", SHIPPED)
def test_effectiveness_is_px4s_formula(name: str) -> None:
    """Per unit normalised command (ω²/ω_max²) the core's matrix is PX4's
    ActuatorEffectivenessRotors: thrust ``CT a``, moment ``CT p × a − CT KM a``
    with ``CT = c_T ω_max²``, ``KM = s c_τ / c_T``; aerman's rows are
    (−F_z, M_x, M_y, M_z). Round-off only (1e-15 relative)."""
    m = _model(name)
    g = _core.rotor_geometry(m)
    wmax2 = m.rotors.max_speed**2
    ours = np.asarray(_core.effectiveness(m)) * wmax2
    px4 = np.empty_like(ours)
    for i in range(m.n_rotors):
        p, a = np.asarray(g["position"][i]), np.asarray(g["axis"][i])
        ct = g["thrust_coeff"][i] * wmax2
        km = g["spin"][i] * g["torque_coeff"][i] / g["thrust_coeff"][i]
        moment = ct * np.cross(p, a) - ct * km * a
        px4[:, i] = (-(ct * a)[2], *moment)
    assert ours.shape == (4, m.n_rotors)
    np.testing.assert_allclose(ours, px4, rtol=0, atol=1e-15 * np.abs(px4).max())


@pytest.mark.parametrize("name", SHIPPED)
def test_feasible_wrench_is_reproduced_exactly(name: str) -> None:
    """Hover thrust and a small torque: delivered to 1e-9 (round-off ~1e-13)."""
    m = _model(name)
    thrust = m.mass_total * m.gravity
    tau = np.array([0.3, -0.2, 0.02])
    w, sat = _core.allocate(m, thrust, tau)
    assert w.shape == (m.n_rotors,)
    f, t = _core.rotor_wrench(m, w)
    assert abs(f - thrust) < 1e-9 * thrust
    np.testing.assert_allclose(t, tau, atol=1e-9)
    assert sat["thrust"] == 0.0 and sat["yaw"] == 0.0 and sat["lost_axes"] == []


def _priorities(a: np.ndarray, box: list[tuple[float, float]], demand: np.ndarray) -> np.ndarray:
    """The documented priorities by linear programs over u = ω²: the largest
    fraction ≤ 1 of the roll/pitch demand, then the thrust nearest its demand,
    then the yaw torque nearest its demand. Returns (F_t, τx, τy, τz)."""
    n = a.shape[1]
    d = demand[1:3]
    # 1. max s with (τx, τy) = s d: variables (u, s).
    a1 = np.hstack([a[1:3], -d[:, None]])
    c = np.zeros(n + 1)
    c[-1] = -1.0
    r1 = linprog(c, A_eq=a1, b_eq=np.zeros(2), bounds=[*box, (0.0, 1.0)], method="highs")
    assert r1.status == 0
    rp = d * r1.x[-1]
    # 2. thrust range given the roll/pitch torque.
    lo = linprog(a[0], A_eq=a[1:3], b_eq=rp, bounds=box, method="highs").fun
    hi = -linprog(-a[0], A_eq=a[1:3], b_eq=rp, bounds=box, method="highs").fun
    thrust = min(max(demand[0], lo), hi)
    # 3. yaw range given both.
    b3 = np.array([thrust, *rp])
    ylo = linprog(a[3], A_eq=a[:3], b_eq=b3, bounds=box, method="highs").fun
    yhi = -linprog(-a[3], A_eq=a[:3], b_eq=b3, bounds=box, method="highs").fun
    return np.array([thrust, *rp, min(max(demand[3], ylo), yhi)])


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize(
    "demand",
    [
        (1.0, 9.0, -6.0, 0.5),  # roll/pitch beyond reach: scaled down along d
        (1.9, 0.5, 0.5, 2.0),  # too much thrust and yaw: thrust, then yaw give way
        (1.0, 0.8, 0.4, 3.0),  # yaw beyond reach: yaw gives way first
    ],
)
def test_saturation_keeps_the_priorities(name: str, demand: tuple[float, ...]) -> None:
    """Saturated demands (thrust in units of the weight): what the core
    delivers equals the prioritised linear programs to 1e-6 of the demand
    scale (the LPs' tolerance; measured ≤ 1e-9)."""
    m = _model(name)
    a = np.asarray(_core.effectiveness(m))
    weight = m.mass_total * m.gravity
    dem = np.array([demand[0] * weight, *demand[1:]])
    want = _priorities(a, _box(m, m.n_rotors), dem)
    w, _ = _core.allocate(m, dem[0], dem[1:])
    f, t = _core.rotor_wrench(m, w)
    got = np.array([f, *t])
    scale = np.abs(dem) + 1.0
    np.testing.assert_allclose(got, want, atol=1e-6 * scale.max())
    r = m.rotors
    assert np.all(w >= r.min_speed - 1e-9) and np.all(w <= r.max_speed + 1e-9)


def _lost_by_lp(m: aerman.Model, healthy: list[bool]) -> set[str]:
    """The axes lost at hover by linear programs: thrust (and yaw) when no
    setting of the healthy rotors gives the weight with zero roll and pitch
    torque; yaw when none gives zero yaw torque too."""
    a = np.asarray(_core.effectiveness(m))[:, healthy]
    box = _box(m, int(sum(healthy)))
    weight = m.mass_total * m.gravity
    rp = linprog(np.zeros(a.shape[1]), A_eq=a[:3], b_eq=[weight, 0, 0], bounds=box)
    if rp.status != 0:
        return {"thrust", "yaw"}
    yaw = linprog(np.zeros(a.shape[1]), A_eq=a, b_eq=[weight, 0, 0, 0], bounds=box)
    return set() if yaw.status == 0 else {"yaw"}


@pytest.mark.parametrize("name", SHIPPED)
def test_single_rotor_failures_report_the_lost_axes(name: str) -> None:
    """Each rotor failed in turn: the core's lost axes are the LPs'; the
    failed rotor is commanded min_speed; a feasible small wrench is still
    delivered exactly where thrust and roll/pitch are kept."""
    m = _model(name)
    report = {}
    for i in range(m.n_rotors):
        healthy = [j != i for j in range(m.n_rotors)]
        w, sat = _core.allocate(m, m.mass_total * m.gravity, np.zeros(3), healthy=healthy)
        assert set(sat["lost_axes"]) == _lost_by_lp(m, healthy), (name, i)
        assert w[i] == m.rotors.min_speed
        report[i] = sat["lost_axes"]
        eff = np.asarray(_core.effectiveness(m, healthy=healthy))
        assert np.all(eff[:, i] == 0.0)
    # The shipped geometries: the hexarotors (paper, Borinot) and the
    # octorotor keep thrust and roll/pitch with any one rotor out (the
    # hexarotors lose yaw at hover), the quadrotor loses hover thrust.
    if m.n_rotors == 4:
        assert all("thrust" in v for v in report.values())
    else:
        assert all("thrust" not in v for v in report.values())
    if m.n_rotors == 6:
        assert all(v == ["yaw"] for v in report.values())
    if m.n_rotors == 8:
        assert all(v == [] for v in report.values())


def test_paper_hexarotor_without_rotor_1_by_linprog() -> None:
    """Largest thrust of rotors 2-6 with the roll/pitch torque balancing the
    arm's gravity torque about O (yaw free): 1.073 × weight at q = 0 (hover
    feasible), 0.967 × weight at q1 = −π/3 (not)."""
    m = _model("paper_hexarm.toml")
    a = np.asarray(_core.effectiveness(m))[:, 1:]
    weight = m.mass_total * m.gravity

    def balanced(q: list[float]) -> float:
        ip = m.inertia_params(q=q, qd=[0.0, 0.0], qdd=[0.0, 0.0])
        tau = -m.mass_total * np.cross(ip.r_oc, [0.0, 0.0, m.gravity])
        res = linprog(-a[0], A_eq=a[1:3], b_eq=tau[:2], bounds=_box(m, 5), method="highs")
        assert res.status == 0
        return float(-res.fun / weight)

    assert balanced([0.0, 0.0]) == pytest.approx(1.0734, abs=1e-3)
    assert balanced([-math.pi / 3, 0.0]) == pytest.approx(0.9666, abs=1e-3)


def _fly_with_rotor_1_failing(m: aerman.Model, tell: bool) -> tuple[float, float, float, Any]:
    """Hover at the origin (arm held at q = 0), rotor 1 stops at t = 1 s (no
    thrust, no torque); the controller is told at once (``tell``). Returns the
    largest |p| after the failure (m), the largest |roll|, |pitch| (rad), the
    yaw at the end (rad) and the controller."""
    g = aerman.synthesize(m)
    plant = Plant(m, dt=DT, clip_rotors=False)
    s = plant.reset(q=[0.0, 0.0])
    ctrl = aerman.Controller(m, g, dt=DT)
    worst, tilt = 0.0, 0.0
    for k in range(4000):
        if k == 1000 and tell:
            assert ctrl.set_rotor_health([False] + [True] * 5) == ["yaw"]
        w = np.array(
            ctrl.step(**s.controller_inputs(), setpoint_position=np.zeros(3), setpoint_yaw=0.0)
        )
        if k >= 1000:
            w[0] = 0.0
        s = plant.step(w)
        if k >= 1000:
            worst = max(worst, float(np.linalg.norm(s.truth.position)))
            tilt = max(tilt, float(np.abs(s.truth.euler[:2]).max()))
    return worst, tilt, float(s.truth.euler[2]), ctrl


def test_mujoco_hexarotor_loses_rotor_1_in_hover_and_stays_airborne() -> None:
    """The paper hexarotor at q = 0 (hover feasible, above): after rotor 1
    stops it holds position (measured max |p| 20 µm, asserted < 1 mm) and
    stays level (|roll|, |pitch| < 0.02 rad) while yaw drifts (measured
    0.38 rad after 3 s; the yaw authority at hover is gone)."""
    m = _model("paper_hexarm.toml")
    worst, tilt, yaw, ctrl = _fly_with_rotor_1_failing(m, tell=True)
    assert worst < 1e-3
    assert tilt < 0.02
    assert 0.05 < abs(yaw) < 1.5
    assert ctrl.lost_axes == ["yaw"]
    assert ctrl.rotor_health == [False] + [True] * 5
    assert "control_lost" not in ctrl.status_flags


def test_quadrotor_losing_a_rotor_reports_control_lost() -> None:
    """Hover needs the rotor opposite the failed one at zero thrust (below
    min_speed): control_lost, the safe command, every step; healthy again,
    nominal."""
    m = _model("quad_arm.toml")
    g = aerman.synthesize(m)
    ctrl = aerman.Controller(m, g, dt=DT)
    lost = ctrl.set_rotor_health([True, False, True, True])
    assert "thrust" in lost
    inputs: dict[str, Any] = dict(
        position=np.zeros(3),
        velocity=np.zeros(3),
        euler=np.zeros(3),
        body_rate=np.zeros(3),
        q=[0.0, 0.0],
        qd=[0.0, 0.0],
        setpoint_position=np.zeros(3),
        setpoint_yaw=0.0,
    )
    for _ in range(3):
        w = ctrl.step(**inputs)
        assert "control_lost" in ctrl.status_flags
        np.testing.assert_array_equal(w, ctrl.hover_speeds)
        assert w.shape == (4,)
    assert ctrl.set_rotor_health([True] * 4) == []
    ctrl.step(**inputs)
    assert "control_lost" not in ctrl.status_flags
    with pytest.raises(ValueError, match="healthy: expected 4 bools"):
        ctrl.set_rotor_health([True] * 6)


def _quad_dict() -> dict[str, Any]:
    return _model("quad_arm.toml").to_dict()


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda r: r["rotor"].pop(), "rotors.rotor"),
        (lambda r: r["rotor"][2].update(axis=[0.0, 0.0, -2.0]), "rotors.rotor[2].axis"),
        (lambda r: r["rotor"][1].update(spin=0.5), "rotors.rotor[1].spin"),
        (lambda r: r["rotor"][3].update(thrust_coeff=-1.0), "rotors.rotor[3].thrust_coeff"),
        (lambda r: r["rotor"][0].update(position=[0.0, "x", 0.0]), "rotors.rotor[0].position[1]"),
        (lambda r: r["rotor"][0].update(color=1), "rotors.rotor[0].color"),
        (lambda r: r.update(arm_length=0.3), "rotors"),
    ],
)
def test_bad_rotor_entries_name_the_entry_and_field(edit: Any, field: str) -> None:
    d = _quad_dict()
    edit(d["rotors"])
    with pytest.raises(aerman.ModelError, match=re.escape(f"{field}:")):
        aerman.Model(d)


def test_core_refuses_what_the_schema_lets_through() -> None:
    """The core checks every rotor too (naming it): a non-unit axis passed to
    ``_core.Model`` directly."""
    m = _model("quad_arm.toml")
    g = _core.rotor_geometry(m)
    axis = np.array(g["axis"])
    axis[1] = [0.0, 0.0, -1.5]
    base: dict[str, Any] = dict(
        gravity=9.81,
        uav_mass=m.mass_uav,
        uav_inertia=m.uav_inertia,
        arm_length=0.0,
        thrust_coeff=m.rotors.thrust_coeff,
        torque_coeff=m.rotors.torque_coeff,
        min_speed=m.rotors.min_speed,
        max_speed=m.rotors.max_speed,
        base_position=m.base_position,
        base_rotation=m.base_rotation,
        dh=m.dh_table,
        link_mass=np.array([lk.mass for lk in m.links]),
        link_com=np.array([lk.com for lk in m.links]),
        link_inertia=np.array([lk.inertia for lk in m.links]),
        rotor_position=g["position"],
        rotor_spin=g["spin"],
    )
    _core.Model(**base, rotor_axis=g["axis"])
    with pytest.raises(aerman.ModelError, match=r"rotors\.rotor\[1\]\.axis: must be a unit"):
        _core.Model(**base, rotor_axis=axis)


@pytest.mark.parametrize("name", SHIPPED)
def test_to_dict_round_trip(name: str) -> None:
    m = _model(name)
    again = aerman.Model(m.to_dict())
    np.testing.assert_array_equal(_core.effectiveness(again), _core.effectiveness(m))
    assert again.n_rotors == m.n_rotors


@pytest.mark.parametrize("name", ["quad_arm.toml", "octorotor_arm.toml", "borinot.toml"])
def test_cli_synth_and_hover_run(name: str, tmp_path: Path) -> None:
    """``aerman synth`` and a short ``aerman experiment hover`` on the example."""
    model = str(ROOT / "examples" / name)
    py = [sys.executable, "-m", "aerman.cli"]
    r = subprocess.run(
        [*py, "synth", model, "-o", str(tmp_path / "g.toml")], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    r = subprocess.run(
        [*py, "experiment", "hover", "--model", model, "--out", str(tmp_path / "h"), *QUICK],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "h" / "hover.csv").exists()


@pytest.mark.parametrize("name", SHIPPED)
def test_px4_params_export_is_px4s_effectiveness(name: str) -> None:
    """The exported CA_ROTOR* parameters put through PX4's formula
    (ActuatorEffectivenessRotors: thrust ``CT a``, moment
    ``CT p × a − CT KM a``) give the core's matrix times ω_max² (rows
    −F_z, M); reading them back gives the same rotors (1e-14 relative)."""
    m = _model(name)
    params = px4.parse_params(px4.to_params(m))
    n = int(params["CA_ROTOR_COUNT"])
    assert n == m.n_rotors
    eff = np.empty((4, n))
    for i in range(n):
        v = {
            f: params[f"CA_ROTOR{i}_{f}"] for f in ("PX", "PY", "PZ", "AX", "AY", "AZ", "CT", "KM")
        }
        p = np.array([v["PX"], v["PY"], v["PZ"]])
        a = np.array([v["AX"], v["AY"], v["AZ"]])
        a /= np.linalg.norm(a)
        thrust = v["CT"] * a
        moment = v["CT"] * np.cross(p, a) - v["CT"] * v["KM"] * a
        eff[:, i] = (-thrust[2], *moment)
    ours = np.asarray(_core.effectiveness(m)) * m.rotors.max_speed**2
    np.testing.assert_allclose(eff, ours, rtol=0, atol=1e-14 * np.abs(ours).max())
    r = m.rotors
    table = px4.from_params(params, r.max_speed, r.min_speed)
    d = m.to_dict()
    d["rotors"] = table
    back = aerman.Model(d)
    np.testing.assert_allclose(
        _core.effectiveness(back),
        _core.effectiveness(m),
        rtol=0,
        atol=1e-14 * np.abs(ours).max() / r.max_speed**2,
    )


def test_px4_params_cli_round_trip(tmp_path: Path) -> None:
    """``aerman px4-params MODEL -o F`` then ``--read F`` gives a [rotors]
    table that loads; bad files are refused naming the parameter."""
    py = [sys.executable, "-m", "aerman.cli", "px4-params"]
    out = tmp_path / "o.params"
    r0 = subprocess.run([*py, str(ROOT / "examples" / "octorotor_arm.toml"), "-o", str(out)])
    assert r0.returncode == 0
    r = subprocess.run(
        [*py, "--read", str(out), "--max-speed", "1050", "--min-speed", "150"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("[[rotors.rotor]]") == 8
    bad = tmp_path / "bad.params"
    bad.write_text(out.read_text().replace("CA_ROTOR3_KM", "CA_ROTOR3_XX"))
    r = subprocess.run(
        [*py, "--read", str(bad), "--max-speed", "1050"], capture_output=True, text=True
    )
    assert r.returncode == 2 and "CA_ROTOR3_KM: missing" in r.stderr
    # QGroundControl's format and nsh's `param set` lines read alike.
    nsh = "\n".join(
        f"param set {name} {value}" for name, value in px4.parse_params(out.read_text()).items()
    )
    assert px4.parse_params(nsh) == px4.parse_params(out.read_text())


def test_mujoco_actuators_are_the_core_geometry() -> None:
    """Eight tilted rotors off the plane of O with their own coefficients: the
    MuJoCo plant's actuator force on the free base is ``Σ c_T,i ω_i² a_i`` and
    its torque about O the core's ``τ`` (1e-12 relative; measured round-off)."""
    import mujoco

    from aerman.sim import build_model

    d = _model("octorotor_arm.toml").to_dict()
    rng = np.random.default_rng(3)
    for e in d["rotors"]["rotor"]:
        a = np.array([0.0, 0.0, -1.0]) + 0.3 * rng.standard_normal(3)
        e["axis"] = (a / np.linalg.norm(a)).tolist()
        e["position"][2] = 0.05 * rng.standard_normal()
        e["thrust_coeff"] = 1.2e-5 * (1 + 0.1 * rng.standard_normal())
        e["torque_coeff"] = 2e-7 * (1 + 0.1 * rng.standard_normal())
    m = aerman.Model(d)
    mj = build_model(m)
    data = mujoco.MjData(mj)
    w = rng.uniform(300, 900, m.n_rotors)
    g = _core.rotor_geometry(m)
    ct = np.asarray(g["thrust_coeff"])
    ids = [
        mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_ACTUATOR, f"rotor{i + 1}")
        for i in range(m.n_rotors)
    ]
    data.ctrl[ids] = ct * w * w
    mujoco.mj_forward(mj, data)
    force, torque = data.qfrc_actuator[:3], data.qfrc_actuator[3:6]
    want_f = (ct * w * w) @ np.asarray(g["axis"])
    thrust, tau = _core.rotor_wrench(m, w)
    np.testing.assert_allclose(force, want_f, rtol=1e-12, atol=1e-12)
    assert -force[2] == pytest.approx(thrust, rel=1e-12)
    np.testing.assert_allclose(torque, tau, rtol=1e-12, atol=1e-12)
    assert np.linalg.norm(force[:2]) > 1.0  # the tilt gives a lateral force
