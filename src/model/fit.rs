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

use nalgebra::{SMatrix, SVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::back::{
    anchor, load_weight_n, mean, model_inputs, periodic4_with_derivative, BackModel,
    Coefficients, COEFFICIENT_NAMES,
};
use super::stats::{count_peaks_periodic, pearson};

/// Box bounds on the coefficients; the default is the thesis's search range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
    super::filter::low_pass_periodic(measured, fs_hz, MEASURED_SMOOTHING_HZ).unwrap_or_else(|_| measured.to_vec())
}

/// The outcome of one fit, as the `/fit` endpoint and a trial's result report it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitResult {
    /// Fitted coefficients (N/m, N·s/m).
    pub coefficients: Coefficients,
    /// One standard error per coefficient, same units; `NaN` (JSON `null`) for a
    /// coefficient on a bound, infinite (JSON `null`) where not determined at all.
    #[serde(with = "nullable_coefficients")]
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
    /// The simulated back force at the fitted coefficients, N.
    pub back_force_n: Vec<f64>,
    /// Names of the coefficients that ended on a bound (their standard error is `NaN`).
    #[serde(default)]
    pub at_bound: Vec<String>,
    /// The back model fitted (docs/model.md#weight-anchor); results stored before the field existed were thesis fits.
    #[serde(default = "BackModel::thesis")]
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
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Number of starting points (a Latin hypercube in log space inside the bounds).
    pub starts: usize,
    /// Seed of the starting points: equal seeds give equal fits.
    pub seed: u64,
    /// Levenberg–Marquardt iterations per start.
    pub max_iterations: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            starts: 16,
            seed: 0x686f_7273_6562_6163, // "horsebac"
            max_iterations: 100,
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

fn invalid(field: impl Into<String>, message: impl Into<String>) -> FitError {
    FitError::Invalid {
        field: field.into(),
        message: message.into(),
    }
}

#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(a < b)` also rejects NaN
fn validate(
    f1: &[f64],
    f2: &[f64],
    measured: &[f64],
    fs_hz: f64,
    bounds: &Bounds,
) -> Result<(), FitError> {
    if !(fs_hz.is_finite() && fs_hz > 0.0) {
        return Err(invalid(
            "fs_hz",
            format!("must be a positive number of Hz, is {fs_hz}"),
        ));
    }
    let n = f1.len();
    if n < MIN_SAMPLES {
        return Err(invalid(
            "shoulder_jrf_n",
            format!("needs at least {MIN_SAMPLES} samples of one stride, has {n}"),
        ));
    }
    for (name, series) in [("hip_jrf_n", f2), ("measured_back_force_n", measured)] {
        if series.len() != n {
            return Err(invalid(
                name,
                format!(
                    "must have the same length as shoulder_jrf_n ({n}), has {}",
                    series.len()
                ),
            ));
        }
    }
    for (name, series) in [
        ("shoulder_jrf_n", f1),
        ("hip_jrf_n", f2),
        ("measured_back_force_n", measured),
    ] {
        if let Some(i) = series.iter().position(|v| !v.is_finite()) {
            return Err(invalid(
                name,
                format!(
                    "sample {i} is {}, every sample must be a finite number of N",
                    series[i]
                ),
            ));
        }
    }
    let (mmin, mmax) = measured
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if mmin == mmax {
        return Err(invalid(
            "measured_back_force_n",
            "is constant over the stride; a fit needs a varying measured force",
        ));
    }
    let lower = bounds.lower.to_array();
    let upper = bounds.upper.to_array();
    for i in 0..8 {
        let name = COEFFICIENT_NAMES[i];
        let (l, u) = (lower[i], upper[i]);
        if !(l.is_finite() && l > 0.0) {
            return Err(invalid(
                format!("bounds.lower.{name}"),
                format!("must be positive and finite (the fit works in log space), is {l}"),
            ));
        }
        if !u.is_finite() {
            return Err(invalid(
                format!("bounds.upper.{name}"),
                format!("must be finite, is {u}"),
            ));
        }
        if !(l < u) {
            return Err(invalid(
                format!("bounds.upper.{name}"),
                format!("must be above bounds.lower.{name} ({l}), is {u}"),
            ));
        }
    }
    Ok(())
}

/// `count` points of a Latin hypercube in the box `[lo, hi]` (log parameters): every
/// coordinate takes each of `count` equal strata once, at a random place inside it.
fn latin_hypercube(lo: &[f64; 8], hi: &[f64; 8], count: usize, seed: u64) -> Vec<[f64; 8]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut points = vec![[0.0; 8]; count];
    for d in 0..8 {
        let mut strata: Vec<usize> = (0..count).collect();
        // Fisher–Yates with the seeded generator (portable across rand versions).
        for i in (1..count).rev() {
            strata.swap(i, rng.random_range(0..=i));
        }
        for (point, s) in points.iter_mut().zip(strata) {
            let u = (s as f64 + rng.random::<f64>()) / count as f64;
            point[d] = lo[d] + u * (hi[d] - lo[d]);
        }
    }
    points
}

type Mat8 = SMatrix<f64, 8, 8>;
type Vec8 = SVector<f64, 8>;

/// One fit's data and work buffers.
struct Problem<'a> {
    /// The four spring-damper inputs: fore pattern, hind pattern, fore offset, hind offset.
    inputs: [Vec<f64>; 4],
    measured: &'a [f64],
    fs_hz: f64,
    /// The anchored objective: residual and Jacobian columns centred (module docs).
    centred: bool,
    /// Per spring-damper: `x`, `dx/d ln k`, `dx/d ln b`.
    x: [[Vec<f64>; 3]; 4],
    residual: Vec<f64>,
    /// `n × 8`, column-major: `jac[j*n + i] = ∂r_i/∂θ_j`.
    jac: Vec<f64>,
    /// The accepted point's `residual` and `jac` while a trial point is evaluated.
    saved_residual: Vec<f64>,
    saved_jac: Vec<f64>,
}

impl<'a> Problem<'a> {
    fn new(f1: &[f64], f2: &[f64], measured: &'a [f64], fs_hz: f64) -> Self {
        let n = measured.len();
        let buf = || [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        Problem {
            inputs: model_inputs(f1, f2),
            measured,
            fs_hz,
            centred: false,
            x: [buf(), buf(), buf(), buf()],
            residual: vec![0.0; n],
            jac: vec![0.0; 8 * n],
            saved_residual: vec![0.0; n],
            saved_jac: vec![0.0; 8 * n],
        }
    }

    /// The fit from every start of `options` inside `bounds`: the lowest SSE, reported.
    fn solve(&mut self, bounds: &Bounds, options: &FitOptions) -> FitResult {
        let lo = bounds.lower.to_array().map(f64::ln);
        let hi = bounds.upper.to_array().map(f64::ln);
        let mut best: Option<(f64, [f64; 8])> = None;
        for start in latin_hypercube(&lo, &hi, options.starts.max(1), options.seed) {
            let (theta, sse) = self.levenberg_marquardt(start, &lo, &hi, options.max_iterations);
            if best.is_none_or(|(b, _)| sse < b) {
                best = Some((sse, theta));
            }
        }
        let (_, theta) = best.expect("at least one start ran");
        self.report(theta, &lo, &hi)
    }

    /// Exchange the current and the saved residual and Jacobian (no copying).
    fn swap_saved(&mut self) {
        std::mem::swap(&mut self.residual, &mut self.saved_residual);
        std::mem::swap(&mut self.jac, &mut self.saved_jac);
    }

    fn n(&self) -> usize {
        self.measured.len()
    }

    /// Residuals `back − measured` and their Jacobian at log parameters `theta`;
    /// returns the SSE.
    fn evaluate(&mut self, theta: &[f64; 8]) -> f64 {
        let n = self.n();
        let params = std::array::from_fn(|s| (theta[2 * s].exp(), theta[2 * s + 1].exp()));
        periodic4_with_derivative(&self.inputs, params, self.fs_hz, &mut self.x);
        let [u1, u2, o1, o2] = &self.x;
        let (jac_cols, _) = self.jac.split_at_mut(8 * n);
        let mut sse = 0.0;
        for i in 0..n {
            let (a, b) = (u1[0][i], u2[0][i]);
            let (xf, xh) = (a.abs(), b.abs());
            let sigma = sign(xf - xh);
            let back = o1[0][i] + o2[0][i] + (xf - xh).abs();
            let r = back - self.measured[i];
            self.residual[i] = r;
            sse += r * r;
            let sf = sigma * sign(a);
            let sh = -sigma * sign(b);
            jac_cols[i] = sf * u1[1][i];
            jac_cols[n + i] = sf * u1[2][i];
            jac_cols[2 * n + i] = sh * u2[1][i];
            jac_cols[3 * n + i] = sh * u2[2][i];
            jac_cols[4 * n + i] = o1[1][i];
            jac_cols[5 * n + i] = o1[2][i];
            jac_cols[6 * n + i] = o2[1][i];
            jac_cols[7 * n + i] = o2[2][i];
        }
        if self.centred {
            sse = centre(&mut self.residual);
            for col in jac_cols.chunks_exact_mut(n) {
                centre(col);
            }
        }
        sse
    }

    /// `JᵀJ` and `Jᵀr` of the last [`Problem::evaluate`].
    fn normal_equations(&self) -> (Mat8, Vec8) {
        let n = self.n();
        let col = |j: usize| &self.jac[j * n..(j + 1) * n];
        let mut a = Mat8::zeros();
        let mut g = Vec8::zeros();
        for j in 0..8 {
            let cj = col(j);
            g[j] = dot(cj, &self.residual);
            for k in 0..=j {
                let v = dot(cj, col(k));
                a[(j, k)] = v;
                a[(k, j)] = v;
            }
        }
        (a, g)
    }

    /// One projected Levenberg–Marquardt run from `start`; the final log parameters
    /// and their SSE.
    fn levenberg_marquardt(
        &mut self,
        start: [f64; 8],
        lo: &[f64; 8],
        hi: &[f64; 8],
        max_iterations: usize,
    ) -> ([f64; 8], f64) {
        let mut theta = clamp(start, lo, hi);
        let mut sse = self.evaluate(&theta);
        let (mut a, mut g) = self.normal_equations();
        let mut lambda = 1e-3;
        let mut nu = 2.0;
        for _ in 0..max_iterations {
            let free = free_mask(&theta, &g, lo, hi);
            let grad_norm = (0..8)
                .filter(|&j| free[j])
                .fold(0.0f64, |m, j| m.max(g[j].abs()));
            if grad_norm <= 1e-12 * sse.max(1e-300) {
                break;
            }
            let Some(delta) = damped_step(&a, &g, &free, lambda) else {
                lambda *= nu;
                nu *= 2.0;
                continue;
            };
            let trial = clamp(std::array::from_fn(|j| theta[j] + delta[j]), lo, hi);
            let step = Vec8::from_fn(|j, _| trial[j] - theta[j]);
            if step.amax() < 1e-12 {
                break;
            }
            // Reduction the linear model predicts for the clipped step.
            let predicted = -(2.0 * g.dot(&step) + step.dot(&(a * step)));
            self.swap_saved();
            let trial_sse = self.evaluate(&trial);
            if trial_sse < sse {
                let rho = if predicted > 0.0 {
                    (sse - trial_sse) / predicted
                } else {
                    1.0
                };
                let gain = sse - trial_sse;
                // Converged: the gain is negligible against the SSE, or (with a model
                // that predicts well, in the linear tail of a large-residual problem)
                // below 1e-6 of the residual variance, where the remaining change of
                // the parameters is about 1e-3 of a standard error.
                let variance = sse / (self.n() as f64 - 8.0).max(1.0);
                let converged = gain <= 1e-12 * sse || (rho > 0.25 && gain <= 1e-6 * variance);
                theta = trial;
                sse = trial_sse;
                if converged {
                    break;
                }
                (a, g) = self.normal_equations();
                lambda *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                nu = 2.0;
            } else {
                self.swap_saved();
                lambda *= nu;
                nu *= 2.0;
                if lambda > 1e16 {
                    break;
                }
            }
        }
        (theta, sse)
    }

    /// Everything [`FitResult`] reports, at log parameters `theta`.
    fn report(&mut self, theta: [f64; 8], lo: &[f64; 8], hi: &[f64; 8]) -> FitResult {
        let sse = self.evaluate(&theta);
        let n = self.n();
        let p_hat = theta.map(f64::exp);
        let mut simulated: Vec<f64> = self
            .residual
            .iter()
            .zip(self.measured)
            .map(|(r, m)| r + m)
            .collect();
        if self.centred {
            // `r + target` is the back force anchored at mean(target), the load's weight
            // up to rounding ([`fit_back_model`] anchors it exactly).
            anchor(&mut simulated, mean(self.measured));
        }
        let on_bound: [bool; 8] = std::array::from_fn(|j| {
            let tol = 1e-9 * (hi[j] - lo[j]);
            theta[j] - lo[j] <= tol || hi[j] - theta[j] <= tol
        });
        let free_count = on_bound.iter().filter(|b| !**b).count();
        let s2 = sse / (n - free_count) as f64;
        let (a, _) = self.normal_equations();
        let var_log = conditional_variances(&a, &on_bound);
        let se: [f64; 8] = std::array::from_fn(|j| {
            if on_bound[j] {
                f64::NAN
            } else {
                p_hat[j] * (s2 * var_log[j]).sqrt()
            }
        });
        let (r, p_value) = pearson(self.measured, &simulated).unwrap_or((0.0, 1.0));
        // The thesis compared peaks and limits by eye on its plots; on raw samples, sensor
        // noise makes dozens of 5%-prominence "peaks" and biases the extremes outward. So
        // both series are smoothed alike (zero-lag, periodic) before peaks and limits are
        // compared: like with like, at the resolution of the walk's pattern.
        let smoothed = smooth_for_acceptance(self.measured, self.fs_hz);
        let smoothed_sim = smooth_for_acceptance(&simulated, self.fs_hz);
        let (mmin, mmax) = min_max(&smoothed);
        let (smin, smax) = min_max(&smoothed_sim);
        let peaks_measured = count_peaks_periodic(&smoothed, 0.05);
        let peaks_simulated = count_peaks_periodic(&smoothed_sim, 0.05);
        FitResult {
            coefficients: Coefficients::from_array(p_hat),
            standard_errors: Coefficients::from_array(se),
            r,
            p_value,
            rmse_n: (sse / n as f64).sqrt(),
            peak_error_n: (smax - mmax).abs(),
            sse_n2: sse,
            peaks_measured,
            peaks_simulated,
            thesis_acceptance: peaks_measured == peaks_simulated
                && (smax - mmax).abs() <= ACCEPTANCE_TOLERANCE_N
                && (smin - mmin).abs() <= ACCEPTANCE_TOLERANCE_N,
            back_force_n: simulated,
            at_bound: (0..8)
                .filter(|&j| on_bound[j])
                .map(|j| COEFFICIENT_NAMES[j].to_string())
                .collect(),
            back_model: BackModel::Thesis,
            sensor_gain: None,
        }
    }
}

/// Subtract the mean from `v` in place; returns the centred sum of squares.
fn centre(v: &mut [f64]) -> f64 {
    let m = mean(v);
    let mut ss = 0.0;
    for x in v.iter_mut() {
        *x -= m;
        ss += *x * *x;
    }
    ss
}

/// `+1` for positive, `−1` for negative, `+1` at zero (one side of the kink).
fn sign(v: f64) -> f64 {
    if v < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// Dot product with four partial sums (lets the compiler use SIMD lanes).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

fn clamp(theta: [f64; 8], lo: &[f64; 8], hi: &[f64; 8]) -> [f64; 8] {
    std::array::from_fn(|j| theta[j].clamp(lo[j], hi[j]))
}

fn min_max(x: &[f64]) -> (f64, f64) {
    x.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        })
}

/// The parameters free to move: not on a bound with the descent direction `−g` pointing
/// out of the box.
fn free_mask(theta: &[f64; 8], g: &Vec8, lo: &[f64; 8], hi: &[f64; 8]) -> [bool; 8] {
    std::array::from_fn(|j| {
        let at_lo = theta[j] <= lo[j] && g[j] > 0.0;
        let at_hi = theta[j] >= hi[j] && g[j] < 0.0;
        !(at_lo || at_hi)
    })
}

/// Solve `(A + λ·diag A) δ = −g` for the free parameters (the held ones get `δ = 0`).
fn damped_step(a: &Mat8, g: &Vec8, free: &[bool; 8], lambda: f64) -> Option<Vec8> {
    let scale = a.diagonal().max().max(1e-300);
    let mut m = *a;
    let mut rhs = -g;
    for j in 0..8 {
        m[(j, j)] += lambda * a[(j, j)].max(1e-12 * scale);
        if !free[j] {
            for k in 0..8 {
                m[(j, k)] = 0.0;
                m[(k, j)] = 0.0;
            }
            m[(j, j)] = 1.0;
            rhs[j] = 0.0;
        }
    }
    m.cholesky().map(|c| c.solve(&rhs))
}

/// Diagonal of `(JᵀJ)⁻¹` over the parameters not on a bound (the held ones get 0),
/// by the SVD of the correlation-scaled matrix; a direction with no curvature gives ∞.
fn conditional_variances(a: &Mat8, held: &[bool; 8]) -> [f64; 8] {
    let free: Vec<usize> = (0..8).filter(|&j| !held[j]).collect();
    let m = free.len();
    let mut out = [0.0; 8];
    if m == 0 {
        return out;
    }
    let d: Vec<f64> = free.iter().map(|&j| a[(j, j)].sqrt()).collect();
    let scaled = nalgebra::DMatrix::from_fn(m, m, |i, k| {
        let den = d[i] * d[k];
        if den > 0.0 {
            a[(free[i], free[k])] / den
        } else {
            0.0
        }
    });
    let svd = scaled.svd(false, true);
    let v_t = svd.v_t.expect("v_t was requested");
    let smax = svd.singular_values.max();
    for (i, &j) in free.iter().enumerate() {
        let mut var = 0.0;
        for k in 0..m {
            let s = svd.singular_values[k];
            let v = v_t[(k, i)];
            if s <= 1e-14 * smax {
                if v.abs() > 1e-8 {
                    var = f64::INFINITY;
                }
            } else {
                var += v * v / s;
            }
        }
        out[j] = if d[i] > 0.0 {
            var / (d[i] * d[i])
        } else {
            f64::INFINITY
        };
    }
    out
}

/// Serde for [`FitResult::standard_errors`]: `NaN` and infinities are written as `null`
/// (serde_json does that for any non-finite `f64`) and `null` is read back as `NaN`.
mod nullable_coefficients {
    use super::Coefficients;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(c: &Coefficients, s: S) -> Result<S::Ok, S::Error> {
        c.serialize(s)
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Nullable {
        ks1: Option<f64>,
        bs1: Option<f64>,
        kh1: Option<f64>,
        bh1: Option<f64>,
        ks2: Option<f64>,
        bs2: Option<f64>,
        kh2: Option<f64>,
        bh2: Option<f64>,
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Coefficients, D::Error> {
        let v = Nullable::deserialize(d)?;
        let f = |x: Option<f64>| x.unwrap_or(f64::NAN);
        Ok(Coefficients {
            ks1: f(v.ks1),
            bs1: f(v.bs1),
            kh1: f(v.kh1),
            bh1: f(v.bh1),
            ks2: f(v.ks2),
            bs2: f(v.bs2),
            kh2: f(v.kh2),
            bh2: f(v.bh2),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::back::back_force;

    /// Realistic one-stride inputs (see [`crate::synth::idealised_walk_forces`]).
    pub(crate) fn walk_inputs(n: usize) -> (Vec<f64>, Vec<f64>) {
        crate::synth::idealised_walk_forces(n)
    }

    /// Thesis Table 3, thoroughbred H1.
    pub(crate) fn thesis_h1() -> Coefficients {
        crate::model::reference::THESIS_HORSES[0].coefficients
    }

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
        let fitted = res.coefficients.to_array();
        let t = truth.to_array();
        for j in 0..8 {
            let rel = (fitted[j] - t[j]).abs() / t[j];
            assert!(
                rel < 1e-6,
                "{}: true {} fitted {}",
                COEFFICIENT_NAMES[j],
                t[j],
                fitted[j]
            );
        }
    }

    #[test]
    fn normal_equations_jacobian_matches_finite_differences_of_the_sse() {
        let (f1, f2) = walk_inputs(64);
        let measured = back_force(&f1, &f2, &thesis_h1(), 200.0).back_force_n;
        let measured: Vec<f64> = measured
            .iter()
            .enumerate()
            .map(|(i, v)| v + (i as f64).sin())
            .collect();
        let mut p = Problem::new(&f1, &f2, &measured, 200.0);
        let theta = [4.5, -0.5, 5.6, 1.2, 3.3, 0.1, 5.0, 2.0];
        p.evaluate(&theta);
        let (_, g) = p.normal_equations();
        for j in 0..8 {
            let eps = 1e-6;
            let mut tp = theta;
            tp[j] += eps;
            let mut tm = theta;
            tm[j] -= eps;
            let num = (p.evaluate(&tp) - p.evaluate(&tm)) / (2.0 * eps);
            // d SSE / dθ = 2 Jᵀr
            assert!(
                (2.0 * g[j] - num).abs() <= 1e-5 * num.abs().max(1.0),
                "θ{j}: {} vs {num}",
                2.0 * g[j]
            );
        }
    }

    /// Anchored back force of thesis H1 under 12 kg, as sensors with `gain` would read it.
    fn anchored_measurement(f1: &[f64], f2: &[f64], gain: f64) -> Vec<f64> {
        let bf = crate::model::back::model_back_force(
            f1,
            f2,
            &thesis_h1(),
            200.0,
            BackModel::Anchored,
            12.0,
        );
        bf.back_force_n.iter().map(|v| v * gain).collect()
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
        let (fitted, truth) = (res.coefficients.to_array(), thesis_h1().to_array());
        for j in 0..8 {
            let rel = (fitted[j] - truth[j]).abs() / truth[j];
            assert!(rel < 1e-5, "{}: true {} fitted {}", COEFFICIENT_NAMES[j], truth[j], fitted[j]);
        }
    }

    #[test]
    fn thesis_target_gives_the_thesis_fit_plus_the_gain() {
        let (f1, f2) = walk_inputs(100);
        let measured = back_force(&f1, &f2, &thesis_h1(), 200.0).back_force_n;
        let opts = FitOptions { starts: 4, ..FitOptions::default() };
        let plain = fit_with(&f1, &f2, &measured, 200.0, &Bounds::default(), &opts).expect("valid");
        let target = FitTarget { back_model: BackModel::Thesis, load_kg: 12.0 };
        let via = fit_back_model(&f1, &f2, &measured, 200.0, &Bounds::default(), &target, &opts)
            .expect("valid");
        assert_eq!(via.coefficients, plain.coefficients);
        assert_eq!(via.back_force_n, plain.back_force_n);
        assert_eq!(via.back_model, BackModel::Thesis);
        assert_eq!(plain.sensor_gain, None);
        let expected = mean(&measured) / (12.0 * 9.80665);
        assert!((via.sensor_gain.expect("gain") - expected).abs() < 1e-12);
    }

    #[test]
    fn centred_jacobian_matches_finite_differences_of_the_centred_sse() {
        let (f1, f2) = walk_inputs(64);
        let measured: Vec<f64> = anchored_measurement(&f1, &f2, 1.0)
            .iter()
            .enumerate()
            .map(|(i, v)| v + (i as f64).sin())
            .collect();
        let mut p = Problem::new(&f1, &f2, &measured, 200.0);
        p.centred = true;
        let theta = [4.5, -0.5, 5.6, 1.2, 3.3, 0.1, 5.0, 2.0];
        p.evaluate(&theta);
        let (_, g) = p.normal_equations();
        for j in 0..8 {
            let eps = 1e-6;
            let (mut tp, mut tm) = (theta, theta);
            tp[j] += eps;
            tm[j] -= eps;
            let num = (p.evaluate(&tp) - p.evaluate(&tm)) / (2.0 * eps);
            assert!(
                (2.0 * g[j] - num).abs() <= 1e-5 * num.abs().max(1.0),
                "θ{j}: {} vs {num}",
                2.0 * g[j]
            );
        }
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
        let bad = FitTarget { load_kg: 0.0, ..anchored_12kg() };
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

    #[test]
    fn invalid_inputs_name_the_field() {
        let (f1, f2) = walk_inputs(40);
        let m = back_force(&f1, &f2, &thesis_h1(), 200.0).back_force_n;
        let field = |r: Result<FitResult, FitError>| match r {
            Err(FitError::Invalid { field, .. }) => field,
            Ok(_) => panic!("accepted bad input"),
        };
        let b = Bounds::default();
        assert_eq!(field(fit(&f1, &f2[..39], &m, 200.0, &b)), "hip_jrf_n");
        assert_eq!(
            field(fit(&f1, &f2, &m[..39], 200.0, &b)),
            "measured_back_force_n"
        );
        assert_eq!(
            field(fit(&f1[..10], &f2[..10], &m[..10], 200.0, &b)),
            "shoulder_jrf_n"
        );
        assert_eq!(field(fit(&f1, &f2, &m, 0.0, &b)), "fs_hz");
        assert_eq!(field(fit(&f1, &f2, &m, f64::NAN, &b)), "fs_hz");
        let mut bad = f2.clone();
        bad[3] = f64::INFINITY;
        assert_eq!(field(fit(&f1, &bad, &m, 200.0, &b)), "hip_jrf_n");
        assert_eq!(
            field(fit(&f1, &f2, &[5.0; 40], 200.0, &b)),
            "measured_back_force_n"
        );
        let mut bb = b;
        bb.lower.kh2 = 0.0;
        assert_eq!(field(fit(&f1, &f2, &m, 200.0, &bb)), "bounds.lower.kh2");
        let mut bb = b;
        bb.upper.bs1 = 0.005;
        assert_eq!(field(fit(&f1, &f2, &m, 200.0, &bb)), "bounds.upper.bs1");
    }

    #[test]
    fn latin_hypercube_fills_every_stratum_once_and_is_seeded() {
        let lo = [0.0; 8];
        let hi = [1.0; 8];
        let pts = latin_hypercube(&lo, &hi, 16, 7);
        assert_eq!(pts, latin_hypercube(&lo, &hi, 16, 7));
        assert_ne!(pts, latin_hypercube(&lo, &hi, 16, 8));
        for d in 0..8 {
            let mut strata: Vec<usize> = pts.iter().map(|p| (p[d] * 16.0) as usize).collect();
            strata.sort();
            assert_eq!(strata, (0..16).collect::<Vec<_>>());
        }
    }

    #[test]
    fn a_coefficient_on_its_bound_is_reported_without_standard_error() {
        // Truth below the lower bound of ks1: the fit must stop at the bound.
        let (f1, f2) = walk_inputs(100);
        let mut truth = thesis_h1();
        truth.ks2 = 20.0;
        let measured = back_force(&f1, &f2, &truth, 200.0).back_force_n;
        let mut b = Bounds::default();
        b.lower.ks2 = 40.0;
        let res = fit(&f1, &f2, &measured, 200.0, &b).expect("valid");
        assert_eq!(res.coefficients.ks2, 40.0);
        assert!(
            res.at_bound.contains(&"ks2".to_string()),
            "{:?}",
            res.at_bound
        );
        assert!(res.standard_errors.ks2.is_nan());
        let json = serde_json::to_string(&res).expect("serialises");
        assert!(json.contains("\"ks2\":null"), "{json}");
        let back: FitResult = serde_json::from_str(&json).expect("reads back");
        assert!(back.standard_errors.ks2.is_nan());
    }
}
