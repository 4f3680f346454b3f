//! The arm's coupling as a disturbance on the UAV (eq19-eq21).

use crate::inertia::InertiaParams;
use crate::model::Model;
use crate::{Mat3, Vec3};

/// Which angular-momentum model `τ_dis` uses.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TauForm {
    /// eq21 with eq9: `L_man ≈ (m_s²/m_man) r_oc × ṙ_oc`
    /// (`docs/derivations.md#eq9`).
    #[default]
    Paper = 0,
    /// `L_man = Σ (m_j p_cj × v_cj + R_j I_j R_jᵀ ω_j)`: exact
    /// (`docs/derivations.md#eq21`).
    Exact = 1,
}

/// The UAV's motion that the disturbance depends on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyMotion {
    /// `^I R_B` (eq18).
    pub rot_nb: Mat3,
    /// `ω_b`, rad/s, Σ_B.
    pub omega_b: Vec3,
    /// `ω̇_b`, rad/s², Σ_B.
    pub omega_dot_b: Vec3,
    /// `v̇_b`, the UAV's acceleration in Σ_I (NED), m/s² — not the
    /// accelerometer's specific force.
    pub v_dot_n: Vec3,
}

/// `F_dis`, `τ_dis` and each term's contribution.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Disturbance {
    /// eq20: `F_dis`, Σ_I (NED), N.
    pub f_dis_n: Vec3,
    /// eq21 (or exact): `^B τ_dis`, Σ_B, about O, N m.
    pub tau_dis_b: Vec3,
    /// `-I_man ω̇_b`, N m, Σ_B.
    pub tau_inertial_b: Vec3,
    /// `-ω_b × (I_man ω_b)`, N m, Σ_B.
    pub tau_gyro_b: Vec3,
    /// `-İ_man ω_b`, N m, Σ_B.
    pub tau_inertia_rate_b: Vec3,
    /// `m_s r_oc × Rᵀ(g e3 − v̇_b)`: gravity and frame acceleration, N m, Σ_B.
    pub tau_gravity_b: Vec3,
    /// `-ω_b × L_man − L̇_man` (with `L_man` per [`TauForm`]), N m, Σ_B.
    pub tau_momentum_b: Vec3,
    /// The part of `f_dis_n` proportional to the UAV's angular
    /// acceleration, `-m_s R (ω̇_b × r_oc)`, N, Σ_I (NED); its torque
    /// counterpart is `tau_inertial_b`
    /// (`ControllerConfig::compensate_angular_acceleration`).
    pub f_angular_accel_n: Vec3,
}

/// The terms of eq20 and eq21 (exact form) that depend on the arm's motion
/// and `ω_b` only, not on the UAV's accelerations `ω̇_b`, `v̇_b`: the one
/// source of these products, used by [`Disturbance::compute`] and by
/// `estimator::model_accelerations` (which moves the acceleration terms to
/// the left of eq12/eq13). All in Σ_B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionTerms {
    /// `ω_b × (ω_b × r_oc)`, centripetal, m/s².
    pub centripetal_b: Vec3,
    /// `2 ω_b × ṙ_oc`, Coriolis, m/s².
    pub coriolis_b: Vec3,
    /// `ω_b × (I_man ω_b)`, N m.
    pub gyro_b: Vec3,
    /// `İ_man ω_b`, N m.
    pub inertia_rate_b: Vec3,
    /// `ω_b × L_man` with the exact `L_man`, N m.
    pub momentum_transport_b: Vec3,
}

impl MotionTerms {
    /// The products at the inertia parameters `ip` and body rate `omega_b`
    /// (rad/s, Σ_B).
    #[cfg_attr(not(aerman_size), inline(always))]
    pub fn new(ip: &InertiaParams, omega_b: &Vec3) -> Self {
        let w = omega_b;
        Self {
            centripetal_b: w.cross(&w.cross(&ip.r_oc_b)),
            coriolis_b: w.cross(&ip.r_oc_dot_b) * 2.0,
            gyro_b: w.cross(&(ip.i_man_b * w)),
            inertia_rate_b: ip.i_man_dot_b * w,
            momentum_transport_b: w.cross(&ip.l_man_b),
        }
    }
}

impl Disturbance {
    /// eq20 and eq21, or the exact form (`docs/derivations.md#eq21`).
    #[cfg_attr(not(aerman_size), inline(always))]
    pub fn compute(model: &Model, ip: &InertiaParams, m: &BodyMotion, form: TauForm) -> Self {
        let ms = model.mass_total();
        let w = m.omega_b;
        let r = ip.r_oc_b;
        let t = MotionTerms::new(ip, &w);
        // eq20: F_dis = -m_s R (ω×(ω×r) + ω̇×r + 2ω×ṙ + r̈)
        let a_rel_b = t.centripetal_b + m.omega_dot_b.cross(&r) + t.coriolis_b + ip.r_oc_ddot_b;
        let f_dis_n = m.rot_nb * a_rel_b * (-ms);
        let tau_inertial_b = -(ip.i_man_b * m.omega_dot_b);
        let tau_gyro_b = -t.gyro_b;
        let tau_inertia_rate_b = -t.inertia_rate_b;
        let g_n = Vec3::new(0.0, 0.0, model.gravity());
        let tau_gravity_b = r.cross(&m.rot_nb.tr_mul(&(g_n - m.v_dot_n))) * ms;
        let tau_momentum_b = match form {
            TauForm::Paper => {
                let k = ms * ms / model.mass_arm();
                -(r.cross(&ip.r_oc_ddot_b) * k) - w.cross(&r.cross(&ip.r_oc_dot_b)) * k
            }
            TauForm::Exact => -t.momentum_transport_b - ip.l_man_dot_b,
        };
        Self {
            f_dis_n,
            tau_dis_b: tau_inertial_b
                + tau_gyro_b
                + tau_inertia_rate_b
                + tau_gravity_b
                + tau_momentum_b,
            tau_inertial_b,
            tau_gyro_b,
            tau_inertia_rate_b,
            tau_gravity_b,
            tau_momentum_b,
            f_angular_accel_n: m.rot_nb * m.omega_dot_b.cross(&r) * (-ms),
        }
    }
}
