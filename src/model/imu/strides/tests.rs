//! The stride finder on synthetic signals: its sums, the autocorrelation, the peaks and
//! the segmentation of a wandering pace.

use super::*;
use std::f64::consts::PI;

#[test]
fn dot_is_the_sum_of_products_whatever_the_length() {
    for n in 0..11 {
        let a: Vec<f64> = (0..n).map(|i| i as f64 + 1.0).collect();
        let b: Vec<f64> = (0..n).map(|i| 2.0 - i as f64).collect();
        // Σ (i+1)(2−i) for i < n, summed in integers (exact).
        let want: i64 = (0..n as i64).map(|i| (i + 1) * (2 - i)).sum();
        assert_eq!(dot(&a, &b), want as f64, "n = {n}");
    }
    assert_eq!(dot(&[1.0, 2.0, 3.0], &[1.0]), 1.0, "the common length");
}

/// A walk-like vertical acceleration: two rises per stride of frequency `f`, the two
/// halves a little unequal (left and right), with a pace that wanders by ±3 %.
fn walk(f: f64, fs: f64, seconds: f64, wander: f64) -> Vec<f64> {
    let mut phase = 0.0;
    (0..(fs * seconds) as usize)
        .map(|i| {
            let t = i as f64 / fs;
            let fi = f * (1.0 + wander * (2.0 * PI * t / 23.0).sin());
            phase += 2.0 * PI * fi / fs;
            (2.0 * phase).sin() + 0.25 * (phase + 0.4).sin() + 0.1 * (3.0 * phase).cos()
        })
        .collect()
}

#[test]
fn span_dot_is_the_template_times_the_resampled_span() {
    // x = i² sampled at fractional places: linear interpolation between squares, summed
    // in order by hand below, for several template lengths.
    let x: Vec<f64> = (0..40).map(|i| (i * i) as f64).collect();
    for points in [1usize, 4, 7, 10, 13] {
        let template: Vec<f64> = (0..points).map(|k| 1.0 + 0.5 * k as f64).collect();
        let (start, end) = (2.25, 31.5);
        let step = (end - start) / points as f64;
        let (mut want, mut bound) = (0.0, 0.0);
        for (k, t) in template.iter().enumerate() {
            let at = start + step * k as f64;
            let i = at.floor();
            let f = at - i;
            want += t * ((i * i) * (1.0 - f) + ((i + 1.0) * (i + 1.0)) * f);
            // The fixed-point place of point k is off by under (k + 1)·2⁻³² of a sample,
            // and x's slope is below 2·40 here.
            bound += t.abs() * 80.0 * (k + 1) as f64 / FRACTION;
        }
        let got = span_dot(&x, start, end, &template);
        assert!(
            (got - want).abs() <= bound + 1e-12 * want.abs(),
            "{points} points: {got} vs {want}"
        );
        // Shifted by a tenth of a sample, the sum is far outside that bound: the test sees
        // the places, not only the template.
        let off = span_dot(&x, start + 0.1, end + 0.1, &template);
        assert!((off - want).abs() > 100.0 * bound, "{points} points");
    }
}

#[test]
fn a_span_past_the_end_is_scored_on_the_clamped_samples() {
    // The fixed-point places serve spans inside `x`; one reaching past its last sample
    // (or starting before the first) is the clamped interpolation at each point.
    let x: Vec<f64> = (0..40).map(|i| (i * i) as f64).collect();
    let template = [1.0, -2.0, 0.5, 3.0];
    for (start, end) in [(30.0, 50.0), (-3.0, 10.0), (2.25, 31.5)] {
        let step = (end - start) / 4.0;
        let want: f64 = (0..4)
            .map(|k| template[k] * sample(&x, start + step * k as f64))
            .sum();
        let got = span_dot(&x, start, end, &template);
        assert!(
            (got - want).abs() <= 1e-9 * want.abs().max(1.0),
            "{start}..{end}: {got} vs {want}"
        );
    }
}

#[test]
fn the_climb_stops_at_the_peak_and_stays_in_its_window() {
    // One peak at 3: found from either side, and from the coarse step's best.
    let score = |d: i64| -((d - 3) * (d - 3)) as f64;
    for from in [-1, 0, 3, 5, 7] {
        assert_eq!(climb(score, from, -1, 7), (3, 0.0), "from {from}");
    }
    // A peak beyond the window: the climb ends at the window's edge.
    assert_eq!(climb(score, 0, -2, 2).0, 2);
    // Already at the top: no move.
    let flat = |_: i64| 1.0;
    assert_eq!(climb(flat, 4, 0, 8), (4, 1.0));
}

#[test]
fn the_autocorrelation_of_a_sine_is_its_cosine() {
    let fs = 100.0;
    let x: Vec<f64> = (0..10_000)
        .map(|i| (2.0 * PI * 2.0 * i as f64 / fs).sin())
        .collect();
    let a = autocorrelation(&x, 60);
    assert!((a[0] - 1.0).abs() < 1e-9);
    for lag in [10usize, 25, 50] {
        let expected = (2.0 * PI * 2.0 * lag as f64 / fs).cos();
        assert!(
            (a[lag] - expected).abs() < 2e-3,
            "lag {lag}: {} vs {expected}",
            a[lag]
        );
    }
}

#[test]
fn the_stride_is_the_second_peak_not_the_step() {
    for f in [0.55, 0.8, 1.0, 1.4] {
        let fs = 100.0;
        let r = regularity(&walk(f, fs, 120.0, 0.0), fs).unwrap();
        let stride_hz = fs / r.stride_lag;
        assert!(
            (stride_hz - f).abs() / f < 0.005,
            "{f} Hz: found {stride_hz}"
        );
        assert!((r.step_lag * 2.0 - r.stride_lag).abs() < 1.0, "{r:?}");
        // Unequal halves: the stride repeats better than the step.
        assert!(r.stride > r.step && r.stride > 0.95, "{r:?}");
    }
}

#[test]
fn the_half_rate_search_finds_the_full_rate_peaks() {
    // The half-rate search then the full rate near twice its lags: the same peaks, lags
    // and heights, as the search over every lag at the full rate, for walks of several
    // paces at several rates, with uneven halves and a wandering pace.
    for fs in [50.0, 100.0, 200.0] {
        for f in [0.55, 0.8, 1.0, 1.4] {
            for wander in [0.0, 0.03] {
                let av = walk(f, fs, 90.0, wander);
                let got = regularity(&av, fs).unwrap();
                let want = peaks(&Centred::of(&av), fs).unwrap();
                assert_eq!(got, want, "{f} Hz at {fs} Hz, wander {wander}");
            }
        }
    }
    // Below 50 Hz it is the search over every lag.
    let av = walk(0.8, 30.0, 90.0, 0.0);
    assert_eq!(
        regularity(&av, 30.0).unwrap(),
        peaks(&Centred::of(&av), 30.0).unwrap()
    );
}

#[test]
fn segmentation_follows_a_wandering_pace() {
    let (f, fs) = (0.8, 100.0);
    let av = walk(f, fs, 60.0, 0.03);
    let r = regularity(&av, fs).unwrap();
    let starts = segment(&av, r.stride_lag);
    let strides = starts.len() - 1;
    // 60 s at a mean of 0.8 Hz: 48 strides, less the part of one at the end.
    assert!((46..=48).contains(&strides), "{strides} strides");
    let template = mean_stride(&av, &starts, 100);
    for w in starts.windows(2) {
        let one = resample_span(&av, w[0], w[1], 100);
        let err = one
            .iter()
            .zip(&template)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            / 100.0;
        assert!(
            err.sqrt() < 0.08,
            "a stride strays from the mean by {} (RMS)",
            err.sqrt()
        );
    }
}
