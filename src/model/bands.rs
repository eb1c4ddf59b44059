//! Intensity words (docs/model.md#intensity): gentle, moderate or strong, from fixed
//! thresholds on the dynamic load factor and on the force range relative to the load's
//! weight; and, as a separate fact, a horse's place among the herd.
//!
//! A word that came from the herd's thirds changed whenever a horse was added (a horse
//! became "strong" because a gentler one arrived), and a horse could be "moderate by load
//! factor, gentle by range" at once. So the words are absolute and one per horse:
//!
//! - By dynamic load factor (peak / load weight): gentle below 1.19, strong above 1.26,
//!   moderate between, cuts included. The thesis's measured horses (its Table 2, 12 kg
//!   load) peak at 136.5 N for the thoroughbreds (DLF 1.16), 143.6 N for the quarter horses
//!   (1.22) and 153.5 N for the paso fino (1.30); the cuts lie midway between these breeds,
//!   so a horse moves its rider like a thesis thoroughbred, quarter horse or paso fino.
//! - By force range relative to the load's weight (`range_n / (load_kg · g)`): gentle
//!   below 0.38, strong above 0.52. A force that swings evenly about the weight (its mean,
//!   docs/model.md#weight-anchor) has a range of `2 (DLF − 1)` weights, so these are the
//!   load-factor cuts carried over.
//! - The horse's word is the stronger of the two: a horse strong by either is not called
//!   gentle.
//!
//! The herd position ([`Herd::position`]) says how many of the other horses move their
//! rider more strongly by dynamic load factor ("gentler than 7 of the 8 other horses
//! here"); it changes as the herd does, and says so, while the word does not.

use serde::{Deserialize, Serialize};

use crate::model::G_M_S2;

wire_enum! {
    /// How strongly a horse moves its rider, from fixed thresholds.
    #[serde(rename_all = "snake_case")]
    pub enum Intensity {
        /// Below the lower cut.
        Gentle,
        /// Between the cuts, cuts included.
        Moderate,
        /// Above the upper cut.
        Strong,
    }
}

impl Intensity {
    /// The word a page shows.
    pub fn word(self) -> &'static str {
        match self {
            Intensity::Gentle => "gentle",
            Intensity::Moderate => "moderate",
            Intensity::Strong => "strong",
        }
    }
}

/// The two cuts of one quantity: below `lower` is gentle, above `upper` strong.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Cuts {
    pub lower: f64,
    pub upper: f64,
}

/// The cuts of the dynamic load factor (module docs).
pub const DYNAMIC_LOAD_FACTOR_CUTS: Cuts = Cuts {
    lower: 1.19,
    upper: 1.26,
};

/// The cuts of the force range in weights of the load (module docs).
pub const RANGE_PER_WEIGHT_CUTS: Cuts = Cuts {
    lower: 0.38,
    upper: 0.52,
};

impl Cuts {
    /// The band of `v`; `None` for a value that is not a number.
    pub fn band(&self, v: f64) -> Option<Intensity> {
        if !v.is_finite() {
            None
        } else if v < self.lower {
            Some(Intensity::Gentle)
        } else if v > self.upper {
            Some(Intensity::Strong)
        } else {
            Some(Intensity::Moderate)
        }
    }

    /// The range `(min, max)` of values in `band` (either end open).
    pub fn range(&self, band: Intensity) -> (Option<f64>, Option<f64>) {
        match band {
            Intensity::Gentle => (None, Some(self.lower)),
            Intensity::Moderate => (Some(self.lower), Some(self.upper)),
            Intensity::Strong => (Some(self.upper), None),
        }
    }

    /// These cuts multiplied by `factor` (> 0): the range cuts in newtons for a weight.
    pub fn scaled(&self, factor: f64) -> Cuts {
        Cuts {
            lower: self.lower * factor,
            upper: self.upper * factor,
        }
    }
}

/// The range cuts in newtons for a rider (or load) of `mass_kg`.
pub fn range_cuts_n(mass_kg: f64) -> Cuts {
    RANGE_PER_WEIGHT_CUTS.scaled(mass_kg * G_M_S2)
}

/// One horse's intensity: by each measure, and its one word.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct HorseBands {
    /// Its band by dynamic load factor.
    pub dynamic_load_factor: Intensity,
    /// Its band by force range.
    pub range: Intensity,
}

impl HorseBands {
    /// The bands of a horse whose profile under `load_kg` has this dynamic load factor and
    /// range; `None` when a figure is not a number or the load is not positive.
    pub fn of(dynamic_load_factor: f64, range_n: f64, load_kg: f64) -> Option<HorseBands> {
        if !(load_kg > 0.0) {
            return None;
        }
        Some(HorseBands {
            dynamic_load_factor: DYNAMIC_LOAD_FACTOR_CUTS.band(dynamic_load_factor)?,
            range: RANGE_PER_WEIGHT_CUTS.band(range_n / (load_kg * G_M_S2))?,
        })
    }

    /// The horse's one word: the stronger of its two bands.
    pub fn word(&self) -> Intensity {
        self.dynamic_load_factor.max(self.range)
    }
}

/// A horse's place among the other horses of its herd by dynamic load factor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct HerdPosition {
    /// How many of the others have a higher dynamic load factor (move the rider more).
    pub gentler_than: usize,
    /// How many other horses with a prediction there are.
    pub others: usize,
}

/// The dynamic load factors of a herd's horses with a prediction, sorted, so that a
/// horse's position is a binary search.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Herd {
    sorted: Vec<f64>,
}

impl Herd {
    /// The herd of these dynamic load factors (any order; values that are not numbers are
    /// left out).
    pub fn of(values: impl IntoIterator<Item = f64>) -> Herd {
        let mut sorted: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        sorted.sort_by(f64::total_cmp);
        Herd { sorted }
    }

    /// How many horses the herd holds.
    pub fn horses(&self) -> usize {
        self.sorted.len()
    }

    /// The position of a horse of this herd with this dynamic load factor; `None` when it
    /// is not a number or the herd holds no other horse.
    pub fn position(&self, dynamic_load_factor: f64) -> Option<HerdPosition> {
        if !dynamic_load_factor.is_finite() || self.sorted.len() < 2 {
            return None;
        }
        let at_most = self.sorted.partition_point(|x| *x <= dynamic_load_factor);
        Some(HerdPosition {
            gentler_than: self.sorted.len() - at_most,
            others: self.sorted.len() - 1,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The thesis's Table 2 peaks under 12 kg, as dynamic load factors (peak / (12 · 9.81)).
    fn thesis_dlf(peak_n: f64) -> f64 {
        peak_n / (12.0 * 9.81)
    }

    #[test]
    fn the_thesis_breeds_fall_one_in_each_band() {
        let c = DYNAMIC_LOAD_FACTOR_CUTS;
        assert_eq!(
            c.band(thesis_dlf(136.5)),
            Some(Intensity::Gentle),
            "thoroughbreds"
        );
        assert_eq!(
            c.band(thesis_dlf(143.6)),
            Some(Intensity::Moderate),
            "quarter horses"
        );
        assert_eq!(
            c.band(thesis_dlf(153.5)),
            Some(Intensity::Strong),
            "paso fino"
        );
        assert_eq!(c.band(1.19), Some(Intensity::Moderate), "cuts included");
        assert_eq!(c.band(1.26), Some(Intensity::Moderate), "cuts included");
        assert_eq!(c.band(f64::NAN), None);
    }

    #[test]
    fn the_range_cuts_are_the_load_factor_cuts_of_an_even_swing() {
        // An even swing about the weight W: peak = DLF·W, trough = (2 − DLF)·W, range
        // = 2 (DLF − 1)·W.
        let d = DYNAMIC_LOAD_FACTOR_CUTS;
        let r = RANGE_PER_WEIGHT_CUTS;
        assert!((r.lower - 2.0 * (d.lower - 1.0)).abs() < 1e-12);
        assert!((r.upper - 2.0 * (d.upper - 1.0)).abs() < 1e-12);
        // 12 kg weigh 117.72 N: a 40 N range is 0.340 weights (gentle), 70 N 0.595 (strong).
        assert_eq!(
            HorseBands::of(1.2, 40.0, 12.0).unwrap().range,
            Intensity::Gentle
        );
        assert_eq!(
            HorseBands::of(1.2, 70.0, 12.0).unwrap().range,
            Intensity::Strong
        );
        // For a 45 kg rider (441.45 N): 0.38 · 441.45 = 167.75 N.
        assert!((range_cuts_n(45.0).lower - 167.751).abs() < 1e-3);
    }

    #[test]
    fn one_word_per_horse_the_stronger_of_the_two() {
        let b = HorseBands::of(1.22, 40.0, 12.0).unwrap();
        assert_eq!(
            (b.dynamic_load_factor, b.range),
            (Intensity::Moderate, Intensity::Gentle)
        );
        assert_eq!(b.word(), Intensity::Moderate);
        assert_eq!(
            HorseBands::of(1.10, 70.0, 12.0).unwrap().word(),
            Intensity::Strong
        );
        assert_eq!(
            HorseBands::of(1.10, 30.0, 12.0).unwrap().word(),
            Intensity::Gentle
        );
        assert!(HorseBands::of(1.1, 30.0, 0.0).is_none());
    }

    #[test]
    fn a_position_counts_the_others_that_move_the_rider_more() {
        let h = Herd::of([1.10, 1.30, 1.20, 1.20, f64::NAN]);
        assert_eq!(h.horses(), 4);
        assert_eq!(
            h.position(1.10),
            Some(HerdPosition {
                gentler_than: 3,
                others: 3
            })
        );
        assert_eq!(
            h.position(1.20),
            Some(HerdPosition {
                gentler_than: 1,
                others: 3
            })
        );
        assert_eq!(
            h.position(1.30),
            Some(HerdPosition {
                gentler_than: 0,
                others: 3
            })
        );
        assert_eq!(Herd::of([1.1]).position(1.1), None, "no other horse");
    }

    proptest! {
        /// Adding horses to a herd changes no horse's word (the words do not depend on the
        /// herd), and the word is never gentler than either band.
        #[test]
        fn adding_horses_changes_no_other_horse_s_word(
            herd in prop::collection::vec((1.0f64..1.45, 5.0f64..90.0), 1..40),
            more in prop::collection::vec((1.0f64..1.45, 5.0f64..90.0), 1..40),
        ) {
            let words = |h: &[(f64, f64)]| -> Vec<Intensity> {
                h.iter().map(|(d, r)| HorseBands::of(*d, *r, 12.0).unwrap().word()).collect()
            };
            let before = words(&herd);
            let mut bigger = herd.clone();
            bigger.extend(more);
            prop_assert_eq!(&words(&bigger)[..herd.len()], &before[..]);
            for (d, r) in &herd {
                let b = HorseBands::of(*d, *r, 12.0).unwrap();
                prop_assert!(b.word() >= b.dynamic_load_factor && b.word() >= b.range);
            }
        }

        /// A position never exceeds the others, and a horse with a higher load factor is
        /// never gentler than more horses than one with a lower.
        #[test]
        fn positions_follow_the_load_factor(v in prop::collection::vec(1.0f64..1.45, 2..60)) {
            let h = Herd::of(v.iter().copied());
            for a in &v {
                let pa = h.position(*a).unwrap();
                prop_assert!(pa.gentler_than <= pa.others && pa.others == v.len() - 1);
                for b in &v {
                    if b > a {
                        prop_assert!(h.position(*b).unwrap().gentler_than <= pa.gentler_than);
                    }
                }
            }
        }
    }
}
