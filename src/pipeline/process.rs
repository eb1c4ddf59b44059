//! The full run of one trial ([`process`], docs/model.md#pipeline): after the first stage,
//! the inverse dynamics of both chains (or the GRFs, approximate), the back sensors and
//! their gain, the fit or the coefficients used, the back force and its metrics.

use super::chains::{chain_loads, joint_series, top_magnitude};
use super::precheck::{plan, Plan};
use super::{CoefficientSource, Peaks, ProcessError, ProcessOptions, Series, TrialResult};
use crate::ingest::Trial;
use crate::model::back::{load_weight_n, mean, model_back_force, BackModel};
use crate::model::fit::{fit_back_model, sensor_gain, FitOptions, FitTarget, SENSOR_GAIN_RANGE};
use crate::model::gait::place_on_fore_cycle;
use crate::model::metrics::{phase_pct, profile_metrics};
use crate::model::reference::thesis_breed_coefficients;
use crate::model::segments::Chain;
use crate::model::MODEL_VERSION;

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
    let (n, phase, stride_time) = (stride.samples, stride.hind_phase, stride.time_s);

    let fore_window = forces.fore_stance.start..forces.fore_stance.start + n;
    let hind_window = forces.hind_stance.start..forces.hind_stance.start + n;
    let on_fore = |v: &[f64], w: &std::ops::Range<usize>| window(v, w);
    let on_hind = |v: &[f64], w: &std::ops::Range<usize>| place_on_fore_cycle(&window(v, w), phase);

    let mut segments = Vec::new();
    let mut joints = Vec::new();
    let (f1, f2, fore_top, hip) = match &filtered {
        Some(markers) => {
            let fore = chain_loads(
                trial,
                opts,
                markers,
                Chain::Fore,
                &forces,
                &fore_window,
                &mut segments,
            )?;
            let hind = chain_loads(
                trial,
                opts,
                markers,
                Chain::Hind,
                &forces,
                &hind_window,
                &mut segments,
            )?;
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
            (f1.clone(), f2.clone(), Some(f1), Some(f2))
        }
        None => (
            on_fore(&forces.fore_z, &fore_window),
            on_hind(&forces.hind_z, &hind_window),
            None,
            None,
        ),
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
        Some(m) => {
            let target = FitTarget {
                back_model: opts.back_model,
                load_kg,
            };
            let r = fit_back_model(
                &f1,
                &f2,
                m,
                fs,
                &opts.bounds,
                &target,
                &FitOptions::default(),
            )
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
                (
                    c,
                    CoefficientSource::ThesisMean {
                        breed: breed.map(str::to_string),
                    },
                    None,
                )
            }
        },
    };
    let back = model_back_force(&f1, &f2, &coefficients, fs, opts.back_model, load_kg);
    let metrics =
        profile_metrics(&back.back_force_n, stride_time, Some(load_kg)).ok_or_else(|| {
            ProcessError::Unusable("the back force is not finite; check the trial's forces".into())
        })?;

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
