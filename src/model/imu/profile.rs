//! The stride-averaged back-force profile under a rigid load, from the vertical acceleration
//! (docs/model.md#field-measurement): `F = m_load · (g + a_v)`.
//!
//! Over a whole stride the load's vertical velocity returns to where it was, so the stride
//! mean of `a_v` is zero; each stride's small residual mean (noise, the filter's ends) is
//! taken off, which makes each stride's mean force its weight exactly (the weight anchor,
//! docs/model.md#weight-anchor).

use std::f64::consts::PI;

use super::strides::resample_span;
use crate::model::back::{load_weight_n, mean};

/// Points of one stride (phase 0, 1 %, …, 99 %); the 101-point profile repeats the first.
pub const STRIDE_POINTS: usize = 100;
/// Harmonics summed for the harmonic ratio.
pub const HARMONICS: usize = 20;

/// Each stride of `av` between `starts`, resampled to [`STRIDE_POINTS`], less its mean.
pub fn strides(av: &[f64], starts: &[f64]) -> Vec<Vec<f64>> {
    starts
        .windows(2)
        .map(|w| {
            let s = resample_span(av, w[0], w[1], STRIDE_POINTS);
            let m = mean(&s);
            s.into_iter().map(|v| v - m).collect()
        })
        .collect()
}

/// The force under `load_kg` for one stride's vertical acceleration.
pub fn force(av_stride: &[f64], load_kg: f64) -> Vec<f64> {
    av_stride
        .iter()
        .map(|a| load_weight_n(load_kg) + load_kg * a)
        .collect()
}

/// Point-wise mean and standard deviation (n − 1) of equal-length series.
pub fn mean_and_spread(series: &[Vec<f64>]) -> (Vec<f64>, Vec<f64>) {
    let n = series.len() as f64;
    let points = series.first().map_or(0, Vec::len);
    let mean: Vec<f64> = (0..points)
        .map(|i| series.iter().map(|s| s[i]).sum::<f64>() / n)
        .collect();
    let sd = (0..points)
        .map(|i| {
            let ss: f64 = series.iter().map(|s| (s[i] - mean[i]).powi(2)).sum();
            if n > 1.0 {
                (ss / (n - 1.0)).sqrt()
            } else {
                0.0
            }
        })
        .collect();
    (mean, sd)
}

/// The index of the smallest value.
pub fn lowest(x: &[f64]) -> usize {
    (0..x.len())
        .min_by(|&i, &j| x[i].total_cmp(&x[j]))
        .unwrap_or(0)
}

/// Harmonics of a stride that place its phase 0 ([`phase_origin`]).
pub const ORIGIN_HARMONICS: usize = 6;

/// Where phase 0 of a periodic stride `x` is put, in points from its start (a fraction of a
/// point, in `0..n`): a field recording has no hoof events to start a stride at, so it
/// starts at the load's lowest force, taken as the trough of the stride's smooth shape
/// (its first [`ORIGIN_HARMONICS`] harmonics, 3–9 Hz at the walk's 0.5–1.5 Hz strides),
/// found between the points. The lowest sample itself moves by whole points with the
/// noise left in a mean of 40 strides where the trough is flat: such a turn read as an
/// error of up to 1.5 % of the peak against the truth, 0.24 % with this
/// (docs/model.md#field-measurement).
pub fn phase_origin(x: &[f64]) -> f64 {
    let n = x.len();
    if n < 3 {
        return 0.0;
    }
    let ks: Vec<usize> = (1..=ORIGIN_HARMONICS.min((n - 1) / 2)).collect();
    let turn = Turn::of(n);
    let c = turn.coefficients(x, &ks);
    // The smooth stride at every point, to find the trough's neighbourhood.
    let smooth: Vec<f64> = (0..n)
        .map(|i| {
            ks.iter()
                .zip(&c)
                .map(|(&k, &(re, im))| {
                    let j = (k * i) % n;
                    re * turn.cos[j] - im * turn.sin[j]
                })
                .sum()
        })
        .collect();
    let i0 = lowest(&smooth);
    // Then Newton's steps on its slope, kept within a point of that sample.
    let w = 2.0 * PI / n as f64;
    let mut t = i0 as f64;
    for _ in 0..5 {
        let (mut d1, mut d2) = (0.0, 0.0);
        for (&k, &(re, im)) in ks.iter().zip(&c) {
            let wk = w * k as f64;
            let (s, co) = (wk * t).sin_cos();
            d1 += wk * (-re * s - im * co);
            d2 -= wk * wk * (re * co - im * s);
        }
        if d2 <= 0.0 {
            break;
        }
        t = (t - d1 / d2).clamp(i0 as f64 - 1.0, i0 as f64 + 1.0);
    }
    t.rem_euclid(n as f64)
}

/// The periodic stride `x` turned to start `at` points in (a fraction allowed), by its
/// Fourier series: exact for a stride of fewer than `n / 2` harmonics, and each
/// harmonic's amplitude, so the mean, kept. [`rotated`] when `at` is whole.
pub fn turned_at(x: &[f64], at: f64) -> Vec<f64> {
    let n = x.len();
    if n == 0 {
        return Vec::new();
    }
    let turn = Turn::of(n);
    let w = 2.0 * PI / n as f64;
    let mut out = vec![mean(x); n];
    let nyquist = n.is_multiple_of(2);
    let top = if nyquist { n / 2 } else { n.div_ceil(2) };
    let ks: Vec<usize> = (1..top).collect();
    for (&k, (re, im)) in ks.iter().zip(turn.coefficients(x, &ks)) {
        // X_k e^{iω_k·at}: the harmonic turned, then summed at each point.
        let (s, co) = (w * k as f64 * at).sin_cos();
        let (cre, cim) = (re * co - im * s, re * s + im * co);
        let scale = 2.0 / n as f64;
        for (i, o) in out.iter_mut().enumerate() {
            let j = (k * i) % n;
            *o += scale * (cre * turn.cos[j] - cim * turn.sin[j]);
        }
    }
    if nyquist {
        // The alternating part: real, so it turns as cos(π·t).
        let xn: f64 = x
            .iter()
            .enumerate()
            .map(|(i, v)| if i % 2 == 0 { *v } else { -*v })
            .sum();
        for (i, o) in out.iter_mut().enumerate() {
            *o += xn / n as f64 * (PI * (at + i as f64)).cos();
        }
    }
    out
}

/// The turn (points, a fraction allowed, in `0..n`) that best lines the periodic channels
/// `x` up with `reference` (equally many channels of equal length `n`): the shift `d` whose
/// `Σ_c Σ_i x_c(i + d) · reference_c(i)` is largest, found at whole points and then between
/// them by a parabola through the best and its neighbours. `turned_at(x_c, d)` then lies on
/// `reference_c`.
pub fn best_shift(x: &[Vec<f64>], reference: &[Vec<f64>]) -> f64 {
    let n = reference.first().map_or(0, Vec::len);
    if n == 0 {
        return 0.0;
    }
    let score = |d: usize| -> f64 {
        x.iter()
            .zip(reference)
            .map(|(a, r)| (0..n).map(|i| a[(i + d) % n] * r[i]).sum::<f64>())
            .sum()
    };
    let scores: Vec<f64> = (0..n).map(score).collect();
    let best = lowest(&scores.iter().map(|v| -v).collect::<Vec<f64>>());
    let (l, c, r) = (
        scores[(best + n - 1) % n],
        scores[best],
        scores[(best + 1) % n],
    );
    let denom = l - 2.0 * c + r;
    let shift = if denom < 0.0 {
        (0.5 * (l - r) / denom).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    (best as f64 + shift).rem_euclid(n as f64)
}

/// The periodic series `x` (a spread, never negative) turned to start `at` points in, by
/// linear interpolation between its points, so that it stays at or above zero.
pub fn turned_linear(x: &[f64], at: f64) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|i| {
            let t = (at + i as f64).rem_euclid(n as f64);
            let (j, f) = (t.floor() as usize % n, t.fract());
            x[j] * (1.0 - f) + x[(j + 1) % n] * f
        })
        .collect()
}

/// `x` turned so that it starts at index `at`.
pub fn rotated(x: &[f64], at: usize) -> Vec<f64> {
    x[at..].iter().chain(&x[..at]).copied().collect()
}

/// Amplitudes of harmonics `1..=count` of one periodic stride.
pub fn harmonic_amplitudes(stride: &[f64], count: usize) -> Vec<f64> {
    let n = stride.len();
    let turn = Turn::of(n);
    let ks: Vec<usize> = (1..=count).collect();
    turn.coefficients(stride, &ks)
        .into_iter()
        .map(|(re, im)| 2.0 * (re * re + im * im).sqrt() / n as f64)
        .collect()
}

/// `cos` and `sin` of `2π j / n` for `j < n`: the DFT's factors, computed once per length
/// (`sincos` was a sixth of the analysis's time when computed per term).
#[derive(Clone)]
struct Turn {
    cos: Vec<f64>,
    sin: Vec<f64>,
}

/// The factors for [`STRIDE_POINTS`], the length every stride of an analysis has: made
/// once, not once per stride (they were a sixth of the harmonic ratio's time).
static STRIDE_TURN: std::sync::OnceLock<Turn> = std::sync::OnceLock::new();

impl Turn {
    /// The factors for length `n`, shared when `n` is [`STRIDE_POINTS`].
    fn of(n: usize) -> std::borrow::Cow<'static, Turn> {
        if n == STRIDE_POINTS {
            std::borrow::Cow::Borrowed(STRIDE_TURN.get_or_init(|| Turn::new(n)))
        } else {
            std::borrow::Cow::Owned(Turn::new(n))
        }
    }

    fn new(n: usize) -> Turn {
        let w = |j: usize| 2.0 * PI * j as f64 / n as f64;
        Turn {
            cos: (0..n).map(|j| w(j).cos()).collect(),
            sin: (0..n).map(|j| w(j).sin()).collect(),
        }
    }

    /// `X_k = Σ x_i e^{−2πi k i / n}` as (re, im).
    /// The factor's index `k·i mod n` is stepped by `k` and wrapped, not divided out at each
    /// term (an integer division per term was half of the harmonic ratio's time).
    fn coefficient(&self, x: &[f64], k: usize) -> (f64, f64) {
        let n = self.cos.len();
        let k = k % n;
        let (mut re, mut im, mut j) = (0.0, 0.0, 0);
        for v in x {
            re += v * self.cos[j];
            im -= v * self.sin[j];
            j += k;
            if j >= n {
                j -= n;
            }
        }
        (re, im)
    }

    /// [`Turn::coefficient`] for each of `ks`, four at a time in one pass over `x`: each
    /// coefficient's sum is a chain of additions, and four chains side by side run in the
    /// time of about one. Each sum is the same, in the same order, as alone.
    fn coefficients(&self, x: &[f64], ks: &[usize]) -> Vec<(f64, f64)> {
        let n = self.cos.len();
        let mut out = Vec::with_capacity(ks.len());
        for group in ks.chunks(4) {
            let mut k = [0usize; 4];
            for (slot, &kk) in k.iter_mut().zip(group) {
                *slot = kk % n;
            }
            let (mut re, mut im, mut j) = ([0.0f64; 4], [0.0f64; 4], [0usize; 4]);
            for v in x {
                for l in 0..4 {
                    re[l] += v * self.cos[j[l]];
                    im[l] -= v * self.sin[j[l]];
                    j[l] += k[l];
                    if j[l] >= n {
                        j[l] -= n;
                    }
                }
            }
            out.extend((0..group.len()).map(|l| (re[l], im[l])));
        }
        out
    }
}

/// The harmonic ratio of a vertical (or fore-aft) stride: the sum of the even harmonics'
/// amplitudes over the odd ones' (Smidt, Menz); a smooth, symmetric two-step stride is high.
pub fn harmonic_ratio(stride: &[f64]) -> f64 {
    let a = harmonic_amplitudes(stride, HARMONICS);
    let even: f64 = a.iter().skip(1).step_by(2).sum();
    let odd: f64 = a.iter().step_by(2).sum();
    even / odd.max(f64::MIN_POSITIVE)
}

/// The displacement over one periodic stride lasting `stride_s` whose acceleration is
/// `stride` (m/s²), by integrating twice in the frequency domain: each harmonic `k` of the
/// acceleration divided by `−(2πk/T)²`, the constant dropped. Drift-free because a periodic
/// motion has no trend; the assumption is that the stride repeats.
pub fn displacement(stride: &[f64], stride_s: f64) -> Vec<f64> {
    let n = stride.len();
    let turn = Turn::of(n);
    let mut out = vec![0.0; n];
    for k in 1..n / 2 {
        let (re, im) = turn.coefficient(stride, k);
        let omega = 2.0 * PI * k as f64 / stride_s;
        let scale = -2.0 / (n as f64 * omega * omega);
        for (i, o) in out.iter_mut().enumerate() {
            let j = (k * i) % n;
            *o += scale * (re * turn.cos[j] - im * turn.sin[j]);
        }
    }
    out
}

/// The side-to-side travel's once-per-stride harmonic must be this many times larger (in
/// amplitude) along one horizontal direction than across it for the two directions to be
/// told apart.
pub const MIN_SWAY_CONTRAST: f64 = 2.0;
/// … and at least this large, m: below it the phone saw no side-to-side sway to go by.
pub const MIN_SWAY_M: f64 = 0.002;

/// The fore-aft and side-to-side travel of the load over a stride, m (peak to trough),
/// from the mean stride of the horizontal acceleration's two components (m/s², in any fixed
/// frame of the horizontal plane) lasting `stride_s`.
///
/// A phone's axes say nothing of which way the horse faces, so the directions are told by
/// their rhythm: at the walk the back sways side to side once per stride and surges fore
/// and aft twice (once per step). The side-to-side direction is the one along which the
/// once-per-stride harmonic of the travel is largest; fore-aft is across it. `None` when
/// that harmonic is too small ([`MIN_SWAY_M`]) or not [`MIN_SWAY_CONTRAST`] times larger
/// one way than across: then no direction can be called side to side.
pub fn horizontal_travel(first: &[f64], second: &[f64], stride_s: f64) -> Option<(f64, f64)> {
    let d1 = displacement(first, stride_s);
    let d2 = displacement(second, stride_s);
    let n = d1.len();
    let turn = Turn::of(n);
    let (r1, i1) = turn.coefficient(&d1, 1);
    let (r2, i2) = turn.coefficient(&d2, 1);
    // |v·c|² along a unit v is vᵀMv with M = Re(c cᴴ): its larger eigenvector is the
    // side-to-side direction, the eigenvalues the squared amplitudes along and across.
    let (a, b, c) = (r1 * r1 + i1 * i1, r1 * r2 + i1 * i2, r2 * r2 + i2 * i2);
    let half_trace = (a + c) / 2.0;
    let root = (((a - c) / 2.0).powi(2) + b * b).sqrt();
    let (along, across) = (half_trace + root, (half_trace - root).max(0.0));
    let amplitude = 2.0 * along.sqrt() / n as f64;
    if amplitude < MIN_SWAY_M || along < MIN_SWAY_CONTRAST.powi(2) * across {
        return None;
    }
    let angle = 0.5 * (2.0 * b).atan2(a - c);
    let (cos, sin) = (angle.cos(), angle.sin());
    let side: Vec<f64> = d1.iter().zip(&d2).map(|(x, y)| cos * x + sin * y).collect();
    let fore: Vec<f64> = d1
        .iter()
        .zip(&d2)
        .map(|(x, y)| -sin * x + cos * y)
        .collect();
    Some((range(&fore), range(&side)))
}

/// The peak-to-trough range of a series.
pub fn range(x: &[f64]) -> f64 {
    let max = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = x.iter().copied().fold(f64::INFINITY, f64::min);
    max - min
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::STANDARD_GRAVITY_M_S2;

    fn stride_of(f: impl Fn(f64) -> f64) -> Vec<f64> {
        (0..STRIDE_POINTS)
            .map(|i| f(i as f64 / STRIDE_POINTS as f64))
            .collect()
    }

    #[test]
    fn each_stride_weighs_its_load() {
        // A stride whose acceleration has a residual mean of 0.2 m/s².
        let av: Vec<f64> = (0..1000)
            .map(|i| 0.2 + (2.0 * PI * i as f64 / 125.0).sin())
            .collect();
        let starts: Vec<f64> = (0..8).map(|k| k as f64 * 125.0).collect();
        for s in strides(&av, &starts) {
            let f = force(&s, 12.0);
            let mean = f.iter().sum::<f64>() / f.len() as f64;
            assert!((mean - 12.0 * STANDARD_GRAVITY_M_S2).abs() < 1e-9, "{mean}");
        }
    }

    /// A smooth stride with its trough between the points: 1 − cos(2π(p − p0)) plus a small
    /// second harmonic that does not move the trough (its own trough is also at p0).
    fn trough_at(p0: f64) -> impl Fn(f64) -> f64 {
        move |p: f64| {
            let w = 2.0 * PI * (p - p0);
            5.0 - 3.0 * w.cos() - 0.5 * (2.0 * w).cos()
        }
    }

    #[test]
    fn phase_zero_is_the_trough_found_between_the_points() {
        for p0 in [0.0, 0.123_4, 0.505, 0.987_6] {
            let x = stride_of(trough_at(p0));
            let at = phase_origin(&x);
            let want = p0 * STRIDE_POINTS as f64;
            let err = (at - want + 50.0).rem_euclid(100.0) - 50.0;
            assert!(err.abs() < 1e-6, "trough at {want} points, found at {at}");
            // Turned there, the stride is the same curve sampled from its trough.
            let turned = turned_at(&x, at);
            let expected = stride_of(|p| trough_at(0.0)(p));
            for (a, b) in turned.iter().zip(&expected) {
                assert!((a - b).abs() < 1e-6, "{a} vs {b}");
            }
            assert!((mean(&turned) - mean(&x)).abs() < 1e-12, "the mean is kept");
        }
    }

    #[test]
    fn a_whole_turn_is_the_plain_rotation() {
        let x: Vec<f64> = (0..STRIDE_POINTS)
            .map(|i| ((i * 37) % 11) as f64 - 3.0)
            .collect();
        for at in [0usize, 1, 17, 99] {
            let by_series = turned_at(&x, at as f64);
            for (a, b) in by_series.iter().zip(&rotated(&x, at)) {
                assert!((a - b).abs() < 1e-9, "at {at}: {a} vs {b}");
            }
            assert_eq!(turned_linear(&x, at as f64), rotated(&x, at));
        }
        // Half a point by straight lines: the midpoints, never below the smaller neighbour.
        let half = turned_linear(&x, 0.5);
        assert_eq!(half[0], (x[0] + x[1]) / 2.0);
        assert_eq!(half[99], (x[99] + x[0]) / 2.0);
    }

    #[test]
    fn the_trough_does_not_follow_noise_at_its_flat_bottom() {
        // A trough at 30 points, flattened by a second harmonic (curvature a fifth of the
        // first harmonic's alone), with noise of ±0.25 % of the swing at each point, as a
        // mean of 40 strides keeps it: the lowest sample wanders by points, the smooth
        // stride's trough stays within one (0.7 at most in these 50).
        let flat = |p: f64| {
            let w = 2.0 * PI * (p - 0.3);
            10.0 - 4.0 * w.cos() + 0.8 * (2.0 * w).cos()
        };
        let mut seed: u64 = 7;
        let (mut worst_sample, mut worst_smooth) = (0.0f64, 0.0f64);
        for _ in 0..50 {
            let x: Vec<f64> = stride_of(flat)
                .into_iter()
                .map(|v| {
                    seed = seed
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    v + 0.04 * ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
                })
                .collect();
            worst_sample = worst_sample.max((lowest(&x) as f64 - 30.0).abs());
            worst_smooth = worst_smooth.max((phase_origin(&x) - 30.0).abs());
        }
        assert!(
            worst_sample >= 2.0,
            "the lowest sample wandered {worst_sample} points at most"
        );
        assert!(
            worst_smooth < 1.0,
            "the smooth trough wandered {worst_smooth} points"
        );
    }

    #[test]
    fn displacement_of_a_sine_is_a_over_omega_squared() {
        // a(t) = A sin(2π·2t/T): x(t) = −A/ω² sin(…), range 2A/ω², ω = 4π/T.
        let (amp, period) = (1.0, 1.25);
        let x = displacement(&stride_of(|p| amp * (2.0 * PI * 2.0 * p).sin()), period);
        let omega = 4.0 * PI / period;
        let expected = stride_of(|p| -amp / (omega * omega) * (2.0 * PI * 2.0 * p).sin());
        for (a, b) in x.iter().zip(&expected) {
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
        assert!(x.iter().sum::<f64>().abs() < 1e-9, "no constant");
    }

    #[test]
    fn the_harmonic_ratio_weighs_even_against_odd() {
        let hr = harmonic_ratio(&stride_of(|p| {
            2.0 * (4.0 * PI * p).sin() + 0.5 * (2.0 * PI * p).sin()
        }));
        assert!((hr - 4.0).abs() < 1e-9, "{hr}");
        let amps = harmonic_amplitudes(&stride_of(|p| 0.7 * (6.0 * PI * p).cos()), 4);
        assert!(
            (amps[2] - 0.7).abs() < 1e-12 && amps[0].abs() < 1e-12,
            "{amps:?}"
        );
    }

    #[test]
    fn coefficients_four_at_a_time_are_each_as_alone() {
        let x: Vec<f64> = (0..100)
            .map(|i| ((i * 37) % 11) as f64 - 5.0 + 0.01 * i as f64)
            .collect();
        for n in [100usize, 37] {
            let turn = Turn::new(n);
            let x = &x[..n];
            let ks = [1usize, 2, 3, 5, 8, 13, 21, n + 4];
            let together = turn.coefficients(x, &ks[..7]);
            assert_eq!(together.len(), 7);
            for (&k, got) in ks.iter().zip(&together) {
                assert_eq!(*got, turn.coefficient(x, k), "k = {k}, n = {n}");
            }
            // A harmonic past the length is the one it wraps to.
            assert_eq!(turn.coefficients(x, &[ks[7]])[0], turn.coefficient(x, 4));
        }
    }

    #[test]
    fn mean_and_spread_of_two_series() {
        let (m, sd) = mean_and_spread(&[vec![1.0, 4.0], vec![3.0, 4.0]]);
        assert_eq!(m, vec![2.0, 4.0]);
        assert!((sd[0] - 2f64.sqrt()).abs() < 1e-12 && sd[1] == 0.0);
        assert_eq!(
            rotated(&[5.0, 1.0, 3.0], lowest(&[5.0, 1.0, 3.0])),
            vec![1.0, 3.0, 5.0]
        );
    }
}
