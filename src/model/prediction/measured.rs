//! The profile of a horse measured with a phone on the saddle (docs/model.md#field-measurement):
//! its recordings' profiles, scaled to the prediction's load, anchored, averaged.
//!
//! `F(t) = m_load · (g + a_v(t))` is proportional to the load's mass, so a recording made
//! for the reference 12 kg gives the profile under any load by `load_kg / 12`, exactly
//! (no back model between). Each recording's stride mean is then moved to the load's
//! weight (docs/model.md#weight-anchor), as every profile of a prediction is: what remains
//! of the phone's gain and of its gravity estimate goes so.

use super::data::RecordingSummary;
use super::profile::anchor_profile_101;
use super::uncertainty::{summarise, Band, Members, Uncertainty, UncertaintyBasis};
use super::{Profile, PROFILE_POINTS};
use crate::model::back::load_weight_n;
use crate::model::metrics::ProfileMetrics;

/// One recording's profile under `load_kg`, anchored.
fn scaled(r: &RecordingSummary, load_kg: f64) -> Vec<f64> {
    let s = load_kg / r.load_kg;
    let mut p: Vec<f64> = r.force_n.iter().map(|v| v * s).collect();
    anchor_profile_101(&mut p, load_weight_n(load_kg));
    p
}

/// The mean profile, metrics and spread of the horse's recordings (non-empty, usable)
/// under `load_kg`. Over two or more recordings the spread is theirs; of one, it is the
/// recording's stride-to-stride spread: the band is its profile ± one standard deviation
/// of the strides at each point, and the metrics' spreads are not known.
pub(super) fn measured_summary(
    recordings: &[&RecordingSummary],
    load_kg: f64,
) -> Option<(Profile, ProfileMetrics, Uncertainty)> {
    let members = Members {
        profiles: recordings.iter().map(|r| scaled(r, load_kg)).collect(),
        stride_times_s: recordings.iter().map(|r| r.stride_time_s).collect(),
    };
    if let [one] = recordings {
        let note = "the stride-to-stride spread of the horse's one phone recording (± one standard deviation); a second recording, on another day, would show how much the horse itself varies";
        let (profile, metrics, mut u) =
            summarise(&members, load_kg, UncertaintyBasis::Strides, note)?;
        let s = load_kg / one.load_kg;
        let band = |sign: f64| -> Vec<f64> {
            (0..PROFILE_POINTS)
                .map(|i| profile.back_force_n[i] + sign * s * one.spread_n[i])
                .collect()
        };
        u.n = one.strides;
        u.band = Some(Band {
            lower_n: band(-1.0),
            upper_n: band(1.0),
        });
        return Some((profile, metrics, u));
    }
    let note = "spread over the horse's phone recordings; it does not include the phone's own error (docs/model.md#field-measurement)";
    summarise(&members, load_kg, UncertaintyBasis::Recordings, note)
}

/// What a measured prediction assumed, in words.
pub(super) fn measured_sentences(recordings: &[&RecordingSummary], load_kg: f64) -> Vec<String> {
    let strides: usize = recordings.iter().map(|r| r.strides).sum();
    let ids: Vec<&str> = recordings.iter().map(|r| r.trial_id.as_str()).collect();
    vec![
        format!(
            "profile: measured with a phone or motion sensor strapped to the saddle, on {} recording(s) of {strides} strides in all ({}): the force under a rigid load that moves with the saddle, F = m·(g + a_v), a_v its vertical acceleration (docs/model.md#field-measurement)",
            recordings.len(),
            ids.join(", ")
        ),
        format!(
            "scaled from the recordings' {} kg reference load to {load_kg} kg: that force is proportional to the load's mass",
            recordings.first().map_or(12.0, |r| r.load_kg)
        ),
        "weight anchor (docs/model.md#weight-anchor): each recording's stride mean moved to the load's weight (load_kg × 9.80665 N), which removes what is left of the phone's gain".to_string(),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 9.80665;

    fn recording(id: &str, amp: f64, spread: f64) -> RecordingSummary {
        let force_n: Vec<f64> = (0..PROFILE_POINTS)
            .map(|i| 12.0 * G * 1.001 + amp * (4.0 * std::f64::consts::PI * i as f64 / 100.0).cos())
            .collect();
        RecordingSummary {
            trial_id: id.into(),
            force_n,
            spread_n: vec![spread; PROFILE_POINTS],
            load_kg: 12.0,
            stride_time_s: 1.25,
            strides: 60,
        }
    }

    #[test]
    fn one_recording_scales_to_the_load_anchors_and_bands_by_its_strides() {
        let r = recording("a", 14.0, 2.0);
        let (p, m, u) = measured_summary(&[&r], 60.0).expect("usable");
        // × 5 and anchored: the mean is 60 kg's weight (the 0.1 % gain gone), the swing 5 × 14 N.
        let mean = p.back_force_n[..100].iter().sum::<f64>() / 100.0;
        assert!((mean - 60.0 * G).abs() < 1e-9, "{mean}");
        assert!((m.peak_n - (60.0 * G + 70.0)).abs() < 1e-6, "{}", m.peak_n);
        assert!(m.peak_n >= 60.0 * G);
        assert_eq!((u.basis, u.n), (UncertaintyBasis::Strides, 60));
        let band = u.band.expect("the strides' band");
        assert!((band.upper_n[10] - band.lower_n[10] - 2.0 * 5.0 * 2.0).abs() < 1e-9);
        assert_eq!(u.sd.peak_n, None);
    }

    #[test]
    fn two_recordings_average_and_spread_over_recordings() {
        let (a, b) = (recording("a", 10.0, 1.0), recording("b", 14.0, 1.0));
        let (p, m, u) = measured_summary(&[&a, &b], 12.0).expect("usable");
        assert_eq!((u.basis, u.n), (UncertaintyBasis::Recordings, 2));
        assert!((m.peak_n - (12.0 * G + 12.0)).abs() < 1e-6, "{}", m.peak_n);
        // Sample SD of two peaks 4 N apart (12·g + 10 and 12·g + 14): 4/√2.
        assert!((u.sd.peak_n.expect("two") - 4.0 / 2f64.sqrt()).abs() < 1e-6);
        assert_eq!(p.back_force_n.len(), PROFILE_POINTS);
    }
}
