//! The column set of an upload, shared by CSV and JSON: what each column name means
//! ([`classify`](classify::classify)), whether the set is complete ([`Layout::new`]), and turning
//! the parsed values into a checked [`Trial`](super::Trial) in SI units ([`assemble`]).
//!
//! Values arrive as one `Vec<f64>` per needed column, `NaN` marking an empty cell (CSV) or
//! `null` (JSON): the format parsers reject non-finite input before it gets here, so `NaN`
//! cannot mean anything else.
//!
//! `classify.rs` says what each column name means; `layout.rs` reads a header into the
//! table's shape and checks it for completeness; `assemble.rs` builds the `Trial` from
//! the parsed values; `checks.rs` holds the checks of the values (time base, empty cells,
//! centre of pressure, mm/m, marker gaps).

mod assemble;
mod checks;
mod classify;
mod layout;

pub(crate) use assemble::assemble;
pub(crate) use classify::normalise;
pub use classify::{column_docs, ColumnDoc, Need};
pub(crate) use layout::Layout;

/// Fewer samples than this cannot hold one stride at any plausible sample rate; the
/// pipeline checks the real stride later.
pub const MIN_SAMPLES: usize = 20;

/// The longest run of empty marker cells that is filled by linear interpolation.
pub const MAX_GAP_SAMPLES: usize = 10;

/// Time steps may differ from the median step by this fraction.
pub const TIME_STEP_TOLERANCE: f64 = 0.01;

/// Below this sample rate a trial cannot resolve a stride's forces (and a time column
/// in ms would give 1/1000 of the true rate).
pub const MIN_SAMPLE_RATE_HZ: f64 = 20.0;

/// A marker declared `_mm` whose values span less than this (in the file's numbers) on
/// both axes barely moves: it looks like metres.
pub const MM_MIN_SPAN: f64 = 5.0;

/// A marker declared `_m` whose values span more than this on either axis would have
/// travelled 100 m: it looks like millimetres.
pub const M_MAX_SPAN: f64 = 100.0;

/// Markers of the default segment model, required for the full model (docs/model.md#segments).
pub const SEGMENT_MARKERS: &[&str] = &[
    "fore_coffin",
    "fore_fetlock",
    "fore_carpus",
    "fore_elbow",
    "fore_shoulder",
    "fore_scapula",
    "hind_coffin",
    "hind_fetlock",
    "hind_tarsus",
    "hind_stifle",
    "hind_hip",
];

/// Optional markers: where the GRF acts when no centre of pressure is given.
pub const TOE_MARKERS: &[&str] = &["fore_toe", "hind_toe"];

/// Markers that are only displayed.
pub const DISPLAY_MARKERS: &[&str] = &["withers", "t12", "t18", "tuber_coxae"];

/// Whether `name` is a landmark this program knows (segment, toe or display marker).
pub fn is_landmark(name: &str) -> bool {
    SEGMENT_MARKERS.contains(&name)
        || TOE_MARKERS.contains(&name)
        || DISPLAY_MARKERS.contains(&name)
}
