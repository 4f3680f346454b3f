"""The λ search and :func:`synthesize`, the public entry point.

μ = γ² is minimised for each λ (:func:`aerman.synthesis.lmi.solve_lmi`); λ is
searched in one dimension (a grid in log λ, then golden-section refinement).
The best solutions are certified (:func:`aerman.synthesis.certificate.certify`)
before a :class:`Gains` is returned.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from .certificate import certify
from .errors import SynthesisError
from .lmi import LMISolution, solve_lmi
from .plant import sigma_value
from .regions import resolve_regions, structure_groups
from .result import Gains

if TYPE_CHECKING:
    from ..model import Model

#: λ search range (decades) and refinement tolerance (decades).
LAM_DECADES = (-6.0, 6.0)
LAM_TOL_DECADES = 0.01
#: Solved λ candidates (best γ first) tried against the certificate.
MAX_CERTIFY_TRIES = 3


def _golden(f: Callable[[float], float], a: float, b: float, tol: float) -> tuple[float, float]:
    """Golden-section minimisation of f on [a, b] (f may be +inf)."""
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    c = b - ratio * (b - a)
    d = a + ratio * (b - a)
    fc, fd = f(c), f(d)
    while b - a > tol:
        if fc <= fd:
            b, d, fd = d, c, fc
            c = b - ratio * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + ratio * (b - a)
            fd = f(d)
    return (c, fc) if fc <= fd else (d, fd)


def search_lambda(
    solve: Callable[[float], LMISolution],
    decades: tuple[float, float] = LAM_DECADES,
    step: float = 1.0,
    tol: float = LAM_TOL_DECADES,
) -> tuple[LMISolution, dict[str, Any]]:
    """Minimise γ over λ in one dimension.

    A scan of log10 λ upwards from ``decades[0]`` in ``step``-decade steps
    stops at the first feasible point whose γ exceeds the best so far (γ(λ)
    is unimodal on its feasible interval in every case met; it grows like
    √λ for large λ); golden-section refinement to ``tol`` decades then runs
    on the two steps around the best point.  If no scan point is feasible
    the scan is repeated with a quarter of the step.  λ where the solver
    does not report Solved count as infeasible.  Returns the best solution
    and the search figures (``solves``, ``infeasible``, ``range``, and the
    solved ``candidates``, best γ first).
    """
    cache: dict[float, LMISolution | None] = {}
    statuses: dict[str, int] = {}

    def gamma_at(t: float) -> float:
        if t not in cache:
            try:
                cache[t] = solve(10.0**t)
            except SynthesisError as e:
                key = e.status or str(e)
                statuses[key] = statuses.get(key, 0) + 1
                cache[t] = None
        s = cache[t]
        return math.inf if s is None else s.gamma

    lo, hi = decades
    best_t = None
    for st in (step, step / 4.0):
        n = round((hi - lo) / st)
        grid = [lo + k * (hi - lo) / n for k in range(n + 1)]
        best_v = math.inf
        for t in grid:
            v = gamma_at(t)
            if v < best_v:
                best_t, best_v = t, v
            elif math.isfinite(v) and math.isfinite(best_v):
                break
        if best_t is not None:
            break
    if best_t is None:
        causes = ", ".join(f"{k} ×{v}" for k, v in statuses.items())
        raise SynthesisError(
            f"the LMI is infeasible for every λ in [1e{lo:g}, 1e{hi:g}] (Clarabel: {causes}): "
            "the pole regions, gain bound and σ admit no certified gain; relax radius, "
            "decay, damping or kmax, or lower sigma"
        )
    _golden(gamma_at, max(best_t - st, lo), min(best_t + st, hi), tol)
    solved = sorted((s for s in cache.values() if s is not None), key=lambda s: s.gamma)
    info = {
        "solves": len(cache),
        "infeasible": sum(1 for s in cache.values() if s is None),
        "range": [10.0**lo, 10.0**hi],
        "candidates": solved,
    }
    return solved[0], info


def _is_positive(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and x > 0


def synthesize(
    model: Model,
    *,
    lam: float | None = None,
    sigma: str | float = "bound",
    decay: Any = "auto",
    radius: Any = "auto",
    damping: Any = "auto",
    kmax: float | None = None,
    structure: str = "axis",
    loop_rate: float = 1000.0,
) -> Gains:
    """Certified gain K for eq30 (Theorem II), the practical design by default.

    Options: ``lam`` (λ > 0, or None to search), ``sigma`` (a number or
    'bound' | 'appendix' | 'hover', see :func:`sigma_value`), ``decay``,
    ``radius`` (1/s, a number or 6 per-axis values x, y, z, roll, pitch, yaw;
    'auto' = :func:`default_regions`; None = not imposed), ``damping``
    (minimum damping ratio ζ, 'auto' or None), ``kmax`` (bound on max |K_ij|,
    see :func:`resolve_regions`), ``structure`` ('axis' | 'loop' | 'full'),
    ``loop_rate`` (Hz, for the sampled-loop check and the 'auto' radius cap).
    """
    t0 = time.perf_counter()
    if not (isinstance(loop_rate, (int, float)) and math.isfinite(loop_rate) and loop_rate > 0):
        raise SynthesisError(f"loop_rate: must be a positive rate in Hz, got {loop_rate!r}")
    structure_groups(structure)  # validates
    if lam is not None and not _is_positive(lam):
        raise SynthesisError(f"lam: λ must be a positive number or None (search), got {lam!r}")
    sig, sig_source = sigma_value(model, sigma)
    regions, auto = resolve_regions(model, structure, decay, radius, damping, kmax, loop_rate)

    def solve(lm: float) -> LMISolution:
        return solve_lmi(sig, lm, structure, regions)

    if lam is None:
        _, info = search_lambda(solve)
        candidates = info["candidates"]
    else:
        candidates = [solve(float(lam))]
        info = {"solves": 1, "infeasible": 0, "range": [float(lam), float(lam)]}
    solve_time = time.perf_counter() - t0
    # Certify the best solution; should the solver's best fail a check, the
    # next best λ already solved is tried (at most MAX_CERTIFY_TRIES), and the
    # rejections are recorded in the constraints.  Nothing uncertified is
    # ever returned.
    rejected: list[str] = []
    first_error: SynthesisError | None = None
    for best in candidates[:MAX_CERTIFY_TRIES]:
        X = 0.5 * (best.X + best.X.T)
        P = np.zeros_like(X)
        for idx, _ in structure_groups(structure):
            P[np.ix_(idx, idx)] = np.linalg.solve(X[np.ix_(idx, idx)], np.eye(len(idx)))
        P = 0.5 * (P + P.T)
        try:
            cert = certify(best.K, P, best.gamma, best.lam, sig, loop_rate, structure, regions)
            break
        except SynthesisError as e:
            first_error = first_error or e
            rejected.append(f"lam = {best.lam!r}: {e}")
    else:
        msg = str(first_error)
        if len(rejected) > 1:
            msg += f" (and {len(rejected) - 1} more solved λ failed the certificate)"
        raise SynthesisError(
            msg + "; the solver's solutions do not hold up: the constraints "
            "are too tight (or too loose to be implementable) for "
            f"σ = {sig:.6g}"
        )
    constraints: dict[str, Any] = {
        "structure": structure,
        "sigma_source": sig_source if not isinstance(sigma, str) else f"{sigma}: {sig_source}",
        "loop_rate": float(loop_rate),
        "lam_search": "search" if lam is None else "fixed",
        "lam_range": info["range"],
        "solves": info["solves"],
    }
    if regions.decay is not None:
        constraints["decay"] = list(regions.decay)
    if regions.radius is not None:
        constraints["radius"] = list(regions.radius)
    if regions.damping is not None:
        constraints["damping"] = regions.damping
    if regions.kmax is not None:
        constraints["kmax"] = regions.kmax
        constraints["kmax_method"] = "lmi" if regions.kmax_lmi else "radius"
    if rejected:
        constraints["rejected"] = rejected
    if auto:
        constraints["authority"] = [float(a) for a in auto["authority"]]
    return Gains(
        K=best.K,
        gamma=best.gamma,
        lam=best.lam,
        sigma=sig,
        P=P,
        X=X,
        constraints=constraints,
        poles=cert["poles"],
        hinf_norm=cert["hinf_norm"],
        solve_time=solve_time,
        model_sha256=model.sha256,
        model_name=model.name,
        certificate={k: v for k, v in cert.items() if k != "poles"},
    )
