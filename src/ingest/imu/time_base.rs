//! A recording's times checked: time never going back, its rate from the median step, the
//! pauses bridged or marked as gaps, a wrapping counter unwrapped, a repeated reading left
//! out.

use super::rows::Rows;
use super::{problem, MAX_GAP_S, MAX_PAUSED_SHARE, MAX_PAUSE_S};
use crate::model::imu::{Vec3, MIN_RATE_HZ};
use crate::problem::InvalidInput;

/// The rows (and the gravity channel on their times) without the readings whose time is
/// the one before's, and how many there were: a logging phone writes its last reading
/// again around a drop of samples (seen in real exports), and a repeated time would read
/// as time standing still. Time going backwards is still refused by [`check_time`].
pub(super) fn without_repeated_times(
    mut rows: Rows,
    gravity: Option<Vec<Vec3>>,
) -> (Rows, Option<Vec<Vec3>>, usize) {
    let keep: Vec<bool> = (0..rows.t.len())
        .map(|i| i == 0 || rows.t[i] != rows.t[i - 1])
        .collect();
    let repeated = keep.iter().filter(|k| !**k).count();
    if repeated == 0 {
        return (rows, gravity, 0);
    }
    fn kept<T: Copy>(v: &[T], keep: &[bool]) -> Vec<T> {
        v.iter()
            .zip(keep)
            .filter(|(_, k)| **k)
            .map(|(x, _)| *x)
            .collect()
    }
    rows.t = kept(&rows.t, &keep);
    rows.acc = kept(&rows.acc, &keep);
    rows.gyro = rows.gyro.map(|g| kept(&g, &keep));
    (rows, gravity.map(|g| kept(&g, &keep)), repeated)
}

/// A time counter that wraps at `period` made to keep counting.
pub(super) fn unwrap_counter(t: &mut [f64], period: f64) {
    let mut offset = 0.0;
    for i in 1..t.len() {
        if t[i] + offset < t[i - 1] - period / 2.0 {
            offset += period;
        }
        t[i] += offset;
    }
}

/// A recording's time base: its rate, and the pauses between readings that are not
/// bridged (each its last time before and first time after).
pub(super) struct TimeBase {
    pub(super) fs_hz: f64,
    pub(super) gaps: Vec<(f64, f64)>,
}

/// The time base (the rate from the median step) after checking that time never goes back
/// and that the readings come fast enough (a time repeated is a reading written twice,
/// not a step). A pause of more than [`MAX_GAP_S`] is
/// not refused: it is a gap of the timeline, which no stride crosses. A pause of more than
/// [`MAX_PAUSE_S`], or pauses adding up to more than [`MAX_PAUSED_SHARE`] of the recording,
/// are refused: the steady time base would be mostly filled in.
pub(super) fn check_time(t: &[f64], header_index: usize) -> Result<TimeBase, InvalidInput> {
    if t.len() < 2 {
        return Err(problem(
            None,
            None,
            "the file has fewer than two readings: upload a whole recording".into(),
        ));
    }
    let line = |i: usize| Some((header_index + 2 + i) as u64);
    let mut steps = Vec::with_capacity(t.len() - 1);
    let mut gaps = Vec::new();
    for i in 1..t.len() {
        let dt = t[i] - t[i - 1];
        if dt < 0.0 {
            return Err(problem(line(i), None, format!("time goes backwards ({:.6} s after {:.6} s): export the recording again without editing it", t[i], t[i - 1])));
        }
        if dt == 0.0 {
            // A reading written again with its time: left out by the caller.
            continue;
        }
        if dt > MAX_PAUSE_S {
            return Err(problem(line(i), None, format!("a pause of {dt:.1} s in the readings (more than {MAX_PAUSE_S} s): upload the parts before and after it as two recordings")));
        }
        if dt > MAX_GAP_S {
            gaps.push((t[i - 1], t[i]));
        } else {
            steps.push(dt);
        }
    }
    if steps.is_empty() && gaps.is_empty() {
        return Err(problem(
            None,
            None,
            "every reading has the same time: export the recording again without editing it".into(),
        ));
    }
    if steps.is_empty() {
        return Err(problem(None, None, format!("every pause between readings is longer than {MAX_GAP_S} s: record at {MIN_RATE_HZ} Hz or more")));
    }
    let paused: f64 = gaps.iter().map(|(a, b)| b - a).sum();
    let total = t[t.len() - 1] - t[0];
    if paused > MAX_PAUSED_SHARE * total {
        return Err(problem(None, None, format!("the readings pause for {paused:.1} s of the recording's {total:.1} s (more than {:.0} %): the sensor lost its connection; record again closer to the phone", 100.0 * MAX_PAUSED_SHARE)));
    }
    // The median step: the middle one in order, found without sorting them all.
    let middle = steps.len() / 2;
    let (_, median, _) = steps.select_nth_unstable_by(middle, f64::total_cmp);
    let fs_hz = 1.0 / *median;
    if fs_hz < MIN_RATE_HZ {
        return Err(problem(None, None, format!("the sample rate is {fs_hz:.1} Hz: set the app to record at {MIN_RATE_HZ} Hz or more")));
    }
    Ok(TimeBase { fs_hz, gaps })
}
