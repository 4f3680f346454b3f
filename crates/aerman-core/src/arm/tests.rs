//! The kinematics' tests: a reference written with nalgebra's full 3×3
//! products, which the column-wise chain must match to round-off, and the
//! joint types' geometry.

use super::*;
use crate::error::ErrorKind;
use crate::fixtures::paper_model as paper;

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

/// Largest entry-wise difference of one field over the links, relative to
/// the field's largest entry.
fn field_rel<const R: usize, const C: usize>(
    x: &[nalgebra::SMatrix<Real, R, C>],
    y: &[nalgebra::SMatrix<Real, R, C>],
) -> Real {
    let scale = x
        .iter()
        .map(|u| u.amax())
        .fold(Real::MIN_POSITIVE, Real::max);
    x.iter()
        .zip(y)
        .map(|(u, v)| (u - v).amax() / scale)
        .fold(0.0, Real::max)
}

/// [`field_rel`] of every field, the largest.
fn max_rel(a: &ArmKinematics, b: &ArmKinematics) -> Real {
    let n = a.n;
    let vec = |x: &[Vec3; MAX_LINKS], y: &[Vec3; MAX_LINKS]| field_rel(&x[..n], &y[..n]);
    let mat = |x: &[Mat3; MAX_LINKS], y: &[Mat3; MAX_LINKS]| field_rel(&x[..n], &y[..n]);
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
    for_each_exact_state(|m, _, k, [q, qd, qdd]| {
        let n = m.n_links();
        let (q, qd, qdd) = (&q[..n], &qd[..n], &qdd[..n]);
        worst = worst.max(max_rel(k, &reference(m, q, qd, qdd)));
        // Exactly symmetric inertias (eq16, eq17 rely on it).
        assert!(k.inertia_b.iter().all(|i| *i == i.transpose()));
    });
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

/// Every model of [`exact_models`] at the 16 samples of [`exact_joints`]:
/// `f(model, sample, kinematics, joints)`.
pub(crate) fn for_each_exact_state(
    mut f: impl FnMut(&Model, usize, &ArmKinematics, &[[Real; MAX_LINKS]; 3]),
) {
    for m in exact_models() {
        let n = m.n_links();
        for s in 0..16 {
            let j = exact_joints(s);
            let mut k = ArmKinematics::default();
            k.update(&m, &j[0][..n], &j[1][..n], Some(&j[2][..n]))
                .unwrap();
            f(&m, s, &k, &j);
        }
    }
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
