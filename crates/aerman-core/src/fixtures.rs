//! Test and benchmark platforms, typed once (cargo feature `fixtures`, off
//! by default): the paper platform of `examples/paper_hexarm.toml`, a
//! 7-link arm on the same UAV, and the conversion of a DH arm to placements.

use crate::error::ModelError;
use crate::math::consts::FRAC_PI_2;
use crate::model::{LinkParams, Model, Placement, RotorParams, UavParams};
use crate::{math, Mat3, Real, Vec3, MAX_LINKS};

/// `g`, m/s².
pub const GRAVITY: Real = 9.81;

/// The paper's UAV: 4.2 kg, `I_b = diag(0.09, 0.09, 0.16)` kg m².
pub fn paper_uav() -> UavParams {
    UavParams {
        mass: 4.2,
        inertia_b: Mat3::from_diagonal(&Vec3::new(0.09, 0.09, 0.16)),
    }
}

/// The paper's rotors: `d = 0.45` m, `c_T = 1.2e-5` N/(rad/s)²,
/// `c_τ = 2e-7` N m/(rad/s)², 150-1050 rad/s, ideal (no lag, no slew limit).
pub fn paper_rotors() -> RotorParams {
    RotorParams {
        arm_length: 0.45,
        thrust_coeff: 1.2e-5,
        torque_coeff: 2.0e-7,
        min_speed: 150.0,
        max_speed: 1050.0,
        time_constant: 0.0,
        slew_rate: Real::INFINITY,
        geometry: None,
    }
}

/// `^B o_0` of the paper platform, m: 0.1 m below O.
pub fn paper_base_position() -> Vec3 {
    Vec3::new(0.0, 0.0, 0.1)
}

/// `^B R_0` of the paper platform: the arm's base z axis points forward.
pub fn paper_base_rotation() -> Mat3 {
    Mat3::new(0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0)
}

fn link(a: Real, alpha: Real, d: Real, mass: Real, com: Vec3, inertia: Vec3) -> LinkParams {
    LinkParams {
        placement: None,
        a,
        alpha,
        d,
        theta_offset: 0.0,
        mass,
        com_j: com,
        inertia_j: Mat3::from_diagonal(&inertia),
    }
}

/// The paper's two links (0.45 + 0.35 kg).
pub fn paper_links() -> [LinkParams; 2] {
    [
        link(
            0.15,
            FRAC_PI_2,
            0.0,
            0.45,
            Vec3::new(-0.075, 0.0, 0.0),
            Vec3::new(2.0e-4, 1.1e-3, 1.1e-3),
        ),
        link(
            0.25,
            0.0,
            0.0,
            0.35,
            Vec3::new(-0.10, 0.0, 0.0),
            Vec3::new(1.5e-4, 2.2e-3, 2.2e-3),
        ),
    ]
}

/// The paper's UAV, rotors and arm base carrying `links`, validated.
pub fn paper_platform(links: &[LinkParams]) -> Result<Model, ModelError> {
    Model::new(
        GRAVITY,
        paper_uav(),
        paper_rotors(),
        paper_base_position(),
        paper_base_rotation(),
        links,
    )
}

/// The platform of `examples/paper_hexarm.toml` (a test checks that
/// `Model::new` accepts it unchanged).
pub fn paper_model() -> Model {
    Model::assemble(
        GRAVITY,
        paper_uav(),
        paper_rotors(),
        paper_base_position(),
        paper_base_rotation(),
        &paper_links(),
    )
}

/// The links of [`seven_link_model`]: alternating ±π/2 twists, short
/// offsets, 1.05 kg in all, CoM half-way back along each link and a
/// slender-rod-like inertia.
pub fn seven_links() -> [LinkParams; MAX_LINKS] {
    let rows: [(Real, Real, Real, Real); MAX_LINKS] = [
        (0.00, FRAC_PI_2, 0.05, 0.25),
        (0.12, -FRAC_PI_2, 0.00, 0.20),
        (0.00, FRAC_PI_2, 0.10, 0.18),
        (0.10, -FRAC_PI_2, 0.00, 0.15),
        (0.00, FRAC_PI_2, 0.08, 0.12),
        (0.06, -FRAC_PI_2, 0.00, 0.10),
        (0.04, 0.0, 0.02, 0.05),
    ];
    let mut links = [LinkParams::empty(); MAX_LINKS];
    for (l, (a, alpha, d, m)) in links.iter_mut().zip(rows) {
        let len = math::sqrt(a * a + d * d).max(0.02);
        let ix = 0.5 * m * 0.02 * 0.02;
        let iyz = m * len * len / 12.0 + ix / 2.0;
        *l = link(
            a,
            alpha,
            d,
            m,
            Vec3::new(-a / 2.0, 0.0, -d / 2.0),
            Vec3::new(ix, iyz, iyz),
        );
    }
    links
}

/// A 7-link arm on the paper's UAV, the largest arm the core holds (a test
/// checks that `Model::new` accepts it unchanged).
pub fn seven_link_model() -> Model {
    Model::assemble(
        GRAVITY,
        paper_uav(),
        paper_rotors(),
        paper_base_position(),
        paper_base_rotation(),
        &seven_links(),
    )
}

/// `Rz(θ)`.
fn rot_z(theta: Real) -> Mat3 {
    let (s, c) = math::sin_cos(theta);
    Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// `Rx(α)`.
fn rot_x(alpha: Real) -> Mat3 {
    let (s, c) = math::sin_cos(alpha);
    Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// The same arm after the base pose `(base_position, base_rotation)`,
/// written as pure general joints (DH rows and `θ` zero) with the base at
/// Σ_B (`docs/platforms.md#joints`): `P_1 = ^B T_0 P'_1 Rz(θ_1)`,
/// `P_j = Tz(d_{j-1}) Tx(a_{j-1}) Rx(α_{j-1}) P'_j Rz(θ_j)` (`P'_j` link j's
/// own placement, identity for a DH row), and link j's CoM and inertia
/// moved from Σ_j to the frame right after its rotation by
/// `Tz(d_j) Tx(a_j) Rx(α_j)`.
pub fn dh_to_placements(
    base_position: &Vec3,
    base_rotation: &Mat3,
    links: &[LinkParams],
) -> [LinkParams; MAX_LINKS] {
    let mut out = [LinkParams::empty(); MAX_LINKS];
    let (mut prev_r, mut prev_t) = (*base_rotation, *base_position);
    for (l, o) in links.iter().zip(out.iter_mut()) {
        let (own_r, own_t) = match &l.placement {
            Some(p) => (p.rotation, p.translation),
            None => (Mat3::identity(), Vec3::zeros()),
        };
        let rx = rot_x(l.alpha);
        let tx = Vec3::new(l.a, 0.0, l.d);
        *o = LinkParams {
            placement: Some(Placement {
                rotation: prev_r * own_r * rot_z(l.theta_offset),
                translation: prev_t + prev_r * own_t,
            }),
            mass: l.mass,
            com_j: rx * l.com_j + tx,
            inertia_j: rx * l.inertia_j * rx.transpose(),
            ..LinkParams::empty()
        };
        (prev_r, prev_t) = (rx, tx);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixtures_are_valid_models() {
        assert_eq!(paper_platform(&paper_links()), Ok(paper_model()));
        assert_eq!(paper_platform(&seven_links()), Ok(seven_link_model()));
        assert_eq!(paper_model().n_links(), 2);
        assert!((paper_model().mass_total() - 5.0).abs() < 1e-12);
        assert!((seven_link_model().mass_arm() - 1.05).abs() < 1e-12);
        let conv = dh_to_placements(
            &paper_base_position(),
            &paper_base_rotation(),
            &seven_links(),
        );
        assert!(paper_platform(&conv).is_ok());
    }
}
