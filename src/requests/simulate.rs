//! `/simulate` request and response (docs/api.md#model-endpoints): the back force of docs/model.md#back-model for one
//! stride of the left shoulder (fore top) and hip forces and given coefficients, with the
//! profile metrics of docs/model.md#profile-metrics. `back_model` chooses the weight-anchored model (#weight-anchor, the
//! default, anchored at `load_kg`, default 12 kg) or the thesis's.
//!
//! Owns the JSON shape and its validation; every problem names its field.

use serde::{Deserialize, Serialize};

use super::problem;
use crate::model::back::{model_back_force, BackModel, Coefficients, COEFFICIENT_NAMES};
use crate::model::metrics::{profile_metrics, ProfileMetrics};
use crate::problem::{InvalidInput, Problem};

/// `POST /simulate` body. The arrays are one stride cycle (left side; the right side is
/// the half-stride delay), newtons, sampled at `fs_hz`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SimulateRequest {
    /// Sample rate, Hz.
    #[schema(exclusive_minimum = 0)]
    pub fs_hz: f64,
    /// Net top force of the left fore chain (the thesis's shoulder force), N; at most
    /// 10,000 samples (a 5 s stride at 2 kHz).
    #[schema(min_items = 2, max_items = 10_000)]
    pub shoulder_jrf_n: Vec<f64>,
    /// Net joint reaction force at the left hip on the same cycle, N: as many samples as
    /// `shoulder_jrf_n`.
    #[schema(min_items = 2, max_items = 10_000)]
    pub hip_jrf_n: Vec<f64>,
    pub coefficients: Coefficients,
    /// Load on the back, kg: the anchor's weight and the dynamic load factor's reference.
    /// Anchored: default 12 kg (the thesis's protocol). Thesis: none gives no factor.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0)]
    pub load_kg: Option<f64>,
    /// `anchored` (default, docs/model.md#weight-anchor) or `thesis` (the thesis's numbers exactly).
    #[serde(default)]
    pub back_model: BackModel,
}

/// The load the anchored model assumes when a request gives none, kg (the thesis's 12 kg).
pub const DEFAULT_LOAD_KG: f64 = 12.0;

/// `POST /simulate` answer: the back force and its two parts (N, one value per sample)
/// and the profile metrics of the back force.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct SimulateResponse {
    pub back_force_n: Vec<f64>,
    pub offset_n: Vec<f64>,
    pub peak_to_low_n: Vec<f64>,
    pub metrics: ProfileMetrics,
    /// The back model used; anchored: `back_force_n` averages `metrics.load_kg · 9.80665` N.
    pub back_model: BackModel,
}

/// The shortest stride accepted, samples.
pub const MIN_SAMPLES: usize = 2;

/// The longest stride accepted by `/simulate` and `/fit`, samples: the longest stride a
/// trial may give (`stride_time_s` at most 5 s, docs/trial-format.md#metadata) at 2 kHz,
/// the fastest force plates of the trial format's limits. A fit's time grows with it
/// (docs/RELIABILITY.md, "Hostile clients"), so a longer one is refused before any work.
pub const MAX_SAMPLES: usize = 10_000;

/// Run the back model on a request, or say which fields are wrong (all of them at once).
pub fn simulate(req: SimulateRequest) -> Result<SimulateResponse, InvalidInput> {
    validate(&req)?;
    let load_kg = match req.back_model {
        BackModel::Anchored => Some(req.load_kg.unwrap_or(DEFAULT_LOAD_KG)),
        BackModel::Thesis => req.load_kg,
    };
    let bf = model_back_force(
        &req.shoulder_jrf_n,
        &req.hip_jrf_n,
        &req.coefficients,
        req.fs_hz,
        req.back_model,
        load_kg.unwrap_or(DEFAULT_LOAD_KG),
    );
    let stride_time_s = req.shoulder_jrf_n.len() as f64 / req.fs_hz;
    // Valid numbers can still be too extreme to compute with (a sample rate of 5e-324 Hz
    // makes the stride last forever; springs and dampers orders of magnitude apart overflow
    // the back force): a 422 naming the field, not a panic.
    if !stride_time_s.is_finite() {
        return Err(InvalidInput::field(
            "fs_hz",
            format!(
                "{} Hz is too small: the stride's {} samples would last longer than any time",
                req.fs_hz,
                req.shoulder_jrf_n.len()
            ),
        ));
    }
    let metrics = profile_metrics(&bf.back_force_n, stride_time_s, load_kg).ok_or_else(|| {
        InvalidInput::field(
            "coefficients",
            "the back force is not a finite number for these coefficients: give springs and dampers of a horse's back (N/m, N·s/m)",
        )
    })?;
    Ok(SimulateResponse {
        back_force_n: bf.back_force_n,
        offset_n: bf.offset_n,
        peak_to_low_n: bf.peak_to_low_n,
        metrics,
        back_model: req.back_model,
    })
}

/// Problems with the series fields shared by `/simulate` and `/fit`: lengths equal to
/// `shoulder_jrf_n`'s, at least `min_samples`, every value finite.
pub(crate) fn series_problems(
    series: &[(&str, &[f64])],
    min_samples: usize,
    problems: &mut Vec<Problem>,
) {
    let Some(&(first_name, first)) = series.first() else {
        return;
    };
    let n = first.len();
    if n < min_samples {
        problems.push(problem(
            first_name,
            format!("needs at least {min_samples} samples of one stride, has {n}"),
        ));
    }
    if n > MAX_SAMPLES {
        problems.push(problem(
            first_name,
            format!("has {n} samples; one stride is at most {MAX_SAMPLES} (5 s at 2 kHz): send one stride, resampled if it was recorded faster"),
        ));
        return;
    }
    for &(name, s) in &series[1..] {
        if s.len() != n {
            problems.push(problem(
                name,
                format!(
                    "must have the same length as {first_name} ({n}), has {}",
                    s.len()
                ),
            ));
        }
    }
    for &(name, s) in series {
        if let Some(i) = s.iter().position(|v| !v.is_finite()) {
            problems.push(problem(
                name,
                format!("sample {i} is not a finite number; every sample must be a force in N"),
            ));
        }
    }
}

pub(crate) fn fs_problems(fs_hz: f64, problems: &mut Vec<Problem>) {
    if !(fs_hz.is_finite() && fs_hz > 0.0) {
        problems.push(problem(
            "fs_hz",
            format!("must be a positive sample rate in Hz, is {fs_hz}"),
        ));
    }
}

fn validate(req: &SimulateRequest) -> Result<(), InvalidInput> {
    let mut problems = Vec::new();
    fs_problems(req.fs_hz, &mut problems);
    series_problems(
        &[
            ("shoulder_jrf_n", &req.shoulder_jrf_n),
            ("hip_jrf_n", &req.hip_jrf_n),
        ],
        MIN_SAMPLES,
        &mut problems,
    );
    for (name, v) in COEFFICIENT_NAMES.iter().zip(req.coefficients.to_array()) {
        if !(v.is_finite() && v > 0.0) {
            let unit = if name.starts_with('k') {
                "N/m"
            } else {
                "N·s/m"
            };
            problems.push(problem(
                format!("coefficients.{name}"),
                format!("must be a positive number of {unit}, is {v}"),
            ));
        }
    }
    if let Some(load) = req.load_kg {
        if !(load.is_finite() && load > 0.0) {
            problems.push(problem(
                "load_kg",
                format!("must be a positive mass in kg (or left out), is {load}"),
            ));
        }
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(InvalidInput { problems })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(n: usize) -> SimulateRequest {
        SimulateRequest {
            fs_hz: 200.0,
            shoulder_jrf_n: (0..n)
                .map(|i| 1000.0 + 500.0 * (i as f64 * 0.1).sin())
                .collect(),
            hip_jrf_n: (0..n)
                .map(|i| 800.0 + 300.0 * (i as f64 * 0.2).cos())
                .collect(),
            coefficients: crate::model::reference::THESIS_HORSES[0].coefficients,
            load_kg: Some(12.0),
            back_model: BackModel::Thesis,
        }
    }

    fn fields(e: InvalidInput) -> Vec<String> {
        e.problems.into_iter().filter_map(|p| p.field).collect()
    }

    #[test]
    fn numbers_too_extreme_to_compute_with_are_refused_not_a_panic() {
        let mut req = request(2);
        req.fs_hz = 5e-324;
        assert_eq!(fields(simulate(req).unwrap_err()), ["fs_hz"]);
        let mut req = request(240);
        req.coefficients.ks1 = 1e300;
        req.coefficients.bs1 = 5e-324;
        match simulate(req) {
            Ok(a) => assert!(a.back_force_n.iter().all(|v| v.is_finite())),
            Err(e) => assert_eq!(fields(e), ["coefficients"]),
        }
    }

    #[test]
    fn the_anchored_default_averages_the_loads_weight_with_the_thesis_shape() {
        let thesis = simulate(request(240)).expect("valid");
        let mut req = request(240);
        req.back_model = BackModel::Anchored;
        req.load_kg = None;
        let a = simulate(req).expect("valid");
        assert_eq!(a.back_model, BackModel::Anchored);
        assert_eq!(a.metrics.load_kg, Some(12.0));
        // docs/model.md#weight-anchor: mean = 12 kg × 9.80665 m/s² = 117.6798 N.
        assert!(
            (a.metrics.mean_n - 117.6798).abs() < 1e-9,
            "{}",
            a.metrics.mean_n
        );
        assert!(a.metrics.dynamic_load_factor.expect("a load") >= 1.0);
        let shift = a.back_force_n[0] - thesis.back_force_n[0];
        for (x, y) in a.back_force_n.iter().zip(&thesis.back_force_n) {
            assert!((x - y - shift).abs() < 1e-9);
        }
        assert_eq!(a.peak_to_low_n, thesis.peak_to_low_n);
        let json: SimulateRequest = serde_json::from_str(
            r#"{"fs_hz": 200, "shoulder_jrf_n": [1, 2, 3], "hip_jrf_n": [1, 2, 3],
            "coefficients": {"ks1": 1, "bs1": 1, "kh1": 1, "bh1": 1, "ks2": 1, "bs2": 1,
            "kh2": 1, "bh2": 1}, "back_model": "thesis"}"#,
        )
        .expect("valid JSON");
        assert_eq!(json.back_model, BackModel::Thesis);
    }

    #[test]
    fn a_valid_request_gives_the_back_force_and_its_metrics() {
        let req = request(240);
        let expected = crate::model::back::back_force(
            &req.shoulder_jrf_n,
            &req.hip_jrf_n,
            &req.coefficients,
            200.0,
        );
        let res = simulate(req).expect("valid");
        assert_eq!(res.back_force_n, expected.back_force_n);
        assert_eq!(res.offset_n, expected.offset_n);
        assert_eq!(res.peak_to_low_n, expected.peak_to_low_n);
        assert_eq!(res.metrics.stride_time_s, 1.2);
        let peak = res.back_force_n.iter().copied().fold(f64::MIN, f64::max);
        assert_eq!(res.metrics.peak_n, peak);
        assert_eq!(res.metrics.load_kg, Some(12.0));
    }

    #[test]
    fn a_short_hip_series_names_hip_jrf_n_with_both_lengths() {
        let mut req = request(240);
        req.hip_jrf_n.pop();
        let e = simulate(req).expect_err("lengths differ");
        assert_eq!(
            e.problems,
            [problem(
                "hip_jrf_n",
                "must have the same length as shoulder_jrf_n (240), has 239"
            )]
        );
    }

    #[test]
    fn every_bad_field_is_reported_at_once() {
        let mut req = request(10);
        req.fs_hz = -1.0;
        req.coefficients.bh2 = 0.0;
        req.coefficients.ks1 = f64::NAN;
        req.shoulder_jrf_n[4] = f64::INFINITY;
        req.load_kg = Some(-3.0);
        let f = fields(simulate(req).expect_err("bad"));
        assert_eq!(
            f,
            vec![
                "fs_hz",
                "shoulder_jrf_n",
                "coefficients.ks1",
                "coefficients.bh2",
                "load_kg"
            ]
        );
    }

    #[test]
    fn an_empty_stride_is_rejected() {
        let mut req = request(0);
        req.hip_jrf_n.clear();
        assert_eq!(
            fields(simulate(req).expect_err("empty")),
            vec!["shoulder_jrf_n"]
        );
    }

    #[test]
    fn unknown_and_missing_json_fields_are_rejected() {
        let ok = r#"{"fs_hz": 200, "shoulder_jrf_n": [1, 2, 3], "hip_jrf_n": [1, 2, 3],
            "coefficients": {"ks1": 1, "bs1": 1, "kh1": 1, "bh1": 1, "ks2": 1, "bs2": 1,
            "kh2": 1, "bh2": 1}}"#;
        let req: SimulateRequest = serde_json::from_str(ok).expect("valid JSON");
        assert_eq!(req.load_kg, None);
        assert_eq!(req.back_model, BackModel::Anchored);
        assert!(simulate(req).is_ok());
        let typo = ok.replace("\"fs_hz\"", "\"fs\"");
        assert!(serde_json::from_str::<SimulateRequest>(&typo).is_err());
        let coef_typo = ok.replace("\"bh2\"", "\"bh3\"");
        let err = serde_json::from_str::<SimulateRequest>(&coef_typo).expect_err("typo");
        assert!(err.to_string().contains("bh3"), "{err}");
    }
}
