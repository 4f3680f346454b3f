//! Arm kinematics (eq14 with the translation of frame j that the print
//! drops, `docs/derivations.md#eq14`): forward kinematics of general joints
//! (a fixed placement, the rotation about the local z, a DH row;
//! `docs/platforms.md#joints`) after the base pose `^B T_0`, link CoM
//! positions, velocities and accelerations, link angular velocities and
//! accelerations, and CoM Jacobians. All results are relative to Σ_B (the
//! UAV body is the arm's fixed base), expressed in Σ_B.
//!
//! Over 400 lines because of its tests: they keep a reference written with
//! nalgebra's full 3×3 products, which the column-wise chain must match to
//! round-off.

use crate::error::{Input, InputError};
use crate::model::Model;
use crate::rotation::{columns, from_columns};
use crate::validate::check_joint_slice;
use crate::{math, Mat3, Real, Vec3, MAX_LINKS};
use nalgebra::SMatrix;

/// Geometric CoM Jacobian of one link: rows 0..3 linear, 3..6 angular, one
/// column per joint (columns beyond the link index, and beyond `n`, are zero).
pub type ComJacobian = SMatrix<Real, 6, MAX_LINKS>;

/// Per-link kinematic quantities (the "data" of the model/data split).
/// Entries past `n` are left at zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmKinematics {
    /// Number of valid links.
    pub n: usize,
    /// `^B R_j`: orientation of Σ_j in Σ_B.
    pub rot_b: [Mat3; MAX_LINKS],
    /// `^B o_j`: origin of Σ_j in Σ_B, m.
    pub origin_b: [Vec3; MAX_LINKS],
    /// `^B z_{j-1}`: axis of joint j in Σ_B (unit): the z of Σ_{j-1} after
    /// link j's placement.
    pub axis_b: [Vec3; MAX_LINKS],
    /// `^B o_{j-1}` (after link j's placement): a point on the axis of
    /// joint j, m.
    pub axis_point_b: [Vec3; MAX_LINKS],
    /// `^B p_cj = ^B o_j + ^B R_j ^j p_cj`, m.
    pub p_c_b: [Vec3; MAX_LINKS],
    /// `^B v_cj`, m/s.
    pub v_c_b: [Vec3; MAX_LINKS],
    /// `^B a_cj = J_vj q̈ + J̇_vj q̇`, m/s².
    pub a_c_b: [Vec3; MAX_LINKS],
    /// `^B ω_j`: angular velocity of link j relative to Σ_B, rad/s.
    pub omega_b: [Vec3; MAX_LINKS],
    /// `^B ω̇_j`, rad/s².
    pub alpha_b: [Vec3; MAX_LINKS],
    /// `^B R_j I_j ^B R_jᵀ`: link inertia about its CoM in Σ_B, kg m²;
    /// exactly symmetric (eq16, eq17 rely on it).
    pub inertia_b: [Mat3; MAX_LINKS],
    /// `(α, sin α, cos α)` of each link's last update: `α` is a constant of
    /// the model, so its `sin_cos` is recomputed only when it changes.
    alpha_sc: [[Real; 3]; MAX_LINKS],
}

impl Default for ArmKinematics {
    fn default() -> Self {
        Self {
            n: 0,
            rot_b: [Mat3::zeros(); MAX_LINKS],
            origin_b: [Vec3::zeros(); MAX_LINKS],
            axis_b: [Vec3::zeros(); MAX_LINKS],
            axis_point_b: [Vec3::zeros(); MAX_LINKS],
            p_c_b: [Vec3::zeros(); MAX_LINKS],
            v_c_b: [Vec3::zeros(); MAX_LINKS],
            a_c_b: [Vec3::zeros(); MAX_LINKS],
            omega_b: [Vec3::zeros(); MAX_LINKS],
            alpha_b: [Vec3::zeros(); MAX_LINKS],
            inertia_b: [Mat3::zeros(); MAX_LINKS],
            alpha_sc: [[0.0, 0.0, 1.0]; MAX_LINKS],
        }
    }
}

/// Moves the frame `[x, y, z, o, v_o, a_o]` (the rotation's columns, the
/// origin, m, its velocity, m/s, and acceleration, m/s²) by the placement
/// `p`, fixed in that frame, which turns at `w` (rad/s) and `wd` (rad/s²).
/// Out of line, so that DH links keep the chain's registers.
#[inline(never)]
fn place(frame: &mut [Vec3; 6], p: &crate::model::Placement, w: &Vec3, wd: &Vec3) {
    let [r0, r1, r2, org, v_o, a_o] = frame;
    let rot = from_columns(r0, r1, r2);
    let t = rot * p.translation;
    *org += t;
    *v_o += w.cross(&t);
    *a_o += wd.cross(&t) + w.cross(&w.cross(&t));
    [*r0, *r1, *r2] = columns(&(rot * p.rotation));
}

/// The columns of `R sym(I)` for a non-diagonal `I`: out of line, so that
/// the diagonal inertias of DH arms keep the chain's registers.
#[cfg_attr(not(feature = "f32"), inline(never))]
fn full_inertia_columns(r: &[Vec3; 3], i: &Mat3) -> [Vec3; 3] {
    let [r0, r1, r2] = r;
    columns(&(from_columns(r0, r1, r2) * ((i + i.transpose()) * 0.5)))
}

/// `R I Rᵀ` (kg m²) for the rotation of columns `r` and a symmetric
/// inertia `i`, exactly symmetric (the upper triangle, mirrored).
fn rotate_inertia(r: &[Vec3; 3], i: &Mat3) -> Mat3 {
    let [r0, r1, r2] = r;
    // Every off-diagonal entry ±0: their bits, less the sign, are zero.
    let off = i.m12.to_bits() | i.m13.to_bits() | i.m23.to_bits();
    let diagonal = (off | i.m21.to_bits() | i.m31.to_bits() | i.m32.to_bits()) << 1 == 0;
    // Columns of R I (of I's symmetric part: the model checks symmetry only
    // to a tolerance).
    let [a0, a1, a2] = if diagonal {
        [r0 * i.m11, r1 * i.m22, r2 * i.m33]
    } else {
        full_inertia_columns(r, i)
    };
    // (R I Rᵀ)_kl = Σ_m (R I)_km R_lm: rows k of the columns a_m, l of r_m.
    let e = |k: &dyn Fn(&Vec3) -> Real, l: &dyn Fn(&Vec3) -> Real| {
        k(&a0) * l(r0) + k(&a1) * l(r1) + k(&a2) * l(r2)
    };
    let (x, y, z) = (|v: &Vec3| v.x, |v: &Vec3| v.y, |v: &Vec3| v.z);
    let (xy, xz, yz) = (e(&x, &y), e(&x, &z), e(&y, &z));
    Mat3::new(e(&x, &x), xy, xz, xy, e(&y, &y), yz, xz, yz, e(&z, &z))
}

impl ArmKinematics {
    /// Forward kinematics of positions, velocities and accelerations.
    ///
    /// `q`, `qd`, `qdd` (rad, rad/s, rad/s²) must have the model's length;
    /// pass `qdd = None` for `q̈ = 0`, which leaves the velocity-product
    /// term `J̇ q̇` in `a_c_b` and `ω_{j-1} × z q̇` in `alpha_b`.
    /// On error `self` is left unchanged.
    pub fn update(
        &mut self,
        model: &Model,
        q: &[Real],
        qd: &[Real],
        qdd: Option<&[Real]>,
    ) -> Result<(), InputError> {
        check_joint_slice(model, Input::Q, q)?;
        check_joint_slice(model, Input::Qd, qd)?;
        if let Some(a) = qdd {
            check_joint_slice(model, Input::Qdd, a)?;
        }
        self.n = model.n_links();
        // Columns of ^B R_{j-1}; the third is z_{j-1}.
        let [mut r0, mut r1, mut z] = columns(model.base_rotation_b());
        let mut org = *model.base_position_b();
        let mut w = Vec3::zeros();
        let mut wd = Vec3::zeros();
        let mut v_o = Vec3::zeros();
        let mut a_o = Vec3::zeros();
        let out = self
            .rot_b
            .iter_mut()
            .zip(self.inertia_b.iter_mut())
            .zip(self.alpha_sc.iter_mut())
            .zip(self.axis_b.iter_mut().zip(self.axis_point_b.iter_mut()))
            .zip(self.origin_b.iter_mut().zip(self.p_c_b.iter_mut()))
            .zip(self.v_c_b.iter_mut().zip(self.a_c_b.iter_mut()))
            .zip(self.omega_b.iter_mut().zip(self.alpha_b.iter_mut()));
        for (j, (link, out)) in model.links().iter().zip(out).enumerate() {
            let (
                (((((rot_j, inertia_j), alpha_sc), (axis, axis_point)), (origin, p_c)), (v_c, a_c)),
                (omega, alpha),
            ) = out;
            let qj = q.get(j).copied().unwrap_or(0.0);
            let qdj = qd.get(j).copied().unwrap_or(0.0);
            let qddj = qdd.and_then(|a| a.get(j).copied()).unwrap_or(0.0);
            if let Some(p) = &link.placement {
                let mut frame = [r0, r1, z, org, v_o, a_o];
                place(&mut frame, p, &w, &wd);
                [r0, r1, z, org, v_o, a_o] = frame;
            }
            // Joint j rotates link j about z_{j-1} through o_{j-1}.
            let w_new = w + z * qdj;
            let wd_new = wd + z * qddj + w.cross(&z) * qdj;
            let (st, ct) = math::sin_cos(qj + link.theta_offset);
            if alpha_sc[0].to_bits() != link.alpha.to_bits() {
                let (sa, ca) = math::sin_cos(link.alpha);
                *alpha_sc = [link.alpha, sa, ca];
            }
            let [_, sa, ca] = *alpha_sc;
            // ^B R_j = ^B R_{j-1} Rz(θ) Rx(α): the two elementary rotations
            // of the columns. The DH translation ^B R_{j-1} (a cθ, a sθ, d)
            // is a x_j + d z_{j-1}.
            let rc0 = r0 * ct + r1 * st;
            let u = r1 * ct - r0 * st;
            let rc1 = u * ca + z * sa;
            let rc2 = z * ca - u * sa;
            let delta = rc0 * link.a + z * link.d;
            let org_new = org + delta;
            let w_delta = w_new.cross(&delta);
            let v_o_new = v_o + w_delta;
            let a_o_new = a_o + wd_new.cross(&delta) + w_new.cross(&w_delta);
            let c = &link.com_j;
            let rho = rc0 * c.x + rc1 * c.y + rc2 * c.z;
            let w_rho = w_new.cross(&rho);
            *axis = z;
            *axis_point = org;
            *origin = org_new;
            *p_c = org_new + rho;
            *v_c = v_o_new + w_rho;
            *a_c = a_o_new + wd_new.cross(&rho) + w_new.cross(&w_rho);
            *omega = w_new;
            *alpha = wd_new;
            *rot_j = from_columns(&rc0, &rc1, &rc2);
            *inertia_j = rotate_inertia(&[rc0, rc1, rc2], &link.inertia_j);
            [r0, r1, z] = [rc0, rc1, rc2];
            org = org_new;
            w = w_new;
            wd = wd_new;
            v_o = v_o_new;
            a_o = a_o_new;
        }
        Ok(())
    }

    /// eq14: the CoM Jacobian `^B J_cj` of link `j` (0-based) at the pose of
    /// the last [`ArmKinematics::update`]; `[v_cj; ω_j] = J_cj q̇`.
    /// Returns zeros for `j >= n`.
    pub fn com_jacobian(&self, j: usize) -> ComJacobian {
        let mut jac = ComJacobian::zeros();
        let Some(p) = self.p_c_b.get(j).filter(|_| j < self.n) else {
            return jac;
        };
        for (i, (z, o)) in self
            .axis_b
            .iter()
            .zip(self.axis_point_b.iter())
            .enumerate()
            .take(j + 1)
        {
            let lin = z.cross(&(p - o));
            jac.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
            jac.fixed_view_mut::<3, 1>(3, i).copy_from(z);
        }
        jac
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::error::ErrorKind;
    use crate::fixtures::paper_model as paper;
    use crate::model::LinkParams;

    /// The kinematics written with nalgebra's full 3×3 products: the
    /// reference of the round-off test.
    fn reference(model: &Model, q: &[Real], qd: &[Real], qdd: &[Real]) -> ArmKinematics {
        let mut k = ArmKinematics {
            n: model.n_links(),
            ..ArmKinematics::default()
        };
        let mut rot = *model.base_rotation_b();
        let mut org = *model.base_position_b();
        let (mut w, mut wd, mut v_o, mut a_o) =
            (Vec3::zeros(), Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
        for (j, link) in model.links().iter().enumerate() {
            if let Some(p) = &link.placement {
                let t = rot * p.translation;
                org += t;
                v_o += w.cross(&t);
                a_o += wd.cross(&t) + w.cross(&w.cross(&t));
                rot *= p.rotation;
            }
            let z = rot.column(2).into_owned();
            let w_new = w + z * qd[j];
            let wd_new = wd + z * qdd[j] + w.cross(&z) * qd[j];
            let (st, ct) = math::sin_cos(q[j] + link.theta_offset);
            let (sa, ca) = math::sin_cos(link.alpha);
            let local = Mat3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca);
            let delta = rot * Vec3::new(link.a * ct, link.a * st, link.d);
            let rot_new = rot * local;
            let org_new = org + delta;
            let v_o_new = v_o + w_new.cross(&delta);
            let a_o_new = a_o + wd_new.cross(&delta) + w_new.cross(&w_new.cross(&delta));
            let rho = rot_new * link.com_j;
            k.axis_b[j] = z;
            k.axis_point_b[j] = org;
            k.origin_b[j] = org_new;
            k.p_c_b[j] = org_new + rho;
            k.v_c_b[j] = v_o_new + w_new.cross(&rho);
            k.a_c_b[j] = a_o_new + wd_new.cross(&rho) + w_new.cross(&w_new.cross(&rho));
            k.omega_b[j] = w_new;
            k.alpha_b[j] = wd_new;
            k.rot_b[j] = rot_new;
            k.inertia_b[j] = rot_new * link.inertia_j * rot_new.transpose();
            k.alpha_sc[j] = [link.alpha, sa, ca];
            (rot, org, w, wd, v_o, a_o) = (rot_new, org_new, w_new, wd_new, v_o_new, a_o_new);
        }
        k
    }

    /// Largest entry-wise difference of every field, relative to the field's
    /// largest entry.
    fn max_rel(a: &ArmKinematics, b: &ArmKinematics) -> Real {
        let n = a.n;
        let vec = |x: &[Vec3; MAX_LINKS], y: &[Vec3; MAX_LINKS]| {
            let scale = x[..n]
                .iter()
                .map(|u| u.amax())
                .fold(Real::MIN_POSITIVE, Real::max);
            x[..n]
                .iter()
                .zip(&y[..n])
                .map(|(u, v)| (u - v).amax() / scale)
                .fold(0.0, Real::max)
        };
        let mat = |x: &[Mat3; MAX_LINKS], y: &[Mat3; MAX_LINKS]| {
            let scale = x[..n]
                .iter()
                .map(|u| u.amax())
                .fold(Real::MIN_POSITIVE, Real::max);
            x[..n]
                .iter()
                .zip(&y[..n])
                .map(|(u, v)| (u - v).amax() / scale)
                .fold(0.0, Real::max)
        };
        [
            vec(&a.origin_b, &b.origin_b),
            vec(&a.axis_b, &b.axis_b),
            vec(&a.axis_point_b, &b.axis_point_b),
            vec(&a.p_c_b, &b.p_c_b),
            vec(&a.v_c_b, &b.v_c_b),
            vec(&a.a_c_b, &b.a_c_b),
            vec(&a.omega_b, &b.omega_b),
            vec(&a.alpha_b, &b.alpha_b),
            mat(&a.rot_b, &b.rot_b),
            mat(&a.inertia_b, &b.inertia_b),
        ]
        .into_iter()
        .fold(0.0, Real::max)
    }

    #[test]
    fn column_form_equals_the_full_products_to_round_off() {
        let mut worst: Real = 0.0;
        for m in exact_models() {
            let n = m.n_links();
            for s in 0..16 {
                let [q, qd, qdd] = exact_joints(s);
                let (q, qd, qdd) = (&q[..n], &qd[..n], &qdd[..n]);
                let mut k = ArmKinematics::default();
                k.update(&m, q, qd, Some(qdd)).unwrap();
                worst = worst.max(max_rel(&k, &reference(&m, q, qd, qdd)));
                // Exactly symmetric inertias (eq16, eq17 rely on it).
                assert!(k.inertia_b.iter().all(|i| *i == i.transpose()));
            }
        }
        // Measured 1.5 ulps of the field's largest entry (f32: 2.0); the
        // margin is 2x.
        assert!(worst < 4.0 * Real::EPSILON, "{}", worst / Real::EPSILON);
    }

    /// Models of every path: DH arms (diagonal inertias), placements, and a
    /// full (rotated) link inertia.
    pub(crate) fn exact_models() -> [Model; 4] {
        use crate::fixtures::{dh_to_placements, paper_base_position, paper_base_rotation};
        use crate::fixtures::{seven_link_model, seven_links};
        let mut full = seven_links();
        for (j, l) in full.iter_mut().enumerate() {
            l.theta_offset = 0.3 * j as Real - 0.8;
            let r = Mat3::new(0.6, -0.8, 0.0, 0.8, 0.6, 0.0, 0.0, 0.0, 1.0);
            l.inertia_j = r * l.inertia_j * r.transpose();
        }
        let seven = seven_link_model();
        let conv = dh_to_placements(
            &paper_base_position(),
            &paper_base_rotation(),
            seven.links(),
        );
        [
            paper(),
            seven,
            crate::fixtures::paper_platform(&full).unwrap(),
            placed(conv.get(..seven.n_links()).unwrap()),
        ]
    }

    /// Joint values of the bit-identity tests, sample `s`.
    pub(crate) fn exact_joints(s: usize) -> [[Real; MAX_LINKS]; 3] {
        let t = s as Real;
        [
            core::array::from_fn(|j| 0.7 * j as Real - 1.1 + 0.37 * t),
            core::array::from_fn(|j| 0.4 - 0.3 * j as Real - 0.21 * t),
            core::array::from_fn(|j| 1.3 * j as Real - 2.0 + 0.5 * t),
        ]
    }

    #[test]
    fn paper_arm_at_zero() {
        let m = paper();
        let mut k = ArmKinematics::default();
        k.update(&m, &[0.0, 0.0], &[0.0, 0.0], None).unwrap();
        // Joint 1 axis is the base z = B x (forward), base at (0,0,0.1).
        assert!((k.axis_b[0] - Vec3::new(1.0, 0.0, 0.0)).norm() < crate::tol::scaled(1e-15));
        // Link 1 (a = 0.15 along base x = B z) ends 0.25 below O.
        assert!((k.origin_b[0] - Vec3::new(0.0, 0.0, 0.25)).norm() < crate::tol::scaled(1e-15));
        assert!((k.origin_b[1] - Vec3::new(0.0, 0.0, 0.5)).norm() < crate::tol::scaled(1e-15));
        assert!((k.p_c_b[1] - Vec3::new(0.0, 0.0, 0.4)).norm() < crate::tol::scaled(1e-15));
    }

    #[test]
    fn jacobian_matches_velocities() {
        let m = paper();
        let mut k = ArmKinematics::default();
        let qd = [0.7, -1.1];
        k.update(&m, &[0.3, -0.9], &qd, None).unwrap();
        for j in 0..2 {
            let jac = k.com_jacobian(j);
            let mut qdf = nalgebra::SVector::<Real, MAX_LINKS>::zeros();
            qdf[0] = qd[0];
            qdf[1] = qd[1];
            let tw = jac * qdf;
            assert!((tw.fixed_rows::<3>(0) - k.v_c_b[j]).norm() < crate::tol::scaled(1e-14));
            assert!((tw.fixed_rows::<3>(3) - k.omega_b[j]).norm() < crate::tol::scaled(1e-14));
        }
    }

    #[test]
    fn wrong_length_and_nan_are_refused() {
        let m = paper();
        let mut k = ArmKinematics::default();
        assert_eq!(
            k.update(&m, &[0.0], &[0.0, 0.0], None),
            Err(InputError::new(Input::Q, ErrorKind::WrongLength))
        );
        assert_eq!(
            k.update(&m, &[0.0, 0.0], &[0.0, Real::NAN], None),
            Err(InputError::new(Input::Qd, ErrorKind::NonFinite))
        );
    }

    /// A model with the fixture UAV and rotors, the base at Σ_B.
    fn placed(links: &[LinkParams]) -> Model {
        use crate::fixtures::{paper_rotors, paper_uav, GRAVITY};
        Model::new(
            GRAVITY,
            paper_uav(),
            paper_rotors(),
            Vec3::zeros(),
            Mat3::identity(),
            links,
        )
        .unwrap()
    }

    #[test]
    fn dh_arms_equal_their_placement_form() {
        use crate::fixtures::{dh_to_placements, paper_base_position, paper_base_rotation};
        use crate::fixtures::{seven_link_model, seven_links};
        let mut with_offsets = seven_links();
        for (j, l) in with_offsets.iter_mut().enumerate() {
            l.theta_offset = 0.3 * j as Real - 0.8;
        }
        let dh_seven = crate::fixtures::paper_platform(&with_offsets).unwrap();
        for dh in [paper(), seven_link_model(), dh_seven] {
            let n = dh.n_links();
            let conv = dh_to_placements(&paper_base_position(), &paper_base_rotation(), dh.links());
            let gen = placed(conv.get(..n).unwrap());
            let q: [Real; MAX_LINKS] = core::array::from_fn(|j| 0.7 * j as Real - 1.1);
            let qd: [Real; MAX_LINKS] = core::array::from_fn(|j| 0.4 - 0.3 * j as Real);
            let qdd: [Real; MAX_LINKS] = core::array::from_fn(|j| 1.3 * j as Real - 2.0);
            let (q, qd, qdd) = (&q[..n], &qd[..n], &qdd[..n]);
            let (mut a, mut b) = (ArmKinematics::default(), ArmKinematics::default());
            a.update(&dh, q, qd, Some(qdd)).unwrap();
            b.update(&gen, q, qd, Some(qdd)).unwrap();
            // Measured ≤ 3e-16; 1e-14 is the margin for other platforms' rounding.
            let close = |x: &[Vec3], y: &[Vec3]| {
                x.iter()
                    .zip(y)
                    .all(|(u, v)| (u - v).norm() < crate::tol::scaled(1e-14))
            };
            assert!(close(&a.p_c_b, &b.p_c_b));
            assert!(close(&a.v_c_b, &b.v_c_b));
            assert!(close(&a.a_c_b, &b.a_c_b));
            assert!(close(&a.omega_b, &b.omega_b));
            assert!(close(&a.alpha_b, &b.alpha_b));
            assert!(close(&a.axis_b, &b.axis_b));
            assert!(close(&a.axis_point_b, &b.axis_point_b));
            for j in 0..n {
                assert!((a.inertia_b[j] - b.inertia_b[j]).norm() < crate::tol::scaled(1e-17));
                assert!((a.com_jacobian(j) - b.com_jacobian(j)).norm() < crate::tol::scaled(1e-14));
            }
        }
    }

    #[test]
    fn placement_moves_the_joint_and_a_massless_link_is_allowed() {
        use crate::model::Placement;
        // Joint 1 about B's y through (0, 0, 0.2); link 2 massless, placed
        // 0.3 m along link 1's x and turned about it.
        let (s, c) = math::sin_cos(0.4);
        let l1 = LinkParams {
            placement: Some(Placement {
                rotation: Mat3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0),
                translation: Vec3::new(0.0, 0.0, 0.2),
            }),
            mass: 0.5,
            com_j: Vec3::new(0.15, 0.0, 0.0),
            inertia_j: Mat3::from_diagonal(&Vec3::new(1e-4, 2e-3, 2e-3)),
            ..LinkParams::empty()
        };
        let l2 = LinkParams {
            placement: Some(Placement {
                rotation: Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
                translation: Vec3::new(0.3, 0.0, 0.0),
            }),
            com_j: Vec3::new(0.05, 0.0, 0.0),
            ..LinkParams::empty()
        };
        let m = placed(&[l1, l2]);
        assert!((m.mass_arm() - 0.5).abs() < crate::tol::scaled(1e-15));
        let mut k = ArmKinematics::default();
        k.update(&m, &[0.0, 0.0], &[1.0, 0.0], None).unwrap();
        // The joint axis is Σ_B's −y (rotation x by +π/2 maps z to −y).
        assert!((k.axis_b[0] - Vec3::new(0.0, -1.0, 0.0)).norm() < crate::tol::scaled(1e-15));
        assert!((k.axis_point_b[0] - Vec3::new(0.0, 0.0, 0.2)).norm() < crate::tol::scaled(1e-15));
        assert!((k.p_c_b[0] - Vec3::new(0.15, 0.0, 0.2)).norm() < crate::tol::scaled(1e-15));
        assert!((k.axis_point_b[1] - Vec3::new(0.3, 0.0, 0.2)).norm() < crate::tol::scaled(1e-15));
        // ω = −y: the point 0.15 m along x moves along +z.
        assert!((k.v_c_b[0] - Vec3::new(0.0, 0.0, 0.15)).norm() < crate::tol::scaled(1e-15));
        assert!((k.v_c_b[1] - Vec3::new(0.0, 0.0, 0.35)).norm() < crate::tol::scaled(1e-15));
    }
}
