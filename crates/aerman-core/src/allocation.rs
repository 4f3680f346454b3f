//! Hex-rotor allocation (eq22): rotor speeds ↔ thrust and body torque,
//! with rotor limits and a fixed desaturation order.
//!
//! Layout read from eq22 (`docs/derivations.md#eq22`): rotor i at `(x_i, y_i)` in Σ_B, thrust
//! `f_i = c_T ω_i²` along `−z_B`, yaw torque `s_i c_τ ω_i²`, so
//! `F_t = Σ f_i`, `τx = −Σ y_i f_i`, `τy = Σ x_i f_i`, `τz = Σ s_i c_τ ω_i²`.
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
//! 3. yaw torque (last: a hex-rotor's yaw authority is small): the feasible
//!    value nearest the demand, given 1 and 2.
//!
//! The common case costs one minimum-norm solution: when it fits the limits
//! it delivers everything and is returned. Otherwise each stage is a small
//! linear program over the six squared speeds, solved exactly by enumerating
//! the vertices of the box cut by the stage's equalities (at most 240
//! k×k solves, k ≤ 3; no iteration, no tolerance on convergence).

use crate::math;
use crate::model::RotorParams;
use crate::{Real, Vec3};
use nalgebra::{SMatrix, SVector};

/// Number of rotors.
pub const N_ROTORS: usize = 6;
/// Rotor speeds (rad/s) or squared speeds, eq22 order.
pub type RotorVec = SVector<Real, N_ROTORS>;

const S3: Real = 0.866_025_403_784_438_6; // √3/2
/// `(x_i/d, y_i/d, s_i)` per rotor.
const LAYOUT: [(Real, Real, Real); N_ROTORS] = [
    (0.0, 1.0, -1.0),
    (0.0, -1.0, 1.0),
    (S3, -0.5, -1.0),
    (-S3, 0.5, 1.0),
    (S3, 0.5, 1.0),
    (-S3, -0.5, -1.0),
];

/// eq22 layout for rotor distance `d` (m): per rotor `[x_i, y_i, s_i]`,
/// position in Σ_B (m) and the sign of its reaction (yaw) torque. The one
/// source of the layout: the allocator, the bindings and the simulator use it.
pub fn rotor_layout(d: Real) -> [[Real; 3]; N_ROTORS] {
    LAYOUT.map(|(x, y, s)| [x * d, y * d, s])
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

/// eq22 and its constrained inverse for one rotor set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocator {
    /// eq22: `[F_t; τ] = M ω²`.
    mix: SMatrix<Real, 4, N_ROTORS>,
    /// Minimum-norm right inverse `Mᵀ (M Mᵀ)⁻¹` (from a Cholesky solve).
    pinv: SMatrix<Real, N_ROTORS, 4>,
    /// Orthonormal basis of the null space of `M` (6 − 4 = 2 columns).
    null: SMatrix<Real, N_ROTORS, 2>,
    u_min: Real,
    u_max: Real,
}

/// Two orthonormal vectors orthogonal to the rows of `mix`: Gram-Schmidt of
/// the unit vectors against the orthonormalised rows, keeping the two with
/// the largest residuals.
fn null_space(mix: &SMatrix<Real, 4, N_ROTORS>) -> SMatrix<Real, N_ROTORS, 2> {
    let mut basis: [RotorVec; N_ROTORS] = [RotorVec::zeros(); N_ROTORS];
    let mut nb = 0usize;
    let push = |v: RotorVec, basis: &mut [RotorVec; N_ROTORS], nb: &mut usize| {
        let mut w = v;
        for b in basis.iter().take(*nb) {
            w -= b * b.dot(&w);
        }
        let n = w.norm();
        if n > 1e-9 * v.norm().max(Real::MIN_POSITIVE) {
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
    let mut out = SMatrix::<Real, N_ROTORS, 2>::zeros();
    let mut found = 0usize;
    // Try the unit vectors in order of their residual after the rows.
    let mut order: [(Real, usize); N_ROTORS] = [(0.0, 0); N_ROTORS];
    for (i, o) in order.iter_mut().enumerate() {
        let mut e = RotorVec::zeros();
        if let Some(v) = e.get_mut(i) {
            *v = 1.0;
        }
        let mut w = e;
        for b in basis.iter().take(rows) {
            w -= b * b.dot(&w);
        }
        *o = (w.norm(), i);
    }
    order.sort_unstable_by(|a, b| b.0.total_cmp(&a.0));
    for &(_, i) in order.iter() {
        if found == 2 {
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
    out
}

impl Allocator {
    /// Build from validated rotor parameters.
    pub fn new(r: &RotorParams) -> Self {
        let d = r.arm_length;
        let mut mix = SMatrix::<Real, 4, N_ROTORS>::zeros();
        for ((x, y, s), mut c) in LAYOUT.iter().zip(mix.column_iter_mut()) {
            c.copy_from(&nalgebra::Vector4::new(
                r.thrust_coeff,
                -y * d * r.thrust_coeff,
                x * d * r.thrust_coeff,
                s * r.torque_coeff,
            ));
        }
        let mmt = mix * mix.transpose();
        // M Mᵀ is diagonal and positive for this layout with positive
        // coefficients (validated by Model::new), so Cholesky succeeds.
        let pinv = match mmt.cholesky() {
            Some(ch) => ch.solve(&mix).transpose(),
            None => SMatrix::zeros(),
        };
        Self {
            mix,
            pinv,
            null: null_space(&mix),
            u_min: r.min_speed * r.min_speed,
            u_max: r.max_speed * r.max_speed,
        }
    }

    /// eq22: the wrench of the given rotor speeds (rad/s).
    pub fn wrench(&self, speeds: &RotorVec) -> Wrench {
        let u = speeds.component_mul(speeds);
        let w = self.mix * u;
        Wrench {
            thrust: w.x,
            torque_b: Vec3::new(w.y, w.z, w.w),
        }
    }

    /// Largest thrust the rotors can give, N.
    pub fn max_thrust(&self) -> Real {
        self.mix.row(0).sum() * self.u_max
    }

    /// Rotor speeds (rad/s) for a demanded wrench within the rotor limits,
    /// with the documented priorities, and what was not delivered.
    /// Non-finite demands give all rotors at `min_speed` and full deficits.
    pub fn allocate(&self, demand: &Wrench) -> (RotorVec, Saturation) {
        let finite = demand.thrust.is_finite() && demand.torque_b.iter().all(|v| v.is_finite());
        if !finite {
            let u = RotorVec::repeat(self.u_min);
            return (u.map(math::sqrt), self.deficit(demand, &u));
        }
        let (w, sat) = self.allocate_fast(demand);
        if !sat.any() {
            return (w, sat);
        }
        match self.allocate_exact(demand) {
            Some(u) => (u.map(math::sqrt), self.deficit(demand, &u)),
            None => (w, sat),
        }
    }

    /// Minimum-norm allocation with a uniform thrust shift and a yaw scale;
    /// exact whenever it reports no saturation.
    fn allocate_fast(&self, demand: &Wrench) -> (RotorVec, Saturation) {
        let (lo, hi) = (self.u_min, self.u_max);
        let col = |k: usize| self.pinv.column(k).into_owned();
        let mut rp = col(1) * demand.torque_b.x + col(2) * demand.torque_b.y;
        let thrust_dir = col(0);
        // 1. roll/pitch: fit the spread into the range.
        let spread = rp.max() - rp.min();
        if spread > hi - lo {
            rp *= (hi - lo) / spread;
        }
        // 2. thrust: uniform offset, nearest feasible to the demand. The
        // thrust column of the right inverse is uniform for this layout.
        let per_rotor = thrust_dir.mean() * demand.thrust;
        let c = math::clamp(per_rotor, lo - rp.min(), hi - rp.max());
        let mut u = rp.add_scalar(c);
        // 3. yaw: largest fraction that fits.
        let yaw = col(3) * demand.torque_b.z;
        let mut alpha: Real = 1.0;
        for (ui, yi) in u.iter().zip(yaw.iter()) {
            if *yi > 0.0 {
                alpha = alpha.min(((hi - ui) / yi).max(0.0));
            } else if *yi < 0.0 {
                alpha = alpha.min(((lo - ui) / yi).max(0.0));
            }
        }
        u += yaw * alpha;
        // Round-off guard: keep strictly inside the limits.
        u = u.map(|v| math::clamp(v, lo, hi));
        (u.map(math::sqrt), self.deficit(demand, &u))
    }

    /// The three prioritised stages as exact linear programs (module docs).
    fn allocate_exact(&self, demand: &Wrench) -> Option<RotorVec> {
        let (lo, hi) = (self.u_min, self.u_max);
        let row = |k: usize| -> RotorVec { self.mix.row(k).transpose() };
        let (r_roll, r_pitch, r_thrust, r_yaw) = (row(1), row(2), row(0), row(3));
        let d = nalgebra::Vector2::new(demand.torque_b.x, demand.torque_b.y);
        let dn = d.norm();
        // 1. roll/pitch: largest fraction of d along its own direction.
        let target = if dn > 0.0 {
            let (ux, uy) = (d.x / dn, d.y / dn);
            let along = r_roll * ux + r_pitch * uy;
            let across = r_roll * (-uy) + r_pitch * ux;
            let a1 = SMatrix::<Real, 1, N_ROTORS>::from_rows(&[across.transpose()]);
            let r1 = lp_range_1(&a1, &nalgebra::Vector1::new(0.0), &along, lo, hi)?;
            d * (r1.max / dn).min(1.0)
        } else {
            nalgebra::Vector2::zeros()
        };
        // 2. thrust nearest the demand.
        let a2 =
            SMatrix::<Real, 2, N_ROTORS>::from_rows(&[r_roll.transpose(), r_pitch.transpose()]);
        let r2 = lp_range_2(&a2, &target, &r_thrust, lo, hi)?;
        let thrust = math::clamp(demand.thrust, r2.min, r2.max);
        // 3. yaw nearest the demand: a convex combination of the two extremes.
        let a3 = SMatrix::<Real, 3, N_ROTORS>::from_rows(&[
            r_roll.transpose(),
            r_pitch.transpose(),
            r_thrust.transpose(),
        ]);
        let b3 = Vec3::new(target.x, target.y, thrust);
        let r3 = lp_range_3(&a3, &b3, &r_yaw, lo, hi)?;
        let yaw = math::clamp(demand.torque_b.z, r3.min, r3.max);
        // 4. Among the settings that deliver all four, the smallest ‖ω²‖:
        // unique, so the command moves continuously with the demand (the
        // LP vertices above can flip between equally good ones).
        let b4 = nalgebra::Vector4::new(thrust, target.x, target.y, yaw);
        let fallback = {
            let span = r3.max - r3.min;
            let s = if span > 0.0 {
                (yaw - r3.min) / span
            } else {
                0.0
            };
            r3.u_min + (r3.u_max - r3.u_min) * s
        };
        let u = self.min_norm_feasible(&b4).unwrap_or(fallback);
        Some(u.map(|v| math::clamp(v, lo, hi)))
    }

    /// `argmin ‖u‖` over `{u : M u = b, lo ≤ u ≤ hi}`. With `u = u_p + N z`
    /// (`u_p` the minimum-norm solution, `N` the null-space basis),
    /// `‖u‖² = ‖u_p‖² + ‖z‖²`, so this is the point of a polygon in the
    /// plane nearest the origin: the origin itself, the foot of the
    /// perpendicular on one of the 12 edge lines, or a vertex of two.
    fn min_norm_feasible(&self, b: &nalgebra::Vector4<Real>) -> Option<RotorVec> {
        let (lo, hi) = (self.u_min, self.u_max);
        let tol = 1e-9 * (hi.abs() + 1.0);
        let up = self.pinv * b;
        let n = &self.null;
        // Lines a·z = c: for rotor i, N_i z = hi − u_p,i and N_i z = lo − u_p,i.
        let mut lines = [(nalgebra::Vector2::<Real>::zeros(), 0.0); 2 * N_ROTORS];
        for (i, (l, u)) in lines.chunks_mut(2).zip(up.iter()).enumerate() {
            let a = n.row(i).transpose();
            if let [upper, lower] = l {
                *upper = (a, hi - u);
                *lower = (a, lo - u);
            }
        }
        let feasible = |z: &nalgebra::Vector2<Real>| {
            let u = up + n * z;
            u.iter().all(|v| *v >= lo - tol && *v <= hi + tol)
        };
        let mut best: Option<nalgebra::Vector2<Real>> = None;
        let mut consider = |z: nalgebra::Vector2<Real>| {
            if z.iter().all(|v| v.is_finite())
                && feasible(&z)
                && best.is_none_or(|b| z.norm_squared() < b.norm_squared())
            {
                best = Some(z);
            }
        };
        consider(nalgebra::Vector2::zeros());
        for (a, c) in lines.iter() {
            let aa = a.norm_squared();
            if aa > 1e-24 {
                consider(a * (c / aa));
            }
        }
        for (k, (a1, c1)) in lines.iter().enumerate() {
            for (a2, c2) in lines.iter().skip(k + 1) {
                let det = a1.x * a2.y - a1.y * a2.x;
                if det.abs() > 1e-12 * (a1.norm() * a2.norm()).max(Real::MIN_POSITIVE) {
                    consider(nalgebra::Vector2::new(
                        (c1 * a2.y - c2 * a1.y) / det,
                        (a1.x * c2 - a2.x * c1) / det,
                    ));
                }
            }
        }
        best.map(|z| up + n * z)
    }

    fn deficit(&self, demand: &Wrench, u: &RotorVec) -> Saturation {
        let got = self.mix * u;
        let tol = 1e-9 * (1.0 + demand.thrust.abs());
        let clean = |x: Real| if x.abs() <= tol { 0.0 } else { x };
        let at_limit = u
            .iter()
            .filter(|v| **v <= self.u_min * (1.0 + 1e-12) || **v >= self.u_max * (1.0 - 1e-12))
            .count();
        Saturation {
            roll_pitch_b: [
                clean(demand.torque_b.x - got.y),
                clean(demand.torque_b.y - got.z),
            ],
            thrust: clean(demand.thrust - got.x),
            yaw: clean(demand.torque_b.z - got.w),
            rotors_at_limit: at_limit as u32,
        }
    }
}

/// Smallest and largest value of a linear functional over a polytope, with
/// the squared-speed vectors that attain them.
#[derive(Debug, Clone, Copy)]
struct LpRange {
    min: Real,
    u_min: RotorVec,
    max: Real,
    u_max: RotorVec,
}

/// `lp_range_K(a, b, c, lo, hi)`: the range of `c·u` over
/// `{u : a u = b, lo ≤ u ≤ hi}` (`a` is K×6), by enumerating basic solutions:
/// K free variables solved from the equalities, the others at a bound.
/// `None` when the set is empty.
macro_rules! lp_range_impl {
    ($name:ident, $k:literal) => {
        fn $name(
            a: &SMatrix<Real, $k, N_ROTORS>,
            b: &SVector<Real, $k>,
            c: &RotorVec,
            lo: Real,
            hi: Real,
        ) -> Option<LpRange> {
            let tol = 1e-9 * (hi.abs() + 1.0);
            let mut best: Option<LpRange> = None;
            for free_mask in 0u32..(1 << N_ROTORS) {
                if free_mask.count_ones() != $k {
                    continue;
                }
                let mut free = [0usize; $k];
                let mut bound = [0usize; N_ROTORS];
                let (mut nf, mut nb) = (0usize, 0usize);
                for j in 0..N_ROTORS {
                    let slot = if (free_mask >> j) & 1 == 1 {
                        nf += 1;
                        free.get_mut(nf - 1)
                    } else {
                        nb += 1;
                        bound.get_mut(nb - 1)
                    };
                    if let Some(s) = slot {
                        *s = j;
                    }
                }
                let af = SMatrix::<Real, $k, $k>::from_fn(|r, cc| {
                    free.get(cc)
                        .and_then(|&j| a.get((r, j)).copied())
                        .unwrap_or(0.0)
                });
                let lu = af.lu();
                if !lu.is_invertible() {
                    continue;
                }
                for bound_mask in 0u32..(1 << nb) {
                    let mut u = RotorVec::zeros();
                    for (bi, &j) in bound.iter().take(nb).enumerate() {
                        if let Some(x) = u.get_mut(j) {
                            *x = if (bound_mask >> bi) & 1 == 1 { hi } else { lo };
                        }
                    }
                    let Some(uf) = lu.solve(&(b - a * u)) else {
                        continue;
                    };
                    let inside = uf.iter().all(|v| *v >= lo - tol && *v <= hi + tol);
                    if !inside {
                        continue;
                    }
                    for (v, &j) in uf.iter().zip(free.iter()) {
                        if let Some(x) = u.get_mut(j) {
                            *x = math::clamp(*v, lo, hi);
                        }
                    }
                    let val = c.dot(&u);
                    best = Some(match best {
                        None => LpRange {
                            min: val,
                            u_min: u,
                            max: val,
                            u_max: u,
                        },
                        Some(mut r) => {
                            if val < r.min {
                                r.min = val;
                                r.u_min = u;
                            }
                            if val > r.max {
                                r.max = val;
                                r.u_max = u;
                            }
                            r
                        }
                    });
                }
            }
            best
        }
    };
}
lp_range_impl!(lp_range_1, 1);
lp_range_impl!(lp_range_2, 2);
lp_range_impl!(lp_range_3, 3);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::paper_model as paper;

    #[test]
    fn reproduces_feasible_wrench() {
        let a = Allocator::new(paper().rotors());
        let demand = Wrench {
            thrust: 49.05,
            torque_b: Vec3::new(0.8, -1.2, 0.15),
        };
        let (w, sat) = a.allocate(&demand);
        let got = a.wrench(&w);
        assert!((got.thrust - demand.thrust).abs() < 1e-9);
        assert!((got.torque_b - demand.torque_b).norm() < 1e-9);
        assert!(!sat.any());
    }

    #[test]
    fn yaw_gives_way_first() {
        let m = paper();
        let a = Allocator::new(m.rotors());
        let demand = Wrench {
            thrust: 49.05,
            torque_b: Vec3::new(1.0, 0.5, 5.0),
        };
        let (w, sat) = a.allocate(&demand);
        let got = a.wrench(&w);
        assert!((got.torque_b.x - 1.0).abs() < 1e-9);
        assert!((got.torque_b.y - 0.5).abs() < 1e-9);
        assert!((got.thrust - 49.05).abs() < 1e-9);
        assert!(sat.yaw > 0.0 && got.torque_b.z > 0.0);
        for v in w.iter() {
            assert!(*v >= m.rotors().min_speed - 1e-9 && *v <= m.rotors().max_speed + 1e-9);
        }
    }

    /// Demands of every size and sign, including the edge where the
    /// roll/pitch spread equals the speed range: never a panic, speeds
    /// always within the limits, deficits always finite.
    #[test]
    fn fuzzed_demands_never_panic() {
        let m = paper();
        let r = m.rotors();
        let a = Allocator::new(r);
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as Real / (1u64 << 53) as Real
        };
        let scales = [0.0, 1e-300, 1e-3, 1.0, 10.0, 100.0, 1e6, 1e300];
        for i in 0..20_000 {
            let mut pick = || {
                let s = scales[(next() * scales.len() as Real) as usize % scales.len()];
                (2.0 * next() - 1.0) * s
            };
            let demand = Wrench {
                thrust: pick() + if i % 2 == 0 { 49.05 } else { 0.0 },
                torque_b: Vec3::new(pick(), pick(), pick()),
            };
            let (w, sat) = a.allocate(&demand);
            for v in w.iter() {
                assert!(
                    *v >= r.min_speed - 1e-9 && *v <= r.max_speed + 1e-9,
                    "{demand:?} -> {w}"
                );
            }
            assert!(sat.thrust.is_finite() && sat.yaw.is_finite());
        }
        // The spread of the roll demand equals the range up to round-off.
        let u_range = r.max_speed * r.max_speed - r.min_speed * r.min_speed;
        let tx = u_range * r.thrust_coeff * r.arm_length;
        for k in -4..=4 {
            let demand = Wrench {
                thrust: 40.0,
                torque_b: Vec3::new(tx * (1.0 + k as Real * 1e-16), 0.0, 0.0),
            };
            let (w, _) = a.allocate(&demand);
            assert!(w.iter().all(|v| v.is_finite()));
        }
    }

    /// When saturated, the command moves continuously with the demand: the
    /// final stage picks the unique minimum-norm setting, not an arbitrary
    /// optimal vertex (which flipped between 172 and 1036 rad/s for a 1e-13
    /// change of the demand).
    #[test]
    fn saturated_command_is_continuous() {
        let a = Allocator::new(paper().rotors());
        let base = Wrench {
            thrust: 40.755864735728764,
            torque_b: Vec3::new(-2.8161689177046654, -4.94520959336484, 0.3133274230383596),
        };
        let (w0, sat) = a.allocate(&base);
        assert!(sat.any());
        for eps in [1e-13, 1e-9, 1e-6] {
            let d = Wrench {
                thrust: base.thrust,
                torque_b: base.torque_b * (1.0 + eps),
            };
            let (w1, _) = a.allocate(&d);
            let jump = (w1 - w0).amax();
            assert!(jump < 1e-3 + 1e5 * eps, "eps {eps}: jump {jump} rad/s");
        }
    }
}
