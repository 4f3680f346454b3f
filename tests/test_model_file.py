"""Model files: every bad file is refused naming the file and the field.
Over 400 lines: one short case per field rule of the schema.

Each case writes a temporary TOML file derived from examples/paper_hexarm.toml
(by editing its data with tomli_w, or its text where the fault is in the TOML
syntax), loads it with ``aerman.load_model`` and asserts that an
``aerman.ModelError`` names the file and the field path. Also: the optional
fields' defaults, the shipped paper file, and the argument checks of the
Model methods (wrong shapes and NaN raise ValueError naming the argument).
"""

from __future__ import annotations

import copy
import re
import tomllib

import numpy as np
import pytest
import tomli_w

import aerman
from conftest import PAPER_MODEL

PAPER_TEXT = PAPER_MODEL.read_text(encoding="utf-8")
PAPER = tomllib.loads(PAPER_TEXT)


def _load_text(tmp_path, text: str | bytes):
    path = tmp_path / "model.toml"
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path, lambda: aerman.load_model(path)


def _refused(tmp_path, content, field: str) -> str:
    """Load ``content`` and assert a ModelError naming the file and ``field``."""
    path, load = _load_text(tmp_path, content)
    with pytest.raises(aerman.ModelError) as info:
        load()
    msg = str(info.value)
    assert str(path) in msg, f"file not named: {msg}"
    assert re.search(r"(^|[\s:'\"`])" + re.escape(field) + r"($|[\s:'\"`,])", msg), (
        f"field {field!r} not named: {msg}"
    )
    return msg


def _edit(fn):
    data = copy.deepcopy(PAPER)
    fn(data)
    return tomli_w.dumps(data)


def _sub(old: str, new: str) -> str:
    assert PAPER_TEXT.count(old) == 1, f"{old!r} is not unique in the paper file"
    return PAPER_TEXT.replace(old, new)


def _link(j):
    return lambda d: d["arm"]["links"][j]


BAD_DATA = [
    # missing fields
    ("missing top-level table", lambda d: d.pop("arm"), "arm"),
    ("missing uav.mass", lambda d: d["uav"].pop("mass"), "uav.mass"),
    ("missing rotors.max_speed", lambda d: d["rotors"].pop("max_speed"), "rotors.max_speed"),
    ("missing link com", lambda d: _link(1)(d).pop("com"), "arm.links[1].com"),
    ("missing link inertia", lambda d: _link(0)(d).pop("inertia"), "arm.links[0].inertia"),
    ("missing dh.a", lambda d: _link(0)(d)["dh"].pop("a"), "arm.links[0].dh.a"),
    ("missing arm.links", lambda d: d["arm"].pop("links"), "arm.links"),
    # wrong shapes
    ("com of length 2", lambda d: _link(1)(d).update(com=[0.0, 0.0]), "arm.links[1].com"),
    (
        "uav inertia 2 rows",
        lambda d: d["uav"].update(inertia=d["uav"]["inertia"][:2]),
        "uav.inertia",
    ),
    (
        "inertia row of length 2",
        lambda d: _link(0)(d)["inertia"].__setitem__(1, [0.0, 1.1e-3]),
        "arm.links[0].inertia[1]",
    ),
    (
        "base_position of length 4",
        lambda d: d["arm"].update(base_position=[0.0, 0.0, 0.1, 0.0]),
        "arm.base_position",
    ),
    ("empty links", lambda d: d["arm"].update(links=[]), "arm.links"),
    # wrong types
    ("mass as string", lambda d: _link(1)(d).update(mass="0.35"), "arm.links[1].mass"),
    ("mass as bool", lambda d: _link(1)(d).update(mass=True), "arm.links[1].mass"),
    ("com as string", lambda d: _link(0)(d).update(com="origin"), "arm.links[0].com"),
    (
        "com element as string",
        lambda d: _link(0)(d)["com"].__setitem__(2, "0"),
        "arm.links[0].com[2]",
    ),
    ("dh as number", lambda d: _link(0)(d).update(dh=3.0), "arm.links[0].dh"),
    ("links as table", lambda d: d["arm"].update(links={"a": 1}), "arm.links"),
    ("uav as number", lambda d: d.update(uav=4.2), "uav"),
    ("name as number", lambda d: d.update(name=5), "name"),
    ("gravity as string", lambda d: d.update(gravity="9.81"), "gravity"),
    # non-positive masses and parameters
    ("zero link mass", lambda d: _link(1)(d).update(mass=0.0), "arm.links[1].mass"),
    ("negative link mass", lambda d: _link(0)(d).update(mass=-0.45), "arm.links[0].mass"),
    ("zero uav mass", lambda d: d["uav"].update(mass=0.0), "uav.mass"),
    ("negative gravity", lambda d: d.update(gravity=-9.81), "gravity"),
    (
        "zero thrust coefficient",
        lambda d: d["rotors"].update(thrust_coeff=0.0),
        "rotors.thrust_coeff",
    ),
    (
        "max_speed below min_speed",
        lambda d: d["rotors"].update(max_speed=100.0),
        "rotors.max_speed",
    ),
    # inertia tensors
    (
        "non-symmetric inertia",
        lambda d: _link(0)(d).update(
            inertia=[[2e-4, 1e-5, 0.0], [0.0, 1.1e-3, 0.0], [0.0, 0.0, 1.1e-3]]
        ),
        "arm.links[0].inertia",
    ),
    (
        "indefinite inertia",
        lambda d: _link(1)(d).update(
            inertia=[[-1.5e-4, 0.0, 0.0], [0.0, 2.2e-3, 0.0], [0.0, 0.0, 2.2e-3]]
        ),
        "arm.links[1].inertia",
    ),
    (
        "singular inertia",
        lambda d: _link(1)(d).update(
            inertia=[[0.0, 0.0, 0.0], [0.0, 2.2e-3, 0.0], [0.0, 0.0, 2.2e-3]]
        ),
        "arm.links[1].inertia",
    ),
    (
        "non-PD symmetric off-diagonal inertia",
        lambda d: d["uav"].update(inertia=[[0.09, 0.2, 0.0], [0.2, 0.09, 0.0], [0.0, 0.0, 0.16]]),
        "uav.inertia",
    ),
    (
        "triangle inequality violated",
        lambda d: _link(0)(d).update(
            inertia=[[1e-4, 0.0, 0.0], [0.0, 1e-4, 0.0], [0.0, 0.0, 3e-4]]
        ),
        "arm.links[0].inertia",
    ),
    (
        "uav inertia triangle inequality violated",
        lambda d: d["uav"].update(inertia=[[0.09, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, 0.16]]),
        "uav.inertia",
    ),
    # base rotation
    (
        "improper base rotation",
        lambda d: d["arm"].update(
            base_rotation=[[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]
        ),
        "arm.base_rotation",
    ),
    (
        "non-orthonormal base rotation",
        lambda d: d["arm"].update(
            base_rotation=[[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        ),
        "arm.base_rotation",
    ),
    # too many links
    (
        "too many links",
        lambda d: d["arm"].update(
            links=[copy.deepcopy(d["arm"]["links"][1]) for _ in range(aerman.MAX_LINKS + 1)]
        ),
        "arm.links",
    ),
    # unknown keys
    ("unknown top-level key", lambda d: d.update(colour="red"), "colour"),
    ("unknown key in uav", lambda d: d["uav"].update(volume=1.0), "uav.volume"),
    ("unknown key in a link", lambda d: _link(1)(d).update(colour="red"), "arm.links[1].colour"),
    ("unknown key in dh", lambda d: _link(0)(d)["dh"].update(beta=0.1), "arm.links[0].dh.beta"),
]


@pytest.mark.parametrize(
    "mutate, field", [(m, f) for _, m, f in BAD_DATA], ids=[i for i, _, _ in BAD_DATA]
)
def test_bad_model_data_is_refused(tmp_path, mutate, field):
    """A structurally or physically bad file raises ModelError naming file and field."""
    _refused(tmp_path, _edit(mutate), field)


BAD_TEXT = [
    ("nan mass", _sub("mass = 0.35", "mass = nan"), "arm.links[1].mass"),
    ("inf mass", _sub("mass = 0.45 ", "mass = inf "), "arm.links[0].mass"),
    ("-inf gravity", _sub("gravity = 9.81", "gravity = -inf"), "gravity"),
    (
        "nan in com",
        _sub("com = [-0.10, 0.0, 0.0]", "com = [-0.10, nan, 0.0]"),
        "arm.links[1].com[1]",
    ),
    ("inf in inertia", _sub("[0.0, 0.0, 0.160]", "[0.0, 0.0, inf]"), "uav.inertia[2][2]"),
    ("duplicate key", _sub("mass = 4.2 ", "mass = 4.2\nmass = 4.3 "), "uav.mass"),
    ("truncated inside a value", PAPER_TEXT[: PAPER_TEXT.rindex("2.2e-3")], "arm.links[1].inertia"),
    (
        "truncated before a field",
        PAPER_TEXT[: PAPER_TEXT.rindex("inertia = ")],
        "arm.links[1].inertia",
    ),
]


@pytest.mark.parametrize(
    "text, field", [(t, f) for _, t, f in BAD_TEXT], ids=[i for i, _, _ in BAD_TEXT]
)
def test_bad_model_text_is_refused(tmp_path, text, field):
    """Non-finite numbers, duplicate keys and truncated files: ModelError naming
    the file and the field."""
    _refused(tmp_path, text, field)


PHYSICAL = [
    ("zero link mass", lambda d: _link(1)(d).update(mass=0.0)),
    ("negative gravity", lambda d: d.update(gravity=-9.81)),
    ("max_speed below min_speed", lambda d: d["rotors"].update(max_speed=100.0)),
    (
        "indefinite inertia",
        lambda d: _link(1)(d).update(
            inertia=[[-1.5e-4, 0.0, 0.0], [0.0, 2.2e-3, 0.0], [0.0, 0.0, 2.2e-3]]
        ),
    ),
    (
        "improper base rotation",
        lambda d: d["arm"].update(
            base_rotation=[[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]
        ),
    ),
]


@pytest.mark.parametrize("mutate", [m for _, m in PHYSICAL], ids=[i for i, _ in PHYSICAL])
def test_physical_checks_are_the_cores(tmp_path, mutate):
    """The physical checks are made once, by the core: the file's message is
    the file name followed by the message of aerman._core.Model built directly
    from the same values."""
    data = copy.deepcopy(PAPER)
    mutate(data)
    path, load = _load_text(tmp_path, tomli_w.dumps(data))
    with pytest.raises(aerman.ModelError) as from_file:
        load()
    links = data["arm"]["links"]
    with pytest.raises(aerman.ModelError) as core:
        aerman._core.Model(
            gravity=data["gravity"],
            uav_mass=data["uav"]["mass"],
            uav_inertia=data["uav"]["inertia"],
            **data["rotors"],
            base_position=data["arm"]["base_position"],
            base_rotation=data["arm"]["base_rotation"],
            dh=[
                [lk["dh"]["a"], lk["dh"]["alpha"], lk["dh"]["d"], lk["dh"]["theta_offset"]]
                for lk in links
            ],
            link_mass=[lk["mass"] for lk in links],
            link_com=[lk["com"] for lk in links],
            link_inertia=[lk["inertia"] for lk in links],
        )
    assert str(from_file.value) == f"{path}: {core.value}"


def test_not_utf8_is_refused(tmp_path):
    """A file that is not UTF-8 is refused naming the file and where the bad byte is."""
    raw = PAPER_TEXT.encode("utf-8").replace(b'"paper-hexarm"', b'"paper-\xe9xarm"')
    offset = raw.index(b"\xe9")
    path, load = _load_text(tmp_path, raw)
    with pytest.raises(aerman.ModelError) as info:
        load()
    msg = str(info.value)
    assert str(path) in msg and "UTF-8" in msg and str(offset) in msg, msg


def test_missing_file_is_refused(tmp_path):
    """A missing file raises ModelError naming it."""
    path = tmp_path / "does-not-exist.toml"
    with pytest.raises(aerman.ModelError, match=re.escape(str(path))):
        aerman.load_model(path)


def test_dict_with_bad_field_is_refused():
    """Model(dict) validates the same way and names the source and the field."""
    data = copy.deepcopy(PAPER)
    data["arm"]["links"][1]["mass"] = -1.0
    with pytest.raises(aerman.ModelError, match=r"<my dict>.*arm\.links\[1\]\.mass"):
        aerman.Model(data, source="<my dict>")


# ---------------------------------------------------------------------------
# good files
# ---------------------------------------------------------------------------
def test_paper_file_loads():
    """examples/paper_hexarm.toml: m_b 4.2, links 0.45 + 0.35 kg, m_s = 5.0."""
    m = aerman.load_model(PAPER_MODEL)
    assert m.name == "paper-hexarm"
    assert m.n_links == 2
    assert m.mass_uav == 4.2
    assert m.mass_arm == pytest.approx(0.8, rel=1e-15)
    assert m.mass_total == pytest.approx(5.0, rel=1e-15)
    assert m.gravity == 9.81
    assert m.source == str(PAPER_MODEL)
    import hashlib

    assert m.sha256 == hashlib.sha256(PAPER_MODEL.read_bytes()).hexdigest()
    np.testing.assert_array_equal(m.base_position, [0.0, 0.0, 0.10])
    np.testing.assert_array_equal(m.dh_table[:, 0], [0.15, 0.25])
    assert m.rotors.arm_length == 0.45


def test_defaults_apply(tmp_path):
    """name (file stem), gravity (9.81) and theta_offset (0) may be left out."""
    data = copy.deepcopy(PAPER)
    data.pop("name")
    data.pop("gravity")
    for lk in data["arm"]["links"]:
        lk["dh"].pop("theta_offset")
    path = tmp_path / "my-platform.toml"
    path.write_text(tomli_w.dumps(data), encoding="utf-8")
    m = aerman.load_model(path)
    ref = aerman.load_model(PAPER_MODEL)
    assert m.name == "my-platform"
    assert m.gravity == 9.81 and m.core.gravity == 9.81
    assert [lk.theta_offset for lk in m.links] == [0.0, 0.0]
    q = [0.3, -0.8]
    np.testing.assert_array_equal(m.link_coms(q), ref.link_coms(q))
    args = (
        q,
        [0.4, 0.2],
        [1.0, -1.0],
        [0.1, 0.2, 0.3],
        [0.1, 0.0, -0.2],
        [0.0, 1.0, 0.0],
        [0.5, 0.0, -0.3],
    )
    for a, b in zip(m.disturbance(*args), ref.disturbance(*args), strict=True):
        np.testing.assert_array_equal(a, b)


def test_theta_offset_shifts_the_joint():
    """A theta_offset acts as q + offset (standard DH)."""
    data = copy.deepcopy(PAPER)
    data["arm"]["links"][1]["dh"]["theta_offset"] = 0.3
    m = aerman.Model(data)
    ref = aerman.load_model(PAPER_MODEL)
    np.testing.assert_allclose(
        m.link_coms([0.2, 0.1]), ref.link_coms([0.2, 0.4]), rtol=1e-14, atol=1e-16
    )


# ---------------------------------------------------------------------------
# arguments of the Model methods
# ---------------------------------------------------------------------------
GOOD = {
    "q": [0.1, 0.2],
    "qd": [0.3, -0.1],
    "qdd": [1.0, 0.5],
    "euler": [0.1, 0.2, 0.3],
    "body_rate": [0.1, 0.0, -0.1],
    "body_rate_dot": [0.0, 0.5, 0.0],
    "v_dot": [0.2, 0.0, -0.4],
}


def _bad_values(name):
    k = len(GOOD[name])
    return {
        "too long": [0.0] * (k + 1),
        "too short": [0.0] * (k - 1),
        "2-d": [[0.0] * k],
        "scalar": 0.0,
    }


SHAPE_CASES = [(name, kind, bad) for name in GOOD for kind, bad in _bad_values(name).items()]


def _assert_names(excinfo, name):
    msg = str(excinfo.value)
    assert msg.startswith(f"{name}:") or re.search(rf"\b{name}\b", msg), msg


@pytest.mark.parametrize(
    "name, bad", [(n, b) for n, _, b in SHAPE_CASES], ids=[f"{n}-{k}" for n, k, _ in SHAPE_CASES]
)
def test_disturbance_shape_errors_name_the_argument(paper_model, name, bad):
    """disturbance(...) with a wrongly shaped argument raises ValueError naming it."""
    with pytest.raises(ValueError) as e:
        paper_model.disturbance(**{**GOOD, name: bad})
    _assert_names(e, name)


@pytest.mark.parametrize("name", list(GOOD))
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_disturbance_non_finite_inputs_raise(paper_model, name, value):
    """A NaN or infinite entry in any disturbance argument raises ValueError naming it."""
    bad = list(GOOD[name])
    bad[-1] = value
    with pytest.raises(ValueError) as e:
        paper_model.disturbance(**{**GOOD, name: bad})
    _assert_names(e, name)


@pytest.mark.parametrize("name", ["q", "qd", "qdd"])
def test_inertia_params_argument_errors(paper_model, name):
    """inertia_params: wrong length or NaN in q, qd or qdd raises ValueError naming it."""
    args = {k: GOOD[k] for k in ("q", "qd", "qdd")}
    for bad in ([0.0], [0.0, 0.0, 0.0], [0.0, np.nan]):
        with pytest.raises(ValueError) as e:
            paper_model.inertia_params(**{**args, name: bad})
        _assert_names(e, name)


@pytest.mark.parametrize("method", ["link_coms", "com_jacobians"])
def test_kinematics_argument_errors(paper_model, method):
    """link_coms / com_jacobians: wrong length or NaN in q raises ValueError naming q."""
    f = getattr(paper_model, method)
    for bad in ([0.1], [0.1, 0.2, 0.3], [[0.1, 0.2]], [0.1, np.nan]):
        with pytest.raises(ValueError) as e:
            f(bad)
        _assert_names(e, "q")


def test_optional_rotor_dynamics_fields(tmp_path):
    """rotors.time_constant (s, default 0 = ideal rotors) and rotors.slew_rate
    (rad/s², default None = unlimited) are read; the paper file has neither.
    A non-number is refused naming the field (the physical ranges are the
    core's)."""
    ref = aerman.load_model(PAPER_MODEL)
    assert ref.rotors.time_constant == 0.0 and ref.rotors.slew_rate is None
    data = copy.deepcopy(PAPER)
    data["rotors"].update(time_constant=0.05, slew_rate=2.0e4)
    path = tmp_path / "slow.toml"
    path.write_text(tomli_w.dumps(data), encoding="utf-8")
    m = aerman.load_model(path)
    assert m.rotors.time_constant == 0.05 and m.rotors.slew_rate == 2.0e4
    assert m.sha256 != ref.sha256
    for key in ("time_constant", "slew_rate"):
        bad = copy.deepcopy(PAPER)
        bad["rotors"][key] = "fast"
        _refused(tmp_path, tomli_w.dumps(bad), f"rotors.{key}")
