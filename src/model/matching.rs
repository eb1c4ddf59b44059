//! Horse–rider matching (API.md `POST /matches`): hard criteria that exclude a horse, with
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
//! - `soundness` (when `require_sound`, the default): its GRF symmetry index is above 5 %.
//! - `horse_height_m`: its height is outside the requested range. Treated as hard because
//!   a therapist chooses the height for mounting (ramp, hoist) and for the side walkers'
//!   reach, which no other quality makes up for.
//!
//! An UNKNOWN value never excludes: a horse without left and right trials (soundness
//! unknown) or without a recorded height is ranked, and its check says `pass: null`
//! with what to do. Excluding it would hide a horse that may well suit; flagging lets the
//! therapist measure it first.
//!
//! # Soft targets (rank)
//!
//! `peak_force_n`, `range_n`, `dynamic_load_factor` and `stride_frequency_hz`, each an
//! optional `{min, max}`. Forces are for THIS rider (MODEL.md §9, linear in the load):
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

use std::cmp::Ordering;

use serde::{Deserialize, Serialize};

use super::metrics::rider_peak_force_n;
use super::prediction::{Prediction, PredictionSource, Symmetry, SOUND_SI_PCT};

/// The prediction's numbers that matching uses, at the prediction's load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
        })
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
}

/// A target range; either end may be open.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Criterion {
    Prediction,
    LoadRatio,
    Breed,
    Source,
    Soundness,
    HorseHeightM,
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
}

/// The predicted figures for this rider (MODEL.md §9; linear in the load).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
    RiderNumbers {
        peak_force_n: rider_peak_force_n(p.dynamic_load_factor, rider_mass_kg),
        range_n: p.range_n * rider_mass_kg / p.load_kg,
        dynamic_load_factor: p.dynamic_load_factor,
        stride_frequency_hz: p.stride_frequency_hz,
    }
}

/// One criterion as judged for one horse.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HorseRef {
    pub id: String,
    pub name: String,
    pub breed: String,
    pub mass_kg: f64,
    pub height_m: Option<f64>,
}

/// One ranked horse.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MatchItem {
    pub horse: HorseRef,
    /// In [0, 1]; see the module docs.
    pub score: f64,
    pub predicted: RiderNumbers,
    pub checks: Vec<Check>,
    pub source: PredictionSource,
}

/// Why a horse was excluded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reason {
    pub criterion: Criterion,
    pub message: String,
}

/// One excluded horse and all the hard criteria it fails.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Excluded {
    pub horse_id: String,
    pub name: String,
    pub reasons: Vec<Reason>,
}

/// The outcome of a match.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ranking {
    /// The best `limit` ranked horses, best first.
    pub items: Vec<MatchItem>,
    /// How many horses passed every hard criterion (`items` holds the first `limit`).
    pub ranked_total: usize,
    /// Every horse that failed a hard criterion, in candidate order.
    pub excluded: Vec<Excluded>,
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

/// Whether `c` passes every hard criterion (no allocation).
fn passes(c: &HorseCandidate, k: &Criteria) -> bool {
    let Some(p) = &c.prediction else { return false };
    let ratio = load_ratio(c, k);
    if too_heavy(ratio, k.max_load_ratio) {
        return false;
    }
    if k.breed_keys
        .as_ref()
        .is_some_and(|b| !b.contains(&c.breed_key))
    {
        return false;
    }
    if k.sources.as_ref().is_some_and(|s| !s.contains(&p.source)) {
        return false;
    }
    if k.require_sound && unsound(c) {
        return false;
    }
    if let (Some(t), Some(h)) = (&k.horse_height_m, c.height_m) {
        if !t.contains(h) {
            return false;
        }
    }
    true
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

/// The score of a horse with prediction `p` (module docs).
pub fn score(p: &PredictedNumbers, k: &Criteria) -> f64 {
    let r = rider_numbers(p, k.rider_mass_kg);
    let n = soft_count(k);
    if n == 0 {
        return 1.0;
    }
    let sum: f64 = soft_targets(k, &r)
        .iter()
        .filter_map(|(_, t, v)| t.map(|t| t.score(*v)))
        .sum();
    sum / n as f64
}

/// Best first: score, then source confidence, then horse id, then position.
fn order(a: &(f64, u8, usize), b: &(f64, u8, usize), cands: &[HorseCandidate]) -> Ordering {
    b.0.total_cmp(&a.0)
        .then(a.1.cmp(&b.1))
        .then_with(|| cands[a.2].horse_id.cmp(&cands[b.2].horse_id))
        .then(a.2.cmp(&b.2))
}

/// Rank `candidates` by `k`, returning the best `limit` and every excluded horse.
pub fn rank(k: &Criteria, candidates: &[HorseCandidate], limit: usize) -> Ranking {
    let mut scored: Vec<(f64, u8, usize)> = Vec::with_capacity(candidates.len());
    let mut excluded = Vec::new();
    for (i, c) in candidates.iter().enumerate() {
        match (&c.prediction, passes(c, k)) {
            (Some(p), true) => scored.push((score(p, k), p.source.rank(), i)),
            _ => excluded.push(Excluded {
                horse_id: c.horse_id.clone(),
                name: c.name.clone(),
                reasons: reasons(c, k),
            }),
        }
    }
    let ranked_total = scored.len();
    let limit = limit.min(scored.len());
    if limit > 0 && limit < scored.len() {
        scored.select_nth_unstable_by(limit - 1, |a, b| order(a, b, candidates));
    }
    scored.truncate(limit);
    scored.sort_unstable_by(|a, b| order(a, b, candidates));
    let items = scored
        .iter()
        .map(|&(s, _, i)| item(&candidates[i], k, s))
        .collect();
    Ranking {
        items,
        ranked_total,
        excluded,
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
fn item(c: &HorseCandidate, k: &Criteria, score: f64) -> MatchItem {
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
                Some("soundness unknown: no left and right trials to compute the GRF symmetry index; upload both sides".into()),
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
    MatchItem {
        horse: HorseRef {
            id: c.horse_id.clone(),
            name: c.name.clone(),
            breed: c.breed.clone(),
            mass_kg: c.mass_kg,
            height_m: c.height_m,
        },
        score,
        predicted: r,
        checks,
        source: p.source,
    }
}

fn fmt_target(t: &Target) -> String {
    match (t.min, t.max) {
        (Some(a), Some(b)) => format!("{a}–{b}"),
        (Some(a), None) => format!("at least {a}"),
        (None, Some(b)) => format!("at most {b}"),
        (None, None) => "any".into(),
    }
}

/// Every hard criterion `c` fails, in words.
fn reasons(c: &HorseCandidate, k: &Criteria) -> Vec<Reason> {
    let mut out = Vec::new();
    let mut push = |criterion, message: String| out.push(Reason { criterion, message });
    if c.prediction.is_none() {
        push(Criterion::Prediction, "nothing is predicted for this horse yet: upload a walk trial with kinematics for it or for its breed".into());
    }
    let ratio = load_ratio(c, k);
    if too_heavy(ratio, k.max_load_ratio) {
        push(
            Criterion::LoadRatio,
            format!(
                "the rider ({} kg) is {ratio:.3} of the horse's mass ({} kg), above the allowed {}",
                k.rider_mass_kg, c.mass_kg, k.max_load_ratio
            ),
        );
    }
    if let Some(b) = &k.breed_keys {
        if !b.contains(&c.breed_key) {
            push(
                Criterion::Breed,
                format!("breed `{}` is not among the requested breeds", c.breed),
            );
        }
    }
    if let (Some(s), Some(p)) = (&k.sources, &c.prediction) {
        if !s.contains(&p.source) {
            let name = serde_json::to_value(p.source)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_default();
            push(
                Criterion::Source,
                format!("its prediction comes from `{name}`, which the request does not allow"),
            );
        }
    }
    if k.require_sound && unsound(c) {
        let s = c.symmetry.as_ref().expect("unsound implies a symmetry");
        push(Criterion::Soundness, s.note.clone());
    }
    if let (Some(t), Some(h)) = (&k.horse_height_m, c.height_m) {
        if !t.contains(h) {
            push(
                Criterion::HorseHeightM,
                format!("height {h} m is outside the requested {} m", fmt_target(t)),
            );
        }
    }
    out
}
