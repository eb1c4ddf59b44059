//! `/match`: the match form for a rider and its answer in words: the ranked horses, the
//! nearest when none passes, the bands, and why each other horse is left out.

use std::collections::BTreeMap;

use axum::extract::{Query, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};

use super::form::form_number;
use super::match_answer::show_answer;
use super::view::{self, Chrome, Field, Kind};
use super::PageChrome;
use super::{render, WebError};
use crate::app::AppState;
use crate::http::ApiError;
use crate::problem::Problem;
use crate::requests::matching::{MatchRequest, Needs, Rider, TargetIn};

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

/// The request's field names (`needs.peak_force_n.min`) as the form's (`peak_force_n_min`);
/// the load limit, a share in the request, is a percentage on the form (`max_load_pct`).
pub(super) fn match_field(f: &str) -> String {
    let f = f.strip_prefix("needs.").unwrap_or(f);
    let f = f.split('[').next().unwrap_or(f);
    match f {
        "max_load_ratio" => LOAD_PCT.to_string(),
        f => f.replace('.', "_"),
    }
}

/// The form's field for the load limit, in percent of the horse's mass.
pub(super) const LOAD_PCT: &str = "max_load_pct";

/// The load limit a form asks for, as the request's share: `max_load_pct` in percent (more
/// than 0, at most 100), or, from a link made before the forms asked in percent,
/// `max_load_ratio` as a share. A percentage out of range is a problem on its field.
fn load_limit(values: &BTreeMap<String, String>, problems: &mut Vec<Problem>) -> Option<f64> {
    if !values.contains_key(LOAD_PCT) {
        return form_number(values, "max_load_ratio", problems);
    }
    let pct = form_number(values, LOAD_PCT, problems)?;
    if !(pct > 0.0 && pct <= 100.0) {
        problems.push(Problem {
            field: Some(LOAD_PCT.into()),
            column: None,
            line: None,
            message: format!(
                "must be more than 0 % and at most 100 % of the horse's mass, is {pct} %; the usual limit is 20 %"
            ),
        });
        return None;
    }
    Some(pct / 100.0)
}

/// A stored load limit (a share) as the form shows it, in percent, without the float's
/// last-digit noise (0.15 shows as 15, not 15.000000000000002).
pub(super) fn load_pct_input(ratio: Option<f64>) -> String {
    ratio.map_or_else(String::new, |r| {
        let pct = (r * 100.0 * 1e6).round() / 1e6;
        format!("{pct}")
    })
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
    ("gentle", "Gentle: peak under 19 % above the weight"),
    ("moderate", "Moderate: peak 19 to 26 % above"),
    ("strong", "Strong: peak over 26 % above"),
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
    .help("Sets targets for the peak force (how far it rises above the rider's weight) and for how far the force swings in a stride (gentle under 38 % of the weight, moderate 38 to 52 %, strong over 52 %), by fixed thresholds that are the same for every herd. A dynamic load factor or force range you give below wins over it.")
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
            LOAD_PCT,
            "Heaviest rider, as a percentage of the horse's mass (%)",
            Kind::Number,
        )
        .help(
            "The usual 20 lets the rider weigh at most 20 % of the horse's mass, a fifth: 100 kg on a 500 kg horse. 15 would be 15 %.",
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
    let ratio = load_limit(values, problems);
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
        groups: Vec::new(),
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
