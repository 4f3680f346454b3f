//! Variable inertia parameters (eq15-eq17) and the arm's relative angular
//! momentum. All in Σ_B, about O, relative to the UAV body.

use crate::arm::{AlphaTrig, ArmKinematics, Chain, LinkFrame};
use crate::error::InputError;
use crate::model::Model;
use crate::rotation::columns;
use crate::{Mat3, Real, Vec3};

/// The arm's variable inertia parameters at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InertiaParams {
    /// eq15: `^B r_oc = Σ m_j p_cj / m_s`, system CoM offset from O, m.
    pub r_oc_b: Vec3,
    /// eq15: `^B ṙ_oc = Σ m_j v_cj / m_s`, m/s.
    pub r_oc_dot_b: Vec3,
    /// `^B r̈_oc = Σ m_j (J_vj q̈ + J̇_vj q̇) / m_s`, m/s² (`docs/derivations.md#eq17`).
    pub r_oc_ddot_b: Vec3,
    /// eq16: `^B I_man^o`, arm inertia about O, kg m².
    pub i_man_b: Mat3,
    /// eq17: `^B İ_man^o`, kg m²/s.
    pub i_man_dot_b: Mat3,
    /// Exact `^B L_man = Σ (m_j p_cj × v_cj + R_j I_j R_jᵀ ω_j)`, kg m²/s.
    pub l_man_b: Vec3,
    /// `^B L̇_man`, N m.
    pub l_man_dot_b: Vec3,
}

/// The running sums of eq15-eq17 over the links, one link at a time (the
/// one body of [`InertiaParams::from_kinematics`] and
/// [`InertiaParams::from_joints`]): `Σ m_j p_j`, `Σ m_j v_j`, `Σ m_j a_j`;
/// the upper triangles (11, 22, 33, 12, 13, 23), both matrices being
/// symmetric (as every `R_j I_j R_jᵀ` of the kinematics is), of
/// `Σ R_j I_j R_jᵀ`, `Σ m_j p_j p_jᵀ`, their time derivatives
/// `Σ (S_j + S_jᵀ)` with `S_j = [ω_j]× R_j I_j R_jᵀ` (eq17:
/// `[ω]× R I Rᵀ − R I Rᵀ [ω]× = S + Sᵀ`) and `Σ m_j (v_j p_jᵀ + p_j v_jᵀ)`;
/// the traces `Σ m_j |p_j|²`, `Σ m_j p_j·v_j`; `L_man` and `L̇_man`.
#[derive(Default)]
struct Sums {
    p: Vec3,
    v: Vec3,
    a: Vec3,
    rot: [Real; 6],
    rot_dot: [Real; 6],
    pp: [Real; 6],
    pp_dot: [Real; 6],
    tr: Real,
    tr_dot: Real,
    l: Vec3,
    l_dot: Vec3,
}

impl Sums {
    /// Add link `f` of mass `m` (kg). Inlined; one copy in a size build
    /// (`aerman_size`, firmware).
    #[cfg_attr(not(aerman_size), inline(always))]
    #[cfg_attr(aerman_size, inline(never))]
    fn add(&mut self, m: Real, f: &LinkFrame) {
        let (p, v, a, w, wd, ib) = (&f.p_c, &f.v_c, &f.a_c, &f.omega, &f.alpha, &f.inertia);
        let (mp, mv, ma) = (p * m, v * m, a * m);
        self.p += mp;
        self.v += mv;
        self.a += ma;
        self.tr += p.dot(&mp);
        self.tr_dot += p.dot(&mv);
        let [b0, b1, b2] = columns(ib);
        let (s0, s1, s2) = (w.cross(&b0), w.cross(&b1), w.cross(&b2));
        let terms = [
            (b0.x, 2.0 * s0.x, p.x * mp.x, 2.0 * (p.x * mv.x)),
            (b1.y, 2.0 * s1.y, p.y * mp.y, 2.0 * (p.y * mv.y)),
            (b2.z, 2.0 * s2.z, p.z * mp.z, 2.0 * (p.z * mv.z)),
            (b1.x, s1.x + s0.y, p.x * mp.y, p.x * mv.y + mv.x * p.y),
            (b2.x, s2.x + s0.z, p.x * mp.z, p.x * mv.z + mv.x * p.z),
            (b2.y, s2.y + s1.z, p.y * mp.z, p.y * mv.z + mv.y * p.z),
        ];
        let accs = self
            .rot
            .iter_mut()
            .zip(self.rot_dot.iter_mut())
            .zip(self.pp.iter_mut().zip(self.pp_dot.iter_mut()));
        for (((r, rd), (q, qd)), (t_r, t_rd, t_q, t_qd)) in accs.zip(terms) {
            *r += t_r;
            *rd += t_rd;
            *q += t_q;
            *qd += t_qd;
        }
        // L = Σ m p × v + R I Rᵀ ω; L̇ = Σ m p × a + ω × (R I Rᵀ ω) + R I Rᵀ ω̇.
        let l = ib * w;
        self.l += p.cross(&mv) + l;
        self.l_dot += p.cross(&ma) + w.cross(&l) + ib * wd;
    }

    /// The parameters of the sums, `ms` the system mass (kg).
    #[cfg_attr(not(aerman_size), inline(always))]
    #[cfg_attr(aerman_size, inline(never))]
    fn finish(self, ms: Real) -> InertiaParams {
        // eq16: Σ R I Rᵀ + m (|p|² 1 − p pᵀ); eq17: its derivative.
        let with_trace = |r: [Real; 6], q: [Real; 6], t: Real| {
            let [r0, r1, r2, r3, r4, r5] = r;
            let [q0, q1, q2, q3, q4, q5] = q;
            symmetric([
                r0 + (t - q0),
                r1 + (t - q1),
                r2 + (t - q2),
                r3 - q3,
                r4 - q4,
                r5 - q5,
            ])
        };
        InertiaParams {
            r_oc_b: self.p / ms,
            r_oc_dot_b: self.v / ms,
            r_oc_ddot_b: self.a / ms,
            i_man_b: with_trace(self.rot, self.pp, self.tr),
            i_man_dot_b: with_trace(self.rot_dot, self.pp_dot, 2.0 * self.tr_dot),
            l_man_b: self.l,
            l_man_dot_b: self.l_dot,
        }
    }
}

impl InertiaParams {
    /// Compute from the kinematics of the same instant. Each
    /// `kin.inertia_b` is taken as symmetric (as [`ArmKinematics::update`]
    /// leaves it exactly).
    pub fn from_kinematics(model: &Model, kin: &ArmKinematics) -> Self {
        let mut sums = Sums::default();
        for (j, link) in model.links().iter().enumerate() {
            if let Some(f) = kin.frame(j) {
                sums.add(link.mass, &f);
            }
        }
        sums.finish(model.mass_total())
    }

    /// [`ArmKinematics::update`] then [`InertiaParams::from_kinematics`],
    /// bit for bit, without storing the kinematics: each link's frame is
    /// added to the sums as the chain yields it. `alpha_sc` caches the
    /// links' `sin α`, `cos α` between calls (start from `ALPHA_TRIG_NONE`).
    pub(crate) fn from_joints(
        model: &Model,
        q: &[Real],
        qd: &[Real],
        qdd: Option<&[Real]>,
        alpha_sc: &mut AlphaTrig,
    ) -> Result<Self, InputError> {
        let mut sums = Sums::default();
        for (link, f) in Chain::new(model, q, qd, qdd, alpha_sc)? {
            sums.add(link.mass, &f);
        }
        Ok(sums.finish(model.mass_total()))
    }
}

/// The symmetric matrix of upper triangle `u` = (11, 22, 33, 12, 13, 23).
fn symmetric(u: [Real; 6]) -> Mat3 {
    let [d0, d1, d2, u01, u02, u12] = u;
    Mat3::new(d0, u01, u02, u01, d1, u12, u02, u12, d2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::paper_model as paper;
    use crate::Real;

    fn at(t: Real) -> InertiaParams {
        let m = paper();
        let mut k = ArmKinematics::default();
        let q = [0.4 * (1.3 * t).sin(), -1.0 + 0.5 * (2.0 * t).cos()];
        let qd = [0.52 * (1.3 * t).cos(), -(2.0 * t).sin()];
        let qdd = [-0.676 * (1.3 * t).sin(), -2.0 * (2.0 * t).cos()];
        k.update(&m, &q, &qd, Some(&qdd)).unwrap();
        InertiaParams::from_kinematics(&m, &k)
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let (t, h) = (0.37, 1e-5);
        let (p, c, mn) = (at(t + h), at(t), at(t - h));
        let d = |a: Vec3, b: Vec3| (a - b) / (2.0 * h);
        assert!((d(p.r_oc_b, mn.r_oc_b) - c.r_oc_dot_b).norm() < crate::tol::scaled(1e-9));
        assert!((d(p.r_oc_dot_b, mn.r_oc_dot_b) - c.r_oc_ddot_b).norm() < crate::tol::scaled(1e-9));
        assert!(
            ((p.i_man_b - mn.i_man_b) / (2.0 * h) - c.i_man_dot_b).norm()
                < crate::tol::scaled(1e-9)
        );
        assert!((d(p.l_man_b, mn.l_man_b) - c.l_man_dot_b).norm() < crate::tol::scaled(1e-9));
        assert!((c.i_man_b - c.i_man_b.transpose()).norm() < crate::tol::scaled(1e-15));
    }

    /// eq15-eq17 written with nalgebra's full products, as before the
    /// entry-wise form: the reference of the bit-identity test.
    fn reference(model: &Model, kin: &ArmKinematics) -> InertiaParams {
        let ms = model.mass_total();
        let mut out = InertiaParams::default();
        let (mut sum_p, mut sum_v, mut sum_a) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
        let eye = Mat3::identity();
        for (j, link) in model.links().iter().enumerate() {
            let (p, v, a) = (kin.p_c_b[j], kin.v_c_b[j], kin.a_c_b[j]);
            let (w, wd, ib) = (kin.omega_b[j], kin.alpha_b[j], kin.inertia_b[j]);
            let m = link.mass;
            sum_p += p * m;
            sum_v += v * m;
            sum_a += a * m;
            out.i_man_b += ib + (eye * p.norm_squared() - p * p.transpose()) * m;
            let sw = crate::rotation::skew(&w);
            let ib_dot = sw * ib - ib * sw;
            out.i_man_dot_b +=
                ib_dot + (eye * (2.0 * p.dot(&v)) - v * p.transpose() - p * v.transpose()) * m;
            out.l_man_b += p.cross(&v) * m + ib * w;
            out.l_man_dot_b += p.cross(&a) * m + ib_dot * w + ib * wd;
        }
        out.r_oc_b = sum_p / ms;
        out.r_oc_dot_b = sum_v / ms;
        out.r_oc_ddot_b = sum_a / ms;
        out
    }

    #[test]
    fn symmetric_form_equals_the_full_products_to_round_off() {
        let mut worst: Real = 0.0;
        crate::arm::tests::for_each_exact_state(|m, _, k, _| {
            let (a, b) = (InertiaParams::from_kinematics(m, k), reference(m, k));
            let rel = |x: &[Real], y: &[Real]| {
                let scale = x.iter().fold(Real::MIN_POSITIVE, |s, v| s.max(v.abs()));
                x.iter()
                    .zip(y)
                    .fold(0.0, |d: Real, (u, v)| d.max((u - v).abs() / scale))
            };
            worst = [
                rel(a.r_oc_b.as_slice(), b.r_oc_b.as_slice()),
                rel(a.r_oc_dot_b.as_slice(), b.r_oc_dot_b.as_slice()),
                rel(a.r_oc_ddot_b.as_slice(), b.r_oc_ddot_b.as_slice()),
                rel(a.i_man_b.as_slice(), b.i_man_b.as_slice()),
                rel(a.i_man_dot_b.as_slice(), b.i_man_dot_b.as_slice()),
                rel(a.l_man_b.as_slice(), b.l_man_b.as_slice()),
                rel(a.l_man_dot_b.as_slice(), b.l_man_dot_b.as_slice()),
            ]
            .into_iter()
            .fold(worst, Real::max);
            assert_eq!(a.i_man_b, a.i_man_b.transpose());
            assert_eq!(a.i_man_dot_b, a.i_man_dot_b.transpose());
        });
        // Measured 2.2 ulps of the field's largest entry (f32: 2.3);
        // the margin is 2x.
        assert!(worst < 5.0 * Real::EPSILON, "{}", worst / Real::EPSILON);
    }
}
