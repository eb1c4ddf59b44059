//! Statistics for comparing series: Pearson `r` with its two-sided p-value, RMSE, peak
//! counting on periodic series (docs/model.md#fitting, #profile-metrics).

use statrs::distribution::{ContinuousCDF, StudentsT};

/// Pearson correlation `r` of `x` and `y` and its two-sided p-value under the null
/// hypothesis of no correlation (Student's t with n − 2 degrees of freedom):
///
/// ```text
/// r = Σ(x−x̄)(y−ȳ) / √(Σ(x−x̄)² Σ(y−ȳ)²),  t = r·√((n−2)/(1−r²)),  p = 2·sf(|t|)
/// ```
///
/// The survival function keeps tiny p-values precise (no `1 − cdf`). `|r| = 1` gives
/// `p = 0`. `None` when the lengths differ, `n < 3`, a value is not finite, or either
/// series has zero variance.
pub fn pearson(x: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    let n = x.len();
    if n != y.len() || n < 3 || x.iter().chain(y).any(|v| !v.is_finite()) {
        return None;
    }
    let nf = n as f64;
    let mx = x.iter().sum::<f64>() / nf;
    let my = y.iter().sum::<f64>() / nf;
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        let (dx, dy) = (a - mx, b - my);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    if sxx <= 0.0 || syy <= 0.0 {
        return None;
    }
    let r = (sxy / (sxx.sqrt() * syy.sqrt())).clamp(-1.0, 1.0);
    let dof = nf - 2.0;
    // 1 − r² as (1 − |r|)(1 + |r|) keeps digits when |r| is close to 1.
    let one_minus_r2 = (1.0 - r.abs()) * (1.0 + r.abs());
    if one_minus_r2 <= 0.0 {
        return Some((r, 0.0));
    }
    let t = r.abs() * (dof / one_minus_r2).sqrt();
    let dist = StudentsT::new(0.0, 1.0, dof).expect("dof = n − 2 ≥ 1 is a valid t distribution");
    Some((r, (2.0 * dist.sf(t)).min(1.0)))
}

/// Root mean square of `a − b` over the common length (same unit as the inputs);
/// `NaN` for empty input.
pub fn rmse(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let sse: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    (sse / n as f64).sqrt()
}

/// Number of local maxima of a periodic series whose prominence is at least
/// `min_prominence_frac` of the series' range (docs/model.md#profile-metrics uses 0.05).
///
/// The series wraps (`x[N] = x[0]`). A run of equal values (a flat top, also one that
/// wraps) higher than both neighbours is one peak. Prominence is topographic: the peak's
/// height above the higher of the two lowest points met walking left and right until a
/// strictly higher sample (a peak of equal height does not stop the walk); a peak with
/// nothing higher on the circle has prominence `max − min`. A constant series, an empty
/// one, or one with a non-finite value has 0 peaks.
pub fn count_peaks_periodic(x: &[f64], min_prominence_frac: f64) -> usize {
    if x.iter().any(|v| !v.is_finite()) {
        return 0;
    }
    let runs = circular_runs(x);
    let m = runs.len();
    if m < 2 {
        return 0;
    }
    let (lo, hi) = runs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    let threshold = min_prominence_frac * (hi - lo);
    let at = |j: usize| runs[j % m];
    (0..m)
        .filter(|&j| at(j) > at(j + m - 1) && at(j) > at(j + 1))
        .filter(|&j| {
            let peak = at(j);
            let walk_min = |step: &dyn Fn(usize) -> usize| {
                let mut lowest = peak;
                for s in 1..m {
                    let v = at(step(s));
                    if v > peak {
                        break;
                    }
                    lowest = lowest.min(v);
                }
                lowest
            };
            let left = walk_min(&|s| j + m - s);
            let right = walk_min(&|s| j + s);
            peak - left.max(right) >= threshold
        })
        .count()
}

/// The values of a periodic series with runs of equal values merged, also across the
/// wrap (the first and last run are one run); neighbours differ. One value for a constant
/// series, none for an empty one.
fn circular_runs(x: &[f64]) -> Vec<f64> {
    let mut runs: Vec<f64> = Vec::with_capacity(x.len());
    for &v in x {
        if runs.last() != Some(&v) {
            runs.push(v);
        }
    }
    if runs.len() > 1 && runs.first() == runs.last() {
        runs.pop();
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn pearson_of_perfectly_linear_series_is_one_with_p_zero() {
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        let y: Vec<f64> = x.iter().map(|v| 3.0 * v - 7.0).collect();
        let (r, p) = pearson(&x, &y).expect("non-degenerate");
        assert_relative_eq!(r, 1.0, epsilon = 1e-15);
        assert!(p < 1e-20, "p = {p}"); // 0 up to the rounding of r
        let yneg: Vec<f64> = x.iter().map(|v| -0.5 * v).collect();
        let (r, p) = pearson(&x, &yneg).expect("non-degenerate");
        assert_relative_eq!(r, -1.0, epsilon = 1e-15);
        assert!(p < 1e-20, "p = {p}"); // 0 up to the rounding of r
    }

    #[test]
    fn pearson_by_hand_and_from_a_t_table() {
        // x = [1,2,3,4,5], y = [2,1,4,3,5]: x̄ = 3, ȳ = 3, Σdxdy = 8, Σdx² = Σdy² = 10,
        // r = 0.8. t = 0.8·√(3/0.36) = 2.3094, dof 3. Two-sided p: the t table gives
        // t(0.05, 3) = 3.182 and t(0.10, 3) = 2.353, so 0.10 < p < 0.20 just above 0.10;
        // exactly, for 3 dof 2·sf(t) = 1 − (2/π)(atan(u) + u/(1+u²)), u = t/√3.
        let (r, p) = pearson(&[1.0, 2.0, 3.0, 4.0, 5.0], &[2.0, 1.0, 4.0, 3.0, 5.0]).expect("ok");
        assert_relative_eq!(r, 0.8, epsilon = 1e-14);
        let t: f64 = 0.8 * (3.0f64 / 0.36).sqrt();
        let u = t / 3.0f64.sqrt();
        let exact = 1.0 - 2.0 / std::f64::consts::PI * (u.atan() + u / (1.0 + u * u));
        assert_relative_eq!(p, exact, max_relative = 1e-10);
        assert!(p > 0.10 && p < 0.11, "p = {p}");
    }

    #[test]
    fn pearson_with_one_dof_is_the_cauchy_tail() {
        // n = 3, dof 1: 2·sf(|t|) = 1 − (2/π)·atan(|t|).
        // x = [0,1,2], y = [0,2,1]: Σdxdy = 1, Σdx² = Σdy² = 2 → r = 0.5,
        // t = 0.5·√(1/0.75) = 1/√3 → p = 1 − (2/π)(π/6) = 2/3.
        let (r, p) = pearson(&[0.0, 1.0, 2.0], &[0.0, 2.0, 1.0]).expect("ok");
        assert_relative_eq!(r, 0.5, epsilon = 1e-15);
        assert_relative_eq!(p, 2.0 / 3.0, max_relative = 1e-12);
    }

    #[test]
    fn pearson_matches_scipy_on_a_strong_correlation_with_a_tiny_p_value() {
        // scipy 1.17.1 `scipy.stats.pearsonr(x, y)` (run independently in a venv):
        // x = [i for i in range(50)], y = [i + 5*sin(i) for i in range(50)].
        let x: Vec<f64> = (0..50).map(|i| i as f64).collect();
        let y: Vec<f64> = (0..50).map(|i| i as f64 + 5.0 * (i as f64).sin()).collect();
        let (r, p) = pearson(&x, &y).expect("ok");
        assert_relative_eq!(r, SCIPY_R, max_relative = 1e-12);
        assert_relative_eq!(p, SCIPY_P, max_relative = 1e-8);
    }
    const SCIPY_R: f64 = 0.9702758838237793;
    const SCIPY_P: f64 = 3.1252695622262645e-31;

    #[test]
    fn pearson_is_none_for_degenerate_input() {
        assert_eq!(pearson(&[1.0, 2.0], &[3.0, 4.0]), None);
        assert_eq!(pearson(&[1.0, 1.0, 1.0], &[3.0, 4.0, 5.0]), None);
        assert_eq!(pearson(&[1.0, 2.0, 3.0], &[3.0, 4.0]), None);
        assert_eq!(pearson(&[1.0, f64::NAN, 3.0], &[3.0, 4.0, 5.0]), None);
    }

    #[test]
    fn peaks_count_prominent_maxima_only() {
        // Range 10: peaks 10 (prominence 10) and 5 (prominence 5).
        assert_eq!(count_peaks_periodic(&[0.0, 10.0, 0.0, 5.0, 0.0], 0.05), 2);
        assert_eq!(count_peaks_periodic(&[0.0, 10.0, 0.0, 5.0, 0.0], 0.6), 1);
        // Ripple on a hump: 10 has prominence 10 − 9.8 = 0.2 < 0.05·10.1; 10.1 counts.
        assert_eq!(
            count_peaks_periodic(&[0.0, 10.0, 9.8, 10.1, 0.0, 0.0], 0.05),
            1
        );
        // The same ripple at 1.0 (prominence 1.0 ≥ 0.505) counts.
        assert_eq!(
            count_peaks_periodic(&[0.0, 10.0, 9.0, 10.1, 0.0, 0.0], 0.05),
            2
        );
    }

    #[test]
    fn peaks_wrap_around_the_stride() {
        // Sample 0 is a peak because its left neighbour is the last sample.
        assert_eq!(count_peaks_periodic(&[5.0, 0.0, 0.0, 10.0, 0.0], 0.05), 2);
        // A periodic ramp has one peak (at the drop).
        assert_eq!(count_peaks_periodic(&[0.0, 1.0, 2.0, 3.0, 4.0], 0.05), 1);
    }

    #[test]
    fn flat_tops_count_once_also_across_the_wrap() {
        assert_eq!(
            count_peaks_periodic(&[0.0, 3.0, 3.0, 3.0, 0.0, 0.0], 0.05),
            1
        );
        // Plateau of 3 over samples 6, 0, 1, and a peak of 1 (prominence 1 ≥ 0.15).
        assert_eq!(
            count_peaks_periodic(&[3.0, 3.0, 0.0, 0.0, 1.0, 0.0, 3.0], 0.05),
            2
        );
        // A flat shoulder is not a peak: 0, 2, 2, 4, 0 has one peak.
        assert_eq!(count_peaks_periodic(&[0.0, 2.0, 2.0, 4.0, 0.0], 0.05), 1);
    }

    #[test]
    fn equal_highest_peaks_both_count() {
        assert_eq!(count_peaks_periodic(&[0.0, 7.0, 1.0, 7.0], 0.05), 2);
        // A peak of equal height does not stop the walk (as in scipy's
        // peak_prominences): across the shallow dip of 9 each 10 reaches the other and
        // goes on to the 0, so both have prominence 10, not 1.
        assert_eq!(count_peaks_periodic(&[0.0, 10.0, 9.0, 10.0], 0.2), 2);
    }

    #[test]
    fn no_peaks_in_constant_empty_or_non_finite_series() {
        assert_eq!(count_peaks_periodic(&[2.0; 10], 0.05), 0);
        assert_eq!(count_peaks_periodic(&[], 0.05), 0);
        assert_eq!(count_peaks_periodic(&[0.0, f64::NAN, 1.0], 0.05), 0);
    }

    #[test]
    fn peaks_of_a_sampled_double_hump() {
        // Two humps per period with a dip between them, then a flat zero swing.
        let x: Vec<f64> = (0..200)
            .map(|i| {
                let t = i as f64 / 200.0 * std::f64::consts::TAU;
                // s(1.5 − s²), s = max(sin t, 0): maxima 1/√2 at t = π/4, 3π/4, dip 0.5.
                t.sin().max(0.0) * (1.0 + 0.5 * (2.0 * t).cos())
            })
            .collect();
        assert_eq!(count_peaks_periodic(&x, 0.05), 2);
    }

    #[test]
    fn rmse_by_hand() {
        assert_relative_eq!(
            rmse(&[1.0, 2.0, 3.0], &[1.0, 4.0, 0.0]),
            (13.0f64 / 3.0).sqrt()
        );
    }
}
