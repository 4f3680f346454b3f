"""Pole regions and the structure of the gain: what makes K implementable.

The LMI as printed has no minimum (docs/derivations.md#lmi: ``D = B``, so
more gain always lowers γ).  The default design adds a per-axis structure
(X and W block-diagonal over the six axis pairs, so ``K = W X⁻¹`` is a
decoupled PD law per axis) and LMI pole regions per axis (decay rate, disc
radius, damping sector; Chilali & Gahinet 1996) whose radii come from the
rotor limits of the model (:func:`default_regions`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from .errors import SynthesisError
from .plant import AXES, actuator_authority

if TYPE_CHECKING:
    from ..model import Model

#: (state indices, input indices) of each diagonal block of X and W.
Groups = list[tuple[list[int], list[int]]]

STRUCTURES = ("axis", "loop", "full")

#: Position error (m) at which the proportional term alone may demand the
#: full acceleration authority of the axis.
E_REF_POSITION = 0.25
#: Attitude error (rad) at which the proportional term alone may demand the
#: full angular acceleration authority of the axis (≈ 5.7°).
E_REF_ATTITUDE = 0.1
#: Time-scale separation: the fastest position pole is at least this many
#: times slower than the slowest roll/pitch pole (the attitude loop has to
#: track the desired attitude the position loop commands).
LOOP_SEPARATION = 3.0
#: Loop-rate cap on every disc: |s| ≤ 2π f / SAMPLES_PER_RAD (sampling at
#: least ~30 times the closed-loop bandwidth keeps the ZOH phase lag small).
SAMPLES_PER_RAD = 30.0
#: Default minimum damping ratio of every closed-loop pole (no resonant
#: peak for a damped double integrator at ζ ≥ 1/√2).
DAMPING = 1.0 / math.sqrt(2.0)
#: Minimum damping ratio of the design for a model that gives its rotor time
#: constant: more PD lead at crossover (``atan(k_d ω_c / k_p)``) buys a
#: stiffer attitude loop at the same phase margin behind the lag, and a
#: better damped attitude loop in the path of x and y
#: (docs/synthesis.md#lagged).
LAGGED_DAMPING = 0.95
#: Default decay rate of each axis (x, y, z, roll, pitch, yaw) as a fraction
#: of its disc radius: roll and pitch are kept in a narrower band so the
#: inner loop is definitely faster than the outer one.
DECAY_FRACTIONS = (0.25, 0.25, 0.25, 0.5, 0.5, 0.25)


def structure_groups(structure: str) -> Groups:
    """(state indices, input indices) of each diagonal block of X and W.

    ``"axis"``: six blocks (e_p_i, e_v_i) ↔ u_i and (e_Φ_j, e_Φ̇_j) ↔ u_{3+j};
    K is a PD law per axis.  ``"loop"``: outer (e_p, e_v) ↔ ν1 and inner
    (e_Φ, e_Φ̇) ↔ ν2 blocks.  ``"full"``: no structure (the printed problem).
    """
    if structure == "axis":
        return [([i, 3 + i], [i]) for i in range(3)] + [([6 + j, 9 + j], [3 + j]) for j in range(3)]
    if structure == "loop":
        return [(list(range(0, 6)), [0, 1, 2]), (list(range(6, 12)), [3, 4, 5])]
    if structure == "full":
        return [(list(range(12)), list(range(6)))]
    raise SynthesisError(f"structure: expected one of {', '.join(STRUCTURES)}, got {structure!r}")


def _per_axis(value: Any, name: str) -> list[float] | None:
    """Scalar or 6 values (x, y, z, roll, pitch, yaw) → list of 6, or None."""
    if value is None:
        return None
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        vals = [float(value)] * 6
    else:
        try:
            vals = [float(v) for v in value]
        except (TypeError, ValueError):
            raise SynthesisError(
                f"{name}: expected a number or 6 numbers (x, y, z, roll, pitch, yaw), got {value!r}"
            ) from None
        if len(vals) != 6:
            raise SynthesisError(
                f"{name}: expected 6 values (x, y, z, roll, pitch, yaw), got {len(vals)}"
            )
    for a, v in zip(AXES, vals, strict=False):
        if not math.isfinite(v):
            raise SynthesisError(f"{name}: {a} value is not finite ({v!r})")
    return vals


@dataclass
class Regions:
    """Pole regions per axis (None = not imposed) and the gain bound.

    ``decay`` (Re s ≤ −α) and ``radius`` (|s| ≤ r) hold 6 values in 1/s (x, y,
    z, roll, pitch, yaw); a block of X coupling several axes gets the
    strictest of its axes' values.  ``damping``: minimum damping ratio ζ
    (conic sector).  ``kmax`` bounds max |K_ij|.  With the 'axis' structure it
    is imposed exactly through the disc (``kmax_lmi`` False, see
    :func:`resolve_regions`); otherwise by the LMI bound ‖K‖₂ ≤ kmax
    (``kmax_lmi`` True).
    """

    decay: list[float] | None = None
    radius: list[float] | None = None
    damping: float | None = None
    kmax: float | None = None
    kmax_lmi: bool = False

    def validate(self, groups: Groups | None = None) -> None:
        """Raise :class:`SynthesisError` naming the option of an empty or
        ill-posed region."""
        if self.decay is not None:
            for a, v in zip(AXES, self.decay, strict=False):
                if v < 0:
                    raise SynthesisError(f"decay: {a}: a decay rate must be ≥ 0, got {v!r}")
        if self.radius is not None:
            for a, v in zip(AXES, self.radius, strict=False):
                if v <= 0:
                    raise SynthesisError(f"radius: {a}: a disc radius must be > 0, got {v!r}")
        if self.damping is not None and not (0.0 < self.damping < 1.0):
            raise SynthesisError(
                f"damping: the minimum damping ratio must be in (0, 1), got {self.damping!r}"
            )
        if self.kmax is not None and not (math.isfinite(self.kmax) and self.kmax > 0):
            raise SynthesisError(f"kmax: must be a positive number, got {self.kmax!r}")
        if self.decay is not None and self.radius is not None:
            g = groups or structure_groups("axis")
            for (_, inp), gv in zip(g, self.group_values(g), strict=True):
                rad, dec = gv["radius"], gv["decay"]
                if rad is not None and dec is not None and rad <= dec:
                    names = "/".join(AXES[i] for i in inp)
                    raise SynthesisError(
                        f"radius: {names}: the disc |s| ≤ {rad!r} does not reach the "
                        f"decay half-plane Re s ≤ −{dec!r}: the region is empty"
                    )

    def group_values(self, groups: Groups) -> list[dict[str, float | None]]:
        """The strictest value over the axes of each group (its input axes)."""
        out = []
        for _, inp in groups:
            g: dict[str, float | None] = {}
            g["decay"] = None if self.decay is None else max(self.decay[i] for i in inp)
            g["radius"] = None if self.radius is None else min(self.radius[i] for i in inp)
            g["damping"] = self.damping
            out.append(g)
        return out


def default_regions(
    model: Model,
    loop_rate: float = 1000.0,
    radius_cap: float = math.inf,
    scale: Sequence[float] | None = None,
    lagged: bool = False,
) -> dict[str, Any]:
    """Per-axis pole regions of the default design, from the rotor limits.

    Disc radius of an attitude axis: r = sqrt(a / E_REF_ATTITUDE), where a is
    its authority (:func:`actuator_authority`): a PD loop whose poles lie in
    |s| ≤ r has k_p ≤ r², so the proportional demand at the reference error
    stays within the authority.  Every disc is capped at
    2π f_loop / SAMPLES_PER_RAD and at ``radius_cap``.  Decay rates are
    DECAY_FRACTIONS × r.  The position discs use E_REF_POSITION and are
    further capped at min(α_roll, α_pitch) / LOOP_SEPARATION, so the fastest
    position pole is LOOP_SEPARATION times slower than the slowest roll and
    pitch poles.  Minimum damping ratio DAMPING everywhere.

    ``scale`` (6 factors in (0, 1], x, y, z, roll, pitch, yaw; default all 1)
    multiplies each disc after its caps, before the position caps are taken
    from the roll and pitch decay: the margin search of
    :func:`aerman.synthesize` narrows the axes that miss their margins
    with it (docs/synthesis.md#margins).

    ``lagged`` (the model gives its rotor time constant): no position disc
    is capped by the roll and pitch decay (z is not driven through the
    attitude; x and y are narrowed by the margin search through the attitude
    loop instead, :mod:`.cascade`), and the damping is LAGGED_DAMPING
    (docs/synthesis.md#lagged).
    """
    auth = actuator_authority(model)
    cap = min(2.0 * math.pi * loop_rate / SAMPLES_PER_RAD, radius_cap)
    sc = dict(zip(AXES, [1.0] * 6 if scale is None else [float(v) for v in scale], strict=True))
    radius = {}
    for a in ("roll", "pitch", "yaw"):
        radius[a] = sc[a] * min(math.sqrt(auth[a] / E_REF_ATTITUDE), cap)
    frac = dict(zip(AXES, DECAY_FRACTIONS, strict=True))
    inner_decay = min(frac[a] * radius[a] for a in ("roll", "pitch"))
    outer_cap = math.inf if lagged else inner_decay / LOOP_SEPARATION
    for a in ("x", "y", "z"):
        radius[a] = sc[a] * min(math.sqrt(auth[a] / E_REF_POSITION), cap, outer_cap)
    r = [radius[a] for a in AXES]
    return {
        "radius": r,
        "decay": [f * v for f, v in zip(DECAY_FRACTIONS, r, strict=True)],
        "damping": LAGGED_DAMPING if lagged else DAMPING,
        "authority": [auth[a] for a in AXES],
    }


def _number_or_none(value: Any, name: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SynthesisError(f"{name}: expected a number in (0, 1), 'auto' or None, got {value!r}")
    return float(value)


def resolve_regions(
    model: Model,
    structure: str = "axis",
    decay: Any = "auto",
    radius: Any = "auto",
    damping: Any = "auto",
    kmax: float | None = None,
    loop_rate: float = 1000.0,
    scale: Sequence[float] | None = None,
    lagged: bool = False,
) -> tuple[Regions, dict[str, Any]]:
    """Turn the options of :func:`synthesize` into :class:`Regions`.

    'auto' values come from :func:`default_regions`.  With ``kmax`` and the
    'axis' structure every disc is capped at min(√kmax, kmax/2): a PD loop
    ``ë = k_p e + k_d ė`` with both poles in |s| ≤ r has |k_p| = |s1 s2| ≤ r²
    and |k_d| = |s1 + s2| ≤ 2r, so max |K_ij| ≤ kmax exactly.  Other
    structures use the LMI bound ‖K‖₂ ≤ kmax (conservative).  An 'auto' decay
    is DECAY_FRACTIONS times the radius of the block the axis belongs to (the
    strictest radius of the block's axes).  ``scale`` narrows the 'auto'
    discs and ``lagged`` selects the rules for a model with a rotor time
    constant (:func:`default_regions`).  Returns the regions and the 'auto'
    design (empty if nothing was 'auto').
    """
    groups = structure_groups(structure)
    for name, val in (("decay", decay), ("radius", radius), ("damping", damping)):
        if isinstance(val, str) and val != "auto":
            raise SynthesisError(f"{name}: expected 'auto', None, or numbers, got {val!r}")
    if kmax is not None and (
        isinstance(kmax, bool)
        or not isinstance(kmax, (int, float))
        or not math.isfinite(kmax)
        or kmax <= 0
    ):
        raise SynthesisError(f"kmax: must be a positive number, got {kmax!r}")
    rcap = math.inf
    if kmax is not None and structure == "axis":
        rcap = min(math.sqrt(kmax), kmax / 2.0)
    auto = default_regions(model, loop_rate, rcap, scale, lagged)
    rad: list[float] | None
    if isinstance(radius, str):
        rad = auto["radius"]
    else:
        rad = _per_axis(radius, "radius")
        if math.isfinite(rcap):
            rad = [rcap] * 6 if rad is None else [min(r, rcap) for r in rad]
    dec: list[float] | None
    if isinstance(decay, str):
        base: Sequence[float] = rad if rad is not None else auto["radius"]
        dec = [0.0] * 6
        for _, inp in groups:
            rg = min(base[i] for i in inp)
            for i in inp:
                dec[i] = DECAY_FRACTIONS[i] * rg
    else:
        dec = _per_axis(decay, "decay")
    damp = auto["damping"] if isinstance(damping, str) else _number_or_none(damping, "damping")
    reg = Regions(
        decay=dec,
        radius=rad,
        damping=damp,
        kmax=None if kmax is None else float(kmax),
        kmax_lmi=kmax is not None and structure != "axis",
    )
    reg.validate(groups)
    used_auto = any(isinstance(v, str) for v in (decay, radius, damping))
    return reg, (auto if used_auto else {})
