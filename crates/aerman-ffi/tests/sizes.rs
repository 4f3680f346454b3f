//! The controller state of this build (f64, or f32 with the feature `f32`)
//! fits its caller-allocated buffer; the f32 state and buffer fit the
//! firmware budget of 8 KiB. `-- --nocapture` prints the figures that
//! benches/firmware.py reports.

use aerman_ffi::{state_size, AERMAN_CONTROLLER_SIZE};

#[test]
fn state_fits_its_buffer_and_the_f32_budget() {
    let scalar = if cfg!(feature = "f32") { "f32" } else { "f64" };
    eprintln!(
        "scalar={scalar} state_bytes={} buffer_bytes={AERMAN_CONTROLLER_SIZE}",
        state_size()
    );
    assert!(state_size() <= AERMAN_CONTROLLER_SIZE);
    if cfg!(feature = "f32") {
        // Measured 5,352 bytes; the buffer is the 8 KiB budget itself.
        assert!(state_size() <= 8 * 1024 && AERMAN_CONTROLLER_SIZE <= 8 * 1024);
    }
}
