"""The core's model built from a URDF equals aerman.urdf's forward kinematics.

``read_urdf(...).to_model_dict()`` with a ``[rotors]`` table is a model file
with general joints (``placement = { rotation, translation }``); once the core
reads them, ``aerman.Model`` must reproduce the numpy kinematics of
:class:`aerman.urdf.UrdfPlatform` (itself checked against Pinocchio in
tests/test_urdf_pinocchio.py) to 1e-12 relative: masses, link CoMs, CoM
Jacobians, r_oc and I_man on Borinot, Hextilt and random chains.

Until the core's general joints are merged, the model file is refused with a
ModelError: the test is a strict xfail on exactly that error, so it fails
(XPASS) the day the core accepts the fields — then remove the marker.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import aerman
from aerman import MAX_LINKS
from aerman.urdf import read_urdf
from test_urdf_pinocchio import PUBLISHED, random_urdf, rel, scales

RTOL = 1e-12
ROTORS = {  # any valid table: rotors do not enter the kinematics
    "arm_length": 0.185,
    "thrust_coeff": 1.2e-5,
    "torque_coeff": 2.0e-7,
    "min_speed": 100.0,
    "max_speed": 1000.0,
}
pytestmark = pytest.mark.xfail(
    strict=True,
    raises=aerman.ModelError,
    reason="the core does not read general joints (arm.links[].placement) yet",
)


def check_core(path, seed: int) -> None:
    p = read_urdf(path)
    data = p.to_model_dict() | {"rotors": dict(ROTORS)}
    model = aerman.Model(data, source=str(path))
    reach, inertia = scales(p)
    assert model.mass_arm == pytest.approx(p.mass_arm, rel=RTOL)
    assert model.mass_total == pytest.approx(p.mass_total, rel=RTOL)
    rng = np.random.default_rng(seed)
    for _ in range(3):
        q = rng.uniform(-math.pi, math.pi, p.n)
        ip = model.inertia_params(q, np.zeros(p.n))
        errs = {
            "link CoMs": rel(model.link_coms(q), p.link_coms(q), reach),
            "CoM Jacobians (linear)": rel(
                model.com_jacobians(q)[:, :3], p.com_jacobians(q)[:, :3], reach
            ),
            "CoM Jacobians (angular)": rel(
                model.com_jacobians(q)[:, 3:], p.com_jacobians(q)[:, 3:], 1.0
            ),
            "r_oc": rel(ip.r_oc, p.r_oc(q), reach),
            "I_man": rel(ip.I_man, p.inertia_arm(q), inertia),
        }
        for what, e in errs.items():
            assert e <= RTOL, f"{path}: {what}: relative error {e:.3e}"


@pytest.mark.parametrize("robot", sorted(PUBLISHED))
def test_core_matches_urdf_kinematics_on_published_robots(robot):
    check_core(PUBLISHED[robot], 3)


@pytest.mark.parametrize("seed", range(2 * MAX_LINKS))
def test_core_matches_urdf_kinematics_on_random_chains(seed, tmp_path):
    rng = np.random.default_rng(2000 + seed)
    xml, _, _ = random_urdf(rng, 1 + seed % MAX_LINKS)
    path = tmp_path / "random.urdf"
    path.write_text(xml)
    check_core(path, seed)
