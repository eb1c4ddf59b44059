//! `POST /matches` request and response (API.md "Matching"): the JSON shape, its
//! validation (every problem names its field), and [`run_match`], which ranks given
//! candidates with [`crate::model::matching`] (hard criteria, score formula and tie
//! breaks are documented there).
//!
//! Pure: the caller loads the candidates (the service from its database).

use serde::{Deserialize, Serialize};

use crate::model::matching::{rank, Candidates, Criteria, Excluded, MatchItem, Target};
use crate::model::metrics::LINEAR_SCALING_ASSUMPTION;
use crate::model::prediction::PredictionSource;
use crate::model::reference::breed_key;
use crate::problem::{InvalidInput, Problem};

/// The heaviest rider accepted, kg.
pub const MAX_RIDER_MASS_KG: f64 = 250.0;
/// The tallest rider accepted, m.
pub const MAX_RIDER_HEIGHT_M: f64 = 2.5;
/// Default share of the horse's mass a rider may be (API.md).
pub const DEFAULT_MAX_LOAD_RATIO: f64 = 0.20;
/// Default and largest number of ranked horses returned (API.md list conventions).
pub const DEFAULT_LIMIT: usize = 50;
pub const MAX_LIMIT: usize = 500;

/// The rider.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rider {
    /// Body mass, kg, in (0, 250].
    pub mass_kg: f64,
    /// Height, m; recorded with the request, not used in the ranking.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_m: Option<f64>,
}

/// A target range in the request (`{min?, max?}`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetIn {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
}

/// What the rider's therapy needs. Forces are for this rider (MODEL.md §9).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Needs {
    /// Peak back force for this rider, N (soft target).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub peak_force_n: Option<TargetIn>,
    /// Dynamic load factor, peak / (load · g) (soft target).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamic_load_factor: Option<TargetIn>,
    /// Peak-to-trough range for this rider, N (soft target).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range_n: Option<TargetIn>,
    /// Stride frequency, Hz (soft target).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stride_frequency_hz: Option<TargetIn>,
    /// Horse height at the withers, m (hard: excludes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub horse_height_m: Option<TargetIn>,
    /// Largest rider mass / horse mass, in (0, 1]; default 0.20.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_load_ratio: Option<f64>,
    /// Allowed breeds (free text, compared by normalised key); default any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub breeds: Option<Vec<String>>,
    /// Exclude horses whose GRF symmetry index is above 5 %; default true.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub require_sound: Option<bool>,
    /// Allowed prediction sources; default any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sources: Option<Vec<PredictionSource>>,
}

/// `POST /matches` body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MatchRequest {
    pub rider: Rider,
    #[serde(default)]
    pub needs: Needs,
    /// Ranked horses to return, 1..=500; default 50.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limit: Option<usize>,
}

/// `POST /matches` answer: the best matches first, every excluded horse with its
/// reasons, and the linear-scaling assumption behind the rider's forces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MatchResponse {
    pub items: Vec<MatchItem>,
    /// Horses that passed every hard criterion; `items` holds the first `limit` of them.
    pub ranked_total: usize,
    pub excluded: Vec<Excluded>,
    pub assumption: String,
}

fn problem(field: impl Into<String>, message: impl Into<String>) -> Problem {
    Problem {
        field: Some(field.into()),
        column: None,
        line: None,
        message: message.into(),
    }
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
                format!("must not exceed {field}.max ({lo} > {hi}); swap them"),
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
    let m = req.rider.mass_kg;
    if !(m.is_finite() && m > 0.0 && m <= MAX_RIDER_MASS_KG) {
        problems.push(problem(
            "rider.mass_kg",
            format!("must be in (0, {MAX_RIDER_MASS_KG}] kg, is {m}"),
        ));
    }
    if let Some(h) = req.rider.height_m {
        if !(h.is_finite() && h > 0.0 && h <= MAX_RIDER_HEIGHT_M) {
            problems.push(problem(
                "rider.height_m",
                format!("must be in (0, {MAX_RIDER_HEIGHT_M}] m, is {h}"),
            ));
        }
    }
    let n = &req.needs;
    let peak = target("needs.peak_force_n", " of N", n.peak_force_n, &mut problems);
    let dlf = target(
        "needs.dynamic_load_factor",
        "",
        n.dynamic_load_factor,
        &mut problems,
    );
    let range = target("needs.range_n", " of N", n.range_n, &mut problems);
    let freq = target(
        "needs.stride_frequency_hz",
        " of Hz",
        n.stride_frequency_hz,
        &mut problems,
    );
    let height = target(
        "needs.horse_height_m",
        " of m",
        n.horse_height_m,
        &mut problems,
    );
    let ratio = n.max_load_ratio.unwrap_or(DEFAULT_MAX_LOAD_RATIO);
    if !(ratio.is_finite() && ratio > 0.0 && ratio <= 1.0) {
        problems.push(problem(
            "needs.max_load_ratio",
            format!("must be in (0, 1] (rider mass over horse mass), is {ratio}"),
        ));
    }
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
    if n.sources.as_ref().is_some_and(|s| s.is_empty()) {
        problems.push(problem(
            "needs.sources",
            "is empty, which would exclude every horse; allow at least one of fitted, breed_mass, breed_template, or leave it out",
        ));
    }
    let limit = req.limit.unwrap_or(DEFAULT_LIMIT);
    if !(1..=MAX_LIMIT).contains(&limit) {
        problems.push(problem(
            "limit",
            format!("must be between 1 and {MAX_LIMIT}, is {limit}"),
        ));
    }
    if !problems.is_empty() {
        return Err(InvalidInput { problems });
    }
    let criteria = Criteria {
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
    };
    Ok((criteria, limit))
}

/// Match a rider against `candidates`, or say which request fields are wrong.
pub fn run_match(
    req: &MatchRequest,
    candidates: &Candidates,
) -> Result<MatchResponse, InvalidInput> {
    let (criteria, limit) = criteria(req)?;
    let r = rank(&criteria, candidates, limit);
    Ok(MatchResponse {
        items: r.items,
        ranked_total: r.ranked_total,
        excluded: r.excluded,
        assumption: LINEAR_SCALING_ASSUMPTION.to_string(),
    })
}
