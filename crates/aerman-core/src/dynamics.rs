//! The coupled rigid-body dynamics of UAV and arm (eq12/eq13 with the exact
//! arm momentum): the system's spatial inertia about O and the accelerations
//! that a rotor wrench produces. The velocity-product terms come from
//! [`crate::disturbance::MotionTerms`], the one source shared with eq20/eq21.

use crate::disturbance::MotionTerms;
use crate::inertia::InertiaParams;
use crate::model::Model;
use crate::{Mat3, Real, Vec3};
use nalgebra::SMatrix;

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
#[cfg_attr(aerman_size, inline(never))]
#[cfg_attr(not(aerman_size), inline(always))]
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
    // Rᵀ g e3: R's third row times g (the products by e3's zeros left out).
    let g_b = Vec3::new(rot_nb.m31, rot_nb.m32, rot_nb.m33) * model.gravity();
    // m_s Rᵀ g e3 − F_t e3 − m_s (ω×(ω×r) + 2ω×ṙ + r̈) (−F_t e3's zeros left out).
    let (gm, acc) = (
        g_b * ms,
        (t.centripetal_b + t.coriolis_b + ip.r_oc_ddot_b) * ms,
    );
    let rhs1 = Vec3::new(gm.x - acc.x, gm.y - acc.y, (-thrust + gm.z) - acc.z);
    let rhs2 = torque_b - gyro_b - t.gyro_b - t.inertia_rate_b + r.cross(&g_b) * ms
        - t.momentum_transport_b
        - ip.l_man_dot_b;
    #[cfg(not(aerman_size))]
    let (a_b, wd_b) = {
        let j = model.uav().inertia_b + ip.i_man_b;
        solve_spatial(ms, &(r * ms), &j, &rhs1, &rhs2)?
    };
    // A size build (firmware) links the one Cholesky kernel (the same values).
    #[cfg(aerman_size)]
    let (a_b, wd_b) = {
        let mut rhs = nalgebra::SVector::<Real, 6>::zeros();
        rhs.fixed_rows_mut::<3>(0).copy_from(&rhs1);
        rhs.fixed_rows_mut::<3>(3).copy_from(&rhs2);
        let sol = crate::cholesky::solve(&spatial_inertia(model, ip), &rhs)?;
        let head = |i: usize| sol.get(i).copied().unwrap_or(0.0);
        (
            Vec3::new(head(0), head(1), head(2)),
            Vec3::new(head(3), head(4), head(5)),
        )
    };
    Some((mv(rot_nb, &a_b), wd_b))
}

/// `M [a; ω̇] = [b1; b2]` for the spatial inertia `M` of [`spatial_inertia`]
/// (`ms` the system mass, `mr = m_s r`, `j = I_b + I_man`): the Cholesky
/// solve `cholesky::solve(M, b)`, operation for operation, with the
/// products by the exact zeros of `M`'s blocks `m_s 1` and `m_s [r]×` left
/// out (the same values; only the sign of a zero result could differ).
/// `None` when a pivot is not positive (as `cholesky::solve`). Outside a
/// size build (`aerman_size`, which calls `cholesky::solve`, one kernel for
/// every solve of the firmware).
#[cfg(any(test, not(aerman_size)))]
#[inline(always)]
fn solve_spatial(ms: Real, mr: &Vec3, j: &Mat3, b1: &Vec3, b2: &Vec3) -> Option<(Vec3, Vec3)> {
    let pivot = |d: Real| (d > 0.0).then(|| crate::math::sqrt(d));
    // L's columns 0-2: (s, 0, 0, 0, z/s, −y/s), (s, 0, −z/s, 0, x/s),
    // (s, y/s, −x/s, 0) with s = √m_s, (x, y, z) = m_s r.
    let s = pivot(ms)?;
    let (l40, l50) = (mr.z / s, -mr.y / s);
    let (l31, l51) = (-mr.z / s, mr.x / s);
    let (l32, l42) = (mr.y / s, -mr.x / s);
    let l33 = pivot((j.m11 - l31 * l31) - l32 * l32)?;
    let l43 = (j.m21 - l32 * l42) / l33;
    let l53 = (j.m31 - l31 * l51) / l33;
    let l44 = pivot(((j.m22 - l40 * l40) - l42 * l42) - l43 * l43)?;
    let l54 = ((j.m32 - l40 * l50) - l43 * l53) / l44;
    let l55 = pivot((((j.m33 - l50 * l50) - l51 * l51) - l53 * l53) - l54 * l54)?;
    // Forward: L y = b.
    let y0 = b1.x / s;
    let y1 = b1.y / s;
    let y2 = b1.z / s;
    let y3 = ((b2.x - y1 * l31) - y2 * l32) / l33;
    let y4 = (((b2.y - y0 * l40) - y2 * l42) - y3 * l43) / l44;
    let y5 = ((((b2.z - y0 * l50) - y1 * l51) - y3 * l53) - y4 * l54) / l55;
    // Back: Lᵀ x = y (each dot product from 0.0 upwards).
    let x5 = (y5 - 0.0) / l55;
    let x4 = (y4 - (0.0 + l54 * x5)) / l44;
    let x3 = (y3 - ((0.0 + l43 * x4) + l53 * x5)) / l33;
    let x2 = (y2 - ((0.0 + l32 * x3) + l42 * x4)) / s;
    let x1 = (y1 - ((0.0 + l31 * x3) + l51 * x5)) / s;
    let x0 = (y0 - ((0.0 + l40 * x4) + l50 * x5)) / s;
    Some((Vec3::new(x0, x1, x2), Vec3::new(x3, x4, x5)))
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::ArmKinematics;
    use crate::disturbance::{BodyMotion, Disturbance, TauForm};
    use crate::fixtures::paper_model as paper;
    use crate::rotation::EulerTrig;

    /// The structured solve gives `cholesky::solve` of the spatial inertia's
    /// values exactly (`==`: a zero may differ in sign), on every path's
    /// models and joint states, and for an arbitrary right-hand side.
    #[test]
    fn structured_solve_equals_the_cholesky_solve() {
        use nalgebra::SVector;
        crate::arm::tests::for_each_exact_state(|m, s, k, _| {
            let ip = InertiaParams::from_kinematics(m, k);
            let t = s as Real;
            let b1 = Vec3::new(0.3 * t - 2.0, 9.0 - t, -40.0 + 0.1 * t);
            let b2 = Vec3::new(-0.7 + 0.2 * t, 0.05 * t, 1.5 - 0.3 * t);
            let ms = m.mass_total();
            let j = m.uav().inertia_b + ip.i_man_b;
            let (a, wd) = solve_spatial(ms, &(ip.r_oc_b * ms), &j, &b1, &b2).unwrap();
            let rhs = SVector::<Real, 6>::new(b1.x, b1.y, b1.z, b2.x, b2.y, b2.z);
            let want = crate::cholesky::solve(&spatial_inertia(m, &ip), &rhs).unwrap();
            let got = SVector::<Real, 6>::new(a.x, a.y, a.z, wd.x, wd.y, wd.z);
            assert_eq!(got, want, "model with {} links, sample {s}", m.n_links());
        });
    }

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
