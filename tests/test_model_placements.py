"""Model files with general joints (``placement``) and ``[urdf]`` tables.

- Every DH file equals its conversion to placements (docs/platforms.md#joints:
  ``P_1 = ^B T_0 Rz(θ_1)``, ``P_j = Tz(d_{j−1}) Tx(a_{j−1}) Rx(α_{j−1}) Rz(θ_j)``,
  CoM and inertia moved by ``Tz(d_j) Tx(a_j) Rx(α_j)``): the paper file, the
  paper file with joint offsets, and random DH arms of 1 to MAX_LINKS links,
  written to a TOML file and loaded; compared: masses, link CoMs, CoM
  Jacobians, every inertia parameter, F_dis and τ_dis in both forms, and the
  controller's rotor speeds over a sequence of 300 steps, to 1e-13 relative.
- Bad files refused naming the file and the field: a placement that is not a
  rotation, both dh and placement, a mix of the two forms, base fields with
  placements, a massless link with inertia, ``[urdf]`` with ``[arm]`` or
  ``[uav]``, a missing URDF, a URDF the reader refuses.
"""

from __future__ import annotations

import copy
import math
import re
import tomllib

import numpy as np
import pytest
import tomli_w

import aerman
from conftest import PAPER_MODEL
from test_urdf_pinocchio import PUBLISHED

PAPER = tomllib.loads(PAPER_MODEL.read_text(encoding="utf-8"))
RTOL = 1e-13  # measured worst 2.2e-14 (max-norm relative); required 1e-12: 5x margin


def _rz(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def to_placements(data: dict) -> dict:
    """The model data of a DH arm as general joints with the base at Σ_B."""
    out = copy.deepcopy(data)
    arm = out["arm"]
    prev_r = np.array(arm.pop("base_rotation"), float)
    prev_t = np.array(arm.pop("base_position"), float)
    for lk in arm["links"]:
        dh = lk.pop("dh")
        rx, tx = _rx(dh["alpha"]), np.array([dh["a"], 0.0, dh["d"]])
        lk["placement"] = {
            "rotation": (prev_r @ _rz(dh.get("theta_offset", 0.0))).tolist(),
            "translation": prev_t.tolist(),
        }
        lk["com"] = (rx @ np.array(lk["com"]) + tx).tolist()
        lk["inertia"] = (rx @ np.array(lk["inertia"]) @ rx.T).tolist()
        prev_r, prev_t = rx, tx
    return out


def _random_dh(rng, n: int) -> dict:
    data = copy.deepcopy(PAPER)
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    rot = q @ np.diag(np.sign(np.diag(r)))
    rot = rot if np.linalg.det(rot) > 0 else -rot
    data["arm"]["base_rotation"] = rot.tolist()
    data["arm"]["base_position"] = rng.uniform(-0.1, 0.1, 3).tolist()
    links = []
    for _ in range(n):
        sx, sy, sz = rng.uniform(0.1, 1.0, 3) * 1e-3
        q, r = np.linalg.qr(rng.normal(size=(3, 3)))
        i = q @ np.diag([sy + sz, sx + sz, sx + sy]) @ q.T
        links.append(
            {
                "dh": {
                    "a": rng.uniform(-0.2, 0.2),
                    "alpha": rng.uniform(-math.pi, math.pi),
                    "d": rng.uniform(-0.1, 0.1),
                    "theta_offset": rng.uniform(-math.pi, math.pi),
                },
                "mass": rng.uniform(0.05, 0.5),
                "com": rng.uniform(-0.1, 0.1, 3).tolist(),
                "inertia": ((i + i.T) / 2).tolist(),
            }
        )
    data["arm"]["links"] = links
    return data


def _gains() -> np.ndarray:
    k = np.zeros((6, 12))
    for i in range(3):
        k[i, i], k[i, 3 + i] = -22.6, -6.8
        k[3 + i, 6 + i], k[3 + i, 9 + i] = -560.0, -41.0
    return k


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def _compare(dh: aerman.Model, pl: aerman.Model, rng) -> float:
    n = dh.n_links
    worst = max(_rel(pl.mass_total, dh.mass_total), _rel(pl.mass_arm, dh.mass_arm))
    for _ in range(4):
        q, qd, qdd = (rng.uniform(-s, s, n) for s in (math.pi, 3.0, 10.0))
        worst = max(worst, _rel(pl.link_coms(q), dh.link_coms(q)))
        worst = max(worst, _rel(pl.com_jacobians(q), dh.com_jacobians(q)))
        a, b = dh.inertia_params(q, qd, qdd), pl.inertia_params(q, qd, qdd)
        for f in ("r_oc", "r_oc_dot", "r_oc_ddot", "I_man", "I_man_dot", "L_man", "L_man_dot"):
            worst = max(worst, _rel(getattr(b, f), getattr(a, f)))
        motion = [rng.uniform(-1, 1, 3) for _ in range(4)]
        for exact in (True, False):
            for x, y in zip(
                pl.disturbance(q, qd, qdd, *motion, exact=exact),
                dh.disturbance(q, qd, qdd, *motion, exact=exact),
                strict=True,
            ):
                worst = max(worst, _rel(x, y))
    c_dh, c_pl = (aerman.Controller(m, _gains()) for m in (dh, pl))
    for k in range(300):
        t = 1e-3 * k
        q = 0.4 * np.sin(t * (1.0 + np.arange(n)))
        qd = 0.4 * (1.0 + np.arange(n)) * np.cos(t * (1.0 + np.arange(n)))
        args = ([0.01 * t, 0.0, -0.02], [0.01, 0.0, 0.0], [0.01, -0.02, 0.1], [0.1, 0.0, 0.0])
        w_dh = c_dh.step(*args, q, qd, [0.0, 0.0, 0.0], 0.0)
        w_pl = c_pl.step(*args, q, qd, [0.0, 0.0, 0.0], 0.0)
        worst = max(worst, _rel(w_pl, w_dh))
    return worst


def _load(tmp_path, data: dict, name: str = "model.toml") -> aerman.Model:
    path = tmp_path / name
    path.write_text(tomli_w.dumps(data), encoding="utf-8")
    return aerman.load_model(path)


def _with_offsets() -> dict:
    d = copy.deepcopy(PAPER)
    for lk, th in zip(d["arm"]["links"], (0.3, -1.1), strict=True):
        lk["dh"]["theta_offset"] = th
    return d


@pytest.mark.parametrize("case", ["paper", "paper with offsets", *range(aerman.MAX_LINKS)])
def test_dh_file_equals_its_placement_conversion(tmp_path, case):
    rng = np.random.default_rng(hash(str(case)) % 2**32)
    if case == "paper":
        data = PAPER
    elif case == "paper with offsets":
        data = _with_offsets()
    else:
        data = _random_dh(np.random.default_rng(int(case)), int(case) + 1)
    dh = _load(tmp_path, data, "dh.toml")
    pl = _load(tmp_path, to_placements(data), "placed.toml")
    assert pl.placements and not dh.placements
    np.testing.assert_array_equal(pl.base_position, np.zeros(3))
    assert _compare(dh, pl, rng) <= RTOL
    # arm_table() writes each model's own form back, unchanged.
    q = rng.uniform(-math.pi, math.pi, dh.n_links)
    for m in (dh, pl):
        back = _load(tmp_path, copy.deepcopy(data) | {"arm": m.arm_table()}, "back.toml")
        assert back.placements == m.placements
        np.testing.assert_array_equal(back.link_coms(q), m.link_coms(q))


def test_massless_link_is_allowed(tmp_path):
    data = to_placements(PAPER)
    data["arm"]["links"][1].update(mass=0.0, inertia=[[0.0] * 3] * 3)
    m = _load(tmp_path, data)
    assert m.mass_arm == pytest.approx(0.45, rel=1e-15)


# --- refusals ---------------------------------------------------------------


def _refused(tmp_path, data: dict, field: str, what: str = "") -> str:
    path = tmp_path / "bad.toml"
    path.write_text(tomli_w.dumps(data), encoding="utf-8")
    with pytest.raises(aerman.ModelError) as info:
        aerman.load_model(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: "), msg
    assert re.search(r"(^|[\s:])" + re.escape(field) + r"($|[\s:])", msg), msg
    assert what in msg, msg
    return msg


def _placed(fn):
    d = to_placements(PAPER)
    fn(d)
    return d


BAD = [
    (
        "placement not a rotation",
        _placed(
            lambda d: d["arm"]["links"][1]["placement"].update(
                rotation=np.diag([1.0, 1.0, -1.0]).tolist()
            )
        ),
        "arm.links[1].placement.rotation",
        "proper rotation",
    ),
    (
        "placement translation of length 2",
        _placed(lambda d: d["arm"]["links"][0]["placement"].update(translation=[0.0, 0.0])),
        "arm.links[0].placement.translation",
        "",
    ),
    (
        "both dh and placement",
        _placed(lambda d: d["arm"]["links"][0].update(dh={"a": 0.1, "alpha": 0.0, "d": 0.0})),
        "arm.links[0]",
        "exactly one of dh",
    ),
    (
        "neither dh nor placement",
        _placed(lambda d: d["arm"]["links"][1].pop("placement")),
        "arm.links[1]",
        "exactly one of dh",
    ),
    (
        "a mix of dh and placement",
        _placed(
            lambda d: d["arm"]["links"].__setitem__(1, copy.deepcopy(PAPER["arm"]["links"][1]))
        ),
        "arm.links[1]",
        "not a mix",
    ),
    (
        "base fields with placements",
        _placed(lambda d: d["arm"].update(base_position=[0.0, 0.0, 0.1])),
        "arm.base_position",
        "Σ_B",
    ),
    (
        "dh arm without base",
        (lambda d: (d["arm"].pop("base_rotation"), d)[1])(copy.deepcopy(PAPER)),
        "arm.base_rotation",
        "missing",
    ),
    (
        "massless link with inertia",
        _placed(lambda d: d["arm"]["links"][0].update(mass=0.0)),
        "arm.links[0].mass",
        "zero inertia",
    ),
    (
        "unknown placement key",
        _placed(lambda d: d["arm"]["links"][0]["placement"].update(rpy=[0.0, 0.0, 0.0])),
        "arm.links[0].placement.rpy",
        "unknown key",
    ),
]


@pytest.mark.parametrize("data, field, what", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_placement_files_are_refused(tmp_path, data, field, what):
    _refused(tmp_path, data, field, what)


def test_urdf_table_refusals(tmp_path):
    borinot = PUBLISHED["borinot"].read_text()
    (tmp_path / "robot.urdf").write_text(borinot)
    d = copy.deepcopy(PAPER)
    d["urdf"] = {"file": "robot.urdf"}
    _refused(tmp_path, d, "uav", "not allowed with [urdf]")
    d.pop("uav")
    _refused(tmp_path, d, "arm", "not allowed with [urdf]")
    ok = {k: v for k, v in copy.deepcopy(PAPER).items() if k not in ("uav", "arm")}
    ok["urdf"] = {"file": "robot.urdf"}
    m = _load(tmp_path, ok)
    assert m.n_links == 2 and m.placements
    missing = copy.deepcopy(ok)
    missing["urdf"]["file"] = "nowhere.urdf"
    _refused(tmp_path, missing, "urdf.file", "no such file")
    (tmp_path / "bad.urdf").write_text("<robot name='x'><link name='a'></robot")
    broken = copy.deepcopy(ok)
    broken["urdf"]["file"] = "bad.urdf"
    msg = _refused(tmp_path, broken, "urdf.file")
    assert str(tmp_path / "bad.urdf") in msg
    wrong_base = copy.deepcopy(ok)
    wrong_base["urdf"]["base_link"] = "no_such_link"
    assert "no_such_link" in _refused(tmp_path, wrong_base, "urdf.file")
    extra = copy.deepcopy(ok)
    extra["urdf"]["scale"] = 2.0
    _refused(tmp_path, extra, "urdf.scale", "unknown key")
    no_uav = copy.deepcopy(PAPER)
    no_uav.pop("uav")
    _refused(tmp_path, no_uav, "uav", "missing")


def test_binding_takes_both_placement_arrays_or_neither():
    m = aerman.load_model(PAPER_MODEL)
    args = {
        "gravity": m.gravity,
        "uav_mass": m.mass_uav,
        "uav_inertia": m.uav_inertia,
        **{k: v for k, v in vars(m.rotors).items() if k != "rotor"},
        "base_position": np.zeros(3),
        "base_rotation": np.eye(3),
        "dh": np.zeros((2, 4)),
        "link_mass": [lk.mass for lk in m.links],
        "link_com": [lk.com for lk in m.links],
        "link_inertia": [lk.inertia for lk in m.links],
    }
    with pytest.raises(ValueError, match="both or neither"):
        aerman._core.Model(**args, placement_rotation=np.array([np.eye(3)] * 2))
    with pytest.raises(ValueError, match="placement_translation"):
        aerman._core.Model(
            **args, placement_rotation=np.array([np.eye(3)] * 2), placement_translation=np.zeros(3)
        )
    core = aerman._core.Model(
        **args, placement_rotation=np.array([np.eye(3)] * 2), placement_translation=np.zeros((2, 3))
    )
    assert core.n_links == 2


def test_to_dict_loads_back_to_the_same_model(paper_model):
    """``Model(m.to_dict())`` is the same model: equal inertia parameters and
    disturbance at a state, bit for bit (the dict carries the parsed numbers)."""
    again = aerman.Model(paper_model.to_dict(), source="round trip")
    q, qd, qdd = [0.3, -0.5], [1.0, 0.5], [0.2, 2.0]
    a = paper_model.inertia_params(q, qd, qdd)
    b = again.inertia_params(q, qd, qdd)
    for name in ("r_oc", "r_oc_dot", "r_oc_ddot", "I_man", "I_man_dot"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    args = (q, qd, qdd, [0.1, -0.2, 0.3], [0.2, 0.1, -0.3], [1.0, -2.0, 0.5], [0.3, 0.0, -1.0])
    for fa, fb in zip(paper_model.disturbance(*args), again.disturbance(*args), strict=True):
        np.testing.assert_array_equal(fa, fb)
