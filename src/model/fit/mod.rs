//! Fitting the eight back-model coefficients to a measured back force (docs/model.md#fitting).
//!
//! # Method
//!
//! Bounded nonlinear least squares on `SSE = Σ (back[n] − measured[n])²` over one stride,
//! in log parameters `θ = ln p` (the bounds span decades), by a projected
//! Levenberg–Marquardt: at each step the parameters sitting on a bound whose gradient
//! points out of the box are held, the 8×8 damped normal equations
//! `(JᵀJ + λ·diag JᵀJ) δ = −Jᵀr` are solved for the others, and the step is clipped to
//! the box. The Jacobian is the exact derivative of the discrete model
//! ([`super::back`]'s recurrence differentiated), not finite differences. The objective
//! has kinks (the absolute values of docs/model.md#back-model), so the fit starts from [`FitOptions::starts`]
//! points of a seeded Latin hypercube in log space and keeps the lowest SSE.
//!
//! # Standard errors
//!
//! From the Jacobian at the optimum: `cov = s²·(JᵀJ)⁻¹`, `s² = SSE/(n − p)`, `p` the
//! number of coefficients not on a bound (delta method from the log parameters, which
//! gives the same linearisation as in the physical ones). A coefficient on a bound has no
//! standard error (`NaN`, JSON `null`) and is listed in [`FitResult::at_bound`]; the
//! others' errors are then conditional on it. A direction the data do not determine at
//! all gives an infinite error (also JSON `null`).
//!
//! # Identifiability
//!
//! A damper whose time constant `b/k` is well below the sample interval barely changes
//! the output (`H(f) ≈ f/k`), so such a `b` is not determined by the data: with noise it
//! often ends on a bound, and its linearised interval means little. The springs stay well
//! determined. `tests/it/fit_coverage.rs` measures the coverage of the intervals.
//!
//! # The anchored fit (docs/model.md#weight-anchor, #sensor-gain, #fitting; the default)
//!
//! [`fit_back_model`] with [`BackModel::Anchored`] first divides the measured series by the
//! sensor gain `mean(measured) / (m_load·g)` ([`sensor_gain`]), so that a calibration error
//! of the sensors or of the area factor cannot pass into the coefficients. The anchored
//! model's stride mean is the load's weight whatever the coefficients, so the objective is
//! the centred residual `r = (back − mean(back)) − (target − mean(target))`, and each
//! Jacobian column is centred likewise (the derivative of the centred residual); the offset
//! terms then shape only the offset's variation. The reported series is the anchored back
//! force, and `r`, the RMSE and the peak comparison are against the gain-corrected series.
//! [`fit`] and [`fit_with`] are the thesis's objective on the series as measured.
//!
//! # The files
//!
//! This file holds the fit's interface: its options, bounds and result, and the entry
//! points. `validate.rs` checks a request; `problem.rs` is the objective and its exact
//! Jacobian; `optimiser.rs` the starts and the projected Levenberg–Marquardt;
//! `statistics.rs` what is reported at the optimum (standard errors, `r`, the thesis's
//! acceptance).

use serde::{Deserialize, Serialize};

use super::back::{anchor, load_weight_n, mean, BackModel, Coefficients};

mod optimiser;
mod problem;
mod statistics;
#[cfg(test)]
mod test_support;
mod validate;

use optimiser::latin_hypercube;
use problem::Problem;
use validate::{invalid, validate};

/// Box bounds on the coefficients; the default is the thesis's search range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    pub lower: Coefficients,
    pub upper: Coefficients,
}

impl Default for Bounds {
    /// The thesis's search range (docs/model.md#fitting): `ks1, ks2 ∈ [10, 200] N/m`,
    /// `kh1, kh2 ∈ [100, 800] N/m`, every `b ∈ [0.01, 10] N·s/m`.
    fn default() -> Self {
        Bounds {
            lower: Coefficients {
                ks1: 10.0,
                bs1: 0.01,
                kh1: 100.0,
                bh1: 0.01,
                ks2: 10.0,
                bs2: 0.01,
                kh2: 100.0,
                bh2: 0.01,
            },
            upper: Coefficients {
                ks1: 200.0,
                bs1: 10.0,
                kh1: 800.0,
                bh1: 10.0,
                ks2: 200.0,
                bs2: 10.0,
                kh2: 800.0,
                bh2: 10.0,
            },
        }
    }
}

/// Cutoff (Hz) of the zero-lag low-pass applied to the measured and the simulated back force
/// before their peaks and limits are compared (the thesis's acceptance test); the fit itself,
/// `r` and the RMSE use the raw samples. The walk's back-force pattern lies well below it.
pub const MEASURED_SMOOTHING_HZ: f64 = 10.0;

/// A series smoothed for the acceptance comparison; unchanged when the sample
/// rate is too low to filter at [`MEASURED_SMOOTHING_HZ`].
pub fn smooth_for_acceptance(measured: &[f64], fs_hz: f64) -> Vec<f64> {
    super::filter::low_pass_periodic(measured, fs_hz, MEASURED_SMOOTHING_HZ)
        .unwrap_or_else(|_| measured.to_vec())
}

/// The outcome of one fit, as the `/fit` endpoint and a trial's result report it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct FitResult {
    /// Fitted coefficients (N/m, N·s/m).
    pub coefficients: Coefficients,
    /// One standard error per coefficient, same units; `NaN` (JSON `null`) for a
    /// coefficient on a bound, infinite (JSON `null`) where not determined at all.
    #[serde(with = "nullable_coefficients")]
    #[schema(schema_with = nullable_coefficients::schema)]
    pub standard_errors: Coefficients,
    /// Pearson `r` of measured and simulated back force (0 if the simulation is flat).
    pub r: f64,
    /// Two-sided p-value of `r` (1 if the simulation is flat).
    pub p_value: f64,
    /// Root mean square error, N.
    pub rmse_n: f64,
    /// `|max(simulated) − max(measured)|`, N, both smoothed at [`MEASURED_SMOOTHING_HZ`].
    pub peak_error_n: f64,
    /// Sum of squared errors over the stride, N².
    pub sse_n2: f64,
    /// Peaks of the measured series smoothed at [`MEASURED_SMOOTHING_HZ`] (prominence ≥ 5%
    /// of its range, docs/model.md#profile-metrics).
    pub peaks_measured: usize,
    /// Peaks of the simulated series, smoothed alike, same rule.
    pub peaks_simulated: usize,
    /// The thesis's acceptance: same number of peaks, and the maxima and the minima of
    /// measured and simulated within 10 N.
    pub thesis_acceptance: bool,
    /// The simulated back force at the fitted coefficients, N (left out of a trial's `fit`,
    /// whose series carry it as `back_force_model_n`: empty is not written).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub back_force_n: Vec<f64>,
    /// Names of the coefficients that ended on a bound (their standard error is `NaN`).
    #[serde(default)]
    #[schema(required = true)]
    pub at_bound: Vec<String>,
    /// The back model fitted (docs/model.md#weight-anchor); results stored before the field existed were thesis fits.
    #[serde(default = "BackModel::thesis")]
    #[schema(required = true)]
    pub back_model: BackModel,
    /// `mean(measured) / (load_kg · 9.80665)` (docs/model.md#sensor-gain): the sensors' calibration
    /// check, 1 for sensors that read the load's weight. The anchored fit divided the
    /// measured series by it; the thesis fit reports it without using it. `None` when no
    /// load was given ([`fit`], [`fit_with`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor_gain: Option<f64>,
}

/// What a fit matches: the back model and, for the anchor and the sensor gain, the load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitTarget {
    pub back_model: BackModel,
    /// The load on the back during the trial, kg (positive).
    pub load_kg: f64,
}

/// The sensor gain `mean(S_total) / (m_load · g)` (docs/model.md#sensor-gain), `g` = 9.80665 m/s² as for
/// the anchor: 1 when the measured stride mean is the load's weight. NaN for an empty
/// series or a load that is not positive.
pub fn sensor_gain(measured_n: &[f64], load_kg: f64) -> f64 {
    if measured_n.is_empty() || !(load_kg > 0.0) {
        return f64::NAN;
    }
    mean(measured_n) / load_weight_n(load_kg)
}

/// Below this gain the anchored fit refuses the measured series: sensors that read less
/// than a tenth of the load's weight on average are not measuring it (a zero or a sign
/// error), and dividing by the gain would multiply their noise tenfold or more.
pub const MIN_USABLE_SENSOR_GAIN: f64 = 0.1;

/// The range of sensor gains taken as calibrated (docs/model.md#sensor-gain): outside it, warn.
pub const SENSOR_GAIN_RANGE: (f64, f64) = (0.9, 1.1);

/// A request the fit cannot run on; `field` is the name of the input that is wrong, in
/// the `/fit` request's terms (`shoulder_jrf_n`, `bounds.lower.ks1`, …).
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FitError {
    #[error("field `{field}`: {message}")]
    Invalid { field: String, message: String },
}

/// How hard the fit tries; the default is what [`fit`] uses.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Number of starting points (a Latin hypercube in log space inside the bounds).
    pub starts: usize,
    /// Seed of the starting points: equal seeds give equal fits.
    pub seed: u64,
    /// Levenberg–Marquardt iterations per start.
    pub max_iterations: usize,
    /// Checked before every iteration: once set, the fit stops within one iteration (a
    /// few milliseconds at the longest stride a request may send) and its result is
    /// whatever it had, for a caller that no longer wants it.
    pub cancel: Option<super::cancel::Cancel>,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            starts: 16,
            seed: 0x686f_7273_6562_6163, // "horsebac"
            max_iterations: 100,
            cancel: None,
        }
    }
}

/// The thesis's acceptance tolerance on the maxima and minima (docs/model.md#fitting), N.
pub const ACCEPTANCE_TOLERANCE_N: f64 = 10.0;
/// The shortest stride the fit accepts, in samples.
pub const MIN_SAMPLES: usize = 16;

/// Fit the coefficients to `measured` (N, one stride, same cycle as `f1`, `f2`), with
/// [`FitOptions::default`]. `f1` is the left fore top force, `f2` the left hip force
/// (N), `fs_hz` the sample rate.
pub fn fit(
    f1: &[f64],
    f2: &[f64],
    measured: &[f64],
    fs_hz: f64,
    bounds: &Bounds,
) -> Result<FitResult, FitError> {
    fit_with(f1, f2, measured, fs_hz, bounds, &FitOptions::default())
}

/// [`fit`] with explicit [`FitOptions`].
pub fn fit_with(
    f1: &[f64],
    f2: &[f64],
    measured: &[f64],
    fs_hz: f64,
    bounds: &Bounds,
    options: &FitOptions,
) -> Result<FitResult, FitError> {
    validate(f1, f2, measured, fs_hz, bounds)?;
    let mut problem = Problem::new(f1, f2, measured, fs_hz);
    Ok(problem.solve(bounds, options))
}

/// Fit `target.back_model` (docs/model.md#fitting; the anchored fit in the module docs) to
/// `measured` under a load of `target.load_kg`, with `options`. The thesis model gives
/// exactly [`fit_with`]'s coefficients and series, plus the sensor gain.
pub fn fit_back_model(
    f1: &[f64],
    f2: &[f64],
    measured: &[f64],
    fs_hz: f64,
    bounds: &Bounds,
    target: &FitTarget,
    options: &FitOptions,
) -> Result<FitResult, FitError> {
    validate(f1, f2, measured, fs_hz, bounds)?;
    let load_kg = target.load_kg;
    if !(load_kg.is_finite() && load_kg > 0.0) {
        return Err(invalid(
            "load_kg",
            format!("must be a positive mass in kg, is {load_kg}"),
        ));
    }
    let gain = sensor_gain(measured, load_kg);
    if target.back_model == BackModel::Thesis {
        let mut r = fit_with(f1, f2, measured, fs_hz, bounds, options)?;
        r.sensor_gain = Some(gain);
        return Ok(r);
    }
    if !(gain.is_finite() && gain >= MIN_USABLE_SENSOR_GAIN) {
        return Err(invalid(
            "measured_back_force_n",
            format!(
                "its stride mean is {:.1} N, but a load of {load_kg} kg weighs {:.1} N: the anchored model needs sensors that read the load's weight on average; check each sensor's zero, the area factor and the load's mass, or fit with back_model `thesis`",
                mean(measured),
                load_weight_n(load_kg)
            ),
        ));
    }
    let corrected: Vec<f64> = measured.iter().map(|v| v / gain).collect();
    let mut problem = Problem::new(f1, f2, &corrected, fs_hz);
    problem.centred = true;
    let mut r = problem.solve(bounds, options);
    anchor(&mut r.back_force_n, load_weight_n(load_kg));
    r.back_model = BackModel::Anchored;
    r.sensor_gain = Some(gain);
    Ok(r)
}

/// The starting points [`fit_with`] uses for `bounds` and `options` (a seeded Latin
/// hypercube in log space), exposed so that another implementation can start from the
/// same points (the benchmark's scipy comparison does).
pub fn start_points(bounds: &Bounds, options: &FitOptions) -> Vec<Coefficients> {
    let lo = bounds.lower.to_array().map(f64::ln);
    let hi = bounds.upper.to_array().map(f64::ln);
    latin_hypercube(&lo, &hi, options.starts.max(1), options.seed)
        .into_iter()
        .map(|t| Coefficients::from_array(t.map(f64::exp)))
        .collect()
}

mod nullable_coefficients {
    //! Serde for [`FitResult::standard_errors`](super::FitResult::standard_errors): `NaN`
    //! and infinities are written as `null` (serde_json does that for any non-finite `f64`)
    //! and `null` is read back as `NaN`.
    //!
    //! The standard errors' wire form: [`Coefficients`] with `null` for a coefficient
    //! that has none (NaN on a bound, infinite where not determined), by the names of
    //! [`COEFFICIENT_NAMES`], so the eight are declared once, in `model::back`.
    use std::collections::BTreeMap;

    use super::Coefficients;
    use crate::model::back::COEFFICIENT_NAMES;
    use serde::de::Error as _;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};
    use utoipa::openapi::schema::{ObjectBuilder, SchemaType, Type};

    pub fn serialize<S: Serializer>(c: &Coefficients, s: S) -> Result<S::Ok, S::Error> {
        c.serialize(s)
    }

    /// A missing or `null` coefficient is NaN; a name that is not a coefficient is an error.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Coefficients, D::Error> {
        let mut v = BTreeMap::<String, Option<f64>>::deserialize(d)?;
        let mut out = [f64::NAN; 8];
        for (slot, name) in out.iter_mut().zip(COEFFICIENT_NAMES) {
            if let Some(x) = v.remove(name).flatten() {
                *slot = x;
            }
        }
        match v.keys().next() {
            Some(k) => Err(D::Error::unknown_field(k, &COEFFICIENT_NAMES)),
            None => Ok(Coefficients::from_array(out)),
        }
    }

    /// The OpenAPI schema of this form: each coefficient a number or `null`.
    pub fn schema() -> utoipa::openapi::schema::Object {
        let nullable =
            || ObjectBuilder::new().schema_type(SchemaType::from_iter([Type::Number, Type::Null]));
        COEFFICIENT_NAMES
            .iter()
            .fold(
                ObjectBuilder::new().description(Some(
                    "Standard errors of the coefficients, same units; `null` for a coefficient on a bound or not determined.",
                )),
                |o, name| o.property(*name, nullable()).required(*name),
            )
            .build()
    }
}

#[cfg(test)]
mod tests {
    use super::test_support::{anchored_measurement, thesis_h1, walk_inputs};
    use super::*;
    use crate::model::back::{back_force, COEFFICIENT_NAMES};

    #[test]
    fn noise_free_fit_reproduces_the_back_force() {
        let (f1, f2) = walk_inputs(220);
        let truth = thesis_h1();
        let measured = back_force(&f1, &f2, &truth, 200.0).back_force_n;
        let res = fit(&f1, &f2, &measured, 200.0, &Bounds::default()).expect("valid input");
        assert!(res.r > 0.999, "r = {}", res.r);
        assert!(res.rmse_n < 0.01, "rmse = {} N", res.rmse_n);
        assert_eq!(res.peaks_measured, res.peaks_simulated);
        assert!(res.thesis_acceptance);
        // With these coefficients every time constant b/k (6-36 ms) exceeds the 5 ms
        // sample interval, so without noise the coefficients themselves are recovered.
        assert_recovered(&res.coefficients, &truth, 1e-6);
    }

    /// Each of the eight `fitted` coefficients within `rel` of `truth`'s, relative.
    fn assert_recovered(fitted: &Coefficients, truth: &Coefficients, rel: f64) {
        let (fitted, truth) = (fitted.to_array(), truth.to_array());
        for j in 0..8 {
            let off = (fitted[j] - truth[j]).abs() / truth[j];
            assert!(
                off < rel,
                "{}: true {} fitted {}",
                COEFFICIENT_NAMES[j],
                truth[j],
                fitted[j]
            );
        }
    }

    fn anchored_12kg() -> FitTarget {
        FitTarget {
            back_model: BackModel::Anchored,
            load_kg: 12.0,
        }
    }

    #[test]
    fn anchored_fit_of_sensors_reading_30_percent_low_recovers_the_coefficients_and_the_weight() {
        let (f1, f2) = walk_inputs(220);
        let measured = anchored_measurement(&f1, &f2, 0.7);
        let res = fit_back_model(
            &f1,
            &f2,
            &measured,
            200.0,
            &Bounds::default(),
            &anchored_12kg(),
            &FitOptions::default(),
        )
        .expect("valid input");
        assert_eq!(res.back_model, BackModel::Anchored);
        let gain = res.sensor_gain.expect("a load was given");
        assert!((gain - 0.7).abs() < 1e-12, "gain {gain}");
        // The mean of the anchored series is the load's weight, 12 · 9.80665 N.
        let m = mean(&res.back_force_n);
        assert!((m - 117.6798).abs() < 1e-6, "mean {m}");
        assert!(res.rmse_n < 0.01, "rmse = {} N", res.rmse_n);
        assert_recovered(&res.coefficients, &thesis_h1(), 1e-5);
    }

    #[test]
    fn a_cancelled_fit_stops_at_its_first_start_without_iterating() {
        let (f1, f2) = walk_inputs(100);
        let measured = back_force(&f1, &f2, &thesis_h1(), 200.0).back_force_n;
        let cancel = crate::model::cancel::Cancel::new();
        cancel.cancel();
        let opts = FitOptions {
            cancel: Some(cancel),
            ..FitOptions::default()
        };
        let r = fit_with(&f1, &f2, &measured, 200.0, &Bounds::default(), &opts).expect("valid");
        let first = start_points(&Bounds::default(), &opts)[0].to_array();
        for (got, start) in r.coefficients.to_array().iter().zip(first) {
            assert!(
                (got - start).abs() <= 1e-9 * start,
                "{got} is not the first start {start}"
            );
        }
        let full = fit_with(
            &f1,
            &f2,
            &measured,
            200.0,
            &Bounds::default(),
            &FitOptions::default(),
        )
        .expect("valid");
        assert_ne!(full.coefficients, r.coefficients);
    }

    #[test]
    fn thesis_target_gives_the_thesis_fit_plus_the_gain() {
        let (f1, f2) = walk_inputs(100);
        let measured = back_force(&f1, &f2, &thesis_h1(), 200.0).back_force_n;
        let opts = FitOptions {
            starts: 4,
            ..FitOptions::default()
        };
        let plain = fit_with(&f1, &f2, &measured, 200.0, &Bounds::default(), &opts).expect("valid");
        let target = FitTarget {
            back_model: BackModel::Thesis,
            load_kg: 12.0,
        };
        let via = fit_back_model(
            &f1,
            &f2,
            &measured,
            200.0,
            &Bounds::default(),
            &target,
            &opts,
        )
        .expect("valid");
        assert_eq!(via.coefficients, plain.coefficients);
        assert_eq!(via.back_force_n, plain.back_force_n);
        assert_eq!(via.back_model, BackModel::Thesis);
        assert_eq!(plain.sensor_gain, None);
        let expected = mean(&measured) / (12.0 * 9.80665);
        assert!((via.sensor_gain.expect("gain") - expected).abs() < 1e-12);
    }

    #[test]
    fn anchored_fit_refuses_sensors_that_read_no_load_and_a_bad_load() {
        let (f1, f2) = walk_inputs(40);
        let centred: Vec<f64> = {
            let m = anchored_measurement(&f1, &f2, 1.0);
            let mu = mean(&m);
            m.iter().map(|v| v - mu).collect()
        };
        let b = Bounds::default();
        let o = FitOptions::default();
        match fit_back_model(&f1, &f2, &centred, 200.0, &b, &anchored_12kg(), &o) {
            Err(FitError::Invalid { field, message }) => {
                assert_eq!(field, "measured_back_force_n");
                assert!(message.contains("area factor"), "{message}");
            }
            Ok(_) => panic!("fitted sensors with a zero mean"),
        }
        let bad = FitTarget {
            load_kg: 0.0,
            ..anchored_12kg()
        };
        let m = anchored_measurement(&f1, &f2, 1.0);
        match fit_back_model(&f1, &f2, &m, 200.0, &b, &bad, &o) {
            Err(FitError::Invalid { field, .. }) => assert_eq!(field, "load_kg"),
            Ok(_) => panic!("accepted a load of 0 kg"),
        }
    }

    #[test]
    fn default_bounds_are_the_thesis_range() {
        let b = Bounds::default();
        assert_eq!(
            (b.lower.ks1, b.upper.ks1, b.lower.ks2, b.upper.ks2),
            (10.0, 200.0, 10.0, 200.0)
        );
        assert_eq!(
            (b.lower.kh1, b.upper.kh1, b.lower.kh2, b.upper.kh2),
            (100.0, 800.0, 100.0, 800.0)
        );
        for (l, u) in [
            (b.lower.bs1, b.upper.bs1),
            (b.lower.bh1, b.upper.bh1),
            (b.lower.bs2, b.upper.bs2),
            (b.lower.bh2, b.upper.bh2),
        ] {
            assert_eq!((l, u), (0.01, 10.0));
        }
    }
}
