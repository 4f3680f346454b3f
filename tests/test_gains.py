"""The gains file and the firmware exports (aerman.gains): an exact round
trip, every refused file naming the file and the field, the certificate run
again on load, and C / Rust exports that hold K exactly and name nothing
outside the repository.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import aerman
from aerman.gains import GainsFileError, load_gains
from aerman.model import Model
from conftest import PAPER_MODEL


@pytest.fixture(scope="module")
def default_gains(paper_model):
    return aerman.synthesize(paper_model)


# ---- the gains file -------------------------------------------------------
def test_gains_round_trip_exactly(default_gains, paper_model, tmp_path):
    """save → load_gains returns the same K, P, γ, λ, σ and constraints, bit for bit."""
    p = default_gains.save(tmp_path / "g.toml")
    back = load_gains(p, paper_model)
    g = default_gains
    assert np.array_equal(back.K, g.K) and np.array_equal(back.P, g.P)
    assert (back.gamma, back.lam, back.sigma, back.hinf_norm, back.solve_time) == (
        g.gamma,
        g.lam,
        g.sigma,
        g.hinf_norm,
        g.solve_time,
    )
    assert back.constraints == g.constraints
    assert back.model_sha256 == paper_model.sha256
    assert not list(tmp_path.glob(".*.tmp"))  # the atomic write left nothing behind
    again = load_gains(p)  # without a model: no hash check
    assert np.array_equal(again.K, g.K)


def _edited(tmp_path, default_gains, edit, name="edited.toml"):
    text = default_gains.to_toml()
    p = tmp_path / name
    p.write_text(edit(text))
    return p


def test_load_refuses_another_models_gains(default_gains, tmp_path):
    """A model with a different mass has another hash: refused, naming the file
    and model.sha256."""
    import tomllib

    data = tomllib.loads(PAPER_MODEL.read_text())
    data["uav"]["mass"] = 4.3
    other = Model(data, source="heavier.toml")
    p = default_gains.save(tmp_path / "g.toml")
    with pytest.raises(GainsFileError, match=r"model\.sha256") as ei:
        load_gains(p, other)
    assert str(p) in str(ei.value)


def _first_k_row(text):
    start = text.index("K = [\n") + len("K = [\n")
    end = text.index("\n", start)
    return start, end


def test_load_refuses_a_wrong_shape(default_gains, tmp_path):
    """A row of K with 11 numbers: refused, naming gains.K[0]."""

    def drop_one(text):
        s, e = _first_k_row(text)
        row = text[s:e]
        return text[:s] + row[: row.index("[") + 1] + row[row.index(",") + 2 :] + text[e:]

    p = _edited(tmp_path, default_gains, drop_one)
    with pytest.raises(GainsFileError, match=r"gains\.K\[0\]") as ei:
        load_gains(p)
    assert str(p) in str(ei.value)


def test_load_refuses_nan(default_gains, tmp_path):
    """nan in K: refused, naming gains.K[0][0]."""

    def put_nan(text):
        s, e = _first_k_row(text)
        row = text[s:e]
        i = row.index("[") + 1
        return text[:s] + row[:i] + "nan" + row[row.index(",") :] + text[e:]

    p = _edited(tmp_path, default_gains, put_nan)
    with pytest.raises(GainsFileError, match=r"gains\.K\[0\]\[0\]: must be finite"):
        load_gains(p)


def test_load_refuses_unknown_keys(default_gains, tmp_path):
    """An extra key in [design] and at the top level: refused by name."""
    p = _edited(tmp_path, default_gains, lambda t: t.replace("[design]\n", "[design]\nbogus = 1\n"))
    with pytest.raises(GainsFileError, match=r"design\.bogus: unknown key"):
        load_gains(p)
    p = _edited(tmp_path, default_gains, lambda t: "extra = true\n" + t, "top.toml")
    with pytest.raises(GainsFileError, match="extra: unknown key"):
        load_gains(p)


def test_load_refuses_a_truncated_file(default_gains, tmp_path):
    """Half a file (cut inside K, and cut before [gains]): refused, naming the file."""
    text = default_gains.to_toml()
    for cut in (text.index("K = [") + 40, text.index("[gains]")):
        p = tmp_path / f"cut{cut}.toml"
        p.write_text(text[:cut])
        with pytest.raises(GainsFileError) as ei:
            load_gains(p)
        assert str(p) in str(ei.value)


def test_load_refuses_an_edited_K_by_its_certificate(default_gains, tmp_path):
    """The yaw k_p made positive (still finite, right shape): the certificate,
    run again on load, refuses it."""
    kp = default_gains.K[5, 8]

    def flip(text):
        return text.replace(repr(float(kp)), repr(float(-kp)), 1)

    p = _edited(tmp_path, default_gains, flip)
    with pytest.raises(GainsFileError, match="certificate: hurwitz"):
        load_gains(p)


def test_load_refuses_a_reordered_state_list(default_gains, tmp_path):
    """The state names fix the column order of K: a different order is refused."""
    p = _edited(tmp_path, default_gains, lambda t: t.replace('"e_x", "e_y"', '"e_y", "e_x"', 1))
    with pytest.raises(GainsFileError, match=r"gains\.states"):
        load_gains(p)


def test_margins_round_trip_exactly(default_gains, paper_model, tmp_path):
    """[certificate.margins] is written and read back: load_gains computes the
    margins again from K and they equal the stored ones, bit for bit."""
    g = default_gains
    text = g.to_toml()
    assert "[certificate.margins]" in text
    assert 'break = "plant input, per axis, other loops closed"' in text
    back = load_gains(g.save(tmp_path / "g.toml"), paper_model)
    assert back.margins == g.margins and back.margins is not None
    assert back.margin_requirement == g.margin_requirement
    assert back.margins.tau_rotor == 0.03 and back.margins.meets(30.0, 0.010)


def _margin_line(text, key):
    line = next(ln for ln in text.splitlines() if ln.startswith(f"{key} = "))
    return line, [float(v) for v in line.split("= ", 1)[1].strip("[]").split(", ")]


@pytest.mark.parametrize(("key", "index"), [("phase_margin_deg", 3), ("delay_margin", 4)])
def test_load_refuses_an_edited_margin(default_gains, tmp_path, key, index):
    """A stored margin changed by 1e-6 (relative; the check is 1e-9): refused
    naming the field and the axis index."""

    def edit(text):
        line, vals = _margin_line(text, key)
        vals[index] *= 1 + 1e-6
        return text.replace(line, f"{key} = [" + ", ".join(repr(v) for v in vals) + "]")

    p = _edited(tmp_path, default_gains, edit)
    with pytest.raises(GainsFileError, match=rf"certificate\.margins\.{key}\[{index}\].*edited"):
        load_gains(p)


def test_load_refuses_a_weakened_margin_requirement(default_gains, tmp_path):
    """The required phase margin lowered from 30° to 20°: not the rule, refused."""
    p = _edited(
        tmp_path,
        default_gains,
        lambda t: t.replace("required_phase_margin_deg = 30.0", "required_phase_margin_deg = 20.0"),
    )
    with pytest.raises(GainsFileError, match=r"certificate\.margins.*not the rule"):
        load_gains(p)


def test_load_refuses_a_file_without_margins(default_gains, tmp_path):
    """A version-1 file (no [certificate.margins]) is refused: re-synthesise."""
    p = _edited(tmp_path, default_gains, lambda t: t.replace("version = 2", "version = 1", 1))
    with pytest.raises(GainsFileError, match="version"):
        load_gains(p)
    p = _edited(tmp_path, default_gains, lambda t: t.split("# Margins of the sampled loop")[0])
    with pytest.raises(GainsFileError, match="certificate"):
        load_gains(p)


# ---- exports --------------------------------------------------------------
def _numbers(rows_text, opener, closer):
    rows = re.findall(re.escape(opener) + r"([^\[\]{}]*)" + re.escape(closer), rows_text)
    return np.array([[float(v) for v in r.split(",")] for r in rows])


def test_c_header_holds_K_exactly(default_gains):
    """The C header: banner, include guard, and AERMAN_K parsed back equal to K."""
    h = default_gains.to_c_header()
    assert "autogenerated" in h
    assert "#ifndef AERMAN_GAINS_H" in h and "#define AERMAN_GAINS_H" in h
    assert h.rstrip().endswith("#endif /* AERMAN_GAINS_H */")
    block = re.search(r"static const double AERMAN_K\[6\]\[12\] = \{(.*?)\};", h, re.S).group(1)
    np.testing.assert_array_equal(_numbers(block, "{", "}"), default_gains.K)
    gamma = float(re.search(r"AERMAN_GAMMA = ([^;]+);", h).group(1))
    assert gamma == default_gains.gamma


def test_rust_const_holds_K_exactly(default_gains):
    """The Rust block: pub const K: [[f64; 12]; 6] parsed back equal to K; every
    literal is a float literal (has '.' or 'e')."""
    r = default_gains.to_rust()
    assert "autogenerated" in r
    block = re.search(r"pub const K: \[\[f64; 12\]; 6\] = \[(.*?)\];", r, re.S).group(1)
    K = _numbers(block, "[", "]")
    np.testing.assert_array_equal(K, default_gains.K)
    for lit in re.findall(r"-?[0-9][0-9.e+-]*", block):
        assert "." in lit or "e" in lit
    assert float(re.search(r"pub const GAMMA: f64 = ([^;]+);", r).group(1)) == default_gains.gamma


def test_exports_name_nothing_outside_the_repository(default_gains):
    """The gains file, the C header and the Rust block cite no notes file, no
    issue number and no machine path."""
    for text in (default_gains.to_toml(), default_gains.to_c_header(), default_gains.to_rust()):
        assert "NOTES" not in text
        assert not re.search(r"issue|#\d", text, re.I)
        assert "/work" not in text and "/home" not in text
