//! A horse's history over time (docs/api.md#horse-history): its body mass from
//! each recorded change on, each processed trial's dynamic load factor on the day it was
//! recorded, and the GRF symmetry index of each day with trials of both sides.
//!
//! Pure: the service reads the rows ([`crate::service::horses::history`]) and
//! [`HorseHistory::new`] puts them together; the plot ([`crate::plot::history_plot_svg`])
//! and the API answer both show this one value.
//!
//! - **When.** A trial counts at its `recorded_at` (normalised by
//!   [`crate::ingest::metadata::normalise_recorded_at`]: a date, a local date-time, or a
//!   UTC one); a trial with no recording time at its upload time, and it says so
//!   ([`DatedBy::Uploaded`]).
//! - **Trials left out of predictions** (excluded by a person) stay in [`HorseHistory::trials`]
//!   with `excluded: true`, so the plot can show them apart (hollow marks); they are left
//!   out of the symmetry, as they are of the horse's own symmetry and predictions.
//! - **Symmetry per day** is [`symmetry_of`] over that day's trials (by the first ten
//!   characters of their time, `YYYY-MM-DD`): the same index as the horse's summary, over
//!   one day's trials instead of all of them.

use serde::Serialize;
use utoipa::ToSchema;

use super::prediction::{symmetry_of, SidePeaks};
use super::Side;

/// The horse's body mass and height from `at` on.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct MassPoint {
    /// When the change was recorded (RFC 3339 UTC).
    #[schema(format = DateTime)]
    pub at: String,
    pub mass_kg: f64,
    pub height_m: Option<f64>,
}

/// Where a trial's time comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum DatedBy {
    /// Its `recorded_at`.
    Recorded,
    /// It has no `recorded_at`: the time it was uploaded.
    Uploaded,
}

/// One processed trial at the time it was recorded.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct TrialPoint {
    #[schema(format = Uuid)]
    pub trial_id: String,
    /// Its `recorded_at` as normalised (`2026-12-16`, `2026-12-16T09:30:00` local, or
    /// `…Z`), else its upload time (RFC 3339 UTC); `dated_by` says which.
    pub at: String,
    pub dated_by: DatedBy,
    pub side: Side,
    /// Left out of predictions by a person (still shown, apart).
    pub excluded: bool,
    /// The load on the back during the trial, kg.
    pub load_kg: f64,
    /// The trial's dynamic load factor (peak back force ÷ the load's weight); null for a
    /// trial whose result has none.
    pub dynamic_load_factor: Option<f64>,
    /// Peak vertical GRF of the observed fore and hind hoof, N (what symmetry reads).
    pub fore_grf_z_peak_n: f64,
    pub hind_grf_z_peak_n: f64,
}

/// The GRF symmetry of one day's trials (those not left out of predictions).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct SymmetryPoint {
    /// The day, `YYYY-MM-DD`.
    #[schema(format = Date)]
    pub day: String,
    pub si_fore_pct: Option<f64>,
    pub si_hind_pct: Option<f64>,
    /// The larger of the two, %.
    pub si_max_pct: Option<f64>,
    pub left_trials: usize,
    pub right_trials: usize,
    /// Either index above 5 % (docs/model.md#profile-metrics).
    pub possibly_unsound: bool,
}

/// A horse's history, each list oldest first.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct HorseHistory {
    #[schema(format = Uuid)]
    pub horse_id: String,
    /// The body mass from each recorded change on.
    pub mass: Vec<MassPoint>,
    /// Every processed trial, excluded ones included (`excluded: true`).
    pub trials: Vec<TrialPoint>,
    /// Each day with processed trials of both sides that count.
    pub symmetry: Vec<SymmetryPoint>,
}

impl HorseHistory {
    /// The history from its rows (in any order): sorted by time, and the symmetry of each
    /// day worked out from the trials that count.
    pub fn new(horse_id: &str, mut mass: Vec<MassPoint>, mut trials: Vec<TrialPoint>) -> Self {
        mass.sort_by(|a, b| {
            day_number(&a.at)
                .partial_cmp(&day_number(&b.at))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        trials.sort_by(|a, b| {
            day_number(&a.at)
                .partial_cmp(&day_number(&b.at))
                .unwrap_or(std::cmp::Ordering::Equal)
                .then_with(|| a.trial_id.cmp(&b.trial_id))
        });
        let mut days: Vec<&str> = trials
            .iter()
            .filter(|t| !t.excluded)
            .map(|t| day_of(&t.at))
            .collect();
        days.dedup();
        let symmetry = days
            .into_iter()
            .filter_map(|day| {
                let peaks: Vec<SidePeaks> = trials
                    .iter()
                    .filter(|t| !t.excluded && day_of(&t.at) == day)
                    .map(|t| SidePeaks {
                        side: t.side,
                        fore_grf_z_peak_n: t.fore_grf_z_peak_n,
                        hind_grf_z_peak_n: t.hind_grf_z_peak_n,
                    })
                    .collect();
                symmetry_of(&peaks).map(|s| SymmetryPoint {
                    day: day.to_string(),
                    si_fore_pct: s.si_fore_pct,
                    si_hind_pct: s.si_hind_pct,
                    si_max_pct: s.si_max_pct,
                    left_trials: s.left_trials,
                    right_trials: s.right_trials,
                    possibly_unsound: s.possibly_unsound,
                })
            })
            .collect();
        HorseHistory {
            horse_id: horse_id.to_string(),
            mass,
            trials,
            symmetry,
        }
    }
}

/// The day of a time (`YYYY-MM-DD`, its first ten characters).
pub fn day_of(at: &str) -> &str {
    at.get(..10).unwrap_or(at)
}

/// A time as a number of days (the Julian day of its date plus the fraction of the day of
/// its clock time, when it has one), for a time axis; `None` when it does not read.
/// Local and UTC times are treated alike: a history is read in days, not hours.
pub fn day_number(at: &str) -> Option<f64> {
    let date = day_of(at);
    let mut parts = date.splitn(3, '-');
    let year: i32 = parts.next()?.parse().ok()?;
    let month: u8 = parts.next()?.parse().ok()?;
    let day: u8 = parts.next()?.parse().ok()?;
    let month = time::Month::try_from(month).ok()?;
    let d = time::Date::from_calendar_date(year, month, day).ok()?;
    let mut n = f64::from(d.to_julian_day());
    if let Some(clock) = at.get(11..).filter(|c| c.len() >= 5) {
        let h: f64 = clock.get(0..2)?.parse().ok()?;
        let m: f64 = clock.get(3..5)?.parse().ok()?;
        n += (h + m / 60.0) / 24.0;
    }
    Some(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trial(id: &str, at: &str, side: Side, fore: f64, excluded: bool) -> TrialPoint {
        TrialPoint {
            trial_id: id.to_string(),
            at: at.to_string(),
            dated_by: DatedBy::Recorded,
            side,
            excluded,
            load_kg: 12.0,
            dynamic_load_factor: Some(1.2),
            fore_grf_z_peak_n: fore,
            hind_grf_z_peak_n: 800.0,
        }
    }

    #[test]
    fn day_numbers_count_days_and_the_clock() {
        let a = day_number("2026-12-16").expect("a date");
        assert_eq!(day_number("2026-12-17").expect("a date") - a, 1.0);
        // 1 March follows 28 February in 2026 (not a leap year).
        assert_eq!(
            day_number("2026-03-01").expect("d") - day_number("2026-02-28").expect("d"),
            1.0
        );
        let noon = day_number("2026-12-16T12:00:00Z").expect("a time");
        assert!((noon - a - 0.5).abs() < 1e-9);
        assert!(
            (day_number("2026-12-16T18:30:00.000Z").expect("t") - a - 18.5 / 24.0).abs() < 1e-9
        );
        for bad in ["", "yesterday", "2026-02-31", "2026-13-01"] {
            assert_eq!(day_number(bad), None, "{bad}");
        }
    }

    #[test]
    fn each_day_with_both_sides_has_its_symmetry_and_excluded_trials_do_not_count() {
        // 1 December: left 1000 N, right 900 N: SI = 100 / 950 · 100 = 10.526 %.
        // 8 December: left 1000 and right 1000, plus an excluded right trial of 500 N that
        // would make it 40 % were it counted: 0 %.
        // 9 December: the left side only: no symmetry.
        let h = HorseHistory::new(
            "h",
            vec![],
            vec![
                trial("c", "2026-12-08T10:00:00", Side::Left, 1000.0, false),
                trial("a", "2026-12-01", Side::Left, 1000.0, false),
                trial("b", "2026-12-01T15:00:00Z", Side::Right, 900.0, false),
                trial("d", "2026-12-08", Side::Right, 1000.0, false),
                trial("e", "2026-12-08", Side::Right, 500.0, true),
                trial("f", "2026-12-09", Side::Left, 1000.0, false),
            ],
        );
        let ids: Vec<&str> = h.trials.iter().map(|t| t.trial_id.as_str()).collect();
        assert_eq!(
            ids,
            ["a", "b", "d", "e", "c", "f"],
            "by time, excluded kept"
        );
        let days: Vec<&str> = h.symmetry.iter().map(|s| s.day.as_str()).collect();
        assert_eq!(days, ["2026-12-01", "2026-12-08"]);
        let first = &h.symmetry[0];
        assert!((first.si_fore_pct.expect("fore") - 100.0 / 950.0 * 100.0).abs() < 1e-9);
        assert_eq!(first.si_hind_pct, Some(0.0));
        assert!(first.possibly_unsound);
        let second = &h.symmetry[1];
        assert_eq!(second.si_max_pct, Some(0.0));
        assert_eq!((second.left_trials, second.right_trials), (1, 1));
        assert!(!second.possibly_unsound);
    }
}
