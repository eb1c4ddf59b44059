//! The `horseback` binary: a thin front over [`horseback::cli`].
//!
//! The library forbids `unsafe`; this file has the one call that needs it, the allocator
//! option below, and denies it everywhere else.
#![deny(unsafe_code)]

/// mimalloc rather than the system allocator: a match answer lists thousands of excluded
/// horses, built on the blocking pool's threads and freed on the runtime's, and glibc's
/// per-thread arenas made that a tenth of the request's time and kept freed memory
/// resident (docs/PERFORMANCE.md, "Matching over 10,000 stored horses").
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// mimalloc's `purge_delay` (its option 15 in the bundled version, `mi_option_purge_delay`
/// in its C interface): how long freed memory stays resident before it is given back,
/// ms. mimalloc 3 waits 1,000 ms (mimalloc 2 waited 10), and a thread that frees a large
/// analysis and then sits idle in the blocking pool gives it back only when it next works,
/// so SQLite's own copies of a stored upload (its C allocations are the system's) came on
/// top: a 20-minute 500 Hz phone recording peaked at 283–310 MB with the default, 238 MB
/// at 10 ms and 220 MB at 0 (docs/PERFORMANCE.md, "A long phone recording").
const MI_OPTION_PURGE_DELAY: libmimalloc_sys::mi_option_t = 15;
const PURGE_DELAY_MS: std::os::raw::c_long = 10;

/// Set mimalloc's options, before any thread is started; `MIMALLOC_PURGE_DELAY` in the
/// environment still wins (a default, not a setting).
#[allow(unsafe_code)]
fn tune_allocator() {
    // SAFETY: `mi_option_set_default` takes any option number and value and only stores the
    // value; called once, on the main thread, before the runtime starts.
    unsafe { libmimalloc_sys::mi_option_set_default(MI_OPTION_PURGE_DELAY, PURGE_DELAY_MS) }
}

fn main() -> std::process::ExitCode {
    tune_allocator();
    horseback::cli::main()
}

#[cfg(test)]
mod tests {
    /// Option 15 is the purge delay in the bundled mimalloc: the only option whose default
    /// is 1,000 (a mimalloc update that renumbers its options fails here, not in production).
    #[test]
    #[allow(unsafe_code)]
    fn option_15_is_mimallocs_purge_delay() {
        if std::env::var_os("MIMALLOC_PURGE_DELAY").is_some() {
            eprintln!("skipped: MIMALLOC_PURGE_DELAY is set in the environment");
            return;
        }
        // SAFETY: reading an option is a load; the test does not call tune_allocator.
        let delay = unsafe { libmimalloc_sys::mi_option_get(super::MI_OPTION_PURGE_DELAY) };
        assert_eq!(
            delay,
            1000,
            "option {} is not the purge delay",
            super::MI_OPTION_PURGE_DELAY
        );
    }
}
