//! The wire shapes of `/api/v1/trials` (docs/api.md#trials): the answer to an upload, a
//! trial with its results, a trial in a list, a page of them.

use std::collections::BTreeMap;

use serde::Serialize;
use utoipa::ToSchema;

use crate::domain::{HorseId, JobId, Status, TrialId};
use crate::ingest::imu::ImuMetadata;
use crate::ingest::{Format, Metadata};
use crate::model::back::{BackModel, Coefficients};
use crate::model::fit::FitResult;
use crate::model::metrics::ProfileMetrics;
use crate::model::Side;
use crate::pipeline::field::FieldResult;
use crate::pipeline::{CoefficientSource, ModelKind, Peaks, SegmentInfo, StrideInfo, TrialOptions};

/// `202` answer to an upload: the trial and the job that will process it.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TrialAccepted {
    #[schema(format = Uuid)]
    pub trial_id: TrialId,
    #[schema(format = Uuid)]
    pub job_id: JobId,
    /// Always `queued`.
    pub status: String,
    /// What the validation noticed that did not stop the upload (gaps interpolated, a
    /// default assumed, or why the model will refuse the trial).
    pub warnings: Vec<String>,
}

/// What processing a trial produced (without the per-sample series: see `/series`).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TrialResults {
    pub model: ModelKind,
    /// The observed side.
    pub side: Side,
    /// The horse's mass when the trial was processed, kg.
    pub body_mass_kg: f64,
    /// The load on the back, kg (given, or the thesis's 12 kg).
    pub load_kg: f64,
    /// The back model of the metrics and the modelled series (docs/model.md#weight-anchor): `anchored`
    /// (the default) or `thesis`.
    pub back_model: BackModel,
    /// The back sensors' gain, `mean(S_total) / (load_kg · 9.80665)` over the stride
    /// (docs/model.md#sensor-gain), for a trial with back sensors; 1 when they read the load's weight.
    /// Outside 0.9–1.1 `warnings` says what to check.
    pub sensor_gain: Option<f64>,
    pub peaks: Peaks,
    /// Back-force metrics over the stride.
    pub metrics: ProfileMetrics,
    /// The coefficients of the back force.
    pub coefficients: Coefficients,
    pub coefficients_source: CoefficientSource,
    pub segments: Vec<SegmentInfo>,
    pub ignored_columns: Vec<String>,
    pub warnings: Vec<String>,
    #[schema(format = DateTime)]
    pub computed_at: String,
}

/// Where to find a trial's parts.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TrialLinks {
    #[serde(rename = "self")]
    #[schema(rename = "self")]
    pub self_: String,
    pub horse: String,
    pub raw: String,
    pub series: String,
    pub plot: String,
    pub job: Option<String>,
}

/// A trial: its upload, status, and results once processed.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Trial {
    #[schema(format = Uuid)]
    pub id: TrialId,
    #[schema(format = Uuid)]
    pub horse_id: HorseId,
    pub status: Status,
    /// Why the trial failed (status `failed`), or the last transient error while retrying.
    pub error: Option<String>,
    pub file_name: Option<String>,
    /// The media type of the stored upload.
    pub content_type: String,
    pub format: Format,
    pub size_bytes: i64,
    /// SHA-256 of the upload, hex.
    pub sha256: String,
    /// A lab trial's metadata, defaults applied; null for a phone recording (see `phone`).
    pub metadata: Option<Metadata>,
    /// A phone recording's metadata and field analysis (docs/model.md#field-measurement);
    /// null for a lab trial.
    pub phone: Option<PhoneRecording>,
    /// The metadata fields as given.
    pub metadata_fields: BTreeMap<String, String>,
    /// Request options stored with the trial (`marker_map`, `model`, `back_model`).
    pub options: TrialOptions,
    /// True when a person left this trial out of the predictions (`PATCH /trials/{id}`);
    /// it stays listed, with its results.
    pub excluded: bool,
    /// When it was recorded (ISO 8601, from the metadata's `recorded_at`), when known.
    pub recorded_at: Option<String>,
    /// The observed side of a lab trial; null for a phone recording.
    pub side: Option<Side>,
    pub sample_rate_hz: f64,
    /// Rows of a lab trial; readings of a phone recording, on its steady time base.
    pub row_count: i64,
    /// What validation noticed at upload.
    pub warnings: Vec<String>,
    #[schema(format = DateTime)]
    pub created_at: String,
    #[schema(format = DateTime)]
    pub updated_at: String,
    /// The trial's latest job.
    pub job_id: Option<JobId>,
    /// The model version of the results (null until processed).
    pub model_version: Option<String>,
    pub stride: Option<StrideInfo>,
    pub results: Option<TrialResults>,
    /// The fit, when the trial had back sensors (without `back_force_n`: the series carry
    /// it as `back_force_model_n`).
    pub fit: Option<FitResult>,
    pub links: TrialLinks,
}

/// A phone recording on the saddle (docs/model.md#field-measurement): where and how it was
/// recorded, and, once processed, the back-force profile it gives for the reference 12 kg.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct PhoneRecording {
    pub metadata: ImuMetadata,
    /// The field analysis; null until processed.
    pub result: Option<FieldResult>,
    #[schema(format = DateTime)]
    pub computed_at: Option<String>,
}

/// A trial in a list: its status and the figures worth comparing.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TrialListItem {
    #[schema(format = Uuid)]
    pub id: TrialId,
    #[schema(format = Uuid)]
    pub horse_id: HorseId,
    pub status: Status,
    pub error: Option<String>,
    pub file_name: Option<String>,
    /// `lab` trial formats (`csv`, `json`, `c3d`) or `imu`, a phone recording.
    pub format: Format,
    /// The observed side of a lab trial; null for a phone recording (it sees the whole back).
    pub side: Option<Side>,
    pub sample_rate_hz: f64,
    pub row_count: i64,
    #[schema(format = DateTime)]
    pub created_at: String,
    #[schema(format = DateTime)]
    pub updated_at: String,
    pub job_id: Option<JobId>,
    pub model_version: Option<String>,
    pub back_force_peak_n: Option<f64>,
    pub dynamic_load_factor: Option<f64>,
    pub stride_time_s: Option<f64>,
    pub fit_r: Option<f64>,
}

/// A page of trials.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TrialPage {
    pub items: Vec<TrialListItem>,
    pub next: Option<String>,
}

/// Where a trial lives.
pub fn trial_location(id: &TrialId) -> String {
    format!("/api/v1/trials/{id}")
}
