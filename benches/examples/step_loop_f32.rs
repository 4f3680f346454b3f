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

use aerman_benches::{sequence, Arm};
use aerman_core_f32::control::{Controller, ControllerConfig, Setpoint};
use aerman_core_f32::estimator::Measurement;
use aerman_core_f32::fixtures;
use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

mod ac {
    pub use aerman_core_f32::*;
}

#[path = "common/scalar.rs"]
mod scalar;
use scalar::{convert, pd_gains, setpoint};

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
    let seq: Vec<Measurement> = sequence(&model64, 1000).iter().map(convert).collect();
    let sp = setpoint();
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
