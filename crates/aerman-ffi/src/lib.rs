//! # aerman-ffi
//!
//! The C ABI of `aerman-core` for firmware: one estimate-and-control step of
//! the aerial manipulator (disturbance estimator, eq32/eq24/eq28 control law,
//! eq22 allocation) into six rotor speeds, in memory the caller owns.
//!
//! - Every type crossing the boundary is `#[repr(C)]` plain data
//!   (module `types`); where the core has the type (error enums, noise model,
//!   status bits, saturation) the ABI uses the core's own.
//! - The controller state [`AermanController`] is opaque but caller-allocated
//!   (`AERMAN_CONTROLLER_SIZE` bytes, 8-byte aligned): a static, a stack
//!   variable or a member of a larger struct. It holds no pointers, so it may
//!   be copied with `memcpy` and restored later.
//! - Every function (module `abi`) checks its pointers (module `checks`:
//!   null or misaligned → a code, nothing written) and returns an
//!   [`AermanCode`]. None allocates, none unwinds, and bad numbers never
//!   abort: the core refuses them (module `convert` only maps its errors)
//!   and the step returns the
//!   safe hover command with [`AermanCode::SafeCommand`].
//! - In the release profile (`panic = "abort"`) the crate is `#![no_std]`
//!   with its own panic handler, so the static library needs neither an
//!   allocator nor an unwinder; the core is written so that no panic path
//!   exists (the workspace denies `unwrap`, `expect`, `panic` and panicking
//!   indexing). Builds that unwind (tests, the dev profile) link `std`
//!   instead, because a `no_std` crate cannot provide unwinding.
//!
//! Units and frames are those of `aerman-core`: SI, NED inertial frame, FRD
//! body frame at the UAV's centre of mass, Euler Z-Y-X (roll, pitch, yaw)
//! (docs/derivations.md#frames). Matrices are row-major.
#![no_std]
// The C ABI needs raw pointers; the workspace denies unsafe code everywhere
// else. Every unsafe block carries a `// SAFETY:` comment.
#![allow(unsafe_code)]
#![deny(clippy::undocumented_unsafe_blocks)]

#[cfg(panic = "unwind")]
extern crate std;

// The scalar: with the feature `f32` the name `aerman_core` is the twin
// package aerman-core-f32 (the same source with `Real = f32`), so every
// `aerman_core::` path below, and `Real`, follow it.
#[cfg(feature = "f32")]
extern crate aerman_core_f32 as aerman_core;

/// The value of a `Result<T, AermanCode>`, or return its code.
macro_rules! take {
    ($e:expr) => {
        match $e {
            Ok(v) => v,
            Err(code) => return code,
        }
    };
}

mod abi;
mod checks;
mod convert;
mod types;

pub use abi::*;
pub use convert::{
    controller_from_params, default_config, diagnostics, model_from_params, step_controller,
};
pub use types::*;

/// Size in bytes of the Rust state inside an [`AermanController`].
pub const fn state_size() -> usize {
    core::mem::size_of::<State>()
}

/// The release build is `no_std`: nothing in the step can panic (the
/// workspace lints deny every panicking construct in the core), so this
/// handler is unreachable. If it were ever reached, it parks the CPU rather
/// than unwinding into C.
#[cfg(not(panic = "unwind"))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    loop {
        core::hint::spin_loop();
    }
}

/// The prebuilt `core` of hosted targets (e.g. x86_64 Linux) is compiled for
/// unwinding, and its unwind tables name this personality routine. With
/// `panic = "abort"` nothing unwinds, so it is never called; defining it here
/// keeps the static library free of undefined unwinding symbols. (Bare-metal
/// targets ship a `core` built with `panic = "abort"` that names none.)
#[cfg(all(not(panic = "unwind"), not(target_os = "none")))]
#[no_mangle]
extern "C" fn rust_eh_personality() {}
