//! The solvers of the saturated allocation: the null space of the
//! effectiveness matrix, and a bounded-variable simplex over the box of
//! squared speeds cut by k ≤ 3 equalities with a fixed step budget
//! ([`MAX_LP_STEPS`]). [`Stages`] runs the three prioritised stages on one
//! tableau: each stage adds the equality the one before fixed (warm start)
//! and searches only toward its demand, stopping on the edge that meets it.
//!
//! Worst case: at most [`MAX_LP_STEPS`] pivots or bound flips per stage
//! (its phase 1, if any, and its search together), each `O(k (n + k))`
//! for n ≤ `MAX_ROTORS` rotors; the saturated allocation does three
//! stages, so its cost is bounded by a constant whatever the demand.
//! Tolerance: the simplex stops at a vertex whose reduced costs are within
//! `LP_TOL` (`1024 ε` of the scaled problem, ε = `Real::EPSILON`) of
//! optimal, so the value is the exact optimum up to rounding;
//! `tests/test_allocation.py` checks the delivered wrench against the
//! prioritised optimum of `scipy.optimize.linprog` within `1e-12` of each
//! axis' full scale in f64.
//!
//! Over 400 lines: the tableau, its pivots and the staged driver belong
//! together (one tableau type, linked once); the tests are in `lp_tests.rs`.

use super::{dot, RotorVec, MAX_ROTORS};
use crate::{math, Real};
use nalgebra::SMatrix;

/// Step budget (pivots plus bound flips) of one stage of [`Stages`] (its
/// phase 1 and its search), and of the tests' full range (phase 1, the
/// maximum, then the minimum). The largest counts seen over the
/// adversarial problems of the tests (`allocation::lp` tests: stage rows
/// and random rows, degenerate and infeasible right-hand sides, 8
/// variables) are 12 per stage (6,000 three-stage chains) and 23 per full
/// range (90,000 problems); the budget keeps 17 spare over the larger. When it is spent the range is marked `capped`: its
/// points are the best feasible vertices found so far (still within the
/// limits and meeting the equalities), or `None` when phase 1 found none.
pub const MAX_LP_STEPS: u32 = 40;

/// Pivot, feasibility and optimality tolerance on the scaled problem
/// (variables in [0, 1], rows of unit largest coefficient).
const LP_TOL: Real = 1024.0 * Real::EPSILON;

/// An orthonormal basis of the null space of `mix` over the healthy
/// rotors (bit i of `health`), at most 4 vectors, and their number:
/// Gram-Schmidt of the healthy rotors' unit vectors against the
/// orthonormalised rows, taking them in order of their residuals.
pub(super) fn null_space(
    mix: &SMatrix<Real, 4, MAX_ROTORS>,
    health: u32,
) -> (SMatrix<Real, MAX_ROTORS, 4>, usize) {
    let norm = |v: &RotorVec| math::sqrt(dot(v, v));
    let mut basis: [RotorVec; MAX_ROTORS] = [RotorVec::zeros(); MAX_ROTORS];
    let mut nb = 0usize;
    let push = |v: RotorVec, basis: &mut [RotorVec; MAX_ROTORS], nb: &mut usize| {
        let mut w = v;
        for b in basis.iter().take(*nb) {
            w -= b * dot(b, &w);
        }
        let n = norm(&w);
        if n > crate::tol::RESIDUAL * norm(&v).max(Real::MIN_POSITIVE) {
            if let Some(slot) = basis.get_mut(*nb) {
                *slot = w / n;
                *nb += 1;
            }
            true
        } else {
            false
        }
    };
    for row in mix.row_iter() {
        push(row.transpose(), &mut basis, &mut nb);
    }
    let rows = nb;
    let healthy = |i: usize| (health >> i) & 1 == 1;
    let wanted = (0..MAX_ROTORS)
        .filter(|i| healthy(*i))
        .count()
        .saturating_sub(rows);
    let mut out = SMatrix::<Real, MAX_ROTORS, 4>::zeros();
    let mut found = 0usize;
    // Try the healthy unit vectors in order of their residual after the rows.
    let mut order: [(Real, usize); MAX_ROTORS] = [(0.0, 0); MAX_ROTORS];
    for (i, o) in order.iter_mut().enumerate() {
        let mut e = RotorVec::zeros();
        if let Some(v) = e.get_mut(i) {
            *v = 1.0;
        }
        let mut w = e;
        for b in basis.iter().take(rows) {
            w -= b * dot(b, &w);
        }
        *o = (if healthy(i) { norm(&w) } else { -1.0 }, i);
    }
    order.sort_unstable_by(|a, b| b.0.total_cmp(&a.0));
    for &(r, i) in order.iter() {
        if found == wanted.min(4) || r < 0.0 {
            break;
        }
        let mut e = RotorVec::zeros();
        if let Some(v) = e.get_mut(i) {
            *v = 1.0;
        }
        let before = nb;
        if push(e, &mut basis, &mut nb) {
            if let Some(b) = basis.get(before) {
                out.column_mut(found).copy_from(b);
            }
            found += 1;
        }
    }
    (out, found)
}

/// Smallest and largest value of a linear functional over a polytope, with
/// the squared-speed vectors that attain them (the tests' oracle of the
/// simplex; the allocation uses [`Stages`]).
#[cfg(test)]
#[derive(Debug, Clone, Copy)]
pub(super) struct LpRange {
    pub(super) min: Real,
    pub(super) u_min: RotorVec,
    pub(super) max: Real,
    pub(super) u_max: RotorVec,
    /// Simplex steps taken (pivots and bound flips).
    pub(super) steps: u32,
    /// The step budget ran out: `min`/`max` are the best found, not optimal.
    pub(super) capped: bool,
}

/// Most equalities of a range (roll and pitch torque, thrust).
pub(super) const MAX_ROWS: usize = 3;
/// Columns of the tableau: the rotor variables and up to three artificials.
const NV: usize = MAX_ROTORS + MAX_ROWS;

/// Bounded-variable simplex tableau `B⁻¹ [A | I]` of `{A y = r, 0 ≤ y ≤ 1}`
/// (`y` the squared speeds scaled to the box), its first `k` ≤ 3 rows used.
/// One type for every row count, not one per count: the solver is the
/// largest code of the saturated path, and firmware links it once.
struct Tableau {
    t: [[Real; NV]; MAX_ROWS],
    xb: [Real; MAX_ROWS],
    basis: [usize; MAX_ROWS],
    /// Rows in use; the others are never read.
    k: usize,
    /// Pricing sign of each column: 0 when basic, −1 when nonbasic at its
    /// upper bound, 1 at its lower bound (the rate of an entering column is
    /// `sense_j d_j`, its direction `sense_j`).
    sense: [Real; NV],
    upper: [bool; NV],
    /// Upper bound of the artificials: unbounded in phase 1, 0 after.
    art_hi: Real,
    /// After [`Phase::Reached`]: the entering column and its scaled value
    /// (the basic values moved along the edge, not pivoted).
    edge: Option<(usize, Real)>,
}

/// Outcome of one simplex phase.
#[derive(PartialEq)]
enum Phase {
    Optimal,
    Capped,
    /// The objective reached the phase's `stop` value along an edge: the
    /// tableau is the vertex the edge left, the point is in `Tableau::edge`.
    Reached,
}

impl Tableau {
    fn bounds(&self, v: usize) -> (Real, Real) {
        if v < MAX_ROTORS {
            (0.0, 1.0)
        } else {
            (0.0, self.art_hi)
        }
    }

    /// Maximise `cost · y` from the current basic feasible solution, with at
    /// most `budget − *steps` more steps, stopping on the edge where
    /// `cost · y` reaches `stop` ([`Phase::Reached`]; `∞` never stops).
    /// Artificials never re-enter.
    fn maximise(&mut self, cost: &[Real; NV], steps: &mut u32, budget: u32, stop: Real) -> Phase {
        let cmax = cost.iter().fold(0.0, |m: Real, c| m.max(math::abs(*c)));
        let dtol = LP_TOL * cmax.max(1.0);
        // Reduced costs d_j = cost_j − Σ_i cost_basis(i) t_ij, updated by
        // each pivot (a bound flip leaves them unchanged).
        let k = self.k;
        let mut d = *cost;
        for (row, &bv) in self.t.iter().zip(self.basis.iter()).take(k) {
            let cb = cost.get(bv).copied().unwrap_or(0.0);
            if cb != 0.0 {
                for (dj, tj) in d.iter_mut().zip(row.iter()) {
                    *dj -= cb * tj;
                }
            }
        }
        let mut z: Real = self
            .scaled()
            .iter()
            .zip(cost.iter())
            .fold(0.0, |s, (y, c)| s + y * c);
        let mut bland = false;
        loop {
            // Pricing: Dantzig (largest improvement rate), Bland's smallest
            // index after a degenerate step (no cycling).
            // A basic column's rate is ±0 and never above `dtol` > 0; so
            // are those of the rotors with no coefficient and no cost (their
            // tableau columns and reduced costs stay ±0).
            let (dr, sr) = (d.split_at(MAX_ROTORS).0, self.sense.split_at(MAX_ROTORS).0);
            let mut enter = NV;
            let mut best = dtol;
            for (j, (&dj, &sj)) in dr.iter().zip(sr.iter()).enumerate() {
                let rate = sj * dj;
                if rate > best {
                    enter = j;
                    best = rate;
                    if bland {
                        break;
                    }
                }
            }
            let (j, dir) = match sr.get(enter) {
                Some(&dir) => (enter, dir),
                None => return Phase::Optimal,
            };
            // The objective's rate along the edge (`best` is `dtol` under Bland).
            let rate = dir * d.get(j).copied().unwrap_or(0.0);
            if *steps >= budget {
                return Phase::Capped;
            }
            *steps += 1;
            // Ratio test: the entering variable's own range, or the first
            // basic variable to reach a bound.
            let mut step: Real = 1.0;
            let mut leave: Option<(usize, bool)> = None;
            for (i, (row, (&x, &bv))) in self
                .t
                .iter()
                .zip(self.xb.iter().zip(self.basis.iter()))
                .take(k)
                .enumerate()
            {
                let alpha = dir * row.get(j).copied().unwrap_or(0.0);
                let (lb, ub) = self.bounds(bv);
                let (lim, to_upper) = if alpha > LP_TOL {
                    ((x - lb) / alpha, false)
                } else if alpha < -LP_TOL && ub.is_finite() {
                    ((ub - x) / -alpha, true)
                } else {
                    continue;
                };
                let lim = lim.max(0.0);
                if lim < step {
                    step = lim;
                    leave = Some((i, to_upper));
                }
            }
            bland = step <= LP_TOL;
            let was_upper = self.upper.get(j).copied().unwrap_or(false);
            // The objective rises by `rate` per unit of the step; stop on the
            // edge where it reaches `stop` (no pivot: the edge's point).
            if z + rate * step >= stop {
                let theta = ((stop - z) / rate).clamp(0.0, step);
                for (row, x) in self.t.iter().zip(self.xb.iter_mut()).take(k) {
                    *x -= dir * row.get(j).copied().unwrap_or(0.0) * theta;
                }
                self.edge = Some((j, if was_upper { 1.0 } else { 0.0 } + dir * theta));
                return Phase::Reached;
            }
            z += rate * step;
            for (row, x) in self.t.iter().zip(self.xb.iter_mut()).take(k) {
                *x -= dir * row.get(j).copied().unwrap_or(0.0) * step;
            }
            let Some((r, to_upper)) = leave else {
                if let Some(u) = self.upper.get_mut(j) {
                    *u = !was_upper;
                }
                if let Some(s) = self.sense.get_mut(j) {
                    *s = -dir;
                }
                continue;
            };
            let entering = if was_upper { 1.0 } else { 0.0 } + dir * step;
            let old = self.basis.get(r).copied().unwrap_or(0);
            if let Some(s) = self.sense.get_mut(old) {
                *s = if to_upper { -1.0 } else { 1.0 };
            }
            if let Some(u) = self.upper.get_mut(old) {
                *u = to_upper;
            }
            if let Some(s) = self.sense.get_mut(j) {
                *s = 0.0;
            }
            if let Some(b) = self.basis.get_mut(r) {
                *b = j;
            }
            if let Some(x) = self.xb.get_mut(r) {
                *x = entering;
            }
            self.pivot(r, j, &mut d);
        }
    }

    /// Pivot on row `r`, column `j`: the row divided by its entry, then the
    /// reduced costs `d` and the other rows in use against it. On a basic
    /// column's own row (entry 1, zero in the other old rows) it only
    /// eliminates that column from a row added after.
    fn pivot(&mut self, r: usize, j: usize, d: &mut [Real; NV]) {
        let k = self.k;
        let Some((head, tail)) = self.t.split_at_mut_checked(r) else {
            return;
        };
        let Some((prow, rest)) = tail.split_first_mut() else {
            return;
        };
        let p = prow.get(j).copied().unwrap_or(1.0);
        for v in prow.iter_mut() {
            *v /= p;
        }
        let dj = d.get(j).copied().unwrap_or(0.0);
        for (dk, pk) in d.iter_mut().zip(prow.iter()) {
            *dk -= dj * pk;
        }
        let below = k.saturating_sub(r + 1);
        for row in head.iter_mut().chain(rest.iter_mut().take(below)) {
            let f = row.get(j).copied().unwrap_or(0.0);
            if f != 0.0 {
                for (v, pv) in row.iter_mut().zip(prow.iter()) {
                    *v -= f * pv;
                }
            }
        }
    }

    /// The scaled rotor variables of the current vertex (or edge point,
    /// [`Tableau::edge`]), every rotor column in one pass: a basic
    /// variable's value (the first basis entry naming it), else its upper
    /// bound when at it, else 0.
    fn scaled(&self) -> [Real; MAX_ROTORS] {
        let mut y = [0.0; MAX_ROTORS];
        // A rotor's upper bound is 1.
        for (yj, &up) in y.iter_mut().zip(self.upper.iter()) {
            if up {
                *yj = 1.0;
            }
        }
        for (&bv, &x) in self.basis.iter().zip(self.xb.iter()).take(self.k).rev() {
            if let Some(yj) = y.get_mut(bv) {
                *yj = x;
            }
        }
        if let Some((j, v)) = self.edge {
            if let Some(yj) = y.get_mut(j) {
                *yj = v;
            }
        }
        y
    }

    /// The squared speeds of [`Tableau::scaled`].
    fn point(&self, lo: Real, span: Real, hi: Real) -> RotorVec {
        let y = self.scaled();
        RotorVec::from_fn(|j, _| {
            let v = y.get(j).copied().unwrap_or(0.0);
            math::clamp(lo + span * v, lo, hi)
        })
    }
}

/// The range of `c·u` over `{u : a u = b, lo ≤ u ≤ hi}` (`a` the rows of
/// the equalities, at most [`MAX_ROWS`]; `b` their right-hand sides) within
/// `budget` simplex steps; `None` when the set is empty (or phase 1 ran out
/// of steps before finding a point).
#[cfg(test)]
pub(super) fn lp_range(
    a: &[RotorVec],
    b: &[Real],
    c: &RotorVec,
    lo: Real,
    hi: Real,
    budget: u32,
) -> Option<LpRange> {
    let span = (hi - lo).max(0.0);
    let mut tab = Tableau::new(a, b, c, lo, hi);
    let mut steps = 0u32;
    if !tab.phase1(&mut steps, budget) {
        return None;
    }
    let mut cost = scaled_cost(c, span);
    let p_max = tab.maximise(&cost, &mut steps, budget, Real::INFINITY);
    let u_max = tab.point(lo, span, hi);
    for v in cost.iter_mut() {
        *v = -*v;
    }
    let p_min = tab.maximise(&cost, &mut steps, budget, Real::INFINITY);
    let u_min = tab.point(lo, span, hi);
    Some(LpRange {
        min: dot(c, &u_min),
        u_min,
        max: dot(c, &u_max),
        u_max,
        steps,
        capped: p_max == Phase::Capped || p_min == Phase::Capped,
    })
}

/// `c` per scaled variable (`c_j span`), the artificials 0.
fn scaled_cost(c: &RotorVec, span: Real) -> [Real; NV] {
    let mut cost = [0.0; NV];
    for (v, cj) in cost.iter_mut().zip(c.iter()) {
        *v = cj * span;
    }
    cost
}

impl Tableau {
    /// The tableau of `{a u = b, lo ≤ u ≤ lo + span}` at the vertex where
    /// every variable is at the bound the maximum of `c·u` prefers, the
    /// artificials basic (phase 1 then ends near the maximiser).
    fn new(a: &[RotorVec], b: &[Real], c: &RotorVec, lo: Real, hi: Real) -> Self {
        let span = (hi - lo).max(0.0);
        let mut tab = Tableau {
            t: [[0.0; NV]; MAX_ROWS],
            xb: [0.0; MAX_ROWS],
            basis: [NV; MAX_ROWS],
            k: 0,
            // Artificials are never priced.
            sense: [0.0; NV],
            upper: [false; NV],
            art_hi: Real::INFINITY,
            edge: None,
        };
        for ((up, s), cj) in tab.upper.iter_mut().zip(tab.sense.iter_mut()).zip(c.iter()) {
            *up = *cj > 0.0;
            *s = if *up { -1.0 } else { 1.0 };
        }
        for (ar, br) in a.iter().zip(b.iter()) {
            // At a vertex with room left: never `None`.
            let _ = tab.add_row(ar, lo, span, hi, *br);
        }
        tab
    }

    /// Phase 1: maximise −Σ artificials; whether it found a point of the
    /// set (within `LP_TOL` per row) inside the budget. The artificials are
    /// held at 0 after.
    fn phase1(&mut self, steps: &mut u32, budget: u32) -> bool {
        let k = self.k;
        self.art_hi = Real::INFINITY;
        let mut cost = [0.0; NV];
        for v in cost.iter_mut().skip(MAX_ROTORS).take(k) {
            *v = -1.0;
        }
        let p1 = self.maximise(&cost, steps, budget, Real::INFINITY);
        let infeas: Real = self
            .xb
            .iter()
            .zip(self.basis.iter())
            .take(k)
            .filter(|(_, &bv)| bv >= MAX_ROTORS)
            .map(|(x, _)| *x)
            .sum();
        self.art_hi = 0.0;
        p1 != Phase::Capped && infeas <= LP_TOL * (1.0 + k as Real)
    }

    /// Add the equality `c·u = value` as row `k` of the tableau (scaled
    /// by its largest coefficient, oriented so that its artificial starts
    /// at the residual `|res|` of the current point), the other rows'
    /// basic columns eliminated. On an edge ([`Tableau::edge`], `value`
    /// the edge point's) the entering column then becomes the row's basic
    /// variable: a basis of the point at once. Returns the artificial's
    /// value (0 on an edge); `None` when no row is left, or on an edge
    /// whose pivot vanishes or whose residual exceeds `LP_TOL`.
    fn add_row(
        &mut self,
        c: &RotorVec,
        lo: Real,
        span: Real,
        hi: Real,
        value: Real,
    ) -> Option<Real> {
        let k = self.k;
        let scale = c.iter().fold(0.0, |m: Real, v| m.max(math::abs(*v * span)));
        let scale = if scale > 0.0 { scale } else { 1.0 };
        let res = (value - dot(c, &self.point(lo, span, hi))) / scale;
        let sign = if res < 0.0 { -1.0 } else { 1.0 };
        let row = self.t.get_mut(k)?;
        for (v, cj) in row.iter_mut().zip(c.iter()) {
            *v = sign * cj * span / scale;
        }
        if let Some(v) = row.get_mut(MAX_ROTORS + k) {
            *v = 1.0;
        }
        *self.basis.get_mut(k)? = MAX_ROTORS + k;
        *self.xb.get_mut(k)? = sign * res;
        self.k = k + 1;
        let mut d = [0.0; NV];
        for i in 0..k {
            let bv = self.basis.get(i).copied().unwrap_or(NV);
            self.pivot(i, bv, &mut d);
        }
        let Some((j, v)) = self.edge.take() else {
            return Some(sign * res);
        };
        let p = self.t.get(k)?.get(j).copied().unwrap_or(0.0);
        if math::abs(p) <= LP_TOL || math::abs(res) > LP_TOL {
            return None;
        }
        self.pivot(k, j, &mut d);
        *self.basis.get_mut(k)? = j;
        *self.xb.get_mut(k)? = v;
        if let Some(s) = self.sense.get_mut(j) {
            *s = 0.0;
        }
        Some(0.0)
    }
}

/// The prioritised stages' simplex: one tableau over the rotors' box,
/// each stage adding the equality the stage before fixed (a warm start:
/// the stage starts at the point the last one ended on, with no phase 1
/// when that point is on an edge). Steps are counted per stage, each
/// within [`MAX_LP_STEPS`].
pub(super) struct Stages {
    tab: Tableau,
    lo: Real,
    span: Real,
    hi: Real,
    steps: u32,
}

impl Stages {
    /// The set `{a u = b, lo ≤ u ≤ hi}` after phase 1, its start at the
    /// bounds `c`'s maximum prefers; `None` when empty or when phase 1
    /// spent the budget.
    pub(super) fn new(
        a: &[RotorVec],
        b: &[Real],
        c: &RotorVec,
        lo: Real,
        hi: Real,
    ) -> Option<Self> {
        let span = (hi - lo).max(0.0);
        let mut st = Stages {
            tab: Tableau::new(a, b, c, lo, hi),
            lo,
            span,
            hi,
            steps: 0,
        };
        st.tab.phase1(&mut st.steps, MAX_LP_STEPS).then_some(st)
    }

    /// The value of `c·u` nearest `target` over the set (`target` clamped
    /// to the range of `c·u`), a point of the set with that value, and
    /// whether the stage's budget ran out (then the value is the best
    /// reached). From the current point only the side of `target` is
    /// searched, stopping on the edge where `c·u` reaches it.
    pub(super) fn clamp(&mut self, c: &RotorVec, target: Real) -> (Real, RotorVec, bool) {
        let (lo, span, hi) = (self.lo, self.span, self.hi);
        // Up to `target` (maximise) or down to it (maximise −c·u); with
        // c·u = Σ c_j lo + span c·y, the scaled objective's stop.
        let sign = if dot(c, &self.tab.point(lo, span, hi)) <= target {
            1.0
        } else {
            -1.0
        };
        let cost = scaled_cost(c, sign * span);
        let stop = sign * (target - dot(c, &RotorVec::repeat(lo)));
        let phase = self
            .tab
            .maximise(&cost, &mut self.steps, MAX_LP_STEPS, stop);
        let u = self.tab.point(lo, span, hi);
        let value = if phase == Phase::Reached {
            target
        } else {
            dot(c, &u)
        };
        (value, u, phase == Phase::Capped)
    }

    /// Add the equality `c·u = value` (`value` attained by the current
    /// point, [`Stages::clamp`]) and start the next stage: its step count
    /// from 0, phase 1 only when the point is a vertex off the equality by
    /// more than `LP_TOL`. `None` when the set is empty, phase 1 spent the
    /// budget, or the warm start failed (an edge whose pivot vanished or
    /// whose residual exceeds `LP_TOL`: never seen in the tests).
    pub(super) fn fix(&mut self, c: &RotorVec, value: Real) -> Option<()> {
        self.steps = 0;
        let res = self.tab.add_row(c, self.lo, self.span, self.hi, value)?;
        (res <= LP_TOL || self.tab.phase1(&mut self.steps, MAX_LP_STEPS)).then_some(())
    }
}

#[cfg(test)]
#[path = "lp_tests.rs"]
mod tests;
