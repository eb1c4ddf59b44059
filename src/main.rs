//! The `horseback` binary: a thin front over [`horseback::cli`].
#![forbid(unsafe_code)]

fn main() -> std::process::ExitCode {
    horseback::cli::main()
}
