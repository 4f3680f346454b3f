//! `stage_costs` on the core compiled with `Real = f32` (`aerman-core-f32`):
//! the same stages, inputs (the measurements drawn in f64, rounded) and
//! output line.

use std::process::ExitCode;

/// The core this build runs.
mod ac {
    pub use aerman_core_f32::*;
}

#[path = "common/stage_costs_body.rs"]
mod body;

fn main() -> ExitCode {
    body::main("stage_costs_f32")
}
