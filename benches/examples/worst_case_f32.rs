//! `worst_case` on the core compiled with `Real = f32` (`aerman-core-f32`):
//! the same fuzzed saturating sequence (drawn in f64, rounded) and the same
//! nominal sequence, same options and output line (`scalar=f32`).

use std::process::ExitCode;

/// The core this build runs.
mod ac {
    pub use aerman_core_f32::*;
}

#[path = "common/worst_case_body.rs"]
mod body;

fn main() -> ExitCode {
    body::main("worst_case_f32")
}
