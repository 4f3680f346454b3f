"""Joint trajectories of the paper's experiments, with analytic q, q̇, q̈.

Each trajectory is a :class:`JointTrajectory`: ``traj(t) -> (q, qd, qdd)``
(arrays of shape ``(n,)`` for a scalar ``t``, ``(len(t), n)`` for an array),
``traj.duration`` (s) and ``traj.n_joints``.  It can be handed to
:meth:`aerman.sim.Plant.step` as the joint reference, which then evaluates it at
every integrator step.

Smooth joins
    Every change of motion is a blend ``q = (1 − s) q_a + s q_b`` between the
    old motion ``a`` and the new one ``b``, with the quintic smoothstep
    ``s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`` over ``τ ∈ [0, 1]`` (``s, ṡ, s̈`` vanish at
    both ends except ``s(1) = 1``), so ``q, q̇, q̈`` are continuous (C²) and a
    blend of two motions inside a box stays inside it.  With ``ramp > 0`` a
    trajectory starts from rest: its motion is blended in from a constant
    pose over the first ``ramp`` seconds.

The experiments (angles in rad)
    :func:`experiment1` (Section IV-B, Table 1 / Fig. 5): joint 1 swings
    ``(π/4) sin(2πt/3)`` (between ±π/4, period 3 s) while joint 2 holds −π/2;
    from ``switch = 25`` s joint 2 swings ``(π/3) sin(π(t − 25) − π/2)``
    (between ±π/3, period 2 s, starting at its lowest point −π/3, the closest
    to −π/2), blended in from −π/2 over ``transition = 1`` s; 50 s.
    During that second q2 stays within [−π/2, π/3].
    :func:`hover_period1`, :func:`hover_period2`, :func:`hover_experiment`
    (Section IV-C, Fig. 9-12): period 1, q1 held at π/3 and q2 swinging
    ``(π/3) sin(πt)``; period 2, q1 swinging ±π/4 with period 3 s and q2 as in
    period 1.  In :func:`hover_experiment` period 2 follows period 1 and q1's
    swing starts at +π/4 (the closest to π/3), blended in from π/3.
    :func:`random_multisine`: a seeded sum of sines per joint, frequencies up
    to 1.5 Hz, scaled so that ``|q_j| ≤ 1.2`` holds for all t (proved by a
    sampled maximum plus a curvature bound, see the function).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

ArrayTriple = tuple[np.ndarray, np.ndarray, np.ndarray]


# ---------------------------------------------------------------------------
# scalar profiles
# ---------------------------------------------------------------------------
class Profile:
    """One joint's motion: ``eval(t) -> (x, ẋ, ẍ)`` on an array ``t``."""

    def eval(self, t: np.ndarray) -> ArrayTriple:  # pragma: no cover - interface
        raise NotImplementedError

    def eval1(self, t: float) -> tuple[float, float, float]:
        """``eval`` for one float ``t`` (the plant's hot path)."""
        x, v, a = self.eval(np.asarray(t, dtype=float))
        return float(x), float(v), float(a)

    def bounds(self) -> tuple[float, float]:  # pragma: no cover - interface
        """An interval that contains the profile for every t."""
        raise NotImplementedError


class Constant(Profile):
    def __init__(self, value: float):
        self.value = float(value)

    def eval(self, t: np.ndarray) -> ArrayTriple:
        z = np.zeros_like(t)
        return z + self.value, z, z.copy()

    def eval1(self, t: float) -> tuple[float, float, float]:
        return self.value, 0.0, 0.0

    def bounds(self) -> tuple[float, float]:
        return self.value, self.value


class Sine(Profile):
    """``center + amplitude sin(2π (t − t0) / period + phase)``."""

    def __init__(
        self, center: float, amplitude: float, period: float, phase: float = 0.0, t0: float = 0.0
    ):
        if not period > 0:
            raise ValueError(f"period: must be positive, got {period!r}")
        self.center, self.amplitude = float(center), float(amplitude)
        self.omega = 2.0 * math.pi / float(period)
        self.phase, self.t0 = float(phase), float(t0)

    def eval(self, t: np.ndarray) -> ArrayTriple:
        arg = self.omega * (t - self.t0) + self.phase
        s, c = np.sin(arg), np.cos(arg)
        a, w = self.amplitude, self.omega
        return self.center + a * s, a * w * c, -a * w * w * s

    def eval1(self, t: float) -> tuple[float, float, float]:
        arg = self.omega * (t - self.t0) + self.phase
        s, c = math.sin(arg), math.cos(arg)
        a, w = self.amplitude, self.omega
        return self.center + a * s, a * w * c, -a * w * w * s

    def bounds(self) -> tuple[float, float]:
        a = abs(self.amplitude)
        return self.center - a, self.center + a


def smoothstep(tau: np.ndarray) -> ArrayTriple:
    """Quintic smoothstep ``s(τ)`` and its first two derivatives in τ, clamped outside [0, 1]."""
    u = np.clip(tau, 0.0, 1.0)
    inside = (tau > 0.0) & (tau < 1.0)
    s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
    ds = np.where(inside, 30.0 * u * u * (1.0 - u) ** 2, 0.0)
    dds = np.where(inside, 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u), 0.0)
    return s, ds, dds


class Blend(Profile):
    """``a`` before ``start``, ``b`` after ``start + length``, C² quintic blend between."""

    def __init__(self, a: Profile, b: Profile, start: float, length: float):
        if not length > 0:
            raise ValueError(f"length: must be positive, got {length!r}")
        self.a, self.b = a, b
        self.start, self.length = float(start), float(length)

    def eval(self, t: np.ndarray) -> ArrayTriple:
        xa, va, aa = self.a.eval(t)
        xb, vb, ab = self.b.eval(t)
        s, ds, dds = smoothstep((t - self.start) / self.length)
        ds = ds / self.length
        dds = dds / (self.length * self.length)
        dx, dv, da = xb - xa, vb - va, ab - aa
        return xa + s * dx, va + s * dv + ds * dx, aa + s * da + 2.0 * ds * dv + dds * dx

    def eval1(self, t: float) -> tuple[float, float, float]:
        u = (t - self.start) / self.length
        if u <= 0.0:
            return self.a.eval1(t)
        if u >= 1.0:
            return self.b.eval1(t)
        xa, va, aa = self.a.eval1(t)
        xb, vb, ab = self.b.eval1(t)
        s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
        ds = 30.0 * u * u * (1.0 - u) ** 2 / self.length
        dds = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (self.length * self.length)
        dx, dv, da = xb - xa, vb - va, ab - aa
        return xa + s * dx, va + s * dv + ds * dx, aa + s * da + 2.0 * ds * dv + dds * dx

    def bounds(self) -> tuple[float, float]:
        la, ha = self.a.bounds()
        lb, hb = self.b.bounds()
        return min(la, lb), max(ha, hb)


class SumOfSines(Profile):
    """``Σ_k A_k sin(2π f_k t + φ_k)`` (centre 0)."""

    def __init__(self, amplitudes: ArrayLike, frequencies: ArrayLike, phases: ArrayLike):
        self.amplitudes = np.asarray(amplitudes, dtype=float)
        self.omegas = 2.0 * math.pi * np.asarray(frequencies, dtype=float)
        self.phases = np.asarray(phases, dtype=float)
        if not (self.amplitudes.shape == self.omegas.shape == self.phases.shape):
            raise ValueError("amplitudes, frequencies, phases: must have the same length")

    def eval(self, t: np.ndarray) -> ArrayTriple:
        t = np.asarray(t, dtype=float)
        arg = t[..., None] * self.omegas + self.phases
        s, c = np.sin(arg), np.cos(arg)
        a, w = self.amplitudes, self.omegas
        return (s * a).sum(-1), (c * (a * w)).sum(-1), -(s * (a * w * w)).sum(-1)

    def bounds(self) -> tuple[float, float]:
        r = float(np.abs(self.amplitudes).sum())
        return -r, r


# ---------------------------------------------------------------------------
# the trajectory object
# ---------------------------------------------------------------------------
class JointTrajectory:
    """A joint trajectory: ``traj(t) -> (q, qd, qdd)``; ``duration``; ``n_joints``."""

    def __init__(
        self, profiles: Sequence[Profile], duration: float, name: str = "", description: str = ""
    ):
        if not profiles:
            raise ValueError("profiles: need at least one joint")
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration: must be a positive number of seconds, got {duration!r}")
        self.profiles = list(profiles)
        self.duration = float(duration)
        self.name = name
        self.description = description

    @property
    def n_joints(self) -> int:
        return len(self.profiles)

    def __call__(self, t: ArrayLike) -> ArrayTriple:
        if isinstance(t, (float, int)) and not isinstance(t, bool):
            tf = float(t)
            if not math.isfinite(tf):
                raise ValueError(f"t: must be finite, got {t!r}")
            out = np.array([p.eval1(tf) for p in self.profiles]).T
            return out[0], out[1], out[2]
        ta = np.asarray(t, dtype=float)
        if not np.all(np.isfinite(ta)):
            raise ValueError(f"t: must be finite, got {t!r}")
        parts = [p.eval(ta) for p in self.profiles]
        q = np.stack([x[0] for x in parts], axis=-1)
        qd = np.stack([x[1] for x in parts], axis=-1)
        qdd = np.stack([x[2] for x in parts], axis=-1)
        return q, qd, qdd

    def sample(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``t, q, qd, qdd`` on ``t = 0, dt, …, duration`` (arrays ``(N,)``, ``(N, n)``)."""
        if not dt > 0:
            raise ValueError(f"dt: must be positive, got {dt!r}")
        t = np.arange(round(self.duration / dt) + 1) * dt
        return (t, *self(t))

    def bounds(self) -> np.ndarray:
        """``(n, 2)``: an interval per joint that contains q for all t."""
        return np.array([p.bounds() for p in self.profiles])

    def __repr__(self) -> str:
        n, dur = self.n_joints, self.duration
        return f"JointTrajectory({self.name!r}, n_joints={n}, duration={dur:g} s)"


def _ramped(motion: Profile, rest: float, ramp: float) -> Profile:
    if ramp < 0 or not math.isfinite(ramp):
        raise ValueError(f"ramp: must be a non-negative number of seconds, got {ramp!r}")
    return motion if ramp == 0 else Blend(Constant(rest), motion, 0.0, ramp)


def _positive(name: str, x: float) -> float:
    if not (isinstance(x, (int, float)) and math.isfinite(x) and x > 0):
        raise ValueError(f"{name}: must be a positive number, got {x!r}")
    return float(x)


# ---------------------------------------------------------------------------
# the experiments
# ---------------------------------------------------------------------------
def experiment1(
    duration: float = 50.0, switch: float = 25.0, transition: float = 1.0, ramp: float = 1.0
) -> JointTrajectory:
    """Experiment 1 (Table 1, Fig. 5): see the module docstring.

    ``ramp``: joint 1's swing is blended in from rest at 0 over the first
    ``ramp`` s (0: it swings from t = 0 at full speed).
    """
    duration = _positive("duration", duration)
    transition = _positive("transition", transition)
    if not (0 <= switch < duration):
        raise ValueError(f"switch: must lie in [0, duration), got {switch!r}")
    q1 = _ramped(Sine(0.0, math.pi / 4, 3.0), 0.0, ramp)
    swing2 = Sine(0.0, math.pi / 3, 2.0, phase=-math.pi / 2, t0=switch)
    q2 = Blend(Constant(-math.pi / 2), swing2, switch, transition)
    return JointTrajectory(
        [q1, q2],
        duration,
        "experiment1",
        f"q1 = (π/4) sin(2πt/3); q2 = −π/2 until {switch:g} s, "
        f"then (π/3) sin(π(t−{switch:g}) − π/2) blended in over {transition:g} s; {duration:g} s",
    )


def _joints(name: str, n_joints: int) -> int:
    if isinstance(n_joints, bool) or not isinstance(n_joints, int) or n_joints < 1:
        raise ValueError(f"{name}: must be a positive integer, got {n_joints!r}")
    return n_joints


def _hover_arm(
    q1: Profile, q2: Profile, n_joints: int, duration: float, name: str, what: str
) -> JointTrajectory:
    """The hover experiment's two joint motions on an arm of ``n_joints``:
    joints 1 and 2 as the paper; a one-joint arm moves its joint as the
    paper's q2 (the swinging joint); joints 3..n are held at 0 rad."""
    n = _joints("n_joints", n_joints)
    if n == 1:
        return JointTrajectory([q2], duration, name, what.split("; ", 1)[1].replace("q2", "q1"))
    held = [Constant(0.0) for _ in range(n - 2)]
    extra = f"; q3..q{n} = 0" if n > 2 else ""
    return JointTrajectory([q1, q2, *held], duration, name, what + extra)


def hover_period1(duration: float = 20.0, ramp: float = 1.0, n_joints: int = 2) -> JointTrajectory:
    """Hover period 1: q1 held at π/3, q2 = (π/3) sin(πt) (blended in from 0 over ``ramp``).

    Other arms (``n_joints``): joints past the second held at 0 rad; a
    one-joint arm swings q1 = (π/3) sin(πt)."""
    duration = _positive("duration", duration)
    q1 = Constant(math.pi / 3)
    q2 = _ramped(Sine(0.0, math.pi / 3, 2.0), 0.0, ramp)
    what = f"q1 = π/3; q2 = (π/3) sin(πt); {duration:g} s"
    return _hover_arm(q1, q2, n_joints, duration, "hover_period1", what)


def hover_period2(duration: float = 20.0, ramp: float = 1.0, n_joints: int = 2) -> JointTrajectory:
    """Hover period 2 alone: q1 = (π/4) sin(2πt/3), q2 = (π/3) sin(πt), both blended in from 0.

    Other arms (``n_joints``): joints past the second held at 0 rad; a
    one-joint arm swings q1 = (π/3) sin(πt) (its period 1 and 2 are alike)."""
    duration = _positive("duration", duration)
    q1 = _ramped(Sine(0.0, math.pi / 4, 3.0), 0.0, ramp)
    q2 = _ramped(Sine(0.0, math.pi / 3, 2.0), 0.0, ramp)
    what = f"q1 = (π/4) sin(2πt/3); q2 = (π/3) sin(πt); {duration:g} s"
    return _hover_arm(q1, q2, n_joints, duration, "hover_period2", what)


def hover_experiment(
    period1: float = 20.0, period2: float = 20.0, transition: float = 1.0, ramp: float = 1.0
) -> JointTrajectory:
    """Period 1 for ``period1`` s, then period 2 for ``period2`` s.

    q2 swings ``(π/3) sin(πt)`` throughout (blended in from 0 over ``ramp``);
    q1 holds π/3, then from ``period1`` swings ``(π/4) cos(2π(t − period1)/3)``,
    blended in from π/3 over ``transition`` s.
    """
    period1 = _positive("period1", period1)
    period2 = _positive("period2", period2)
    transition = _positive("transition", transition)
    swing1 = Sine(0.0, math.pi / 4, 3.0, phase=math.pi / 2, t0=period1)
    q1 = Blend(Constant(math.pi / 3), swing1, period1, transition)
    q2 = _ramped(Sine(0.0, math.pi / 3, 2.0), 0.0, ramp)
    return JointTrajectory(
        [q1, q2],
        period1 + period2,
        "hover_experiment",
        f"period 1 (0-{period1:g} s): q1 = π/3, q2 = (π/3) sin(πt); period 2 "
        f"({period1:g}-{period1 + period2:g} s): q1 = (π/4) cos(2π(t−{period1:g})/3) "
        f"blended in over {transition:g} s",
    )


def random_multisine(
    duration: float = 30.0,
    n_joints: int = 2,
    seed: int = 0,
    max_frequency: float = 1.5,
    min_frequency: float = 0.1,
    amplitude: float = 1.2,
    components: int = 6,
    ramp: float = 1.0,
) -> JointTrajectory:
    """A seeded random multisine per joint (the fast arm motion of the disturbance experiment).

    Each joint: ``components`` sines with frequencies uniform in
    ``[min_frequency, max_frequency]`` Hz, phases uniform, relative amplitudes
    uniform in [0.5, 1]; the sum is scaled so that ``|q_j(t)| ≤ amplitude`` for
    every t in [0, duration]: with ``S`` the unscaled sum sampled every δ = 1 ms,
    ``max|S| ≤ max_i |S(t_i)| + max|S̈| δ² / 8`` (at an interior maximum
    ``Ṡ = 0`` and a sample lies within δ/2), and ``max|S̈| ≤ Σ A_k ω_k²``.
    The motion is blended in from rest at 0 over ``ramp`` s, which keeps the bound.
    """
    duration = _positive("duration", duration)
    if isinstance(n_joints, bool) or not isinstance(n_joints, int) or n_joints < 1:
        raise ValueError(f"n_joints: must be a positive integer, got {n_joints!r}")
    if isinstance(components, bool) or not isinstance(components, int) or components < 1:
        raise ValueError(f"components: must be a positive integer, got {components!r}")
    max_frequency = _positive("max_frequency", max_frequency)
    min_frequency = _positive("min_frequency", min_frequency)
    if min_frequency > max_frequency:
        raise ValueError(f"min_frequency: {min_frequency} exceeds max_frequency {max_frequency}")
    amplitude = _positive("amplitude", amplitude)
    rng = np.random.default_rng(seed)
    delta = 1e-3
    t = np.arange(math.ceil(duration / delta) + 1) * delta
    t[-1] = min(t[-1], duration)
    profiles: list[Profile] = []
    for _ in range(n_joints):
        f = rng.uniform(min_frequency, max_frequency, components)
        ph = rng.uniform(0.0, 2.0 * math.pi, components)
        a = rng.uniform(0.5, 1.0, components)
        raw = SumOfSines(a, f, ph)
        w = 2.0 * math.pi * f
        peak = float(np.abs(raw.eval(t)[0]).max()) + float((a * w * w).sum()) * delta**2 / 8.0
        profiles.append(_ramped(SumOfSines(a * (amplitude / peak), f, ph), 0.0, ramp))
    return JointTrajectory(
        profiles,
        duration,
        "random_multisine",
        f"seed {seed}: {components} sines per joint, {min_frequency:g}-{max_frequency:g} Hz, "
        f"|q| <= {amplitude:g} rad; {duration:g} s",
    )


__all__ = [
    "Blend",
    "Constant",
    "JointTrajectory",
    "Profile",
    "Sine",
    "SumOfSines",
    "experiment1",
    "hover_experiment",
    "hover_period1",
    "hover_period2",
    "random_multisine",
    "smoothstep",
]
