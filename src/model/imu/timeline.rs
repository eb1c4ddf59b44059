//! The timeline of a recording: where the horse walked, and what else the recording holds
//! (docs/model.md#segments). A centre's recording is not a clean minute of walk: the phone
//! is put in place and taken off, the horse halts, trots, turns, the sensor drops readings
//! or clips. The recording is cut at each of these, and only the walking stretches go on to
//! the strides ([`super::bouts`]).
//!
//! The cut is made on the readings averaged to about [`SEGMENT_RATE_HZ`] (enough for the
//! walk's rhythm, a fifth of the work of 100 Hz or less), from rotation-free quantities of a
//! sliding window: the motion's RMS (all axes, and along the window's mean up), the turn of
//! the mean up from the window before to the window after, and with a gyroscope the mean
//! rate about the up direction.

use std::ops::Range;

use super::{Vec3, VerticalTrace};

/// What a stretch of a recording holds.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize, utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum SegmentKind {
    /// A steady walk, long enough to measure: its strides make the profile.
    Walk,
    /// The horse standing: hardly any motion.
    Halt,
    /// Another gait (a trot or a canter): more motion than a walk, or not a walk's rhythm.
    OtherGait,
    /// The phone being handled: put in place, taken off, or moved on the saddle.
    Handling,
    /// A sharp turn (a U-turn, a turn on the spot): the heading turning far faster than on
    /// a circle. Needs a gyroscope to be seen.
    Turn,
    /// Motion with no steady rhythm (fidgeting, a horse grazing or shying).
    Irregular,
    /// The sensor clipped: its readings sat at the end of its range.
    Clipped,
    /// A walk too short to measure (fewer than [`super::bouts::MIN_BOUT_STRIDES`] strides).
    TooShort,
    /// No readings: the sensor or its link dropped them.
    Gap,
}

impl SegmentKind {
    /// The kind in words, for a person.
    pub fn words(self) -> &'static str {
        match self {
            SegmentKind::Walk => "steady walk",
            SegmentKind::Halt => "halt",
            SegmentKind::OtherGait => "another gait (trot or canter)",
            SegmentKind::Handling => "the phone handled",
            SegmentKind::Turn => "a sharp turn",
            SegmentKind::Irregular => "movement without a steady rhythm",
            SegmentKind::Clipped => "the sensor clipped",
            SegmentKind::TooShort => "walk too short to measure",
            SegmentKind::Gap => "no readings",
        }
    }

    /// Kinds that the window's features decide, and that a short run of may be a misreading
    /// of its neighbours; the others are facts of the recording (a gap, clipping) or a turn
    /// of the phone that is never walked through.
    fn soft(self) -> bool {
        matches!(
            self,
            SegmentKind::Walk | SegmentKind::Halt | SegmentKind::OtherGait | SegmentKind::Turn
        )
    }
}

/// A stretch of the timeline, seconds from the first reading.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, utoipa::ToSchema)]
#[schema(as = TimelineSegment)]
pub struct Segment {
    pub start_s: f64,
    pub end_s: f64,
    pub kind: SegmentKind,
}

/// A stretch of the timeline in samples of the recording.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Span {
    pub range: Range<usize>,
    pub kind: SegmentKind,
}

/// The rate the timeline is cut at, Hz (about; a whole number of readings a block).
pub const SEGMENT_RATE_HZ: f64 = 25.0;
/// The window of the motion's RMS and of the yaw rate, s: about a stride, so that a change
/// of gait or a halt is placed within a fraction of one.
pub const ACTIVITY_WINDOW_S: f64 = 1.5;
/// The window of the vertical motion that tells a walk from another gait, s: several
/// strides, so that the RMS of a stride's uneven parts does not flicker about the bound
/// (the change is then placed by the motion over [`ACTIVITY_WINDOW_S`]).
pub const GAIT_WINDOW_S: f64 = 4.0;
/// Another gait lasts while the vertical motion stays above this share of
/// [`MAX_WALK_RMS_M_S2`]: a margin against flicker about the bound.
pub const GAIT_HYSTERESIS: f64 = 0.85;
/// The windows either side of a moment whose mean up directions are compared, s.
pub const UP_WINDOW_S: f64 = 2.0;
/// The mean up turning by more than this between the windows before and after a moment,
/// degrees: the phone was handled. A lean on a circle is a few degrees (`tan θ = v²/(r g)`,
/// 3° for 1.5 m/s on a 15 m circle); a phone that drifts on the saddle turns a few degrees
/// a minute.
pub const HANDLING_TURN_DEG: f64 = 12.0;
/// Motion (RMS over all axes, the window's mean taken off) below this is a halt, m/s²: a
/// phone on a standing horse reads 0.02–0.2, on a walking one 0.8 or more.
pub const HALT_RMS_M_S2: f64 = 0.35;
/// Vertical motion (RMS along the mean up) above this is too much for a walk, m/s²: a walk
/// on the saddle is near 1, a trot or canter several times that.
pub const MAX_WALK_RMS_M_S2: f64 = super::MAX_WALK_RMS_M_S2;
/// The heading turning faster than this, averaged over [`ACTIVITY_WINDOW_S`], is a sharp
/// turn, degrees/s: walking a 10 m circle at 1.5 m/s turns 17°/s, a U-turn 45°/s or more.
pub const TURN_RATE_DEG_S: f64 = 25.0;
/// Seconds either side of a clipped stretch left out with it (the motion around a clipped
/// peak is the same large motion).
pub const CLIPPED_MARGIN_S: f64 = 0.5;
/// A run of a soft kind shorter than this is taken for its neighbours', s.
pub const MIN_RUN_S: f64 = 1.0;

/// The readings averaged in blocks: the timeline's own series.
struct Blocks {
    /// Readings a block.
    size: usize,
    fs_hz: f64,
    acc: Vec<Vec3>,
    gyro: Option<Vec<Vec3>>,
}

impl Blocks {
    fn of(acc: &[Vec3], gyro: Option<&[Vec3]>, fs_hz: f64) -> Blocks {
        let size = ((fs_hz / SEGMENT_RATE_HZ).round() as usize).max(1);
        let mean = |x: &[Vec3]| {
            x.chunks(size)
                .map(|c| c.iter().sum::<Vec3>() / c.len() as f64)
                .collect()
        };
        Blocks {
            size,
            fs_hz: fs_hz / size as f64,
            acc: mean(acc),
            gyro: gyro.map(mean),
        }
    }

    /// Blocks in `seconds`, at least one.
    fn blocks(&self, seconds: f64) -> usize {
        ((seconds * self.fs_hz).round() as usize).max(1)
    }
}

/// Running sums of a block series, for the mean and covariance of any window in O(1).
struct Sums {
    /// `Σ a` and `Σ a aᵀ` (xx, yy, zz, xy, xz, yz) up to each block.
    first: Vec<Vec3>,
    second: Vec<[f64; 6]>,
}

impl Sums {
    fn of(x: &[Vec3]) -> Sums {
        let mut first = Vec::with_capacity(x.len() + 1);
        let mut second = Vec::with_capacity(x.len() + 1);
        let (mut s1, mut s2) = (Vec3::zeros(), [0.0; 6]);
        first.push(s1);
        second.push(s2);
        for a in x {
            s1 += a;
            let outer = [
                a.x * a.x,
                a.y * a.y,
                a.z * a.z,
                a.x * a.y,
                a.x * a.z,
                a.y * a.z,
            ];
            for k in 0..6 {
                s2[k] += outer[k];
            }
            first.push(s1);
            second.push(s2);
        }
        Sums { first, second }
    }

    fn len(&self) -> usize {
        self.first.len() - 1
    }

    /// The mean over blocks `r` (not empty).
    fn mean(&self, r: &Range<usize>) -> Vec3 {
        (self.first[r.end] - self.first[r.start]) / r.len().max(1) as f64
    }

    /// The RMS of the motion over blocks `r` about its mean: over all axes, and along the
    /// mean's direction.
    fn motion_rms(&self, r: &Range<usize>) -> (f64, f64) {
        let n = r.len().max(1) as f64;
        let m = self.mean(r);
        let s: Vec<f64> = (0..6)
            .map(|k| (self.second[r.end][k] - self.second[r.start][k]) / n)
            .collect();
        // The covariance, E[a aᵀ] − m mᵀ.
        let c = nalgebra::Matrix3::new(
            s[0] - m.x * m.x,
            s[3] - m.x * m.y,
            s[4] - m.x * m.z,
            s[3] - m.x * m.y,
            s[1] - m.y * m.y,
            s[5] - m.y * m.z,
            s[4] - m.x * m.z,
            s[5] - m.y * m.z,
            s[2] - m.z * m.z,
        );
        let up = m / m.norm().max(f64::MIN_POSITIVE);
        (c.trace().max(0.0).sqrt(), up.dot(&(c * up)).max(0.0).sqrt())
    }

    /// Blocks `centre ± half`, held within the series.
    fn around(&self, centre: usize, half: usize) -> Range<usize> {
        centre.saturating_sub(half)..(centre + half + 1).min(self.len())
    }
}

/// The timeline of a recording at `fs_hz` (readings with gravity, m/s²; the gyroscope's in
/// rad/s; `gaps` and `clipped` as [`super::Recording`] marks them), as spans of samples in
/// order, covering every sample once. Walking spans are [`SegmentKind::Walk`] here; whether
/// each is long and steady enough is for [`super::bouts`] to say.
pub fn spans(
    acc: &[Vec3],
    gyro: Option<&[Vec3]>,
    fs_hz: f64,
    gaps: &[Range<usize>],
    clipped: &[Range<usize>],
) -> (Vec<Span>, VerticalTrace) {
    if acc.is_empty() {
        return (Vec::new(), VerticalTrace::default());
    }
    let blocks = Blocks::of(acc, gyro, fs_hz);
    let (kinds, motion) = block_kinds(&blocks);
    let trace = trace(&blocks);
    // The motion's kinds first, their boundaries placed; then the gaps and the clipped
    // stretches over them, which are facts of the readings (the straight line across a gap
    // reads as a halt, a clipped canter as part walk).
    let min_run = blocks.blocks(MIN_RUN_S);
    let runs = absorb_short_runs(runs_of(&kinds), min_run);
    let reaches = (
        blocks.blocks(ACTIVITY_WINDOW_S),
        blocks.blocks(GAIT_WINDOW_S),
    );
    let mut kinds = vec![SegmentKind::Walk; kinds.len()];
    for (r, kind) in placed_boundaries(runs, &motion, reaches) {
        kinds[r].fill(kind);
    }
    let margin = (CLIPPED_MARGIN_S * fs_hz).round() as usize;
    let count = kinds.len();
    let to_blocks = |r: &Range<usize>, pad: usize| {
        let start = (r.start.saturating_sub(pad) / blocks.size).min(count);
        start..(r.end + pad).div_ceil(blocks.size).clamp(start, count)
    };
    for r in clipped {
        kinds[to_blocks(r, margin)].fill(SegmentKind::Clipped);
    }
    for r in gaps {
        kinds[to_blocks(r, 0)].fill(SegmentKind::Gap);
    }
    let runs = absorb_short_runs(runs_of(&kinds), min_run);
    let n = acc.len();
    let spans = runs
        .into_iter()
        .map(|(r, kind)| Span {
            range: (r.start * blocks.size).min(n)..(r.end * blocks.size).min(n),
            kind,
        })
        .filter(|s| !s.range.is_empty())
        .collect();
    (spans, trace)
}

/// Steps of time the trace of a recording is drawn in, at most.
pub const TRACE_STEPS: usize = 600;

/// The vertical acceleration over the whole recording, lowest and highest in each of at
/// most [`TRACE_STEPS`] steps: each block's reading along its window's mean up, less that
/// mean's magnitude (a picture of the timeline, not a measurement: the bouts find their
/// up direction each with more care).
fn trace(blocks: &Blocks) -> VerticalTrace {
    let sums = Sums::of(&blocks.acc);
    let half = blocks.blocks(UP_WINDOW_S / 2.0);
    let vertical: Vec<f64> = (0..sums.len())
        .map(|k| {
            let m = sums.mean(&sums.around(k, half));
            let up = m / m.norm().max(f64::MIN_POSITIVE);
            blocks.acc[k].dot(&up) - m.norm()
        })
        .collect();
    let per_step = vertical.len().div_ceil(TRACE_STEPS).max(1);
    let steps = vertical.chunks(per_step);
    // To a hundredth of a m/s²: a picture, and a tenth of the digits in the answer.
    let rounded = |v: f64| (v * 100.0).round() / 100.0;
    VerticalTrace {
        step_s: per_step as f64 / blocks.fs_hz,
        low_m_s2: steps
            .clone()
            .map(|c| rounded(c.iter().copied().fold(f64::INFINITY, f64::min)))
            .collect(),
        high_m_s2: steps
            .map(|c| rounded(c.iter().copied().fold(f64::NEG_INFINITY, f64::max)))
            .collect(),
    }
}

/// Neighbouring spans of one kind made one (a walk that was too short beside a halt, say).
pub fn joined(spans: Vec<Span>) -> Vec<Span> {
    let mut out: Vec<Span> = Vec::with_capacity(spans.len());
    for s in spans {
        match out.last_mut() {
            Some(last) if last.kind == s.kind && last.range.end == s.range.start => {
                last.range.end = s.range.end
            }
            _ => out.push(s),
        }
    }
    out
}

/// A block's motion: its window's variance over all axes and along the mean up, m²/s⁴.
#[derive(Debug, Clone, Copy, Default)]
struct Motion {
    all: f64,
    vertical: f64,
}

/// Each block's kind, from its windows' features (in order of precedence: handling, a sharp
/// turn, another gait, a halt, a walk), and its motion.
fn block_kinds(blocks: &Blocks) -> (Vec<SegmentKind>, Vec<Motion>) {
    let sums = Sums::of(&blocks.acc);
    let gyro = blocks.gyro.as_ref().map(|g| Sums::of(g));
    let half = blocks.blocks(ACTIVITY_WINDOW_S / 2.0);
    let side = blocks.blocks(UP_WINDOW_S);
    let n = sums.len();
    let cos_handling = HANDLING_TURN_DEG.to_radians().cos();
    let motion: Vec<Motion> = (0..n)
        .map(|k| {
            let (all, vertical) = sums.motion_rms(&sums.around(k, half));
            Motion {
                all: all * all,
                vertical: vertical * vertical,
            }
        })
        .collect();
    let gait_half = blocks.blocks(GAIT_WINDOW_S / 2.0);
    let mut other = false;
    let other_gait: Vec<bool> = (0..n)
        .map(|k| {
            let (_, vertical) = sums.motion_rms(&sums.around(k, gait_half));
            let bound = if other {
                GAIT_HYSTERESIS * MAX_WALK_RMS_M_S2
            } else {
                MAX_WALK_RMS_M_S2
            };
            other = vertical > bound;
            other
        })
        .collect();
    let kinds = (0..n)
        .map(|k| {
            let before = k.saturating_sub(side)..k;
            let after = k..(k + side).min(n);
            if before.len() * 4 >= side && after.len() * 4 >= side {
                let (a, b) = (sums.mean(&before), sums.mean(&after));
                if a.dot(&b) < cos_handling * a.norm() * b.norm() {
                    return SegmentKind::Handling;
                }
            }
            let window = sums.around(k, half);
            let up = sums.mean(&window);
            let up = up / up.norm().max(f64::MIN_POSITIVE);
            if let Some(g) = &gyro {
                if g.mean(&window).dot(&up).abs() > TURN_RATE_DEG_S.to_radians() {
                    return SegmentKind::Turn;
                }
            }
            if other_gait[k] {
                SegmentKind::OtherGait
            } else if motion[k].all < HALT_RMS_M_S2 * HALT_RMS_M_S2 {
                SegmentKind::Halt
            } else {
                SegmentKind::Walk
            }
        })
        .collect();
    (kinds, motion)
}

/// Each boundary between a walk, a halt and another gait moved to where the motion's
/// energy crosses halfway between the two runs' levels (their medians), within `reaches`
/// blocks of it (the first for a halt, the second for another gait). The thresholds that classify a block lie far from halfway (a halt is under
/// 0.35 m/s², a walk near 1): a window that is a sixth walk already reads as one, which
/// would start every walk half a second early. Halfway in energy is where a window is
/// half in each (the energy of a window is its parts' mean).
fn placed_boundaries(
    mut runs: Vec<(Range<usize>, SegmentKind)>,
    motion: &[Motion],
    reaches: (usize, usize),
) -> Vec<(Range<usize>, SegmentKind)> {
    use SegmentKind::{Halt, OtherGait, Walk};
    for i in 1..runs.len() {
        let (a, b) = (runs[i - 1].1, runs[i].1);
        if !(matches!(a, Walk | Halt | OtherGait) && matches!(b, Walk | Halt | OtherGait)) {
            continue;
        }
        // A change of gait was found on the longer window, so it may lie further off.
        let gait = a == OtherGait || b == OtherGait;
        let reach = if gait { reaches.1 } else { reaches.0 };
        let feature = |m: &Motion| if gait { m.vertical } else { m.all };
        let level = |r: &Range<usize>| {
            let inner = if r.len() > 2 * reach {
                r.start + reach..r.end - reach
            } else {
                r.clone()
            };
            let mut v: Vec<f64> = motion[inner].iter().map(feature).collect();
            let mid = v.len() / 2;
            *v.select_nth_unstable_by(mid, f64::total_cmp).1
        };
        let halfway = 0.5 * (level(&runs[i - 1].0) + level(&runs[i].0));
        let at = runs[i].0.start;
        let lo = (at.saturating_sub(reach)).max(runs[i - 1].0.start + 1);
        let hi = (at + reach).min(runs[i].0.end - 1);
        let crossing = (lo..=hi)
            .filter(|&k| {
                (feature(&motion[k - 1]) - halfway) * (feature(&motion[k]) - halfway) <= 0.0
            })
            .min_by_key(|&k| k.abs_diff(at));
        if let Some(k) = crossing {
            runs[i - 1].0.end = k;
            runs[i].0.start = k;
        }
    }
    runs
}

/// The runs of equal kinds, as block ranges.
fn runs_of(kinds: &[SegmentKind]) -> Vec<(Range<usize>, SegmentKind)> {
    let mut runs: Vec<(Range<usize>, SegmentKind)> = Vec::new();
    for (i, &k) in kinds.iter().enumerate() {
        match runs.last_mut() {
            Some((r, kind)) if *kind == k => r.end = i + 1,
            _ => runs.push((i..i + 1, k)),
        }
    }
    runs
}

/// Runs of a soft kind shorter than `min` blocks given to a neighbour of a soft kind (the
/// longer one), shortest first, and equal neighbours joined; runs of the other kinds stay
/// as they are.
fn absorb_short_runs(
    mut runs: Vec<(Range<usize>, SegmentKind)>,
    min: usize,
) -> Vec<(Range<usize>, SegmentKind)> {
    loop {
        let short = (0..runs.len())
            .filter(|&i| runs[i].1.soft() && runs[i].0.len() < min)
            .filter(|&i| neighbour(&runs, i).is_some())
            .min_by_key(|&i| runs[i].0.len());
        let Some(i) = short else { return runs };
        let j = neighbour(&runs, i).expect("filtered on it");
        runs[i].1 = runs[j].1;
        runs = join_equal(runs);
    }
}

/// The longer soft neighbour of run `i`, if it has one.
fn neighbour(runs: &[(Range<usize>, SegmentKind)], i: usize) -> Option<usize> {
    let soft = |j: usize| runs[j].1.soft();
    let before = i.checked_sub(1).filter(|&j| soft(j));
    let after = Some(i + 1).filter(|&j| j < runs.len() && soft(j));
    match (before, after) {
        (Some(b), Some(a)) => Some(if runs[a].0.len() > runs[b].0.len() {
            a
        } else {
            b
        }),
        (b, a) => b.or(a),
    }
}

/// Neighbouring runs of one kind made one.
fn join_equal(runs: Vec<(Range<usize>, SegmentKind)>) -> Vec<(Range<usize>, SegmentKind)> {
    let mut out: Vec<(Range<usize>, SegmentKind)> = Vec::with_capacity(runs.len());
    for (r, k) in runs {
        match out.last_mut() {
            Some((last, kind)) if *kind == k => last.end = r.end,
            _ => out.push((r, k)),
        }
    }
    out
}

/// Spans as segments in seconds from the first reading at `fs_hz`.
pub fn segments(spans: &[Span], fs_hz: f64) -> Vec<Segment> {
    spans
        .iter()
        .map(|s| Segment {
            start_s: centiseconds(s.range.start as f64 / fs_hz),
            end_s: centiseconds(s.range.end as f64 / fs_hz),
            kind: s.kind,
        })
        .collect()
}

/// Seconds to the hundredth: the timeline's places are a block of readings apart.
pub fn centiseconds(s: f64) -> f64 {
    (s * 100.0).round() / 100.0
}

/// The segments in words, one a line part: "0–15 s: another gait (trot or canter); …".
pub fn described(segments: &[Segment]) -> String {
    let words: Vec<String> = segments
        .iter()
        .take(DESCRIBED_SEGMENTS)
        .map(|s| {
            // Whole seconds, but tenths for a stretch of under two (which would read "5–5 s").
            let places = if s.end_s - s.start_s < 2.0 { 1 } else { 0 };
            format!(
                "{:.*}–{:.*} s: {}",
                places,
                s.start_s,
                places,
                s.end_s,
                s.kind.words()
            )
        })
        .collect();
    let more = segments.len().saturating_sub(DESCRIBED_SEGMENTS);
    let tail = if more > 0 {
        format!("; and {more} more stretches")
    } else {
        String::new()
    };
    words.join("; ") + &tail
}

/// Segments named in a refusal, at most: the rest are counted.
pub const DESCRIBED_SEGMENTS: usize = 12;

#[cfg(test)]
mod tests;
