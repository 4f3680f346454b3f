"""The λ search and :func:`synthesize`, the public entry point.

μ = γ² is minimised for each λ (:func:`aerman.synthesis.lmi.solve_lmi`); λ is
searched in one dimension (a grid in log λ, then golden-section refinement).
The best solutions are certified (:func:`aerman.synthesis.certificate.certify`)
and the margins of the sampled loop with rotor lag and computation delay
(:func:`aerman.synthesis.margins.loop_margins`) checked against
:func:`margin_requirement` before a :class:`Gains` is returned; the axes that
miss are narrowed and the design repeated (docs/synthesis.md#margins).
Over 400 lines because the λ search, one certified design and the margin
search that repeats it are one procedure, read together.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .cascade import CASCADE, CascadeMargin, cascade_margins, cascade_scale
from .certificate import certify
from .errors import SynthesisError
from .lmi import LMISolution, solve_lmi
from .margins import AxisMargins, Margins, MarginsError, loop_margins
from .plant import AXES, eq30_matrices, sigma_value
from .regions import Regions, resolve_regions, structure_groups
from .requirement import NOMINAL, MarginRequirement, margin_requirement
from .result import Gains

if TYPE_CHECKING:
    from ..model import Model

#: λ search range (decades) and refinement tolerance (decades).
LAM_DECADES = (-6.0, 6.0)
LAM_TOL_DECADES = 0.01
#: Solved λ candidates (best γ first) tried against the certificate.
MAX_CERTIFY_TRIES = 3

#: The margin search: at most this many designs; a disc narrowed below
#: MIN_RADIUS_SCALE of its rotor-limit radius is refused; each step narrows a
#: missing axis by a factor in SHRINK_RANGE, aiming MARGIN_HEADROOM_DEG (deg)
#: and MARGIN_HEADROOM_DELAY (relative) above the requirement.
MARGIN_ITERATIONS = 12
MIN_RADIUS_SCALE = 0.05
SHRINK_RANGE = (0.5, 0.97)
MARGIN_HEADROOM_DEG = 0.5
MARGIN_HEADROOM_DELAY = 0.02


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


def _design(
    model: Model,
    sig: float,
    sig_source: str,
    sigma: str | float,
    lam: float | None,
    structure: str,
    loop_rate: float,
    regions: Regions,
    auto: dict[str, Any],
    t0: float,
) -> Gains:
    """One certified design for fixed regions: λ search, certificate (no margins)."""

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


def _shrink(a: AxisMargins, req: MarginRequirement, T: float) -> float:
    """Factor on an axis's disc predicted to meet ``req`` (docs/synthesis.md#margins).

    Narrowing the disc scales the PD gains as (s² k_p, s k_d), which keeps
    the phase lead of the PD law at crossover and moves the crossover to
    s ω_c, so PM(s) ≈ lead − atan(τ s ω_c) − s ω_c T (T = delay + half a
    sample) and DM(s) = PM(s) / (s ω_c).  The largest s meeting both with
    MARGIN_HEADROOM, clamped to SHRINK_RANGE.
    """
    w, tau = a.crossover, req.tau_rotor
    lo, hi = SHRINK_RANGE
    if not (math.isfinite(w) and w > 0 and math.isfinite(a.phase_margin)):
        return lo
    lead = math.radians(a.phase_margin) + math.atan(tau * w) + w * T
    pm_min = math.radians(req.phase_deg + MARGIN_HEADROOM_DEG)
    dm_min = req.delay_s * (1.0 + MARGIN_HEADROOM_DELAY)

    def ok(s: float) -> bool:
        pm = lead - math.atan(tau * s * w) - s * w * T
        return pm >= pm_min and pm / (s * w) >= dm_min

    if not ok(lo):
        return lo
    if ok(hi):
        return hi
    a_, b_ = lo, hi
    for _ in range(60):
        m = 0.5 * (a_ + b_)
        a_, b_ = (m, b_) if ok(m) else (a_, m)
    return a_


def _missing_text(mg: Margins | None, bad: Sequence[str], req: MarginRequirement) -> str:
    if mg is None:
        return f"{', '.join(bad)}: unstable with the lag and the delay"
    parts = [
        f"{a.axis}: phase margin {a.phase_margin:.2f}° (≥ {req.phase_deg:g}° required), "
        f"delay margin {1e3 * a.delay_margin:.2f} ms (≥ {1e3 * req.delay_s:g} ms)"
        for a in mg.axes
        if a.axis in bad
    ]
    return "; ".join(parts)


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
    tau_rotor: float | None = None,
    delay_steps: int = 1,
    rule: str = "default",
) -> Gains:
    """Certified gain K for eq30 (Theorem II), the practical design by default.

    Options: ``lam`` (λ > 0, or None to search), ``sigma`` (a number or
    'bound' | 'appendix' | 'hover', see :func:`sigma_value`), ``decay``,
    ``radius`` (1/s, a number or 6 per-axis values x, y, z, roll, pitch, yaw;
    'auto' = :func:`default_regions`; None = not imposed), ``damping``
    (minimum damping ratio ζ, 'auto' or None), ``kmax`` (bound on max |K_ij|,
    see :func:`resolve_regions`), ``structure`` ('axis' | 'loop' | 'full'),
    ``loop_rate`` (Hz, for the sampled-loop check and the 'auto' radius cap),
    ``tau_rotor`` (s, rotor time constant; default the model's, see
    :func:`margin_requirement`), ``delay_steps`` (samples of computation
    delay, ≥ 0).

    The margins of the sampled loop with the rotor lag and the delay
    (:func:`aerman.margins.loop_margins`, each loop broken at the plant input
    of its axis) must meet :func:`margin_requirement`.  With ``radius='auto'``
    the discs of the axes that miss are narrowed and the design repeated (at
    most MARGIN_ITERATIONS designs, no disc below MIN_RADIUS_SCALE of its
    rotor-limit value; docs/synthesis.md#margins); a request that cannot be
    met raises :class:`MarginsError` (a :class:`SynthesisError`) naming the
    axes and their margins.

    ``rule="whole-loop"`` (opt-in, lagged models only, every region option
    'auto'): the grid design of :mod:`.wholerule`, which also meets the
    requirement on the whole tilt loop with the filters it stores
    (:attr:`Gains.controller_options`; docs/synthesis.md#whole-loop).
    """
    t0 = time.perf_counter()
    if not (isinstance(loop_rate, (int, float)) and math.isfinite(loop_rate) and loop_rate > 0):
        raise SynthesisError(f"loop_rate: must be a positive rate in Hz, got {loop_rate!r}")
    structure_groups(structure)  # validates
    if lam is not None and not _is_positive(lam):
        raise SynthesisError(f"lam: λ must be a positive number or None (search), got {lam!r}")
    if isinstance(delay_steps, bool) or not isinstance(delay_steps, int) or delay_steps < 0:
        raise SynthesisError(f"delay_steps: must be an integer ≥ 0, got {delay_steps!r}")
    if rule not in ("default", "whole-loop"):
        raise SynthesisError(f"rule: expected 'default' or 'whole-loop', got {rule!r}")
    req = margin_requirement(model, tau_rotor)
    sig, sig_source = sigma_value(model, sigma)
    dt = 1.0 / float(loop_rate)
    sysm = eq30_matrices(sig)
    if rule == "whole-loop":
        return _whole_loop(model, req, sig, sig_source, sigma, lam, structure, loop_rate, kmax,
                           (decay, radius, damping), sysm, dt, delay_steps, t0)  # fmt: skip
    searchable = isinstance(radius, str)
    # A model that gives its rotor time constant gets the lagged rules
    # (docs/synthesis.md#lagged): x and y are also held to the requirement
    # through the attitude loop (.cascade), instead of LOOP_SEPARATION.
    lagged = not req.source.startswith(NOMINAL)
    scale = [1.0] * len(AXES)
    last = ""
    for it in range(MARGIN_ITERATIONS):
        try:  # a narrowed disc may also empty a region given explicitly (decay=...)
            regions, auto = resolve_regions(
                model, structure, decay, radius, damping, kmax, loop_rate, scale, lagged
            )
            g = _design(model, sig, sig_source, sigma, lam, structure, loop_rate, regions, auto, t0)
        except SynthesisError as e:
            if it == 0:
                raise
            raise MarginsError(
                f"margins: cannot meet them: {last}; narrowing the discs ("
                + ", ".join(f"{a} × {s:.3g}" for a, s in zip(AXES, scale, strict=True) if s < 1)
                + f") leaves no certified design: {e}",
                axes=[a for a, s in zip(AXES, scale, strict=True) if s < 1.0],
            ) from None
        mg: Margins | None
        try:
            mg = loop_margins(sysm.A, sysm.B, g.K, dt, req.tau_rotor, delay_steps)
            bad = list(mg.missing(req.phase_deg, req.delay_s))
        except MarginsError as e:
            mg, bad = None, list(e.axes)
        casc: dict[str, CascadeMargin] = {}
        if lagged and searchable and mg is not None:
            casc = {
                a: m
                for a, m in cascade_margins(g.K, req.tau_rotor, dt, delay_steps).items()
                if not m.meets(req.phase_deg, req.delay_s)
            }
        wl: Margins | None = None
        wbad: list[str] = []
        # the controller of a model that declares its lag (whole inertia, the
        # lead): its whole tilt loop is required too (docs/synthesis.md#whole-loop)
        if lagged and model.rotors.time_constant > 0 and not bad and not casc and mg is not None:
            wl, wbad = _default_whole_loop(model, g.K, req, dt, delay_steps)
        if not bad and not casc and not wbad and mg is not None:
            g.margins = mg
            g.margin_requirement = req
            if wl is not None:
                _store_whole_loop(g, model, wl)
            if it:
                g.constraints["radius_scale"] = list(scale)
            g.constraints["margin_designs"] = it + 1
            g.solve_time = time.perf_counter() - t0
            return g
        last = (
            f"at tau_rotor = {1e3 * req.tau_rotor:g} ms ({req.source}), {delay_steps} step(s) "
            f"of delay at dt = {1e3 * dt:g} ms: " + _missing_text(mg, bad, req)
        )
        if wbad:
            last += "; the whole tilt loop of the default controller: " + _missing_text(
                wl, wbad, req
            )
        if casc:
            last += "; through the attitude loop: " + "; ".join(
                f"{a}: phase margin {m.phase_margin:.2f}°, delay margin "
                f"{1e3 * m.delay_margin:.2f} ms"
                for a, m in casc.items()
            )
        if not searchable:
            raise MarginsError(
                f"margins: the design misses them {last}; the given radius is kept as "
                "given (radius='auto' lets the synthesis narrow the discs)",
                axes=bad,
            )
        T = (delay_steps + 0.5) * dt
        if "roll" in bad or "pitch" in bad:  # x, y, z follow them (LOOP_SEPARATION)
            bad = [a for a in bad if a not in ("x", "y", "z")]
            casc = {}
        factor = {a: SHRINK_RANGE[0] if mg is None else _shrink(mg[a], req, T) for a in bad}
        for a in wbad:  # the whole tilt loop: narrow that attitude disc
            factor[a] = SHRINK_RANGE[0] if wl is None else _shrink(wl[a], req, T)
        for name in casc:
            r, cp, cv, ra, cap, cav = CASCADE[name]
            f = cascade_scale(
                (-g.K[r, cp], -g.K[r, cv]),
                (-g.K[ra, cap], -g.K[ra, cav]),
                req.tau_rotor,
                dt,
                delay_steps,
                req.phase_deg + MARGIN_HEADROOM_DEG,
                req.delay_s * (1.0 + MARGIN_HEADROOM_DELAY),
                hi=SHRINK_RANGE[1],
            )
            factor[name] = min(f, factor.get(name, 1.0))
        bad = list(factor)
        for name, f in factor.items():
            scale[AXES.index(name)] *= f
        floor = [a for a, s in zip(AXES, scale, strict=True) if s < MIN_RADIUS_SCALE]
        if floor:
            raise MarginsError(
                f"margins: cannot meet them {last}: {', '.join(floor)} would need a disc "
                f"below {MIN_RADIUS_SCALE:g} of its rotor-limit radius",
                axes=bad,
            )
    raise MarginsError(
        f"margins: not met after {MARGIN_ITERATIONS} designs {last}",
        axes=bad,
    )


def _default_whole_loop(
    model: Model, K: Any, req: MarginRequirement, dt: float, delay_steps: int
) -> tuple[Margins | None, list[str]]:
    """Roll and pitch margins of the whole tilt loop of the default
    controller on a lagged model (:func:`.wholeloop.controller_whole_loop`:
    its inertia rule and effective rotor lag; docs/synthesis.md#whole-loop)
    and the axes that miss ``req`` (a required margin of the default design)."""
    from .wholeloop import controller_whole_loop

    try:
        wl = controller_whole_loop(model, K, req.tau_rotor, dt, delay_steps)
    except MarginsError as e:
        return None, list(e.axes) or ["roll", "pitch"]
    return wl, list(wl.missing(req.phase_deg, req.delay_s))


def _store_whole_loop(g: Gains, model: Model, wl: Margins) -> None:
    """Keep the whole tilt loop's margins and what recomputes them (the
    lever, the authority of the controller's rule, its filters and effective
    rotor lag) in the design, for the gains file."""
    from .wholeloop import controller_tilt, tilt_parameters

    c = controller_tilt(model, g.K)
    par = tilt_parameters(model, whole_inertia=c["whole_inertia"])
    g.whole_loop = wl
    g.constraints["lever"] = par["roll"][0]
    g.constraints["authority_ratio"] = [par["roll"][1], par["pitch"][1]]
    g.constraints["gravity"] = float(model.gravity)
    g.constraints["derivative_tau"] = c["derivative_tau"]
    g.constraints["accel_tau"] = c["accel_tau"]
    g.constraints["tau_effective"] = wl.tau_rotor
    g.constraints["tilt_integral"] = c["tilt_integral"]


def _whole_loop(
    model: Model,
    req: MarginRequirement,
    sig: float,
    sig_source: str,
    sigma: str | float,
    lam: float | None,
    structure: str,
    loop_rate: float,
    kmax: float | None,
    regions_given: tuple[Any, Any, Any],
    sysm: Any,
    dt: float,
    delay_steps: int,
    t0: float,
) -> Gains:
    """``rule="whole-loop"``: :func:`.wholerule.whole_loop_design` with the
    discs and damping it chooses (the region options must be 'auto')."""
    from .wholerule import whole_loop_design

    if not all(isinstance(v, str) for v in regions_given):
        raise SynthesisError(
            "rule 'whole-loop': decay, radius and damping must be 'auto' (the rule chooses them)"
        )

    def design(rad: list[float], damp: float) -> Gains:
        regions, auto = resolve_regions(
            model, structure, "auto", rad, damp, kmax, loop_rate, None, True
        )
        return _design(model, sig, sig_source, sigma, lam, structure, loop_rate, regions, auto, t0)

    return whole_loop_design(model, req, design, sysm, dt, delay_steps)
