//! How a horse's phone recordings agree with its lab fit (docs/model.md#field-agreement):
//! the field method calibrated against the lab on the same horse.
//!
//! Both profiles are the force under the same load over one stride, 101 points. Their
//! phase 0 differs (the lab's is the observed fore hoof's strike, the phone's the lowest
//! force, since a phone sees no hoof), so the phone's profile is turned round the stride
//! to the shift where it correlates best with the lab's, and compared there: Pearson `r`,
//! the RMS difference, and the peak difference (phone minus lab, which no shift changes).

use serde::{Deserialize, Serialize};

use super::PROFILE_POINTS;
use crate::model::stats::{pearson, rmse};

/// The agreement of the phone's profile with the lab fit's, under one load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct FieldAgreement {
    /// Pearson `r` of the two profiles at the best shift.
    pub r: f64,
    /// RMS of phone − lab at that shift, N.
    pub rmse_n: f64,
    /// Peak of the phone's profile minus the lab's, N.
    pub peak_difference_n: f64,
    /// How far round the stride the phone's profile was turned, % of the stride (0–99).
    pub phase_shift_pct: f64,
    /// The phone recordings compared.
    pub recordings: usize,
}

/// `phone` (101 points) turned round the stride by `shift` points: point `i` of the answer
/// is point `i + shift` of the stride (the 101st repeats the first).
fn turned(phone: &[f64], shift: usize) -> Vec<f64> {
    let n = PROFILE_POINTS - 1;
    (0..n).map(|i| phone[(i + shift) % n]).collect()
}

/// No variation worth correlating: a range below 10⁻⁹ of the values' size (rounding).
fn flat(x: &[f64]) -> bool {
    let low = x.iter().copied().fold(f64::INFINITY, f64::min);
    let high = peak(x);
    !(high - low > 1e-9 * high.abs().max(low.abs()))
}

fn peak(x: &[f64]) -> f64 {
    x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// The agreement of `phone` with `lab` (both 101 points, the same load); `None` when either
/// is not 101 finite points or has no variation.
pub fn agreement(lab: &[f64], phone: &[f64], recordings: usize) -> Option<FieldAgreement> {
    if lab.len() != PROFILE_POINTS || phone.len() != PROFILE_POINTS || flat(lab) || flat(phone) {
        return None;
    }
    let lab = &lab[..PROFILE_POINTS - 1];
    let (shift, r) = (0..PROFILE_POINTS - 1)
        .filter_map(|s| pearson(lab, &turned(phone, s)).map(|(r, _)| (s, r)))
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    let best = turned(phone, shift);
    Some(FieldAgreement {
        r,
        rmse_n: rmse(&best, lab),
        peak_difference_n: peak(&best) - peak(lab),
        phase_shift_pct: shift as f64,
        recordings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn closed(x: Vec<f64>) -> Vec<f64> {
        let mut x = x;
        x.push(x[0]);
        x
    }

    fn wave(phase: f64, amp: f64) -> Vec<f64> {
        closed(
            (0..100)
                .map(|i| {
                    let w = 2.0 * std::f64::consts::PI * (i as f64 + phase) / 100.0;
                    117.7 + amp * (2.0 * w).sin() + 0.3 * amp * w.cos()
                })
                .collect(),
        )
    }

    #[test]
    fn the_same_profile_started_elsewhere_agrees_fully_at_its_shift() {
        // The phone's profile starts 30 points later round the stride: turned by 70 it
        // is the lab's again.
        let lab = wave(0.0, 15.0);
        let phone = wave(30.0, 15.0);
        let a = agreement(&lab, &phone, 1).expect("finite");
        assert!((a.r - 1.0).abs() < 1e-12, "{a:?}");
        assert!(a.rmse_n < 1e-9, "{a:?}");
        assert_eq!(a.phase_shift_pct, 70.0);
        assert!(a.peak_difference_n.abs() < 1e-9);
    }

    #[test]
    fn a_larger_swing_shows_as_the_peak_difference_and_rmse() {
        // Amplitude 15 against 12 N: the phone's peak is higher by 3 · max(sin 2w + 0.3 cos w).
        let lab = wave(0.0, 12.0);
        let phone = wave(0.0, 15.0);
        let a = agreement(&lab, &phone, 2).expect("finite");
        assert_eq!(a.phase_shift_pct, 0.0);
        assert!((a.r - 1.0).abs() < 1e-12);
        let unit = peak(&wave(0.0, 1.0)) - 117.7;
        assert!((a.peak_difference_n - 3.0 * unit).abs() < 1e-9, "{a:?}");
        // RMS of 3·(sin 2w + 0.3 cos w) over whole periods: 3·√((1 + 0.09)/2).
        assert!(
            (a.rmse_n - 3.0 * (1.09f64 / 2.0).sqrt()).abs() < 1e-9,
            "{a:?}"
        );
        assert_eq!(a.recordings, 2);
    }

    #[test]
    fn a_flat_or_short_profile_has_no_agreement() {
        assert_eq!(agreement(&vec![117.7; 101], &wave(0.0, 1.0), 1), None);
        assert_eq!(agreement(&wave(0.0, 1.0)[..50], &wave(0.0, 1.0), 1), None);
    }
}
