//! What matching reads of a horse ([`HorseCandidate`], with its [`PredictedNumbers`]) and
//! what it answers: the [`Ranking`] with its ranked items, checks, excluded horses, counts
//! per rule and nearest horses.

use serde::{Deserialize, Serialize};

use super::{Confidence, Criterion, RiderNumbers, Target};
use crate::model::bands::{HerdPosition, HorseBands, Intensity};
use crate::model::prediction::{Prediction, PredictionSource, Symmetry};

/// The prediction's numbers that matching uses, at the prediction's load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct PredictedNumbers {
    pub source: PredictionSource,
    /// Peak back force under `load_kg`, N.
    pub peak_force_n: f64,
    /// The load the figures refer to, kg.
    pub load_kg: f64,
    /// `peak / (load · g)`.
    pub dynamic_load_factor: f64,
    /// Peak-to-trough range under `load_kg`, N.
    pub range_n: f64,
    pub stride_frequency_hz: f64,
    /// Standard deviations (the prediction's uncertainty), same units; `None` if unknown.
    pub peak_force_sd_n: Option<f64>,
    pub range_sd_n: Option<f64>,
    pub dynamic_load_factor_sd: Option<f64>,
    pub stride_frequency_sd_hz: Option<f64>,
    /// The horse's own trials the prediction rests on (0 for a breed template).
    #[serde(default)]
    pub own_trials: usize,
}

impl PredictedNumbers {
    /// The numbers of a prediction (`None` if it has no dynamic load factor).
    pub fn from_prediction(p: &Prediction) -> Option<Self> {
        Some(PredictedNumbers {
            source: p.source,
            peak_force_n: p.metrics.peak_n,
            load_kg: p.load_kg,
            dynamic_load_factor: p.metrics.dynamic_load_factor?,
            range_n: p.metrics.range_n,
            stride_frequency_hz: p.metrics.stride_frequency_hz,
            peak_force_sd_n: p.uncertainty.sd.peak_n,
            range_sd_n: p.uncertainty.sd.range_n,
            dynamic_load_factor_sd: p.uncertainty.sd.dynamic_load_factor,
            stride_frequency_sd_hz: p.uncertainty.sd.stride_frequency_hz,
            own_trials: own_trials(p),
        })
    }
}

/// The horse's own trials a prediction rests on: none for a breed template, whose trials
/// are its breed's.
pub fn own_trials(p: &Prediction) -> usize {
    match p.source {
        PredictionSource::BreedTemplate => 0,
        _ => p.from_trials.len(),
    }
}

/// One horse as matching sees it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HorseCandidate {
    pub horse_id: String,
    pub name: String,
    pub breed: String,
    /// [`breed_key`](crate::model::reference::breed_key) of `breed`.
    pub breed_key: String,
    pub mass_kg: f64,
    pub height_m: Option<f64>,
    pub prediction: Option<PredictedNumbers>,
    pub symmetry: Option<Symmetry>,
    /// A horse of the demo set (made-up trials from the thesis's figures).
    #[serde(default)]
    pub demo: bool,
}

/// One criterion as judged for one horse.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Check {
    pub criterion: Criterion,
    /// Hard criteria exclude; soft ones rank.
    pub hard: bool,
    /// The horse's value (for the rider, for forces); `None` when unknown.
    pub value: Option<f64>,
    pub target: Target,
    /// `None`: could not be checked (the value is unknown); the horse is not excluded.
    pub pass: Option<bool>,
    /// The criterion's contribution to the score (0 for hard criteria).
    pub share: f64,
    /// For a missed target: how far the value lies outside it, in its unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub missed_by: Option<f64>,
    /// For a target: how far outside it a miss is still close (5 % of the bound missed),
    /// in its unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// A horse as returned in a ranking.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct HorseRef {
    pub id: String,
    pub name: String,
    pub breed: String,
    pub mass_kg: f64,
    pub height_m: Option<f64>,
    /// A horse of the demo set: made-up data, not a horse of this centre.
    pub demo: bool,
}

wire_enum! {
    /// The verdict on a ranked horse (docs/model.md#matching).
    #[serde(rename_all = "snake_case")]
    pub enum Fit {
        /// It meets every target given (with no targets, every horse that passes the
        /// rules fits).
        Fits,
        /// It misses a target, but meets another or misses each only within its tolerance.
        FitsPartly,
        /// It meets none of the targets and misses one by more than its tolerance.
        DoesNotFit,
    }
}

/// One ranked horse.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct MatchItem {
    pub horse: HorseRef,
    /// Fits, fits partly or does not fit; absent only in matches saved before the
    /// verdicts were given.
    #[serde(default)]
    pub fit: Option<Fit>,
    /// In [0, 1]; see the module docs.
    pub score: f64,
    pub predicted: RiderNumbers,
    pub checks: Vec<Check>,
    pub source: PredictionSource,
    /// How far the prediction can be trusted, and why.
    pub confidence: Confidence,
    pub confidence_note: String,
    /// Its intensity by each measure, from fixed thresholds (docs/model.md#intensity). In
    /// matches saved before the thresholds were fixed, these were the herd's thirds (and
    /// `intensity` is absent).
    pub bands: Option<HorseBands>,
    /// Its one intensity word, the stronger of its two bands.
    #[serde(default)]
    pub intensity: Option<Intensity>,
    /// Its place among the herd's horses by dynamic load factor.
    #[serde(default)]
    pub herd_position: Option<HerdPosition>,
    /// Whether every soft target given is met (a miss, however small, is not).
    pub meets_all_targets: bool,
    /// The verdict in one sentence: what it meets or misses, and any caution.
    pub headline: String,
}

/// Why a horse was excluded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Reason {
    pub criterion: Criterion,
    pub message: String,
}

/// One excluded horse and all the hard criteria it fails.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Excluded {
    pub horse_id: String,
    pub name: String,
    pub reasons: Vec<Reason>,
    #[serde(default)]
    pub demo: bool,
}

/// How many excluded horses break one rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ReasonCount {
    pub criterion: Criterion,
    pub count: usize,
}

/// An excluded horse that comes nearest to passing (answered when no horse passes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Nearest {
    pub horse: HorseRef,
    /// The rules it breaks (one, for the nearest), in words.
    pub reasons: Vec<Reason>,
    /// Its score on the soft targets were it ranked; `None` without a prediction.
    pub score: Option<f64>,
    /// Its figures for this rider; `None` without a prediction.
    pub predicted: Option<RiderNumbers>,
}

/// How many excluded horses [`rank`](super::rank) answers when no horse passes.
pub const NEAREST: usize = 3;

/// The outcome of a match.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ranking {
    /// The best `limit` ranked horses, best first.
    pub items: Vec<MatchItem>,
    /// How many horses passed every hard criterion (`items` holds the first `limit`).
    pub ranked_total: usize,
    /// The first `excluded_limit` horses that failed a hard criterion, in horse-id order.
    pub excluded: Vec<Excluded>,
    /// How many horses failed a hard criterion.
    pub excluded_total: usize,
    /// Per hard rule, how many excluded horses break it (a horse may break several), in
    /// [`Criterion`] order; rules no horse breaks are left out.
    pub excluded_counts: Vec<ReasonCount>,
    /// When no horse passes: the nearest [`NEAREST`] excluded horses, else empty.
    pub nearest: Vec<Nearest>,
    /// How many horses with a prediction the herd positions were taken among.
    pub herd_horses: usize,
}
