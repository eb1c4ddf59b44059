//! Horse–rider matching (docs/api.md#matching): hard criteria that exclude a horse, with
//! the reasons, and soft targets that rank the others by a score a therapist can read.
//!
//! Pure and cheap: one pass over the candidates without allocation decides who is ranked
//! and with what score; only the returned top `limit` and the excluded horses get their
//! checks and reasons written out. O(n) plus O(k log k) for the `k` returned (a partial
//! selection), so 10,000 candidates take well under a millisecond.
//!
//! # Hard criteria (exclude; every failed one is listed)
//!
//! - `prediction`: a horse with nothing predicted yet cannot be matched.
//! - `load_ratio`: rider mass / horse mass above `max_load_ratio` (default 0.20).
//! - `breed`: the horse's breed key is not among the requested breeds.
//! - `source`: its prediction's source is not among the allowed ones.
//! - `soundness` (when `require_sound`, the default): its GRF symmetry index is above 5 %,
//!   or it is unknown (no left and right trials yet). A therapist who asks for sound horses
//!   must not get a horse nobody has checked; the reason says what to record.
//! - `demo` (when `exclude_demo`): a horse of the demo set.
//! - `horse_height_m`: its height is outside the requested range. Treated as hard because
//!   a therapist chooses the height for mounting (ramp, hoist) and for the side walkers'
//!   reach, which no other quality makes up for.
//!
//! An unknown height does not exclude: a horse without a recorded height is ranked, and
//! its check says `pass: null` with what to do (measuring a height takes a minute).
//! Unknown soundness does exclude while soundness is required (above): a possibly lame
//! horse is a risk to the rider, and only a left and a right trial can rule it out.
//!
//! # Soft targets (rank)
//!
//! `peak_force_n`, `range_n`, `dynamic_load_factor` and `stride_frequency_hz`, each an
//! optional `{min, max}`. Forces are for THIS rider (docs/model.md#rider-scaling, linear in the load):
//! `peak = DLF · m_r · g`, `range = range_at_load · m_r / load`. For a value `v` and a
//! target with distance `d` outside it (0 inside),
//!
//! ```text
//! criterion score  c = 1 / (1 + d / w)        (1 inside; ½ one width outside)
//! w = max − min when both are given and differ, else |the bound that is missed|
//!     (else 1, for a bound of 0)
//! score = mean of c over the targets given    (equal weights; 1, with no shares, when
//!                                              no target is given)
//! share = c / (number of targets)             (the shares add up to the score)
//! ```
//!
//! Ties are broken by the confidence of the source (fitted, then breed_mass, then
//! breed_template), then by horse id, so that the answer is deterministic and does not
//! depend on the order of the candidates.
//!
//! # What the answer says besides the score
//!
//! - Each ranked horse's herd bands ([`super::bands`]), its [`Confidence`] with the reason
//!   in words, and a headline that says "misses" whenever a soft target is missed (a score
//!   of 0.9996 is not a full score, however it rounds).
//! - The excluded horses: their total, the count per rule, and the first `excluded_limit`
//!   with their reasons (a 10,000-horse herd would otherwise answer megabytes of reasons).
//! - When no horse passes: the [`NEAREST`] nearest excluded horses, fewest broken rules
//!   first, each with the rules it breaks, so the therapist sees which rule to relax.

use std::cmp::Ordering;

use serde::{Deserialize, Serialize};

use super::bands::{HerdBands, HorseBands};
use super::metrics::rider_peak_force_n;
use super::prediction::{Prediction, PredictionSource, Symmetry, SOUND_SI_PCT};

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
    /// [`breed_key`](super::reference::breed_key) of `breed`.
    pub breed_key: String,
    pub mass_kg: f64,
    pub height_m: Option<f64>,
    pub prediction: Option<PredictedNumbers>,
    pub symmetry: Option<Symmetry>,
    /// A horse of the demo set (made-up trials from the thesis's figures).
    #[serde(default)]
    pub demo: bool,
}

/// How far a prediction can be trusted, from where it came from and how many of the
/// horse's own trials it rests on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Confidence {
    /// Fitted to the horse's own back-force measurement, on two or more trials.
    High,
    /// Fitted on one trial only, or its breed's model on two or more of its own trials.
    Moderate,
    /// Its breed's model on one trial of its own, or a breed template (no trial of its own).
    Low,
}

impl Confidence {
    /// The confidence of a prediction from `source` on `own_trials` trials of the horse,
    /// and why, in words.
    pub fn of(source: PredictionSource, own_trials: usize) -> (Confidence, String) {
        let trials = |n: usize| if n == 1 { "one trial".to_string() } else { format!("{n} trials") };
        match source {
            PredictionSource::Fitted if own_trials >= 2 => (
                Confidence::High,
                format!("measured on this horse and fitted to {}", trials(own_trials)),
            ),
            PredictionSource::Fitted => (
                Confidence::Moderate,
                "measured on this horse, but from one trial only: a second trial would confirm it".into(),
            ),
            PredictionSource::BreedMass if own_trials >= 2 => (
                Confidence::Moderate,
                format!("estimated from its breed and body mass on {} of its own, without a back-force measurement", trials(own_trials)),
            ),
            PredictionSource::BreedMass => (
                Confidence::Low,
                "estimated from its breed and body mass on one trial of its own, without a back-force measurement".into(),
            ),
            PredictionSource::BreedTemplate => (
                Confidence::Low,
                "estimated from other horses of its breed, scaled to its mass: no trial of this horse yet".into(),
            ),
        }
    }
}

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

    /// The criterion score `1 / (1 + d / w)` of the module docs.
    pub fn score(&self, v: f64) -> f64 {
        let (d, bound) = self.distance(v);
        if d == 0.0 {
            return 1.0;
        }
        let w = match (self.min, self.max) {
            (Some(lo), Some(hi)) if hi > lo => hi - lo,
            _ if bound != 0.0 => bound.abs(),
            _ => 1.0,
        };
        1.0 / (1.0 + d / w)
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
fn rider_values(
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

/// One ranked horse.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct MatchItem {
    pub horse: HorseRef,
    /// In [0, 1]; see the module docs.
    pub score: f64,
    pub predicted: RiderNumbers,
    pub checks: Vec<Check>,
    pub source: PredictionSource,
    /// How far the prediction can be trusted, and why.
    pub confidence: Confidence,
    pub confidence_note: String,
    /// Its bands among the herd ([`Ranking::bands`]); `None` below three horses.
    pub bands: Option<HorseBands>,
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

/// How many excluded horses [`rank`] answers when no horse passes.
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
    /// The herd bands the items' bands refer to; `None` below three horses.
    pub bands: Option<HerdBands>,
}

fn load_ratio(c: &HorseCandidate, k: &Criteria) -> f64 {
    k.rider_mass_kg / c.mass_kg
}

/// Rider over horse mass above the maximum (or not a number: a horse without a mass).
fn too_heavy(ratio: f64, max: f64) -> bool {
    ratio.is_nan() || ratio > max
}

fn unsound(c: &HorseCandidate) -> bool {
    c.symmetry.as_ref().is_some_and(|s| s.possibly_unsound)
}

/// Neither flagged nor cleared: no left and right trials to compare.
fn soundness_unknown(c: &HorseCandidate) -> bool {
    c.symmetry.as_ref().is_none_or(|s| s.si_max_pct.is_none())
}

/// Candidates ready to rank: in horse-id order (so that ties break by position), with the
/// few figures that the hard criteria and the score read packed apart, so that the pass
/// over every horse reads 56 bytes a horse rather than its whole record. Built once when
/// the candidates are loaded, not per request.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Candidates {
    list: Vec<HorseCandidate>,
    keys: Vec<Key>,
    texts: Vec<Texts>,
    /// The distinct breed keys; [`Key::breed`] indexes them.
    breeds: Vec<String>,
    /// The herd bands over every horse with a prediction, and over those not of the demo.
    herd: Option<HerdBands>,
    herd_without_demo: Option<HerdBands>,
}

/// A candidate's figures as the exclusion messages write them (`{}` of the mass and height).
#[derive(Debug, Clone, PartialEq)]
struct Texts {
    mass: String,
    height: String,
}

/// What [`rank`]'s pass over every horse reads of one.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Key {
    mass_kg: f64,
    /// NaN when unknown.
    height_m: f64,
    dynamic_load_factor: f64,
    range_n: f64,
    load_kg: f64,
    stride_frequency_hz: f64,
    breed: u32,
    /// `None`: nothing predicted.
    source: Option<PredictionSource>,
    unsound: bool,
    sound_unknown: bool,
    demo: bool,
}

impl Candidates {
    /// Sort `list` by horse id and pack its keys.
    pub fn new(mut list: Vec<HorseCandidate>) -> Self {
        list.sort_by(|a, b| a.horse_id.cmp(&b.horse_id));
        let mut breeds: Vec<String> = list.iter().map(|c| c.breed_key.clone()).collect();
        breeds.sort();
        breeds.dedup();
        let keys = list
            .iter()
            .map(|c| {
                let breed = breeds
                    .binary_search(&c.breed_key)
                    .expect("every breed key is listed") as u32;
                let p = c.prediction.as_ref();
                Key {
                    mass_kg: c.mass_kg,
                    height_m: c.height_m.unwrap_or(f64::NAN),
                    dynamic_load_factor: p.map_or(f64::NAN, |p| p.dynamic_load_factor),
                    range_n: p.map_or(f64::NAN, |p| p.range_n),
                    load_kg: p.map_or(f64::NAN, |p| p.load_kg),
                    stride_frequency_hz: p.map_or(f64::NAN, |p| p.stride_frequency_hz),
                    breed,
                    source: p.map(|p| p.source),
                    unsound: unsound(c),
                    sound_unknown: soundness_unknown(c),
                    demo: c.demo,
                }
            })
            .collect();
        let texts = list
            .iter()
            .map(|c| Texts {
                mass: c.mass_kg.to_string(),
                height: c.height_m.map(|h| h.to_string()).unwrap_or_default(),
            })
            .collect();
        let herd_of = |with_demo: bool| {
            HerdBands::of(
                list.iter()
                    .filter(|c| with_demo || !c.demo)
                    .filter_map(|c| c.prediction.as_ref())
                    .map(|p| (p.dynamic_load_factor, p.range_n, p.load_kg)),
            )
        };
        let herd = herd_of(true);
        let herd_without_demo = herd_of(false);
        Candidates {
            list,
            keys,
            texts,
            breeds,
            herd,
            herd_without_demo,
        }
    }

    /// The herd bands over every horse with a prediction (or, `without_demo`, over those
    /// not of the demo set); `None` below three such horses.
    pub fn herd(&self, without_demo: bool) -> Option<&HerdBands> {
        if without_demo {
            self.herd_without_demo.as_ref()
        } else {
            self.herd.as_ref()
        }
    }

    /// The bands of one horse among the whole herd; `None` without a prediction or a herd.
    pub fn bands_of(&self, c: &HorseCandidate) -> Option<HorseBands> {
        let p = c.prediction.as_ref()?;
        self.herd.as_ref()?.of_horse(p.dynamic_load_factor, p.range_n, p.load_kg)
    }

    /// The candidates, by horse id.
    pub fn as_slice(&self) -> &[HorseCandidate] {
        &self.list
    }

}

/// Per request: which breeds (by [`Candidates`]' index) the criteria allow.
fn allowed_breeds(k: &Criteria, breeds: &[String]) -> Option<Vec<bool>> {
    k.breed_keys
        .as_ref()
        .map(|allowed| breeds.iter().map(|b| allowed.contains(b)).collect())
}

/// The hard rules as bits of [`failures`]' answer, in [`Criterion`] order.
const HARD: [Criterion; 7] = [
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
fn failures(key: &Key, k: &Criteria, breeds: Option<&[bool]>) -> u8 {
    let mut f = 0u8;
    let mut fail = |i: usize, broken: bool| f |= (broken as u8) << i;
    fail(0, key.source.is_none());
    fail(1, too_heavy(k.rider_mass_kg / key.mass_kg, k.max_load_ratio));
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
fn soft_targets(k: &Criteria, r: &RiderNumbers) -> [(Criterion, Option<Target>, f64); 4] {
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

fn soft_count(k: &Criteria) -> usize {
    [
        k.peak_force_n,
        k.range_n,
        k.dynamic_load_factor,
        k.stride_frequency_hz,
    ]
    .iter()
    .filter(|t| t.is_some())
    .count()
}

/// The soft targets a request gives, in [`soft_targets`]' order, by the index of the
/// rider value each reads: made once per request for the pass over every horse.
struct SoftTargets {
    targets: [(usize, Target); 4],
    n: usize,
}

impl SoftTargets {
    fn new(k: &Criteria) -> Self {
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

/// The score of a packed horse (module docs): the mean of the criterion scores, summed in
/// [`soft_targets`]' order, as [`item`] writes the shares.
fn key_score(key: &Key, k: &Criteria, soft: &SoftTargets) -> f64 {
    if soft.n == 0 {
        return 1.0;
    }
    let r = rider_values(
        key.dynamic_load_factor,
        key.range_n,
        key.load_kg,
        key.stride_frequency_hz,
        k.rider_mass_kg,
    );
    let values = [
        r.peak_force_n,
        r.range_n,
        r.dynamic_load_factor,
        r.stride_frequency_hz,
    ];
    let sum: f64 = soft.targets[..soft.n]
        .iter()
        .map(|(which, t)| t.score(values[*which]))
        .sum();
    sum / soft.n as f64
}

/// A ranked horse in the selection of the best: score, source rank, position.
#[derive(Debug, Clone, Copy)]
struct Ranked(f64, u8, u32);

/// Best first ("less" is better): score, then source confidence, then position (the
/// horse id's order in [`Candidates`]).
impl Ord for Ranked {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0)
            .then(self.1.cmp(&o.1))
            .then(self.2.cmp(&o.2))
    }
}

impl PartialOrd for Ranked {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl PartialEq for Ranked {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}

impl Eq for Ranked {}

/// Rank `candidates` by `k`, returning the best `limit` and every excluded horse (in
/// horse-id order): [`rank_with`] without a limit on the excluded horses listed.
pub fn rank(k: &Criteria, candidates: &Candidates, limit: usize) -> Ranking {
    rank_with(k, candidates, limit, usize::MAX)
}

/// Rank `candidates` by `k`: the best `limit`, and the first `excluded_limit` excluded
/// horses with their reasons (all of them counted). One pass keeps the best `limit` in a
/// heap whose top is the worst of them, so a horse that does not make the list costs one
/// comparison; an excluded horse beyond the limit costs its rule bits and no text.
pub fn rank_with(k: &Criteria, candidates: &Candidates, limit: usize, excluded_limit: usize) -> Ranking {
    let breeds = allowed_breeds(k, &candidates.breeds);
    let soft = SoftTargets::new(k);
    let mut best: std::collections::BinaryHeap<Ranked> =
        std::collections::BinaryHeap::with_capacity(limit.min(candidates.keys.len()) + 1);
    let mut ranked_total = 0;
    let mut excluded_total = 0;
    let mut counts = [0usize; HARD.len()];
    let mut failed: Vec<u32> = Vec::new();
    // While nothing passes, the nearest excluded horses so far (fewest broken rules).
    let mut near: std::collections::BinaryHeap<Near> = std::collections::BinaryHeap::new();
    for (i, key) in candidates.keys.iter().enumerate() {
        let f = failures(key, k, breeds.as_deref());
        if f == 0 {
            let source = key.source.expect("a horse that passes has a prediction");
            ranked_total += 1;
            let r = Ranked(key_score(key, k, &soft), source.rank(), i as u32);
            if best.len() < limit {
                best.push(r);
            } else if let Some(mut worst) = best.peek_mut() {
                if r < *worst {
                    *worst = r;
                }
            }
            continue;
        }
        excluded_total += 1;
        for (b, c) in counts.iter_mut().enumerate() {
            *c += usize::from(f >> b & 1 == 1);
        }
        if failed.len() < excluded_limit {
            failed.push(i as u32);
        }
        if ranked_total == 0 {
            let score = key.source.map_or(-1.0, |_| key_score(key, k, &soft));
            let n = Near(f.count_ones(), score, key.source.map_or(u8::MAX, |s| s.rank()), i as u32);
            if near.len() < NEAREST {
                near.push(n);
            } else if let Some(mut worst) = near.peek_mut() {
                if n < *worst {
                    *worst = n;
                }
            }
        }
    }
    let herd = candidates.herd(k.exclude_demo).copied();
    let texts = ReasonTexts::new(k);
    let excluded = failed
        .iter()
        .map(|&i| {
            let c = &candidates.list[i as usize];
            Excluded {
                horse_id: c.horse_id.clone(),
                name: c.name.clone(),
                reasons: reasons(c, &candidates.texts[i as usize], k, &texts),
                demo: c.demo,
            }
        })
        .collect();
    let nearest = if ranked_total == 0 {
        near.into_sorted_vec()
            .iter()
            .map(|&Near(_, score, _, i)| {
                let c = &candidates.list[i as usize];
                Nearest {
                    horse: horse_ref(c),
                    reasons: reasons(c, &candidates.texts[i as usize], k, &texts),
                    score: c.prediction.as_ref().map(|_| score),
                    predicted: c.prediction.as_ref().map(|p| rider_numbers(p, k.rider_mass_kg)),
                }
            })
            .collect()
    } else {
        Vec::new()
    };
    let list = candidates.as_slice();
    let items = best
        .into_sorted_vec()
        .iter()
        .map(|&Ranked(s, _, i)| item(&list[i as usize], k, s, herd.as_ref()))
        .collect();
    Ranking {
        items,
        ranked_total,
        excluded,
        excluded_total,
        excluded_counts: HARD
            .iter()
            .zip(counts)
            .filter(|(_, n)| *n > 0)
            .map(|(&criterion, count)| ReasonCount { criterion, count })
            .collect(),
        nearest,
        bands: herd,
    }
}

/// An excluded horse in the selection of the nearest: broken rules, score (−1 without a
/// prediction), source rank (`u8::MAX` without), position. "Less" is nearer.
#[derive(Debug, Clone, Copy)]
struct Near(u32, f64, u8, u32);

impl Ord for Near {
    fn cmp(&self, o: &Self) -> Ordering {
        self.0
            .cmp(&o.0)
            .then(o.1.total_cmp(&self.1))
            .then(self.2.cmp(&o.2))
            .then(self.3.cmp(&o.3))
    }
}

impl PartialOrd for Near {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl PartialEq for Near {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}

impl Eq for Near {}

fn horse_ref(c: &HorseCandidate) -> HorseRef {
    HorseRef {
        id: c.horse_id.clone(),
        name: c.name.clone(),
        breed: c.breed.clone(),
        mass_kg: c.mass_kg,
        height_m: c.height_m,
        demo: c.demo,
    }
}

fn hard_check(
    criterion: Criterion,
    value: Option<f64>,
    target: Target,
    pass: Option<bool>,
    note: Option<String>,
) -> Check {
    Check {
        criterion,
        hard: true,
        value,
        target,
        pass,
        share: 0.0,
        note,
    }
}

/// The ranked horse's answer: its figures for the rider and every check.
fn item(c: &HorseCandidate, k: &Criteria, score: f64, herd: Option<&HerdBands>) -> MatchItem {
    let p = c
        .prediction
        .as_ref()
        .expect("ranked horses have a prediction");
    let r = rider_numbers(p, k.rider_mass_kg);
    let n = soft_count(k).max(1) as f64;
    let mut checks = Vec::with_capacity(8);
    for (criterion, target, value) in soft_targets(k, &r) {
        if let Some(t) = target {
            let s = t.score(value);
            checks.push(Check {
                criterion,
                hard: false,
                value: Some(value),
                target: t,
                pass: Some(s == 1.0),
                share: s / n,
                note: None,
            });
        }
    }
    checks.push(hard_check(
        Criterion::LoadRatio,
        Some(load_ratio(c, k)),
        Target {
            min: None,
            max: Some(k.max_load_ratio),
        },
        Some(true),
        None,
    ));
    if k.require_sound {
        let target = Target {
            min: None,
            max: Some(SOUND_SI_PCT),
        };
        checks.push(match &c.symmetry {
            Some(s) => hard_check(Criterion::Soundness, s.si_max_pct, target, Some(true), Some(s.note.clone())),
            None => hard_check(
                Criterion::Soundness,
                None,
                target,
                None,
                Some(SOUNDNESS_UNKNOWN.into()),
            ),
        });
    }
    if let Some(t) = k.horse_height_m {
        checks.push(match c.height_m {
            Some(h) => hard_check(Criterion::HorseHeightM, Some(h), t, Some(true), None),
            None => hard_check(
                Criterion::HorseHeightM,
                None,
                t,
                None,
                Some("height unknown: record the horse's height at the withers".into()),
            ),
        });
    }
    let (confidence, confidence_note) = Confidence::of(p.source, p.own_trials);
    let meets_all_targets = checks.iter().all(|c| c.hard || c.pass == Some(true));
    let headline = headline(c, k, &checks, confidence, &confidence_note);
    MatchItem {
        horse: horse_ref(c),
        score,
        predicted: r,
        checks,
        source: p.source,
        confidence,
        confidence_note,
        bands: herd.and_then(|h| h.of_horse(p.dynamic_load_factor, p.range_n, p.load_kg)),
        meets_all_targets,
        headline,
    }
}

/// Where a prediction comes from, in a therapist's words.
pub fn source_words(s: PredictionSource) -> &'static str {
    match s {
        PredictionSource::Fitted => "measured on this horse",
        PredictionSource::BreedMass => "estimated from its breed and body mass",
        PredictionSource::BreedTemplate => "estimated from other horses of its breed",
    }
}

impl Criterion {
    /// The criterion in a therapist's words.
    pub fn words(self) -> &'static str {
        match self {
            Criterion::Prediction => "a prediction",
            Criterion::LoadRatio => "rider-to-horse weight",
            Criterion::Breed => "breed",
            Criterion::Source => "where the prediction comes from",
            Criterion::Soundness => "soundness",
            Criterion::HorseHeightM => "horse height",
            Criterion::Demo => "demo horse",
            Criterion::PeakForceN => "peak back force",
            Criterion::RangeN => "force range",
            Criterion::DynamicLoadFactor => "dynamic load factor",
            Criterion::StrideFrequencyHz => "stride frequency",
        }
    }

    /// A value of this criterion in words with its unit (forces to the newton).
    pub fn value_words(self, v: f64) -> String {
        match self {
            Criterion::PeakForceN | Criterion::RangeN => format!("{v:.0} N"),
            Criterion::StrideFrequencyHz => format!("{v:.2} per second"),
            Criterion::HorseHeightM => format!("{v:.2} m"),
            _ => format!("{v:.2}"),
        }
    }

    /// A target of this criterion in words ("between 1.10 and 1.25", "at most 600 N").
    pub fn target_words(self, t: &Target) -> String {
        match (t.min, t.max) {
            (Some(a), Some(b)) => format!("between {} and {}", self.value_words(a), self.value_words(b)),
            (Some(a), None) => format!("at least {}", self.value_words(a)),
            (None, Some(b)) => format!("at most {}", self.value_words(b)),
            (None, None) => "any".into(),
        }
    }
}

/// The one-sentence verdict of a ranked horse: the targets it misses (never "meets" with
/// a miss), else that it meets them all, then every caution the therapist should read.
fn headline(c: &HorseCandidate, k: &Criteria, checks: &[Check], confidence: Confidence, note: &str) -> String {
    let missed: Vec<&Check> = checks
        .iter()
        .filter(|c| !c.hard && c.pass == Some(false))
        .collect();
    let soft = checks.iter().filter(|c| !c.hard).count();
    let mut h = match missed.as_slice() {
        [] if soft == 0 => "No therapy targets given: ranked by how far its prediction can be trusted".to_string(),
        [] => "Meets every target".to_string(),
        [first, rest @ ..] => {
            let mut m = format!(
                "Misses the {} target: {} for this rider, wanted {}",
                first.criterion.words(),
                first.value.map_or("unknown".into(), |v| first.criterion.value_words(v)),
                first.criterion.target_words(&first.target)
            );
            if !rest.is_empty() {
                let names: Vec<&str> = rest.iter().map(|c| c.criterion.words()).collect();
                m.push_str(&format!("; also misses {}", names.join(" and ")));
            }
            m
        }
    };
    if confidence != Confidence::High {
        h.push_str(&format!(". Lower confidence: {note}"));
    }
    if !k.require_sound {
        if unsound(c) {
            h.push_str(". Flagged possibly unsound: its left and right legs load the ground unevenly");
        } else if soundness_unknown(c) {
            h.push_str(". Soundness not checked yet: no left and right trials");
        }
    }
    if c.demo {
        h.push_str(". A demo horse: made-up data, not a horse of this centre");
    }
    h.push('.');
    h
}

fn fmt_target(t: &Target) -> String {
    match (t.min, t.max) {
        (Some(a), Some(b)) => format!("{a}–{b}"),
        (Some(a), None) => format!("at least {a}"),
        (None, Some(b)) => format!("at most {b}"),
        (None, None) => "any".into(),
    }
}

/// The parts of the exclusion messages that depend only on the request, written once per
/// request (float formatting is most of what writing the reasons costs).
struct ReasonTexts {
    /// `the rider (70 kg) is `
    load_prefix: String,
    /// ` kg), above the allowed 0.2`
    load_suffix: String,
    /// ` m is outside the requested at most 1.65 m`
    height_suffix: String,
}

impl ReasonTexts {
    fn new(k: &Criteria) -> Self {
        ReasonTexts {
            load_prefix: format!("the rider ({} kg) is ", k.rider_mass_kg),
            load_suffix: format!(" kg), above the allowed {}", k.max_load_ratio),
            height_suffix: k
                .horse_height_m
                .map(|t| format!(" m is outside the requested {} m", fmt_target(&t)))
                .unwrap_or_default(),
        }
    }
}

/// `{:.3}` of a non-negative ratio, by integer arithmetic (the float formatter is slow).
fn fixed3(v: f64) -> String {
    if !(v.is_finite() && (0.0..1e12).contains(&v)) {
        return format!("{v:.3}");
    }
    let m = (v * 1000.0).round() as u64;
    format!("{}.{:03}", m / 1000, m % 1000)
}

/// Why a horse whose soundness is unknown is excluded while soundness is required.
const SOUNDNESS_UNKNOWN: &str = "soundness unknown: no left and right trials yet, so the symmetry of its steps cannot be checked; record a left and a right trial at the walk";

/// Every hard criterion `c` fails, in words. `texts`: the candidate's display texts.
fn reasons(c: &HorseCandidate, texts: &Texts, k: &Criteria, rt: &ReasonTexts) -> Vec<Reason> {
    let mut out = Vec::with_capacity(2);
    let mut push = |criterion, message: String| out.push(Reason { criterion, message });
    if c.prediction.is_none() {
        push(Criterion::Prediction, "nothing is predicted for this horse yet: upload a walk trial with kinematics for it or for its breed".into());
    }
    let ratio = load_ratio(c, k);
    if too_heavy(ratio, k.max_load_ratio) {
        let ratio = fixed3(ratio);
        let mut m = String::with_capacity(
            rt.load_prefix.len() + ratio.len() + 24 + texts.mass.len() + rt.load_suffix.len(),
        );
        m.push_str(&rt.load_prefix);
        m.push_str(&ratio);
        m.push_str(" of the horse's mass (");
        m.push_str(&texts.mass);
        m.push_str(&rt.load_suffix);
        push(Criterion::LoadRatio, m);
    }
    if let Some(b) = &k.breed_keys {
        if !b.contains(&c.breed_key) {
            push(
                Criterion::Breed,
                format!("its breed, {}, is not among the breeds asked for", c.breed),
            );
        }
    }
    if let (Some(s), Some(p)) = (&k.sources, &c.prediction) {
        if !s.contains(&p.source) {
            push(
                Criterion::Source,
                format!("its prediction is {}, which was not asked for", source_words(p.source)),
            );
        }
    }
    if k.require_sound && unsound(c) {
        let s = c.symmetry.as_ref().expect("unsound implies a symmetry");
        push(Criterion::Soundness, s.note.clone());
    } else if k.require_sound && soundness_unknown(c) {
        push(Criterion::Soundness, SOUNDNESS_UNKNOWN.into());
    }
    if let (Some(t), Some(h)) = (&k.horse_height_m, c.height_m) {
        if !t.contains(h) {
            let mut m = String::with_capacity(7 + texts.height.len() + rt.height_suffix.len());
            m.push_str("height ");
            m.push_str(&texts.height);
            m.push_str(&rt.height_suffix);
            push(Criterion::HorseHeightM, m);
        }
    }
    if k.exclude_demo && c.demo {
        push(
            Criterion::Demo,
            "a demo horse (made-up data), and the demo horses were left out".into(),
        );
    }
    out
}
