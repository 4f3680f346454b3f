//! Fixtures shared by the criterion benches (`benches/stages.rs`) and the
//! `step_loop` example: the platforms of `aerman_core::fixtures` (the paper
//! platform, 2 links as `examples/paper_hexarm.toml`, and a 7-link arm on
//! the same UAV), a per-axis PD gain and a deterministic, varying
//! measurement sequence near hover.

use aerman_core::control::{Controller, ControllerConfig, GainMatrix, Setpoint};
use aerman_core::estimator::Measurement;
use aerman_core::{fixtures, math, ConfigError, Model, ModelError, Vec3, MAX_LINKS};

/// Which arm a benchmark runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arm {
    /// The paper's 2-link arm (0.45 + 0.35 kg).
    Paper,
    /// A 7-link arm of 1.05 kg in total.
    Seven,
}

impl Arm {
    pub const ALL: [Arm; 2] = [Arm::Paper, Arm::Seven];

    pub fn name(self) -> &'static str {
        match self {
            Arm::Paper => "paper2",
            Arm::Seven => "seven7",
        }
    }

    /// Parse `paper`/`paper2` or `seven`/`seven7`/`7`.
    pub fn parse(s: &str) -> Option<Arm> {
        match s {
            "paper" | "paper2" | "2" => Some(Arm::Paper),
            "seven" | "seven7" | "7" => Some(Arm::Seven),
            _ => None,
        }
    }

    pub fn model(self) -> Result<Model, ModelError> {
        match self {
            Arm::Paper => paper_model(),
            Arm::Seven => seven_link_model(),
        }
    }
}

/// The platform of `examples/paper_hexarm.toml` ([`fixtures::paper_model`];
/// a `Result` for the callers that unwrap it).
pub fn paper_model() -> Result<Model, ModelError> {
    Ok(fixtures::paper_model())
}

/// A 7-link arm on the paper's UAV ([`fixtures::seven_link_model`]).
pub fn seven_link_model() -> Result<Model, ModelError> {
    Ok(fixtures::seven_link_model())
}

/// Per-axis PD gain of eq32: `ν1 = −4 e_p − 4 e_v` (closed-loop poles at
/// −2, −2 rad/s), `ν2 = −100 e_Φ − 20 e_Φ̇` (−10, −10 rad/s).
pub fn pd_gains() -> GainMatrix {
    let (kp, kd, kpa, kda) = (4.0, 4.0, 100.0, 20.0);
    GainMatrix::from_fn(|r, c| match (r, c) {
        (r, c) if r < 3 && c == r => -kp,
        (r, c) if r < 3 && c == r + 3 => -kd,
        (r, c) if r >= 3 && c == r + 3 => -kpa,
        (r, c) if r >= 3 && c == r + 6 => -kda,
        _ => 0.0,
    })
}

/// A controller with the default options for `model`
/// ([`ControllerConfig::for_model`]) and [`pd_gains`].
pub fn controller(model: &Model) -> Result<Controller, ConfigError> {
    Controller::new(model, &pd_gains(), ControllerConfig::for_model(model))
}

/// Cheap deterministic noise in [−1, 1] (a 64-bit LCG hash of `k`).
fn noise(k: u64) -> f64 {
    let x = k
        .wrapping_mul(6_364_136_223_846_793_005)
        .wrapping_add(1_442_695_040_888_963_407);
    ((x >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// The measurement of step `k` (1 kHz): the vehicle near hover with a slow
/// wobble and sensor noise, the arm swinging, accelerometer present, rotor
/// speeds left to the controller's own last command. Every motion has a
/// whole number of periods in 1 s, so a loop cycling through 1000 steps
/// has no jump where it wraps around.
pub fn measurement(model: &Model, k: usize) -> Measurement {
    let t = k as f64 * 1e-3;
    let kk = k as u64 * 16;
    let w1 = 2.0 * core::f64::consts::PI;
    let s = |w: f64| math::sin_cos(w * t).0;
    let c = |w: f64| math::sin_cos(w * t).1;
    let mut q = [0.0; MAX_LINKS];
    let mut qd = [0.0; MAX_LINKS];
    for (j, (qj, qdj)) in q.iter_mut().zip(qd.iter_mut()).enumerate() {
        if j < model.n_links() {
            let w = w1 * (1 + j % 2) as f64;
            let phase = j as f64;
            let (sj, cj) = math::sin_cos(w * t + phase);
            *qj = 0.1 * sj - if j == 1 { 1.0 } else { 0.0 };
            *qdj = 0.1 * w * cj + 0.01 * noise(kk + 8 + j as u64);
        }
    }
    let n3 =
        |o: u64, scale: f64| Vec3::new(noise(kk + o), noise(kk + o + 1), noise(kk + o + 2)) * scale;
    Measurement {
        position_n: Vec3::new(0.02 * s(w1), -0.01 * c(w1), -1.0 + 0.01 * s(2.0 * w1)) + n3(0, 1e-3),
        velocity_n: Vec3::new(
            0.02 * w1 * c(w1),
            0.01 * w1 * s(w1),
            0.02 * w1 * c(2.0 * w1),
        ) + n3(3, 1e-2),
        euler: Vec3::new(0.02 * s(w1), -0.015 * c(2.0 * w1), 0.1 + 0.01 * s(w1)),
        omega_b: Vec3::new(
            0.02 * w1 * c(w1),
            0.03 * w1 * s(2.0 * w1),
            0.01 * w1 * c(w1),
        ) + n3(9, 3e-3),
        q,
        qd,
        qdd: None,
        specific_force_b: Some(Vec3::new(0.0, 0.0, -model.gravity()) + n3(12, 2e-2)),
        rotor_speeds: None,
    }
}

/// A fixed setpoint: hold 1 m up (NED z = −1) at yaw 0.1 rad.
pub fn setpoint() -> Setpoint {
    Setpoint {
        position_n: Vec3::new(0.0, 0.0, -1.0),
        yaw: 0.1,
        ..Setpoint::default()
    }
}

/// `n` consecutive measurements starting at step 0.
pub fn sequence(model: &Model, n: usize) -> Vec<Measurement> {
    (0..n).map(|k| measurement(model, k)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use aerman_core::control::ControlStatus;

    /// Both fixtures are valid models, and the PD controller runs the
    /// sequence, cycled three times as the benches do, without refusing an
    /// input, saturating or putting a rotor at a limit (so the benches time
    /// the regular path, not the safe command or the exact allocation).
    #[test]
    fn fixtures_run_the_regular_path() {
        for arm in Arm::ALL {
            let m = arm.model().unwrap();
            assert_eq!(m.n_links(), if arm == Arm::Paper { 2 } else { 7 });
            let mut c = controller(&m).unwrap();
            let sp = setpoint();
            for k in 0..3000 {
                let out = c.step(&measurement(&m, k % 1000), &sp);
                assert_eq!(out.status, ControlStatus::default(), "{arm:?} step {k}");
                assert_eq!(out.saturation.rotors_at_limit, 0, "{arm:?} step {k}");
            }
        }
    }

    #[test]
    fn noise_is_bounded_and_varies() {
        let v: Vec<f64> = (0..1000).map(noise).collect();
        assert!(v.iter().all(|x| (-1.0..=1.0).contains(x)));
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        assert!(mean.abs() < 0.1);
        assert!(v.windows(2).all(|w| w[0] != w[1]));
    }
}
