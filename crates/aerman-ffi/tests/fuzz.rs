//! Fuzzing the C ABI's step: arbitrary floats (NaN, ±inf, ±1e300,
//! subnormals, θ = ±π/2), arbitrary joint counts and presence flags, through
//! `aerman_controller_step`. Every call returns `OK` or `SAFE_COMMAND` with
//! finite rotor speeds within the model's limits; nothing aborts.
//!
//! Bounded in CI (20 000 steps); the long run is
//! `AERMAN_FUZZ_STEPS=1000000 cargo test --release -p aerman-ffi --test fuzz`.
// Bit-for-bit against the f64 core and f64 fuzz values: the f64 ABI only
// (the f32 core is compared with the f64 one in tests/f32_replay.rs).
#![cfg(not(feature = "f32"))]
#![allow(unsafe_code)]
// Test code: the library's no-panic lints do not apply to the harness.
#![allow(
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic,
    clippy::unwrap_used
)]

mod common;

use aerman_benches::{measurement, paper_model, setpoint};
use aerman_ffi::*;
use common::*;

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn float(&mut self, plausible: f64) -> f64 {
        const SPECIAL: [f64; 11] = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e300,
            -1e300,
            5e-324,
            0.0,
            -0.0,
            std::f64::consts::FRAC_PI_2,
            -std::f64::consts::FRAC_PI_2,
            2e6,
        ];
        match self.next() % 10 {
            0 => SPECIAL[(self.next() % SPECIAL.len() as u64) as usize],
            _ => (2.0 * self.unit() - 1.0) * plausible,
        }
    }
    fn fill(&mut self, v: &mut [f64], plausible: f64) {
        for x in v.iter_mut() {
            *x = self.float(plausible);
        }
    }
}

#[test]
fn c_step_survives_arbitrary_input() {
    let steps: usize = std::env::var("AERMAN_FUZZ_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_000);
    let model = paper_model().unwrap();
    let r = *model.rotors();
    let mut st = init(&model);
    let sp0 = common::setpoint(&setpoint());
    let mut rng = Rng(0xD1B5_4A32_D192_ED03);
    let (mut ok, mut safe) = (0usize, 0usize);
    for k in 0..steps {
        let mut m = common::measurement(&measurement(&model, k % 1000), 2);
        let mut sp = sp0;
        if k % 3 == 0 {
            rng.fill(&mut m.position, 5.0);
            rng.fill(&mut m.velocity, 2.0);
            rng.fill(&mut m.euler, 1.6);
            rng.fill(&mut m.body_rate, 3.0);
            rng.fill(&mut m.q, 4.0);
            rng.fill(&mut m.qd, 4.0);
            rng.fill(&mut m.qdd, 20.0);
            rng.fill(&mut m.specific_force, 12.0);
            rng.fill(&mut m.rotor_speeds, 1200.0);
            m.n_joints = (rng.next() % 9) as u32;
            m.has_qdd = (rng.next() % 3) as u32;
            m.has_specific_force = (rng.next() % 2) as u32;
            m.has_rotor_speeds = (rng.next() % 2) as u32;
            rng.fill(&mut sp.position, 10.0);
            sp.yaw = rng.float(4.0);
        }
        let (code, out) = step(&mut st, &m, &sp);
        match code {
            AermanCode::Ok => ok += 1,
            AermanCode::SafeCommand => safe += 1,
            other => panic!("step {k}: {other:?}"),
        }
        for w in out.rotor_speeds.into_iter().take(out.rotor_count as usize) {
            assert!(
                w.is_finite() && w >= r.min_speed && w <= r.max_speed,
                "step {k}: rotor speed {w}"
            );
        }
    }
    assert!(ok > 0 && safe > 0, "{ok} ok, {safe} safe");
}
