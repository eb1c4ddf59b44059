//! `/match`: the match form for a rider and its answer in words: the ranked horses, the
//! nearest when none passes, the bands, and why each other horse is left out.

use std::collections::BTreeMap;

use axum::extract::{Query, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};

use super::form::form_number;
use super::view::{self, num, Chrome, Field, Kind};
use super::PageChrome;
use super::{render, WebError};
use crate::app::AppState;
use crate::http::ApiError;
use crate::problem::Problem;
use crate::requests::matching::{MatchRequest, MatchResponse, Needs, Rider, TargetIn};

fn range_fields(name: &str, label: &str, unit: &str) -> [Field; 2] {
    let u = if unit.is_empty() {
        String::new()
    } else {
        format!(" ({unit})")
    };
    [
        Field::new(
            &format!("{name}_min"),
            &format!("{label}, at least{u}"),
            Kind::Number,
        ),
        Field::new(
            &format!("{name}_max"),
            &format!("{label}, at most{u}"),
            Kind::Number,
        ),
    ]
}

/// The request's field names (`needs.peak_force_n.min`) as the form's (`peak_force_n_min`).
pub(super) fn match_field(f: &str) -> String {
    let f = f.strip_prefix("needs.").unwrap_or(f);
    let f = f.split('[').next().unwrap_or(f);
    f.replace('.', "_")
}

/// The prediction sources a match may keep (`source_<value>` on the form), most trusted
/// first, as the help lists them.
pub(super) const SOURCES: [(&str, &str); 4] = [
    (
        "fitted",
        "Measured on the horse itself (its back was measured under a load)",
    ),
    (
        "measured_imu",
        "Measured with a phone on its saddle (no gait lab)",
    ),
    (
        "breed_mass",
        "Estimated from its breed and body mass, on its own trials",
    ),
    (
        "breed_template",
        "Estimated from other horses of its breed (no trial of its own yet)",
    ),
];

const INTENSITIES: [(&str, &str); 4] = [
    ("", "Any"),
    ("gentle", "Gentle: the lowest third of the herd"),
    ("moderate", "Moderate: the middle third of the herd"),
    ("strong", "Strong: the highest third of the herd"),
];

/// The intensity preset as the forms ask for it.
pub(super) fn intensity_field() -> Field {
    Field::new(
        "intensity",
        "How much movement the therapy wants",
        Kind::Select(
            INTENSITIES
                .iter()
                .map(|(v, l)| (v.to_string(), l.to_string()))
                .collect(),
        ),
    )
    .help("Picks horses by their dynamic load factor against your other horses. A dynamic load factor range below wins over it.")
}

/// The fields of the needs besides the intensity: the therapy's ranges, the rules that
/// exclude a horse, and where a prediction may come from.
pub(super) struct NeedsFields {
    pub needs: Vec<Field>,
    pub constraints: Vec<Field>,
    pub sources: Vec<Field>,
}

/// The needs' fields: "only sound horses" ticked, "leave out the demo horses" as
/// `no_demo`, each source as `source_on` says of its value.
pub(super) fn needs_fields(no_demo: bool, source_on: impl Fn(&str) -> bool) -> NeedsFields {
    let needs: Vec<Field> = [
        range_fields("peak_force_n", "Peak back force for this rider", "N"),
        range_fields("range_n", "Force range for this rider", "N"),
        range_fields("dynamic_load_factor", "Dynamic load factor", ""),
        range_fields("stride_frequency_hz", "Stride frequency", "Hz"),
    ]
    .into_iter()
    .flatten()
    .collect();
    let mut constraints: Vec<Field> = range_fields("horse_height_m", "Horse height", "m")
        .into_iter()
        .collect();
    constraints.push(
        Field::new(
            "max_load_ratio",
            "Heaviest rider, as a share of the horse's mass (0 to 1)",
            Kind::Number,
        )
        .help(
            "A share between 0 and 1: the usual 0.20 lets the rider weigh at most 20 % of the horse's mass, a fifth. 0.15 would be 15 %.",
        ),
    );
    constraints.push(
        Field::new("breeds", "Only these breeds", Kind::Text)
            .help("Separate breeds with commas; leave empty for any breed."),
    );
    constraints.push(
        Field::new(
            "require_sound",
            "Only horses known to be sound",
            Kind::Checkbox,
        )
        .help("Leaves out horses whose left and right steps differ by more than 5%, and horses not yet recorded on both sides.")
        .value("on"),
    );
    constraints.push(
        Field::new("exclude_demo", "Leave out the demo horses", Kind::Checkbox)
            .help(
                "The demo horses carry made-up data from a study, not measurements of your horses.",
            )
            .value(if no_demo { "on" } else { "" }),
    );
    let sources: Vec<Field> = SOURCES
        .iter()
        .map(|(v, l)| {
            let mut f = Field::new(&format!("source_{v}"), l, Kind::Checkbox);
            f.value = if source_on(v) {
                "on".into()
            } else {
                String::new()
            };
            f
        })
        .collect();
    NeedsFields {
        needs,
        constraints,
        sources,
    }
}

/// The needs a submitted form asks for (the match form's field names); each value that is
/// not a number, or an unknown intensity, goes into `problems`. `chosen`: the sources
/// ticked; `sound` and `no_demo`: the two rule boxes.
pub(super) fn needs_from_form(
    values: &BTreeMap<String, String>,
    chosen: &[&str],
    sound: bool,
    no_demo: bool,
    problems: &mut Vec<Problem>,
) -> Needs {
    let mut target = |name: &str| {
        let min = form_number(values, &format!("{name}_min"), problems);
        let max = form_number(values, &format!("{name}_max"), problems);
        (min.is_some() || max.is_some()).then_some(TargetIn { min, max })
    };
    let peak = target("peak_force_n");
    let range = target("range_n");
    let dlf = target("dynamic_load_factor");
    let freq = target("stride_frequency_hz");
    let height = target("horse_height_m");
    let ratio = form_number(values, "max_load_ratio", problems);
    let breeds: Vec<String> = values
        .get("breeds")
        .map(|b| {
            b.split(',')
                .map(|s| s.trim().to_string())
                .filter(|s| !s.is_empty())
                .collect()
        })
        .unwrap_or_default();
    let source_values: Vec<crate::model::prediction::PredictionSource> = chosen
        .iter()
        .filter_map(|s| serde_json::from_value(serde_json::Value::String(s.to_string())).ok())
        .collect();
    let intensity = values
        .get("intensity")
        .filter(|v| !v.is_empty())
        .and_then(|v| serde_json::from_value(serde_json::Value::String(v.clone())).ok());
    if values.get("intensity").is_some_and(|v| !v.is_empty()) && intensity.is_none() {
        problems.push(Problem {
            field: Some("intensity".into()),
            column: None,
            line: None,
            message: "choose gentle, moderate, strong or any".into(),
        });
    }
    Needs {
        peak_force_n: peak,
        dynamic_load_factor: dlf,
        range_n: range,
        stride_frequency_hz: freq,
        horse_height_m: height,
        max_load_ratio: ratio,
        breeds: (!breeds.is_empty()).then_some(breeds),
        require_sound: Some(sound),
        // None ticked is any, as all ticked.
        sources: (!source_values.is_empty() && source_values.len() < SOURCES.len())
            .then_some(source_values),
        intensity,
        exclude_demo: Some(no_demo),
    }
}

/// `GET /match`: the rider form; with a rider's mass, the ranking through the API's
/// `create_match`.
pub async fn matching(
    State(state): State<AppState>,
    PageChrome { chrome, .. }: PageChrome,
    Query(pairs): Query<Vec<(String, String)>>,
) -> Result<Response, WebError> {
    let submitted = pairs.iter().any(|(k, _)| k == "rider_mass_kg");
    let values: BTreeMap<String, String> = pairs.iter().cloned().collect();
    // The form's own submissions carry `form=match`: there an unticked box means "no".
    // A bare link such as `/match?rider_mass_kg=60` keeps the defaults.
    let from_form = values.contains_key("form");
    let sound = !from_form || values.contains_key("require_sound");
    let no_demo = values.contains_key("exclude_demo");
    let chosen: Vec<&str> = pairs
        .iter()
        .filter_map(|(k, _)| k.strip_prefix("source_"))
        .collect();
    let mut rider = vec![
        Field::new("rider_mass_kg", "Rider's mass (kg)", Kind::Number).required(),
        Field::new("rider_height_m", "Rider's height (m)", Kind::Number)
            .help("Recorded, not used in the ranking."),
        intensity_field(),
    ];
    let NeedsFields {
        mut needs,
        mut constraints,
        sources,
    } = needs_fields(no_demo, |v| !from_form || chosen.contains(&v));
    let mut page = blank_page(chrome.clone());
    if submitted {
        view::fill(&mut rider, &values);
        view::fill(&mut needs, &values);
        view::fill(&mut constraints, &values);
        let mut problems = Vec::new();
        let mass = form_number(&values, "rider_mass_kg", &mut problems);
        if mass.is_none() && problems.is_empty() {
            problems.push(Problem {
                field: Some("rider_mass_kg".into()),
                column: None,
                line: None,
                message: "give the rider's mass in kg".into(),
            });
        }
        let height_m = form_number(&values, "rider_height_m", &mut problems);
        let req = MatchRequest {
            rider: Rider {
                mass_kg: mass.unwrap_or(f64::NAN),
                height_m,
            },
            needs: needs_from_form(&values, &chosen, sound, no_demo, &mut problems),
            limit: None,
            excluded_limit: None,
        };
        let outcome = if problems.is_empty() {
            crate::service::matching::answer(&state, req)
                .await
                .map_err(ApiError::from)
        } else {
            Err(ApiError::invalid("the form has problems", problems))
        };
        match outcome {
            Ok(r) => show_answer(&mut page, r, mass.unwrap_or(0.0)),
            Err(e) if e.status == StatusCode::UNPROCESSABLE_ENTITY => {
                page.problems = view::place_problems(
                    rider
                        .iter_mut()
                        .chain(needs.iter_mut())
                        .chain(constraints.iter_mut()),
                    None,
                    &e.errors,
                    match_field,
                );
            }
            Err(e) => return Err(WebError::api(e, &chrome)),
        }
        if let Some(f) = constraints.iter_mut().find(|f| f.name == "require_sound") {
            f.value = if sound { "on".into() } else { String::new() };
        }
        if let Some(f) = constraints.iter_mut().find(|f| f.name == "exclude_demo") {
            f.value = if no_demo { "on".into() } else { String::new() };
        }
    }
    let invalid = !page.problems.is_empty()
        || rider
            .iter()
            .chain(&needs)
            .chain(&constraints)
            .any(|f| f.error.is_some());
    page.rider = rider;
    page.needs = needs;
    page.constraints = constraints;
    page.sources = sources;
    let status = if invalid {
        StatusCode::UNPROCESSABLE_ENTITY
    } else {
        StatusCode::OK
    };
    Ok((status, render(&page)).into_response())
}

/// A match page with an empty form and no answer yet.
pub(super) fn blank_page(chrome: Chrome) -> view::MatchPage {
    view::MatchPage {
        chrome,
        rider: Vec::new(),
        needs: Vec::new(),
        constraints: Vec::new(),
        sources: Vec::new(),
        problems: Vec::new(),
        ran: false,
        items: Vec::new(),
        ranked_total: 0,
        excluded: Vec::new(),
        excluded_total: 0,
        excluded_counts: Vec::new(),
        nearest: Vec::new(),
        bands: String::new(),
        intensity: String::new(),
        assumption: String::new(),
        compare: String::new(),
    }
}

/// The ranked answer in words on the match page: the ranked horses with their figures
/// and checks, the nearest when none passes, the bands, and why each other horse is left
/// out. `rider_mass_kg` scales the plots. The rider pages show a saved answer with it too.
pub(super) fn show_answer(page: &mut view::MatchPage, r: MatchResponse, rider_mass_kg: f64) {
    page.ran = true;
    page.ranked_total = r.ranked_total;
    page.assumption = r.assumption;
    let herd = r.bands.as_ref().map(|b| b.horses);
    page.bands = match &r.bands {
        Some(b) => format!(
            "Gentle, moderate and strong are the lowest, middle and highest third of these {} horses. By dynamic load factor: gentle below {}, strong above {}. By force range for this rider: gentle below {} N, strong above {} N.",
            b.horses,
            num(Some(b.dynamic_load_factor.lower), 2),
            num(Some(b.dynamic_load_factor.upper), 2),
            num(Some(b.range_n.lower), 0),
            num(Some(b.range_n.upper), 0),
        ),
        None => "Fewer than three horses have a prediction, too few to say which are gentle, moderate or strong.".into(),
    };
    page.intensity = r
        .intensity
        .map(|i| view::sentence(&i.note))
        .unwrap_or_default();
    let y_max = r
        .items
        .iter()
        .map(|m| m.predicted.peak_force_n)
        .fold(0.0f64, f64::max);
    let top: Vec<&str> = r
        .items
        .iter()
        .take(crate::service::compare::MAX_HORSES)
        .map(|m| m.horse.id.as_str())
        .collect();
    page.compare = if top.len() >= 2 {
        format!(
            "/compare?horses={}&rider_mass_kg={rider_mass_kg}",
            top.join(",")
        )
    } else {
        String::new()
    };
    page.items = r
        .items
        .into_iter()
        .enumerate()
        .map(|(i, m)| match_row(i + 1, m, herd, rider_mass_kg, y_max))
        .collect();
    // "Soundness: soundness unknown: …" says it twice: the rule's name goes
    // first only when the reason does not start with it.
    let reason_words = |r: crate::model::matching::Reason| {
        let name = view::criterion_words(r.criterion);
        let r = match r.criterion {
            crate::model::matching::Criterion::LoadRatio => crate::model::matching::Reason {
                message: super::words::load_reason(&r.message).unwrap_or(r.message),
                ..r
            },
            _ => r,
        };
        if r.message.to_lowercase().starts_with(&name.to_lowercase()) {
            view::sentence(&r.message)
        } else {
            format!("{name}: {}", view::sentence(&r.message))
        }
    };
    page.excluded_total = r.excluded.total;
    page.excluded_counts = r
        .excluded
        .by_reason
        .iter()
        .map(|c| super::words::excluded_count(c.criterion, c.count))
        .collect();
    page.excluded = r
        .excluded
        .horses
        .into_iter()
        .map(|x| view::ExcludedRow {
            id: x.horse_id,
            name: x.name,
            demo: x.demo,
            reasons: x.reasons.into_iter().map(reason_words).collect(),
        })
        .collect();
    page.nearest = r
        .nearest
        .into_iter()
        .map(|n| view::ExcludedRow {
            id: n.horse.id,
            name: n.horse.name,
            demo: n.horse.demo,
            reasons: n.reasons.into_iter().map(reason_words).collect(),
        })
        .collect();
}

/// The score as a whole percentage, rounded down, so that a horse that misses a target
/// never shows 100 %.
fn score_percent(score: f64) -> String {
    format!("{}%", (score * 100.0).floor().clamp(0.0, 100.0) as u32)
}

fn match_row(
    rank: usize,
    m: crate::model::matching::MatchItem,
    herd: Option<usize>,
    rider_mass_kg: f64,
    y_max_n: f64,
) -> view::MatchRow {
    use crate::model::matching::Confidence;
    let p = &m.predicted;
    let bands = match (m.bands, herd) {
        (Some(b), Some(n)) => format!(
            "{} by dynamic load factor and {} by force range, among these {n} horses",
            view::sentence(b.dynamic_load_factor.word()).trim_end_matches('.'),
            b.range.word()
        ),
        _ => String::new(),
    };
    view::MatchRow {
        rank,
        id: m.horse.id.clone(),
        name: m.horse.name.clone(),
        breed: m.horse.breed.clone(),
        demo: m.horse.demo,
        score: score_percent(m.score),
        headline: m.headline.clone(),
        meets_all: m.meets_all_targets,
        source: view::source_words(m.source).to_string(),
        confidence: match m.confidence {
            Confidence::High => "High confidence",
            Confidence::Moderate => "Moderate confidence",
            Confidence::Low => "Low confidence",
        }
        .to_string(),
        confidence_note: view::sentence(&m.confidence_note),
        bands,
        plot: format!(
            "/api/v1/horses/{}/prediction/plot.svg?rider_mass_kg={}&y_max={}",
            m.horse.id,
            rider_mass_kg,
            (y_max_n * 1.1).ceil()
        ),
        predicted: vec![
            view::item(
                "Peak back force for this rider",
                super::words::rider_peak(p.peak_force_n, rider_mass_kg),
            )
            .help("above-weight"),
            view::item(
                "Force range for this rider",
                format!("{} N", num(Some(p.range_n), 0)),
            ),
            view::item("Dynamic load factor", num(Some(p.dynamic_load_factor), 2)),
            view::item("Strides per second", num(Some(p.stride_frequency_hz), 2)),
        ],
        checks: m.checks.iter().map(check_row).collect(),
    }
}

/// One criterion as judged for one horse, in words.
fn check_row(c: &crate::model::matching::Check) -> view::CheckRow {
    let target = c.criterion.target_words(&c.target);
    view::CheckRow {
        criterion: view::criterion_words(c.criterion).to_string(),
        value: match (c.criterion, c.value) {
            (crate::model::matching::Criterion::LoadRatio, Some(v)) => {
                super::words::share_of_horse(v)
            }
            (crate::model::matching::Criterion::Soundness, Some(v)) => {
                format!("left and right differ by {}%", num(Some(v), 1))
            }
            (cr, Some(v)) => cr.value_words(v),
            (_, None) => "not known".into(),
        },
        target: match c.criterion {
            crate::model::matching::Criterion::LoadRatio => {
                c.target.max.map_or("any".into(), |v| {
                    format!("at most {}", super::words::share_of_horse(v))
                })
            }
            crate::model::matching::Criterion::Soundness => {
                format!("at most {}% difference", num(c.target.max, 0))
            }
            _ => target,
        },
        verdict: match c.pass {
            Some(true) => "meets it".into(),
            Some(false) => "misses it".into(),
            None => "not checked".into(),
        },
        share: if c.hard {
            "a rule, not scored".into()
        } else {
            score_percent(c.share)
        },
        note: c
            .note
            .clone()
            .map(|n| view::sentence(&n))
            .unwrap_or_default(),
    }
}
