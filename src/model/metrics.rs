//! Profile metrics that therapists compare (docs/model.md#profile-metrics): peak, minimum, mean, range,
//! dynamic load factor, stride time and frequency, peak count, the 101-point
//! normalisation of a stride, and the GRF symmetry index.

use serde::{Deserialize, Serialize};

use super::stats::count_peaks_periodic;
use super::G_M_S2;

/// The prominence threshold for counting peaks: 5% of the series' range (docs/model.md#profile-metrics).
pub const PEAK_PROMINENCE_FRACTION: f64 = 0.05;

/// Metrics of one stride of a back-force profile (N unless named otherwise).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ProfileMetrics {
    pub peak_n: f64,
    pub min_n: f64,
    pub mean_n: f64,
    /// Peak-to-trough range, N.
    pub range_n: f64,
    /// `peak / (load_kg · g)`; `None` when no load is known.
    pub dynamic_load_factor: Option<f64>,
    pub load_kg: Option<f64>,
    pub stride_time_s: f64,
    pub stride_frequency_hz: f64,
    /// Local maxima of the periodic series with a prominence of at least 5% of its range.
    pub peaks: usize,
}

/// Metrics of a stride `series` (one value per sample, periodic) lasting `stride_time_s`
/// under a load of `load_kg`. `None` for an empty or non-finite series or a non-positive
/// stride time.
pub fn profile_metrics(
    series: &[f64],
    stride_time_s: f64,
    load_kg: Option<f64>,
) -> Option<ProfileMetrics> {
    if series.is_empty() || series.iter().any(|v| !v.is_finite()) || !(stride_time_s > 0.0) {
        return None;
    }
    let peak_n = series.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min_n = series.iter().copied().fold(f64::INFINITY, f64::min);
    let mean_n = series.iter().sum::<f64>() / series.len() as f64;
    let load_kg = load_kg.filter(|l| l.is_finite() && *l > 0.0);
    Some(ProfileMetrics {
        peak_n,
        min_n,
        mean_n,
        range_n: peak_n - min_n,
        dynamic_load_factor: load_kg.map(|l| peak_n / (l * G_M_S2)),
        load_kg,
        stride_time_s,
        stride_frequency_hz: 1.0 / stride_time_s,
        peaks: count_peaks_periodic(series, PEAK_PROMINENCE_FRACTION),
    })
}

/// Time-normalise one periodic stride of `N` samples (sample `n` at phase `n / N`) to
/// 101 points at 0, 1, …, 100 % by linear interpolation; the 100 % point equals the 0 %
/// point because the stride repeats.
pub fn normalise_101(series: &[f64]) -> Vec<f64> {
    resample_periodic(series, 101)
}

/// Resample one periodic stride to `points` values spanning 0..=100 % of the stride.
pub fn resample_periodic(series: &[f64], points: usize) -> Vec<f64> {
    let n = series.len();
    if n == 0 || points == 0 {
        return Vec::new();
    }
    if points == 1 {
        return vec![series[0]];
    }
    (0..points)
        .map(|i| {
            let pos = i as f64 / (points - 1) as f64 * n as f64;
            let lo = pos.floor();
            let frac = pos - lo;
            let a = series[(lo as usize) % n];
            let b = series[(lo as usize + 1) % n];
            a + frac * (b - a)
        })
        .collect()
}

/// The phase of each of `n` stride samples, % (0 ≤ phase < 100).
pub fn phase_pct(n: usize) -> Vec<f64> {
    (0..n).map(|i| 100.0 * i as f64 / n as f64).collect()
}

/// GRF symmetry index `SI = |L − R| / (0.5 (L + R)) · 100 %` of peak vertical GRF
/// (docs/model.md#profile-metrics); sound horses are below 5%. `None` unless both peaks are positive.
pub fn symmetry_index_pct(left: f64, right: f64) -> Option<f64> {
    if !(left > 0.0 && right > 0.0 && left.is_finite() && right.is_finite()) {
        return None;
    }
    Some((left - right).abs() / (0.5 * (left + right)) * 100.0)
}

/// The predicted peak force for a rider of `rider_mass_kg` (N): `DLF · m_r · g`. This
/// assumes that the back responds linearly in the load (docs/model.md#rider-scaling); say so wherever it
/// is shown ([`LINEAR_SCALING_ASSUMPTION`]).
pub fn rider_peak_force_n(dynamic_load_factor: f64, rider_mass_kg: f64) -> f64 {
    dynamic_load_factor * rider_mass_kg * G_M_S2
}

/// The sentence that goes with every force scaled to a rider.
pub const LINEAR_SCALING_ASSUMPTION: &str = "Forces for a rider are the measured or modelled \
dynamic load factor times the rider's weight; this assumes that the horse's back responds \
linearly to the load, which has not been verified beyond the 12 kg test load.";

/// Added for a horse measured with a phone on the saddle (docs/model.md#field-measurement):
/// its force is `m·(g + a_v)` of the saddle's own motion.
pub const PHONE_RIDER_ASSUMPTION: &str = "For a horse measured with a phone on the saddle, the force is the rider's mass times the saddle's measured up-and-down acceleration plus gravity: it assumes that the rider moves with the saddle.";

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn metrics_of_a_two_hump_stride() {
        // 100 samples of 100 + 20 cos(4πn/N): two humps, peak 120, min 80, mean 100.
        let n = 100;
        let s: Vec<f64> = (0..n)
            .map(|i| 100.0 + 20.0 * (4.0 * std::f64::consts::PI * i as f64 / n as f64).cos())
            .collect();
        let m = profile_metrics(&s, 1.25, Some(12.0)).unwrap();
        assert_relative_eq!(m.peak_n, 120.0, epsilon = 1e-9);
        assert_relative_eq!(m.min_n, 80.0, epsilon = 1e-9);
        assert_relative_eq!(m.mean_n, 100.0, epsilon = 1e-9);
        assert_relative_eq!(m.range_n, 40.0, epsilon = 1e-9);
        assert_relative_eq!(
            m.dynamic_load_factor.unwrap(),
            120.0 / (12.0 * 9.81),
            epsilon = 1e-12
        );
        assert_relative_eq!(m.stride_frequency_hz, 0.8, epsilon = 1e-12);
        assert_eq!(m.peaks, 2);
    }

    #[test]
    fn metrics_refuse_an_empty_or_broken_series() {
        assert!(profile_metrics(&[], 1.0, None).is_none());
        assert!(profile_metrics(&[1.0, f64::NAN], 1.0, None).is_none());
        assert!(profile_metrics(&[1.0, 2.0], 0.0, None).is_none());
        assert!(profile_metrics(&[1.0, 2.0], 1.0, None)
            .unwrap()
            .dynamic_load_factor
            .is_none());
    }

    #[test]
    fn normalisation_to_101_points_interpolates_and_wraps() {
        // 4 samples at phases 0, 25, 50, 75 %: 1% steps interpolate; 100% = 0%.
        let p = normalise_101(&[0.0, 4.0, 8.0, 4.0]);
        assert_eq!(p.len(), 101);
        assert_relative_eq!(p[0], 0.0);
        assert_relative_eq!(p[25], 4.0);
        assert_relative_eq!(p[10], 1.6, epsilon = 1e-12);
        assert_relative_eq!(p[50], 8.0);
        assert_relative_eq!(p[90], 1.6, epsilon = 1e-12);
        assert_relative_eq!(p[100], 0.0);
    }

    #[test]
    fn symmetry_index_matches_its_definition() {
        // L = 105, R = 95: |10| / 100 · 100 = 10 %.
        assert_relative_eq!(
            symmetry_index_pct(105.0, 95.0).unwrap(),
            10.0,
            epsilon = 1e-12
        );
        assert_relative_eq!(symmetry_index_pct(100.0, 100.0).unwrap(), 0.0);
        assert!(symmetry_index_pct(0.0, 100.0).is_none());
    }

    #[test]
    fn rider_force_is_the_load_factor_times_the_riders_weight() {
        assert_relative_eq!(
            rider_peak_force_n(1.2, 50.0),
            1.2 * 50.0 * 9.81,
            epsilon = 1e-12
        );
    }
}
