//! The body of the `worst_case` examples, in the scalar of the core the
//! including file names as `super::ac` (`aerman_core` or `aerman_core_f32`).

use super::ac::allocation::MAX_ROTORS;
use super::ac::control::{ControlOutput, Controller, ControllerConfig, Setpoint};
use super::ac::estimator::Measurement;
use super::ac::{fixtures, Model, Real, RotorParams, Vec3, MAX_LINKS};
use aerman_benches::{sequence, Arm};
use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

/// The step whose instructions callgrind collects (the `black_box` keeps
/// it distinct from [`plain_step`], which LTO would otherwise merge it with).
#[inline(never)]
fn measured_step(c: &mut Controller, m: &Measurement, sp: &Setpoint) -> ControlOutput {
    c.step(black_box(m), sp)
}

/// Every other step.
#[inline(never)]
fn plain_step(c: &mut Controller, m: &Measurement, sp: &Setpoint) -> ControlOutput {
    c.step(m, sp)
}

/// Deterministic uniform in [−1, 1].
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> Real {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0) as Real
    }
}

#[path = "scalar.rs"]
mod scalar;
use scalar::{convert, pd_gains, setpoint};

/// The model with its rotors' speed ceiling at `frac` of the original.
fn weakened(m: &Model, frac: Real) -> Result<Model, super::ac::ModelError> {
    let rotors = RotorParams {
        max_speed: m.rotors().max_speed * frac,
        ..*m.rotors()
    };
    Model::new(
        m.gravity(),
        *m.uav(),
        rotors,
        *m.base_position_b(),
        *m.base_rotation_b(),
        m.links(),
    )
}

/// The fuzzed sequence: measurement and set point of every step.
fn fuzzed(model: &Model, n: usize, seed: u64) -> Vec<(Measurement, Setpoint)> {
    let mut g = Lcg(seed);
    let nl = model.n_links();
    let r = model.rotors();
    let mut sp = setpoint();
    let mut out = Vec::with_capacity(n);
    let g0 = model.gravity();
    for k in 0..n {
        let quarter = (4 * k) / n.max(1);
        let n3 = |g: &mut Lcg, s: Real| Vec3::new(g.next(), g.next(), g.next()) * s;
        if (quarter == 0 || quarter == 3) && k % 50 == 0 {
            sp = Setpoint {
                position_n: n3(&mut g, 20.0),
                yaw: g.next() * super::ac::math::consts::PI,
                ..Setpoint::default()
            };
        }
        let mut q = [0.0; MAX_LINKS];
        let mut qd = [0.0; MAX_LINKS];
        for j in 0..nl {
            if let (Some(a), Some(b)) = (q.get_mut(j), qd.get_mut(j)) {
                if quarter == 2 {
                    *a = if (k / 20 + j) % 2 == 0 { 3.1 } else { -3.1 };
                    *b = 20.0 * g.next();
                } else {
                    *a = 0.5 * g.next();
                    *b = 2.0 * g.next();
                }
            }
        }
        let euler = if quarter == 1 {
            Vec3::new(1.3 * g.next(), 1.3 * g.next(), 3.1 * g.next())
        } else {
            n3(&mut g, 0.2)
        };
        let omega_b = if quarter == 1 {
            n3(&mut g, 10.0)
        } else {
            n3(&mut g, 1.0)
        };
        // The first rotor-failure step also drops the accelerometer and
        // brings a planner's q̈: on a warmed-up controller the position and
        // joint banks, frozen at their fixed point, thaw in the middle of
        // the step (`aerman_core::kalman`), so that cost is in the sequence.
        let thaw = k == (3 * n) / 4;
        let rotor_speeds = (quarter == 3).then(|| {
            let mut w = [r.max_speed; MAX_ROTORS];
            w[0] = r.min_speed;
            w
        });
        let m = Measurement {
            position_n: Vec3::new(0.0, 0.0, -1.0) + n3(&mut g, 0.5),
            velocity_n: n3(&mut g, 3.0),
            euler,
            omega_b,
            q,
            qd,
            qdd: thaw.then_some([0.0; MAX_LINKS]),
            specific_force_b: Some(Vec3::new(0.0, 0.0, -g0) + n3(&mut g, 5.0)).filter(|_| !thaw),
            rotor_speeds,
        };
        out.push((m, sp));
    }
    out
}

/// Per-step time (ns), minimum over `passes` runs of the whole sequence on
/// a fresh controller; and the number of saturated steps.
fn time_steps(
    fresh: &Controller,
    seq: &[(Measurement, Setpoint)],
    passes: usize,
) -> (Vec<f64>, usize) {
    let mut overhead = f64::INFINITY;
    for _ in 0..1000 {
        let t0 = Instant::now();
        let t1 = Instant::now();
        overhead = overhead.min((t1 - t0).as_nanos() as f64);
    }
    let mut best = vec![f64::INFINITY; seq.len()];
    let mut saturated = 0;
    for pass in 0..passes {
        let mut c = *fresh;
        for ((m, sp), b) in seq.iter().zip(best.iter_mut()) {
            let t0 = Instant::now();
            let out = plain_step(&mut c, black_box(m), black_box(sp));
            let dt = (Instant::now() - t0).as_nanos() as f64 - overhead;
            black_box(&out);
            *b = b.min(dt.max(0.0));
            if pass == 0 && out.saturation.any() {
                saturated += 1;
            }
        }
    }
    (best, saturated)
}

/// p50, p99, max and the index of the max.
fn summary(t: &[f64]) -> (f64, f64, f64, usize) {
    let mut s = t.to_vec();
    s.sort_by(f64::total_cmp);
    let at = |p: f64| {
        s.get(((s.len() as f64 - 1.0) * p).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    let (imax, max) =
        t.iter().enumerate().fold(
            (0, f64::NEG_INFINITY),
            |a, (i, v)| if *v > a.1 { (i, *v) } else { a },
        );
    (at(0.5), at(0.99), max, imax)
}

struct Args {
    arm: Arm,
    steps: usize,
    passes: usize,
    seed: u64,
    warmup: usize,
    only: Option<String>,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        arm: Arm::Paper,
        steps: 2000,
        passes: 15,
        seed: 13,
        warmup: 2000,
        only: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = |name: &str| it.next().ok_or(format!("{name}: missing value"));
        match flag.as_str() {
            "--arm" => {
                let v = value("--arm")?;
                a.arm = Arm::parse(&v).ok_or(format!("--arm: unknown arm {v:?}"))?;
            }
            "--steps" => {
                a.steps = value("--steps")?
                    .parse()
                    .map_err(|e| format!("--steps: {e}"))?
            }
            "--passes" => {
                a.passes = value("--passes")?
                    .parse()
                    .map_err(|e| format!("--passes: {e}"))?
            }
            "--seed" => {
                a.seed = value("--seed")?
                    .parse()
                    .map_err(|e| format!("--seed: {e}"))?
            }
            "--warmup" => {
                a.warmup = value("--warmup")?
                    .parse()
                    .map_err(|e| format!("--warmup: {e}"))?
            }
            "--only" => a.only = Some(value("--only")?),
            other => {
                return Err(format!(
                "unknown argument {other:?} (--arm, --steps, --passes, --seed, --warmup, --only)"
            ))
            }
        }
    }
    Ok(a)
}

pub fn main(prog: &str) -> ExitCode {
    let a = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{prog}: {e}");
            return ExitCode::from(2);
        }
    };
    let nominal_model = match a.arm {
        Arm::Paper => fixtures::paper_model(),
        Arm::Seven => fixtures::seven_link_model(),
    };
    let Ok(model64) = a.arm.model() else {
        return ExitCode::FAILURE;
    };
    let (nominal_model, model) = match weakened(&nominal_model, 0.8).map(|w| (nominal_model, w)) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("{prog}: model refused: {e:?}");
            return ExitCode::FAILURE;
        }
    };
    let cfg = ControllerConfig::default();
    let (mut fresh, mut fresh_nominal) = match (
        Controller::new(&model, &pd_gains(), cfg),
        Controller::new(&nominal_model, &pd_gains(), cfg),
    ) {
        (Ok(c), Ok(n)) => (c, n),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("{prog}: controller refused: {e:?}");
            return ExitCode::FAILURE;
        }
    };
    let seq = fuzzed(&model, a.steps, a.seed);
    let sp = setpoint();
    let nominal: Vec<(Measurement, Setpoint)> = sequence(&model64, 1000)
        .iter()
        .map(|m| (convert(m), sp))
        .collect();
    // Both controllers first fly the nominal sequence: the timed steps are
    // those of a converged controller, Kalman banks frozen.
    for k in 0..a.warmup {
        if let Some((m, sp)) = nominal.get(k % nominal.len().max(1)) {
            black_box(plain_step(&mut fresh, m, sp));
            black_box(plain_step(&mut fresh_nominal, m, sp));
        }
    }
    if let Some(only) = &a.only {
        let (mut c, run): (Controller, &[(Measurement, Setpoint)]) = match only.as_str() {
            "nominal" => (fresh_nominal, &nominal),
            _ => (fresh, &seq),
        };
        let pick: Option<usize> = only.parse().ok();
        let mut sum = 0.0;
        for (k, (m, sp)) in run.iter().enumerate() {
            let out = if pick.is_none() || pick == Some(k) {
                measured_step(&mut c, m, sp)
            } else {
                plain_step(&mut c, m, sp)
            };
            // `Real` is f32 in `worst_case_f32`: the conversion is not useless there.
            #[allow(clippy::useless_conversion)]
            let s: f64 = out.rotor_speeds.iter().map(|v| f64::from(*v)).sum();
            sum += s;
        }
        println!("only={only} checksum={sum:?}");
        return ExitCode::SUCCESS;
    }
    let (t_fuzz, saturated) = time_steps(&fresh, &seq, a.passes);
    let (t_nom, _) = time_steps(&fresh_nominal, &nominal, a.passes);
    let (p50, p99, max, imax) = summary(&t_fuzz);
    let (n50, n99, nmax, nimax) = summary(&t_nom);
    let quarter = [
        "setpoint_steps",
        "extreme_attitude",
        "joint_range",
        "rotor_failure",
    ]
    .get((4 * imax) / a.steps.max(1))
    .copied()
    .unwrap_or("?");
    println!(
        "arm={} scalar={} steps={} passes={} seed={} warmup={} thaw_step={} saturated_steps={} \
         fuzzed_p50_ns={p50:.1} \
         fuzzed_p99_ns={p99:.1} fuzzed_max_ns={max:.1} worst_step={imax} worst_quarter={quarter} \
         nominal_p50_ns={n50:.1} nominal_p99_ns={n99:.1} nominal_max_ns={nmax:.1} \
         nominal_worst_step={nimax} worst_over_nominal_median={:.2}",
        a.arm.name(),
        core::any::type_name::<Real>(),
        a.steps,
        a.passes,
        a.seed,
        a.warmup,
        (3 * a.steps) / 4,
        saturated,
        max / n50
    );
    ExitCode::SUCCESS
}
