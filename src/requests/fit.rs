//! `/fit` request and response (docs/api.md#model-endpoints): fit the eight back-model coefficients to a
//! measured back force over one stride (docs/model.md#fitting). The response is
//! [`FitResult`](crate::model::fit::FitResult), as in a trial's result, with the sensor
//! gain (docs/model.md#sensor-gain). `back_model` chooses the anchored fit (#weight-anchor, #fitting, the default: the measured
//! series divided by its gain, the centred objective) or the thesis's.
//!
//! Owns the JSON shape and its validation; every problem names its field.

use serde::{Deserialize, Serialize};

use super::simulate::{fs_problems, series_problems};
use crate::model::back::BackModel;
use crate::model::back::COEFFICIENT_NAMES;
use crate::model::cancel::Cancel;
use crate::model::fit::{
    self as model_fit, Bounds, FitError, FitOptions, FitResult, FitTarget, MIN_SAMPLES,
};
use crate::problem::{InvalidInput, Problem};

/// `POST /fit` body. The arrays are one stride cycle on the same cycle, N, at `fs_hz`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FitRequest {
    /// Sample rate, Hz.
    #[schema(exclusive_minimum = 0)]
    pub fs_hz: f64,
    /// Net top force of the left fore chain (the thesis's shoulder force), N; at most
    /// 10,000 samples (a 5 s stride at 2 kHz).
    #[schema(min_items = 16, max_items = 10_000)]
    pub shoulder_jrf_n: Vec<f64>,
    /// Net joint reaction force at the left hip, N: as many samples as `shoulder_jrf_n`.
    #[schema(min_items = 16, max_items = 10_000)]
    pub hip_jrf_n: Vec<f64>,
    /// The back force measured under the load, N: as many samples as `shoulder_jrf_n`, not
    /// all equal.
    #[schema(min_items = 16, max_items = 10_000)]
    pub measured_back_force_n: Vec<f64>,
    /// Search box; default the thesis's ([`Bounds::default`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounds: Option<Bounds>,
    /// `anchored` (default, docs/model.md#weight-anchor) or `thesis`.
    #[serde(default)]
    pub back_model: BackModel,
    /// The load on the back during the measurement, kg; default 12 (the thesis's). The
    /// anchor's weight and the sensor gain's reference.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0)]
    pub load_kg: Option<f64>,
}

/// The `/fit` answer.
pub type FitResponse = FitResult;

/// Fit the coefficients, or say which fields are wrong (all the series and bound
/// problems at once).
pub fn fit(req: FitRequest) -> Result<FitResponse, InvalidInput> {
    fit_until(req, None)
}

/// [`fit`], stopping early once `cancel` is set (its answer is then of no use: the caller
/// gave the request up).
pub fn fit_until(req: FitRequest, cancel: Option<Cancel>) -> Result<FitResponse, InvalidInput> {
    let bounds = req.bounds.unwrap_or_default();
    let mut problems = Vec::new();
    fs_problems(req.fs_hz, &mut problems);
    series_problems(
        &[
            ("shoulder_jrf_n", &req.shoulder_jrf_n),
            ("hip_jrf_n", &req.hip_jrf_n),
            ("measured_back_force_n", &req.measured_back_force_n),
        ],
        MIN_SAMPLES,
        &mut problems,
    );
    bound_problems(&bounds, &mut problems);
    let load_kg = req.load_kg.unwrap_or(super::simulate::DEFAULT_LOAD_KG);
    if !(load_kg.is_finite() && load_kg > 0.0) {
        problems.push(Problem {
            field: Some("load_kg".to_string()),
            column: None,
            line: None,
            message: format!("must be a positive mass in kg (or left out for 12 kg), is {load_kg}"),
        });
    }
    if !problems.is_empty() {
        return Err(InvalidInput { problems });
    }
    let target = FitTarget {
        back_model: req.back_model,
        load_kg,
    };
    model_fit::fit_back_model(
        &req.shoulder_jrf_n,
        &req.hip_jrf_n,
        &req.measured_back_force_n,
        req.fs_hz,
        &bounds,
        &target,
        &FitOptions {
            cancel,
            ..FitOptions::default()
        },
    )
    .map_err(|e| match e {
        FitError::Invalid { field, message } => InvalidInput::field(field, message),
    })
}

#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(a < b)` also rejects NaN
fn bound_problems(bounds: &Bounds, problems: &mut Vec<Problem>) {
    let lower = bounds.lower.to_array();
    let upper = bounds.upper.to_array();
    for (j, name) in COEFFICIENT_NAMES.iter().enumerate() {
        let (l, u) = (lower[j], upper[j]);
        let mut push = |field: String, message: String| {
            problems.push(Problem {
                field: Some(field),
                column: None,
                line: None,
                message,
            })
        };
        if !(l.is_finite() && l > 0.0) {
            push(
                format!("bounds.lower.{name}"),
                format!("must be positive and finite (the fit searches in log space), is {l}"),
            );
        } else if !u.is_finite() {
            push(
                format!("bounds.upper.{name}"),
                format!("must be finite, is {u}"),
            );
        } else if !(l < u) {
            push(
                format!("bounds.upper.{name}"),
                format!("must be above bounds.lower.{name} ({l}), is {u}"),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::back::{back_force, Coefficients};
    use crate::requests::problem;

    fn request(n: usize) -> FitRequest {
        let f1: Vec<f64> = (0..n)
            .map(|i| 1500.0 + 1400.0 * (i as f64 * std::f64::consts::TAU / n as f64).sin())
            .collect();
        let f2: Vec<f64> = (0..n)
            .map(|i| 900.0 + 800.0 * (i as f64 * std::f64::consts::TAU * 2.0 / n as f64).cos())
            .collect();
        let c = Coefficients {
            ks1: 100.0,
            bs1: 1.0,
            kh1: 300.0,
            bh1: 3.0,
            ks2: 50.0,
            bs2: 1.0,
            kh2: 400.0,
            bh2: 5.0,
        };
        let m = back_force(&f1, &f2, &c, 200.0).back_force_n;
        FitRequest {
            fs_hz: 200.0,
            shoulder_jrf_n: f1,
            hip_jrf_n: f2,
            measured_back_force_n: m,
            bounds: None,
            back_model: BackModel::Thesis,
            load_kg: None,
        }
    }

    fn fields(e: InvalidInput) -> Vec<String> {
        e.problems.into_iter().filter_map(|p| p.field).collect()
    }

    #[test]
    fn a_stride_longer_than_a_trial_can_give_is_refused_before_any_work() {
        let req = request(crate::requests::simulate::MAX_SAMPLES + 1);
        let e = fit(req).expect_err("too long");
        assert_eq!(fields(e.clone()), vec!["shoulder_jrf_n"]);
        assert!(
            e.problems[0].message.contains("at most 10000"),
            "{}",
            e.problems[0].message
        );
    }

    #[test]
    fn a_valid_request_is_fitted() {
        let res = fit(request(64)).expect("valid");
        assert!(res.r > 0.999, "r = {}", res.r);
        assert_eq!(res.back_force_n.len(), 64);
    }

    #[test]
    fn the_anchored_default_reports_the_gain_and_averages_the_loads_weight() {
        let mut req = request(64);
        // Sensors that read twice the thesis model's force: whatever their gain, the
        // anchored series averages 12 kg × 9.80665 m/s² = 117.6798 N.
        req.measured_back_force_n.iter_mut().for_each(|v| *v *= 2.0);
        req.back_model = BackModel::Anchored;
        let mean_measured =
            req.measured_back_force_n.iter().sum::<f64>() / req.measured_back_force_n.len() as f64;
        let res = fit(req).expect("valid");
        assert_eq!(res.back_model, BackModel::Anchored);
        let gain = res.sensor_gain.expect("anchored fits report the gain");
        assert!((gain - mean_measured / 117.6798).abs() < 1e-9);
        let m = res.back_force_n.iter().sum::<f64>() / res.back_force_n.len() as f64;
        assert!((m - 117.6798).abs() < 1e-6, "mean {m}");
        let mut bad = request(64);
        bad.load_kg = Some(-1.0);
        assert_eq!(fields(fit(bad).expect_err("bad load")), vec!["load_kg"]);
    }

    #[test]
    fn mismatched_lengths_name_the_field_and_both_lengths() {
        let mut req = request(64);
        req.measured_back_force_n.truncate(60);
        let e = fit(req).expect_err("lengths differ");
        assert_eq!(
            e.problems,
            [problem(
                "measured_back_force_n",
                "must have the same length as shoulder_jrf_n (64), has 60"
            )]
        );
    }

    #[test]
    fn too_short_a_stride_bad_rate_and_bad_bounds_are_all_reported() {
        let mut req = request(8);
        req.fs_hz = 0.0;
        let mut b = Bounds::default();
        b.lower.bs2 = -1.0;
        b.upper.kh1 = 50.0;
        req.bounds = Some(b);
        let f = fields(fit(req).expect_err("bad"));
        assert_eq!(
            f,
            vec![
                "fs_hz",
                "shoulder_jrf_n",
                "bounds.upper.kh1",
                "bounds.lower.bs2"
            ]
        );
    }

    #[test]
    fn a_constant_measured_force_is_rejected_by_name() {
        let mut req = request(32);
        req.measured_back_force_n = vec![80.0; 32];
        assert_eq!(
            fields(fit(req).expect_err("flat")),
            vec!["measured_back_force_n"]
        );
    }

    #[test]
    fn json_with_a_typo_is_rejected_and_bounds_are_optional() {
        let req = request(20);
        let mut v = serde_json::to_value(&req).expect("serialises");
        assert!(v.get("bounds").is_none());
        let back: FitRequest = serde_json::from_value(v.clone()).expect("reads");
        assert_eq!(back.bounds, None);
        v["measured_back_force"] = v["measured_back_force_n"].take();
        v.as_object_mut()
            .expect("object")
            .remove("measured_back_force_n");
        assert!(serde_json::from_value::<FitRequest>(v).is_err());
        let bad_bounds = r#"{"fs_hz": 200, "shoulder_jrf_n": [], "hip_jrf_n": [],
            "measured_back_force_n": [], "bounds": {"lower": {}, "upper": {}, "extra": 1}}"#;
        assert!(serde_json::from_str::<FitRequest>(bad_bounds).is_err());
    }
}
