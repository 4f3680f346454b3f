//! Variable inertia parameters (eq15-eq17) and the arm's relative angular
//! momentum. All in Σ_B, about O, relative to the UAV body.

use crate::arm::ArmKinematics;
use crate::model::Model;
use crate::rotation::skew;
use crate::{Mat3, Vec3};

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

impl InertiaParams {
    /// Compute from the kinematics of the same instant.
    pub fn from_kinematics(model: &Model, kin: &ArmKinematics) -> Self {
        let ms = model.mass_total();
        let mut out = Self::default();
        let mut sum_p = Vec3::zeros();
        let mut sum_v = Vec3::zeros();
        let mut sum_a = Vec3::zeros();
        let it = model
            .links()
            .iter()
            .zip(kin.p_c_b.iter())
            .zip(kin.v_c_b.iter())
            .zip(kin.a_c_b.iter())
            .zip(kin.omega_b.iter())
            .zip(kin.alpha_b.iter())
            .zip(kin.inertia_b.iter());
        let eye = Mat3::identity();
        for ((((((link, p), v), a), w), wd), ib) in it {
            let m = link.mass;
            sum_p += p * m;
            sum_v += v * m;
            sum_a += a * m;
            // eq16: rotated link inertia + parallel-axis term.
            out.i_man_b += ib + (eye * p.norm_squared() - p * p.transpose()) * m;
            // eq17: d/dt (R I Rᵀ) = [ω]× R I Rᵀ − R I Rᵀ [ω]×.
            let sw = skew(w);
            let ib_dot = sw * ib - ib * sw;
            out.i_man_dot_b +=
                ib_dot + (eye * (2.0 * p.dot(v)) - v * p.transpose() - p * v.transpose()) * m;
            out.l_man_b += p.cross(v) * m + ib * w;
            out.l_man_dot_b += p.cross(a) * m + ib_dot * w + ib * wd;
        }
        out.r_oc_b = sum_p / ms;
        out.r_oc_dot_b = sum_v / ms;
        out.r_oc_ddot_b = sum_a / ms;
        out
    }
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
}
