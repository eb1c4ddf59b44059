//! Clipping: the stretches where an axis of the sensor sat at its range's end (flat tops),
//! whose peaks are lost.

use super::MIN_FLAT_TOPS;
use crate::model::imu::Vec3;

/// The runs of readings (row ranges) where an axis sits at its extreme, for each axis and
/// extreme that does so [`MIN_FLAT_TOPS`] times or more: the sensor's range was too small
/// for the motion (flat tops), so the peaks there are lost. Two passes over the readings:
/// the axes' extremes, then the runs at all six.
pub(super) fn clipped_runs(acc: &[Vec3]) -> Vec<std::ops::Range<usize>> {
    // Each axis's highest and lowest reading.
    let mut extremes = [[f64::NEG_INFINITY, f64::INFINITY]; 3];
    for a in acc {
        for (axis, [max, min]) in extremes.iter_mut().enumerate() {
            *max = max.max(a[axis]);
            *min = min.min(a[axis]);
        }
    }
    let mut tops: [FlatTops; 6] = Default::default();
    for (i, a) in acc.iter().enumerate() {
        for axis in 0..3 {
            for e in 0..2 {
                tops[2 * axis + e].see(i, a[axis] == extremes[axis][e]);
            }
        }
    }
    let mut runs = Vec::new();
    for axis in 0..3 {
        // A constant axis has no tops to be flat: nothing to judge.
        if extremes[axis][0] == extremes[axis][1] {
            continue;
        }
        for e in 0..2 {
            let mut top = std::mem::take(&mut tops[2 * axis + e]);
            top.see(acc.len(), false);
            if top.runs.len() >= MIN_FLAT_TOPS {
                runs.extend(top.runs);
            }
        }
    }
    runs
}

/// Stretches of at least three readings in a row at exactly an axis's extreme: a moving
/// signal passes its extreme in one reading or two, a clipped one stays there.
#[derive(Debug, Clone, Default)]
pub(super) struct FlatTops {
    pub(super) run: usize,
    pub(super) runs: Vec<std::ops::Range<usize>>,
}

impl FlatTops {
    /// Reading `i`, at the extreme or not.
    pub(super) fn see(&mut self, i: usize, at_extreme: bool) {
        if at_extreme {
            self.run += 1;
            return;
        }
        if self.run >= 3 {
            self.runs.push(i - self.run..i);
        }
        self.run = 0;
    }
}
