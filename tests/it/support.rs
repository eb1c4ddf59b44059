//! Helpers shared by the integration tests.

use std::path::PathBuf;

/// The workplace's `shared/validation` folder, or `None` (and a note on stderr) when this
/// checkout has no `../shared` beside it, as in a user's fresh clone.
#[allow(dead_code)]
pub fn validation_dir(test: &str) -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/validation");
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "SKIPPED {test}: ../shared/validation is absent (a fresh clone has no ../shared)"
        );
        None
    }
}
