//! The stages of the estimate-and-control step, each in its own
//! `#[inline(never)]` function `stage_<name>`, called `--calls N` times on
//! the inputs of `benches/benches/stages.rs`, so that callgrind's inclusive
//! cost of each function divided by N is the stage's instruction count:
//!
//! ```text
//! valgrind --tool=callgrind --callgrind-out-file=cg.out \
//!     target/release/examples/stage_costs --arm paper --calls 1000 [--warmup 2000]
//! callgrind_annotate --inclusive=yes cg.out | grep stage_
//! ```
//! (`benches/compare.py` does that and prints the table.) Stages: DH
//! kinematics and eq15-eq17 (`kinematics_inertia`), the Kalman filter work of
//! the estimator (`kalman`), the coupled dynamics solve
//! (`model_accelerations`), eq20/eq21 (`disturbance`), the whole estimator
//! (`estimator`, which contains the four before; `estimator_transient`),
//! allocation within the limits (`allocation`) and saturated
//! (`allocation_saturated`), and the whole step, `Controller::step_ref`
//! (the output by reference, not copied) (`step`;
//! `step_transient`); the control law (eq32 position loop, eq24, eq28
//! attitude) is not public alone: it is `step − estimator − allocation`.
//!
//! The stateful stages (Kalman banks, estimator, step) first run `--warmup`
//! calls (default 2000) outside the `stage_` functions, so that their rows
//! are the nominal step: the Kalman banks' covariances frozen at their fixed
//! point (`aerman_core::kalman`, after 850-1650 steps). Three rows keep the
//! cost before that visible: `kalman_unfrozen` (the same banks, thawed
//! before every call by `set_covariance`, outside the stage: the covariance
//! work at the fixed point), and `estimator_transient` / `step_transient`
//! (every call on a copy, made outside the stage, of the estimator or
//! controller after 100 steps, given step 101's measurement: filters
//! converging, nothing frozen).
//!
//! `stage_costs_f32` is the same on the core compiled with `Real = f32`
//! (`aerman-core-f32`; the measurements drawn in f64 and rounded).

use std::process::ExitCode;

/// The core this build runs.
mod ac {
    pub use aerman_core::*;
}

#[path = "common/stage_costs_body.rs"]
mod body;

fn main() -> ExitCode {
    body::main("stage_costs")
}
