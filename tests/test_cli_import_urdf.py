"""``aerman import-urdf FILE.urdf -o MODEL.toml [--rotors ROTORS.toml]``.

The written file is self-contained (placements written out) and reads the
same platform as the URDF; without ``--rotors`` it has no ``[rotors]`` table
and says so; refused inputs write nothing and exit with status 2.
"""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

import aerman
from aerman.cli import main
from aerman.urdf import read_urdf
from test_urdf_pinocchio import PUBLISHED

ROTORS = (
    "[rotors]\narm_length = 0.185\nthrust_coeff = 1.2e-5\ntorque_coeff = 2.0e-7\n"
    "min_speed = 100.0\nmax_speed = 1000.0\n"
)


@pytest.mark.parametrize("robot", sorted(PUBLISHED))
def test_import_with_rotors_reads_the_same_platform(tmp_path, robot, capsys):
    (tmp_path / "rotors.toml").write_text(ROTORS)
    out = tmp_path / "model.toml"
    args = ["import-urdf", str(PUBLISHED[robot]), "-o", str(out)]
    assert main([*args, "--rotors", str(tmp_path / "rotors.toml")]) == 0
    assert str(out) in capsys.readouterr().out
    m = aerman.load_model(out)
    p = read_urdf(PUBLISHED[robot])
    data = p.to_model_dict() | {"rotors": tomllib.loads(ROTORS)["rotors"]}
    ref = aerman.Model(data)
    assert m.placements and m.n_links == p.n
    assert m.rotors == ref.rotors
    q = np.linspace(-1.0, 1.0, p.n)
    # repr() of every float: the file holds the reader's numbers exactly.
    np.testing.assert_array_equal(m.link_coms(q), ref.link_coms(q))
    np.testing.assert_array_equal(m.com_jacobians(q), ref.com_jacobians(q))
    assert m.mass_total == ref.mass_total


def test_import_without_rotors_says_so(tmp_path):
    out = tmp_path / "model.toml"
    assert main(["import-urdf", str(PUBLISHED["borinot"]), "-o", str(out)]) == 0
    text = out.read_text()
    assert "rotors" not in tomllib.loads(text)
    assert "# No [rotors] table" in text
    with pytest.raises(aerman.ModelError, match="rotors"):
        aerman.load_model(out)


def test_refused_inputs_write_nothing(tmp_path, capsys):
    out = tmp_path / "model.toml"
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    assert main(["import-urdf", str(bad), "-o", str(out)]) == 2
    assert str(bad) in capsys.readouterr().err
    (tmp_path / "empty.toml").write_text("name = 'x'\n")
    args = ["import-urdf", str(PUBLISHED["borinot"]), "-o", str(out)]
    assert main([*args, "--rotors", str(tmp_path / "empty.toml")]) == 2
    assert "[rotors]" in capsys.readouterr().err
    (tmp_path / "neg.toml").write_text(ROTORS.replace("max_speed = 1000.0", "max_speed = 50.0"))
    assert main([*args, "--rotors", str(tmp_path / "neg.toml")]) == 2
    assert "rotors.max_speed" in capsys.readouterr().err
    assert not out.exists()
