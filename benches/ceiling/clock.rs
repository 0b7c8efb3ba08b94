//! The benches' clock, shared by `benches/compiled_gibbs.rs` and the `ceiling-c` examples
//! (each includes this file with `#[path]`).

/// This thread's CPU time in seconds: on a shared machine the other processes take turns on
/// the cores, and the time they run is not counted (wall time would be).
pub fn cpu() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + 1e-9 * ts.tv_nsec as f64
}
