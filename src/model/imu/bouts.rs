//! One walking bout of a recording measured (docs/model.md#bouts): its up direction, its
//! vertical acceleration, its stride (told from the step by the sway), its strides cut and
//! resampled, and its fore-aft and side-to-side travel.
//!
//! Each bout is measured on its own: after a halt or the phone being handled the phone may
//! sit differently, and a stride never crosses from one bout into the next.

use std::ops::Range;

use super::strides::{self, Regularity, Sway};
use super::timeline::SegmentKind;
use super::vertical::{self, Gravity};
use super::{ahrs, profile, GravitySource, UpChoice, Vec3};
use crate::model::back;

/// The fewest whole strides a bout is measured from.
pub const MIN_BOUT_STRIDES: usize = 5;
/// Strides the slow up direction of a bout is averaged over (without a gravity channel or a
/// gyroscope): a mean over whole strides takes out every harmonic of a steady stride
/// exactly, and follows a lean on a circle or a phone that drifts.
pub const UP_STRIDES: f64 = 3.0;

/// A bout's readings: the samples `offset..offset + acc.len()` of the recording.
#[derive(Debug, Clone, Copy)]
pub struct BoutReadings<'a> {
    pub offset: usize,
    pub fs_hz: f64,
    /// Readings with gravity, m/s².
    pub acc: &'a [Vec3],
    pub gravity: Option<&'a [Vec3]>,
    pub gyro: Option<&'a [Vec3]>,
}

/// A bout measured.
#[derive(Debug, Clone)]
pub struct Bout {
    /// Stride starts, fractional samples of the recording (stride `k` runs from `starts[k]` to
    /// `starts[k + 1]`).
    pub starts: Vec<f64>,
    /// Each stride's vertical acceleration, [`profile::STRIDE_POINTS`] points, less its mean.
    pub av_strides: Vec<Vec<f64>>,
    /// The mean stride of the yaw rate (rad/s), when there is a gyroscope: it tells one
    /// half of the stride from the other in any orientation, for lining bouts up.
    pub yaw_stride: Option<Vec<f64>>,
    pub regularity: Regularity,
    /// Fore-aft and side-to-side travel, m, where the up direction follows the phone.
    pub travel: Option<(f64, f64)>,
    pub gain: f64,
    /// The slow up direction's largest turn from its mean within the bout, degrees.
    pub tilt_change_deg: f64,
    pub gravity_source: GravitySource,
    pub horizontal_source: Option<GravitySource>,
}

impl Bout {
    /// Strides in the bout.
    pub fn strides(&self) -> usize {
        self.starts.len().saturating_sub(1)
    }

    /// The samples its strides span.
    pub fn span(&self) -> Range<f64> {
        self.starts[0]..self.starts[self.starts.len() - 1]
    }

    /// Mean stride duration, s, at `fs_hz`.
    pub fn stride_s(&self, fs_hz: f64) -> f64 {
        (self.span().end - self.span().start) / self.strides() as f64 / fs_hz
    }
}

/// Why a walking stretch is not measured, and so what it is on the timeline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NotMeasured {
    /// Fewer than [`MIN_BOUT_STRIDES`] whole strides.
    TooShort { strides: usize },
    /// No repeating step and stride.
    NoRhythm,
    /// A stride frequency outside a walk's, Hz.
    NotAWalk { hz: f64 },
    /// One beat a stride in the vertical (a canter), not a walk's two.
    OneBeat,
}

impl NotMeasured {
    /// The kind of segment the stretch is.
    pub fn kind(self) -> SegmentKind {
        match self {
            NotMeasured::TooShort { .. } => SegmentKind::TooShort,
            NotMeasured::NoRhythm => SegmentKind::Irregular,
            NotMeasured::NotAWalk { .. } | NotMeasured::OneBeat => SegmentKind::OtherGait,
        }
    }
}

/// A stretch of a walking span as measured: a bout, or what it is instead.
#[derive(Debug, Clone)]
pub struct Piece {
    /// Samples of the recording.
    pub range: Range<usize>,
    pub kind: SegmentKind,
    pub bout: Option<Bout>,
}

/// Measure one walking stretch: its steady runs of strides as bouts, and the rest of it
/// as what it is (too short, or without a steady rhythm), together covering the stretch.
pub fn measure(r: BoutReadings<'_>, choice: UpChoice) -> Vec<Piece> {
    let whole = r.offset..r.offset + r.acc.len();
    match Walk::of(r, choice) {
        Err(not) => vec![Piece {
            range: whole,
            kind: not.kind(),
            bout: None,
        }],
        Ok(walk) => walk.pieces(r),
    }
}

/// A walking stretch's vertical, up directions and strides.
struct Walk {
    av: Vec<f64>,
    slow: Gravity,
    following: Option<(Gravity, GravitySource)>,
    gravity_source: GravitySource,
    gain: f64,
    regularity: Regularity,
    /// Stride starts, samples of the stretch.
    starts: Vec<f64>,
}

impl Walk {
    fn of(r: BoutReadings<'_>, choice: UpChoice) -> Result<Walk, NotMeasured> {
        // The stride first on the stretch's mean up: enough to find its period, which the
        // slow up direction is then averaged over.
        let mean_up = unit(r.acc.iter().sum());
        let flat = Gravity {
            up: vec![mean_up; r.acc.len()],
            gain: 1.0,
            tilt_change_deg: 0.0,
        };
        let first = stride_of(r, &flat)?;
        let slow = vertical::from_gravity_channel(
            &up_over_strides(r.acc, first.stride_lag * UP_STRIDES),
            r.acc,
        )
        .map_err(|_| NotMeasured::NoRhythm)?;
        let following = following_up(r, choice, slow.tilt_change_deg)?;
        let (gravity, gravity_source) = match &following {
            Some((g, source))
                if *source == GravitySource::Channel || choice.vertical_from_gyroscope =>
            {
                (g, *source)
            }
            _ => (&slow, GravitySource::LowPass),
        };
        let av = vertical::vertical_acceleration(r.acc, gravity);
        let regularity = stride_of(r, gravity).map_err(|_| NotMeasured::NoRhythm)?;
        let starts = strides::centred(strides::segment(&av, regularity.stride_lag), av.len());
        let count = starts.len().saturating_sub(1);
        if count < MIN_BOUT_STRIDES {
            return Err(NotMeasured::TooShort { strides: count });
        }
        let hz = count as f64 * r.fs_hz / (starts[count] - starts[0]);
        if !(strides::WALK_STRIDE_HZ.0..=strides::WALK_STRIDE_HZ.1).contains(&hz) {
            return Err(NotMeasured::NotAWalk { hz });
        }
        if !(strides::autocorrelation_at(&av, regularity.stride_lag / 2.0) > 0.0) {
            return Err(NotMeasured::OneBeat);
        }
        let gain = gravity.gain;
        Ok(Walk {
            av,
            slow,
            following,
            gravity_source,
            gain,
            regularity,
            starts,
        })
    }

    /// The stretch cut into its steady runs of strides (bouts) and what lies between them.
    fn pieces(&self, r: BoutReadings<'_>) -> Vec<Piece> {
        let horizontal = vertical::horizontal_acceleration(r.acc, &self.slow);
        let channels = [
            self.av.clone(),
            horizontal.iter().map(|h| h[0]).collect(),
            horizontal.iter().map(|h| h[1]).collect(),
        ];
        let runs = steady_runs(&channels, &self.starts);
        let at = |s: f64| r.offset + (s.round().max(0.0) as usize).min(r.acc.len());
        let stride =
            (self.starts[self.starts.len() - 1] - self.starts[0]) / (self.starts.len() - 1) as f64;
        let last_sample = (r.acc.len() - 1) as f64;
        let mut pieces: Vec<Piece> = Vec::new();
        let (mut from, mut floor) = (r.offset, 0.0);
        for (i, run) in runs.iter().enumerate() {
            let ceiling = runs
                .get(i + 1)
                .map_or(last_sample, |next| self.starts[next.start]);
            let starts = extended(&channels, &self.starts[run.start..=run.end], floor, ceiling);
            floor = starts[starts.len() - 1];
            let (start, end) = (at(starts[0]), at(floor));
            // What lies before the run: a piece of its own if it is two strides or more.
            if (start - from) as f64 >= 2.0 * stride {
                pieces.push(Piece {
                    range: from..start,
                    kind: SegmentKind::Irregular,
                    bout: None,
                });
                from = start;
            }
            pieces.push(Piece {
                range: from..end,
                kind: SegmentKind::Walk,
                bout: Some(self.bout(r, &starts)),
            });
            from = end;
        }
        let end = r.offset + r.acc.len();
        match pieces.last_mut() {
            Some(last) if ((end - from) as f64) < 2.0 * stride => last.range.end = end,
            _ => pieces.push(Piece {
                range: from..end,
                kind: SegmentKind::Irregular,
                bout: None,
            }),
        }
        pieces
    }

    /// The bout of the strides between `local` (samples of the stretch).
    fn bout(&self, r: BoutReadings<'_>, local: &[f64]) -> Bout {
        let stride_s = (local[local.len() - 1] - local[0]) / (local.len() - 1) as f64 / r.fs_hz;
        let travel = self.following.as_ref().and_then(|(up, _)| {
            let horizontal = vertical::horizontal_acceleration(r.acc, up);
            let mean_of = |axis: usize| {
                let x: Vec<f64> = horizontal.iter().map(|h| h[axis]).collect();
                strides::mean_stride(&x, local, profile::STRIDE_POINTS)
            };
            profile::horizontal_travel(&mean_of(0), &mean_of(1), stride_s)
        });
        let sway_up = self.following.as_ref().map_or(&self.slow, |(g, _)| g);
        let yaw_stride = r.gyro.map(|w| {
            let yaw: Vec<f64> = w.iter().zip(&sway_up.up).map(|(w, u)| w.dot(u)).collect();
            strides::mean_stride(&yaw, local, profile::STRIDE_POINTS)
        });
        Bout {
            starts: local.iter().map(|s| s + r.offset as f64).collect(),
            av_strides: profile::strides(&self.av, local),
            yaw_stride,
            regularity: self.regularity,
            travel,
            gain: self.gain,
            tilt_change_deg: self.slow.tilt_change_deg,
            gravity_source: self.gravity_source,
            horizontal_source: self.following.as_ref().map(|(_, source)| *source),
        }
    }
}

/// The up direction that follows the phone within a stride, and what gives it: the app's
/// gravity channel, else the gyroscope's filter; none without either.
fn following_up(
    r: BoutReadings<'_>,
    choice: UpChoice,
    tilt_change_deg: f64,
) -> Result<Option<(Gravity, GravitySource)>, NotMeasured> {
    let filtered = match (r.gravity, r.gyro) {
        (Some(g), _) => (g.to_vec(), GravitySource::Channel),
        (None, Some(w)) => (
            ahrs::up_directions(r.acc, w, r.fs_hz, choice.beta_rad_s, ahrs::SETTLE_S),
            GravitySource::Gyroscope,
        ),
        (None, None) => return Ok(None),
    };
    let g =
        vertical::from_gravity_channel(&filtered.0, r.acc).map_err(|_| NotMeasured::NoRhythm)?;
    Ok(Some((
        Gravity {
            tilt_change_deg,
            ..g
        },
        filtered.1,
    )))
}

/// A stride matching the mean of its neighbours less well than this (their correlation) is
/// unsteady: the walk was starting or ending there, the phone was being let go of or
/// handled, the horse shied. Real walks' strides match their neighbours' mean by 0.4–0.95
/// (a lumbar sensor on a treadmill, a phone in a pocket); random motion by about 0.
pub const STEADY_MATCH: f64 = 0.35;
/// The strides that begin and end a run match their neighbours' mean at least this well:
/// a stride of random motion next to a walk passes [`STEADY_MATCH`] by chance one time in
/// thirty (a hand's jolts slow enough to look like a walk's motion, on generated walks),
/// this one time in two hundred; a walk's first strides reach it within a stride or two.
pub const STEADY_EDGE_MATCH: f64 = 0.5;
/// Strides either side of a stride whose mean it is compared with: a local mean, so that a
/// pace that drifts over the walk does not make its ends look unsteady.
pub const STEADY_NEIGHBOURS: usize = 5;

/// How well each stride between `starts` matches the mean of its [`STEADY_NEIGHBOURS`]
/// either side, leaving out the next ones (their correlation), in all of `channels` together (the vertical and the two
/// horizontal components, in m/s², end to end): a stride of random motion slow enough to
/// pass for a walk's (a hand's jolts) matches a single channel by chance far more often
/// than three.
fn steady_strides(channels: &[Vec<f64>], starts: &[f64]) -> Vec<f64> {
    let points = profile::STRIDE_POINTS;
    let strides: Vec<Vec<f64>> = starts
        .windows(2)
        .map(|w| cut_stride(channels, w[0], w[1]))
        .collect();
    let n = strides.len();
    let width = points * channels.len();
    // Running sums of the strides, point by point, so each neighbourhood's mean is a
    // difference of two.
    let mut sums = vec![vec![0.0; width]; n + 1];
    for k in 0..n {
        for i in 0..width {
            sums[k + 1][i] = sums[k][i] + strides[k][i];
        }
    }
    // The neighbours a stride away and more: a few strides of the same disturbance (the
    // turn of a phone being handled) would otherwise make each other's mean.
    let sum = |a: usize, b: usize, i: usize| sums[b][i] - sums[a][i];
    (0..n)
        .map(|k| {
            let before = k.saturating_sub(STEADY_NEIGHBOURS + 1)..k.saturating_sub(1);
            let after = (k + 2).min(n)..(k + STEADY_NEIGHBOURS + 2).min(n);
            let others = (before.len() + after.len()).max(1) as f64;
            let neighbours: Vec<f64> = (0..width)
                .map(|i| {
                    (sum(before.start, before.end, i) + sum(after.start, after.end, i)) / others
                })
                .collect();
            correlation(&strides[k], &neighbours)
        })
        .collect()
}

/// A stride lasting longer or shorter than the median of its [`STEADY_NEIGHBOURS`] either
/// side by more than this share is unsteady: a walk's strides vary by 2–5 % (and its pace
/// drifts slowly), while strides cut from motion that is not a walk take any length the
/// segmentation's search allows (a fifth either way), since it cuts where the match is best.
pub const STEADY_LENGTH: f64 = 0.12;

/// A stride whose motion (RMS, all channels) is larger or smaller than the median of its
/// neighbours' by more than this factor is unsteady: a walk's strides differ by 10–20 %,
/// a hand's jolts are about twice a walk's motion on the saddle.
pub const STEADY_SIZE: f64 = 1.6;

/// Whether each stride between `starts` lasts as long as its neighbours do
/// ([`STEADY_LENGTH`]) and moves as much ([`STEADY_SIZE`]; `channels` as for
/// [`steady_strides`]).
fn steady_paces(channels: &[Vec<f64>], starts: &[f64]) -> Vec<bool> {
    let lengths: Vec<f64> = starts.windows(2).map(|w| w[1] - w[0]).collect();
    let sizes: Vec<f64> = starts
        .windows(2)
        .map(|w| {
            let s = cut_stride(channels, w[0], w[1]);
            (s.iter().map(|v| v * v).sum::<f64>() / s.len().max(1) as f64).sqrt()
        })
        .collect();
    let n = lengths.len();
    let median_near = |x: &[f64], k: usize| {
        let mut near: Vec<f64> = (k.saturating_sub(STEADY_NEIGHBOURS)
            ..(k + STEADY_NEIGHBOURS + 1).min(n))
            .filter(|&j| j != k)
            .map(|j| x[j])
            .collect();
        let mid = near.len() / 2;
        (!near.is_empty()).then(|| *near.select_nth_unstable_by(mid, f64::total_cmp).1)
    };
    (0..n)
        .map(|k| {
            let (Some(length), Some(size)) = (median_near(&lengths, k), median_near(&sizes, k))
            else {
                return true;
            };
            let ratio = sizes[k] / size.max(f64::MIN_POSITIVE);
            (lengths[k] / length - 1.0).abs() <= STEADY_LENGTH
                && (1.0 / STEADY_SIZE..=STEADY_SIZE).contains(&ratio)
        })
        .collect()
}

/// The runs of steady strides ([`steady_strides`], [`steady_paces`]; index ranges into `starts`: strides
/// `run.start..run.end`) of [`MIN_BOUT_STRIDES`] or more, each beginning and ending with a
/// stride that matches well ([`STEADY_EDGE_MATCH`]). One unsteady stride among steady ones
/// does not end a run; two in a row do.
fn steady_runs(channels: &[Vec<f64>], starts: &[f64]) -> Vec<Range<usize>> {
    let matches = steady_strides(channels, starts);
    let paced = steady_paces(channels, starts);
    let steady: Vec<bool> = matches
        .iter()
        .zip(&paced)
        .map(|(&c, &p)| p && c >= STEADY_MATCH)
        .collect();
    let strong = |k: usize| paced[k] && matches[k] >= STEADY_EDGE_MATCH;
    let mut runs = Vec::new();
    let mut k = 0;
    while k < steady.len() {
        if !steady[k] {
            k += 1;
            continue;
        }
        let start = k;
        let mut last = k;
        while k + 1 < steady.len() && (steady[k + 1] || (k + 2 < steady.len() && steady[k + 2])) {
            k += 1;
            if steady[k] {
                last = k;
            }
        }
        // The run's ends brought in to its first and last strong strides.
        let first = (start..=last).find(|&j| strong(j));
        let end = (start..=last).rev().find(|&j| strong(j));
        if let (Some(first), Some(end)) = (first, end) {
            if end + 1 - first >= MIN_BOUT_STRIDES {
                runs.push(first..end + 1);
            }
        }
        k = last + 1;
    }
    runs
}

/// How far a stride added at a run's edge may differ from the run's mean stride, as a share.
pub const EXTEND_REACH: f64 = 0.08;

/// A run of strides (their starts) extended at each end, within `floor..=ceiling`, by the
/// strides that match the run's mean stride well ([`STEADY_EDGE_MATCH`]) when cut to fit
/// it: each candidate end within [`EXTEND_REACH`] of the run's mean stride, the best
/// match taken. A stride cut from where the segmentation began (in the jolts of a hand,
/// say) may lie out of step with the walk that follows, and so fail to match; cut again
/// from the run's own edge, it is the walk's.
fn extended(channels: &[Vec<f64>], run: &[f64], floor: f64, ceiling: f64) -> Vec<f64> {
    // (The walk's strides vary by a few percent; a stride cut longer or shorter than that at
    // a walk's edge, where it slows into a halt, would bias the stride frequency.)
    let points = profile::STRIDE_POINTS;
    let cut = |a: f64, b: f64| cut_stride(channels, a, b);
    let template: Vec<f64> = {
        let all: Vec<Vec<f64>> = run.windows(2).map(|w| cut(w[0], w[1])).collect();
        (0..points * channels.len())
            .map(|i| all.iter().map(|s| s[i]).sum::<f64>() / all.len() as f64)
            .collect()
    };
    let period = (run[run.len() - 1] - run[0]) / (run.len() - 1) as f64;
    let reach = (EXTEND_REACH * period).round() as i64;
    // The best-matching stride with one end at `from`, the other `period + d` away (`dir`
    // of −1: before it), if it matches well and stays within the bounds.
    let best = |from: f64, dir: f64| {
        (-reach..=reach)
            .map(|d| from + dir * (period + d as f64))
            .filter(|&other| other >= floor && other <= ceiling)
            .map(|other| {
                let (a, b) = if dir < 0.0 {
                    (other, from)
                } else {
                    (from, other)
                };
                (other, correlation(&cut(a, b), &template))
            })
            .max_by(|x, y| x.1.total_cmp(&y.1))
            .filter(|&(_, c)| c >= STEADY_EDGE_MATCH)
            .map(|(other, _)| other)
    };
    let mut starts = run.to_vec();
    while let Some(before) = best(starts[0], -1.0) {
        starts.insert(0, before);
    }
    while let Some(after) = best(starts[starts.len() - 1], 1.0) {
        starts.push(after);
    }
    starts
}

/// The stride from `a` to `b` of each channel, resampled to [`profile::STRIDE_POINTS`] and
/// less its own mean, end to end: a channel's steady offset (the horizontal's, where the up
/// direction is a little off) would otherwise make any two strides alike.
fn cut_stride(channels: &[Vec<f64>], a: f64, b: f64) -> Vec<f64> {
    channels
        .iter()
        .flat_map(|c| {
            let s = strides::resample_span(c, a, b, profile::STRIDE_POINTS);
            let m = back::mean(&s);
            s.into_iter().map(move |v| v - m)
        })
        .collect()
}

/// Pearson's correlation of two equally long series (0 if either is constant).
fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let (ma, mb) = (back::mean(a), back::mean(b));
    let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        ab += (x - ma) * (y - mb);
        aa += (x - ma) * (x - ma);
        bb += (y - mb) * (y - mb);
    }
    if aa > 0.0 && bb > 0.0 {
        ab / (aa * bb).sqrt()
    } else {
        0.0
    }
}

/// The stride of the bout's readings seen with `up`: the vertical, and beside it the
/// horizontal and the yaw rate that tell the stride from the step.
fn stride_of(r: BoutReadings<'_>, up: &Gravity) -> Result<Regularity, NotMeasured> {
    let av = vertical::vertical_acceleration(r.acc, up);
    let horizontal = vertical::horizontal_acceleration(r.acc, up);
    let yaw: Option<Vec<f64>> = r
        .gyro
        .map(|w| w.iter().zip(&up.up).map(|(w, u)| w.dot(u)).collect());
    let sway = Sway {
        horizontal: &horizontal,
        yaw_rate: yaw.as_deref(),
    };
    strides::stride_regularity(&av, sway, r.fs_hz).map_err(|_| NotMeasured::NoRhythm)
}

/// A vector's direction (unchanged if it is zero).
fn unit(v: Vec3) -> Vec3 {
    v / v.norm().max(f64::MIN_POSITIVE)
}

/// The readings' slow direction at each sample: their mean over a window of `window`
/// samples (fractional) centred on it, moved inwards at the ends so that it stays whole
/// (the whole bout when the bout is shorter). Taken as a running integral of the readings
/// held constant over each sample, so a window of any length is exact.
pub fn up_over_strides(acc: &[Vec3], window: f64) -> Vec<Vec3> {
    let n = acc.len();
    let mut integral = Vec::with_capacity(n + 1);
    let mut sum = Vec3::zeros();
    integral.push(sum);
    for a in acc {
        sum += a;
        integral.push(sum);
    }
    // The integral at a fractional sample x in 0..=n.
    let at = |x: f64| {
        let i = (x.floor() as usize).min(n.saturating_sub(1));
        integral[i] + acc[i] * (x - i as f64)
    };
    let w = window.min(n as f64);
    (0..n)
        .map(|i| {
            let start = (i as f64 + 0.5 - w / 2.0).clamp(0.0, n as f64 - w);
            (at(start + w) - at(start)) / w
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn the_slow_up_is_the_mean_over_whole_strides_and_stays_whole_at_the_ends() {
        // A reading that is gravity plus a stride's motion (period 80 samples) plus a slow
        // lean: the mean over three strides is gravity plus the lean's mean over the window.
        let n = 2000;
        let acc: Vec<Vec3> = (0..n)
            .map(|i| {
                let t = i as f64;
                let lean = 0.5 * t / n as f64;
                Vec3::new(
                    lean + 0.4 * (2.0 * PI * t / 80.0).sin(),
                    0.0,
                    9.8 + 1.2 * (4.0 * PI * t / 80.0).sin(),
                )
            })
            .collect();
        let up = up_over_strides(&acc, 240.0);
        for (i, u) in up.iter().enumerate() {
            // The window's centre: i + 0.5, held 120 samples inside the ends.
            let centre = (i as f64 + 0.5).clamp(120.0, n as f64 - 120.0);
            // The lean is constant over each sample (held from its start), so its mean over
            // a window is its value at the window's centre less half a sample's slope.
            let lean = 0.5 * (centre - 0.5) / n as f64;
            assert!((u.x - lean).abs() < 1e-9, "{i}: {} vs {lean}", u.x);
            assert!((u.z - 9.8).abs() < 1e-9, "{i}: {}", u.z);
        }
        // A window longer than the bout is the bout's mean everywhere.
        let short = &acc[..100];
        let mean: Vec3 = short.iter().sum::<Vec3>() / 100.0;
        assert!(up_over_strides(short, 240.0)
            .iter()
            .all(|u| (u - mean).norm() < 1e-9));
    }
}
