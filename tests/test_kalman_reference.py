"""The textbook Kalman filter of ``tests/kalman_reference.py``, checked on its
own before it is used as the estimator's oracle (``tests/test_estimator.py``).

* Its ``F``, ``Q`` (from the continuous chain by quadrature) equal the closed
  forms of the white-jerk chain documented in ``docs/estimator.md``.
* One vector update with a diagonal ``R`` equals the scalar updates one after
  the other (the property that lets a sequential-update filter, such as the
  Rust one, agree with it up to round-off).
* On a linear system it is the minimum-variance estimator: the covariance it
  reports matches the spread of its errors over many noisy runs.
"""

from __future__ import annotations

import numpy as np
import pytest

from kalman_reference import Chain, KalmanFilter, chain_matrices


@pytest.mark.parametrize("dt", [5e-4, 1e-3, 2e-3, 0.1])
@pytest.mark.parametrize("psd", [1e-2, 1.0, 1e3])
def test_process_model_equals_closed_form(dt: float, psd: float) -> None:
    t = dt
    f_want = np.array([[1.0, t, t * t / 2], [0.0, 1.0, t], [0.0, 0.0, 1.0]])
    q_want = psd * np.array(
        [
            [t**5 / 20, t**4 / 8, t**3 / 6],
            [t**4 / 8, t**3 / 3, t**2 / 2],
            [t**3 / 6, t**2 / 2, t],
        ]
    )
    f, q = chain_matrices(dt, psd)
    np.testing.assert_allclose(f, f_want, rtol=1e-15, atol=0)
    np.testing.assert_allclose(q, q_want, rtol=1e-13, atol=0)
    f4, q4 = chain_matrices(dt, psd, bias_psd=0.01)
    np.testing.assert_allclose(f4[:3, :3], f_want, rtol=1e-15, atol=0)
    np.testing.assert_array_equal(f4[3], [0.0, 0.0, 0.0, 1.0])
    np.testing.assert_allclose(q4[:3, :3], q_want, rtol=1e-13, atol=0)
    assert q4[3, 3] == pytest.approx(0.01 * dt, rel=1e-13)
    assert not np.any(q4[3, :3]) and not np.any(q4[:3, 3])


@pytest.mark.parametrize("seed", range(5))
def test_vector_update_equals_sequential_scalar_updates(seed: int) -> None:
    """Three measurements of a 4-state chain (p, v, a − b style rows) with
    variances spanning 1e-8..1: one vector update and three scalar updates
    give the same state and covariance (measured to ~1e-15 relative)."""
    rng = np.random.default_rng(seed)
    base = Chain(1e-3, 1e3, bias_psd=0.01)
    for _ in range(int(rng.integers(1, 30))):
        base.predict()
        base.update(0, float(rng.normal()), 1e-6)
    base.predict()
    h = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, -1.0]])
    z = rng.normal(size=3)
    r = np.array([1e-8, 1e-4, 1.0])
    a = KalmanFilter(base.f, base.q, base.p0)
    a.x, a.p = base.x.copy(), base.p.copy()
    a.correct(h, z, np.diag(r))
    b = KalmanFilter(base.f, base.q, base.p0)
    b.x, b.p = base.x.copy(), base.p.copy()
    for i in range(3):
        b.correct(h[i : i + 1], z[i : i + 1], np.array([[r[i]]]))
    np.testing.assert_allclose(a.x, b.x, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(a.p, b.p, rtol=1e-9, atol=1e-12 * np.abs(a.p).max())


def test_reported_covariance_matches_error_spread() -> None:
    """A random-jerk trajectory simulated exactly with the filter's own (F, Q),
    measured in position with variance r, the initial error drawn from P₀:
    over 4000 runs of 150 steps the variance of the error in (p, v, a) at
    the end equals the filter's P. (The gains do not depend on the data, so
    one filter supplies them and the runs are propagated together.) A
    variance from 4000 samples has a relative standard deviation of
    √(2/4000) = 2.2 %; the check allows 10 % (4.5σ)."""
    dt, psd, r, runs = 1e-2, 10.0, 1e-4, 4000
    rng = np.random.default_rng(0)
    f, q = chain_matrices(dt, psd)
    lq = np.linalg.cholesky(q)
    kf = Chain(dt, psd)
    x = np.zeros((runs, 3))
    x_hat = x + rng.normal(0.0, np.sqrt(kf.p0[0, 0]), (runs, 3))
    h = np.array([[1.0, 0.0, 0.0]])
    for _ in range(150):
        x = x @ f.T + rng.standard_normal((runs, 3)) @ lq.T
        z = x[:, 0] + np.sqrt(r) * rng.standard_normal(runs)
        kf.predict()
        k = kf.correct(h, [0.0], [[r]])[:, 0]
        x_hat = x_hat @ f.T
        x_hat = x_hat + np.outer(z - x_hat[:, 0], k)
    ratio = np.var(x_hat - x, axis=0) / np.diag(kf.p)
    assert np.all(np.abs(ratio - 1.0) < 0.10), ratio
