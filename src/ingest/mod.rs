//! Trial upload parsing and validation (`docs/trial-format.md`, version 1) into [`Trial`].
//!
//! CSV and JSON carry the same columns. Every rejection is an [`IngestError`] that names
//! the column and, for CSV, the 1-based line of the file. Marker columns in mm are
//! converted to m here; nothing past this module sees millimetres.
//!
//! Decisions beyond the format page (each constant below documents its reason):
//!
//! - Limits: [`MAX_UPLOAD_BYTES`], [`MAX_ROWS`], [`MAX_COLUMNS`], [`MAX_LINE_BYTES`];
//!   at least [`MIN_SAMPLES`] samples at [`MIN_SAMPLE_RATE_HZ`] or more.
//! - CSV separator: the most frequent of `,` `;` tab in the header (comma on a tie). The
//!   decimal separator is always `.`; a decimal comma gets a message saying so.
//! - Empty cells: GRF → 0; marker gaps of up to [`MAX_GAP_SAMPLES`] between recorded
//!   samples → linear interpolation and a warning; centre of pressure out of stance
//!   (|F_z| below `grf_threshold_n`) → the nearest earlier (else later) value; anything else
//!   (time, back sensors, marker gaps at the ends or longer) → rejected.
//! - mm/m: a marker declared `_mm` spanning less than [`MM_MIN_SPAN`] on both axes is
//!   rejected when it is a landmark of the model ([`is_landmark`]) and only warned about
//!   otherwise; one declared `_m` spanning more than [`M_MAX_SPAN`] is always rejected.
//!   Both messages name the suffix to use.
//! - Metadata: unknown names are rejected with a suggestion ([`METADATA_FIELDS`]);
//!   [`PASSTHROUGH_FIELDS`] are left to the HTTP layer; empty values mean "not given".
//! - At most [`MAX_PROBLEMS`] problems are listed, then one "… and N more".

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

pub mod c3d;
mod columns;
mod csv;
mod format;
pub mod imu;
mod json;
pub(crate) mod metadata;
mod problems;
pub mod sniff;

pub use c3d::parse as parse_c3d;
pub use columns::{
    column_docs, is_landmark, ColumnDoc, Need, DISPLAY_MARKERS, MAX_GAP_SAMPLES, MIN_SAMPLES,
    MIN_SAMPLE_RATE_HZ, MM_MIN_SPAN, M_MAX_SPAN, SEGMENT_MARKERS, TIME_STEP_TOLERANCE, TOE_MARKERS,
};
pub use csv::parse as parse_csv;
pub use format::{Format, C3D_TYPE, C3D_TYPES, CSV_TYPES};
pub use metadata::{METADATA_FIELDS, PASSTHROUGH_FIELDS};
pub use problems::MAX_PROBLEMS;

/// Largest upload accepted, bytes (64 MiB). A lab trial is one pass over the platform: a few
/// seconds, typically well under 1 MB (2,000 samples × 40 columns ≈ 0.8 MB). A phone's
/// recording is longer: 20 minutes at 500 Hz with its gyroscope is about 45 MB of CSV
/// (docs/PERFORMANCE.md, "A long phone recording"). The bound keeps one request's memory
/// within the upload budget ([`crate::app::DEFAULT_UPLOAD_MEMORY_BYTES`]).
pub const MAX_UPLOAD_BYTES: usize = 64 << 20;

/// Most samples (data rows) in one trial: over 8 minutes at 2 kHz.
pub const MAX_ROWS: usize = 1_000_000;

/// Most columns: the 22-marker set with three axes, the GRF, centres of pressure and back
/// sensors come to under 80; more is a different kind of file.
pub const MAX_COLUMNS: usize = 200;

/// Longest CSV line, bytes: 200 columns of ~300 characters; a longer line is not a row of
/// numbers (a minified JSON, a binary blob) and would only cost memory.
pub const MAX_LINE_BYTES: usize = 64 << 10;

/// The side the markers and the platform saw (defined with the model, which uses it too).
pub use crate::model::Side;

/// What rode on the back during the trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Condition {
    #[default]
    Unloaded,
    Surcingle,
    Loaded,
}

/// Trial metadata with the defaults of docs/trial-format.md#metadata already applied (except
/// `load_kg`, whose default depends on whether back sensors are present: see
/// [`Trial::load_kg`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = TrialMetadata)]
pub struct Metadata {
    pub side: Side,
    /// Lower-case gait name; only `walk` is modelled.
    pub gait: String,
    pub speed_m_s: Option<f64>,
    pub condition: Condition,
    pub load_kg: Option<f64>,
    pub stride_time_s: Option<f64>,
    pub filter_cutoff_hz: f64,
    pub grf_threshold_n: f64,
    pub area_factor: f64,
    pub recorded_at: Option<String>,
    pub notes: Option<String>,
}

impl Default for Metadata {
    fn default() -> Self {
        Metadata {
            side: Side::Left,
            gait: "walk".to_string(),
            speed_m_s: None,
            condition: Condition::Unloaded,
            load_kg: None,
            stride_time_s: None,
            filter_cutoff_hz: 6.0,
            grf_threshold_n: 50.0,
            area_factor: 32.0 / std::f64::consts::PI,
            recorded_at: None,
            notes: None,
        }
    }
}

/// Ground reaction forces, N, one value per sample (0 out of contact).
#[derive(Debug, Clone, PartialEq)]
pub enum Grf {
    /// Separate fore and hind hoof forces (`fore_grf_*`, `hind_grf_*`); centre of pressure
    /// along `y` in m where given.
    TwoHooves {
        fore_y_n: Vec<f64>,
        fore_z_n: Vec<f64>,
        hind_y_n: Vec<f64>,
        hind_z_n: Vec<f64>,
        fore_cop_y_m: Option<Vec<f64>>,
        hind_cop_y_m: Option<Vec<f64>>,
    },
    /// One platform touched by one hoof at a time, fore first then the ipsilateral hind
    /// (`grf_y_n`, `grf_z_n`, optional `cop_y_mm`).
    SinglePlatform {
        y_n: Vec<f64>,
        z_n: Vec<f64>,
        cop_y_m: Option<Vec<f64>>,
    },
}

/// A validated trial: uniform time base, SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    pub time_s: Vec<f64>,
    /// From the median time step.
    pub sample_rate_hz: f64,
    pub grf: Grf,
    /// Marker trajectories by landmark name (after any marker-name mapping), `(y, z)` in m.
    pub markers: BTreeMap<String, Vec<crate::model::Vec2>>,
    /// `back_s1_n` … `back_s4_n`, N, when all four are present.
    pub back_sensors_n: Option<[Vec<f64>; 4]>,
    pub metadata: Metadata,
    /// Columns that were not recognised (kept in the raw upload, otherwise ignored).
    pub ignored_columns: Vec<String>,
    /// Things a user should know that did not stop parsing (e.g. gaps interpolated).
    pub warnings: Vec<String>,
}

impl Trial {
    /// The load on the back: the metadata's, else 12 kg when back sensors are present.
    pub fn load_kg(&self) -> Option<f64> {
        self.metadata
            .load_kg
            .or(self.back_sensors_n.as_ref().map(|_| 12.0))
    }

    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }
}

pub use crate::problem::{InvalidInput as IngestError, Problem};

/// Options that come with an upload but are not trial metadata.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IngestOptions {
    /// Upload marker name → model landmark name (e.g. `"LF_hoof"` → `"fore_coffin"`).
    pub marker_map: BTreeMap<String, String>,
}

/// Parse a trial file of the given format: the one place that chooses the parser. The
/// upload's validation, the worker that processes a stored trial and the command line all
/// come through here, so a file reads the same way everywhere. `metadata` holds the
/// query parameters or form fields (name → raw value), validated here too; for JSON they
/// override the body's, for C3D they may also carry [`c3d::C3D_OPTIONS`].
pub fn parse(
    format: Format,
    bytes: &[u8],
    metadata: &BTreeMap<String, String>,
    options: &IngestOptions,
) -> Result<Trial, IngestError> {
    if matches!(format, Format::Csv | Format::Json) {
        sniff::check(bytes, false)?;
    }
    match format {
        Format::Csv => csv::parse(bytes, metadata, options),
        Format::Json => json::parse(bytes, metadata, options),
        Format::C3d => c3d::parse(bytes, metadata, options),
        // A phone recording has no lab columns: ingest::imu reads it, model::imu analyses it.
        Format::Imu => Err(IngestError::field(
            "kind",
            "a phone recording is not a lab trial: it is read by the field analysis (kind=imu)",
        )),
    }
}

/// Parse a JSON upload `{"metadata": {...}, "columns": {...}}`. Metadata given as
/// `extra_metadata` (query parameters) override the body's.
pub fn parse_json(
    bytes: &[u8],
    extra_metadata: &BTreeMap<String, String>,
    options: &IngestOptions,
) -> Result<Trial, IngestError> {
    json::parse(bytes, extra_metadata, options)
}
