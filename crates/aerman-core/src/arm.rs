//! Arm kinematics (eq14 with the translation of frame j that the print
//! drops, `docs/derivations.md#eq14`): forward kinematics of general joints
//! (a fixed placement, the rotation about the local z, a DH row;
//! `docs/platforms.md#joints`) after the base pose `^B T_0`, link CoM
//! positions, velocities and accelerations, link angular velocities and
//! accelerations, and CoM Jacobians. All results are relative to Σ_B (the
//! UAV body is the arm's fixed base), expressed in Σ_B. Tests in
//! `tests.rs`.

use crate::error::{Input, InputError};
use crate::model::{LinkParams, Model};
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
    alpha_sc: AlphaTrig,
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
            alpha_sc: ALPHA_TRIG_NONE,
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

/// The velocity and the acceleration (Σ_B) of the point `d` (m) away from
/// a point moving at `v`, `a` on a body turning at `w`, `wd`:
/// `(v + w × d, a + ẇ × d + w × (w × d))`. One out-of-line copy in a size
/// build (`aerman_size`), else in place (fewer instructions).
#[cfg_attr(aerman_size, inline(never))]
#[cfg_attr(not(aerman_size), inline(always))]
fn moved(v: &Vec3, a: &Vec3, w: &Vec3, wd: &Vec3, d: &Vec3) -> (Vec3, Vec3) {
    let w_d = w.cross(d);
    (v + w_d, a + wd.cross(d) + w.cross(&w_d))
}

/// The columns of `R sym(I)` for a non-diagonal `I`: out of line, so that
/// the diagonal inertias of DH arms keep the chain's registers (a size
/// build leaves it to the inliner).
#[cfg_attr(not(aerman_size), inline(never))]
fn full_inertia_columns(r: &[Vec3; 3], i: &Mat3) -> [Vec3; 3] {
    let [r0, r1, r2] = r;
    columns(&(from_columns(r0, r1, r2) * ((i + i.transpose()) * 0.5)))
}

/// `R I Rᵀ` (kg m²) for the rotation of columns `r` and a symmetric
/// inertia `i`, exactly symmetric (the upper triangle, mirrored).
#[cfg_attr(not(aerman_size), inline(always))]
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

/// One link's kinematic quantities (Σ_B), as [`Chain`] yields them: the
/// link's entries of [`ArmKinematics`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct LinkFrame {
    /// Columns of `^B R_j`.
    pub(crate) rot: [Vec3; 3],
    /// `^B z_{j-1}`, the joint axis (unit).
    pub(crate) axis: Vec3,
    /// `^B o_{j-1}`, a point on the axis, m.
    pub(crate) axis_point: Vec3,
    /// `^B o_j`, m.
    pub(crate) origin: Vec3,
    /// `^B p_cj`, m.
    pub(crate) p_c: Vec3,
    /// `^B v_cj`, m/s.
    pub(crate) v_c: Vec3,
    /// `^B a_cj`, m/s².
    pub(crate) a_c: Vec3,
    /// `^B ω_j`, rad/s.
    pub(crate) omega: Vec3,
    /// `^B ω̇_j`, rad/s².
    pub(crate) alpha: Vec3,
    /// `^B R_j I_j ^B R_jᵀ`, kg m², exactly symmetric.
    pub(crate) inertia: Mat3,
}

/// `(α, sin α, cos α)` of each link at its last walk: `α` is a constant of
/// the model, so its `sin_cos` is recomputed only when it changes.
pub(crate) type AlphaTrig = [[Real; 3]; MAX_LINKS];

/// The default [`AlphaTrig`] (no link seen yet).
pub(crate) const ALPHA_TRIG_NONE: AlphaTrig = [[0.0, 0.0, 1.0]; MAX_LINKS];

/// The arm's forward kinematics walked link by link (the one source of the
/// chain: [`ArmKinematics::update`] stores its frames, the estimator folds
/// them into the inertia parameters without storing them,
/// `InertiaParams::from_joints`). Yields each link with its [`LinkFrame`].
pub(crate) struct Chain<'a> {
    links: core::iter::Zip<core::slice::Iter<'a, LinkParams>, core::slice::IterMut<'a, [Real; 3]>>,
    q: &'a [Real],
    qd: &'a [Real],
    qdd: Option<&'a [Real]>,
    j: usize,
    /// Columns of `^B R_{j-1}`; the third is `z_{j-1}`.
    r: [Vec3; 3],
    org: Vec3,
    w: Vec3,
    wd: Vec3,
    v_o: Vec3,
    a_o: Vec3,
}

impl<'a> Chain<'a> {
    /// Check the joint vectors (as [`ArmKinematics::update`]) and start at
    /// the base pose; `alpha_sc` is the caller's cache of the links' `α`.
    #[inline(always)]
    pub(crate) fn new(
        model: &'a Model,
        q: &'a [Real],
        qd: &'a [Real],
        qdd: Option<&'a [Real]>,
        alpha_sc: &'a mut AlphaTrig,
    ) -> Result<Self, InputError> {
        let n = model.n_links();
        let lengths = q.len() == n && qd.len() == n && qdd.is_none_or(|a| a.len() == n);
        let joints = q.iter().chain(qd).chain(qdd.unwrap_or(&[]));
        // The common case in one pass; the checks name what is wrong.
        if !(lengths && math::all_finite(joints)) {
            check_joint_slice(model, Input::Q, q)?;
            check_joint_slice(model, Input::Qd, qd)?;
            if let Some(a) = qdd {
                check_joint_slice(model, Input::Qdd, a)?;
            }
        }
        Ok(Self {
            links: model.links().iter().zip(alpha_sc.iter_mut()),
            q,
            qd,
            qdd,
            j: 0,
            r: columns(model.base_rotation_b()),
            org: *model.base_position_b(),
            w: Vec3::zeros(),
            wd: Vec3::zeros(),
            v_o: Vec3::zeros(),
            a_o: Vec3::zeros(),
        })
    }
}

impl<'a> Iterator for Chain<'a> {
    type Item = (&'a LinkParams, LinkFrame);

    /// Inlined; one copy in a size build (`aerman_size`, firmware), shared
    /// by [`ArmKinematics::update`] and the estimator.
    #[cfg_attr(not(aerman_size), inline(always))]
    #[cfg_attr(aerman_size, inline(never))]
    fn next(&mut self) -> Option<Self::Item> {
        let (link, alpha_sc) = self.links.next()?;
        let j = self.j;
        self.j += 1;
        let qj = self.q.get(j).copied().unwrap_or(0.0);
        let qdj = self.qd.get(j).copied().unwrap_or(0.0);
        let qddj = self.qdd.and_then(|a| a.get(j).copied()).unwrap_or(0.0);
        let [mut r0, mut r1, mut z] = self.r;
        let (mut org, w, wd) = (self.org, self.w, self.wd);
        let (mut v_o, mut a_o) = (self.v_o, self.a_o);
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
        let (v_o_new, a_o_new) = moved(&v_o, &a_o, &w_new, &wd_new, &delta);
        let c = &link.com_j;
        let rho = rc0 * c.x + rc1 * c.y + rc2 * c.z;
        let (v_c, a_c) = moved(&v_o_new, &a_o_new, &w_new, &wd_new, &rho);
        let rot = [rc0, rc1, rc2];
        let frame = LinkFrame {
            rot,
            axis: z,
            axis_point: org,
            origin: org_new,
            p_c: org_new + rho,
            v_c,
            a_c,
            omega: w_new,
            alpha: wd_new,
            inertia: rotate_inertia(&rot, &link.inertia_j),
        };
        self.r = rot;
        self.org = org_new;
        self.w = w_new;
        self.wd = wd_new;
        self.v_o = v_o_new;
        self.a_o = a_o_new;
        Some((link, frame))
    }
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
        let chain = Chain::new(model, q, qd, qdd, &mut self.alpha_sc)?;
        self.n = model.n_links();
        let out = self
            .rot_b
            .iter_mut()
            .zip(self.inertia_b.iter_mut())
            .zip(self.axis_b.iter_mut().zip(self.axis_point_b.iter_mut()))
            .zip(self.origin_b.iter_mut().zip(self.p_c_b.iter_mut()))
            .zip(self.v_c_b.iter_mut().zip(self.a_c_b.iter_mut()))
            .zip(self.omega_b.iter_mut().zip(self.alpha_b.iter_mut()));
        for ((_, f), out) in chain.zip(out) {
            let (
                ((((rot_j, inertia_j), (axis, axis_point)), (origin, p_c)), (v_c, a_c)),
                (omega, alpha),
            ) = out;
            let [rc0, rc1, rc2] = &f.rot;
            *axis = f.axis;
            *axis_point = f.axis_point;
            *origin = f.origin;
            *p_c = f.p_c;
            *v_c = f.v_c;
            *a_c = f.a_c;
            *omega = f.omega;
            *alpha = f.alpha;
            *rot_j = from_columns(rc0, rc1, rc2);
            *inertia_j = f.inertia;
        }
        Ok(())
    }

    /// Link `j`'s frame (0-based) of the last update; `None` past the
    /// array (entries past `n` are zero).
    pub(crate) fn frame(&self, j: usize) -> Option<LinkFrame> {
        let rot = columns(self.rot_b.get(j)?);
        Some(LinkFrame {
            rot,
            axis: *self.axis_b.get(j)?,
            axis_point: *self.axis_point_b.get(j)?,
            origin: *self.origin_b.get(j)?,
            p_c: *self.p_c_b.get(j)?,
            v_c: *self.v_c_b.get(j)?,
            a_c: *self.a_c_b.get(j)?,
            omega: *self.omega_b.get(j)?,
            alpha: *self.alpha_b.get(j)?,
            inertia: *self.inertia_b.get(j)?,
        })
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
pub(crate) mod tests;
