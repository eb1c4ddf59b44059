//! Herd bands (docs/model.md#herd-bands): gentle, moderate and strong, by the tertiles of the dynamic
//! load factor and of the force range among the horses compared.
//!
//! A therapist reads a DLF of 1.21 best against the horses she has: "among these 40
//! horses, this one moves its rider gently". So the bands are relative, never absolute,
//! and every answer that shows one says among how many horses it was taken.
//!
//! # The cuts
//!
//! For `n ≥ 3` values sorted ascending, the cuts are the 1/3 and 2/3 quantiles with linear
//! interpolation between order statistics (Hyndman–Fan type 7, the default of R and
//! numpy): `q(p) = x[⌊h⌋] + (h − ⌊h⌋)·(x[⌊h⌋+1] − x[⌊h⌋])`, `h = (n − 1)·p`. A value
//! below the lower cut is gentle, above the upper cut strong, and moderate between them,
//! cuts included. Below three horses there is no herd to compare with: no bands.
//!
//! The range is compared per kilogram of load (`range_n / load_kg`), so that horses
//! predicted under different loads band alike; for one rider every horse's range scales
//! by the same mass (docs/model.md#herd-bands), so the band does not depend on the rider.

use serde::{Deserialize, Serialize};

/// The fewest horses that make a herd to band against.
pub const MIN_HERD: usize = 3;

wire_enum! {
    /// A horse's place among the horses compared.
    #[serde(rename_all = "snake_case")]
    pub enum Intensity {
        /// The lowest third.
        Gentle,
        /// The middle third.
        Moderate,
        /// The highest third.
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
    /// The 1/3 quantile.
    pub lower: f64,
    /// The 2/3 quantile.
    pub upper: f64,
}

impl Cuts {
    /// The cuts of `values` (any order; non-finite values are ignored); `None` below
    /// [`MIN_HERD`] finite values.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Cuts> {
        let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        if v.len() < MIN_HERD {
            return None;
        }
        v.sort_by(f64::total_cmp);
        Some(Cuts {
            lower: quantile_sorted(&v, 1.0 / 3.0),
            upper: quantile_sorted(&v, 2.0 / 3.0),
        })
    }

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

    /// These cuts multiplied by `factor` (> 0): the range cuts for a given load.
    pub fn scaled(&self, factor: f64) -> Cuts {
        Cuts {
            lower: self.lower * factor,
            upper: self.upper * factor,
        }
    }
}

/// The type-7 quantile `p ∈ [0, 1]` of a sorted, non-empty slice.
fn quantile_sorted(v: &[f64], p: f64) -> f64 {
    let h = (v.len() - 1) as f64 * p;
    let i = h.floor() as usize;
    let frac = h - i as f64;
    match v.get(i + 1) {
        Some(next) => v[i] + frac * (next - v[i]),
        None => v[i],
    }
}

/// The bands of a herd: the cuts of the dynamic load factor and of the range per kg of
/// load, and how many horses they were taken over.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HerdBands {
    /// Horses with a prediction that the cuts were taken over.
    pub horses: usize,
    pub dynamic_load_factor: Cuts,
    /// Peak-to-trough range per kg of load, N/kg.
    pub range_n_per_kg: Cuts,
}

/// One horse's two bands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct HorseBands {
    /// Its band by dynamic load factor.
    pub dynamic_load_factor: Intensity,
    /// Its band by force range.
    pub range: Intensity,
}

impl HerdBands {
    /// The bands of the horses whose `(dynamic load factor, range_n, load_kg)` are given;
    /// `None` below [`MIN_HERD`] horses with finite figures.
    pub fn of(horses: impl IntoIterator<Item = (f64, f64, f64)>) -> Option<HerdBands> {
        let ok: Vec<(f64, f64)> = horses
            .into_iter()
            .filter(|(d, r, l)| d.is_finite() && r.is_finite() && l.is_finite() && *l > 0.0)
            .map(|(d, r, l)| (d, r / l))
            .collect();
        Some(HerdBands {
            horses: ok.len(),
            dynamic_load_factor: Cuts::of(ok.iter().map(|p| p.0))?,
            range_n_per_kg: Cuts::of(ok.iter().map(|p| p.1))?,
        })
    }

    /// The bands of a horse with these figures.
    pub fn of_horse(
        &self,
        dynamic_load_factor: f64,
        range_n: f64,
        load_kg: f64,
    ) -> Option<HorseBands> {
        Some(HorseBands {
            dynamic_load_factor: self.dynamic_load_factor.band(dynamic_load_factor)?,
            range: self.range_n_per_kg.band(range_n / load_kg)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    #[test]
    fn type_7_tertiles_of_one_to_seven() {
        // h = 6/3 = 2 and 4: the 3rd and 5th values exactly.
        let c = Cuts::of([7.0, 1.0, 3.0, 2.0, 6.0, 5.0, 4.0]).unwrap();
        assert_eq!((c.lower, c.upper), (3.0, 5.0));
        // n = 4: h = 1 and 2; lower = x1 + 0·…, upper = x2.
        let c = Cuts::of([10.0, 20.0, 30.0, 40.0]).unwrap();
        assert_relative_eq!(c.lower, 20.0, epsilon = 1e-12);
        assert_relative_eq!(c.upper, 30.0, epsilon = 1e-12);
        // n = 5: h = 4/3 and 8/3, so 20 + 10/3 and 30 + 20/3.
        let c = Cuts::of([10.0, 20.0, 30.0, 40.0, 50.0]).unwrap();
        assert_relative_eq!(c.lower, 20.0 + 10.0 / 3.0, epsilon = 1e-12);
        assert_relative_eq!(c.upper, 30.0 + 20.0 / 3.0, epsilon = 1e-9);
    }

    #[test]
    fn fewer_than_three_horses_have_no_bands() {
        assert!(Cuts::of([1.0, 2.0]).is_none());
        assert!(Cuts::of([1.0, f64::NAN, 2.0]).is_none());
        assert!(HerdBands::of([(1.1, 30.0, 12.0), (1.2, 40.0, 12.0)]).is_none());
    }

    #[test]
    fn three_horses_are_one_per_band() {
        let c = Cuts::of([1.1, 1.2, 1.3]).unwrap();
        assert_eq!(c.band(1.1), Some(Intensity::Gentle));
        assert_eq!(c.band(1.2), Some(Intensity::Moderate));
        assert_eq!(c.band(1.3), Some(Intensity::Strong));
        assert_eq!(c.band(f64::NAN), None);
    }

    #[test]
    fn the_range_is_banded_per_kilogram_of_load() {
        let herd =
            HerdBands::of([(1.1, 24.0, 12.0), (1.2, 36.0, 12.0), (1.3, 48.0, 12.0)]).unwrap();
        // The herd's 2, 3, 4 N/kg cut at 2 + 2/3 and 3 + 1/3 (h = 2/3 and 4/3). Under 3 kg:
        // 6 N is 2 N/kg, 9 N is 3 N/kg, 12 N is 4 N/kg.
        let b = herd.of_horse(1.25, 6.0, 3.0).unwrap();
        assert_eq!(b.range, Intensity::Gentle);
        assert_eq!(
            herd.of_horse(1.25, 9.0, 3.0).unwrap().range,
            Intensity::Moderate
        );
        assert_eq!(
            herd.of_horse(1.25, 12.0, 3.0).unwrap().range,
            Intensity::Strong
        );
        assert_eq!(b.dynamic_load_factor, Intensity::Strong);
    }

    proptest! {
        /// About a third of a herd of distinct values falls in each band, and the bands
        /// follow the order of the values.
        #[test]
        fn bands_split_a_herd_in_thirds_in_order(mut v in prop::collection::btree_set(0u32..100_000, 3..300)
            .prop_map(|s| s.into_iter().map(|x| 1.0 + x as f64 / 1e5).collect::<Vec<f64>>())) {
            let c = Cuts::of(v.iter().copied()).unwrap();
            prop_assert!(c.lower <= c.upper);
            v.sort_by(f64::total_cmp);
            let bands: Vec<Intensity> = v.iter().map(|x| c.band(*x).unwrap()).collect();
            prop_assert!(bands.windows(2).all(|w| w[0] <= w[1]));
            let n = v.len() as f64;
            for b in [Intensity::Gentle, Intensity::Strong] {
                let k = bands.iter().filter(|x| **x == b).count() as f64;
                // Each outer third holds at most ⌈n/3⌉ and at least ⌊n/3⌋ − 1 horses.
                prop_assert!(k <= (n / 3.0).ceil() + 1e-9 && k >= (n / 3.0).floor() - 1.0, "{b:?}: {k} of {n}");
            }
            // Every value lies in the range of its own band.
            for (x, b) in v.iter().zip(&bands) {
                let (lo, hi) = c.range(*b);
                prop_assert!(lo.is_none_or(|l| *x >= l) && hi.is_none_or(|h| *x <= h));
            }
        }
    }
}
