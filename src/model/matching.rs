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
        Candidates {
            list,
            keys,
            texts,
            breeds,
        }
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

/// Whether a horse passes every hard criterion (no allocation). `breeds`: the allowed
/// breeds by index, `None` for any.
fn passes(key: &Key, k: &Criteria, breeds: Option<&[bool]>) -> bool {
    let Some(source) = key.source else {
        return false;
    };
    if too_heavy(k.rider_mass_kg / key.mass_kg, k.max_load_ratio) {
        return false;
    }
    if breeds.is_some_and(|b| !b[key.breed as usize]) {
        return false;
    }
    if k.sources.as_ref().is_some_and(|s| !s.contains(&source)) {
        return false;
    }
    if k.require_sound && key.unsound {
        return false;
    }
    if let Some(t) = &k.horse_height_m {
        if !key.height_m.is_nan() && !t.contains(key.height_m) {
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
/// horse-id order). One pass keeps the best `limit` in a heap whose top is the worst of
/// them, so a horse that does not make the list costs one comparison.
pub fn rank(k: &Criteria, candidates: &Candidates, limit: usize) -> Ranking {
    let breeds = allowed_breeds(k, &candidates.breeds);
    let soft = SoftTargets::new(k);
    let mut best: std::collections::BinaryHeap<Ranked> =
        std::collections::BinaryHeap::with_capacity(limit.min(candidates.keys.len()) + 1);
    let mut ranked_total = 0;
    let mut failed: Vec<u32> = Vec::new();
    for (i, key) in candidates.keys.iter().enumerate() {
        match key.source {
            Some(source) if passes(key, k, breeds.as_deref()) => {
                ranked_total += 1;
                let r = Ranked(key_score(key, k, &soft), source.rank(), i as u32);
                if best.len() < limit {
                    best.push(r);
                } else if let Some(mut worst) = best.peek_mut() {
                    if r < *worst {
                        *worst = r;
                    }
                }
            }
            _ => failed.push(i as u32),
        }
    }
    let texts = ReasonTexts::new(k);
    let excluded = failed
        .iter()
        .map(|&i| {
            let c = &candidates.list[i as usize];
            Excluded {
                horse_id: c.horse_id.clone(),
                name: c.name.clone(),
                reasons: reasons(c, &candidates.texts[i as usize], k, &texts),
            }
        })
        .collect();
    let candidates = candidates.as_slice();
    let scored = best.into_sorted_vec();
    let items = scored
        .iter()
        .map(|&Ranked(s, _, i)| item(&candidates[i as usize], k, s))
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
            let mut m = String::with_capacity(7 + texts.height.len() + rt.height_suffix.len());
            m.push_str("height ");
            m.push_str(&texts.height);
            m.push_str(&rt.height_suffix);
            push(Criterion::HorseHeightM, m);
        }
    }
    out
}
