//! The `horseback` binary: a thin front over [`horseback::cli`].
#![forbid(unsafe_code)]

/// mimalloc rather than the system allocator: a match answer lists thousands of excluded
/// horses, built on the blocking pool's threads and freed on the runtime's, and glibc's
/// per-thread arenas made that a tenth of the request's time and kept freed memory
/// resident (docs/PERFORMANCE.md, "Matching over 10,000 stored horses").
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    horseback::cli::main()
}
