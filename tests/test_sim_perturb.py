"""aerman.sim.perturb: a seeded, bounded, physical draw of a model that is not
the one given (docs/plant.md#perturb)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import aerman
from aerman import Model
from aerman.sim import perturb
from aerman.sim._checks import FloatArray
from aerman.sim.perturb import scale_inertia
from sim_support import _random_model
from strategies import model_dicts


def _params(m: Model) -> FloatArray:
    """Every perturbed parameter of a model, flattened."""
    parts = [
        [m.mass_uav],
        np.ravel(m.uav_inertia),
        [m.rotors.thrust_coeff, m.rotors.torque_coeff],
    ]
    for lk in m.links:
        parts += [[lk.mass], lk.com, np.ravel(lk.inertia)]
    return np.concatenate([np.asarray(p, dtype=float) for p in parts])


def _principal(inertia: FloatArray) -> FloatArray:
    return np.asarray(np.linalg.eigvalsh(inertia), dtype=float)


def _physical(inertia: FloatArray) -> bool:
    lam = _principal(inertia)
    return (
        np.allclose(inertia, inertia.T, atol=0.0)
        and lam.min() > 0.0
        and lam[0] + lam[1] >= lam[2] * (1 - 1e-12)
    )


def test_same_seed_same_model_and_seeds_differ(paper_model: Model) -> None:
    """Same seed → bit-identical parameters (and file hash); another seed → another
    model; the name and source say perturbed and the seed."""
    a, b, c = perturb(paper_model, 3), perturb(paper_model, 3), perturb(paper_model, 4)
    assert isinstance(a, aerman.Model)
    assert np.array_equal(_params(a), _params(b)) and a.sha256 == b.sha256
    assert not np.array_equal(_params(a), _params(c))
    assert a.sha256 != c.sha256
    assert "perturbed" in a.name and "seed 3" in a.name and "seed 3" in a.source
    # the nominal model is untouched
    assert np.array_equal(_params(paper_model), _params(aerman.load_model(paper_model.source)))


def test_zero_sizes_give_the_model_back(paper_model: Model) -> None:
    """Sizes 0: every parameter equal to the nominal one (the dict round trip is exact)."""
    z = perturb(paper_model, 9, mass=0.0, com=0.0, inertia=0.0, rotor=0.0)
    assert np.array_equal(_params(z), _params(paper_model))
    assert np.array_equal(z.dh_table, paper_model.dh_table)
    assert z.mass_total == paper_model.mass_total
    a, b = paper_model.to_dict(), z.to_dict()
    assert a.pop("name") != b.pop("name") and a == b


@pytest.mark.parametrize("which", ["paper", "random"])
def test_draws_stay_within_bounds_and_physical(paper_model: Model, which: str) -> None:
    """Over 100 seeds: masses and coefficients within ±size, CoMs within ±com per
    component, each principal moment within ±inertia of the nominal one, every
    inertia symmetric positive definite with the triangle inequality; the draw
    fills its range (max |u| > 0.9 size), and geometry stays. Large sizes (30 %)
    on the paper's thin links still give valid models (the core accepts them)."""
    nominal = paper_model if which == "paper" else _random_model(11, 3)
    size = dict(mass=0.1, com=0.005, inertia=0.1, rotor=0.05)
    u_mass, u_com, u_rotor, u_inertia = [], [], [], []
    for seed in range(100):
        p = perturb(nominal, seed, **size)
        assert np.array_equal(p.dh_table, nominal.dh_table)
        assert np.array_equal(p.base_rotation, nominal.base_rotation)
        assert p.rotors.min_speed == nominal.rotors.min_speed
        u_mass.append(p.mass_uav / nominal.mass_uav - 1)
        u_rotor += [
            p.rotors.thrust_coeff / nominal.rotors.thrust_coeff - 1,
            p.rotors.torque_coeff / nominal.rotors.torque_coeff - 1,
        ]
        pairs = [(p.uav_inertia, nominal.uav_inertia)]
        for lk, lk0 in zip(p.links, nominal.links, strict=True):
            u_mass.append(lk.mass / lk0.mass - 1)
            u_com.append(lk.com - lk0.com)
            pairs.append((lk.inertia, lk0.inertia))
        for i1, i0 in pairs:
            assert _physical(i1)
            u_inertia.append(_principal(i1) / _principal(i0) - 1)
    for u, s in (
        (u_mass, size["mass"]),
        (u_com, size["com"]),
        (u_rotor, size["rotor"]),
        (u_inertia, size["inertia"]),
    ):
        a = np.abs(np.asarray(u))
        assert a.max() <= s * (1 + 1e-9) and a.max() > 0.9 * s
    for seed in range(50):
        p = perturb(paper_model, seed, mass=0.3, inertia=0.3)
        assert all(_physical(lk.inertia) for lk in p.links)


@settings(max_examples=30)
@given(data=model_dicts(max_links=3), seed=st.integers(0, 2**32 - 1), size=st.floats(0.0, 0.5))
def test_any_valid_model_gives_a_valid_draw(
    data: dict[str, object], seed: int, size: float
) -> None:
    """Any valid platform (full inertias, 1-3 links) perturbed by up to 50 %:
    the core accepts the draw and every principal moment stays within ±size."""
    nominal = aerman.Model(data)
    p = perturb(nominal, seed, mass=size, inertia=size, rotor=size, com=0.01)
    pairs = [(p.uav_inertia, nominal.uav_inertia)]
    pairs += [(a.inertia, b.inertia) for a, b in zip(p.links, nominal.links, strict=True)]
    for i1, i0 in pairs:
        assert _physical(i1)
        r = _principal(i1) / _principal(i0)
        assert np.all(r >= 1 - size - 1e-9) and np.all(r <= 1 + size + 1e-9)


def test_draws_are_uniform(paper_model: Model) -> None:
    """The UAV mass factor over 1000 seeds is uniform in ±10 %: mean 0 and standard
    deviation 0.1/√3 (within 5 standard errors: 0.0091 and 0.0041), and a
    quarter of the draws in each quarter of the range (±5 standard errors)."""
    u = np.array([perturb(paper_model, s).mass_uav / paper_model.mass_uav - 1 for s in range(1000)])
    assert abs(u.mean()) < 0.0091
    assert abs(u.std() - 0.1 / np.sqrt(3)) < 0.0041
    counts = np.histogram(u, bins=4, range=(-0.1, 0.1))[0]
    assert np.all(np.abs(counts - 250) < 5 * np.sqrt(1000 * 0.25 * 0.75))


def test_scale_inertia_is_a_stretch_of_the_mass_distribution() -> None:
    """A rotated box: scaling the principal second moments by f keeps the principal
    axes, moves each moment by a factor within [min f, max f]; a diagonal input
    stays diagonal; independent per-moment scaling would break the triangle
    inequality where this does not."""
    rng = np.random.default_rng(0)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    lam = np.array([0.2, 1.1, 1.1]) * 1e-3  # a thin link: λ1 + λ2 close to λ3
    inertia = q @ np.diag(lam) @ q.T
    f = np.array([1.1, 0.9, 0.9])
    out = scale_inertia(inertia, f)
    lam2 = np.linalg.eigvalsh(out)
    ratio = np.sort(lam2) / np.sort(lam)
    assert np.all(ratio >= 0.9 - 1e-12) and np.all(ratio <= 1.1 + 1e-12)
    assert _physical(out)
    # the principal axes are kept: qᵀ out q is diagonal
    d = q.T @ out @ q
    assert np.abs(d - np.diag(np.diag(d))).max() < 1e-15
    naive = np.sort(lam) * np.array([0.9, 0.9, 1.1])
    assert naive[0] + naive[1] < naive[2]  # what the naive draw would give
    diag = scale_inertia(np.diag(lam), f)
    assert np.count_nonzero(diag - np.diag(np.diag(diag))) == 0


def test_bad_sizes_are_refused(paper_model: Model) -> None:
    for kw, name in (
        (dict(mass=1.0), "mass"),
        (dict(inertia=-0.1), "inertia"),
        (dict(rotor=float("nan")), "rotor"),
        (dict(com=-0.001), "com"),
    ):
        with pytest.raises(ValueError, match=name):
            perturb(paper_model, 0, **kw)
    with pytest.raises(ValueError, match="seed"):
        perturb(paper_model, -1)
