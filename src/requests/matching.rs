//! `POST /matches` request and response (docs/api.md#matching): the JSON shape, its
//! validation (every problem names its field), and [`run_match`], which ranks given
//! candidates with [`crate::model::matching`] (hard criteria, score formula and tie
//! breaks are documented there).
//!
//! Pure: the caller loads the candidates (the service from its database).

use serde::{Deserialize, Serialize};

use super::problem;
use crate::domain::plausible;
use crate::model::bands::{
    range_cuts_n, Cuts, Intensity, DYNAMIC_LOAD_FACTOR_CUTS, RANGE_PER_WEIGHT_CUTS,
};
use crate::model::matching::{
    rank_with, Candidates, Criteria, Excluded, MatchItem, Nearest, ReasonCount, Target,
};
use crate::model::metrics::{LINEAR_SCALING_ASSUMPTION, PHONE_RIDER_ASSUMPTION};
use crate::model::reference::breed_key;
use crate::problem::{InvalidInput, Problem};

/// The heaviest rider accepted, kg: the hard range's top ([`plausible::RIDER_MASS_KG`]).
pub const MAX_RIDER_MASS_KG: f64 = plausible::RIDER_MASS_KG.hard.1;
/// The tallest rider accepted, m ([`plausible::RIDER_HEIGHT_M`]).
pub const MAX_RIDER_HEIGHT_M: f64 = plausible::RIDER_HEIGHT_M.hard.1;
/// Default share of the horse's mass a rider may be (docs/api.md#matching).
pub const DEFAULT_MAX_LOAD_RATIO: f64 = 0.20;
/// Default and largest number of ranked horses returned (docs/api.md#pagination).
pub const DEFAULT_LIMIT: usize = 50;
pub const MAX_LIMIT: usize = 500;
/// Default and largest number of excluded horses listed with their reasons (all are
/// counted, per rule). The cap keeps an answer bounded whatever the herd: 500 listed
/// exclusions are about 100 KB of JSON, where a 10,000-horse herd's 8,500 were 1.65 MB
/// (docs/PERFORMANCE.md). The same bound as `limit`.
pub const DEFAULT_EXCLUDED_LIMIT: usize = 50;
pub const MAX_EXCLUDED_LIMIT: usize = 500;

/// The rider.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Rider {
    /// Body mass, kg, 8 to 250 (docs/plausible-input.md: a match is no record, so an
    /// unusual mass needs no confirmation).
    #[schema(minimum = 8.0, maximum = 250.0)]
    pub mass_kg: f64,
    /// Height, m, 0.6 to 2.5; recorded with the request, not used in the ranking.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0.6, maximum = 2.5)]
    pub height_m: Option<f64>,
}

pub use crate::model::matching::{Needs, TargetIn};

/// `POST /matches` body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MatchRequest {
    pub rider: Rider,
    #[serde(default)]
    pub needs: Needs,
    /// Ranked horses to return, 1..=500; default 50.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 1, maximum = 500)]
    pub limit: Option<usize>,
    /// Excluded horses listed with their reasons, 0..=500; default 50. All are counted
    /// per rule in `excluded.by_reason`, whatever this limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0, maximum = 500)]
    pub excluded_limit: Option<usize>,
}

/// `POST /matches` answer: the best matches first, the excluded horses counted per rule
/// and the first `excluded_limit` with their reasons, the nearest horses when none passes,
/// the herd bands, and the linear-scaling assumption behind the rider's forces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct MatchResponse {
    pub items: Vec<MatchItem>,
    /// Horses that passed every hard criterion; `items` holds the first `limit` of them.
    pub ranked_total: usize,
    pub excluded: ExcludedSummary,
    /// When no horse passes: the three nearest, each with the rules it breaks.
    pub nearest: Vec<Nearest>,
    /// The thresholds of the intensity words, the range's for this rider (always given
    /// now; `null` in matches saved before, below three horses).
    pub bands: Option<BandsAnswer>,
    /// The dynamic load factor target that was used, and where it came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intensity: Option<IntensityAnswer>,
    pub assumption: String,
}

/// The excluded horses: all counted, the first `limit` listed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ExcludedSummary {
    /// Every horse that broke a hard rule.
    pub total: usize,
    /// Per rule, how many horses break it (a horse may break several).
    pub by_reason: Vec<ReasonCount>,
    /// The first `limit` of them (by horse id), with every rule each breaks.
    pub horses: Vec<Excluded>,
    /// The `excluded_limit` that applied.
    pub limit: usize,
}

/// The intensity words' thresholds in the answer (docs/model.md#intensity), the range's
/// for this rider, and the herd the positions were taken among.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct BandsAnswer {
    /// The horses with a prediction that the herd positions were taken among.
    pub horses: usize,
    /// Below `lower` is gentle, above `upper` strong, moderate between (fixed).
    pub dynamic_load_factor: Cuts,
    /// The same for the force range for this rider, N (fixed weights of the rider).
    pub range_n: Cuts,
    /// In words: where the thresholds come from.
    pub basis: String,
}

/// Where the intensity thresholds come from, in words, from the model's cuts.
pub fn bands_basis() -> String {
    let (d, r) = (DYNAMIC_LOAD_FACTOR_CUTS, RANGE_PER_WEIGHT_CUTS);
    format!(
        "fixed thresholds, the same for every herd: by dynamic load factor, gentle below {:.2} and strong above {:.2}, midway between the thesis's thoroughbreds (1.16), quarter horses (1.22) and paso fino (1.30); by force range, gentle below {:.2} and strong above {:.2} of the rider's weight; a horse's word is the stronger of the two",
        d.lower, d.upper, r.lower, r.upper
    )
}

/// How `needs.intensity` became dynamic load factor and force range targets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct IntensityAnswer {
    pub intensity: Intensity,
    /// The target used for the dynamic load factor.
    pub dynamic_load_factor: Target,
    /// The target used for the force range for this rider, N; absent in matches saved
    /// before the preset set one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range_n: Option<Target>,
    /// False when both an explicit `dynamic_load_factor` and `range_n` were given and won.
    pub applied: bool,
    pub note: String,
}

/// A target's problems (finite, non-negative, `min ≤ max`) and the model's target.
fn target(
    field: &str,
    unit: &str,
    t: Option<TargetIn>,
    problems: &mut Vec<Problem>,
) -> Option<Target> {
    let t = t?;
    let mut ok = true;
    for (end, v) in [("min", t.min), ("max", t.max)] {
        if let Some(v) = v {
            if !(v.is_finite() && v >= 0.0) {
                problems.push(problem(
                    format!("{field}.{end}"),
                    format!("must be a non-negative number{unit}, is {v}"),
                ));
                ok = false;
            }
        }
    }
    if let (Some(lo), Some(hi)) = (t.min, t.max) {
        if ok && lo > hi {
            problems.push(problem(
                format!("{field}.min"),
                format!("the lower end ({lo}) is above the upper end ({hi}); swap them"),
            ));
            ok = false;
        }
    }
    ok.then_some(Target {
        min: t.min,
        max: t.max,
    })
}

/// Validate a request into the model's criteria and the limit (all problems at once).
pub fn criteria(req: &MatchRequest) -> Result<(Criteria, usize), InvalidInput> {
    let mut problems = Vec::new();
    check_rider(&req.rider, &mut problems);
    let criteria = needs_criteria(&req.needs, req.rider.mass_kg, &mut problems);
    let limit = limits(req, &mut problems);
    if !problems.is_empty() {
        return Err(InvalidInput { problems });
    }
    Ok((criteria, limit))
}

/// The rider's problems: mass and, when given, height inside their hard ranges
/// (docs/plausible-input.md; a match is no record, so the usual ranges do not apply).
fn check_rider(rider: &Rider, problems: &mut Vec<Problem>) {
    let found = [
        plausible::RIDER_MASS_KG.refusal(rider.mass_kg),
        rider
            .height_m
            .and_then(|h| plausible::RIDER_HEIGHT_M.refusal(h)),
    ];
    for mut p in found.into_iter().flatten() {
        p.field = p.field.map(|f| format!("rider.{f}"));
        problems.push(p);
    }
}

/// The needs' problems and, for a rider of `m` kg, the model's criteria (meaningful only
/// when no problem was found).
fn needs_criteria(n: &Needs, m: f64, problems: &mut Vec<Problem>) -> Criteria {
    let mut checked =
        |field: &str, unit: &str, t: Option<TargetIn>| target(field, unit, t, problems);
    let peak = checked("needs.peak_force_n", " of N", n.peak_force_n);
    let dlf = checked("needs.dynamic_load_factor", "", n.dynamic_load_factor);
    let range = checked("needs.range_n", " of N", n.range_n);
    let freq = checked("needs.stride_frequency_hz", " of Hz", n.stride_frequency_hz);
    let height = checked("needs.horse_height_m", " of m", n.horse_height_m);
    let ratio = max_load_ratio(n, problems);
    let breed_keys = breed_keys_of(n, problems);
    if n.sources.as_ref().is_some_and(|s| s.is_empty()) {
        problems.push(problem(
            "needs.sources",
            "is empty, which would exclude every horse; allow at least one of fitted, breed_mass, breed_template, or leave it out",
        ));
    }
    Criteria {
        rider_mass_kg: m,
        peak_force_n: peak,
        range_n: range,
        dynamic_load_factor: dlf,
        stride_frequency_hz: freq,
        horse_height_m: height,
        max_load_ratio: ratio,
        breed_keys,
        require_sound: n.require_sound.unwrap_or(true),
        sources: n.sources.clone(),
        exclude_demo: n.exclude_demo.unwrap_or(false),
    }
}

/// The `max_load_ratio` to apply (default [`DEFAULT_MAX_LOAD_RATIO`]); a problem unless in (0, 1].
fn max_load_ratio(n: &Needs, problems: &mut Vec<Problem>) -> f64 {
    let ratio = n.max_load_ratio.unwrap_or(DEFAULT_MAX_LOAD_RATIO);
    if !(ratio.is_finite() && ratio > 0.0 && ratio <= 1.0) {
        problems.push(problem(
            "needs.max_load_ratio",
            format!(
                "must be more than 0 and at most 1 (the rider's mass over the horse's), is {ratio}"
            ),
        ));
    }
    ratio
}

/// The keys of the breeds asked for, if any; a problem for an empty list and for each name without a key.
fn breed_keys_of(n: &Needs, problems: &mut Vec<Problem>) -> Option<Vec<String>> {
    let breed_keys = n
        .breeds
        .as_ref()
        .map(|b| b.iter().map(|s| breed_key(s)).collect::<Vec<_>>());
    if let Some(keys) = &breed_keys {
        if keys.is_empty() {
            problems.push(problem("needs.breeds", "is empty, which would exclude every horse; name at least one breed or leave it out"));
        }
        for (i, k) in keys.iter().enumerate() {
            if k.is_empty() {
                problems.push(problem(
                    format!("needs.breeds[{i}]"),
                    "has no letters or digits; name a breed",
                ));
            }
        }
    }
    breed_keys
}

/// The `limit` to apply; problems for an `excluded_limit` or a `limit` out of range, in that order.
fn limits(req: &MatchRequest, problems: &mut Vec<Problem>) -> usize {
    let excluded_limit = excluded_limit(req);
    if excluded_limit > MAX_EXCLUDED_LIMIT {
        problems.push(problem(
            "excluded_limit",
            format!("must be between 0 and {MAX_EXCLUDED_LIMIT}, is {excluded_limit}: every excluded horse is counted per rule in `excluded.by_reason` anyway; ask for at most {MAX_EXCLUDED_LIMIT} listed with their reasons"),
        ));
    }
    let limit = req.limit.unwrap_or(DEFAULT_LIMIT);
    if !(1..=MAX_LIMIT).contains(&limit) {
        problems.push(problem(
            "limit",
            format!("must be between 1 and {MAX_LIMIT}, is {limit}"),
        ));
    }
    limit
}

/// The excluded horses listed for `req` (validated by [`criteria`]).
fn excluded_limit(req: &MatchRequest) -> usize {
    req.excluded_limit.unwrap_or(DEFAULT_EXCLUDED_LIMIT)
}

/// Apply `needs.intensity` to `criteria` (docs/model.md#intensity): the word's band of
/// the dynamic load factor and of the force range (in weights of this rider) become the
/// targets, each unless the request gives that target itself.
fn apply_intensity(req: &MatchRequest, criteria: &mut Criteria) -> Option<IntensityAnswer> {
    let intensity = req.needs.intensity?;
    let band = |c: Cuts| {
        let (min, max) = c.range(intensity);
        Target { min, max }
    };
    let word = intensity.word();
    let dlf_given = criteria.dynamic_load_factor.is_some();
    let range_given = criteria.range_n.is_some();
    let dlf = *criteria
        .dynamic_load_factor
        .get_or_insert(band(DYNAMIC_LOAD_FACTOR_CUTS));
    let range = *criteria
        .range_n
        .get_or_insert(band(range_cuts_n(criteria.rider_mass_kg)));
    let note = match (dlf_given, range_given) {
        (true, true) => format!(
            "the dynamic load factor and force range targets given were used instead of the {word} band"
        ),
        (true, false) => format!("{word} by force range; the dynamic load factor target given was used instead of the {word} band"),
        (false, true) => format!("{word} by dynamic load factor; the force range target given was used instead of the {word} band"),
        (false, false) => format!("asked for {word} movement: targets for both the peak (the dynamic load factor) and the swing (the force range) in the {word} band of the fixed thresholds. A horse fits when both lie in it; its one movement word is the stronger of the two, so a horse called {word} may fit only partly"),
    };
    Some(IntensityAnswer {
        intensity,
        dynamic_load_factor: dlf,
        range_n: Some(range),
        applied: !(dlf_given && range_given),
        note,
    })
}

/// Match a rider against `candidates`, or say which request fields are wrong.
pub fn run_match(
    req: &MatchRequest,
    candidates: &Candidates,
) -> Result<MatchResponse, InvalidInput> {
    let (mut criteria, limit) = criteria(req)?;
    let intensity = apply_intensity(req, &mut criteria);
    let excluded_limit = excluded_limit(req);
    let r = rank_with(&criteria, candidates, limit, excluded_limit);
    let mut assumption = LINEAR_SCALING_ASSUMPTION.to_string();
    if r.items
        .iter()
        .any(|i| i.source == crate::model::prediction::PredictionSource::MeasuredImu)
    {
        assumption = format!("{assumption} {PHONE_RIDER_ASSUMPTION}");
    }
    Ok(MatchResponse {
        items: r.items,
        ranked_total: r.ranked_total,
        excluded: ExcludedSummary {
            total: r.excluded_total,
            by_reason: r.excluded_counts,
            horses: r.excluded,
            limit: excluded_limit,
        },
        nearest: r.nearest,
        bands: Some(BandsAnswer {
            horses: r.herd_horses,
            dynamic_load_factor: DYNAMIC_LOAD_FACTOR_CUTS,
            range_n: range_cuts_n(criteria.rider_mass_kg),
            basis: bands_basis(),
        }),
        intensity,
        assumption,
    })
}
