//! Gait events and the stride cycle (docs/model.md#gait-and-stride): stance detection from the vertical GRF,
//! hoof contacts from a hoof marker, stride time, and placing the hind limb's cycle on the
//! fore limb's.
//!
//! Sample indices are 0-based; an interval `[start, end)` excludes `end`.

use serde::{Deserialize, Serialize};

use super::Vec2;

/// Walk: each stance occupies about 62.5% of the stride (docs/model.md#gait-and-stride).
pub const WALK_DUTY_FACTOR: f64 = 0.625;

/// Gaps below the threshold shorter than this inside one stance are noise, not a lift-off.
const MERGE_GAP_S: f64 = 0.02;
/// A loading shorter than this is a spike, not a stance.
const MIN_STANCE_S: f64 = 0.05;

/// One interval of ground contact, samples `[start, end)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Interval {
    pub start: usize,
    pub end: usize,
}

impl Interval {
    pub fn len(&self) -> usize {
        self.end - self.start
    }

    pub fn is_empty(&self) -> bool {
        self.end <= self.start
    }

    pub fn overlaps(&self, other: &Interval) -> bool {
        self.start < other.end && other.start < self.end
    }
}

/// Stances of a hoof: runs where the vertical GRF exceeds `threshold_n`, with gaps shorter
/// than 20 ms merged and loadings shorter than 50 ms dropped.
pub fn stances(grf_z_n: &[f64], threshold_n: f64, fs_hz: f64) -> Vec<Interval> {
    let above: Vec<bool> = grf_z_n.iter().map(|&f| f > threshold_n).collect();
    runs(&above, fs_hz)
}

/// Runs of `true` with short gaps merged and short runs dropped.
fn runs(flags: &[bool], fs_hz: f64) -> Vec<Interval> {
    let merge_gap = (MERGE_GAP_S * fs_hz).round() as usize;
    let min_len = ((MIN_STANCE_S * fs_hz).round() as usize).max(1);
    let mut raw: Vec<Interval> = Vec::new();
    let mut start = None;
    for (i, &f) in flags.iter().enumerate() {
        match (f, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                raw.push(Interval { start: s, end: i });
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        raw.push(Interval {
            start: s,
            end: flags.len(),
        });
    }
    let mut merged: Vec<Interval> = Vec::new();
    for iv in raw {
        match merged.last_mut() {
            Some(last) if iv.start - last.end <= merge_gap => last.end = iv.end,
            _ => merged.push(iv),
        }
    }
    merged.retain(|iv| iv.len() >= min_len);
    merged
}

/// Hoof contacts from a hoof marker (docs/model.md#gait-and-stride, "successive ground contacts of the same
/// hoof marker"): runs where the marker's speed is below 10% of its peak speed in the trial
/// (at least 0.05 m/s), lasting at least 50 ms. `positions` should be filtered.
pub fn marker_contacts(positions: &[Vec2], fs_hz: f64) -> Vec<Interval> {
    if positions.len() < 3 {
        return Vec::new();
    }
    let speed: Vec<f64> = (0..positions.len())
        .map(|i| {
            let a = positions[i.saturating_sub(1)];
            let b = positions[(i + 1).min(positions.len() - 1)];
            let steps = ((i + 1).min(positions.len() - 1) - i.saturating_sub(1)) as f64;
            (b - a).norm() * fs_hz / steps
        })
        .collect();
    let peak = speed.iter().copied().fold(0.0, f64::max);
    let threshold = (0.1 * peak).max(0.05);
    let slow: Vec<bool> = speed.iter().map(|&s| s < threshold).collect();
    runs(&slow, fs_hz)
}

/// Strike times (s) from contacts: the start of each contact that does not begin at the
/// first sample (a hoof already down when recording starts has no observed strike).
pub fn strikes(contacts: &[Interval], fs_hz: f64) -> Vec<f64> {
    contacts
        .iter()
        .filter(|c| c.start > 0)
        .map(|c| c.start as f64 / fs_hz)
        .collect()
}

/// Where the stride time came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum StrideTimeSource {
    /// The trial's `stride_time_s`.
    Metadata,
    /// Successive strikes of the same hoof marker.
    Kinematics,
    /// `stance time / 0.625`: an estimate, flagged as such.
    DutyFactor,
}

/// The first interval between successive strikes of the same hoof (s), from the fore
/// hoof's strikes if it has two, else the hind's.
pub fn stride_time_from_strikes(fore_strikes_s: &[f64], hind_strikes_s: &[f64]) -> Option<f64> {
    [fore_strikes_s, hind_strikes_s]
        .iter()
        .find(|s| s.len() >= 2)
        .map(|s| s[1] - s[0])
}

/// The hind limb's phase on the fore cycle: `(t_hind − t_fore) / T mod 1`, in [0, 1).
pub fn hind_phase(t_fore_strike_s: f64, t_hind_strike_s: f64, stride_time_s: f64) -> f64 {
    ((t_hind_strike_s - t_fore_strike_s) / stride_time_s).rem_euclid(1.0)
}

/// Place one stride of the hind limb (its own cycle, starting at its strike) on the fore
/// cycle: `out[n] = hind[(n − round(phase·N)) mod N]`.
pub fn place_on_fore_cycle(hind_cycle: &[f64], phase: f64) -> Vec<f64> {
    let n = hind_cycle.len();
    if n == 0 {
        return Vec::new();
    }
    let shift = ((phase * n as f64).round() as usize) % n;
    (0..n).map(|i| hind_cycle[(i + n - shift) % n]).collect()
}

/// Samples in one stride: `N = round(T · fs)`.
pub fn stride_samples(stride_time_s: f64, fs_hz: f64) -> usize {
    (stride_time_s * fs_hz).round() as usize
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn stances_are_found_above_the_threshold_with_noise_gaps_merged() {
        let fs = 100.0;
        let mut f = vec![0.0; 200];
        for v in f.iter_mut().take(80).skip(20) {
            *v = 500.0;
        }
        f[50] = 10.0; // a one-sample dip: noise, same stance
        f[150] = 900.0; // a one-sample spike: not a stance
        for v in f.iter_mut().take(190).skip(120) {
            if *v == 0.0 {
                *v = 300.0;
            }
        }
        let s = stances(&f, 50.0, fs);
        assert_eq!(
            s,
            vec![
                Interval { start: 20, end: 80 },
                Interval {
                    start: 120,
                    end: 190
                }
            ]
        );
    }

    #[test]
    fn a_stance_running_to_the_end_is_kept_open_ended() {
        let f = [0.0, 0.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0];
        assert_eq!(
            stances(&f, 50.0, 100.0),
            vec![Interval { start: 2, end: 8 }]
        );
    }

    #[test]
    fn a_hoof_marker_that_stops_twice_gives_two_strikes_one_stride_apart() {
        // A hoof at rest for 0.6 s, then swinging 1.6 m forward in 0.4 s, every second.
        let fs = 200.0;
        let pos: Vec<Vec2> = (0..500)
            .map(|i| {
                let t = i as f64 / fs;
                let k = t.floor();
                let c = t - k;
                let y = if c < 0.6 {
                    1.6 * k
                } else {
                    let u = (c - 0.6) / 0.4;
                    1.6 * k
                        + 1.6
                            * (u - (2.0 * std::f64::consts::PI * u).sin()
                                / (2.0 * std::f64::consts::PI))
                };
                Vec2::new(y, 0.0)
            })
            .collect();
        let contacts = marker_contacts(&pos, fs);
        let s = strikes(&contacts, fs);
        // Strikes at 1.0 s and 2.0 s; the contact from 0 s has no observed strike.
        assert!(s.len() >= 2, "{contacts:?}");
        assert_relative_eq!(s[1] - s[0], 1.0, epsilon = 0.02);
        assert_relative_eq!(
            stride_time_from_strikes(&s, &[]).unwrap(),
            1.0,
            epsilon = 0.02
        );
    }

    #[test]
    fn hind_phase_wraps_into_one_cycle() {
        assert_relative_eq!(hind_phase(0.2, 1.025, 1.1), 0.75, epsilon = 1e-12);
        assert_relative_eq!(hind_phase(1.0, 0.725, 1.1), 0.75, epsilon = 1e-12);
    }

    #[test]
    fn the_hind_cycle_is_delayed_by_its_phase() {
        let hind = [1.0, 2.0, 3.0, 4.0];
        // Hind strikes at 75% of the fore cycle: fore sample 3 is hind sample 0.
        assert_eq!(place_on_fore_cycle(&hind, 0.75), vec![2.0, 3.0, 4.0, 1.0]);
        assert_eq!(place_on_fore_cycle(&hind, 0.0), hind.to_vec());
    }

    #[test]
    fn stride_samples_round() {
        assert_eq!(stride_samples(1.1, 200.0), 220);
        assert_eq!(stride_samples(1.1025, 200.0), 221);
    }
}
