//! The coupled rigid-body dynamics of UAV and arm (eq12/eq13 with the exact
//! arm momentum): the system's spatial inertia about O and the accelerations
//! that a rotor wrench produces. The velocity-product terms come from
//! [`crate::disturbance::MotionTerms`], the one source shared with eq20/eq21.

use crate::disturbance::MotionTerms;
use crate::inertia::InertiaParams;
use crate::model::Model;
use crate::{Mat3, Real, Vec3};
use nalgebra::{SMatrix, SVector, Vector3};

/// The whole system's spatial inertia about O in Σ_B, acting on `(a_b, ω̇_b)`:
/// `[[m_s 1, −m_s [r]×], [m_s [r]×, I_b + I_man]]` with `r` the CoM offset.
pub(crate) fn spatial_inertia(model: &Model, ip: &InertiaParams) -> SMatrix<Real, 6, 6> {
    let ms = model.mass_total();
    let r = &ip.r_oc_b;
    // m_s [r]× (the entries of `skew(r) * m_s`).
    let (x, y, z) = (r.x * ms, r.y * ms, r.z * ms);
    let j = model.uav().inertia_b + ip.i_man_b;
    #[rustfmt::skip]
    let m = SMatrix::<Real, 6, 6>::new(
        ms, 0.0, 0.0, 0.0, z, -y,
        0.0, ms, 0.0, -z, 0.0, x,
        0.0, 0.0, ms, y, -x, 0.0,
        0.0, -z, y, j.m11, j.m12, j.m13,
        z, 0.0, -x, j.m21, j.m22, j.m23,
        -y, x, 0.0, j.m31, j.m32, j.m33,
    );
    m
}

/// eq12/eq13 with the exact arm momentum solved for `(v̇_n, ω̇_b)` given the
/// rotor wrench: `M [a_b; ω̇_b] = rhs` with `M` the spatial inertia about O.
pub fn model_accelerations(
    model: &Model,
    ip: &InertiaParams,
    rot_nb: &Mat3,
    omega_b: &Vec3,
    thrust: Real,
    torque_b: &Vec3,
) -> Option<(Vec3, Vec3)> {
    let gyro = uav_gyro_b(model, omega_b);
    accelerations(model, ip, rot_nb, omega_b, &gyro, thrust, torque_b)
}

/// The UAV's gyroscopic torque `ω × I_b ω` at the body rate `omega_b`
/// (rad/s), N m, Σ_B (eq28's term; the same product in the estimator's
/// model and the control law).
pub(crate) fn uav_gyro_b(model: &Model, omega_b: &Vec3) -> Vec3 {
    omega_b.cross(&crate::math::mat_vec(&model.uav().inertia_b, omega_b))
}

/// [`model_accelerations`] given `gyro_b` = [`uav_gyro_b`] at `omega_b`.
#[inline(never)]
pub(crate) fn accelerations(
    model: &Model,
    ip: &InertiaParams,
    rot_nb: &Mat3,
    omega_b: &Vec3,
    gyro_b: &Vec3,
    thrust: Real,
    torque_b: &Vec3,
) -> Option<(Vec3, Vec3)> {
    let ms = model.mass_total();
    let w = omega_b;
    let r = &ip.r_oc_b;
    let t = MotionTerms::new(ip, w);
    let mv = crate::math::mat_vec;
    let g_b = mv(&rot_nb.transpose(), &Vec3::new(0.0, 0.0, model.gravity()));
    let rhs1 = Vec3::new(0.0, 0.0, -thrust) + g_b * ms
        - (t.centripetal_b + t.coriolis_b + ip.r_oc_ddot_b) * ms;
    let rhs2 = torque_b - gyro_b - t.gyro_b - t.inertia_rate_b + r.cross(&g_b) * ms
        - t.momentum_transport_b
        - ip.l_man_dot_b;
    let mut rhs = SVector::<Real, 6>::zeros();
    rhs.fixed_rows_mut::<3>(0).copy_from(&rhs1);
    rhs.fixed_rows_mut::<3>(3).copy_from(&rhs2);
    let sol = crate::cholesky::solve(&spatial_inertia(model, ip), &rhs)?;
    let a_b: Vector3<Real> = sol.fixed_rows::<3>(0).into_owned();
    let wd_b: Vector3<Real> = sol.fixed_rows::<3>(3).into_owned();
    Some((mv(rot_nb, &a_b), wd_b))
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::ArmKinematics;
    use crate::disturbance::{BodyMotion, Disturbance, TauForm};
    use crate::fixtures::paper_model as paper;
    use crate::rotation::EulerTrig;

    /// The model accelerations satisfy eq19 with the exact disturbance.
    #[test]
    fn model_accelerations_satisfy_eq19() {
        let m = paper();
        let mut k = ArmKinematics::default();
        k.update(&m, &[0.4, -0.8], &[1.2, -0.7], Some(&[3.0, -5.0]))
            .unwrap();
        let ip = InertiaParams::from_kinematics(&m, &k);
        let rot = EulerTrig::new(&Vec3::new(0.1, -0.2, 0.7)).rotation();
        let w = Vec3::new(0.3, -0.5, 0.2);
        let (thrust, tau) = (52.0, Vec3::new(0.4, -0.3, 0.05));
        let (vd, wd) = model_accelerations(&m, &ip, &rot, &w, thrust, &tau).unwrap();
        let d = Disturbance::compute(
            &m,
            &ip,
            &BodyMotion {
                rot_nb: rot,
                omega_b: w,
                omega_dot_b: wd,
                v_dot_n: vd,
            },
            TauForm::Exact,
        );
        let ib = m.uav().inertia_b;
        let res_rot = ib * wd + w.cross(&(ib * w)) - tau - d.tau_dis_b;
        let ms = m.mass_total();
        let res_lin = vd * ms + rot * Vec3::new(0.0, 0.0, thrust)
            - Vec3::new(0.0, 0.0, ms * m.gravity())
            - d.f_dis_n;
        assert!(res_rot.norm() < crate::tol::scaled(1e-12), "{res_rot}");
        assert!(res_lin.norm() < crate::tol::scaled(1e-12), "{res_lin}");
    }
}
