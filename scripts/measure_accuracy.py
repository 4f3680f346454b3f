"""Largest relative errors of the Rust core vs the numpy reference and vs Pinocchio.

Run from the repository root, in the environment of ``bash scripts/test.sh``
(``.venv`` with the test extras):  python scripts/measure_accuracy.py [N]
(the oracles ``reference``, ``strategies`` and ``test_pinocchio`` are imported
from ``tests/``).
Metric (as asserted in the tests): ||a-b|| / (||b|| + floor), floor = natural magnitude
(strategies.scales); also the plain ||a-b||/||b|| over entries with ||b|| > 1e-6 * floor.
"""

import importlib
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from hypothesis import Phase, given, settings

import aerman

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
_reference: Any = importlib.import_module("reference")
_strategies: Any = importlib.import_module("strategies")
_test_pinocchio: Any = importlib.import_module("test_pinocchio")
RefModel = _reference.RefModel
models_and_states, rel_err, scales = (
    _strategies.models_and_states,
    _strategies.rel_err,
    _strategies.scales,
)
build_pinocchio = _test_pinocchio.build_pinocchio

N = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
worst: defaultdict[tuple[str, str], list[float]] = defaultdict(lambda: [0.0, 0.0])


def rec(group: str, name: str, a: Any, b: Any, floor: float) -> None:
    a, b = np.asarray(a, float), np.asarray(b, float)
    w = worst[(group, name)]
    w[0] = max(w[0], rel_err(a, b, floor))
    nb = np.linalg.norm(b)
    if nb > 1e-6 * floor:
        w[1] = max(w[1], float(np.linalg.norm(a - b) / nb))


@settings(max_examples=N, database=None, phases=[Phase.generate], deadline=None)
@given(models_and_states())
def run(case: Any) -> None:
    data, s = case
    m = aerman.Model(data)
    ref = RefModel.from_dict(data)
    sc = scales(data, s)
    r = ref.state(s.q, s.qd, s.qdd)
    p = m.inertia_params(s.q, s.qd, s.qdd)
    coms, jac = m.link_coms(s.q), m.com_jacobians(s.q)
    rec("ref", "link_coms", coms, r.coms, sc["position"])
    rec("ref", "J_v", jac[:, :3], r.jacobians[:, :3], sc["position"])
    rec("ref", "J_w", jac[:, 3:], r.jacobians[:, 3:], 1.0)
    for name, key in [
        ("r_oc", "position"),
        ("r_oc_dot", "velocity"),
        ("r_oc_ddot", "acceleration"),
        ("I_man", "inertia"),
        ("I_man_dot", "inertia_dot"),
        ("L_man", "momentum"),
        ("L_man_dot", "momentum_dot"),
    ]:
        rec("ref", name, getattr(p, name), getattr(r, name), sc[key])
    q, qd, qdd, euler, w, w_dot, v_dot = s.args()
    for exact in (False, True):
        f, t = m.disturbance(q, qd, qdd, euler, w, w_dot, v_dot, exact=exact)
        fr, tr = ref.disturbance(q, qd, qdd, euler, w, w_dot, v_dot, exact=exact)
        rec("ref", "F_dis", f, fr, sc["force"])
        rec("ref", f"tau_dis_{'exact' if exact else 'eq21'}", t, tr, sc["torque"])
    pm, frames = build_pinocchio(data)
    pd = pm.createData()
    pin.computeJointJacobians(pm, pd, s.q)
    pin.updateFramePlacements(pm, pd)
    for j, fid in enumerate(frames):
        jp = np.asarray(
            pin.getFrameJacobian(pm, pd, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        ).reshape(6, pm.nv)
        rec("pin", "link_coms", coms[j], pd.oMf[fid].translation, sc["position"])
        rec("pin", "J_v", jac[j, :3], jp[:3], sc["position"])
        rec("pin", "J_w", jac[j, 3:], jp[3:], 1.0)
    pin.crba(pm, pd, s.q, pin.Convention.WORLD)
    rec("pin", "I_man", p.I_man, pd.oYcrb[0].matrix()[3:, 3:], sc["inertia"])
    com = pin.centerOfMass(pm, pd, s.q)
    rec("pin", "arm CoM", p.r_oc * m.mass_total / m.mass_arm, com, sc["position"])
    pin.computeCentroidalMomentumTimeVariation(pm, pd, s.q, s.qd, s.qdd)
    c, hg, dhg = pd.com[0].copy(), pd.hg, pd.dhg
    ms = m.mass_total
    rec("pin", "r_oc_dot", p.r_oc_dot * ms, hg.linear, sc["velocity"] * ms)
    assert p.r_oc_ddot is not None  # qdd was given
    rec("pin", "r_oc_ddot", p.r_oc_ddot * ms, dhg.linear, sc["acceleration"] * ms)
    rec("pin", "L_man", p.L_man, hg.angular + np.cross(c, hg.linear), sc["momentum"])
    rec("pin", "L_man_dot", p.L_man_dot, dhg.angular + np.cross(c, dhg.linear), sc["momentum_dot"])


run()
print(f"{N} random arms (1..{aerman.MAX_LINKS} links) and states")
print(f"{'against':8s} {'quantity':16s} {'max rel (floored)':>18s} {'max plain rel':>14s}")
for (g, name), (a, b) in worst.items():
    print(f"{g:8s} {name:16s} {a:18.2e} {b:14.2e}")
for g in ("ref", "pin"):
    print(
        g,
        "overall max floored",
        f"{max(v[0] for k, v in worst.items() if k[0] == g):.2e}",
        "plain",
        f"{max(v[1] for k, v in worst.items() if k[0] == g):.2e}",
    )
