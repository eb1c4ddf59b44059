//! What a fit reports at its optimum (docs/model.md#fitting): the coefficients with their
//! standard errors (`cov = s²·(JᵀJ)⁻¹` over the coefficients not on a bound), `r` and its
//! p-value, the RMSE, and the thesis's acceptance on series smoothed alike.

use super::problem::{Mat8, Problem};
use super::{smooth_for_acceptance, FitResult, ACCEPTANCE_TOLERANCE_N};
use crate::model::back::{anchor, mean, BackModel, Coefficients, COEFFICIENT_NAMES};
use crate::model::stats::{count_peaks_periodic, pearson};

impl Problem<'_> {
    /// Everything [`FitResult`] reports, at log parameters `theta`.
    pub(super) fn report(&mut self, theta: [f64; 8], lo: &[f64; 8], hi: &[f64; 8]) -> FitResult {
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

fn min_max(x: &[f64]) -> (f64, f64) {
    x.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        })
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

#[cfg(test)]
mod tests {
    use super::super::test_support::{thesis_h1, walk_inputs};
    use super::super::{fit, Bounds};
    use super::*;
    use crate::model::back::back_force;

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
