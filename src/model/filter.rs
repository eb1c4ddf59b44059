//! Zero-lag Butterworth low-pass filtering of marker trajectories (docs/model.md#kinematics).
//!
//! Owns the one filter the model uses before differentiating positions: a 2nd-order
//! Butterworth low-pass (bilinear transform with frequency prewarping), run forward and
//! then backward over the series, which gives a 4th-order, zero-phase response whose gain
//! is the square of the single pass's (`|H|²`: 0.5, i.e. −6 dB, at the cutoff).
//!
//! The cutoff is the **single pass's design frequency**. Winter's habit of raising it by
//! 1/0.802 so that the dual pass has its −3 dB point at the nominal frequency is available
//! as [`dual_pass_corrected_cutoff_hz`] but is never applied silently.
//!
//! Edges follow scipy's `filtfilt(padtype="odd")`: the series is extended at both ends by an
//! odd reflection about the end value, and each pass starts from the filter's steady state
//! for its first input (scipy's `lfilter_zi`), so a series that starts away from zero does
//! not produce a step transient. The padding is longer than scipy's default (`3·3 = 9`
//! samples): two cutoff periods (see [`pad_len`]), enough for the transient to die out.

use super::Vec2;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FilterError {
    #[error("filter cutoff {cutoff_hz} Hz must be below the Nyquist frequency {nyquist_hz} Hz; choose a lower filter_cutoff_hz")]
    CutoffAboveNyquist { cutoff_hz: f64, nyquist_hz: f64 },
    #[error("filter cutoff {0} Hz must be finite and non-negative (0 means no filtering); fix filter_cutoff_hz")]
    BadCutoff(f64),
    #[error("sample rate {0} Hz must be finite and positive; fix fs_hz")]
    BadSampleRate(f64),
}

/// Winter's dual-pass correction factor: a 2nd-order Butterworth run twice has its −3 dB
/// point at 0.802 of the single pass's design frequency.
pub const DUAL_PASS_FACTOR: f64 = 0.802;

/// The single-pass design cutoff (Hz) that makes the forward-backward filter's −3 dB point
/// fall at `desired_minus_3db_hz`: `desired / 0.802` (Winter, *Biomechanics and Motor
/// Control of Human Movement*, 4th ed., §3.4.4.3). Pass the result to
/// [`low_pass_zero_lag`] only when that is what you want; the model's default does not.
pub fn dual_pass_corrected_cutoff_hz(desired_minus_3db_hz: f64) -> f64 {
    desired_minus_3db_hz / DUAL_PASS_FACTOR
}

/// Coefficients of a 2nd-order Butterworth low-pass, `H(z) = (b0 + b1 z⁻¹ + b2 z⁻²) /
/// (1 + a1 z⁻¹ + a2 z⁻²)`, from the bilinear transform with prewarping so that
/// `|H| = 1/√2` exactly at `cutoff_hz`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    pub b: [f64; 3],
    /// `a[0]` is 1.
    pub a: [f64; 3],
}

impl Biquad {
    /// Design for `0 < cutoff_hz < fs_hz / 2` (checked by the caller).
    pub fn butterworth_low_pass(fs_hz: f64, cutoff_hz: f64) -> Biquad {
        // Prewarped analogue cutoff in units of 2·fs: K = tan(π fc / fs).
        let k = (std::f64::consts::PI * cutoff_hz / fs_hz).tan();
        let k2 = k * k;
        let sqrt2 = std::f64::consts::SQRT_2;
        let norm = 1.0 / (1.0 + sqrt2 * k + k2);
        let b0 = k2 * norm;
        Biquad {
            b: [b0, 2.0 * b0, b0],
            a: [1.0, 2.0 * (k2 - 1.0) * norm, (1.0 - sqrt2 * k + k2) * norm],
        }
    }

    /// Steady-state internal state (direct form II transposed) for a unit constant input,
    /// as scipy's `lfilter_zi`: with this state and input 1 the output is 1 from the start.
    fn unit_steady_state(&self) -> [f64; 2] {
        let [b0, b1, b2] = self.b;
        let [_, a1, a2] = self.a;
        // Steady output y = DC gain = (b0+b1+b2)/(1+a1+a2) = 1 for a low-pass; write it
        // generally so the state is right even with rounding in the coefficients.
        let y = (b0 + b1 + b2) / (1.0 + a1 + a2);
        let z1 = b2 - a2 * y;
        let z0 = b1 - a1 * y + z1;
        [z0, z1]
    }

    /// One causal pass (direct form II transposed) over `L` series side by side (lane `l`
    /// of each item is series `l`), each starting from state `steady · x[0]`. The lanes'
    /// recursions are independent, so they run in the time of about one: each step waits
    /// on the last step's output.
    fn run<const L: usize>(&self, x: &[[f64; L]]) -> Vec<[f64; L]> {
        let [b0, b1, b2] = self.b;
        let [_, a1, a2] = self.a;
        let zi = self.unit_steady_state();
        let x0 = x.first().copied().unwrap_or([0.0; L]);
        let (mut z0, mut z1) = (x0.map(|v| zi[0] * v), x0.map(|v| zi[1] * v));
        x.iter()
            .map(|xn| {
                let mut y = [0.0; L];
                for l in 0..L {
                    y[l] = b0 * xn[l] + z0[l];
                    z0[l] = b1 * xn[l] - a1 * y[l] + z1[l];
                    z1[l] = b2 * xn[l] - a2 * y[l];
                }
                y
            })
            .collect()
    }
}

/// Samples of odd-reflection padding at each end for a series of `n` samples:
/// `max(9, ⌈2·fs/fc⌉)` (scipy's default `3·(order+1)` or two cutoff periods, whichever is
/// longer; in one period the 2nd-order transient, time constant `√2/(2π fc)`, falls to about
/// 1%, in two to about 0.01%),
/// but never more than `n − 1` (a reflection needs that many samples beyond the end value).
pub fn pad_len(n: usize, fs_hz: f64, cutoff_hz: f64) -> usize {
    let period = (2.0 * fs_hz / cutoff_hz).ceil();
    let want = if period.is_finite() && period > 9.0 {
        period as usize
    } else {
        9
    };
    want.min(n.saturating_sub(1))
}

/// 4th-order zero-lag Butterworth low-pass (a 2nd-order filter forward and backward, the
/// cutoff being the single pass's design frequency; combined gain `|H(f)|²`, 0.5 at the
/// cutoff), ends padded by odd reflection about the end values (length [`pad_len`]) with
/// steady-state initial conditions, as scipy's `filtfilt(b, a, x, padtype="odd")`.
///
/// `cutoff_hz == 0` returns the input unchanged. Series of 0 or 1 samples are returned
/// unchanged (a constant is what any low-pass leaves of them); shorter series get a shorter
/// pad.
///
/// Errors: `fs_hz` not finite and positive; `cutoff_hz` negative or not finite; `cutoff_hz`
/// at or above the Nyquist frequency `fs_hz / 2`.
pub fn low_pass_zero_lag(x: &[f64], fs_hz: f64, cutoff_hz: f64) -> Result<Vec<f64>, FilterError> {
    check_arguments(fs_hz, cutoff_hz)?;
    if cutoff_hz == 0.0 || x.len() < 2 {
        return Ok(x.to_vec());
    }
    let lanes: Vec<[f64; 1]> = x.iter().map(|&v| [v]).collect();
    Ok(zero_lag(&lanes, fs_hz, cutoff_hz)
        .into_iter()
        .map(|[v]| v)
        .collect())
}

/// The errors of [`low_pass_zero_lag`].
fn check_arguments(fs_hz: f64, cutoff_hz: f64) -> Result<(), FilterError> {
    if !(fs_hz.is_finite() && fs_hz > 0.0) {
        return Err(FilterError::BadSampleRate(fs_hz));
    }
    if !(cutoff_hz.is_finite() && cutoff_hz >= 0.0) {
        return Err(FilterError::BadCutoff(cutoff_hz));
    }
    let nyquist_hz = fs_hz / 2.0;
    if cutoff_hz >= nyquist_hz {
        return Err(FilterError::CutoffAboveNyquist {
            cutoff_hz,
            nyquist_hz,
        });
    }
    Ok(())
}

/// [`low_pass_zero_lag`] of `L` series of equal length at once (lane `l` of each item is
/// series `l`), each filtered exactly as alone: the three axes of an accelerometer in the
/// time of about one.
pub fn low_pass_zero_lag_lanes<const L: usize>(
    x: &[[f64; L]],
    fs_hz: f64,
    cutoff_hz: f64,
) -> Result<Vec<[f64; L]>, FilterError> {
    check_arguments(fs_hz, cutoff_hz)?;
    if cutoff_hz == 0.0 || x.len() < 2 {
        return Ok(x.to_vec());
    }
    Ok(zero_lag(x, fs_hz, cutoff_hz))
}

/// The forward-backward pass over padded lanes, for checked arguments and two samples or more.
fn zero_lag<const L: usize>(x: &[[f64; L]], fs_hz: f64, cutoff_hz: f64) -> Vec<[f64; L]> {
    let filter = Biquad::butterworth_low_pass(fs_hz, cutoff_hz);
    let pad = pad_len(x.len(), fs_hz, cutoff_hz);
    let extended = odd_extend(x, pad);
    let forward = filter.run(&extended);
    let mut backward: Vec<[f64; L]> = forward.into_iter().rev().collect();
    backward = filter.run(&backward);
    backward.reverse();
    backward[pad..pad + x.len()].to_vec()
}

/// [`low_pass_zero_lag`] of one period of a periodic series: three copies side by side are
/// filtered and the middle one kept, so the ends wrap instead of being padded.
pub fn low_pass_periodic(x: &[f64], fs_hz: f64, cutoff_hz: f64) -> Result<Vec<f64>, FilterError> {
    let n = x.len();
    let tiled: Vec<f64> = x.iter().chain(x).chain(x).copied().collect();
    let y = low_pass_zero_lag(&tiled, fs_hz, cutoff_hz)?;
    Ok(y[n..2 * n].to_vec())
}

/// Filter each coordinate of a point trajectory with [`low_pass_zero_lag`] (both at once,
/// [`low_pass_zero_lag_lanes`]).
pub fn filter_points(
    points: &[Vec2],
    fs_hz: f64,
    cutoff_hz: f64,
) -> Result<Vec<Vec2>, FilterError> {
    let lanes: Vec<[f64; 2]> = points.iter().map(|p| [p.x, p.y]).collect();
    let low = low_pass_zero_lag_lanes(&lanes, fs_hz, cutoff_hz)?;
    Ok(low.into_iter().map(|[y, z]| Vec2::new(y, z)).collect())
}

/// `[2x₀ − x_pad … 2x₀ − x₁, x…, 2x_{n−1} − x_{n−2} … 2x_{n−1} − x_{n−1−pad}]`
/// (scipy's `odd_ext`). Requires `pad < x.len()`.
fn odd_extend<const L: usize>(x: &[[f64; L]], pad: usize) -> Vec<[f64; L]> {
    let n = x.len();
    let (first, last) = (x[0], x[n - 1]);
    let reflect = |about: [f64; L], v: [f64; L]| std::array::from_fn(|l| 2.0 * about[l] - v[l]);
    let mut out = Vec::with_capacity(n + 2 * pad);
    out.extend((1..=pad).rev().map(|i| reflect(first, x[i])));
    out.extend_from_slice(x);
    out.extend((1..=pad).map(|i| reflect(last, x[n - 1 - i])));
    out
}

#[cfg(test)]
mod periodic_tests {
    use super::*;

    #[test]
    fn lanes_are_each_filtered_as_alone() {
        // Three different series, the second constant-offset and the third short-period,
        // and a series too short for the full pad.
        for n in [2usize, 7, 1500] {
            let series: [Vec<f64>; 3] = [
                (0..n).map(|i| (i as f64 * 0.05).sin()).collect(),
                (0..n).map(|i| 9.8 + 0.3 * (i as f64 * 0.4).cos()).collect(),
                (0..n).map(|i| if i % 7 < 3 { 1.0 } else { -2.0 }).collect(),
            ];
            let lanes: Vec<[f64; 3]> = (0..n)
                .map(|i| [series[0][i], series[1][i], series[2][i]])
                .collect();
            let together = low_pass_zero_lag_lanes(&lanes, 100.0, 0.5).unwrap();
            for (l, one) in series.iter().enumerate() {
                let alone = low_pass_zero_lag(one, 100.0, 0.5).unwrap();
                let lane: Vec<f64> = together.iter().map(|v| v[l]).collect();
                assert_eq!(lane, alone, "lane {l} of {n}");
            }
        }
        assert_eq!(
            low_pass_zero_lag_lanes(&[[1.0, 2.0]; 4], 100.0, 60.0),
            Err(FilterError::CutoffAboveNyquist {
                cutoff_hz: 60.0,
                nyquist_hz: 50.0
            })
        );
    }

    #[test]
    fn a_periodic_sinusoid_below_the_cutoff_passes_with_its_ends_intact() {
        // 2 Hz over exactly one period of 1 s at 200 Hz, cutoff 10 Hz: zero-lag gain of a
        // 2nd-order Butterworth twice = 1 / (1 + (f/fc)^4) with prewarping ≈ 0.9984.
        let fs = 200.0;
        let x: Vec<f64> = (0..200)
            .map(|i| (2.0 * std::f64::consts::PI * 2.0 * i as f64 / fs).sin())
            .collect();
        let y = low_pass_periodic(&x, fs, 10.0).unwrap();
        let wc = (std::f64::consts::PI * 10.0 / fs).tan();
        let w = (std::f64::consts::PI * 2.0 / fs).tan();
        let gain = 1.0 / (1.0 + (w / wc).powi(4));
        for (a, b) in x.iter().zip(&y) {
            assert!((a * gain - b).abs() < 1e-6, "{a} {b}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    fn sine(n: usize, fs: f64, f: f64, phase: f64) -> Vec<f64> {
        (0..n)
            .map(|i| (2.0 * PI * f * i as f64 / fs + phase).sin())
            .collect()
    }

    /// Amplitude of a sinusoid of frequency `f` in `x` by projection over the middle half
    /// (away from the padded ends).
    fn amplitude(x: &[f64], fs: f64, f: f64) -> f64 {
        let (lo, hi) = (x.len() / 4, 3 * x.len() / 4);
        let (mut s, mut c) = (0.0, 0.0);
        for (i, v) in x.iter().enumerate().take(hi).skip(lo) {
            let w = 2.0 * PI * f * i as f64 / fs;
            s += v * w.sin();
            c += v * w.cos();
        }
        2.0 * (s * s + c * c).sqrt() / (hi - lo) as f64
    }

    #[test]
    fn a_constant_passes_unchanged_including_the_ends() {
        let x = vec![3.25; 200];
        let y = low_pass_zero_lag(&x, 100.0, 6.0).unwrap();
        for v in y {
            assert_relative_eq!(v, 3.25, epsilon = 1e-12);
        }
    }

    #[test]
    fn a_straight_line_passes_almost_unchanged_thanks_to_odd_padding() {
        // Odd reflection continues a ramp as a ramp, so only the start-up transient of a
        // ramp (the state is the steady state of a constant) is left, decayed over the pad:
        // 0.1% of the per-sample step at most at the ends, nothing in the interior.
        let x: Vec<f64> = (0..150).map(|i| 0.5 + 0.01 * i as f64).collect();
        let y = low_pass_zero_lag(&x, 100.0, 6.0).unwrap();
        for (i, (a, b)) in x.iter().zip(&y).enumerate() {
            assert!((a - b).abs() < 1e-5, "sample {i}: {a} vs {b}");
            if (50..100).contains(&i) {
                assert_relative_eq!(a, b, epsilon = 1e-8);
            }
        }
    }

    #[test]
    fn a_sinusoid_far_below_the_cutoff_keeps_its_amplitude() {
        // 0.5 Hz at fs 100, fc 10: |H|² ≈ 1 − (0.05)^4 ≈ 1.
        let x = sine(2000, 100.0, 0.5, 0.3);
        let y = low_pass_zero_lag(&x, 100.0, 10.0).unwrap();
        assert_relative_eq!(amplitude(&y, 100.0, 0.5), 1.0, epsilon = 1e-3);
    }

    #[test]
    fn at_the_cutoff_the_dual_pass_gain_is_one_half() {
        // Prewarping puts |H| = 1/√2 exactly at fc for a single pass; two passes give 0.5.
        // 4 Hz at 100 Hz: exactly 25 samples per period, so projection over whole periods.
        let x = sine(4000, 100.0, 4.0, 0.0);
        let y = low_pass_zero_lag(&x, 100.0, 4.0).unwrap();
        assert_relative_eq!(amplitude(&y, 100.0, 4.0), 0.5, epsilon = 2e-3);
    }

    #[test]
    fn the_filter_adds_no_phase_lag() {
        let x = sine(1000, 100.0, 3.0, 0.7);
        let y = low_pass_zero_lag(&x, 100.0, 6.0).unwrap();
        let xcorr = |lag: i64| -> f64 {
            (100..900)
                .map(|i| x[i] * y[(i as i64 + lag) as usize])
                .sum()
        };
        let best = (-10..=10)
            .max_by(|a, b| xcorr(*a).total_cmp(&xcorr(*b)))
            .unwrap();
        assert_eq!(best, 0);
        // And pointwise in the interior the output is the input times the real gain
        // |H(3 Hz)|² (no phase), computed from the design formula independently.
        let w = (PI * 3.0 / 100.0).tan() / (PI * 6.0 / 100.0).tan();
        let gain = 1.0 / (1.0 + w.powi(4));
        for i in 100..900 {
            assert_relative_eq!(y[i], gain * x[i], epsilon = 1e-6);
        }
    }

    /// scipy 1.x `filtfilt(b, a, x, padtype="odd", padlen=50)` with `butter(2, 10/(100/2))`
    /// on the vector of `tests/fixtures/filter/make_reference.py` (an independent
    /// implementation; the script prints these numbers).
    #[test]
    fn matches_scipy_filtfilt_on_a_fixed_vector() {
        let reference = include_str!("../../tests/fixtures/filter/reference.txt");
        let mut lines = reference.lines().filter(|l| !l.starts_with('#'));
        let parse = |l: &str| -> Vec<f64> {
            l.split_whitespace()
                .map(|v| v.parse().expect("fixture holds numbers"))
                .collect()
        };
        let x = parse(lines.next().expect("input line"));
        let want = parse(lines.next().expect("output line"));
        assert_eq!(
            pad_len(x.len(), 100.0, 4.0),
            50,
            "the script assumes this pad"
        );
        let got = low_pass_zero_lag(&x, 100.0, 4.0).unwrap();
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(&want) {
            assert_relative_eq!(g, w, epsilon = 1e-10);
        }
    }

    #[test]
    fn zero_cutoff_means_no_filtering() {
        let x = vec![1.0, -2.0, 5.0, 0.5];
        assert_eq!(low_pass_zero_lag(&x, 100.0, 0.0).unwrap(), x);
    }

    #[test]
    fn a_cutoff_at_or_above_nyquist_is_an_error_naming_the_field() {
        let e = low_pass_zero_lag(&[1.0, 2.0], 100.0, 50.0).unwrap_err();
        assert_eq!(
            e,
            FilterError::CutoffAboveNyquist {
                cutoff_hz: 50.0,
                nyquist_hz: 50.0
            }
        );
        assert!(e.to_string().contains("filter_cutoff_hz"));
        assert!(matches!(
            low_pass_zero_lag(&[1.0], 100.0, -1.0),
            Err(FilterError::BadCutoff(_))
        ));
        assert!(matches!(
            low_pass_zero_lag(&[1.0], 0.0, 1.0),
            Err(FilterError::BadSampleRate(_))
        ));
    }

    #[test]
    fn very_short_series_are_handled() {
        assert!(low_pass_zero_lag(&[], 100.0, 6.0).unwrap().is_empty());
        assert_eq!(low_pass_zero_lag(&[2.0], 100.0, 6.0).unwrap(), vec![2.0]);
        let y = low_pass_zero_lag(&[1.0, 1.0, 1.0], 100.0, 6.0).unwrap();
        for v in y {
            assert_relative_eq!(v, 1.0, epsilon = 1e-12);
        }
        // A 4-sample ramp gets a 3-sample pad, too short for the start-up transient to die
        // out: the output is smoothed but stays within the input's range.
        let y = low_pass_zero_lag(&[0.0, 1.0, 2.0, 3.0], 100.0, 6.0).unwrap();
        assert_eq!(y.len(), 4);
        for (i, v) in y.iter().enumerate() {
            assert!((0.0..=3.0).contains(v), "sample {i}: {v}");
        }
    }

    #[test]
    fn the_dual_pass_helper_divides_by_0_802() {
        assert_relative_eq!(dual_pass_corrected_cutoff_hz(4.0), 4.0 / 0.802);
    }
}
