//! The payload's regressor (`docs/derivations.md#payload`): the wrench the
//! rotors must add for a point mass `m_p` at `c_p` (Σ_j of the holding
//! link) is `Φ θ` with `θ = (m_p, m_p c_p)`, plus in the moment a term
//! quadratic in `c_p` (the point mass's own rotational inertia about the
//! link origin), and the residual of the measured rotor wrench against a
//! model's prediction. All in Σ_B, about O.

use crate::arm::ArmKinematics;
use crate::disturbance::{BodyMotion, Disturbance, TauForm};
use crate::inertia::InertiaParams;
use crate::model::Model;
use crate::rotation::skew;
use crate::{Mat3, Real, Vec3};
use nalgebra::{SMatrix, SVector};

/// Parameter vector `θ = (m_p, m_p c_p)`: kg, kg m (Σ_j).
pub type Theta = SVector<Real, 4>;
/// Rows `(ΔF_b, ΔM_b)` of the regressor, N and N m per unit of `θ`.
pub type Regressor = SMatrix<Real, 6, 4>;

/// Kinematics of link `j` that the regressor needs, Σ_B relative to O.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkMotion {
    /// `^B R_j`.
    pub rot: Mat3,
    /// `^B o_j`, m.
    pub origin: Vec3,
    /// `f_b + A(o_j)`: specific force plus the acceleration of the link
    /// origin relative to O (`A` as in `docs/derivations.md#payload`), m/s².
    pub accel_origin: Vec3,
    /// `M = [ω]² + [ω̇] + 2[ω][ω_j] + [α_j] + [ω_j]²`: `M u` is the part of
    /// `A` of a point `u` fixed in Σ_j, 1/s².
    pub m: Mat3,
}

impl LinkMotion {
    /// Link `j` (0-based) of kinematics `kin` of `model`, body rate `ω_b`
    /// (rad/s), its rate `ω̇_b` (rad/s²) and the specific force `f_b`
    /// (m/s²), all Σ_B. `None` for a link past the arm.
    pub fn new(
        model: &Model,
        kin: &ArmKinematics,
        j: usize,
        omega_b: &Vec3,
        omega_dot_b: &Vec3,
        f_b: &Vec3,
    ) -> Option<Self> {
        let link = model.links().get(j)?;
        let rot = *kin.rot_b.get(j)?;
        let (p, v, a) = (kin.p_c_b.get(j)?, kin.v_c_b.get(j)?, kin.a_c_b.get(j)?);
        let (wj, aj) = (kin.omega_b.get(j)?, kin.alpha_b.get(j)?);
        let (sw, swj) = (skew(omega_b), skew(wj));
        let m = sw * sw + skew(omega_dot_b) + sw * swj * 2.0 + skew(aj) + swj * swj;
        let w = omega_b;
        let a_com = w.cross(&w.cross(p)) + omega_dot_b.cross(p) + w.cross(v) * 2.0 + a;
        Some(Self {
            rot,
            origin: *kin.origin_b.get(j)?,
            accel_origin: f_b + a_com - m * (rot * link.com_j),
            m,
        })
    }

    /// `Φ`: `ΔF_b = Φ_F θ` (rows 0..3) and the part of `ΔM_b` linear in `θ`
    /// (rows 3..6).
    pub fn regressor(&self) -> Regressor {
        let mut phi = Regressor::zeros();
        let mr = self.m * self.rot;
        let mut phi_f = SMatrix::<Real, 3, 4>::zeros();
        phi_f
            .fixed_view_mut::<3, 1>(0, 0)
            .copy_from(&self.accel_origin);
        phi_f.fixed_view_mut::<3, 3>(0, 1).copy_from(&mr);
        let mut phi_t = skew(&self.origin) * phi_f;
        let cross_a = -skew(&self.accel_origin) * self.rot;
        for c in 0..3 {
            for r in 0..3 {
                if let (Some(d), Some(v)) = (phi_t.get_mut((r, c + 1)), cross_a.get((r, c))) {
                    *d += *v;
                }
            }
        }
        phi.fixed_view_mut::<3, 4>(0, 0).copy_from(&phi_f);
        phi.fixed_view_mut::<3, 4>(3, 0).copy_from(&phi_t);
        phi
    }

    /// The quadratic part of `ΔM_b`: `(R_j s) × (M R_j s) / m_p` with
    /// `s = m_p c_p`, N m; zero for `m_p ≤ mass_floor` (kg).
    pub fn moment_quadratic(&self, theta: &Theta, mass_floor: Real) -> Vec3 {
        let m = theta.x;
        if m.is_nan() || m <= mass_floor {
            return Vec3::zeros();
        }
        let u = self.rot * Vec3::new(theta.y, theta.z, theta.w);
        u.cross(&(self.m * u)) / m
    }
}

/// The rotor wrench `(F_b, τ_b)` (N along Σ_B, N m about O) that `model`
/// predicts for the motion: `F_b = m_s f_b − Rᵀ F_dis`,
/// `τ_b = I_b ω̇ + ω × I_b ω − τ_dis` (eq19 solved for the rotors, exact
/// arm momentum).
pub fn predicted_wrench(
    model: &Model,
    ip: &InertiaParams,
    rot_nb: &Mat3,
    omega_b: &Vec3,
    omega_dot_b: &Vec3,
    f_b: &Vec3,
) -> (Vec3, Vec3) {
    let motion = BodyMotion {
        rot_nb: *rot_nb,
        omega_b: *omega_b,
        omega_dot_b: *omega_dot_b,
        v_dot_n: rot_nb * f_b + Vec3::new(0.0, 0.0, model.gravity()),
    };
    let d = Disturbance::compute(model, ip, &motion, TauForm::Exact);
    let ib = model.uav().inertia_b;
    let f = f_b * model.mass_total() - rot_nb.transpose() * d.f_dis_n;
    let t = ib * omega_dot_b + omega_b.cross(&(ib * omega_b)) - d.tau_dis_b;
    (f, t)
}
