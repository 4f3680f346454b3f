//! What the C ABI checks itself, before anything reaches the core: pointers
//! (null, alignment), the controller's magic word, and counts that index the
//! fixed C arrays. Values are the core's to check.

use crate::convert::NO_ERROR;
use crate::types::{AermanCode, AermanController, AermanError, State, AERMAN_MAX_LINKS, MAGIC};
use core::ptr;

/// `n_links` as an index bound of `AermanModelParams.links`, or `None` when
/// the array cannot hold that many (the core judges the count otherwise).
pub(crate) fn link_count(n_links: u32) -> Option<usize> {
    let n = usize::try_from(n_links).ok()?;
    (n <= AERMAN_MAX_LINKS).then_some(n)
}

/// Copy a `T` from a caller pointer after the null and alignment checks.
///
/// # Safety
/// A non-null, aligned `p` must point to readable memory holding a `T`. All
/// input types of this ABI are plain data valid for every bit pattern.
pub(crate) unsafe fn read_in<T>(p: *const T) -> Result<T, AermanCode> {
    if p.is_null() {
        return Err(AermanCode::NullPointer);
    }
    if !p.is_aligned() {
        return Err(AermanCode::Misaligned);
    }
    // SAFETY: non-null and aligned (checked above); readable and holding a
    // valid `T` by this function's contract. Copying (not borrowing) keeps
    // the value valid even if the caller's output buffers overlap it.
    Ok(unsafe { ptr::read(p) })
}

/// Check a required output pointer.
pub(crate) fn check_out<T>(p: *mut T) -> Result<(), AermanCode> {
    if p.is_null() {
        Err(AermanCode::NullPointer)
    } else if !p.is_aligned() {
        Err(AermanCode::Misaligned)
    } else {
        Ok(())
    }
}

/// Check an optional output pointer (NULL allowed).
pub(crate) fn check_optional_out<T>(p: *mut T) -> Result<(), AermanCode> {
    if !p.is_null() && !p.is_aligned() {
        Err(AermanCode::Misaligned)
    } else {
        Ok(())
    }
}

/// Write `v` through a pointer that passed [`check_out`].
///
/// # Safety
/// `p` must be non-null, aligned and writable for a `T`.
pub(crate) unsafe fn write_out<T>(p: *mut T, v: T) {
    // SAFETY: by this function's contract; `ptr::write` does not read or
    // drop the old contents, which may be uninitialised.
    unsafe { ptr::write(p, v) }
}

/// Write `v` through a pointer that passed [`check_optional_out`], unless
/// it is NULL.
///
/// # Safety
/// A non-null `p` must be aligned and writable for a `T`.
pub(crate) unsafe fn write_optional_out<T>(p: *mut T, v: T) {
    if !p.is_null() {
        // SAFETY: non-null here; aligned and writable by the contract.
        unsafe { write_out(p, v) }
    }
}

/// The end of every `*_init`: the built state written to `st`, or, on a
/// refusal, only its magic word zeroed (the state marked uninitialised);
/// then the error (or none) to `error`. Returns the code.
///
/// # Safety
/// `st` must have passed [`check_out`] and be writable for a `T`; `magic`
/// must point to the state's magic word inside it; `error` must have passed
/// [`check_optional_out`] and be writable when non-null.
pub(crate) unsafe fn finish_init<T>(
    st: *mut T,
    magic: *mut u64,
    built: Result<T, (AermanCode, AermanError)>,
    error: *mut AermanError,
) -> AermanCode {
    let (code, err) = match built {
        Ok(state) => {
            // SAFETY: by this function's contract.
            unsafe { write_out(st, state) };
            (AermanCode::Ok, NO_ERROR)
        }
        Err((code, e)) => {
            // SAFETY: as above; only the plain u64 magic word is written.
            unsafe { write_out(magic, 0) };
            (code, e)
        }
    };
    // SAFETY: by this function's contract.
    unsafe { write_optional_out(error, err) };
    code
}

/// The state inside an initialised controller.
///
/// # Safety
/// A non-null, 8-byte-aligned `ctrl` must point to `AERMAN_CONTROLLER_SIZE`
/// readable bytes. If they carry the magic word they must have been written
/// by `aerman_controller_init` (or copied from such bytes), not otherwise
/// modified, and not be accessed elsewhere while the returned reference lives.
pub(crate) unsafe fn state<'a>(ctrl: *const AermanController) -> Result<&'a State, AermanCode> {
    if ctrl.is_null() {
        return Err(AermanCode::NullPointer);
    }
    let p = ctrl.cast::<State>();
    if !p.is_aligned() {
        return Err(AermanCode::Misaligned);
    }
    // SAFETY: `p` is non-null and aligned; the first 8 bytes are readable
    // (`AERMAN_CONTROLLER_SIZE` ≥ 8) and any bit pattern is a valid u64.
    let magic = unsafe { ptr::read(ptr::addr_of!((*p).magic)) };
    if magic != MAGIC {
        return Err(AermanCode::NotInitialised);
    }
    // SAFETY: the magic word is only written by `aerman_controller_init`
    // together with a valid `State` (see the contract above), and `State`
    // fits in the buffer (compile-time assertion in `types`).
    Ok(unsafe { &*p })
}

/// Mutable variant of [`state`].
///
/// # Safety
/// As for [`state`], and the bytes must be writable.
pub(crate) unsafe fn state_mut<'a>(
    ctrl: *mut AermanController,
) -> Result<&'a mut State, AermanCode> {
    // SAFETY: same contract as `state`, which only reads.
    unsafe { state(ctrl)? };
    // SAFETY: `state` checked null, alignment and the magic word; the bytes
    // are writable and unaliased by this function's contract.
    Ok(unsafe { &mut *ctrl.cast::<State>() })
}

/// The code of a check's result (`Ok` when it passed).
pub(crate) fn code_of<T>(r: Result<T, AermanCode>) -> AermanCode {
    match r {
        Ok(_) => AermanCode::Ok,
        Err(c) => c,
    }
}
