//! Run N estimate-and-control steps of the core controller in a Rust loop.
//!
//! ```text
//! step_loop [--arm paper|seven] [--steps N] [--batches B]
//! ```
//! Prints one `key=value` line: the median and minimum time per step over
//! `B` batches of `N` steps (wall clock), the size of the controller state
//! and a checksum of the rotor speeds. The measurement sequence (1000
//! distinct steps, cycled) is built before timing starts, so under
//! `valgrind --tool=callgrind` the difference of the instruction counts of
//! two runs with different `N` (and `--batches 1`) is the cost of the steps
//! alone: `benches/compare.py` does that.

use aerman_benches::{controller, sequence, setpoint, Arm};
use aerman_core::control::Controller;
use aerman_core::estimator::Measurement;
use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

/// The timed loop: `steps` steps, cycling through `seq`.
#[inline(never)]
fn run_steps(c: &mut Controller, seq: &[Measurement], steps: usize) -> f64 {
    let sp = setpoint();
    let mut sum = 0.0;
    for m in seq.iter().cycle().take(steps) {
        let out = c.step(black_box(m), black_box(&sp));
        sum += black_box(out.rotor_speeds).iter().sum::<f64>();
    }
    sum
}

fn parse_args() -> Result<(Arm, usize, usize), String> {
    let mut arm = Arm::Paper;
    let mut steps = 100_000;
    let mut batches = 21;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |name: &str| args.next().ok_or(format!("{name}: missing value"));
        match a.as_str() {
            "--arm" => {
                let v = value("--arm")?;
                arm = Arm::parse(&v).ok_or(format!("--arm: unknown arm {v:?} (paper, seven)"))?;
            }
            "--steps" => {
                let v = value("--steps")?;
                steps = v
                    .parse()
                    .map_err(|_| format!("--steps: not a count: {v:?}"))?;
            }
            "--batches" => {
                let v = value("--batches")?;
                batches = v
                    .parse()
                    .ok()
                    .filter(|b| *b > 0)
                    .ok_or(format!("--batches: not a positive count: {v:?}"))?;
            }
            other => {
                return Err(format!(
                    "unknown argument {other:?} (--arm, --steps, --batches)"
                ))
            }
        }
    }
    Ok((arm, steps, batches))
}

fn main() -> ExitCode {
    let (arm, steps, batches) = match parse_args() {
        Ok(v) => v,
        Err(e) => {
            eprintln!("step_loop: {e}");
            return ExitCode::from(2);
        }
    };
    let model = match arm.model() {
        Ok(m) => m,
        Err(e) => {
            eprintln!("step_loop: model refused: {e:?}");
            return ExitCode::FAILURE;
        }
    };
    let mut c = match controller(&model) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("step_loop: controller refused: {e:?}");
            return ExitCode::FAILURE;
        }
    };
    let seq = sequence(&model, 1000);
    let mut per_step = Vec::with_capacity(batches);
    let mut checksum = 0.0;
    for _ in 0..batches {
        let t0 = Instant::now();
        checksum += run_steps(&mut c, &seq, steps);
        let dt = t0.elapsed().as_secs_f64();
        per_step.push(dt * 1e9 / steps.max(1) as f64);
    }
    per_step.sort_by(f64::total_cmp);
    let median = per_step
        .get(per_step.len() / 2)
        .copied()
        .unwrap_or(f64::NAN);
    let min = per_step.first().copied().unwrap_or(f64::NAN);
    println!(
        "arm={} n_links={} steps={} batches={} ns_per_step_median={:.1} ns_per_step_min={:.1} \
         controller_bytes={} checksum={:.6e}",
        arm.name(),
        model.n_links(),
        steps,
        batches,
        median,
        min,
        core::mem::size_of::<Controller>(),
        checksum
    );
    ExitCode::SUCCESS
}
