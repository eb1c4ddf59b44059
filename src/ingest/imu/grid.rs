//! The steady time base the analysis works on: readings interpolated onto a grid at the
//! recording's rate (a fast one averaged down), and stretches of time as ranges of it.

use crate::model::imu::Vec3;

/// The fastest rate the analysis works at, readings a second (docs/model.md#field-measurement).
/// A walk's vertical acceleration has no content worth measuring above its 20th harmonic
/// (about 20 Hz), which 200 Hz resolves ten times over; a faster recording's steady grid is
/// averaged in groups of [`averaged_by`] samples, which also averages its noise down, and
/// a 20-minute recording at 500 Hz is analysed at 167 Hz in a third of the memory and time.
pub const MAX_ANALYSIS_RATE_HZ: f64 = 200.0;

/// How many samples of the steady grid at `fs_hz` make one of the analysis: the fewest that
/// bring it to [`MAX_ANALYSIS_RATE_HZ`] or below (1 up to it). A mean of `k` samples passes
/// the walk's 20 Hz at 99 % or more for any rate (its response at `f` is
/// `sin(πfk/fs) / (k·sin(πf/fs))`, and `k/fs` is at most 1/100 s).
pub fn averaged_by(fs_hz: f64) -> usize {
    ((fs_hz / MAX_ANALYSIS_RATE_HZ) * (1.0 - 1e-9))
        .ceil()
        .max(1.0) as usize
}

/// The samples of a steady grid (`len` samples at `fs_hz` from `t0`) from time `from_s` to
/// `to_s`, both ends included where they fall on the grid.
pub(super) fn grid_range(
    t0: f64,
    fs_hz: f64,
    len: usize,
    from_s: f64,
    to_s: f64,
) -> std::ops::Range<usize> {
    // A reading's place on the grid is a whole sample but for the rounding of times and
    // rates: within a millionth of a sample counts as on it.
    let at = |s: f64| ((s - t0) * fs_hz).max(0.0);
    let start = ((at(from_s) + 1e-6).floor() as usize).min(len);
    let end = (((at(to_s) - 1e-6).ceil() as usize) + 1).min(len);
    start..end.max(start)
}

/// Ranges in increasing order with those that touch or overlap joined.
pub(super) fn merged(mut ranges: Vec<std::ops::Range<usize>>) -> Vec<std::ops::Range<usize>> {
    ranges.sort_by_key(|r| r.start);
    let mut out: Vec<std::ops::Range<usize>> = Vec::with_capacity(ranges.len());
    for r in ranges {
        match out.last_mut() {
            Some(last) if r.start <= last.end => last.end = last.end.max(r.end),
            _ => out.push(r),
        }
    }
    out
}

/// Readings at times `t` linearly interpolated onto a steady grid at `fs_hz` from `t[0]`.
#[cfg(test)]
pub(super) fn resample(t: &[f64], acc: &[Vec3], fs_hz: f64) -> Vec<Vec3> {
    at_places(acc, &places(t, steady_times(t, fs_hz)))
}

/// The times of a steady grid at `fs_hz` from `t[0]` to the last of `t` (two or more).
pub(super) fn steady_times(t: &[f64], fs_hz: f64) -> impl Iterator<Item = f64> + '_ {
    // Within a millionth of a sample of the last reading counts as reaching it: times
    // written in ticks, counters over a rate or scientific notation round a little short.
    let n = ((t[t.len() - 1] - t[0]) * fs_hz + 1e-6).floor() as usize + 1;
    (0..n).map(move |k| t[0] + k as f64 / fs_hz)
}

/// Readings `v` at increasing times `t` (two or more) linearly interpolated at the
/// increasing times `at`, held at the ends.
pub(super) fn interpolate(t: &[f64], v: &[Vec3], at: impl Iterator<Item = f64>) -> Vec<Vec3> {
    at_places(v, &places(t, at))
}

/// For each of the increasing times `at`: the index `j` of the reading at or before it in
/// the increasing times `t` (two or more), and the fraction of the way to reading `j + 1`,
/// held at the ends.
pub(super) fn places(t: &[f64], at: impl Iterator<Item = f64>) -> Vec<(usize, f64)> {
    let mut j = 0;
    at.map(|x| {
        while j + 2 < t.len() && t[j + 1] < x {
            j += 1;
        }
        (j, ((x - t[j]) / (t[j + 1] - t[j])).clamp(0.0, 1.0))
    })
    .collect()
}

/// The readings `v` at `places` (from [`places`] on their times).
pub(super) fn at_places(v: &[Vec3], places: &[(usize, f64)]) -> Vec<Vec3> {
    at_places_averaged(v, places, 1)
}

/// The readings `v` at `places`, each `k` in a row averaged into one (a last group of fewer
/// left out): the full-rate grid is never held.
pub(super) fn at_places_averaged(v: &[Vec3], places: &[(usize, f64)], k: usize) -> Vec<Vec3> {
    let at = |&(j, f): &(usize, f64)| v[j] * (1.0 - f) + v[j + 1] * f;
    if k == 1 {
        return places.iter().map(at).collect();
    }
    places
        .chunks_exact(k)
        .map(|group| group.iter().map(at).sum::<Vec3>() / k as f64)
        .collect()
}
