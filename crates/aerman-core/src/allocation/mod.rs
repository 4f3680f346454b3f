//! Rotor allocation (eq22 generalised to any geometry): rotor speeds ↔
//! thrust and body torque, with rotor limits, failed rotors and a fixed
//! desaturation order.
//!
//! Rotor i at `p_i` (Σ_B, m) with unit thrust axis `a_i`, spin `s_i` and
//! coefficients `c_T,i`, `c_τ,i` gives the force `c_T,i ω_i² a_i` and the
//! torque `c_T,i ω_i² p_i × a_i − s_i c_τ,i ω_i² a_i` about O
//! (`docs/platforms.md#rotors`); `F_t` is the thrust along `−z_B`. For the
//! eq22 hexarotor (`a_i = −z_B`, `docs/derivations.md#eq22`) this is
//! `F_t = Σ f_i`, `τx = −Σ y_i f_i`, `τy = Σ x_i f_i`, `τz = Σ s_i c_τ ω_i²`,
//! with the layout
//!
//! | rotor | x | y | s |
//! |---|---|---|---|
//! | 1 | 0 | +d | −1 |
//! | 2 | 0 | −d | +1 |
//! | 3 | +√3/2 d | −d/2 | −1 |
//! | 4 | −√3/2 d | +d/2 | +1 |
//! | 5 | +√3/2 d | +d/2 | +1 |
//! | 6 | −√3/2 d | −d/2 | −1 |
//!
//! Desaturation order when the demand cannot be met within
//! `[min_speed², max_speed²]`, exact over the whole box of squared speeds:
//! 1. roll and pitch torque: the demanded vector if any rotor setting gives
//!    it, else the largest fraction of it in the same direction;
//! 2. thrust: the feasible value nearest the demand, given 1;
//! 3. yaw torque (last: a multirotor's yaw authority is small): the
//!    feasible value nearest the demand, given 1 and 2.
//!
//! The common case costs one minimum-norm solution: when it fits the limits
//! it delivers everything and is returned. Otherwise each stage is a small
//! linear program over the squared speeds (k ≤ 3 equalities), solved by a
//! bounded-variable simplex with a fixed step budget (`lp::MAX_LP_STEPS`
//! per stage; [`Allocator::allocate_bounded`] says when it ran out), then
//! the least-norm point of the last stage's set.
//!
//! Failed rotors ([`Allocator::with_health`]) have a zero column: they are
//! commanded `min_speed` and never counted. An axis whose effectiveness row
//! does not rise the rank over the healthy rotors is lost ([`lost`]); then
//! no matrix is inverted and only the linear programs run.
//!
//! This module is over 400 lines because it holds the geometry, the fast
//! path and the prioritised stages; the solvers are in `lp.rs`, the rank
//! test and the minimum-norm stages in `lost.rs`.

mod fast;
pub mod lost;
mod lp;

use crate::math;
use crate::model::{Rotor, RotorParams};
use crate::{Real, Vec3};
use lp::{null_space, Stages};
use nalgebra::{SMatrix, SVector};

/// Largest number of rotors a model holds (compile time; the fixed size of
/// every rotor array).
pub const MAX_ROTORS: usize = 8;
/// The length of the rotor arrays, [`MAX_ROTORS`] (the model's count is
/// [`RotorParams::count`]; slots past it are zero).
pub const N_ROTORS: usize = MAX_ROTORS;
/// Rotor speeds (rad/s) or squared speeds, rotor order; slots past the
/// model's count are zero.
pub type RotorVec = SVector<Real, MAX_ROTORS>;

// The f64 digits; the f32 build rounds them.
#[allow(clippy::excessive_precision)]
const S3: Real = 0.866_025_403_784_438_6; // √3/2
/// `(x_i/d, y_i/d, s_i)` per rotor.
const LAYOUT: [(Real, Real, Real); 6] = [
    (0.0, 1.0, -1.0),
    (0.0, -1.0, 1.0),
    (S3, -0.5, -1.0),
    (-S3, 0.5, 1.0),
    (S3, 0.5, 1.0),
    (-S3, -0.5, -1.0),
];

/// eq22 layout for rotor distance `d` (m): per rotor `[x_i, y_i, s_i]`,
/// position in Σ_B (m) and the sign of its reaction (yaw) torque. The one
/// source of the layout: `RotorParams::resolved` builds the default
/// geometry from it.
pub fn rotor_layout(d: Real) -> [[Real; 3]; 6] {
    LAYOUT.map(|(x, y, s)| [x * d, y * d, s])
}

/// Sequential dot product (the order of a plain loop, for every length);
/// out of line, as [`affine`].
#[inline(never)]
pub(crate) fn dot(a: &RotorVec, b: &RotorVec) -> Real {
    a.iter().zip(b.iter()).fold(0.0, |s, (x, y)| s + x * y)
}

/// One rotor's effectiveness column `[F_t; τ]` per squared speed
/// (module docs): thrust along `−z_B` (N), torque about O (N m, Σ_B).
pub fn effectiveness_column(r: &Rotor, thrust_coeff: Real, torque_coeff: Real) -> [Real; 4] {
    let (p, a) = (&r.position_b, &r.axis_b);
    let pxa = [
        p.y * a.z - p.z * a.y,
        p.z * a.x - p.x * a.z,
        p.x * a.y - p.y * a.x,
    ];
    let k = r.spin * torque_coeff;
    [
        -a.z * thrust_coeff,
        thrust_coeff * pxa[0] - k * a.x,
        thrust_coeff * pxa[1] - k * a.y,
        thrust_coeff * pxa[2] - k * a.z,
    ]
}

/// The effectiveness matrix of all rotors (columns past the count zero)
/// and the count.
pub fn effectiveness(r: &RotorParams) -> (SMatrix<Real, 4, MAX_ROTORS>, usize) {
    let g = r.resolved();
    let mut mix = SMatrix::<Real, 4, MAX_ROTORS>::zeros();
    for (rotor, mut c) in g.as_slice().iter().zip(mix.column_iter_mut()) {
        let col = effectiveness_column(
            rotor,
            rotor.thrust_coeff.unwrap_or(r.thrust_coeff),
            rotor.torque_coeff.unwrap_or(r.torque_coeff),
        );
        c.copy_from(&nalgebra::Vector4::from(col));
    }
    (mix, g.count)
}

/// Whether every healthy rotor (bit i of `health`) of `u` is within
/// `[lo − tol, hi + tol]`. Not inlined: the minimum-norm searches test
/// their candidates from several places, and firmware links one copy.
#[inline(never)]
pub(crate) fn in_box(u: &RotorVec, health: u32, lo: Real, hi: Real, tol: Real) -> bool {
    u.iter()
        .enumerate()
        .all(|(i, v)| (health >> i) & 1 == 0 || (*v >= lo - tol && *v <= hi + tol))
}

/// The first `k` of the stage rows (the equalities of the stage after
/// them).
fn stage(rows: &[RotorVec; 4], k: usize) -> &[RotorVec] {
    rows.get(..k).unwrap_or(&[])
}

/// Every entry of `u` limited to `[lo, hi]` ([`math::clamp`]); out of
/// line, as [`affine`].
#[inline(never)]
fn clamp_all(u: &RotorVec, lo: Real, hi: Real) -> RotorVec {
    u.map(|v| math::clamp(v, lo, hi))
}

/// `a x + b y`; out of line, as [`affine`].
#[inline(never)]
fn combine(a: &RotorVec, x: Real, b: &RotorVec, y: Real) -> RotorVec {
    a * x + b * y
}

/// `u_p + N z`: a point of the set `M u = b` in null-space coordinates
/// `z`. Out of line, as [`in_box`].
#[inline(never)]
pub(crate) fn affine<const C: usize>(
    up: &RotorVec,
    n: &SMatrix<Real, MAX_ROTORS, C>,
    z: &SVector<Real, C>,
) -> RotorVec {
    up + n * z
}

/// A thrust and body-torque pair: `F_t` (N, along −z_B), `τ` (N m, Σ_B).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wrench {
    /// `F_t`, N, along −z_B.
    pub thrust: Real,
    /// `τ`, N m, Σ_B.
    pub torque_b: Vec3,
}

/// What allocation could not deliver, as demanded − delivered.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Saturation {
    /// Roll and pitch torque not delivered, N m (Σ_B x, y).
    pub roll_pitch_b: [Real; 2],
    /// Thrust not delivered, N.
    pub thrust: Real,
    /// Yaw torque not delivered, N m.
    pub yaw: Real,
    /// Number of rotors at a limit.
    pub rotors_at_limit: u32,
}

impl Saturation {
    /// True when anything demanded was not delivered.
    pub fn any(&self) -> bool {
        self.roll_pitch_b != [0.0, 0.0] || self.thrust != 0.0 || self.yaw != 0.0
    }
}

/// The effectiveness of one rotor set and its constrained inverse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocator {
    /// `[F_t; τ] = M ω²` over the healthy rotors (failed and unused
    /// columns zero).
    mix: SMatrix<Real, 4, MAX_ROTORS>,
    /// The geometry's matrix, every rotor (for [`Allocator::with_health`]).
    full: SMatrix<Real, 4, MAX_ROTORS>,
    /// Minimum-norm right inverse `Mᵀ (M Mᵀ)⁻¹` (from a Cholesky solve);
    /// zero when an axis is lost.
    pinv: SMatrix<Real, MAX_ROTORS, 4>,
    /// Orthonormal basis of the null space of `M` over the healthy rotors
    /// (`null_dim` columns: healthy count − 4).
    null: SMatrix<Real, MAX_ROTORS, 4>,
    null_dim: usize,
    count: usize,
    /// Bit i set: rotor i is healthy (only bits below `count`).
    health: u32,
    /// The axes lost over the healthy rotors ([`lost`] bits).
    lost: u32,
    /// The thrust column of `pinv` is uniform (eq22 and every symmetric
    /// layout): the fast path shifts all rotors equally.
    uniform: bool,
    /// [`fast::fast_path_bound`] (infinite unless `uniform`).
    exact_bound: ([Real; 4], Real),
    /// The healthy rotors' mean of `pinv`'s thrust column (the fast
    /// path's uniform shift per newton), 1/N.
    thrust_mean: Real,
    u_min: Real,
    u_max: Real,
}

impl Allocator {
    /// Build from validated rotor parameters, every rotor healthy.
    pub fn new(r: &RotorParams) -> Self {
        let (full, count) = effectiveness(r);
        let all = if count >= 32 {
            u32::MAX
        } else {
            (1u32 << count) - 1
        };
        Self::build(
            full,
            count,
            all,
            r.min_speed * r.min_speed,
            r.max_speed * r.max_speed,
        )
    }

    /// The same rotors with rotor i failed where bit i of `healthy` is clear
    /// (bits at or past the count are ignored).
    pub fn with_health(&self, healthy: u32) -> Self {
        let all = if self.count >= 32 {
            u32::MAX
        } else {
            (1u32 << self.count) - 1
        };
        Self::build(self.full, self.count, healthy & all, self.u_min, self.u_max)
    }

    fn build(
        full: SMatrix<Real, 4, MAX_ROTORS>,
        count: usize,
        health: u32,
        u_min: Real,
        u_max: Real,
    ) -> Self {
        let mut mix = full;
        for (i, mut c) in mix.column_iter_mut().enumerate() {
            if (health >> i) & 1 == 0 {
                c.fill(0.0);
            }
        }
        let lost = lost::structural(&full, &mix);
        let mmt = mix * mix.transpose();
        // M Mᵀ is positive definite when no axis is lost (the rank test of
        // `lost`), so Cholesky succeeds; otherwise nothing is inverted.
        let pinv = match (lost, crate::cholesky::solve(&mmt, &mix)) {
            (0, Some(x)) => x.transpose(),
            _ => SMatrix::zeros(),
        };
        let (null, null_dim) = null_space(&mix, health);
        let mut a = Self {
            mix,
            full,
            pinv,
            null,
            null_dim,
            count,
            health,
            lost,
            uniform: false,
            exact_bound: ([Real::INFINITY; 4], Real::INFINITY),
            thrust_mean: 0.0,
            u_min,
            u_max,
        };
        let t = a.pinv.column(0).into_owned();
        let mean = a.mean_active(&t);
        a.thrust_mean = mean;
        if lost == 0 {
            let uniform = a.active().all(|i| {
                t.get(i)
                    .is_some_and(|v| (v - mean).abs() <= crate::tol::RESIDUAL * mean.abs())
            });
            a.uniform = uniform;
            if uniform {
                a.exact_bound = fast::fast_path_bound(&a.mix, &a.pinv, mean, u_max);
            }
        }
        a
    }

    /// The healthy rotors' indices.
    fn active(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.count).filter(move |i| (self.health >> i) & 1 == 1)
    }
    fn mean_active(&self, v: &RotorVec) -> Real {
        let (sum, n) = self.active().fold((0.0, 0usize), |(s, n), i| {
            (s + v.get(i).copied().unwrap_or(0.0), n + 1)
        });
        sum / (n.max(1) as Real)
    }
    /// The healthy entries' range, in rotor order (a failed rotor gives
    /// the neutral ±∞: the same result without a filtered iteration).
    fn min_max_active(&self, v: &RotorVec) -> (Real, Real) {
        let (mut lo, mut hi) = (Real::INFINITY, Real::NEG_INFINITY);
        for (i, x) in v.iter().enumerate().take(self.count) {
            let on = (self.health >> i) & 1 == 1;
            lo = lo.min(if on { *x } else { Real::INFINITY });
            hi = hi.max(if on { *x } else { Real::NEG_INFINITY });
        }
        (lo, hi)
    }
    /// Squared speeds → speeds: failed rotors at `min_speed`, unused slots 0.
    fn speeds(&self, u: &RotorVec) -> RotorVec {
        RotorVec::from_fn(|i, _| {
            if i >= self.count {
                0.0
            } else if (self.health >> i) & 1 == 0 {
                math::sqrt(self.u_min)
            } else {
                math::sqrt(u.get(i).copied().unwrap_or(self.u_min))
            }
        })
    }

    /// Number of rotors.
    pub fn count(&self) -> usize {
        self.count
    }
    /// Bit i set: rotor i is healthy.
    pub fn health(&self) -> u32 {
        self.health
    }
    /// The axes that no setting of the healthy rotors can move
    /// independently of the higher priorities ([`lost`] bits; rank test).
    pub fn lost_axes(&self) -> u32 {
        self.lost
    }
    /// The effectiveness matrix over the healthy rotors (columns past the
    /// count and of failed rotors zero), rows `F_t, τx, τy, τz`.
    pub fn matrix(&self) -> &SMatrix<Real, 4, MAX_ROTORS> {
        &self.mix
    }

    /// The wrench of the given rotor speeds (rad/s) over the healthy rotors.
    pub fn wrench(&self, speeds: &RotorVec) -> Wrench {
        let w = self.effect(&speeds.component_mul(speeds));
        Wrench {
            thrust: w.x,
            torque_b: Vec3::new(w.y, w.z, w.w),
        }
    }

    /// The axes lost at hover with thrust `weight` (N): the rank test's
    /// ([`Allocator::lost_axes`]), and [`lost::THRUST`] when no setting
    /// gives `weight` with zero roll and pitch torque, [`lost::YAW`] when
    /// none gives it with zero yaw torque too (exact linear programs).
    pub fn hover_lost(&self, weight: Real) -> u32 {
        let mut lost = self.lost;
        if lost & (lost::ROLL | lost::PITCH) != 0 {
            return lost | lost::THRUST | lost::YAW;
        }
        let (lo, hi) = (self.u_min, self.u_max);
        let rows = self.stage_rows();
        let [_, _, thrust, yaw] = &rows;
        // `weight` is in the thrust's range when the stage's clamp meets
        // it; then zero yaw with that thrust likewise.
        let Some(mut st) = Stages::new(stage(&rows, 2), &[0.0, 0.0], thrust, lo, hi) else {
            return lost | lost::THRUST | lost::YAW;
        };
        if st.clamp(thrust, weight).0 != weight {
            return lost | lost::THRUST | lost::YAW;
        }
        let yaw_ok = st.fix(thrust, weight).is_some() && st.clamp(yaw, 0.0).0 == 0.0;
        if !yaw_ok {
            lost |= lost::YAW;
        }
        lost
    }

    /// `M⁺ b`, the minimum-norm squared speeds of the wrench `b`
    /// (`[F_t; τ]`); out of line, as [`affine`].
    #[inline(never)]
    fn min_norm(&self, b: &nalgebra::Vector4<Real>) -> RotorVec {
        self.pinv * b
    }

    /// `M u`, the wrench `[F_t; τ]` of the squared speeds `u`; out of line,
    /// as [`affine`].
    #[inline(never)]
    fn effect(&self, u: &RotorVec) -> nalgebra::Vector4<Real> {
        self.mix * u
    }

    /// The rows of the effectiveness matrix in the order of the stages:
    /// `τx, τy, F_t, τz` (a stage's equalities are the rows before its own).
    fn stage_rows(&self) -> [RotorVec; 4] {
        let r = |k: usize| -> RotorVec {
            RotorVec::from_fn(|j, _| self.mix.get((k, j)).copied().unwrap_or(0.0))
        };
        [r(1), r(2), r(0), r(3)]
    }

    /// Largest thrust the rotors can give, N.
    pub fn max_thrust(&self) -> Real {
        self.mix.row(0).iter().fold(0.0, |s, v| s + v) * self.u_max
    }

    /// Rotor speeds (rad/s) for a demanded wrench within the rotor limits,
    /// with the documented priorities, and what was not delivered.
    /// Non-finite demands give all rotors at `min_speed` and full deficits.
    pub fn allocate(&self, demand: &Wrench) -> (RotorVec, Saturation) {
        let (w, sat, _) = self.allocate_bounded(demand);
        (w, sat)
    }

    /// [`Self::allocate`], and whether the exact solver spent its step
    /// budget (`lp::MAX_LP_STEPS` per stage): then the speeds are the best
    /// feasible point it reached, not the prioritised optimum.
    pub fn allocate_bounded(&self, demand: &Wrench) -> (RotorVec, Saturation, bool) {
        let finite = demand.thrust.is_finite() && demand.torque_b.iter().all(|v| v.is_finite());
        let floor = RotorVec::repeat(self.u_min);
        if !finite {
            return (self.speeds(&floor), self.deficit(demand, &floor), false);
        }
        let (w, sat) = if self.lost != 0 {
            (self.speeds(&floor), self.deficit(demand, &floor))
        } else if self.uniform {
            self.allocate_fast(demand)
        } else {
            self.allocate_pinv(demand)
        };
        if !sat.any() {
            return (w, sat, false);
        }
        match self.allocate_exact(demand) {
            Some((u, capped)) => (self.speeds(&u), self.deficit(demand, &u), capped),
            None => (w, sat, false),
        }
    }

    /// The minimum-norm solution clamped to the limits (layouts whose
    /// thrust column is not uniform); exact whenever it reports no
    /// saturation.
    fn allocate_pinv(&self, demand: &Wrench) -> (RotorVec, Saturation) {
        let b = nalgebra::Vector4::new(
            demand.thrust,
            demand.torque_b.x,
            demand.torque_b.y,
            demand.torque_b.z,
        );
        let u = clamp_all(&self.min_norm(&b), self.u_min, self.u_max);
        (self.speeds(&u), self.deficit(demand, &u))
    }

    /// The three prioritised stages as exact linear programs (module docs);
    /// also whether a stage's step budget ran out. Out of line: the
    /// nominal path through [`Self::allocate_bounded`] keeps a lean frame.
    #[inline(never)]
    fn allocate_exact(&self, demand: &Wrench) -> Option<(RotorVec, bool)> {
        let (lo, hi) = (self.u_min, self.u_max);
        let rows = self.stage_rows();
        let [r_roll, r_pitch, r_thrust, r_yaw] = &rows;
        let d = nalgebra::Vector2::new(demand.torque_b.x, demand.torque_b.y);
        let dn = d.norm();
        // One simplex for the three stages, each adding the equality the
        // one before fixed (`lp::Stages`).
        let (mut st, target, r1_capped) = if dn > 0.0 {
            // 1. roll/pitch: largest fraction of d along its own direction;
            // the equalities `across·u = 0`, `along·u = |target|` are those
            // of the roll and pitch torque `target`.
            let (ux, uy) = (d.x / dn, d.y / dn);
            let along = combine(r_roll, ux, r_pitch, uy);
            let across = combine(r_roll, -uy, r_pitch, ux);
            let mut st = Stages::new(&[across], &[0.0], &along, lo, hi)?;
            let (v1, _, capped) = st.clamp(&along, dn);
            let v1 = v1.min(dn);
            st.fix(&along, v1)?;
            (st, d * (v1 / dn), capped)
        } else {
            let st = Stages::new(stage(&rows, 2), &[0.0, 0.0], r_thrust, lo, hi)?;
            (st, nalgebra::Vector2::zeros(), false)
        };
        // 2. thrust nearest the demand.
        let (thrust, _, r2_capped) = st.clamp(r_thrust, demand.thrust);
        st.fix(r_thrust, thrust)?;
        // 3. yaw nearest the demand, and a setting that delivers it.
        let (yaw, fallback, r3_capped) = st.clamp(r_yaw, demand.torque_b.z);
        // 4. Among the settings that deliver all four, the smallest ‖ω²‖:
        // unique, so the command moves continuously with the demand (the
        // LP vertices above can flip between equally good ones).
        let b4 = nalgebra::Vector4::new(thrust, target.x, target.y, yaw);
        let best = match (self.lost, self.null_dim) {
            (0, 2) => self.min_norm_feasible(&b4),
            (0, _) => lost::min_norm_feasible(
                &self.min_norm(&b4),
                &self.null,
                self.null_dim,
                self.health,
                lo,
                hi,
            ),
            _ => None,
        };
        let u = best.unwrap_or(fallback);
        let capped = r1_capped || r2_capped || r3_capped;
        Some((clamp_all(&u, lo, hi), capped))
    }

    /// Below it a deficit entry counts as delivered (N, N m).
    fn deficit_tol(&self, demand: &Wrench) -> Real {
        crate::tol::RESIDUAL * (1.0 + demand.thrust.abs())
    }

    /// Number of healthy rotors at a limit.
    fn at_limit(&self, u: &RotorVec) -> u32 {
        let (lo, hi) = (
            self.u_min * (1.0 + crate::tol::TIGHT),
            self.u_max * (1.0 - crate::tol::TIGHT),
        );
        let mut n = 0;
        for (i, v) in u.iter().enumerate().take(self.count) {
            let on = (self.health >> i) & 1 == 1;
            n += u32::from(on & ((*v <= lo) | (*v >= hi)));
        }
        n
    }

    fn deficit(&self, demand: &Wrench, u: &RotorVec) -> Saturation {
        let got = self.effect(u);
        let tol = self.deficit_tol(demand);
        let clean = |x: Real| if x.abs() <= tol { 0.0 } else { x };
        let at_limit = self.at_limit(u);
        Saturation {
            roll_pitch_b: [
                clean(demand.torque_b.x - got.y),
                clean(demand.torque_b.y - got.z),
            ],
            thrust: clean(demand.thrust - got.x),
            yaw: clean(demand.torque_b.z - got.w),
            rotors_at_limit: at_limit,
        }
    }
}

#[cfg(test)]
mod tests;
