//! What every function of the C ABI shares: the per-thread error channel,
//! the panic barrier, argument checks and the handle boilerplate (written
//! once here, used by the planner, the mapper and the simulator's ABI).

use super::*;

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

pub(crate) fn set_error(msg: impl Into<String>) {
    let s = msg.into().replace('\0', " ");
    LAST_ERROR.with(|e| *e.borrow_mut() = CString::new(s).unwrap_or_default());
}

/// Runs `f` behind a panic barrier; a panic becomes `Internal`. Public for
/// the simulator's C ABI (`nbv-sim-ffi`), which shares this error channel.
#[doc(hidden)]
pub fn guarded(f: impl FnOnce() -> NbvStatus) -> NbvStatus {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(s) => s,
        Err(p) => {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            set_error(format!("internal error (caught panic): {what}"));
            NbvStatus::Internal
        }
    }
}

/// Records `msg` for nbv_last_error() and returns `status`.
#[doc(hidden)]
pub fn fail(status: NbvStatus, msg: impl Into<String>) -> NbvStatus {
    set_error(msg);
    status
}

/// # Safety
/// `s` must be null or a NUL-terminated string.
#[doc(hidden)]
pub unsafe fn opt_str<'a>(s: *const c_char) -> Result<Option<&'a str>, NbvStatus> {
    if s.is_null() {
        return Ok(None);
    }
    // SAFETY: the caller passes a NUL-terminated string.
    unsafe { CStr::from_ptr(s) }
        .to_str()
        .map(Some)
        .map_err(|_| fail(NbvStatus::InvalidArgument, "string is not UTF-8"))
}

/// The `n` items at `ptr` as a slice; NULL is allowed only with `n` 0.
///
/// # Safety
/// `ptr` must be NULL or point to `n` readable, initialised items that
/// outlive the returned slice.
pub(crate) unsafe fn slice_arg<'a, T>(
    ptr: *const T,
    n: usize,
    what: &str,
) -> Result<&'a [T], NbvStatus> {
    if n == 0 {
        Ok(&[])
    } else if ptr.is_null() {
        Err(fail(
            NbvStatus::InvalidArgument,
            format!("null {what} with a non-zero length"),
        ))
    } else {
        // SAFETY: forwarded from the caller.
        Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
    }
}

#[doc(hidden)]
pub fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // A panic inside a guarded call may poison the lock; the state it
    // protects is replaced wholesale by every call, so carry on.
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The message of the last failed call on this thread ("" if none). Valid
/// until the next failing call on this thread.
#[no_mangle]
pub extern "C" fn nbv_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// Destroys a handle made by `Box::into_raw` (NULL is ignored), behind a
/// panic barrier.
///
/// # Safety
/// `h` must be NULL or a pointer from `Box::into_raw` of a `T`, not used
/// afterwards.
pub unsafe fn free_handle<T>(h: *mut T) {
    if !h.is_null() {
        // SAFETY: the caller owns the handle and gives it up.
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(h) })));
    }
}

/// The handle behind `h`, or `InvalidArgument` ("null `what` handle").
///
/// # Safety
/// `h` must be NULL or a live handle.
pub unsafe fn handle_ref<'a, T>(h: *const T, what: &str) -> Result<&'a T, NbvStatus> {
    // SAFETY: the caller passes a live handle or NULL.
    unsafe { h.as_ref() }
        .ok_or_else(|| fail(NbvStatus::InvalidArgument, format!("null {what} handle")))
}

/// The handle behind `h`, mutably, or `InvalidArgument`.
///
/// # Safety
/// `h` must be NULL or a live handle that no other reference aliases.
pub unsafe fn handle_mut<'a, T>(h: *mut T, what: &str) -> Result<&'a mut T, NbvStatus> {
    // SAFETY: the caller passes a live, unaliased handle or NULL.
    unsafe { h.as_mut() }
        .ok_or_else(|| fail(NbvStatus::InvalidArgument, format!("null {what} handle")))
}
