//! The criteria of a match (docs/model.md#matching): the validated [`Criteria`], a
//! [`Target`] range and its criterion score, the rider's figures ([`rider_numbers`]), the
//! hard rules a horse breaks as one bit each, and the soft targets a request gives.

use serde::{Deserialize, Serialize};

use super::candidates::Key;
use super::{HorseCandidate, PredictedNumbers};
use crate::model::metrics::rider_peak_force_n;
use crate::model::prediction::PredictionSource;

/// A target range; either end may be open.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = TargetRange)]
pub struct Target {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
}

impl Target {
    /// How far `v` lies outside the range (0 inside) and the bound it misses.
    fn distance(&self, v: f64) -> (f64, f64) {
        match (self.min, self.max) {
            (Some(lo), _) if v < lo => (lo - v, lo),
            (_, Some(hi)) if v > hi => (v - hi, hi),
            _ => (0.0, 0.0),
        }
    }

    /// Whether `v` lies within the range (ends included).
    pub fn contains(&self, v: f64) -> bool {
        self.distance(v).0 == 0.0
    }

    /// How far `v` lies outside the range; 0 inside.
    pub fn missed_by(&self, v: f64) -> f64 {
        self.distance(v).0
    }

    /// How far outside the range a miss of `v` is still close: [`TOLERANCE`] of the bound
    /// it misses (0.05 for a bound of 0); 0 inside.
    pub fn tolerance(&self, v: f64) -> f64 {
        match self.distance(v) {
            (0.0, _) => 0.0,
            (_, bound) => tolerance_of(bound),
        }
    }

    /// The closeness `1 / (1 + d / t)` of the module docs: 1 inside, ½ at one tolerance
    /// `t` outside, towards 0 far outside. Read in the pass over every horse, so the
    /// distance is taken once.
    pub fn score(&self, v: f64) -> f64 {
        match self.distance(v) {
            (0.0, _) => 1.0,
            (d, bound) => 1.0 / (1.0 + d / tolerance_of(bound)),
        }
    }
}

/// The tolerance of a miss of `bound`: [`TOLERANCE`] of it, or [`TOLERANCE`] itself for a
/// bound of 0 (a share of nothing would make every miss infinitely far).
fn tolerance_of(bound: f64) -> f64 {
    if bound == 0.0 {
        TOLERANCE
    } else {
        TOLERANCE * bound.abs()
    }
}

/// A target's tolerance as a share of the bound missed (module docs): 5 %, about the
/// spread of a fitted prediction's peak force.
pub const TOLERANCE: f64 = 0.05;

/// The score of a horse from the closeness of each target given (module docs): the
/// targets met, plus the closeness of the worst miss, over the number of targets; 1 with
/// no targets. A horse that meets more targets always scores higher, and one whose worst
/// miss lies beyond its tolerance (closeness below ½) scores below `(n − ½) / n`.
pub fn total_score(closeness: impl IntoIterator<Item = f64>) -> f64 {
    let (mut n, mut met, mut worst) = (0usize, 0usize, 1.0f64);
    for c in closeness {
        n += 1;
        if c == 1.0 {
            met += 1;
        } else {
            worst = worst.min(c);
        }
    }
    if n == 0 {
        return 1.0;
    }
    let missed_part = if met == n { 0.0 } else { worst };
    (met as f64 + missed_part) / n as f64
}

/// The verdict from the closeness of each target given (module docs).
pub fn fit_of(closeness: impl IntoIterator<Item = f64>) -> super::Fit {
    let (mut n, mut met, mut beyond) = (0usize, 0usize, false);
    for c in closeness {
        n += 1;
        met += usize::from(c == 1.0);
        beyond |= c < 0.5;
    }
    if met == n {
        super::Fit::Fits
    } else if met > 0 || !beyond {
        super::Fit::FitsPartly
    } else {
        super::Fit::DoesNotFit
    }
}

/// What a check or an exclusion is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Criterion {
    Prediction,
    LoadRatio,
    Breed,
    Source,
    Soundness,
    HorseHeightM,
    Demo,
    PeakForceN,
    RangeN,
    DynamicLoadFactor,
    StrideFrequencyHz,
}

/// The validated criteria of a match (see `requests::matching` for the JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Criteria {
    /// Rider mass, kg.
    pub rider_mass_kg: f64,
    pub peak_force_n: Option<Target>,
    pub range_n: Option<Target>,
    pub dynamic_load_factor: Option<Target>,
    pub stride_frequency_hz: Option<Target>,
    pub horse_height_m: Option<Target>,
    /// Largest rider mass / horse mass allowed.
    pub max_load_ratio: f64,
    /// Allowed breed keys; `None`: any.
    pub breed_keys: Option<Vec<String>>,
    pub require_sound: bool,
    /// Allowed prediction sources; `None`: any.
    pub sources: Option<Vec<PredictionSource>>,
    /// Leave out the demo set's horses.
    pub exclude_demo: bool,
}

/// The predicted figures for this rider (docs/model.md#profile-metrics; linear in the load).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct RiderNumbers {
    /// `DLF · m_r · g`, N.
    pub peak_force_n: f64,
    /// `range_at_load · m_r / load`, N.
    pub range_n: f64,
    pub dynamic_load_factor: f64,
    pub stride_frequency_hz: f64,
}

/// The figures of `p` for a rider of `rider_mass_kg`.
pub fn rider_numbers(p: &PredictedNumbers, rider_mass_kg: f64) -> RiderNumbers {
    rider_values(
        p.dynamic_load_factor,
        p.range_n,
        p.load_kg,
        p.stride_frequency_hz,
        rider_mass_kg,
    )
}

/// [`rider_numbers`] from the figures themselves (the one formula for both the pass over
/// every horse and the checks written out, so that they agree to the last bit).
pub(super) fn rider_values(
    dynamic_load_factor: f64,
    range_n: f64,
    load_kg: f64,
    stride_frequency_hz: f64,
    rider_mass_kg: f64,
) -> RiderNumbers {
    RiderNumbers {
        peak_force_n: rider_peak_force_n(dynamic_load_factor, rider_mass_kg),
        range_n: range_n * rider_mass_kg / load_kg,
        dynamic_load_factor,
        stride_frequency_hz,
    }
}

pub(super) fn load_ratio(c: &HorseCandidate, k: &Criteria) -> f64 {
    k.rider_mass_kg / c.mass_kg
}

/// Rider over horse mass above the maximum (or not a number: a horse without a mass).
pub(super) fn too_heavy(ratio: f64, max: f64) -> bool {
    ratio.is_nan() || ratio > max
}

pub(super) fn unsound(c: &HorseCandidate) -> bool {
    c.symmetry.as_ref().is_some_and(|s| s.possibly_unsound)
}

/// Neither flagged nor cleared: no left and right trials to compare.
pub(super) fn soundness_unknown(c: &HorseCandidate) -> bool {
    c.symmetry.as_ref().is_none_or(|s| s.si_max_pct.is_none())
}

/// Per request: which breeds (by [`Candidates`](super::Candidates)' index) the criteria allow.
pub(super) fn allowed_breeds(k: &Criteria, breeds: &[String]) -> Option<Vec<bool>> {
    k.breed_keys
        .as_ref()
        .map(|allowed| breeds.iter().map(|b| allowed.contains(b)).collect())
}

/// The hard rules as bits of [`failures`]' answer, in [`Criterion`] order.
pub(super) const HARD: [Criterion; 7] = [
    Criterion::Prediction,
    Criterion::LoadRatio,
    Criterion::Breed,
    Criterion::Source,
    Criterion::Soundness,
    Criterion::HorseHeightM,
    Criterion::Demo,
];

/// The hard rules a packed horse breaks, one bit each in [`HARD`]'s order (no
/// allocation); 0 when it passes. `breeds`: the allowed breeds by index, `None` for any.
pub(super) fn failures(key: &Key, k: &Criteria, breeds: Option<&[bool]>) -> u8 {
    let mut f = 0u8;
    let mut fail = |i: usize, broken: bool| f |= (broken as u8) << i;
    fail(0, key.source.is_none());
    fail(
        1,
        too_heavy(k.rider_mass_kg / key.mass_kg, k.max_load_ratio),
    );
    fail(2, breeds.is_some_and(|b| !b[key.breed as usize]));
    fail(
        3,
        matches!((&k.sources, key.source), (Some(s), Some(src)) if !s.contains(&src)),
    );
    fail(4, k.require_sound && (key.unsound || key.sound_unknown));
    fail(
        5,
        k.horse_height_m
            .is_some_and(|t| !key.height_m.is_nan() && !t.contains(key.height_m)),
    );
    fail(6, k.exclude_demo && key.demo);
    f
}

/// The soft targets and the rider's value for each.
pub(super) fn soft_targets(
    k: &Criteria,
    r: &RiderNumbers,
) -> [(Criterion, Option<Target>, f64); 4] {
    [
        (Criterion::PeakForceN, k.peak_force_n, r.peak_force_n),
        (Criterion::RangeN, k.range_n, r.range_n),
        (
            Criterion::DynamicLoadFactor,
            k.dynamic_load_factor,
            r.dynamic_load_factor,
        ),
        (
            Criterion::StrideFrequencyHz,
            k.stride_frequency_hz,
            r.stride_frequency_hz,
        ),
    ]
}

/// The soft targets a request gives, in [`soft_targets`]' order, by the index of the
/// rider value each reads: made once per request for the pass over every horse.
pub(super) struct SoftTargets {
    pub(super) targets: [(usize, Target); 4],
    pub(super) n: usize,
}

impl SoftTargets {
    pub(super) fn new(k: &Criteria) -> Self {
        let mut targets = [(0, Target::default()); 4];
        let mut n = 0;
        let given = [
            k.peak_force_n,
            k.range_n,
            k.dynamic_load_factor,
            k.stride_frequency_hz,
        ];
        for (which, t) in given.into_iter().enumerate() {
            if let Some(t) = t {
                targets[n] = (which, t);
                n += 1;
            }
        }
        SoftTargets { targets, n }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::matching::Fit;

    #[test]
    fn a_target_scores_one_inside_and_half_one_tolerance_outside() {
        // docs/model.md#matching: c = 1 / (1 + d / t), t = 5 % of the bound missed.
        let t = Target {
            min: Some(100.0),
            max: Some(200.0),
        };
        assert_eq!(t.score(150.0), 1.0);
        assert_eq!(t.score(200.0), 1.0, "ends included");
        assert_eq!((t.missed_by(150.0), t.tolerance(150.0)), (0.0, 0.0));
        // 210 misses "at most 200" by 10 = its tolerance (5 % of 200): ½.
        assert!((t.score(210.0) - 0.5).abs() < 1e-12);
        assert!((t.tolerance(210.0) - 10.0).abs() < 1e-12);
        // 90 misses "at least 100" by 10 = two tolerances (5 % of 100): ⅓.
        assert!((t.score(90.0) - 1.0 / 3.0).abs() < 1e-12);
        // A bound of 0 takes a tolerance of 0.05: 0.05 above "at most 0" is ½.
        let at_most_0 = Target {
            min: None,
            max: Some(0.0),
        };
        assert!((at_most_0.score(0.05) - 0.5).abs() < 1e-12);
        assert!(!at_most_0.contains(0.05) && at_most_0.contains(0.0));
    }

    #[test]
    fn the_score_counts_targets_met_then_the_worst_miss() {
        assert_eq!(total_score([]), 1.0, "no targets");
        assert_eq!(total_score([1.0, 1.0]), 1.0);
        // 3 of 4 met, the miss at its tolerance: (3 + ½) / 4.
        assert_eq!(total_score([1.0, 1.0, 0.5, 1.0]), 0.875);
        // The worst of two misses counts: (0 + ¼) / 2.
        assert_eq!(total_score([0.9, 0.25]), 0.125);
        assert_eq!(fit_of([]), Fit::Fits);
        assert_eq!(fit_of([1.0, 0.2]), Fit::FitsPartly, "meets one");
        assert_eq!(fit_of([0.5, 0.9]), Fit::FitsPartly, "both within tolerance");
        assert_eq!(fit_of([0.49, 0.9]), Fit::DoesNotFit);
    }

    #[test]
    fn a_rider_s_figures_scale_with_the_rider_s_mass() {
        let p = PredictedNumbers {
            source: PredictionSource::Fitted,
            peak_force_n: 141.0,
            load_kg: 12.0,
            dynamic_load_factor: 1.2,
            range_n: 30.0,
            stride_frequency_hz: 0.9,
            peak_force_sd_n: None,
            range_sd_n: None,
            dynamic_load_factor_sd: None,
            stride_frequency_sd_hz: None,
            own_trials: 2,
        };
        let r = rider_numbers(&p, 60.0);
        // docs/model.md#rider-scaling: peak = DLF · m_r · g = 1.2 · 60 · 9.81 = 706.32 N;
        // range = 30 N · 60 / 12 = 150 N; DLF and stride frequency unchanged.
        assert!((r.peak_force_n - 706.32).abs() < 1e-9, "{}", r.peak_force_n);
        assert!((r.range_n - 150.0).abs() < 1e-12);
        assert_eq!((r.dynamic_load_factor, r.stride_frequency_hz), (1.2, 0.9));
    }

    #[test]
    fn the_load_ratio_rule_also_excludes_a_horse_without_a_mass() {
        assert!(too_heavy(0.25, 0.2));
        assert!(!too_heavy(0.2, 0.2), "at the maximum passes");
        assert!(too_heavy(70.0 / f64::NAN, 0.2), "a horse without a mass");
    }
}
