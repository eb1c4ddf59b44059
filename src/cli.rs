//! The command-line front. (in progress, lead)

pub fn main() -> std::process::ExitCode {
    std::process::ExitCode::SUCCESS
}
