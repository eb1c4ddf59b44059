//! What processing one trial reports ([`TrialResult`]): the stride as found, the scaled
//! segments, the peaks, the per-sample series over the stride, the metrics, the
//! coefficients with their source and fit, and the warnings; and the summary that
//! predictions are made from.

use serde::{Deserialize, Serialize};

use super::ModelKind;
use crate::ingest::Side;
use crate::model::back::{BackModel, Coefficients};
use crate::model::fit::FitResult;
use crate::model::gait::StrideTimeSource;
use crate::model::metrics::ProfileMetrics;
use crate::model::prediction::TrialSummary;
use crate::model::segments::Chain;

/// The stride, as found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = Stride)]
pub struct StrideInfo {
    pub time_s: f64,
    /// True when the stride time is the duty-factor estimate.
    pub estimated: bool,
    pub source: StrideTimeSource,
    pub samples: usize,
    pub fore_strike_s: f64,
    pub hind_strike_s: f64,
    pub fore_stance_s: f64,
    pub hind_stance_s: f64,
    pub hind_phase: f64,
}

/// A segment as scaled for this horse.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = Segment)]
pub struct SegmentInfo {
    pub chain: Chain,
    pub name: String,
    pub mass_kg: f64,
    pub length_m: f64,
    pub inertia_kgm2: f64,
}

/// Peaks over the analysed stride, N.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Peaks {
    pub fore_top_force_n: Option<f64>,
    pub hip_force_n: Option<f64>,
    pub fore_grf_z_n: f64,
    pub hind_grf_z_n: f64,
}

/// One joint's loads over the stride, on the fore cycle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct JointSeries {
    pub chain: Chain,
    pub name: String,
    pub force_y_n: Vec<f64>,
    pub force_z_n: Vec<f64>,
    pub force_n: Vec<f64>,
    pub moment_nm: Vec<f64>,
}

/// Per-sample series over one stride from the fore strike (the hind limb placed at its
/// phase).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Series {
    pub phase_pct: Vec<f64>,
    /// `|P_top|` of the fore chain (the thesis's shoulder force); `None` for the approximate model.
    pub fore_top_force_n: Option<Vec<f64>>,
    /// `|P_hip|`; `None` for the approximate model.
    pub hip_force_n: Option<Vec<f64>>,
    pub fore_grf_y_n: Vec<f64>,
    pub fore_grf_z_n: Vec<f64>,
    pub hind_grf_y_n: Vec<f64>,
    pub hind_grf_z_n: Vec<f64>,
    pub back_force_model_n: Vec<f64>,
    pub back_force_offset_n: Vec<f64>,
    pub back_force_peak_to_low_n: Vec<f64>,
    pub back_force_measured_n: Option<Vec<f64>>,
    /// Every joint of both chains; empty for the approximate model.
    pub joints: Vec<JointSeries>,
}

/// Where the coefficients of the model's back force came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum CoefficientSource {
    /// Fitted to this trial's back sensors.
    Fit,
    /// Given with the request.
    Given,
    /// The thesis's Table 3 mean for a breed (`breed: None`: all its sound horses).
    ThesisMean { breed: Option<String> },
}

/// Everything `process` produces for one trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    pub model_version: String,
    pub model: ModelKind,
    /// The back model of `series.back_force_model_n` and `metrics` (docs/model.md#weight-anchor).
    /// Results stored before the field existed are the thesis's.
    #[serde(default = "BackModel::thesis")]
    pub back_model: BackModel,
    /// `mean(S_total) / (load_kg · 9.80665)` over the analysed stride (docs/model.md#sensor-gain), for a
    /// trial with back sensors that cover the stride; `None` otherwise. A warning names
    /// the likely causes when it lies outside 0.9–1.1.
    #[serde(default)]
    pub sensor_gain: Option<f64>,
    pub side: Side,
    pub sample_rate_hz: f64,
    pub stride: StrideInfo,
    pub segments: Vec<SegmentInfo>,
    pub peaks: Peaks,
    pub series: Series,
    pub metrics: ProfileMetrics,
    pub coefficients: Coefficients,
    pub coefficients_source: CoefficientSource,
    pub fit: Option<FitResult>,
    pub load_kg: f64,
    pub ignored_columns: Vec<String>,
    pub warnings: Vec<String>,
}

impl TrialResult {
    /// The summary of this result that predictions are made from.
    pub fn summary(&self, trial_id: impl Into<String>) -> TrialSummary {
        let r = self;
        TrialSummary {
            trial_id: trial_id.into(),
            side: r.side,
            stride_time_s: r.stride.time_s,
            fs_hz: r.sample_rate_hz,
            fore_top_force_n: r.series.fore_top_force_n.clone(),
            hip_force_n: r.series.hip_force_n.clone(),
            fore_grf_z_peak_n: r.peaks.fore_grf_z_n,
            hind_grf_z_peak_n: r.peaks.hind_grf_z_n,
            fit: r.fit.as_ref().map(|f| f.coefficients),
            fit_r: r.fit.as_ref().map(|f| f.r),
            load_kg: r.load_kg,
            model_version: r.model_version.clone(),
        }
    }
}
