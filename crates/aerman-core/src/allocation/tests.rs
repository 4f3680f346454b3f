//! Tests of the prioritised allocation.

use super::*;
use crate::fixtures::paper_model as paper;
use crate::model::Model;

/// A seeded xorshift64 stream of uniform numbers in [0, 1).
fn uniform(seed: u64) -> impl FnMut() -> Real {
    let mut state = seed;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as Real / (1u64 << 53) as Real
    }
}

#[test]
fn reproduces_feasible_wrench() {
    let a = Allocator::new(paper().rotors());
    let demand = Wrench {
        thrust: 49.05,
        torque_b: Vec3::new(0.8, -1.2, 0.15),
    };
    let (w, sat) = a.allocate(&demand);
    let got = a.wrench(&w);
    assert!((got.thrust - demand.thrust).abs() < crate::tol::scaled(1e-9));
    assert!((got.torque_b - demand.torque_b).norm() < crate::tol::scaled(1e-9));
    assert!(!sat.any());
}

#[test]
fn yaw_gives_way_first() {
    let m = paper();
    let a = Allocator::new(m.rotors());
    let demand = Wrench {
        thrust: 49.05,
        torque_b: Vec3::new(1.0, 0.5, 5.0),
    };
    let (w, sat) = a.allocate(&demand);
    let got = a.wrench(&w);
    assert!((got.torque_b.x - 1.0).abs() < crate::tol::scaled(1e-9));
    assert!((got.torque_b.y - 0.5).abs() < crate::tol::scaled(1e-9));
    assert!((got.thrust - 49.05).abs() < crate::tol::scaled(1e-9));
    assert!(sat.yaw > 0.0 && got.torque_b.z > 0.0);
    for v in w.iter().take(6) {
        assert!(
            *v >= m.rotors().min_speed - crate::tol::scaled(1e-9)
                && *v <= m.rotors().max_speed + crate::tol::scaled(1e-9)
        );
    }
}

/// Demands of every size and sign, including the edge where the
/// roll/pitch spread equals the speed range: never a panic, speeds
/// always within the limits, deficits always finite.
#[test]
fn fuzzed_demands_never_panic() {
    let m = paper();
    let r = m.rotors();
    let a = Allocator::new(r);
    let mut next = uniform(0x9E37_79B9_7F4A_7C15_u64);
    // Extremes of the scalar's range: about 1e-300 and 1e300 in f64.
    let scales = [
        0.0,
        Real::MIN_POSITIVE * 1e8,
        1e-3,
        1.0,
        10.0,
        100.0,
        1e6,
        Real::MAX * 1e-8,
    ];
    for i in 0..20_000 {
        let mut pick = || {
            let s = scales[(next() * scales.len() as Real) as usize % scales.len()];
            (2.0 * next() - 1.0) * s
        };
        let demand = Wrench {
            thrust: pick() + if i % 2 == 0 { 49.05 } else { 0.0 },
            torque_b: Vec3::new(pick(), pick(), pick()),
        };
        let (w, sat) = a.allocate(&demand);
        for v in w.iter().take(6) {
            assert!(
                *v >= r.min_speed - crate::tol::scaled(1e-9)
                    && *v <= r.max_speed + crate::tol::scaled(1e-9),
                "{demand:?} -> {w}"
            );
        }
        assert!(sat.thrust.is_finite() && sat.yaw.is_finite());
    }
    // The spread of the roll demand equals the range up to round-off.
    let u_range = r.max_speed * r.max_speed - r.min_speed * r.min_speed;
    let tx = u_range * r.thrust_coeff * r.arm_length;
    for k in -4..=4 {
        let demand = Wrench {
            thrust: 40.0,
            torque_b: Vec3::new(tx * (1.0 + k as Real * 1e-16), 0.0, 0.0),
        };
        let (w, _) = a.allocate(&demand);
        assert!(w.iter().all(|v| v.is_finite()));
    }
}

/// When saturated, the command moves continuously with the demand: the
/// final stage picks the unique minimum-norm setting, not an arbitrary
/// optimal vertex (which flipped between 172 and 1036 rad/s for a 1e-13
/// change of the demand).
#[test]
// A recorded f64 demand; the f32 build rounds its digits.
#[allow(clippy::excessive_precision)]
fn saturated_command_is_continuous() {
    let a = Allocator::new(paper().rotors());
    let base = Wrench {
        thrust: 40.755864735728764,
        torque_b: Vec3::new(-2.8161689177046654, -4.94520959336484, 0.3133274230383596),
    };
    let (w0, sat) = a.allocate(&base);
    assert!(sat.any());
    for eps in [1e-13, 1e-9, 1e-6] {
        let d = Wrench {
            thrust: base.thrust,
            torque_b: base.torque_b * (1.0 + eps),
        };
        let (w1, _) = a.allocate(&d);
        let jump = (w1 - w0).amax();
        assert!(jump < 1e-3 + 1e5 * eps, "eps {eps}: jump {jump} rad/s");
    }
}

/// The allocation of 20,000 fuzzed demands (saturated and not) on the
/// paper hexarotor, hashed bit for bit: the geometry refactor left every
/// output of the eq22 layout unchanged (hash recorded before it). Re-recorded
/// for the bounded simplex of the saturated path (`lp.rs`), whose optima
/// differ from the vertex enumeration's by rounding only: on these 20,000
/// demands speeds within 7.8e-12 rad/s, deficits within 5.7e-14 N / N m,
/// the same rotors at a limit. Re-recorded for the staged simplex
/// (`lp::Stages`: one warm-started tableau for the three stages, each
/// stopping where it meets the demand): against the ranges per stage it
/// replaced, speeds within 6.2e-12 rad/s (1.9e-11 with rotor 1 or 5
/// failed), deficits within 7.2e-14 N / N m, the same rotors at a limit.
#[test]
#[allow(clippy::unnecessary_cast)] // `to_bits` is u32 for an f32 `Real`
fn eq22_outputs_bit_identical() {
    if core::mem::size_of::<Real>() != 8 {
        return; // the hash is of the f64 build
    }
    let a = Allocator::new(paper().rotors());
    let mut next = uniform(0x2545_F491_4F6C_DD1D_u64);
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut mix = |x: Real| {
        h ^= x.to_bits() as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    };
    let mut n_sat = 0;
    for i in 0..20_000 {
        let s = [0.1, 1.0, 3.0, 10.0][i % 4];
        let demand = Wrench {
            thrust: 49.05 + (2.0 * next() - 1.0) * 10.0 * s,
            torque_b: Vec3::new(
                (2.0 * next() - 1.0) * s,
                (2.0 * next() - 1.0) * s,
                (2.0 * next() - 1.0) * 0.3 * s,
            ),
        };
        let (w, sat) = a.allocate(&demand);
        if sat.any() {
            n_sat += 1;
        }
        for v in w.iter().take(6) {
            mix(*v);
        }
        mix(sat.thrust);
        mix(sat.yaw);
        mix(sat.roll_pitch_b[0]);
        mix(sat.roll_pitch_b[1]);
        mix(sat.rotors_at_limit as Real);
    }
    assert!(n_sat > 5000, "{n_sat}");
    assert_eq!(h, EQ22_HASH, "hash {h:#x}, {n_sat} saturated");
}
const EQ22_HASH: u64 = 0x46b6_e6d3_a07f_b99a;

use crate::model::{Rotor, RotorGeometry};

/// `n` vertical rotors on a circle of radius `r`, the first at angle
/// `a0`, spins alternating (+ first).
fn ring(n: usize, r: Real, a0: Real) -> RotorParams {
    let mut rotors = [Rotor::empty(); MAX_ROTORS];
    for (i, rot) in rotors.iter_mut().enumerate().take(n) {
        let a = a0 + 2.0 * core::f64::consts::PI as Real * i as Real / n as Real;
        let (s, c) = math::sin_cos(a);
        rot.position_b = Vec3::new(r * c, r * s, 0.0);
        rot.spin = if i % 2 == 0 { 1.0 } else { -1.0 };
    }
    RotorParams {
        geometry: Some(RotorGeometry::from_slice(&rotors[..n])),
        ..*paper().rotors()
    }
}

fn check_exact(a: &Allocator, demand: &Wrench) {
    let (w, sat) = a.allocate(demand);
    let got = a.wrench(&w);
    assert!(!sat.any(), "{sat:?}");
    assert!((got.thrust - demand.thrust).abs() < crate::tol::scaled(1e-9) * demand.thrust);
    assert!((got.torque_b - demand.torque_b).norm() < crate::tol::scaled(1e-9));
}

#[test]
fn any_geometry_reproduces_feasible_wrenches() {
    let quarter = core::f64::consts::FRAC_PI_4 as Real;
    for (n, a0) in [(4, quarter), (6, 0.0), (8, 0.0), (5, 0.3)] {
        let r = ring(n, 0.3, a0);
        let a = Allocator::new(&r);
        assert_eq!(a.count(), n);
        assert_eq!(a.lost_axes(), 0, "{n} rotors");
        check_exact(
            &a,
            &Wrench {
                thrust: 30.0,
                torque_b: Vec3::new(0.4, -0.3, 0.05),
            },
        );
        // Unused slots are zero, every rotor within limits under saturation.
        let (w, sat) = a.allocate(&Wrench {
            thrust: 80.0,
            torque_b: Vec3::new(5.0, 2.0, 1.0),
        });
        assert!(sat.any());
        for (i, v) in w.iter().enumerate() {
            if i < n {
                assert!(*v >= r.min_speed - 1e-9 && *v <= r.max_speed + 1e-9);
            } else {
                assert_eq!(*v, 0.0);
            }
        }
    }
}

/// A tilted rotor adds lateral force: the thrust row is `−a_z c_T` and
/// the torque `c_T p × a − s c_τ a` (module docs).
#[test]
fn tilted_rotor_column() {
    let r = Rotor {
        position_b: Vec3::new(0.2, 0.1, -0.05),
        axis_b: Vec3::new(0.6, 0.0, -0.8),
        spin: -1.0,
        thrust_coeff: None,
        torque_coeff: None,
    };
    let c = effectiveness_column(&r, 2.0, 0.1);
    let f = r.axis_b * 2.0;
    let tau = r.position_b.cross(&f) + r.axis_b * 0.1;
    assert!((c[0] - 1.6).abs() < 1e-15);
    assert!((Vec3::new(c[1], c[2], c[3]) - tau).norm() < 1e-15);
}

/// Rotor 1 of the eq22 hexarotor failed: every axis keeps its rank, the
/// failed rotor is commanded min_speed and gives nothing; a quadrotor
/// losing a rotor loses hover thrust (with a positive min_speed), yaw too.
#[test]
fn failed_rotors() {
    let m = paper();
    let a = Allocator::new(m.rotors()).with_health(0b11_1110);
    assert_eq!(a.lost_axes(), 0);
    let (w, _) = a.allocate(&Wrench {
        thrust: 30.0,
        torque_b: Vec3::new(0.1, 0.1, 0.0),
    });
    assert_eq!(w[0], m.rotors().min_speed);
    let demand = Wrench {
        thrust: 30.0,
        torque_b: Vec3::new(0.2, -0.1, 0.0),
    };
    let (w, sat) = a.allocate(&demand);
    let got = a.wrench(&w);
    assert!(
        sat.thrust == 0.0 && sat.roll_pitch_b == [0.0, 0.0],
        "{sat:?}"
    );
    assert!((got.thrust - 30.0).abs() < 1e-9);
    let quad = ring(4, 0.3, core::f64::consts::FRAC_PI_4 as Real);
    let q = Allocator::new(&quad);
    assert_eq!(q.hover_lost(30.0), 0);
    let q1 = q.with_health(0b1110);
    assert_eq!(q1.lost_axes(), lost::YAW);
    assert_ne!(q1.hover_lost(30.0) & lost::THRUST, 0);
    let (w, _) = q1.allocate(&Wrench {
        thrust: 30.0,
        torque_b: Vec3::zeros(),
    });
    assert!(w
        .iter()
        .take(4)
        .all(|v| v.is_finite() && *v >= quad.min_speed - 1e-9 && *v <= quad.max_speed + 1e-9));
    // Two opposite rotors of a quadrotor: roll or pitch lost by rank.
    assert_ne!(
        q.with_health(0b1010).lost_axes() & (lost::ROLL | lost::PITCH),
        0
    );
}

#[test]
fn geometry_is_validated_with_the_rotor_index() {
    use crate::error::{ErrorKind, Field, ModelError};
    let m = paper();
    let build = |r: RotorParams| {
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
    let ok = ring(8, 0.4, 0.0);
    assert_eq!(build(ok), Ok(()));
    let mut g = ok.geometry.unwrap();
    g.count = 3;
    let e = build(RotorParams {
        geometry: Some(g),
        ..ok
    });
    assert_eq!(
        e,
        Err(ModelError::new(Field::RotorCount, ErrorKind::BadCount))
    );
    let mut g = ok.geometry.unwrap();
    g.rotors[2].axis_b = Vec3::new(0.0, 0.0, -2.0);
    let e = build(RotorParams {
        geometry: Some(g),
        ..ok
    });
    assert_eq!(
        e,
        Err(ModelError::link(Field::RotorAxis, ErrorKind::NotUnit, 2))
    );
    let mut g = ok.geometry.unwrap();
    g.rotors[5].spin = 0.5;
    let e = build(RotorParams {
        geometry: Some(g),
        ..ok
    });
    assert_eq!(
        e,
        Err(ModelError::link(Field::RotorSpin, ErrorKind::NotUnit, 5))
    );
    let mut g = ok.geometry.unwrap();
    g.rotors[7].thrust_coeff = Some(-1.0);
    let e = build(RotorParams {
        geometry: Some(g),
        ..ok
    });
    assert_eq!(
        e,
        Err(ModelError::link(
            Field::RotorThrustCoeff,
            ErrorKind::NotPositive,
            7
        ))
    );
    let mut g = ok.geometry.unwrap();
    g.rotors[1].position_b.x = Real::NAN;
    let e = build(RotorParams {
        geometry: Some(g),
        ..ok
    });
    assert_eq!(
        e,
        Err(ModelError::link(
            Field::RotorPosition,
            ErrorKind::NonFinite,
            1
        ))
    );
}

/// Whenever the fast path skips the deficit (nothing clamped or scaled,
/// rounding bound within tolerance), the full deficit is exactly zero, and
/// the skip is taken on nearly every unsaturated demand (measured: all
/// 28,770 in f64, 28,770 of 28,812 in f32; asserted over 90 %).
#[test]
fn fast_path_skip_only_when_deficit_is_zero() {
    let p = paper();
    let base = Allocator::new(p.rotors());
    let mut next = uniform(0x2545_F491_4F6C_DD1D_u64);
    let (mut skipped, mut in_box) = (0usize, 0usize);
    for alloc in [
        base,
        base.with_health(0b11_1110),
        Allocator::new(&ring(8, 0.3, 0.1)),
    ] {
        if !alloc.uniform || alloc.lost != 0 {
            continue;
        }
        let hover = alloc.max_thrust() * 0.5;
        let tmax = alloc.max_thrust() * 0.05;
        for i in 0..20_000 {
            let s = [1e-6, 0.01, 0.1, 0.3, 1.0, 3.0][i % 6];
            let demand = Wrench {
                thrust: hover * (1.0 + s * (2.0 * next() - 1.0)),
                torque_b: Vec3::new(
                    tmax * s * (2.0 * next() - 1.0),
                    tmax * s * (2.0 * next() - 1.0),
                    tmax * s * 0.1 * (2.0 * next() - 1.0),
                ),
            };
            let (u, exact) = alloc.fast_u(&demand);
            let full = alloc.deficit(&demand, &u);
            if exact {
                skipped += 1;
                assert_eq!(clamp_all(&u, alloc.u_min, alloc.u_max), u);
                assert!(!full.any(), "{demand:?}: {full:?}");
            }
            if !full.any() {
                in_box += 1;
            }
        }
    }
    assert!(
        skipped * 10 > in_box * 9 && in_box > 10_000,
        "{skipped} of {in_box}"
    );
}
