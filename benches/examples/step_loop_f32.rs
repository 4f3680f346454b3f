//! `step_loop`'s timed loop of the whole step in single precision: the core
//! compiled with `Real = f32` (package `aerman-core-f32`), on the same
//! measurements (`aerman_benches::sequence`, rounded to f32), the same PD
//! gains and set point and the default options (integral action on).
//!
//! ```text
//! step_loop_f32 [--arm paper|seven] [--steps N] [--batches B] [--warmup W]
//! ```
//! Prints one `key=value` line as `step_loop` does (median and minimum ns
//! per call over the batches, the controller's size, a checksum).

use aerman_benches::{sequence, setpoint, Arm};
use aerman_core_f32::control::{Controller, ControllerConfig, GainMatrix, Setpoint};
use aerman_core_f32::estimator::Measurement;
use aerman_core_f32::{fixtures, Vec3};
use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

fn v3(v: &aerman_core::Vec3) -> Vec3 {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

/// The f64 fixture measurement rounded to f32.
fn to_f32(m: &aerman_core::estimator::Measurement) -> Measurement {
    Measurement {
        position_n: v3(&m.position_n),
        velocity_n: v3(&m.velocity_n),
        euler: v3(&m.euler),
        omega_b: v3(&m.omega_b),
        q: m.q.map(|x| x as f32),
        qd: m.qd.map(|x| x as f32),
        qdd: m.qdd.map(|a| a.map(|x| x as f32)),
        specific_force_b: m.specific_force_b.as_ref().map(v3),
        rotor_speeds: m.rotor_speeds.map(|a| a.map(|x| x as f32)),
    }
}

/// `aerman_benches::pd_gains` in f32.
fn pd_gains() -> GainMatrix {
    let (kp, kd, kpa, kda) = (4.0, 4.0, 100.0, 20.0);
    GainMatrix::from_fn(|r, c| match (r, c) {
        (r, c) if r < 3 && c == r => -kp,
        (r, c) if r < 3 && c == r + 3 => -kd,
        (r, c) if r >= 3 && c == r + 3 => -kpa,
        (r, c) if r >= 3 && c == r + 6 => -kda,
        _ => 0.0,
    })
}

#[inline(never)]
fn run_steps(c: &mut Controller, seq: &[Measurement], sp: &Setpoint, steps: usize) -> f64 {
    let mut sum = 0.0;
    for m in seq.iter().cycle().take(steps) {
        let out = c.step_ref(black_box(m), black_box(sp));
        sum += f64::from(black_box(out.rotor_speeds).iter().sum::<f32>());
    }
    sum
}

fn main() -> ExitCode {
    let (mut arm, mut steps, mut batches) = (Arm::Paper, 100_000usize, 21usize);
    let mut warmup = 0usize;
    let mut it = std::env::args().skip(1);
    while let Some(f) = it.next() {
        let v = it.next().unwrap_or_default();
        match f.as_str() {
            "--arm" => match Arm::parse(&v) {
                Some(a) => arm = a,
                None => {
                    eprintln!("step_loop_f32: unknown arm {v:?}");
                    return ExitCode::from(2);
                }
            },
            "--steps" => steps = v.parse().unwrap_or(steps),
            "--batches" => batches = v.parse().unwrap_or(batches).max(1),
            "--warmup" => warmup = v.parse().unwrap_or(warmup),
            _ => {
                eprintln!(
                    "step_loop_f32: usage: [--arm paper|seven] [--steps N] [--batches B] \
                     [--warmup W]"
                );
                return ExitCode::from(2);
            }
        }
    }
    let (model64, model) = match arm {
        Arm::Paper => (arm.model(), fixtures::paper_model()),
        Arm::Seven => (arm.model(), fixtures::seven_link_model()),
    };
    let Ok(model64) = model64 else {
        return ExitCode::FAILURE;
    };
    let seq: Vec<Measurement> = sequence(&model64, 1000).iter().map(to_f32).collect();
    let sp64 = setpoint();
    let sp = Setpoint {
        position_n: v3(&sp64.position_n),
        yaw: sp64.yaw as f32,
        ..Setpoint::default()
    };
    let mut c = match Controller::new(&model, &pd_gains(), ControllerConfig::default()) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("step_loop_f32: controller refused: {e:?}");
            return ExitCode::FAILURE;
        }
    };
    if warmup > 0 {
        // Untimed, not in the checksum (see `step_loop --warmup`).
        black_box(run_steps(&mut c, &seq, &sp, warmup));
    }
    let mut per_call = Vec::with_capacity(batches);
    let mut checksum = 0.0;
    for _ in 0..batches {
        let t0 = Instant::now();
        checksum += run_steps(&mut c, &seq, &sp, steps);
        per_call.push(t0.elapsed().as_secs_f64() * 1e9 / steps.max(1) as f64);
    }
    per_call.sort_by(f64::total_cmp);
    let median = per_call
        .get(per_call.len() / 2)
        .copied()
        .unwrap_or(f64::NAN);
    let min = per_call.first().copied().unwrap_or(f64::NAN);
    println!(
        "arm={} n_links={} stage=step scalar=f32 steps={steps} batches={batches} \
         ns_per_call_median={median:.1} ns_per_call_min={min:.1} warmup={warmup} controller_bytes={} \
         integral=on checksum={checksum:?}",
        arm.name(),
        model.n_links(),
        core::mem::size_of::<Controller>(),
    );
    ExitCode::SUCCESS
}
