//! One trial through the whole model (`horseback process`, and the service's worker):
//! stance detection, stride time, segment scaling, filtering, inverse dynamics of both
//! chains, the stride cycle, the back model (fitted when the trial has back sensors) and
//! the profile metrics.
//!
//! Pure: a [`Trial`] and [`ProcessOptions`] in, a [`TrialResult`] or a [`ProcessError`]
//! that says what is missing and how to fix it out.
//!
//! Conventions (README, "Model assumptions"): the observed side is treated as the model's
//! "left" (the other side follows by half-stride symmetry, so the series starts at the
//! observed fore hoof's strike); the GRF acts at the centre of pressure on the ground
//! (`z = 0`, the platform surface) when the trial gives one, else at the toe marker, else
//! at the coffin joint; the back model's inputs are the magnitudes of the fore chain's top
//! force and the hip force.
//!
//! The back force is the weight-anchored model (docs/model.md#weight-anchor) unless
//! [`ProcessOptions::back_model`] asks for the thesis's: its stride mean is the load's
//! weight. A trial with back sensors reports its sensor gain (docs/model.md#sensor-gain, [`TrialResult::sensor_gain`]),
//! is warned about when the gain lies outside 0.9–1.1, and, anchored, is fitted to the
//! measured series divided by the gain.

use serde::{Deserialize, Serialize};

use crate::ingest::{Grf, Side, Trial};
use crate::model::back::{load_weight_n, mean, model_back_force, BackModel, Coefficients};
use crate::model::filter::filter_points;
use crate::model::fit::{fit_back_model, sensor_gain, Bounds, FitOptions, FitResult, FitTarget, SENSOR_GAIN_RANGE};
use crate::model::gait::{
    hind_phase, marker_contacts, place_on_fore_cycle, stances, stride_samples, strikes,
    stride_time_from_strikes, Interval, StrideTimeSource, WALK_DUTY_FACTOR,
};
use crate::model::invdyn::{solve_chain, JointLoads};
use crate::model::kinematics::segment_motion;
use crate::model::metrics::{phase_pct, profile_metrics, ProfileMetrics};
use crate::model::prediction::TrialSummary;
use crate::model::reference::thesis_breed_coefficients;
use crate::model::segments::{com_position, rms_length, scale, Chain, SegmentTable};
use crate::model::{Vec2, MODEL_VERSION};

/// Which back-model inputs to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// Joint forces from inverse dynamics (docs/model.md#back-model).
    Full,
    /// The vertical GRFs in place of the joint forces (thesis section 6): for trials
    /// without kinematics; patterns approximate, amplitudes shifted.
    Approximate,
}

/// How to process a trial.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcessOptions {
    pub body_mass_kg: f64,
    pub breed: Option<String>,
    /// `None`: full when the trial has markers, approximate when it has none.
    pub model: Option<ModelKind>,
    pub segment_table: SegmentTable,
    /// Coefficients for the back force when the trial has no back sensors to fit;
    /// default: the thesis's mean for the breed.
    pub coefficients: Option<Coefficients>,
    pub bounds: Bounds,
    /// The back model (docs/model.md#weight-anchor); default anchored.
    pub back_model: BackModel,
}

impl ProcessOptions {
    pub fn new(body_mass_kg: f64) -> Self {
        ProcessOptions {
            body_mass_kg,
            breed: None,
            model: None,
            segment_table: SegmentTable::default_horse(),
            coefficients: None,
            bounds: Bounds::default(),
            back_model: BackModel::default(),
        }
    }
}

/// Why a trial could not be processed. Each message names what is missing or wrong and
/// what to do.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProcessError {
    /// The trial is stored but this model does not apply to it (e.g. a trot).
    #[error("{0}")]
    Refused(String),
    /// The trial lacks something the model needs.
    #[error("{0}")]
    Unusable(String),
}

/// The stride, as found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentInfo {
    pub chain: Chain,
    pub name: String,
    pub mass_kg: f64,
    pub length_m: f64,
    pub inertia_kgm2: f64,
}

/// Peaks over the analysed stride, N.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Peaks {
    pub fore_top_force_n: Option<f64>,
    pub hip_force_n: Option<f64>,
    pub fore_grf_z_n: f64,
    pub hind_grf_z_n: f64,
}

/// One joint's loads over the stride, on the fore cycle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

/// The load assumed when a trial names none: the thesis's protocol (12 kg), for which the
/// coefficients were tuned.
const DEFAULT_LOAD_KG: f64 = 12.0;
/// A stance longer than this on one platform means two hooves were on it.
const MAX_PLAUSIBLE_STANCE_S: f64 = 1.2;
/// The side of the thesis's platform (AMTI BP900900), m: two hooves closer than this
/// during one loading may both stand on it.
const PLATFORM_SIZE_M: f64 = 0.9;

/// Hoof forces split out of the trial, N, full trial length.
struct HoofForces {
    fore_y: Vec<f64>,
    fore_z: Vec<f64>,
    hind_y: Vec<f64>,
    hind_z: Vec<f64>,
    fore_cop_y: Option<Vec<f64>>,
    hind_cop_y: Option<Vec<f64>>,
    fore_stance: Interval,
    hind_stance: Interval,
}

/// What the cheap first stage found: everything up to inverse dynamics.
struct Plan {
    forces: HoofForces,
    model: ModelKind,
    filtered: Option<std::collections::BTreeMap<String, Vec<Vec2>>>,
    stride: StrideInfo,
    warnings: Vec<String>,
}

/// The checks that need no inverse dynamics (gait, stances, stride time, markers, stride
/// coverage): what an upload can be told at once, before it is queued. Returns the
/// warnings that processing will also report.
pub fn precheck(trial: &Trial, opts: &ProcessOptions) -> Result<Vec<String>, ProcessError> {
    plan(trial, opts).map(|p| p.warnings)
}

fn plan(trial: &Trial, opts: &ProcessOptions) -> Result<Plan, ProcessError> {
    if trial.metadata.gait != "walk" {
        return Err(ProcessError::Refused(format!(
            "gait `{}` is stored but only the walk is modelled; the back model and its stride assembly assume the walk's footfall sequence",
            trial.metadata.gait
        )));
    }
    if !(opts.body_mass_kg.is_finite() && opts.body_mass_kg > 0.0) {
        return Err(ProcessError::Unusable(format!(
            "body mass must be a positive number of kg, got {}",
            opts.body_mass_kg
        )));
    }
    let fs = trial.sample_rate_hz;
    let mut warnings = trial.warnings.clone();
    let forces = split_hooves(trial, &mut warnings)?;
    let model = choose_model(trial, opts, &mut warnings)?;
    let filtered = match model {
        ModelKind::Full => Some(filter_markers(trial, opts)?),
        ModelKind::Approximate => None,
    };
    let (stride_time, source) = stride_time(trial, &forces, filtered.as_ref(), &mut warnings);
    let n = stride_samples(stride_time, fs);
    if n < 16 {
        return Err(ProcessError::Unusable(format!(
            "a stride of {stride_time:.3} s is only {n} samples at {fs:.1} Hz; record at a higher sample rate"
        )));
    }
    let t_fore = forces.fore_stance.start as f64 / fs;
    let t_hind = forces.hind_stance.start as f64 / fs;
    if model == ModelKind::Full {
        check_covers(trial, &(forces.fore_stance.start..forces.fore_stance.start + n), "fore", t_fore, stride_time)?;
        check_covers(trial, &(forces.hind_stance.start..forces.hind_stance.start + n), "hind", t_hind, stride_time)?;
    }
    let stride = StrideInfo {
        time_s: stride_time,
        estimated: source == StrideTimeSource::DutyFactor,
        source,
        samples: n,
        fore_strike_s: t_fore,
        hind_strike_s: t_hind,
        fore_stance_s: forces.fore_stance.len() as f64 / fs,
        hind_stance_s: forces.hind_stance.len() as f64 / fs,
        hind_phase: hind_phase(t_fore, t_hind, stride_time),
    };
    Ok(Plan { forces, model, filtered, stride, warnings })
}

/// Process a trial.
pub fn process(trial: &Trial, opts: &ProcessOptions) -> Result<TrialResult, ProcessError> {
    let Plan { forces, model, filtered, stride, mut warnings } = plan(trial, opts)?;
    let fs = trial.sample_rate_hz;
    let (n, phase, stride_time) = (stride.samples, stride.hind_phase, stride.time_s);

    let fore_window = forces.fore_stance.start..forces.fore_stance.start + n;
    let hind_window = forces.hind_stance.start..forces.hind_stance.start + n;
    let on_fore = |v: &[f64], w: &std::ops::Range<usize>| window(v, w);
    let on_hind = |v: &[f64], w: &std::ops::Range<usize>| place_on_fore_cycle(&window(v, w), phase);

    let mut segments = Vec::new();
    let mut joints = Vec::new();
    let (f1, f2, fore_top, hip) = match &filtered {
        Some(markers) => {
            let fore = chain_loads(trial, opts, markers, Chain::Fore, &forces, &fore_window, &mut segments)?;
            let hind = chain_loads(trial, opts, markers, Chain::Hind, &forces, &hind_window, &mut segments)?;
            for l in &fore {
                joints.push(joint_series(Chain::Fore, l, |v| v.to_vec()));
            }
            for l in &hind {
                joints.push(joint_series(Chain::Hind, l, |v| place_on_fore_cycle(v, phase)));
            }
            let f1 = top_magnitude(&fore);
            let f2 = place_on_fore_cycle(&top_magnitude(&hind), phase);
            (f1.clone(), f2.clone(), Some(f1), Some(f2))
        }
        None => (on_fore(&forces.fore_z, &fore_window), on_hind(&forces.hind_z, &hind_window), None, None),
    };

    let measured = trial.back_sensors_n.as_ref().and_then(|s| {
        if fore_window.end > trial.len() {
            warnings.push(format!(
                "the back sensors were not fitted: the trial ends {:.3} s after the fore strike, before the stride of {stride_time:.3} s is complete",
                (trial.len() as f64 - fore_window.start as f64) / fs
            ));
            return None;
        }
        let total: Vec<f64> = fore_window
            .clone()
            .map(|i| (s[0][i] + s[1][i] + s[2][i] + s[3][i]) * trial.metadata.area_factor)
            .collect();
        Some(total)
    });

    let load_kg = match trial.load_kg() {
        Some(l) => l,
        None => {
            warnings.push(format!(
                "no load_kg given: the dynamic load factor assumes the thesis's {DEFAULT_LOAD_KG} kg load"
            ));
            DEFAULT_LOAD_KG
        }
    };
    let gain = measured.as_deref().map(|m| sensor_gain(m, load_kg));
    if let Some(w) = gain.and_then(|g| sensor_gain_warning(g, measured.as_deref().map_or(0.0, mean), load_kg, trial.metadata.area_factor, opts.back_model)) {
        warnings.push(w);
    }
    let (coefficients, coefficients_source, fit_result) = match &measured {
        Some(m) => {
            let target = FitTarget { back_model: opts.back_model, load_kg };
            let r = fit_back_model(&f1, &f2, m, fs, &opts.bounds, &target, &FitOptions::default())
                .map_err(|e| ProcessError::Unusable(format!("fitting the back model failed: {e}")))?;
            (r.coefficients, CoefficientSource::Fit, Some(r))
        }
        None => match opts.coefficients {
            Some(c) => (c, CoefficientSource::Given, None),
            None => {
                let (c, breed) = thesis_breed_coefficients(opts.breed.as_deref());
                warnings.push(match breed {
                    Some(b) => format!("no back sensors to fit: the back force uses the thesis's mean coefficients for the {b}"),
                    None => "no back sensors to fit and no breed the thesis studied: the back force uses the mean coefficients of the thesis's six sound horses".to_string(),
                });
                (c, CoefficientSource::ThesisMean { breed: breed.map(str::to_string) }, None)
            }
        },
    };
    let back = model_back_force(&f1, &f2, &coefficients, fs, opts.back_model, load_kg);
    let metrics = profile_metrics(&back.back_force_n, stride_time, Some(load_kg))
        .ok_or_else(|| ProcessError::Unusable("the back force is not finite; check the trial's forces".into()))?;

    let fore_grf_z = on_fore(&forces.fore_z, &fore_window);
    let hind_grf_z = on_hind(&forces.hind_z, &hind_window);
    let peaks = Peaks {
        fore_top_force_n: fore_top.as_deref().map(max),
        hip_force_n: hip.as_deref().map(max),
        fore_grf_z_n: max(&fore_grf_z),
        hind_grf_z_n: max(&hind_grf_z),
    };
    Ok(TrialResult {
        model_version: MODEL_VERSION.to_string(),
        model,
        back_model: opts.back_model,
        sensor_gain: gain,
        side: trial.metadata.side,
        sample_rate_hz: fs,
        stride,
        segments,
        peaks,
        series: Series {
            phase_pct: phase_pct(n),
            fore_top_force_n: fore_top,
            hip_force_n: hip,
            fore_grf_y_n: on_fore(&forces.fore_y, &fore_window),
            fore_grf_z_n: fore_grf_z,
            hind_grf_y_n: on_hind(&forces.hind_y, &hind_window),
            hind_grf_z_n: hind_grf_z,
            back_force_model_n: back.back_force_n,
            back_force_offset_n: back.offset_n,
            back_force_peak_to_low_n: back.peak_to_low_n,
            back_force_measured_n: measured,
            joints,
        },
        metrics,
        coefficients,
        coefficients_source,
        fit: fit_result,
        load_kg,
        ignored_columns: trial.ignored_columns.clone(),
        warnings,
    })
}

/// The trial warning for a sensor gain outside [`SENSOR_GAIN_RANGE`] (docs/model.md#sensor-gain), in
/// plain words: what was read, what was expected, the likely causes and what to check.
/// `None` inside the range.
pub fn sensor_gain_warning(
    gain: f64,
    measured_mean_n: f64,
    load_kg: f64,
    area_factor: f64,
    back_model: BackModel,
) -> Option<String> {
    let (lo, hi) = SENSOR_GAIN_RANGE;
    if (lo..=hi).contains(&gain) {
        return None;
    }
    let how = if gain < lo { "low" } else { "high" };
    let pct = ((gain - 1.0) * 100.0).abs();
    Some(format!(
        "the back sensors read {pct:.0}% {how} (sensor gain {gain:.2}, accepted 0.90 to 1.10): over the stride they average {measured_mean_n:.1} N, but the {load_kg} kg load weighs {:.1} N. \
Likely causes: the area factor ({area_factor:.4}; 32/π = 10.1859 for an 8 × 4 in brick on four 1 in round sensors), a sensor that was not zeroed before the load was put on, or a load whose mass is not {load_kg} kg. \
Check the area factor and the load's mass in the trial's details, and zero each sensor without load before recording. {}",
        load_weight_n(load_kg),
        match back_model {
            BackModel::Anchored => "The fit used the readings divided by the gain, so the modelled forces still average the load's weight.",
            BackModel::Thesis => "The thesis model fitted the readings as they are, so the error passes into its coefficients; the anchored model would divide them by the gain.",
        }
    ))
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// Samples `w` of `v`, zero past its end (a hoof's GRF is zero after its stance).
fn window(v: &[f64], w: &std::ops::Range<usize>) -> Vec<f64> {
    w.clone().map(|i| v.get(i).copied().unwrap_or(0.0)).collect()
}

/// The first stance that begins after the first sample and ends before the last.
fn complete_stance(all: &[Interval], len: usize, column: &str, threshold: f64, warnings: &mut Vec<String>) -> Result<Interval, ProcessError> {
    if let Some(s) = all.first().filter(|s| s.start == 0) {
        warnings.push(format!(
            "{column}: a loading at the start of the trial (to sample {}) has no observed strike and was skipped",
            s.end
        ));
    }
    all.iter().copied().find(|s| s.start > 0 && s.end < len).ok_or_else(|| {
        ProcessError::Unusable(format!(
            "{column}: no complete stance (the vertical force must rise above grf_threshold_n = {threshold} N after the first sample and fall below it before the last); record the whole stance, or lower grf_threshold_n"
        ))
    })
}

fn split_hooves(trial: &Trial, warnings: &mut Vec<String>) -> Result<HoofForces, ProcessError> {
    let fs = trial.sample_rate_hz;
    let thr = trial.metadata.grf_threshold_n;
    let len = trial.len();
    match &trial.grf {
        Grf::TwoHooves { fore_y_n, fore_z_n, hind_y_n, hind_z_n, fore_cop_y_m, hind_cop_y_m } => {
            let fore_stance = complete_stance(&stances(fore_z_n, thr, fs), len, "fore_grf_z_n", thr, warnings)?;
            let hind_stance = complete_stance(&stances(hind_z_n, thr, fs), len, "hind_grf_z_n", thr, warnings)?;
            for (name, s) in [("fore_grf_z_n", fore_stance), ("hind_grf_z_n", hind_stance)] {
                if s.len() as f64 / fs > MAX_PLAUSIBLE_STANCE_S {
                    return Err(ProcessError::Unusable(format!(
                        "{name}: a stance of {:.2} s is longer than any walk stance ({MAX_PLAUSIBLE_STANCE_S} s); check that one hoof at a time loaded the platform",
                        s.len() as f64 / fs
                    )));
                }
            }
            // Each column is one hoof's: used as recorded, so that the loading below the
            // stance threshold at strike and lift-off still enters the inverse dynamics.
            Ok(HoofForces {
                fore_y: fore_y_n.clone(),
                fore_z: fore_z_n.clone(),
                hind_y: hind_y_n.clone(),
                hind_z: hind_z_n.clone(),
                fore_cop_y: fore_cop_y_m.clone(),
                hind_cop_y: hind_cop_y_m.clone(),
                fore_stance,
                hind_stance,
            })
        }
        Grf::SinglePlatform { y_n, z_n, cop_y_m } => {
            let all = stances(z_n, thr, fs);
            if let Some(s) = all.iter().find(|s| s.len() as f64 / fs > MAX_PLAUSIBLE_STANCE_S) {
                return Err(ProcessError::Unusable(format!(
                    "grf_z_n: the platform was loaded for {:.2} s from t = {:.3} s, longer than any walk stance ({MAX_PLAUSIBLE_STANCE_S} s): both hooves loaded the platform at once, which invalidates inverse dynamics; repeat the pass",
                    s.len() as f64 / fs,
                    s.start as f64 / fs
                )));
            }
            let fore_stance = complete_stance(&all, len, "grf_z_n", thr, warnings)?;
            let hind_stance = all
                .iter()
                .copied()
                .find(|s| s.start > fore_stance.end && s.end < len)
                .ok_or_else(|| {
                    ProcessError::Unusable(format!(
                        "grf_z_n: only one complete loading of the platform (samples {}..{}); a single-platform trial needs the fore stance and then the ipsilateral hind stance",
                        fore_stance.start, fore_stance.end
                    ))
                })?;
            check_two_hooves_on_platform(trial, &[fore_stance, hind_stance])?;
            if all.iter().filter(|s| s.start > hind_stance.end).count() > 0 {
                warnings.push("grf_z_n: loadings after the hind stance were ignored".to_string());
            }
            // The platform's record is split halfway between the two stances, not at the
            // threshold, so that each hoof keeps its loading below the threshold.
            let split = (fore_stance.end + hind_stance.start) / 2;
            let fore_part = Interval { start: 0, end: split };
            let hind_part = Interval { start: split, end: len };
            Ok(HoofForces {
                fore_y: mask(y_n, fore_part),
                fore_z: mask(z_n, fore_part),
                hind_y: mask(y_n, hind_part),
                hind_z: mask(z_n, hind_part),
                fore_cop_y: cop_y_m.clone(),
                hind_cop_y: cop_y_m.clone(),
                fore_stance,
                hind_stance,
            })
        }
    }
}

/// `v` inside `s`, zero outside.
fn mask(v: &[f64], s: Interval) -> Vec<f64> {
    v.iter().enumerate().map(|(i, &x)| if i >= s.start && i < s.end { x } else { 0.0 }).collect()
}

/// The hoof marker of a chain: the toe where given, else the coffin joint.
fn hoof_marker<'a>(trial: &'a Trial, chain: Chain) -> Option<&'a Vec<Vec2>> {
    let p = chain.as_str();
    trial.markers.get(&format!("{p}_toe")).or_else(|| trial.markers.get(&format!("{p}_coffin")))
}

/// With a single platform: both hoof markers in ground contact during one loading, within
/// a platform's size of each other, means both stood on the platform.
fn check_two_hooves_on_platform(trial: &Trial, loadings: &[Interval]) -> Result<(), ProcessError> {
    let fs = trial.sample_rate_hz;
    let (Some(fore), Some(hind)) = (hoof_marker(trial, Chain::Fore), hoof_marker(trial, Chain::Hind)) else {
        return Ok(());
    };
    let fore_contacts = marker_contacts(fore, fs);
    let hind_contacts = marker_contacts(hind, fs);
    for loading in loadings {
        for fc in fore_contacts.iter().filter(|c| c.overlaps(loading)) {
            for hc in hind_contacts.iter().filter(|c| c.overlaps(loading) && c.overlaps(fc)) {
                let from = fc.start.max(hc.start).max(loading.start);
                let to = fc.end.min(hc.end).min(loading.end);
                // Require a real overlap (50 ms), not a hand-over at one sample.
                if (to as f64 - from as f64) / fs < 0.05 {
                    continue;
                }
                let close = (from..to).any(|i| (fore[i].x - hind[i].x).abs() < PLATFORM_SIZE_M);
                if close {
                    return Err(ProcessError::Unusable(format!(
                        "grf_z_n: from t = {:.3} s to {:.3} s the fore and hind hoof markers were both on the ground within {PLATFORM_SIZE_M} m of each other while the platform was loaded: both hooves loaded the platform at once, which invalidates inverse dynamics; repeat the pass",
                        from as f64 / fs,
                        to as f64 / fs
                    )));
                }
            }
        }
    }
    Ok(())
}

fn choose_model(trial: &Trial, opts: &ProcessOptions, warnings: &mut Vec<String>) -> Result<ModelKind, ProcessError> {
    let needed: Vec<&str> = [Chain::Fore, Chain::Hind]
        .iter()
        .flat_map(|&c| opts.segment_table.landmarks(c))
        .collect();
    let missing: Vec<&str> = needed.iter().copied().filter(|m| !trial.markers.contains_key(*m)).collect();
    match opts.model {
        Some(ModelKind::Approximate) => Ok(ModelKind::Approximate),
        Some(ModelKind::Full) | None if missing.is_empty() => Ok(ModelKind::Full),
        None if missing.len() == needed.len() => {
            warnings.push(
                "no marker columns: processed with the approximate model (vertical GRFs in place of the joint forces, thesis section 6); patterns are approximate and amplitudes shifted".to_string(),
            );
            Ok(ModelKind::Approximate)
        }
        _ => Err(ProcessError::Unusable(format!(
            "the full model needs the markers {}; missing: {} (columns `<marker>_y_mm` and `<marker>_z_mm`); add them, map your marker names onto them, or use the approximate model",
            needed.join(", "),
            missing.iter().map(|m| format!("`{m}`")).collect::<Vec<_>>().join(", ")
        ))),
    }
}

fn filter_markers(trial: &Trial, opts: &ProcessOptions) -> Result<std::collections::BTreeMap<String, Vec<Vec2>>, ProcessError> {
    let cutoff = trial.metadata.filter_cutoff_hz;
    let mut out = std::collections::BTreeMap::new();
    let mut wanted: Vec<String> = [Chain::Fore, Chain::Hind]
        .iter()
        .flat_map(|&c| opts.segment_table.landmarks(c))
        .map(str::to_string)
        .collect();
    wanted.extend(["fore_toe".to_string(), "hind_toe".to_string()]);
    for name in wanted {
        if let Some(points) = trial.markers.get(&name) {
            let f = filter_points(points, trial.sample_rate_hz, cutoff)
                .map_err(|e| ProcessError::Unusable(format!("filter_cutoff_hz: {e}")))?;
            out.insert(name, f);
        }
    }
    Ok(out)
}

fn stride_time(
    trial: &Trial,
    forces: &HoofForces,
    filtered: Option<&std::collections::BTreeMap<String, Vec<Vec2>>>,
    warnings: &mut Vec<String>,
) -> (f64, StrideTimeSource) {
    let fs = trial.sample_rate_hz;
    if let Some(t) = trial.metadata.stride_time_s {
        return (t, StrideTimeSource::Metadata);
    }
    let fore_stance_s = forces.fore_stance.len() as f64 / fs;
    if let Some(markers) = filtered {
        let hoof = |c: Chain| {
            let p = c.as_str();
            markers.get(&format!("{p}_toe")).or_else(|| markers.get(&format!("{p}_coffin")))
        };
        let s = |c: Chain| hoof(c).map(|m| strikes(&marker_contacts(m, fs), fs)).unwrap_or_default();
        if let Some(t) = stride_time_from_strikes(&s(Chain::Fore), &s(Chain::Hind)) {
            if t > fore_stance_s && t < 3.0 {
                return (t, StrideTimeSource::Kinematics);
            }
            warnings.push(format!(
                "hoof markers give a stride time of {t:.3} s, implausible beside a stance of {fore_stance_s:.3} s; using the duty-factor estimate"
            ));
        }
    }
    let t = fore_stance_s / WALK_DUTY_FACTOR;
    warnings.push(format!(
        "stride time estimated as the fore stance ({fore_stance_s:.3} s) / {WALK_DUTY_FACTOR} = {t:.3} s: give stride_time_s, or record two strikes of one hoof, for a measured value"
    ));
    (t, StrideTimeSource::DutyFactor)
}

fn check_covers(trial: &Trial, w: &std::ops::Range<usize>, limb: &str, t_strike: f64, stride_time: f64) -> Result<(), ProcessError> {
    if w.end > trial.len() {
        let fs = trial.sample_rate_hz;
        return Err(ProcessError::Unusable(format!(
            "the trial does not cover a full {limb} stride: the {limb} hoof strikes at t = {t_strike:.3} s and the stride lasts {stride_time:.3} s, so the markers are needed until t = {:.3} s, but the trial ends at t = {:.3} s; record a longer pass (or use the approximate model, which needs only the GRFs)",
            t_strike + stride_time,
            (trial.len() - 1) as f64 / fs
        )));
    }
    Ok(())
}

/// Inverse dynamics of one chain over its analysed stride window.
fn chain_loads(
    trial: &Trial,
    opts: &ProcessOptions,
    markers: &std::collections::BTreeMap<String, Vec<Vec2>>,
    chain: Chain,
    forces: &HoofForces,
    w: &std::ops::Range<usize>,
    segments_out: &mut Vec<SegmentInfo>,
) -> Result<Vec<JointLoads>, ProcessError> {
    let fs = trial.sample_rate_hz;
    let defs: Vec<_> = opts.segment_table.chain(chain).collect();
    let get = |name: &str| {
        markers
            .get(name)
            .ok_or_else(|| ProcessError::Unusable(format!("marker `{name}` is missing (columns `{name}_y_mm`, `{name}_z_mm`)")))
    };
    let mut motions = Vec::with_capacity(defs.len());
    for def in &defs {
        let d = get(&def.distal)?;
        let p = get(&def.proximal)?;
        let length = rms_length(&d[w.clone()], &p[w.clone()]).expect("window is not empty");
        let seg = scale(def, opts.body_mass_kg, length);
        let com: Vec<Vec2> = d.iter().zip(p).map(|(&dd, &pp)| com_position(seg.com_along, seg.com_perp, dd, pp)).collect();
        // Accelerations over the whole trial, then the window: the window's ends are then
        // central differences of filtered data, not one-sided ones.
        let m = segment_motion(seg.joint.clone(), seg.mass_kg, seg.inertia_kgm2, d, p, &com, fs);
        motions.push(crate::model::invdyn::SegmentMotion {
            name: m.name,
            mass_kg: m.mass_kg,
            inertia_kgm2: m.inertia_kgm2,
            distal: m.distal[w.clone()].to_vec(),
            proximal: m.proximal[w.clone()].to_vec(),
            com: m.com[w.clone()].to_vec(),
            com_acc: m.com_acc[w.clone()].to_vec(),
            angular_acc: m.angular_acc[w.clone()].to_vec(),
        });
        segments_out.push(SegmentInfo {
            chain,
            name: seg.name.clone(),
            mass_kg: seg.mass_kg,
            length_m: seg.length_m,
            inertia_kgm2: seg.inertia_kgm2,
        });
    }
    let (gy, gz, cop) = match chain {
        Chain::Fore => (&forces.fore_y, &forces.fore_z, &forces.fore_cop_y),
        Chain::Hind => (&forces.hind_y, &forces.hind_z, &forces.hind_cop_y),
    };
    let grf: Vec<Vec2> = w.clone().map(|i| Vec2::new(gy[i], gz[i])).collect();
    let toe = markers.get(&format!("{}_toe", chain.as_str()));
    let distal = get(&defs[0].distal)?;
    let point: Vec<Vec2> = w
        .clone()
        .map(|i| match (cop, toe) {
            (Some(c), _) if gz[i] != 0.0 => Vec2::new(c[i], 0.0),
            (_, Some(t)) => t[i],
            _ => distal[i],
        })
        .collect();
    Ok(solve_chain(&motions, &grf, &point))
}

fn top_magnitude(loads: &[JointLoads]) -> Vec<f64> {
    loads.last().map(|l| l.force.iter().map(|f| f.norm()).collect()).unwrap_or_default()
}

fn joint_series(chain: Chain, l: &JointLoads, place: impl Fn(&[f64]) -> Vec<f64>) -> JointSeries {
    let fy: Vec<f64> = l.force.iter().map(|f| f.x).collect();
    let fz: Vec<f64> = l.force.iter().map(|f| f.y).collect();
    let fm: Vec<f64> = l.force.iter().map(|f| f.norm()).collect();
    JointSeries {
        chain,
        name: l.name.clone(),
        force_y_n: place(&fy),
        force_z_n: place(&fz),
        force_n: place(&fm),
        moment_nm: place(&l.moment_nm),
    }
}
