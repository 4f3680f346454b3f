"""The whole-loop rule: an opt-in design for a lagged model (docs/synthesis.md#whole-loop).

:func:`aerman.synthesize` with ``rule="whole-loop"``: the discs of x, y
(one factor) and of roll, pitch (another, on the narrower of their two
rotor-limit discs) are narrowed together over a
fixed grid, at a damping of WHOLE_LOOP_DAMPING, and a design is kept only
if its eq30 margins meet :func:`.requirement.margin_requirement` *and* the
roll and pitch margins of the whole tilt loop (:mod:`.wholeloop`, with the
controller filters WHOLE_LOOP_FILTERS) meet the same bounds.  Of the kept
designs the one of least γ is returned; for each attitude factor the x, y
factors are tried from the widest and the first that passes ends that row.  The filters are not
the controller's defaults: the result stores them
(``constraints.derivative_tau``, ``constraints.accel_tau``) and
:attr:`aerman.Gains.controller_options` hands them to the controller.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

from .errors import SynthesisError
from .margins import Margins, MarginsError, loop_margins
from .plant import Eq30
from .regions import default_regions
from .requirement import NOMINAL, MarginRequirement
from .result import WHOLE_RULE as RULE
from .wholeloop import controller_tilt, controller_whole_loop, tilt_parameters, whole_loop_from

if TYPE_CHECKING:
    from ..model import Model
    from .result import Gains

#: Controller filters the rule designs for (s; ``Controller(derivative_tau=,
#: accel_tau=)``; the defaults 0.05 / 0.02 s cost 3° of whole-loop phase).
WHOLE_LOOP_FILTERS = {"derivative_tau": 0.01, "accel_tau": 0.005}
#: Minimum damping ratio of every pole of the rule's design.
WHOLE_LOOP_DAMPING = 0.99
#: Grid of disc factors (of the rotor-limit radius): roll and pitch, x and y.
ATTITUDE_SCALES = (0.25, 0.2, 0.16, 0.13, 0.1, 0.08)
POSITION_SCALES = (0.5, 0.35, 0.25, 0.22, 0.2, 0.19)


def whole_loop_design(
    model: Model,
    req: MarginRequirement,
    design: Any,
    sysm: Eq30,
    dt: float,
    delay_steps: int,
) -> Gains:
    """The rule (module docs).  ``design(radius, damping)`` returns one
    certified :class:`Gains` for explicit discs (no margins yet) or raises
    :class:`SynthesisError`.  Raises :class:`MarginsError` if no grid point
    meets both sets of margins."""
    t0 = time.perf_counter()
    if req.source.startswith(NOMINAL):
        raise SynthesisError(
            f"rule {RULE!r}: needs a model with a rotor time constant "
            "(rotors.time_constant > 0 or tau_rotor=)"
        )
    r0 = default_regions(model, 1.0 / dt, lagged=True)["radius"]
    td, ta = WHOLE_LOOP_FILTERS["derivative_tau"], WHOLE_LOOP_FILTERS["accel_tau"]
    best: tuple[Gains, Margins, Margins, float, float] | None = None
    designs = 0
    closest = ""
    tilt = min(r0[3], r0[4])  # one disc for roll and pitch: the narrower one
    for sa in ATTITUDE_SCALES:
        for sp in POSITION_SCALES:
            rad = [r0[0] * sp, r0[1] * sp, r0[2], tilt * sa, tilt * sa, r0[5]]
            designs += 1
            try:
                g = design(rad, WHOLE_LOOP_DAMPING)
                mg = loop_margins(sysm.A, sysm.B, g.K, dt, req.tau_rotor, delay_steps)
                wl = controller_whole_loop(
                    model, g.K, req.tau_rotor, dt, delay_steps, derivative_tau=td, accel_tau=ta
                )
            except SynthesisError:
                continue
            ok30 = not mg.missing(req.phase_deg, req.delay_s)
            okwl = not wl.missing(req.phase_deg, req.delay_s)
            if ok30 and not okwl:
                worst = min(a.phase_margin for a in wl.axes)
                closest = f"best whole-loop phase margin so far {worst:.2f}°"
            if ok30 and okwl:
                if best is None or g.gamma < best[0].gamma:
                    best = (g, mg, wl, sa, sp)
                break  # narrower x, y discs only lower the stiffness of this attitude
    if best is None:
        closest = closest or "no certified design met the eq30 margins"
        raise MarginsError(
            f"margins: rule {RULE!r}: no design of the grid meets phase ≥ {req.phase_deg:g}° "
            f"and delay ≥ {1e3 * req.delay_s:g} ms on both eq30 and the whole tilt loop at "
            f"tau_rotor = {1e3 * req.tau_rotor:g} ms ({closest})",
            axes=["roll", "pitch"],
        )
    g, mg, wl, sa, sp = best
    c = controller_tilt(model, g.K, derivative_tau=td, accel_tau=ta)
    par = tilt_parameters(model, whole_inertia=c["whole_inertia"])
    g.margins = mg
    g.margin_requirement = req
    g.whole_loop = wl
    g.constraints["rule"] = RULE
    g.constraints["radius_scale"] = [sp, sp, 1.0, sa, sa * tilt / r0[4], 1.0]
    g.constraints["margin_designs"] = designs
    g.constraints["derivative_tau"] = td
    g.constraints["accel_tau"] = ta
    g.constraints["lever"] = par["roll"][0]
    g.constraints["authority_ratio"] = [par["roll"][1], par["pitch"][1]]
    g.constraints["gravity"] = float(model.gravity)
    g.constraints["tau_effective"] = wl.tau_rotor
    g.constraints["tilt_integral"] = c["tilt_integral"]
    g.solve_time = time.perf_counter() - t0
    return g


def check_whole_loop(g: Gains, field: str) -> Margins:
    """The whole-loop margins of a stored rule design, computed again from K
    and the stored lever, authority ratio and filters (for :func:`load_gains`);
    raises :class:`SynthesisError` naming ``field`` unless they meet the
    stored requirement."""
    c, req = g.constraints, g.margin_requirement
    assert req is not None
    try:
        ratio = [float(v) for v in c["authority_ratio"]]
        wl = whole_loop_from(
            g.K,
            float(c["lever"]),
            (ratio[0], ratio[1]),
            float(c["derivative_tau"]),
            float(c["accel_tau"]),
            float(c.get("tau_effective", req.tau_rotor)),
            1.0 / g.loop_rate,
            g.margins.delay_steps if g.margins is not None else 1,
            float(c["gravity"]),
            float(c.get("tilt_integral", 0.0)),
        )
        wl.require(req.phase_deg, req.delay_s)
    except (KeyError, SynthesisError) as e:
        raise SynthesisError(f"{field}: the whole tilt loop: {e}") from None
    return wl
