//! Strides in the vertical acceleration of a walking horse (docs/model.md#field-measurement).
//!
//! The back rises and falls twice per stride at the walk, so the strongest period of the
//! vertical acceleration is the step, not the stride. Following Moe-Nilssen & Helbostad
//! (2004), the unbiased autocorrelation has its first dominant peak at the step (`Ad1`, the
//! step regularity) and its second at the stride (`Ad2`, the stride regularity); the stride
//! is the lower fundamental, at the second peak. The recording is then cut into strides by
//! matching each to the mean stride, so that a stride's start follows the horse's pace.

use super::ImuError;

/// The stride frequencies the vertical's step and stride peaks are looked for at, Hz: a
/// walk's and a little beyond, so that a bout just outside a walk's is found and refused.
pub const SEARCH_STRIDE_HZ: (f64, f64) = (0.5, 1.5);
/// The stride frequencies of a walk, Hz: horses walk at 0.7–1.1 Hz and trot at 1.3–1.7 Hz,
/// people walk at 0.8–1.2 Hz.
pub const WALK_STRIDE_HZ: (f64, f64) = (0.5, 1.3);
/// The fewest strides that make a profile.
pub const MIN_STRIDES: usize = 10;

/// The autocorrelation's step and stride peaks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Regularity {
    /// Lag of the step peak, samples (fractional, by parabolic interpolation).
    pub step_lag: f64,
    /// Lag of the stride peak, samples.
    pub stride_lag: f64,
    /// Step regularity `Ad1`, the autocorrelation at the step (1 = every step alike).
    pub step: f64,
    /// Stride regularity `Ad2`.
    pub stride: f64,
}

/// The unbiased autocorrelation of `x` (less its mean), normalised by the variance, at lags
/// `0..=max_lag`: `A(m) = (1/(N−m)) Σ x_i x_{i+m} / ((1/N) Σ x_i²)`.
pub fn autocorrelation(x: &[f64], max_lag: usize) -> Vec<f64> {
    let centred = Centred::of(x);
    let mut a = vec![f64::NAN; max_lag.min(x.len().saturating_sub(1)) + 1];
    centred.fill(&mut a, 0, max_lag);
    a
}

/// A series less its mean, with its variance: what the autocorrelation is taken of.
struct Centred {
    c: Vec<f64>,
    var: f64,
}

impl Centred {
    fn of(x: &[f64]) -> Centred {
        let n = x.len().max(1) as f64;
        let m = x.iter().sum::<f64>() / n;
        let c: Vec<f64> = x.iter().map(|v| v - m).collect();
        let var = c.iter().map(|v| v * v).sum::<f64>() / n;
        Centred { c, var }
    }

    /// `a[lag]` for the lags `lo..=hi` that `a` and the series hold.
    fn fill(&self, a: &mut [f64], lo: usize, hi: usize) {
        let n = self.c.len();
        for lag in lo..=hi.min(a.len().saturating_sub(1)).min(n.saturating_sub(1)) {
            let s = dot(&self.c[..n - lag], &self.c[lag..]);
            a[lag] = if self.var > 0.0 {
                s / (n - lag) as f64 / self.var
            } else {
                0.0
            };
        }
    }
}

/// Of the local maxima of `a` with lag in `[lo, hi]`, the first whose value is at least
/// `share` of the highest, as (fractional lag, value). With `share` below 1 this is the
/// "first dominant peak": the step, although the stride peak (twice its lag, as high or
/// higher) may lie in the same window.
fn peak_in(a: &[f64], lo: f64, hi: f64, share: f64) -> Option<(f64, f64)> {
    let lo = (lo.floor().max(1.0)) as usize;
    let hi = (hi.ceil() as usize).min(a.len().saturating_sub(2));
    let maxima: Vec<usize> = (lo..=hi)
        .filter(|&i| a[i] >= a[i - 1] && a[i] >= a[i + 1] && a[i] > 0.0)
        .collect();
    let highest = maxima
        .iter()
        .map(|&i| a[i])
        .fold(f64::NEG_INFINITY, f64::max);
    maxima
        .into_iter()
        .find(|&i| a[i] >= share * highest)
        .map(|i| {
            let (l, c, r) = (a[i - 1], a[i], a[i + 1]);
            let denom = l - 2.0 * c + r;
            let shift = if denom.abs() > 1e-12 {
                0.5 * (l - r) / denom
            } else {
                0.0
            };
            (
                i as f64 + shift.clamp(-0.5, 0.5),
                c - 0.25 * (l - r) * shift,
            )
        })
}

/// The unbiased autocorrelation of `x` at one lag (rounded to whole samples), as
/// [`autocorrelation`]; NaN past the series.
pub fn autocorrelation_at(x: &[f64], lag: f64) -> f64 {
    let l = lag.round().max(0.0) as usize;
    if l >= x.len() {
        return f64::NAN;
    }
    let c = Centred::of(x);
    if c.var > 0.0 {
        dot(&c.c[..x.len() - l], &c.c[l..]) / (x.len() - l) as f64 / c.var
    } else {
        0.0
    }
}

/// A peak this share of the highest in the step window counts as dominant.
const DOMINANT_SHARE: f64 = 0.7;

/// Rates from which the peaks are looked for at half the rate first.
const HALF_RATE_FROM_HZ: f64 = 50.0;
/// Lags either side of twice a half-rate peak's lag in which it is found at the full rate.
const REFINE_LAGS: f64 = 3.0;

/// The step and stride peaks of vertical acceleration `av` sampled at `fs_hz`. The step is
/// looked for at step frequencies 2·[`SEARCH_STRIDE_HZ`] widened by 5 %, the stride near twice
/// the step's lag.
///
/// At [`HALF_RATE_FROM_HZ`] or more the peaks are looked for in the series at half the rate
/// (the mean of each two samples: a walk's motion is far below the half rate's 25 Hz), a
/// quarter of the products. Each is then found again at the full rate within
/// [`REFINE_LAGS`] of twice its lag, and its lag and height are the full rate's.
pub fn regularity(av: &[f64], fs_hz: f64) -> Result<Regularity, ImuError> {
    let centred = Centred::of(av);
    if fs_hz < HALF_RATE_FROM_HZ || av.len() < 4 {
        return peaks(&centred, fs_hz);
    }
    let half: Vec<f64> = av.chunks_exact(2).map(|p| 0.5 * (p[0] + p[1])).collect();
    let rough = peaks(&Centred::of(&half), fs_hz / 2.0)?;
    let refine = |half_lag: f64| {
        let (lo, hi) = (2.0 * half_lag - REFINE_LAGS, 2.0 * half_lag + REFINE_LAGS);
        let mut a = vec![f64::NAN; hi.ceil() as usize + 3];
        peak_at_lags(&centred, &mut a, lo, hi, 1.0)
    };
    let ((step_lag, step), (stride_lag, stride)) =
        (refine(rough.step_lag)?, refine(rough.stride_lag)?);
    Ok(Regularity {
        step_lag,
        stride_lag,
        step,
        stride,
    })
}

/// [`regularity`]'s search over all the lags of its windows, in `centred` at `fs_hz`.
fn peaks(centred: &Centred, fs_hz: f64) -> Result<Regularity, ImuError> {
    let step_lo = fs_hz / (2.0 * SEARCH_STRIDE_HZ.1 * 1.05);
    let step_hi = fs_hz / (2.0 * SEARCH_STRIDE_HZ.0 * 0.95);
    // Only the lags the two searches look at (and one either side, for the peaks'
    // neighbours): under half of all lags up to the stride window's end. The others stay NaN,
    // which no search takes for a peak.
    let mut a = vec![f64::NAN; (2.4 * step_hi).ceil() as usize + 3];
    let (step_lag, step) = peak_at_lags(centred, &mut a, step_lo, step_hi, DOMINANT_SHARE)?;
    let (stride_lag, stride) = peak_at_lags(centred, &mut a, 1.6 * step_lag, 2.4 * step_lag, 1.0)?;
    Ok(Regularity {
        step_lag,
        stride_lag,
        step,
        stride,
    })
}

/// The autocorrelation of `centred` filled into `a` at the lags `lo..=hi` and one either side
/// (the peaks' neighbours), and its peak there ([`peak_in`] with `share`).
fn peak_at_lags(
    centred: &Centred,
    a: &mut [f64],
    lo: f64,
    hi: f64,
    share: f64,
) -> Result<(f64, f64), ImuError> {
    centred.fill(
        a,
        (lo.floor() as usize).saturating_sub(1),
        hi.ceil() as usize + 1,
    );
    peak_in(a, lo, hi, share).ok_or(ImuError::NoRhythm)
}

/// The channels beside the vertical that repeat once per stride and not once per step: the
/// horizontal acceleration (the side-to-side sway changes sign at the half stride) and, with
/// a gyroscope, the yaw rate (the twist of the back, likewise). They tell the stride from the
/// step when the two halves of a stride are alike, as a sound horse's are, so that the
/// vertical alone repeats as well at the step as at the stride.
#[derive(Debug, Clone, Copy)]
pub struct Sway<'a> {
    /// The horizontal acceleration in a fixed frame of the horizontal plane, m/s².
    pub horizontal: &'a [[f64; 2]],
    /// The rotation rate about the up direction, rad/s, when there is a gyroscope.
    pub yaw_rate: Option<&'a [f64]>,
}

/// A channel of [`Sway`] is used only when its motion stands above a phone's noise: the
/// horizontal's RMS in m/s², the yaw rate's in rad/s (a walk's sway is 0.3–1 m/s², its
/// twist ±2–4° at 0.6–1.1 Hz, 0.1–0.3 rad/s).
const MIN_SWAY_RMS: (f64, f64) = (0.08, 0.03);
/// The stride frequencies a candidate stride may have, Hz: a walk's and the trot's and
/// canter's beyond, so that their strides are found and told apart from a walk's.
const CANDIDATE_STRIDE_HZ: (f64, f64) = (0.4, 2.5);
/// Parts of a bout the candidates are judged in, at most (each at least four of the
/// longest candidate strides).
const REPEAT_PARTS: usize = 4;
/// The stride is the shortest candidate that repeats every channel (its worst channel's
/// autocorrelation) at least this well. The step turns the sway and the twist round (near
/// −1); twice the stride repeats every channel too, so the shortest that repeats is taken.
/// When none does, the channels beside the vertical cannot judge.
const MIN_REPEAT: f64 = 0.3;

/// The step and stride peaks of a walking bout: the candidates for the stride that the
/// vertical's peaks allow ([`regularity`]'s stride, its step, and twice its stride, those
/// within [`CANDIDATE_STRIDE_HZ`]), judged by how well *every* channel repeats after them
/// ([`MIN_REPEAT`]). The step repeats the vertical but turns the sway and the twist round
/// (their autocorrelation near −1), so only the stride and its multiples repeat them all. When no channel beside the vertical stands
/// above the noise, [`regularity`]'s answer stands. The stride peak is then found again in
/// the vertical within a tenth of the chosen lag, the step peak near half of it.
pub fn stride_regularity(av: &[f64], sway: Sway<'_>, fs_hz: f64) -> Result<Regularity, ImuError> {
    let vertical = regularity(av, fs_hz)?;
    // Wider than a walk's strides: a stride outside them must be found to be refused, not
    // mistaken for its double or half that lies inside.
    let window = (fs_hz / CANDIDATE_STRIDE_HZ.1, fs_hz / CANDIDATE_STRIDE_HZ.0);
    let centred = Centred::of(av);
    // Judged in up to four parts of the bout and the median taken, so that a few seconds
    // of other motion at one end (a hand's jolts as the phone is let go of, larger than the
    // walk's sway) do not decide for the whole.
    let longest = (window.1 * 2.0).ceil() as usize;
    let parts = (av.len() / (2 * longest).max(1)).clamp(1, REPEAT_PARTS);
    let cut = |p: usize| p * av.len() / parts..(p + 1) * av.len() / parts;
    let judged: Vec<(Centred, SwayChannels)> = (0..parts)
        .map(|p| {
            let r = cut(p);
            let yaw = sway.yaw_rate.map(|y| &y[r.clone()]);
            (
                Centred::of(&av[r.clone()]),
                SwayChannels::of(Sway {
                    horizontal: &sway.horizontal[r],
                    yaw_rate: yaw,
                }),
            )
        })
        .collect();
    if judged.iter().all(|(_, c)| c.is_empty()) {
        return Ok(vertical);
    }
    let repeat = |lag: f64| {
        let l = lag.round() as usize;
        let mut each: Vec<f64> = judged
            .iter()
            .filter(|(v, _)| l < v.c.len())
            .map(|(v, channels)| {
                let n = v.c.len() - l;
                let a = dot(&v.c[..n], &v.c[l..]) / n as f64 / v.var.max(f64::MIN_POSITIVE);
                channels.worst(l).min(a)
            })
            .collect();
        if each.is_empty() {
            return f64::NAN;
        }
        let mid = each.len() / 2;
        *each.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    let mut candidates: Vec<(f64, f64)> = [
        vertical.stride_lag,
        vertical.step_lag,
        2.0 * vertical.stride_lag,
    ]
    .into_iter()
    .filter(|l| (window.0..=window.1).contains(l) && (*l as usize) < av.len() / 2)
    .map(|l| (l, repeat(l)))
    .filter(|(_, r)| r.is_finite())
    .collect();
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    let Some(&(chosen, _)) = candidates.iter().find(|c| c.1 >= MIN_REPEAT) else {
        return Ok(vertical);
    };
    if (chosen - vertical.stride_lag).abs() < 0.05 * chosen {
        return Ok(vertical);
    }
    let mut a = vec![f64::NAN; (1.1 * chosen).ceil() as usize + 3];
    let (stride_lag, stride) = peak_at_lags(&centred, &mut a, 0.9 * chosen, 1.1 * chosen, 1.0)?;
    let (step_lag, step) = peak_at_lags(&centred, &mut a, 0.4 * stride_lag, 0.6 * stride_lag, 1.0)
        .unwrap_or((stride_lag / 2.0, f64::NAN));
    Ok(Regularity {
        step_lag,
        stride_lag,
        step,
        stride,
    })
}

/// The channels of a [`Sway`] that stand above the noise, centred.
struct SwayChannels {
    /// The horizontal, centred, with its covariance (regularised by the noise floor).
    horizontal: Option<(Vec<[f64; 2]>, [f64; 3])>,
    yaw: Option<Centred>,
}

impl SwayChannels {
    fn of(sway: Sway<'_>) -> SwayChannels {
        let h = sway.horizontal;
        let n = h.len().max(1) as f64;
        let m = h
            .iter()
            .fold([0.0, 0.0], |s, v| [s[0] + v[0], s[1] + v[1]])
            .map(|v| v / n);
        let c: Vec<[f64; 2]> = h.iter().map(|v| [v[0] - m[0], v[1] - m[1]]).collect();
        let cov = covariance(&c, &c);
        let floor = MIN_SWAY_RMS.0 * MIN_SWAY_RMS.0 / 2.0;
        let horizontal = (cov[0] + cov[2] > MIN_SWAY_RMS.0 * MIN_SWAY_RMS.0)
            .then(|| (c, [cov[0] + floor, cov[1], cov[2] + floor]));
        let yaw = sway
            .yaw_rate
            .map(Centred::of)
            .filter(|y| y.var > MIN_SWAY_RMS.1 * MIN_SWAY_RMS.1);
        SwayChannels { horizontal, yaw }
    }

    fn is_empty(&self) -> bool {
        self.horizontal.is_none() && self.yaw.is_none()
    }

    /// The worst-repeating channel's autocorrelation at `lag`: for the horizontal, the
    /// direction that repeats worst (the smaller root of `det(C_lag − λ C_0) = 0`, `C_lag`
    /// the symmetrised lagged covariance).
    fn worst(&self, lag: usize) -> f64 {
        let mut worst = f64::INFINITY;
        if let Some((c, c0)) = &self.horizontal {
            if lag < c.len() {
                let cl = covariance(&c[..c.len() - lag], &c[lag..]);
                worst = worst.min(smaller_generalised_eigenvalue(cl, *c0));
            }
        }
        if let Some(y) = &self.yaw {
            if lag < y.c.len() {
                let n = y.c.len() - lag;
                worst = worst.min(dot(&y.c[..n], &y.c[lag..]) / n as f64 / y.var);
            }
        }
        worst
    }
}

/// The symmetrised covariance `[xx, xy, yy]` of two equally long series of 2-vectors,
/// `(1/n) Σ (a bᵀ + b aᵀ)/2`.
fn covariance(a: &[[f64; 2]], b: &[[f64; 2]]) -> [f64; 3] {
    let n = a.len().min(b.len()).max(1) as f64;
    let mut s = [0.0; 3];
    for (u, v) in a.iter().zip(b) {
        s[0] += u[0] * v[0];
        s[1] += 0.5 * (u[0] * v[1] + u[1] * v[0]);
        s[2] += u[1] * v[1];
    }
    s.map(|v| v / n)
}

/// The smaller root `λ` of `det(A − λB) = 0` for symmetric 2×2 `A`, `B` (`[xx, xy, yy]`),
/// `B` positive definite: the least value of `vᵀAv / vᵀBv`.
fn smaller_generalised_eigenvalue(a: [f64; 3], b: [f64; 3]) -> f64 {
    // det(A − λB) = det(B) λ² − (a₀b₂ + a₂b₀ − 2a₁b₁) λ + det(A).
    let qa = b[0] * b[2] - b[1] * b[1];
    let qb = -(a[0] * b[2] + a[2] * b[0] - 2.0 * a[1] * b[1]);
    let qc = a[0] * a[2] - a[1] * a[1];
    let disc = (qb * qb - 4.0 * qa * qc).max(0.0);
    (-qb - disc.sqrt()) / (2.0 * qa)
}

/// The value of `x` at fractional index `at` (not negative) by linear interpolation.
fn sample(x: &[f64], at: f64) -> f64 {
    // `as` truncates, which is the floor for an index that is not negative, in one
    // instruction (`floor` is a call into libm on the baseline x86-64 target).
    let i = (at.max(0.0) as usize).min(x.len() - 2);
    let f = at - i as f64;
    x[i] * (1.0 - f) + x[i + 1] * f
}

/// `x` from fractional index `start` to `end`, resampled to `points` values at phases
/// `0, 1/points, …` (the end excluded: the next stride starts there).
pub fn resample_span(x: &[f64], start: f64, end: f64, points: usize) -> Vec<f64> {
    let mut out = vec![0.0; points];
    for_each_place(x, start, end, points, |k, v| out[k] = v);
    out
}

/// Fractional bits of the fixed-point sample places in [`for_each_place`].
const FRACTION: f64 = 4_294_967_296.0; // 2³²

/// `f(k, x(start + (end − start)·k/points))` for each `k < points`, `x` linearly
/// interpolated: the one resampling of the segmentation and the profile.
///
/// The places are stepped in fixed point (32 fractional bits): an integer add and shift per
/// point instead of a float-to-index conversion, which Rust's saturating `as` makes a dozen
/// instructions (most of the segmentation's time, docs/PERFORMANCE.md). They differ from
/// the places computed in floating point by under `(k + 1) · 2⁻³²` of a sample. A span that
/// does not lie within `x` takes the clamped [`sample`] at each place instead.
fn for_each_place(x: &[f64], start: f64, end: f64, points: usize, mut f: impl FnMut(usize, f64)) {
    let step = (end - start) / points as f64;
    let last = start + step * points.saturating_sub(1) as f64;
    // Written so that a NaN fails it too.
    let inside = start >= 0.0 && step >= 0.0 && last < x.len().saturating_sub(1) as f64;
    if !inside {
        for k in 0..points {
            f(k, sample(x, start + step * k as f64));
        }
        return;
    }
    let mut at = (start * FRACTION) as u64;
    let inc = (step * FRACTION) as u64;
    // The fixed-point places are at or below the float ones, so within `x`; the bound holds
    // the index there even if the float check above rounded a place just past its end.
    let top = x.len() - 2;
    for k in 0..points {
        let i = ((at >> 32) as usize).min(top);
        let frac = (at & 0xFFFF_FFFF) as f64 / FRACTION;
        f(k, x[i] * (1.0 - frac) + x[i + 1] * frac);
        at += inc;
    }
}

/// `Σ a_i b_i` over the common length, in four running sums (which the compiler keeps in
/// vector registers: one sum in order cannot be, as floating-point addition is not
/// associative). Differs from the sum in order by rounding only (docs/PERFORMANCE.md).
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let (ac, bc) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ar, br) = (ac.remainder(), bc.remainder());
    for (x, y) in ac.zip(bc) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let tail: f64 = ar.iter().zip(br).map(|(x, y)| x * y).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `Σ_k template_k · x(start + (end − start)·k/points)`: a span of `x` resampled to the
/// template's points ([`for_each_place`]) and multiplied by it, without making the
/// resampled span. Two running sums (even and odd points) let consecutive points'
/// additions overlap.
fn span_dot(x: &[f64], start: f64, end: f64, template: &[f64]) -> f64 {
    let mut sums = [0.0f64; 2];
    for_each_place(x, start, end, template.len(), |k, v| {
        sums[k & 1] += template[k] * v
    });
    sums[0] + sums[1]
}

/// The best shift in `lo..=hi` found by climbing from `from` towards the better neighbour
/// while the score rises: within one coarse step of the coarse search's best, the match has
/// one peak, so this finds it with about four scores instead of every shift of the window.
fn climb(score: impl Fn(i64) -> f64, from: i64, lo: i64, hi: i64) -> (i64, f64) {
    let at = |d: i64| {
        if (lo..=hi).contains(&d) {
            score(d)
        } else {
            f64::NEG_INFINITY
        }
    };
    let (left, right) = (at(from - 1), at(from + 1));
    let (dir, mut next) = if right > left { (1, right) } else { (-1, left) };
    let (mut best, mut value) = (from, score(from));
    while next > value {
        best += dir;
        value = next;
        next = at(best + dir);
    }
    (best, value)
}

/// Points a stride is compared at while segmenting.
const MATCH_POINTS: usize = 100;

/// Stride starts (fractional sample indices; stride `k` runs from `starts[k]` to
/// `starts[k+1]`) in `av`, whose stride lasts about `period` samples. Each next start is the
/// one, within ±20 % of a period of the expected place, whose stride best matches the mean
/// stride; the mean stride is made anew from the strides found, twice.
pub fn segment(av: &[f64], period: f64) -> Vec<f64> {
    let n = av.len() as f64;
    let mut starts: Vec<f64> = (0..)
        .map(|k| k as f64 * period)
        .take_while(|s| s + period <= n - 1.0)
        .collect();
    starts.push(starts.last().copied().unwrap_or(0.0) + period);
    for _ in 0..2 {
        let template = mean_stride(av, &starts, MATCH_POINTS);
        let coarse_template: Vec<f64> = template.iter().step_by(2).copied().collect();
        let reach = (0.2 * period).round() as i64;
        let mut next = vec![starts[0]];
        loop {
            let from = *next.last().expect("one start");
            // Only where the whole search window fits: a window cut off by the end of the
            // recording would pick a short last stride and bias the stride frequency.
            if from + period + reach as f64 > n - 1.0 {
                break;
            }
            // Coarse to fine: every `step`-th shift compared at every other point of the
            // template (enough to tell which shift is nearest the best), then a climb at
            // all points from the best to the nearest peak within a step of it (the match
            // changes smoothly with the end of the stride).
            let score = |d: i64| span_dot(av, from, from + period + d as f64, &template);
            let rough = |d: i64| span_dot(av, from, from + period + d as f64, &coarse_template);
            let step = (reach / 6).max(1);
            let coarse = (-reach..=reach)
                .step_by(step as usize)
                .chain(std::iter::once(reach))
                .map(|d| (d, rough(d)))
                .max_by(|a, b| a.1.total_cmp(&b.1));
            let best =
                coarse.map(|(c, _)| climb(score, c, (c - step).max(-reach), (c + step).min(reach)));
            let best = best.map(|(d, v)| (from + period + d as f64, v));
            match best {
                Some((end, _)) => next.push(end),
                None => break,
            }
        }
        starts = next;
    }
    starts
}

/// Stride starts (as [`segment`] finds them from the first sample of a series of `len`)
/// moved on by half of what is left after the last stride, so that the strides lie in the
/// middle of the series: each end then loses under half a stride and a fifth, where cutting
/// from the first sample loses up to a stride and a fifth at the end. The cuts move by one
/// amount, so each stride keeps its length.
pub fn centred(mut starts: Vec<f64>, len: usize) -> Vec<f64> {
    let Some(&last) = starts.last() else {
        return starts;
    };
    let shift = ((len as f64 - 1.0 - last) / 2.0).max(0.0);
    for s in &mut starts {
        *s += shift;
    }
    starts
}

/// The mean of the strides between `starts`, resampled to `points` values each.
pub fn mean_stride(x: &[f64], starts: &[f64], points: usize) -> Vec<f64> {
    let strides = starts.len().saturating_sub(1).max(1) as f64;
    let mut sum = vec![0.0; points];
    for w in starts.windows(2) {
        for_each_place(x, w[0], w[1], points, |k, v| sum[k] += v);
    }
    sum.iter().map(|s| s / strides).collect()
}

#[cfg(test)]
mod tests;
