//! A point mass folded into a link (`docs/derivations.md#payload`):
//! [`Model::with_payload`] and the one computation behind it and behind
//! `Controller::set_payload`.

use crate::error::{ErrorKind, Field, ModelError};
use crate::model::{check_link_body, LinkParams, Model};
use crate::validate::all_finite_outlined as all_finite;
use crate::{Mat3, Real, Vec3};

impl Model {
    /// The model with a point mass `mass` (kg, ≥ 0) at `com` (m, in Σ_j:
    /// the frame of link `j`'s `com_j`) folded into link `link` (1-based,
    /// `None` = the last): mass `m_j + m_p`, CoM
    /// `(m_j c_j + m_p c_p)/(m_j + m_p)`, inertia about the new CoM by the
    /// parallel-axis theorem (`docs/derivations.md#payload`). Validated as
    /// [`Model::new`] validates a file (a payload on a massless link is a
    /// zero inertia and refused as `LinkInertia`). `mass = 0` returns the
    /// model unchanged. Refused: a negative or non-finite mass
    /// ([`Field::LinkMass`]), a non-finite `com` ([`Field::LinkCom`]).
    pub fn with_payload(
        &self,
        mass: Real,
        com: &Vec3,
        link: Option<usize>,
    ) -> Result<Self, ModelError> {
        let j = self.link_index(link)?;
        let mut m = *self;
        m.fold_payload(j, mass, com)?;
        Ok(m)
    }

    /// [`Model::with_payload`] in place on link `j` (0-based), the link
    /// checked as [`Model::new`] checks it (the other links are unchanged);
    /// on error `self` is unchanged.
    pub(crate) fn fold_payload(
        &mut self,
        j: usize,
        mass: Real,
        com: &Vec3,
    ) -> Result<(), ModelError> {
        let l = self
            .links()
            .get(j)
            .copied()
            .ok_or(ModelError::new(Field::ArmLinks, ErrorKind::BadRange))?;
        let folded = folded_link(&l, mass, com, j)?;
        self.replace_link(j, &folded);
        Ok(())
    }
}

/// `d` gives the point-mass inertia `m (|d|² 1 − d dᵀ)` per unit mass.
fn point_inertia(d: &Vec3) -> Mat3 {
    Mat3::identity() * d.norm_squared() - d * d.transpose()
}

/// The link `l` with the point mass `mass` at `com` (Σ_j) folded in
/// (`docs/derivations.md#payload`), checked as [`Model::new`] checks a
/// link's mass, CoM and inertia (`l` is a validated link: its placement and
/// DH row, which the fold leaves unchanged, passed the same checks already);
/// `j` (0-based) names the link in errors.
pub(crate) fn folded_link(
    l: &LinkParams,
    mass: Real,
    com: &Vec3,
    j: usize,
) -> Result<LinkParams, ModelError> {
    let mut folded = *l;
    fold_into(&mut folded, mass, com, j)?;
    check_link_body(&folded, j)?;
    Ok(folded)
}

/// The fold of [`folded_link`] in place (mass, CoM and inertia; the link
/// unchanged for `mass = 0`), unchecked but for the payload's own values.
fn fold_into(l: &mut LinkParams, mass: Real, com: &Vec3, j: usize) -> Result<(), ModelError> {
    if !mass.is_finite() {
        return Err(ModelError::link(Field::LinkMass, ErrorKind::NonFinite, j));
    }
    if mass < 0.0 {
        return Err(ModelError::link(Field::LinkMass, ErrorKind::NotPositive, j));
    }
    if !all_finite(com.as_slice()) {
        return Err(ModelError::link(Field::LinkCom, ErrorKind::NonFinite, j));
    }
    if mass == 0.0 {
        return Ok(());
    }
    let total = l.mass + mass;
    let c = (l.com_j * l.mass + com * mass) / total;
    let inertia =
        l.inertia_j + point_inertia(&(l.com_j - c)) * l.mass + point_inertia(&(com - c)) * mass;
    l.mass = total;
    l.com_j = c;
    l.inertia_j = (inertia + inertia.transpose()) * 0.5;
    Ok(())
}
