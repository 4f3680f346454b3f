"""The hover experiment on an arm with another joint count: the published
5-joint hextilt arm (example-robot-data) on Borinot's rotor set, joints 3..5
held at 0 rad (``aerman.trajectories.hover_period2(n_joints=5)``)."""

from __future__ import annotations

import importlib.metadata
import re
from pathlib import Path

import aerman
from aerman import trajectories as tr
from aerman.experiments import hover

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = Path(
    str(
        importlib.metadata.distribution("example-robot-data").locate_file(
            "cmeel.prefix/share/example-robot-data/robots"
        )
    )
)
HEXTILT = ROBOTS / "hextilt_description/urdf/hextilt_flying_arm_5.urdf"


def test_a_five_joint_arm_flies_the_hover_experiment(tmp_path: Path) -> None:
    """Period 2 for 3 s with exact compensation: max |e_p| measured 1.95 mm
    (asserted below 4 mm); without compensation the same flight drifts by
    metres (measured 6.7 m), so the arm's motion does reach the vehicle."""
    src = (ROOT / "examples/borinot.toml").read_text()
    src = re.sub(r'file = ".*"', f'file = "{HEXTILT}"', src)
    (tmp_path / "hextilt.toml").write_text(src)
    model = aerman.load_model(tmp_path / "hextilt.toml")
    assert model.n_links == 5
    gains = aerman.synthesize(model)
    traj = tr.hover_period2(duration=3.0, n_joints=5)
    exact = hover.fly(model, gains.K, traj, 2, "exact", True, True, None, progress=False)
    assert exact.stats["max_abs_position"] < 4e-3, exact.stats["max_abs_position"]
    off = hover.fly(model, gains.K, traj, 2, "off", False, False, None, progress=False)
    assert off.stats["max_abs_position"] > 1.0, off.stats["max_abs_position"]
