//! OpenAPI schemas of the core's JSON types (`model`, `pipeline`, `ingest`, `requests`),
//! which know nothing of HTTP and so do not derive `ToSchema` themselves.
//!
//! Each type here mirrors one serde type field for field, and is used only in the OpenAPI
//! document. The integration tests check real responses against the document
//! (`tests/it/api_openapi.rs`), so a field added to the core and missing here fails a test.

#![allow(dead_code)]

use std::collections::BTreeMap;

use utoipa::ToSchema;

/// An RFC 9457 problem: every error answer of this API (`application/problem+json`).
#[derive(ToSchema, serde::Serialize)]
#[schema(as = Problem)]
pub struct ProblemDoc {
    /// A URI naming the kind of problem (`urn:horseback:problem:invalid-input`, …).
    #[serde(rename = "type")]
    pub type_: String,
    /// The HTTP status's reason phrase.
    pub title: String,
    pub status: u16,
    /// What is wrong and how to fix it, in words.
    pub detail: String,
    /// For validation errors: each problem, naming the request field or the trial's
    /// column and line.
    pub errors: Option<Vec<ProblemItemDoc>>,
}

/// One problem with a request: `field` names a request field or metadata field, `column`
/// a trial column, `line` the 1-based line of a CSV upload (header = line 1).
#[derive(ToSchema, serde::Serialize)]
#[schema(as = ProblemItem)]
pub struct ProblemItemDoc {
    pub field: Option<String>,
    pub column: Option<String>,
    pub line: Option<u64>,
    pub message: String,
}

/// The eight back-model coefficients: springs in N/m, dampers in N·s/m (docs/model.md#back-model).
#[derive(ToSchema, serde::Serialize)]
#[schema(as = Coefficients)]
pub struct CoefficientsDoc {
    pub ks1: f64,
    pub bs1: f64,
    pub kh1: f64,
    pub bh1: f64,
    pub ks2: f64,
    pub bs2: f64,
    pub kh2: f64,
    pub bh2: f64,
}

/// Standard errors of the coefficients, same units; `null` for a coefficient on a bound
/// or not determined.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = StandardErrors)]
pub struct StandardErrorsDoc {
    pub ks1: Option<f64>,
    pub bs1: Option<f64>,
    pub kh1: Option<f64>,
    pub bh1: Option<f64>,
    pub ks2: Option<f64>,
    pub bs2: Option<f64>,
    pub kh2: Option<f64>,
    pub bh2: Option<f64>,
}

/// Box bounds on the coefficients (default: the thesis's search range).
#[derive(ToSchema, serde::Serialize)]
#[schema(as = Bounds)]
pub struct BoundsDoc {
    pub lower: CoefficientsDoc,
    pub upper: CoefficientsDoc,
}

/// Metrics of a back-force profile over one stride (docs/model.md#profile-metrics).
#[derive(ToSchema, serde::Serialize)]
#[schema(as = ProfileMetrics)]
pub struct ProfileMetricsDoc {
    pub peak_n: f64,
    pub min_n: f64,
    pub mean_n: f64,
    /// Peak-to-trough range, N.
    pub range_n: f64,
    /// `peak / (load_kg · g)`; null when no load is known.
    pub dynamic_load_factor: Option<f64>,
    pub load_kg: Option<f64>,
    pub stride_time_s: f64,
    pub stride_frequency_hz: f64,
    /// Local maxima with a prominence of at least 5% of the range.
    pub peaks: u64,
}

/// A fit of the coefficients to a measured back force (docs/model.md#fitting).
#[derive(ToSchema, serde::Serialize)]
#[schema(as = FitResult)]
pub struct FitResultDoc {
    pub coefficients: CoefficientsDoc,
    pub standard_errors: StandardErrorsDoc,
    /// Pearson r of measured and simulated back force.
    pub r: f64,
    /// Two-sided p-value of r.
    pub p_value: f64,
    pub rmse_n: f64,
    /// |max(simulated) − max(measured)|, N.
    pub peak_error_n: f64,
    pub sse_n2: f64,
    pub peaks_measured: u64,
    pub peaks_simulated: u64,
    /// The thesis's acceptance: same number of peaks, maxima and minima within 10 N.
    pub thesis_acceptance: bool,
    /// The simulated back force at the fitted coefficients, N (absent in a trial's `fit`,
    /// whose series carry it as `back_force_model_n`).
    pub back_force_n: Option<Vec<f64>>,
    /// Coefficients that ended on a bound (no standard error).
    pub at_bound: Vec<String>,
    /// The back model fitted (docs/model.md#weight-anchor).
    pub back_model: BackModelDoc,
    /// `mean(measured) / (load_kg · 9.80665)` (docs/model.md#sensor-gain): 1 for sensors that read the
    /// load's weight; outside 0.9–1.1 a trial gets a warning. The anchored fit divides the
    /// measured series by it. Absent when no load is known.
    pub sensor_gain: Option<f64>,
}

/// The back model (docs/model.md#weight-anchor): `anchored` (the default) moves the thesis model's stride
/// mean to the load's weight, `F = m_load·g + f_back − mean(f_back)`; `thesis` is the
/// thesis's model as published (its mean is free, so a peak below the load's weight can
/// come out).
#[derive(ToSchema, serde::Serialize)]
#[schema(as = BackModel)]
#[serde(rename_all = "snake_case")]
pub enum BackModelDoc {
    Anchored,
    Thesis,
}

#[derive(ToSchema, serde::Serialize)]
#[schema(as = StrideTimeSource)]
#[serde(rename_all = "snake_case")]
pub enum StrideTimeSourceDoc {
    Metadata,
    Kinematics,
    DutyFactor,
}

/// The stride as found: time, whether estimated, stance times and the hind phase.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = Stride)]
pub struct StrideDoc {
    pub time_s: f64,
    /// True when the stride time is the duty-factor estimate.
    pub estimated: bool,
    pub source: StrideTimeSourceDoc,
    pub samples: u64,
    pub fore_strike_s: f64,
    pub hind_strike_s: f64,
    pub fore_stance_s: f64,
    pub hind_stance_s: f64,
    /// The hind strike's phase on the fore stride, 0..1.
    pub hind_phase: f64,
}

#[derive(ToSchema, serde::Serialize)]
#[schema(as = Chain)]
#[serde(rename_all = "lowercase")]
pub enum ChainDoc {
    Fore,
    Hind,
}

/// A segment as scaled for the horse.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = Segment)]
pub struct SegmentDoc {
    pub chain: ChainDoc,
    pub name: String,
    pub mass_kg: f64,
    pub length_m: f64,
    pub inertia_kgm2: f64,
}

/// Peaks over the analysed stride, N.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = Peaks)]
pub struct PeaksDoc {
    /// The fore chain's top force (the thesis's shoulder force); null for the approximate model.
    pub fore_top_force_n: Option<f64>,
    pub hip_force_n: Option<f64>,
    pub fore_grf_z_n: f64,
    pub hind_grf_z_n: f64,
}

#[derive(ToSchema, serde::Serialize)]
#[schema(as = CoefficientSourceKind)]
#[serde(rename_all = "snake_case")]
pub enum CoefficientSourceKindDoc {
    Fit,
    Given,
    ThesisMean,
}

/// Where the coefficients of the back force came from.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = CoefficientSource)]
pub struct CoefficientSourceDoc {
    pub kind: CoefficientSourceKindDoc,
    /// For `thesis_mean`: the breed whose mean was used (null: all sound horses).
    pub breed: Option<String>,
}

#[derive(ToSchema, serde::Serialize)]
#[schema(as = ModelKind)]
#[serde(rename_all = "snake_case")]
pub enum ModelKindDoc {
    Full,
    Approximate,
}

#[derive(ToSchema, serde::Serialize)]
#[schema(as = Side)]
#[serde(rename_all = "lowercase")]
pub enum SideDoc {
    Left,
    Right,
}

#[derive(ToSchema, serde::Serialize)]
#[schema(as = Condition)]
#[serde(rename_all = "lowercase")]
pub enum ConditionDoc {
    Unloaded,
    Surcingle,
    Loaded,
}

/// Trial metadata with the defaults of docs/trial-format.md#metadata applied.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = TrialMetadata)]
pub struct MetadataDoc {
    pub side: SideDoc,
    pub gait: String,
    pub speed_m_s: Option<f64>,
    pub condition: ConditionDoc,
    pub load_kg: Option<f64>,
    pub stride_time_s: Option<f64>,
    pub filter_cutoff_hz: f64,
    pub grf_threshold_n: f64,
    pub area_factor: f64,
    pub recorded_at: Option<String>,
    pub notes: Option<String>,
}

/// One joint's loads over the stride: force on the segment below (N) and net moment (N·m,
/// counter-clockwise positive).
#[derive(ToSchema, serde::Serialize)]
#[schema(as = JointSeries)]
pub struct JointSeriesDoc {
    pub chain: ChainDoc,
    pub name: String,
    pub force_y_n: Vec<f64>,
    pub force_z_n: Vec<f64>,
    pub force_n: Vec<f64>,
    pub moment_nm: Vec<f64>,
}

/// Per-sample arrays over one stride from the fore strike (the hind limb at its phase).
#[derive(ToSchema, serde::Serialize)]
#[schema(as = Series)]
pub struct SeriesDoc {
    pub phase_pct: Vec<f64>,
    pub fore_top_force_n: Option<Vec<f64>>,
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
    pub joints: Vec<JointSeriesDoc>,
}

/// `POST /simulate`: one stride of the left shoulder (fore top) and hip forces, N, at `fs_hz`.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = SimulateRequest)]
pub struct SimulateRequestDoc {
    pub fs_hz: f64,
    pub shoulder_jrf_n: Vec<f64>,
    pub hip_jrf_n: Vec<f64>,
    pub coefficients: CoefficientsDoc,
    /// Load on the back, kg: the anchor's weight and the dynamic load factor's reference.
    /// Default 12 with the anchored model; with `thesis`, absent means no factor.
    pub load_kg: Option<f64>,
    /// Default `anchored`.
    pub back_model: Option<BackModelDoc>,
}

/// `POST /simulate` answer: the back force and its two parts, N per sample.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = SimulateResponse)]
pub struct SimulateResponseDoc {
    pub back_force_n: Vec<f64>,
    pub offset_n: Vec<f64>,
    pub peak_to_low_n: Vec<f64>,
    pub metrics: ProfileMetricsDoc,
    /// The back model used; anchored: `back_force_n` averages `metrics.load_kg · 9.80665` N.
    pub back_model: BackModelDoc,
}

/// `POST /fit`: one stride of forces and the measured back force, N, at `fs_hz`.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = FitRequest)]
pub struct FitRequestDoc {
    pub fs_hz: f64,
    pub shoulder_jrf_n: Vec<f64>,
    pub hip_jrf_n: Vec<f64>,
    pub measured_back_force_n: Vec<f64>,
    pub bounds: Option<BoundsDoc>,
    /// Default `anchored`: the measured series is divided by its sensor gain and fitted
    /// about its mean (docs/model.md#weight-anchor, #sensor-gain, #fitting).
    pub back_model: Option<BackModelDoc>,
    /// The load on the back during the measurement, kg; default 12.
    pub load_kg: Option<f64>,
}

/// A point trajectory, m per frame.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = PointSeries)]
pub struct PointSeriesDoc {
    pub y_m: Vec<f64>,
    pub z_m: Vec<f64>,
}

/// A linear acceleration, m/s² per frame.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = AccelerationSeries)]
pub struct AccelerationSeriesDoc {
    pub y_m_s2: Vec<f64>,
    pub z_m_s2: Vec<f64>,
}

/// A force, N per frame.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = ForceSeries)]
pub struct ForceSeriesDoc {
    pub y_n: Vec<f64>,
    pub z_n: Vec<f64>,
}

/// One segment of a planar chain.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = SegmentInput)]
pub struct SegmentInputDoc {
    pub name: String,
    /// The joint at the proximal end (default: the segment's name).
    pub joint_name: Option<String>,
    pub mass_kg: f64,
    /// About the CoM, kg·m².
    pub inertia_kgm2: f64,
    pub distal: PointSeriesDoc,
    pub proximal: PointSeriesDoc,
    pub com: PointSeriesDoc,
    /// Derived from `com` when absent.
    pub com_acc: Option<AccelerationSeriesDoc>,
    /// rad/s², counter-clockwise positive; derived when absent.
    pub angular_acc_rad_s2: Option<Vec<f64>>,
}

/// `POST /inverse-dynamics`: one chain, distal to proximal; the GRF acts on the first segment.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = InverseDynamicsRequest)]
pub struct InverseDynamicsRequestDoc {
    pub segments: Vec<SegmentInputDoc>,
    pub grf: ForceSeriesDoc,
    pub cop: Option<PointSeriesDoc>,
    pub fs_hz: f64,
    /// Marker low-pass cutoff, Hz (default 6, 0 for none).
    pub filter_cutoff_hz: Option<f64>,
}

/// Loads at one joint per frame.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = JointOutput)]
pub struct JointOutputDoc {
    pub name: String,
    pub segment: String,
    pub force_y_n: Vec<f64>,
    pub force_z_n: Vec<f64>,
    pub force_n: Vec<f64>,
    pub moment_nm: Vec<f64>,
}

#[derive(ToSchema, serde::Serialize)]
#[schema(as = AccelerationSource)]
#[serde(rename_all = "snake_case")]
pub enum AccelerationSourceDoc {
    Supplied,
    Derived,
}

/// Per segment: whether its accelerations were supplied or derived.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = AccelerationSources)]
pub struct AccelerationSourcesDoc {
    pub segment: String,
    pub com_acc: AccelerationSourceDoc,
    pub angular_acc: AccelerationSourceDoc,
}

/// `POST /inverse-dynamics` answer.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = InverseDynamicsResponse)]
pub struct InverseDynamicsResponseDoc {
    pub joints: Vec<JointOutputDoc>,
    pub accelerations: Vec<AccelerationSourcesDoc>,
    pub filter_cutoff_hz: f64,
    pub notes: Vec<String>,
}

/// A trial upload as JSON (docs/trial-format.md): metadata and named columns.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = TrialUploadJson)]
pub struct TrialUploadJsonDoc {
    /// Metadata fields (docs/trial-format.md#metadata).
    pub metadata: Option<BTreeMap<String, serde_json::Value>>,
    /// Column name → one value per sample.
    pub columns: BTreeMap<String, Vec<Option<f64>>>,
}

/// A trial upload as a web form: the file, and metadata fields beside it.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = TrialUploadForm)]
pub struct TrialUploadFormDoc {
    /// The trial file, CSV or JSON.
    #[schema(value_type = String, format = Binary)]
    pub file: Vec<u8>,
    pub side: Option<String>,
    pub gait: Option<String>,
    pub speed_m_s: Option<String>,
    pub condition: Option<String>,
    pub load_kg: Option<String>,
    pub stride_time_s: Option<String>,
    pub filter_cutoff_hz: Option<String>,
    pub grf_threshold_n: Option<String>,
    pub area_factor: Option<String>,
    pub recorded_at: Option<String>,
    pub notes: Option<String>,
    /// JSON object: upload marker name → landmark name.
    pub marker_map: Option<String>,
    /// `full` or `approximate`.
    pub model: Option<String>,
    /// `anchored` (default) or `thesis` (docs/model.md#weight-anchor).
    pub back_model: Option<String>,
}
