//! The full run of one trial ([`process`], docs/model.md#pipeline): after the first stage,
//! the inverse dynamics of both chains (or the GRFs, approximate), the back sensors and
//! their gain, the fit or the coefficients used, the back force and its metrics.

use std::collections::BTreeMap;
use std::ops::Range;

use super::chains::{chain_loads, joint_series, top_magnitude};
use super::hooves::HoofForces;
use super::precheck::{plan, Plan};
use super::{
    CoefficientSource, JointSeries, Peaks, ProcessError, ProcessOptions, SegmentInfo, Series,
    TrialResult,
};
use crate::ingest::Trial;
use crate::model::back::{load_weight_n, mean, model_back_force, BackModel};
use crate::model::fit::{
    fit_back_model, sensor_gain, FitOptions, FitResult, FitTarget, SENSOR_GAIN_RANGE,
};
use crate::model::gait::place_on_fore_cycle;
use crate::model::metrics::{phase_pct, profile_metrics};
use crate::model::reference::thesis_breed_coefficients;
use crate::model::segments::Chain;
use crate::model::{Vec2, MODEL_VERSION};

/// The load assumed when a trial names none: the thesis's protocol (12 kg), for which the
/// coefficients were tuned.
const DEFAULT_LOAD_KG: f64 = 12.0;

/// Process a trial.
pub fn process(trial: &Trial, opts: &ProcessOptions) -> Result<TrialResult, ProcessError> {
    let Plan {
        forces,
        model,
        filtered,
        stride,
        mut warnings,
    } = plan(trial, opts)?;
    let fs = trial.sample_rate_hz;
    let windows = Windows::of(&forces, stride.samples, stride.hind_phase);
    let inputs = BackInputs::of(trial, opts, filtered.as_ref(), &forces, &windows)?;
    let measured = measured_back_force(trial, &windows, stride.time_s, &mut warnings);
    let load_kg = load_kg(trial, &mut warnings);
    let gain = measured.as_deref().map(|m| sensor_gain(m, load_kg));
    if let Some(w) = gain.and_then(|g| {
        sensor_gain_warning(
            g,
            measured.as_deref().map_or(0.0, mean),
            load_kg,
            trial.metadata.area_factor,
            opts.back_model,
        )
    }) {
        warnings.push(w);
    }
    let (coefficients, coefficients_source, fit_result) = match &measured {
        Some(m) => fit(&inputs, m, fs, opts, load_kg)?,
        None => given_or_thesis_coefficients(opts, &mut warnings),
    };
    let back = model_back_force(
        &inputs.f1,
        &inputs.f2,
        &coefficients,
        fs,
        opts.back_model,
        load_kg,
    );
    let metrics =
        profile_metrics(&back.back_force_n, stride.time_s, Some(load_kg)).ok_or_else(|| {
            ProcessError::Unusable("the back force is not finite; check the trial's forces".into())
        })?;
    let fore_grf_z = windows.on_fore(&forces.fore_z);
    let hind_grf_z = windows.on_hind(&forces.hind_z);
    let peaks = Peaks {
        fore_top_force_n: inputs.fore_top.as_deref().map(max),
        hip_force_n: inputs.hip.as_deref().map(max),
        fore_grf_z_n: max(&fore_grf_z),
        hind_grf_z_n: max(&hind_grf_z),
    };
    let series = Series {
        phase_pct: phase_pct(stride.samples),
        fore_top_force_n: inputs.fore_top,
        hip_force_n: inputs.hip,
        fore_grf_y_n: windows.on_fore(&forces.fore_y),
        fore_grf_z_n: fore_grf_z,
        hind_grf_y_n: windows.on_hind(&forces.hind_y),
        hind_grf_z_n: hind_grf_z,
        back_force_model_n: back.back_force_n,
        back_force_offset_n: back.offset_n,
        back_force_peak_to_low_n: back.peak_to_low_n,
        back_force_measured_n: measured,
        joints: inputs.joints,
    };
    Ok(TrialResult {
        model_version: MODEL_VERSION.to_string(),
        model,
        back_model: opts.back_model,
        sensor_gain: gain,
        side: trial.metadata.side,
        sample_rate_hz: fs,
        stride,
        segments: inputs.segments,
        peaks,
        series,
        metrics,
        coefficients,
        coefficients_source,
        fit: fit_result,
        load_kg,
        ignored_columns: trial.ignored_columns.clone(),
        warnings,
    })
}

/// The analysed stride of each hoof: `n` samples from its stance's start, the hind's then
/// placed on the fore's cycle (`phase` later).
struct Windows {
    fore: Range<usize>,
    hind: Range<usize>,
    phase: f64,
}

impl Windows {
    fn of(forces: &HoofForces, n: usize, phase: f64) -> Windows {
        Windows {
            fore: forces.fore_stance.start..forces.fore_stance.start + n,
            hind: forces.hind_stance.start..forces.hind_stance.start + n,
            phase,
        }
    }

    /// The fore's stride of the series `v`.
    fn on_fore(&self, v: &[f64]) -> Vec<f64> {
        window(v, &self.fore)
    }

    /// The hind's stride of the series `v`, on the fore's cycle.
    fn on_hind(&self, v: &[f64]) -> Vec<f64> {
        place_on_fore_cycle(&window(v, &self.hind), self.phase)
    }
}

/// What the back model is driven by: the fore top force `f1` and the hip force `f2` on the
/// fore's cycle (joint forces with markers, else the vertical GRFs), and with markers the
/// chains' segments, joints and top forces.
struct BackInputs {
    f1: Vec<f64>,
    f2: Vec<f64>,
    fore_top: Option<Vec<f64>>,
    hip: Option<Vec<f64>>,
    segments: Vec<SegmentInfo>,
    joints: Vec<JointSeries>,
}

impl BackInputs {
    /// The inverse dynamics of both chains from the `filtered` markers, or without them
    /// the GRFs (the approximate model).
    fn of(
        trial: &Trial,
        opts: &ProcessOptions,
        filtered: Option<&BTreeMap<String, Vec<Vec2>>>,
        forces: &HoofForces,
        windows: &Windows,
    ) -> Result<BackInputs, ProcessError> {
        let Some(markers) = filtered else {
            return Ok(BackInputs {
                f1: windows.on_fore(&forces.fore_z),
                f2: windows.on_hind(&forces.hind_z),
                fore_top: None,
                hip: None,
                segments: Vec::new(),
                joints: Vec::new(),
            });
        };
        let mut segments = Vec::new();
        let mut loads =
            |chain, w| chain_loads(trial, opts, markers, chain, forces, w, &mut segments);
        let fore = loads(Chain::Fore, &windows.fore)?;
        let hind = loads(Chain::Hind, &windows.hind)?;
        let phase = windows.phase;
        let mut joints = Vec::new();
        for l in &fore {
            joints.push(joint_series(Chain::Fore, l, |v| v.to_vec()));
        }
        for l in &hind {
            joints.push(joint_series(Chain::Hind, l, |v| {
                place_on_fore_cycle(v, phase)
            }));
        }
        let f1 = top_magnitude(&fore);
        let f2 = place_on_fore_cycle(&top_magnitude(&hind), phase);
        Ok(BackInputs {
            fore_top: Some(f1.clone()),
            hip: Some(f2.clone()),
            f1,
            f2,
            segments,
            joints,
        })
    }
}

/// The back sensors' total force over the fore's stride (area factor applied), when the
/// trial has sensors and they cover the whole stride (else a warning says so).
fn measured_back_force(
    trial: &Trial,
    windows: &Windows,
    stride_time: f64,
    warnings: &mut Vec<String>,
) -> Option<Vec<f64>> {
    let s = trial.back_sensors_n.as_ref()?;
    let w = &windows.fore;
    if w.end > trial.len() {
        warnings.push(format!(
            "the back sensors were not fitted: the trial ends {:.3} s after the fore strike, before the stride of {stride_time:.3} s is complete",
            (trial.len() as f64 - w.start as f64) / trial.sample_rate_hz
        ));
        return None;
    }
    Some(
        w.clone()
            .map(|i| (s[0][i] + s[1][i] + s[2][i] + s[3][i]) * trial.metadata.area_factor)
            .collect(),
    )
}

/// The trial's load, or the thesis's with a warning.
fn load_kg(trial: &Trial, warnings: &mut Vec<String>) -> f64 {
    match trial.load_kg() {
        Some(l) => l,
        None => {
            warnings.push(format!(
                "no load_kg given: the dynamic load factor assumes the thesis's {DEFAULT_LOAD_KG} kg load"
            ));
            DEFAULT_LOAD_KG
        }
    }
}

/// The coefficients, their source and the fit, as [`process`] reports them.
type CoefficientsUsed = (
    crate::model::back::Coefficients,
    CoefficientSource,
    Option<FitResult>,
);

/// The back model fitted to the `measured` back force.
fn fit(
    inputs: &BackInputs,
    measured: &[f64],
    fs: f64,
    opts: &ProcessOptions,
    load_kg: f64,
) -> Result<CoefficientsUsed, ProcessError> {
    let target = FitTarget {
        back_model: opts.back_model,
        load_kg,
    };
    let r = fit_back_model(
        &inputs.f1,
        &inputs.f2,
        measured,
        fs,
        &opts.bounds,
        &target,
        &FitOptions::default(),
    )
    .map_err(|e| ProcessError::Unusable(format!("fitting the back model failed: {e}")))?;
    Ok((r.coefficients, CoefficientSource::Fit, Some(r)))
}

/// Without back sensors: the coefficients given, else the thesis's mean for the breed (or
/// for its six sound horses), said in a warning.
fn given_or_thesis_coefficients(
    opts: &ProcessOptions,
    warnings: &mut Vec<String>,
) -> CoefficientsUsed {
    if let Some(c) = opts.coefficients {
        return (c, CoefficientSource::Given, None);
    }
    let (c, breed) = thesis_breed_coefficients(opts.breed.as_deref());
    warnings.push(match breed {
        Some(b) => format!("no back sensors to fit: the back force uses the thesis's mean coefficients for the {b}"),
        None => "no back sensors to fit and no breed the thesis studied: the back force uses the mean coefficients of the thesis's six sound horses".to_string(),
    });
    (
        c,
        CoefficientSource::ThesisMean {
            breed: breed.map(str::to_string),
        },
        None,
    )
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
    w.clone()
        .map(|i| v.get(i).copied().unwrap_or(0.0))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gain_from_0_9_to_1_1_is_quiet_and_one_outside_says_how_far() {
        for g in [0.9, 1.0, 1.1] {
            assert_eq!(
                sensor_gain_warning(g, 117.7, 12.0, 10.1859, BackModel::Anchored),
                None,
                "{g}"
            );
        }
        // |0.7 − 1| = 30 % low; the 12 kg load weighs 12 · 9.80665 = 117.7 N.
        let low =
            sensor_gain_warning(0.7, 82.4, 12.0, 10.1859, BackModel::Anchored).expect("outside");
        assert!(
            low.starts_with("the back sensors read 30% low (sensor gain 0.70"),
            "{low}"
        );
        assert!(
            low.contains("average 82.4 N, but the 12 kg load weighs 117.7 N"),
            "{low}"
        );
        assert!(low.contains("divided by the gain"), "{low}");
        let high =
            sensor_gain_warning(1.25, 147.1, 12.0, 10.1859, BackModel::Thesis).expect("outside");
        assert!(high.starts_with("the back sensors read 25% high"), "{high}");
        assert!(high.contains("passes into its coefficients"), "{high}");
    }

    #[test]
    fn a_window_past_the_end_of_a_series_is_zero() {
        assert_eq!(window(&[1.0, 2.0, 3.0], &(1..5)), [2.0, 3.0, 0.0, 0.0]);
        assert_eq!(max(&[1.0, -2.0, 5.0, 3.0]), 5.0);
        assert_eq!(max(&[]), f64::NEG_INFINITY);
    }
}
