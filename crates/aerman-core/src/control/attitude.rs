//! The attitude loop: eq32's rows for `ν2 = K₂ x + Φ̈_d` (rad/s²) and the
//! feedback-linearising torque of eq28,
//! `τ = I_b T⁻¹(ν2 − Ṫ ω) + ω × I_b ω − τ̂_dis` (Σ_B, N m;
//! `docs/derivations.md#eq28`).

use super::GainMatrix;
use crate::{Mat3, Real, Vec3};
use nalgebra::SVector;

/// Wrap an angle (rad) to (−π, π].
pub fn wrap_pi(a: Real) -> Real {
    crate::math::wrap_pi(a)
}

/// `e_Φ = Φ − Φ_d` (rad), the yaw error wrapped to (−π, π].
pub(crate) fn attitude_error(euler: &Vec3, euler_d: &Vec3) -> Vec3 {
    let mut e = euler - euler_d;
    e.z = wrap_pi(e.z);
    e
}

/// eq32's rotational rows: `ν2 = K₂ x + Φ̈_d`, rad/s².
pub(crate) fn nu2(k: &GainMatrix, x: &SVector<Real, 12>, euler_accel_d: &Vec3) -> Vec3 {
    k.fixed_rows::<3>(3) * x + euler_accel_d
}

/// The whole vehicle's inertia about its centre of mass C, kg m², Σ_B
/// (`docs/derivations.md#whole-inertia`):
/// `I_C = I_b + I_man − m_s (|r_oc|² 1 − r_oc r_ocᵀ)`, with `I_b` the
/// UAV's inertia about O, `I_man` and `r_oc` (m) the arm's inertia about O
/// and the system CoM offset of this step, `m_s` the total mass (kg).
/// eq28 multiplies `ν2` by it when the `ω̇_b` terms are not compensated
/// (`ControllerConfig::compensate_angular_acceleration`).
pub(crate) fn whole_inertia(ib: &Mat3, i_man: &Mat3, r_oc: &Vec3, ms: Real) -> Mat3 {
    let shift = Mat3::identity() * r_oc.norm_squared() - r_oc * r_oc.transpose();
    ib + i_man - shift * ms
}

/// eq28's three terms and their sum, N m, Σ_B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Torque {
    /// `I_b T⁻¹(ν2 − Ṫ ω)`.
    pub linearising_b: Vec3,
    /// `ω × I_b ω`.
    pub gyro_b: Vec3,
    /// `−τ̂_dis`.
    pub compensation_b: Vec3,
    /// The sum.
    pub total_b: Vec3,
}

/// eq28 for the inertia `ib` (kg m², Σ_B: the UAV's `I_b`, or
/// [`whole_inertia`]), `T⁻¹` and `Ṫ` at the
/// measured attitude, the body rate `omega` (rad/s), its gyroscopic torque
/// `gyro_b` = `ω × I_b ω` (N m, Σ_B), `ν2` and `τ̂_dis`.
pub(crate) fn torque(
    ib: &Mat3,
    t_inv: &Mat3,
    t_dot: &Mat3,
    omega: &Vec3,
    gyro_b: &Vec3,
    nu2: &Vec3,
    tau_hat: &Vec3,
) -> Torque {
    let mv = crate::math::mat_vec;
    let linearising_b = mv(ib, &mv(t_inv, &(nu2 - mv(t_dot, omega))));
    let gyro_b = *gyro_b;
    let compensation_b = -tau_hat;
    Torque {
        linearising_b,
        gyro_b,
        compensation_b,
        total_b: linearising_b + gyro_b + compensation_b,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_to_half_open_interval() {
        let pi = crate::math::consts::PI;
        assert_eq!(wrap_pi(pi), pi);
        assert_eq!(wrap_pi(-pi), pi);
        assert!((wrap_pi(3.0 * pi / 2.0) + pi / 2.0).abs() < crate::tol::scaled(1e-12));
        let e = attitude_error(&Vec3::new(0.1, 0.0, 3.0), &Vec3::new(0.0, 0.0, -3.0));
        assert!((e.z - (6.0 - 2.0 * pi)).abs() < crate::tol::scaled(1e-12));
    }

    #[test]
    fn torque_terms_add_up() {
        let ib = Mat3::from_diagonal(&Vec3::new(0.09, 0.09, 0.16));
        let w = Vec3::new(0.3, -0.2, 0.1);
        let t = torque(
            &ib,
            &Mat3::identity(),
            &Mat3::zeros(),
            &w,
            &w.cross(&(ib * w)),
            &Vec3::new(1.0, 2.0, 3.0),
            &Vec3::new(0.01, 0.0, -0.02),
        );
        assert!((t.linearising_b - Vec3::new(0.09, 0.18, 0.48)).norm() < crate::tol::scaled(1e-15));
        assert_eq!(t.compensation_b, Vec3::new(-0.01, 0.0, 0.02));
        assert_eq!(t.total_b, t.linearising_b + t.gyro_b + t.compensation_b);
    }

    /// `I_C` against an independent construction: the inertia about O of a
    /// point mass `m` at `r`, `m (|r|² 1 − r rᵀ)`, written element by
    /// element (`I_xx = m (y² + z²)`, `I_xy = −m x y`, …) and removed from
    /// `I_b + I_man` (parallel-axis theorem). To round-off (1e-15 of ~0.1).
    #[test]
    fn whole_inertia_is_the_parallel_axis_shift() {
        let ib = Mat3::new(0.09, 0.001, 0.0, 0.001, 0.08, 0.002, 0.0, 0.002, 0.16);
        let i_man = Mat3::new(
            0.03, -0.002, 0.004, -0.002, 0.035, 0.001, 0.004, 0.001, 0.01,
        );
        let (x, y, z) = (0.01, -0.02, 0.08);
        let m = 2.5;
        let point = Mat3::new(
            m * (y * y + z * z),
            -m * x * y,
            -m * x * z,
            -m * x * y,
            m * (x * x + z * z),
            -m * y * z,
            -m * x * z,
            -m * y * z,
            m * (x * x + y * y),
        );
        let want = ib + i_man - point;
        let got = whole_inertia(&ib, &i_man, &Vec3::new(x, y, z), m);
        assert!(
            (got - want).norm() < crate::tol::scaled(1e-15),
            "{got} vs {want}"
        );
        // No arm, no offset: the UAV's own inertia.
        assert_eq!(whole_inertia(&ib, &Mat3::zeros(), &Vec3::zeros(), m), ib);
    }
}
