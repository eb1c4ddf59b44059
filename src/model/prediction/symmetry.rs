//! The GRF symmetry of a horse (docs/model.md#profile-metrics): the symmetry index of the
//! mean peak vertical fore GRF of its left and right trials, and of the hind likewise, and
//! the flag "possibly unsound" when either is above [`SOUND_SI_PCT`].

use serde::{Deserialize, Serialize};

use super::{mean, HorseData, TrialSummary};
use crate::model::Side;

/// Soundness threshold on the GRF symmetry index, % (docs/model.md#profile-metrics: sound horses are above
/// 95% symmetric).
pub const SOUND_SI_PCT: f64 = 5.0;

/// The GRF symmetry of a horse's left and right trials (docs/model.md#profile-metrics).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Symmetry {
    /// `SI = |L − R| / (0.5 (L + R)) · 100 %` of the mean peak vertical fore GRF per side.
    pub si_fore_pct: Option<f64>,
    /// The same for the hind hooves.
    pub si_hind_pct: Option<f64>,
    /// Mean peak vertical GRF of the left trials' fore hoof, N.
    pub left_fore_peak_n: f64,
    pub right_fore_peak_n: f64,
    pub left_hind_peak_n: f64,
    pub right_hind_peak_n: f64,
    pub left_trials: usize,
    pub right_trials: usize,
    /// Either index above [`SOUND_SI_PCT`].
    pub possibly_unsound: bool,
    /// The larger of the two indices, %.
    pub si_max_pct: Option<f64>,
    pub note: String,
}

/// The symmetry of a horse with trials on both sides (`None` otherwise). The horse is
/// flagged when the fore or the hind index exceeds 5 %: a lameness of either pair of
/// limbs shows in its own GRFs.
pub fn symmetry(horse: &HorseData) -> Option<Symmetry> {
    let peaks: Vec<SidePeaks> = horse
        .trials
        .iter()
        .map(|t: &TrialSummary| SidePeaks {
            side: t.side,
            fore_grf_z_peak_n: t.fore_grf_z_peak_n,
            hind_grf_z_peak_n: t.hind_grf_z_peak_n,
        })
        .collect();
    symmetry_of(&peaks)
}

/// One trial's peak vertical GRFs, N, and the side it observed: what symmetry reads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SidePeaks {
    pub side: Side,
    pub fore_grf_z_peak_n: f64,
    pub hind_grf_z_peak_n: f64,
}

/// The symmetry of any set of trials' peaks (a horse's, or one day's for its history),
/// `None` unless both sides are among them.
pub fn symmetry_of(trials: &[SidePeaks]) -> Option<Symmetry> {
    let side_mean = |side: Side, f: fn(&SidePeaks) -> f64| {
        let v: Vec<f64> = trials
            .iter()
            .filter(|t| t.side == side)
            .map(f)
            .filter(|v| v.is_finite())
            .collect();
        mean(v.iter().copied()).map(|m| (m, v.len()))
    };
    let (lf, nl) = side_mean(Side::Left, |t| t.fore_grf_z_peak_n)?;
    let (rf, nr) = side_mean(Side::Right, |t| t.fore_grf_z_peak_n)?;
    let (lh, _) = side_mean(Side::Left, |t| t.hind_grf_z_peak_n)?;
    let (rh, _) = side_mean(Side::Right, |t| t.hind_grf_z_peak_n)?;
    let si_fore = crate::model::metrics::symmetry_index_pct(lf, rf);
    let si_hind = crate::model::metrics::symmetry_index_pct(lh, rh);
    let si_max = match (si_fore, si_hind) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    };
    let possibly_unsound = si_max.is_some_and(|s| s > SOUND_SI_PCT);
    let fmt = |v: Option<f64>| v.map_or("unknown".to_string(), |v| format!("{v:.1}%"));
    let note = if possibly_unsound {
        format!(
            "possibly unsound: GRF symmetry index fore {}, hind {} (sound horses are below {SOUND_SI_PCT}%); have the horse examined",
            fmt(si_fore),
            fmt(si_hind)
        )
    } else {
        format!(
            "GRF symmetry index fore {}, hind {}: below {SOUND_SI_PCT}%",
            fmt(si_fore),
            fmt(si_hind)
        )
    };
    Some(Symmetry {
        si_fore_pct: si_fore,
        si_hind_pct: si_hind,
        left_fore_peak_n: lf,
        right_fore_peak_n: rf,
        left_hind_peak_n: lh,
        right_hind_peak_n: rh,
        left_trials: nl,
        right_trials: nr,
        possibly_unsound,
        si_max_pct: si_max,
        note,
    })
}

/// A horse's soundness as the lists show it: from its symmetry, if it has one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Soundness {
    /// Both indices within [`SOUND_SI_PCT`].
    Sound,
    /// An index above it.
    PossiblyUnsound,
    /// No symmetry: it needs processed trials of both sides.
    Unknown,
}

impl Soundness {
    pub fn of(s: Option<&Symmetry>) -> Soundness {
        match s {
            Some(s) if s.si_max_pct.is_some() && s.possibly_unsound => Soundness::PossiblyUnsound,
            Some(s) if s.si_max_pct.is_some() => Soundness::Sound,
            _ => Soundness::Unknown,
        }
    }

    /// Its short key (a CSV column, a filter's value).
    pub fn key(self) -> &'static str {
        match self {
            Soundness::Sound => "sound",
            Soundness::PossiblyUnsound => "possibly_unsound",
            Soundness::Unknown => "unknown",
        }
    }

    /// In words, as a list's cell: "Sound", "Possibly unsound", "Not known".
    pub fn in_words(self) -> &'static str {
        match self {
            Soundness::Sound => "Sound",
            Soundness::PossiblyUnsound => "Possibly unsound",
            Soundness::Unknown => "Not known",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::model::prediction::test_support;

    fn trial(side: Side, fore: f64, hind: f64) -> TrialSummary {
        TrialSummary {
            side,
            fore_grf_z_peak_n: fore,
            hind_grf_z_peak_n: hind,
            ..test_support::trial(&format!("{side:?}-{fore}"))
        }
    }

    fn horse(trials: Vec<TrialSummary>) -> HorseData {
        test_support::horse("h", "Arab", 450.0, trials)
    }

    #[test]
    fn the_index_of_known_peaks_follows_its_formula() {
        // Left fore 1000 and 1100 N (mean 1050), right fore 950 N:
        // SI = |1050 − 950| / (0.5 · (1050 + 950)) · 100 = 100 / 1000 · 100 = 10 %.
        let h = horse(vec![
            trial(Side::Left, 1000.0, 800.0),
            trial(Side::Left, 1100.0, 800.0),
            trial(Side::Right, 950.0, 800.0),
        ]);
        let s = symmetry(&h).expect("both sides");
        assert!((s.si_fore_pct.expect("positive peaks") - 10.0).abs() < 1e-12);
        assert_eq!(s.si_hind_pct, Some(0.0));
        assert_eq!((s.left_fore_peak_n, s.right_fore_peak_n), (1050.0, 950.0));
        assert_eq!((s.left_trials, s.right_trials), (2, 1));
        assert!((s.si_max_pct.expect("two indices") - 10.0).abs() < 1e-12);
        assert!(s.possibly_unsound, "10 % is above 5 %");
        assert!(s.note.starts_with("possibly unsound"), "{}", s.note);
    }

    #[test]
    fn a_small_difference_is_sound_and_the_larger_index_counts() {
        // Fore 1000 vs 980: 20 / 990 · 100 = 2.0202 %; hind 800 vs 770: 30 / 785 · 100 = 3.8217 %.
        let h = horse(vec![
            trial(Side::Left, 1000.0, 800.0),
            trial(Side::Right, 980.0, 770.0),
        ]);
        let s = symmetry(&h).expect("both sides");
        assert!((s.si_fore_pct.expect("fore") - 2000.0 / 990.0).abs() < 1e-12);
        assert!((s.si_hind_pct.expect("hind") - 3000.0 / 785.0).abs() < 1e-12);
        assert_eq!(s.si_max_pct, s.si_hind_pct);
        assert!(!s.possibly_unsound);
        assert!(s.note.contains("below 5%"), "{}", s.note);
    }

    #[test]
    fn one_side_only_has_no_symmetry() {
        assert_eq!(
            symmetry(&horse(vec![trial(Side::Left, 1000.0, 800.0)])),
            None
        );
        assert_eq!(symmetry(&horse(vec![])), None);
    }
}
