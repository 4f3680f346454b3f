//! The payload's regressor (`docs/derivations.md#payload`): the wrench the
//! rotors must add for a point mass `m_p` at `c_p` (Σ_j of the holding
//! link) is `Φ θ` with `θ = (m_p, m_p c_p)`, plus in the moment a term
//! quadratic in `c_p` (the point mass's own rotational inertia about the
//! link origin), and the residual of the measured rotor wrench against a
//! model's prediction. All in Σ_B, about O.

use crate::arm::ArmKinematics;
use crate::disturbance::{BodyMotion, Disturbance, TauForm};
use crate::inertia::InertiaParams;
use crate::math::{mat_mul, mat_vec};
use crate::model::Model;
use crate::rotation::skew;
use crate::{Mat3, Real, Vec3};
use nalgebra::{SMatrix, SVector};

/// `a × b` (nalgebra's), out of line: the payload's code links one copy.
#[inline(never)]
fn cross(a: &Vec3, b: &Vec3) -> Vec3 {
    a.cross(b)
}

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
        let m = mat_mul(&sw, &sw)
            + skew(omega_dot_b)
            + mat_mul(&sw, &swj) * 2.0
            + skew(aj)
            + mat_mul(&swj, &swj);
        let w = omega_b;
        let a_com = cross(w, &cross(w, p)) + cross(omega_dot_b, p) + cross(w, v) * 2.0 + a;
        Some(Self {
            rot,
            origin: *kin.origin_b.get(j)?,
            accel_origin: f_b + a_com - mat_vec(&m, &mat_vec(&rot, &link.com_j)),
            m,
        })
    }

    /// `Φ`: `ΔF_b = Φ_F θ` (rows 0..3) and the part of `ΔM_b` linear in `θ`
    /// (rows 3..6).
    pub fn regressor(&self) -> Regressor {
        let mr = mat_mul(&self.m, &self.rot);
        let so = skew(&self.origin);
        // Moment rows: `o_j ×` the force rows, and `−[a_o]× R_j` on the
        // first moment's columns.
        let t0 = mat_vec(&so, &self.accel_origin);
        let t = mat_mul(&so, &mr) + mat_mul(&-skew(&self.accel_origin), &self.rot);
        let mut phi = Regressor::zeros();
        phi.fixed_view_mut::<3, 1>(0, 0)
            .copy_from(&self.accel_origin);
        phi.fixed_view_mut::<3, 3>(0, 1).copy_from(&mr);
        phi.fixed_view_mut::<3, 1>(3, 0).copy_from(&t0);
        phi.fixed_view_mut::<3, 3>(3, 1).copy_from(&t);
        phi
    }

    /// The quadratic part of `ΔM_b`: `m_p u × (M u)`, `u = R_j c_p`,
    /// `c_p = s/m_p` (`= (R_j s) × (M R_j s) / m_p`), N m; zero for
    /// `m_p ≤ mass_floor` (kg), `c_p` scaled down to `max_radius` (m) at
    /// most (a small, uncertain mass makes `s/m_p` meaningless).
    pub fn moment_quadratic(&self, theta: &Theta, mass_floor: Real, max_radius: Real) -> Vec3 {
        let m = theta.x;
        if m.is_nan() || m <= mass_floor {
            return Vec3::zeros();
        }
        let mut c = Vec3::new(theta.y, theta.z, theta.w) / m;
        let r = c.norm();
        if r > max_radius {
            c *= max_radius / r;
        }
        let u = mat_vec(&self.rot, &c);
        cross(&u, &mat_vec(&self.m, &u)) * m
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
        v_dot_n: mat_vec(rot_nb, f_b) + Vec3::new(0.0, 0.0, model.gravity()),
    };
    let d = Disturbance::compute(model, ip, &motion, TauForm::Exact);
    let ib = model.uav().inertia_b;
    let f = f_b * model.mass_total() - mat_vec(&rot_nb.transpose(), &d.f_dis_n);
    let t = mat_vec(&ib, omega_dot_b) + cross(omega_b, &mat_vec(&ib, omega_b)) - d.tau_dis_b;
    (f, t)
}
