//! Validated physical parameters of the platform (the "model" half of the
//! model/data split): UAV, rotors (`model/rotors.rs`) and arm (general
//! joints, link inertias; `docs/platforms.md#joints`). Over 400 lines: its
//! tests refuse each parameter in turn; the checks are ~150 lines.

mod principal;
mod rotors;

use crate::error::{ErrorKind, Field, ModelError};
use crate::validate::all_finite_outlined as all_finite;
use crate::{Mat3, Real, Vec3, MAX_LINKS};
use rotors::check_geometry;
pub use rotors::{Rotor, RotorGeometry, RotorParams};

/// The fixed placement of a general joint: the frame that joint j turns
/// about, in Σ_{j-1} (the previous link's frame, `Σ_0` for the first link).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// `^{j-1}R`: a proper rotation.
    pub rotation: Mat3,
    /// `^{j-1}t`, m.
    pub translation: Vec3,
}

/// One revolute link: its joint and its rigid-body inertia. Link j's frame
/// is `^{j-1}T_j = P_j Rz(q_j + θ_j) Tz(d_j) Tx(a_j) Rx(α_j)`
/// (`docs/platforms.md#joints`): `P_j` the [`Placement`] (identity when
/// `None`: a DH row), the rotation about the local z, then the DH row
/// (zero for a URDF joint).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkParams {
    /// Fixed placement before the joint's rotation; `None` is the identity.
    pub placement: Option<Placement>,
    /// DH `a_j`, m.
    pub a: Real,
    /// DH `α_j`, rad.
    pub alpha: Real,
    /// DH `d_j`, m.
    pub d: Real,
    /// Joint offset added to `q_j`, rad.
    pub theta_offset: Real,
    /// `m_j` ≥ 0, kg (a massless link has a zero inertia).
    pub mass: Real,
    /// `^j p_cj`: link CoM in Σ_j, m.
    pub com_j: Vec3,
    /// `I_j^{cj}`: inertia about the link CoM in Σ_j, kg m².
    pub inertia_j: Mat3,
}

impl LinkParams {
    /// A zero placeholder for the unused slots of a fixed-capacity arm.
    pub const fn empty() -> Self {
        Self {
            placement: None,
            a: 0.0,
            alpha: 0.0,
            d: 0.0,
            theta_offset: 0.0,
            mass: 0.0,
            com_j: Vec3::new(0.0, 0.0, 0.0),
            inertia_j: Mat3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        }
    }
}

/// The UAV alone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UavParams {
    /// `m_b`, kg.
    pub mass: Real,
    /// `I_b` about O in Σ_B, kg m².
    pub inertia_b: Mat3,
}

/// Validated platform parameters. Build with [`Model::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    gravity: Real,
    uav: UavParams,
    rotors: RotorParams,
    base_position_b: Vec3,
    base_rotation_b: Mat3,
    links: [LinkParams; MAX_LINKS],
    n_links: usize,
    mass_arm: Real,
}

/// Symmetric (to `tol::RESIDUAL`, 1e-9 in f64) and positive definite, with
/// the triangle inequality of principal moments (`tr(I) ≥ 2 λ_max` to the
/// band `tol::TIGHT`: sufficient and necessary for a physical inertia),
/// tested in closed form (`model/principal.rs`).
fn check_inertia(i: &Mat3, field: Field, link: Option<usize>) -> Result<(), ModelError> {
    let mk = |kind| match link {
        Some(j) => ModelError::link(field, kind, j),
        None => ModelError::new(field, kind),
    };
    if !all_finite(i.as_slice()) {
        return Err(mk(ErrorKind::NonFinite));
    }
    let scale = i.amax().max(Real::MIN_POSITIVE);
    // max |I − Iᵀ| (the diagonal's differences are zero).
    let asym = (i.m12 - i.m21)
        .abs()
        .max((i.m13 - i.m31).abs())
        .max((i.m23 - i.m32).abs());
    if asym > crate::tol::RESIDUAL * scale {
        return Err(mk(ErrorKind::NotSymmetric));
    }
    if !principal::physical(i) {
        return Err(mk(ErrorKind::NotPositiveDefinite));
    }
    Ok(())
}

/// Finite, orthonormal (to `tol::RESIDUAL`, 1e-9 in f64) with determinant +1.
fn check_rotation(r: &Mat3, field: Field, link: Option<usize>) -> Result<(), ModelError> {
    let mk = |kind| match link {
        Some(j) => ModelError::link(field, kind, j),
        None => ModelError::new(field, kind),
    };
    if !all_finite(r.as_slice()) {
        return Err(mk(ErrorKind::NonFinite));
    }
    let orth = (r.transpose() * r - Mat3::identity()).amax();
    if orth > crate::tol::RESIDUAL || r.determinant() < 0.0 {
        return Err(mk(ErrorKind::NotRotation));
    }
    Ok(())
}

/// A link's joint, mass and inertia: finite placement and DH row, a proper
/// placement rotation, `m ≥ 0`, a finite CoM, and a physical inertia for a
/// link with mass or a zero one for a massless link (whose mass is then
/// reported as not positive).
pub(crate) fn check_link(l: &LinkParams, j: usize) -> Result<(), ModelError> {
    if let Some(p) = &l.placement {
        check_rotation(&p.rotation, Field::LinkPlacementRotation, Some(j))?;
        if !all_finite(p.translation.as_slice()) {
            return Err(ModelError::link(
                Field::LinkPlacementTranslation,
                ErrorKind::NonFinite,
                j,
            ));
        }
    }
    if !all_finite(&[l.a, l.alpha, l.d, l.theta_offset]) {
        return Err(ModelError::link(Field::LinkDh, ErrorKind::NonFinite, j));
    }
    check_link_body(l, j)
}

/// The rigid-body part of [`check_link`]: `m ≥ 0`, a finite CoM, and a
/// physical inertia for a link with mass or a zero one for a massless link
/// (whose mass is then reported as not positive). A payload fold checks only
/// this (it changes nothing else of a validated link).
pub(crate) fn check_link_body(l: &LinkParams, j: usize) -> Result<(), ModelError> {
    if !l.mass.is_finite() {
        return Err(ModelError::link(Field::LinkMass, ErrorKind::NonFinite, j));
    }
    if l.mass < 0.0 {
        return Err(ModelError::link(Field::LinkMass, ErrorKind::NotPositive, j));
    }
    if !all_finite(l.com_j.as_slice()) {
        return Err(ModelError::link(Field::LinkCom, ErrorKind::NonFinite, j));
    }
    if l.mass > 0.0 {
        return check_inertia(&l.inertia_j, Field::LinkInertia, Some(j));
    }
    if !all_finite(l.inertia_j.as_slice()) {
        return Err(ModelError::link(
            Field::LinkInertia,
            ErrorKind::NonFinite,
            j,
        ));
    }
    if l.inertia_j.iter().any(|v| *v != 0.0) {
        return Err(ModelError::link(Field::LinkMass, ErrorKind::NotPositive, j));
    }
    Ok(())
}

fn positive(x: Real, field: Field, link: Option<usize>) -> Result<(), ModelError> {
    let mk = |kind| match link {
        Some(j) => ModelError::link(field, kind, j),
        None => ModelError::new(field, kind),
    };
    if !x.is_finite() {
        Err(mk(ErrorKind::NonFinite))
    } else if x <= 0.0 {
        Err(mk(ErrorKind::NotPositive))
    } else {
        Ok(())
    }
}

impl Model {
    /// Validate and build. `links` must hold 1..=[`MAX_LINKS`] links (an
    /// arm without a moving joint is refused as [`Field::ArmLinks`]); the
    /// UAV's mass must be positive, a link's may be zero.
    pub fn new(
        gravity: Real,
        uav: UavParams,
        rotors: RotorParams,
        base_position_b: Vec3,
        base_rotation_b: Mat3,
        links: &[LinkParams],
    ) -> Result<Self, ModelError> {
        positive(gravity, Field::Gravity, None)?;
        positive(uav.mass, Field::UavMass, None)?;
        check_inertia(&uav.inertia_b, Field::UavInertia, None)?;
        match &rotors.geometry {
            None => positive(rotors.arm_length, Field::RotorArmLength, None)?,
            Some(g) => check_geometry(g)?,
        }
        positive(rotors.thrust_coeff, Field::RotorThrustCoeff, None)?;
        positive(rotors.torque_coeff, Field::RotorTorqueCoeff, None)?;
        if !rotors.min_speed.is_finite() {
            return Err(ModelError::new(Field::RotorMinSpeed, ErrorKind::NonFinite));
        }
        if rotors.min_speed < 0.0 {
            return Err(ModelError::new(
                Field::RotorMinSpeed,
                ErrorKind::NotPositive,
            ));
        }
        positive(rotors.max_speed, Field::RotorMaxSpeed, None)?;
        if rotors.min_speed >= rotors.max_speed {
            return Err(ModelError::new(Field::RotorMaxSpeed, ErrorKind::BadRange));
        }
        if !rotors.time_constant.is_finite() {
            return Err(ModelError::new(
                Field::RotorTimeConstant,
                ErrorKind::NonFinite,
            ));
        }
        if rotors.time_constant < 0.0 {
            return Err(ModelError::new(
                Field::RotorTimeConstant,
                ErrorKind::NotPositive,
            ));
        }
        // +inf is "no limit"; NaN and −inf are refused.
        if rotors.slew_rate.is_nan() || rotors.slew_rate == Real::NEG_INFINITY {
            return Err(ModelError::new(Field::RotorSlewRate, ErrorKind::NonFinite));
        }
        if rotors.slew_rate <= 0.0 {
            return Err(ModelError::new(
                Field::RotorSlewRate,
                ErrorKind::NotPositive,
            ));
        }
        if !all_finite(base_position_b.as_slice()) {
            return Err(ModelError::new(
                Field::ArmBasePosition,
                ErrorKind::NonFinite,
            ));
        }
        check_rotation(&base_rotation_b, Field::ArmBaseRotation, None)?;
        if links.is_empty() || links.len() > MAX_LINKS {
            return Err(ModelError::new(Field::ArmLinks, ErrorKind::BadCount));
        }
        for (j, l) in links.iter().enumerate() {
            check_link(l, j)?;
        }
        Ok(Self::assemble(
            gravity,
            uav,
            rotors,
            base_position_b,
            base_rotation_b,
            links,
        ))
    }

    /// The model of parameters already known valid (by [`Model::new`], or
    /// the fixtures' constants, which a test passes through it); links past
    /// [`MAX_LINKS`] are dropped.
    pub(crate) fn assemble(
        gravity: Real,
        uav: UavParams,
        rotors: RotorParams,
        base_position_b: Vec3,
        base_rotation_b: Mat3,
        links: &[LinkParams],
    ) -> Self {
        let mut stored = [LinkParams::empty(); MAX_LINKS];
        let mut mass_arm = 0.0;
        for (l, slot) in links.iter().zip(stored.iter_mut()) {
            *slot = *l;
            mass_arm += l.mass;
        }
        Self {
            gravity,
            uav,
            rotors,
            base_position_b,
            base_rotation_b,
            links: stored,
            n_links: links.len().min(MAX_LINKS),
            mass_arm,
        }
    }

    /// `g`, m/s² (NED, +z down).
    pub fn gravity(&self) -> Real {
        self.gravity
    }
    /// The UAV alone.
    pub fn uav(&self) -> &UavParams {
        &self.uav
    }
    /// The rotors (eq22 or a general geometry).
    pub fn rotors(&self) -> &RotorParams {
        &self.rotors
    }
    /// `^B o_0`, m.
    pub fn base_position_b(&self) -> &Vec3 {
        &self.base_position_b
    }
    /// `^B R_0`.
    pub fn base_rotation_b(&self) -> &Mat3 {
        &self.base_rotation_b
    }
    /// The model's links (length [`Model::n_links`]).
    pub fn links(&self) -> &[LinkParams] {
        self.links.get(..self.n_links).unwrap_or(&[])
    }
    /// Number of arm links, 1..=[`MAX_LINKS`].
    pub fn n_links(&self) -> usize {
        self.n_links
    }
    /// `m_man`, kg.
    pub fn mass_arm(&self) -> Real {
        self.mass_arm
    }
    /// `m_s = m_b + m_man`, kg.
    pub fn mass_total(&self) -> Real {
        self.uav.mass + self.mass_arm
    }

    /// The 0-based index of the 1-based `link` (as in `q1..qn`; `None` is
    /// the last link), refused as [`Field::ArmLinks`] / `BadRange` outside
    /// `1..=n_links`.
    pub fn link_index(&self, link: Option<usize>) -> Result<usize, ModelError> {
        match link {
            None => Ok(self.n_links.saturating_sub(1)),
            Some(l) if l >= 1 && l <= self.n_links => Ok(l - 1),
            Some(_) => Err(ModelError::new(Field::ArmLinks, ErrorKind::BadRange)),
        }
    }

    /// Replace link `j` (0-based) by parameters already validated (by
    /// `Model::with_payload`, `crate::payload`); the
    /// arm mass is summed again in link order, as [`Model::new`] does.
    pub(crate) fn replace_link(&mut self, j: usize, params: &LinkParams) {
        if let Some(slot) = self.links.get_mut(j).filter(|_| j < self.n_links) {
            *slot = *params;
        }
        let mut mass_arm = 0.0;
        for l in self.links() {
            mass_arm += l.mass;
        }
        self.mass_arm = mass_arm;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::paper_model as paper;

    #[test]
    fn paper_masses() {
        let m = paper();
        assert_eq!(m.n_links(), 2);
        assert!((m.mass_total() - 5.0).abs() < 1e-12);
    }

    #[test]
    fn refuses_bad_parameters() {
        let m = paper();
        let mut links = [m.links()[0], m.links()[1]];
        links[1].mass = -1.0;
        let err = Model::new(
            9.81,
            *m.uav(),
            *m.rotors(),
            *m.base_position_b(),
            *m.base_rotation_b(),
            &links,
        );
        assert_eq!(
            err,
            Err(ModelError::link(Field::LinkMass, ErrorKind::NotPositive, 1))
        );
        links[1].mass = 0.3;
        links[0].inertia_j[(0, 1)] = 1e-4;
        let err = Model::new(
            9.81,
            *m.uav(),
            *m.rotors(),
            *m.base_position_b(),
            *m.base_rotation_b(),
            &links,
        );
        assert_eq!(
            err,
            Err(ModelError::link(
                Field::LinkInertia,
                ErrorKind::NotSymmetric,
                0
            ))
        );
        let err = Model::new(
            9.81,
            *m.uav(),
            *m.rotors(),
            *m.base_position_b(),
            *m.base_rotation_b(),
            &[],
        );
        assert_eq!(
            err,
            Err(ModelError::new(Field::ArmLinks, ErrorKind::BadCount))
        );
    }

    #[test]
    fn refuses_bad_placements_and_massless_inertia() {
        let m = paper();
        let build = |links: &[LinkParams]| {
            Model::new(
                9.81,
                *m.uav(),
                *m.rotors(),
                *m.base_position_b(),
                *m.base_rotation_b(),
                links,
            )
        };
        let mut links = [m.links()[0], m.links()[1]];
        links[1].placement = Some(Placement {
            rotation: Mat3::identity() * 2.0,
            translation: Vec3::zeros(),
        });
        assert_eq!(
            build(&links),
            Err(ModelError::link(
                Field::LinkPlacementRotation,
                ErrorKind::NotRotation,
                1
            ))
        );
        links[1].placement = Some(Placement {
            rotation: -Mat3::identity(),
            translation: Vec3::zeros(),
        });
        assert_eq!(
            build(&links),
            Err(ModelError::link(
                Field::LinkPlacementRotation,
                ErrorKind::NotRotation,
                1
            ))
        );
        links[1].placement = Some(Placement {
            rotation: Mat3::identity(),
            translation: Vec3::new(0.0, Real::NAN, 0.0),
        });
        assert_eq!(
            build(&links),
            Err(ModelError::link(
                Field::LinkPlacementTranslation,
                ErrorKind::NonFinite,
                1
            ))
        );
        links[1].placement = None;
        links[0].mass = 0.0;
        assert_eq!(
            build(&links),
            Err(ModelError::link(Field::LinkMass, ErrorKind::NotPositive, 0))
        );
        links[0].inertia_j = Mat3::zeros();
        let ok = build(&links).unwrap();
        assert!((ok.mass_arm() - 0.35).abs() < 1e-15);
        links[1].inertia_j = Mat3::zeros();
        assert_eq!(
            build(&links),
            Err(ModelError::link(
                Field::LinkInertia,
                ErrorKind::NotPositiveDefinite,
                1
            ))
        );
    }

    #[test]
    fn rotor_dynamics_fields() {
        let m = paper();
        let build = |tc: Real, slew: Real| {
            let r = RotorParams {
                time_constant: tc,
                slew_rate: slew,
                ..*m.rotors()
            };
            Model::new(
                9.81,
                *m.uav(),
                r,
                *m.base_position_b(),
                *m.base_rotation_b(),
                m.links(),
            )
            .map(|_| ())
        };
        assert_eq!(build(0.0, Real::INFINITY), Ok(()));
        assert_eq!(build(0.05, 2.0e4), Ok(()));
        let e = |f, k| Err(ModelError::new(f, k));
        assert_eq!(
            build(-1e-3, Real::INFINITY),
            e(Field::RotorTimeConstant, ErrorKind::NotPositive)
        );
        assert_eq!(
            build(Real::NAN, Real::INFINITY),
            e(Field::RotorTimeConstant, ErrorKind::NonFinite)
        );
        assert_eq!(
            build(0.0, 0.0),
            e(Field::RotorSlewRate, ErrorKind::NotPositive)
        );
        assert_eq!(
            build(0.0, Real::NAN),
            e(Field::RotorSlewRate, ErrorKind::NonFinite)
        );
    }
}
