//! Worst case of the estimate-and-control step over a fuzzed saturating
//! sequence, against the nominal sequence of `step_loop`, in one process.
//!
//! ```text
//! worst_case [--arm paper|seven] [--steps N] [--passes P] [--seed S] [--warmup W]
//! worst_case_f32 ...                         # the same on aerman-core-f32
//! worst_case --arm paper --only K            # step K through `measured_step`
//! worst_case --arm paper --only all          # every fuzzed step through it
//! worst_case --arm paper --only nominal      # every nominal step through it
//! ```
//! The fuzzed sequence (seeded, 1 kHz, controller with the default options
//! of `ControllerConfig::default()`: compensation on, eq21 (`TauForm::Paper`),
//! integral action on, no delay, unmodelled rejection off) runs on the
//! model with its rotors' `max_speed` lowered to 80 % (a weakened vehicle:
//! hover needs 64 % of the thrust ceiling), in four quarters:
//! 1. huge set-point steps: a new position (±20 m) and yaw (±π) every 50 steps;
//! 2. extreme attitudes: roll and pitch up to ±1.3 rad, body rates ±10 rad/s;
//! 3. the arm at its joint range: q at ±3.1 rad, q̇ up to ±20 rad/s;
//! 4. rotor failure: the measured rotor speeds with rotor 1 at `min_speed`,
//!    the others at `max_speed`, with the set-point steps of quarter 1.
//!    Its first step (`thaw_step`) also drops the accelerometer and brings
//!    a planner's q̈: the position and joint Kalman banks, frozen at their
//!    covariance fixed point, thaw in the middle of that step.
//!
//! Both controllers (fuzzed and nominal) first fly `W` steps (default 2000)
//! of the nominal sequence, untimed: the timed steps are those of a
//! converged controller (the Kalman banks freeze after 850-1650 steps; a
//! step before that costs more), as a vehicle in flight runs them.
//!
//! Timing: each of `P` passes runs the whole sequence on a fresh controller
//! and times every step with `Instant` (its own cost, measured as the
//! smallest empty interval, is subtracted); a step's time is its minimum
//! over the passes. Prints p50 / p99 / max and the worst step's index, for
//! the fuzzed and for the nominal sequence, as `key=value` lines.
//!
//! `--only K` runs the fuzzed sequence once and sends step K alone through
//! the `#[inline(never)]` function `measured_step` (the others through
//! `plain_step`): under `valgrind --tool=callgrind
//! --toggle-collect='*measured_step*'` the collected instructions are that
//! step's (`benches/compare.py` does that for the worst step).

//! The body is `common/worst_case_body.rs`, shared with `worst_case_f32`.

use std::process::ExitCode;

/// The core this build runs.
mod ac {
    pub use aerman_core::*;
}

#[path = "common/worst_case_body.rs"]
mod body;

fn main() -> ExitCode {
    body::main("worst_case")
}
