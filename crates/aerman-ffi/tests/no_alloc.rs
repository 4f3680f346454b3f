//! Zero heap allocations: a counting global allocator around 10⁵
//! estimate-and-control steps through the C ABI.
#![allow(unsafe_code)]

mod common;

use aerman_benches::{measurement, paper_model, setpoint, seven_link_model};
use aerman_ffi::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Counts allocations (alloc, alloc_zeroed, realloc) made by threads whose
/// `COUNTING` flag is set; forwards everything to the system allocator.
struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // `const` initialisation: reading it never allocates.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn note() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
    }
}

// SAFETY: every method forwards to `System` with the same arguments, so the
// GlobalAlloc contract holds as it does for `System`; counting only touches
// an atomic and a const-initialised thread-local.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: forwarded unchanged; the caller upholds `alloc`'s contract.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: as for `alloc`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as for `alloc`.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// 10⁵ estimate-and-control steps (plus init, diagnostics, reset and the
/// safe-command paths) allocate nothing: counted by the global allocator,
/// which does see an allocation made on purpose inside the counted region.
#[test]
fn steps_allocate_nothing() {
    let models = [paper_model().unwrap(), seven_link_model().unwrap()];
    // Everything the loop reads is prepared before counting starts.
    let seqs: Vec<Vec<AermanMeasurement>> = models
        .iter()
        .map(|m| {
            (0..1000)
                .map(|k| {
                    let mut c = common::measurement(&measurement(m, k), m.n_links());
                    match k % 250 {
                        17 => c.euler[0] = Real::NAN,
                        42 => c.euler[1] = common::r(std::f64::consts::FRAC_PI_2),
                        99 => c.n_joints += 1,
                        _ => {}
                    }
                    c
                })
                .collect()
        })
        .collect();
    let params: Vec<AermanModelParams> = models.iter().map(common::params).collect();
    let gains = common::gains(&aerman_benches::pd_gains());
    let config = common::c_default_config();
    let sp = common::setpoint(&setpoint());
    let mut states = [common::zeroed_state(), common::zeroed_state()];
    let mut out = AermanOutput {
        rotor_speeds: [0.0; 8],
        rotor_count: 0,
        status: 0,
        error_input: AERMAN_INPUT_NONE,
        error_kind: AERMAN_ERROR_KIND_NONE,
    };
    let mut diag = std::mem::MaybeUninit::<AermanDiagnostics>::uninit();
    let (mut ok, mut safe) = (0usize, 0usize);

    COUNTING.with(|c| c.set(true));
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for ((st, p), seq) in states.iter_mut().zip(&params).zip(&seqs) {
        let st: *mut AermanController = &mut **st;
        // SAFETY: all pointers are valid for their types and unaliased.
        unsafe {
            let code = aerman_controller_init(st, p, &gains, &config, std::ptr::null_mut());
            assert_eq!(code, AermanCode::Ok);
            for m in seq.iter().cycle().take(50_000) {
                match aerman_controller_step(st, m, &sp, &mut out) {
                    AermanCode::Ok => ok += 1,
                    AermanCode::SafeCommand => safe += 1,
                    other => panic!("unexpected {other:?}"),
                }
                assert_eq!(
                    aerman_controller_diagnostics(st, diag.as_mut_ptr()),
                    AermanCode::Ok
                );
            }
            assert_eq!(aerman_controller_reset(st), AermanCode::Ok);
        }
    }
    let during = ALLOCATIONS.load(Ordering::SeqCst) - before;
    // The counter works: one deliberate allocation is seen.
    let probe = std::hint::black_box(Box::new(1u8));
    let with_probe = ALLOCATIONS.load(Ordering::SeqCst) - before;
    COUNTING.with(|c| c.set(false));
    drop(probe);

    assert_eq!(ok + safe, 100_000);
    assert_eq!(safe, 2 * 3 * 200, "the NaN, gimbal-lock and n_joints steps");
    assert_eq!(during, 0, "allocations during 10^5 steps");
    assert_eq!(with_probe, 1, "the counting allocator missed a Box");
}
