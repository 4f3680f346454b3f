//! Peak stack of one estimate-and-control step, by stack painting (x86_64).
//!
//! The region below the stack pointer of a thread with a 1 MiB stack is
//! filled with a pattern, one step runs, and the deepest overwritten word
//! gives the stack the step used (its frames and everything it called,
//! including the C ABI wrapper). Run with `--nocapture` to see the figure;
//! `cargo test --release -p aerman-ffi --test stack -- --nocapture` gives the
//! optimised figure reported in docs/benchmarks.md.
#![allow(unsafe_code)]

mod common;

#[cfg(target_arch = "x86_64")]
mod painting {
    use std::arch::asm;

    pub const PAINT_BYTES: usize = 256 * 1024;
    const PATTERN: u64 = 0x5AA5_C33C_0FF0_9669;

    /// Bytes of stack below this function's frame that `f` touched.
    #[inline(never)]
    pub fn stack_used(f: &mut dyn FnMut()) -> usize {
        let sp: usize;
        // SAFETY: reads the stack pointer into a register; no memory access.
        unsafe { asm!("mov {}, rsp", out(reg) sp, options(nomem, nostack, preserves_flags)) };
        let lo = sp - PAINT_BYTES;
        // SAFETY: writes the pattern to [sp - PAINT_BYTES, sp): free stack of
        // this thread (spawned with a stack far larger than PAINT_BYTES, so
        // the range is mapped and above the guard page) that holds no live
        // Rust object: everything of this frame lies at or above `sp`.
        unsafe {
            asm!(
                "2:",
                "mov qword ptr [{p}], {pat}",
                "add {p}, 8",
                "cmp {p}, {end}",
                "jb 2b",
                p = inout(reg) lo => _,
                end = in(reg) sp,
                pat = in(reg) PATTERN,
                options(nostack),
            )
        };
        f();
        let first: usize;
        // SAFETY: reads back the same range, which is still mapped, free
        // stack of this thread; stops at the first word `f` overwrote.
        unsafe {
            asm!(
                "2:",
                "cmp qword ptr [{p}], {pat}",
                "jne 3f",
                "add {p}, 8",
                "cmp {p}, {end}",
                "jb 2b",
                "3:",
                p = inout(reg) lo => first,
                end = in(reg) sp,
                pat = in(reg) PATTERN,
                options(nostack, readonly),
            )
        };
        sp - first
    }
}

/// One step (2- and 7-link arms, with and without the model
/// pseudo-measurement, regular and saturated with the exact allocation)
/// uses less than the budget: 16 KiB optimised
/// (what firmware links), 128 KiB unoptimised. The painting is checked to
/// see a 4 KiB stack array.
#[cfg(target_arch = "x86_64")]
#[test]
fn one_step_fits_the_stack_budget() {
    use aerman_benches::{measurement, paper_model, setpoint, seven_link_model};
    use aerman_ffi::*;
    let budget = if cfg!(debug_assertions) {
        128 * 1024
    } else {
        16 * 1024
    };
    let worker = std::thread::Builder::new()
        .stack_size(1024 * 1024)
        .spawn(move || {
            let mut probe = || {
                let a = std::hint::black_box([1u8; 4096]);
                std::hint::black_box(&a);
            };
            let seen = painting::stack_used(&mut probe);
            // Unoptimised code copies the array once more.
            assert!(
                (4096..12288).contains(&seen),
                "painting saw {seen} bytes for a 4 KiB array"
            );
            let mut peaks = Vec::new();
            for model in [paper_model().unwrap(), seven_link_model().unwrap()] {
                let n = model.n_links();
                let mut st = common::init(&model);
                let near = common::setpoint(&setpoint());
                // 50 m away and a 2.5 rad yaw error: tilt-limited and
                // saturated (yaw authority is small), the exact allocation runs.
                let mut far = near;
                far.position = [50.0, -50.0, -1.0];
                far.yaw = 2.6;
                let mut peak = 0;
                let mut saturated = 0;
                for k in 0..40 {
                    let mut m = common::measurement(&measurement(&model, k), n);
                    if k % 2 == 1 {
                        m.has_rotor_speeds = 1;
                        m.rotor_speeds = [800.0; 8];
                    }
                    let sp = if k >= 20 { far } else { near };
                    let mut out = std::mem::MaybeUninit::<AermanOutput>::uninit();
                    let stp: *mut AermanController = &mut *st;
                    let mut run = || {
                        // SAFETY: valid pointers for their types.
                        let code =
                            unsafe { aerman_controller_step(stp, &m, &sp, out.as_mut_ptr()) };
                        assert_eq!(code, AermanCode::Ok);
                    };
                    peak = peak.max(painting::stack_used(&mut run));
                    // SAFETY: written by the OK step above.
                    let status = unsafe { out.assume_init() }.status;
                    if status & ControlStatus::SATURATED != 0 {
                        saturated += 1;
                    }
                }
                assert!(saturated > 0, "{n} links: the saturated path never ran");
                peaks.push((n, peak));
            }
            peaks
        })
        .unwrap();
    let peaks = worker.join().unwrap();
    for (n, peak) in peaks {
        eprintln!("peak stack of one step, {n} links: {peak} bytes (budget {budget})");
        assert!(peak > 256, "{n} links: implausibly small stack {peak}");
        assert!(peak <= budget, "{n} links: {peak} bytes > budget {budget}");
    }
}
