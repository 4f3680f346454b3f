//! Tests of the prioritised allocation.

use super::*;
use crate::fixtures::paper_model as paper;

#[test]
fn reproduces_feasible_wrench() {
    let a = Allocator::new(paper().rotors());
    let demand = Wrench {
        thrust: 49.05,
        torque_b: Vec3::new(0.8, -1.2, 0.15),
    };
    let (w, sat) = a.allocate(&demand);
    let got = a.wrench(&w);
    assert!((got.thrust - demand.thrust).abs() < 1e-9);
    assert!((got.torque_b - demand.torque_b).norm() < 1e-9);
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
    assert!((got.torque_b.x - 1.0).abs() < 1e-9);
    assert!((got.torque_b.y - 0.5).abs() < 1e-9);
    assert!((got.thrust - 49.05).abs() < 1e-9);
    assert!(sat.yaw > 0.0 && got.torque_b.z > 0.0);
    for v in w.iter() {
        assert!(*v >= m.rotors().min_speed - 1e-9 && *v <= m.rotors().max_speed + 1e-9);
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
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as Real / (1u64 << 53) as Real
    };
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
        for v in w.iter() {
            assert!(
                *v >= r.min_speed - 1e-9 && *v <= r.max_speed + 1e-9,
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
