//! The pages with forms: add and edit a horse, upload a trial, match a rider.
//!
//! Each POST handler checks the CSRF token ([`crate::auth::check_csrf`]) before anything
//! else, then hands the submitted values to the JSON API's own handler or service function
//! (so validation and side effects are the API's), and on a validation error draws the form
//! again, filled in, with each problem beside its field or listed with its line and column.

use std::collections::BTreeMap;

use axum::extract::{Path, Query, Request, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Redirect, Response};
use axum::{Extension, Form};

use super::pages::{db_error, page_id};
use super::view::{self, input_num, num, Chrome, Field, Kind};
use super::{render, WebError};
use crate::app::AppState;
use crate::http::extract::QueryMap;
use crate::http::upload::read_upload;
use crate::http::ApiError;
use crate::service::horses::{CreateHorse, UpdateHorse};
use crate::service::intake::{self, Accepted};
use crate::auth::{check_csrf, Principal, CSRF_FIELD};
use crate::db;
use crate::pipeline::ModelKind;
use crate::problem::Problem;
use crate::requests::matching::{MatchRequest, Needs, Rider, TargetIn};

type MaybePrincipal = Option<Extension<Principal>>;

fn csrf(
    principal: &MaybePrincipal,
    submitted: Option<&str>,
    chrome: &Chrome,
) -> Result<(), WebError> {
    check_csrf(principal.as_ref().map(|Extension(p)| p), submitted)
        .map_err(|e| WebError::csrf(e, chrome))
}

// ------------------------------------------------------------------ horses

/// "more than 0 and at most 1,500 kg": the API's bound of a horse's number, in words.
fn bound_words(low_open: bool, (low, high): (f64, f64), unit: &str) -> String {
    let n = |v: f64| super::words::thousands(&v.to_string());
    let low_words = if low_open { "More than" } else { "From" };
    let high_words = if low_open { "and at most" } else { "to" };
    format!("{low_words} {} {high_words} {} {unit}", n(low), n(high))
}

fn horse_fields() -> Vec<Field> {
    use crate::service::horses::bounds;
    vec![
        Field::new("name", "Name", Kind::Text).required(),
        Field::new("breed", "Breed", Kind::Text)
            .required()
            .help("As you call it, e.g. Quarter Horse; horses of one breed share a breed model."),
        Field::new("mass_kg", "Body mass (kg)", Kind::Number)
            .required()
            .help(&format!(
                "{}, e.g. 520. It scales the whole model.",
                bound_words(true, bounds::MASS_KG, "kg")
            )),
        Field::new("height_m", "Height at the withers (m)", Kind::Number).help(&format!(
            "{}, e.g. 1.55.",
            bound_words(true, bounds::HEIGHT_M, "m")
        )),
        Field::new("age_years", "Age (years)", Kind::Number).help(&format!(
            "{}.",
            bound_words(false, bounds::AGE_YEARS, "years")
        )),
        Field::new("sex", "Sex", Kind::Text).help("Mare, gelding, stallion …"),
        Field::new("notes", "Notes", Kind::Textarea),
    ]
}

/// A number typed into a form: empty is none; anything else must read as a number.
fn form_number(
    values: &BTreeMap<String, String>,
    name: &str,
    problems: &mut Vec<Problem>,
) -> Option<f64> {
    let v = values.get(name).map(|s| s.trim()).unwrap_or("");
    if v.is_empty() {
        return None;
    }
    match v.replace(',', ".").parse::<f64>() {
        Ok(x) if x.is_finite() => Some(x),
        _ => {
            problems.push(Problem {
                field: Some(name.to_string()),
                column: None,
                line: None,
                message: format!("“{v}” is not a number; type digits, e.g. 512 or 1.55"),
            });
            None
        }
    }
}

fn text(values: &BTreeMap<String, String>, name: &str) -> Option<String> {
    values
        .get(name)
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
}

fn horse_form_page(
    chrome: Chrome,
    id: Option<&str>,
    name: &str,
    values: &BTreeMap<String, String>,
    problems: &[Problem],
) -> view::HorseFormPage {
    let mut fields = horse_fields();
    view::fill(&mut fields, values);
    let problems = view::place_problems(fields.iter_mut(), None, problems, |f| f.to_string());
    match id {
        None => view::HorseFormPage {
            chrome,
            heading: "Add a horse".into(),
            action: "/horses".into(),
            cancel: "/horses".into(),
            fields,
            problems,
        },
        Some(id) => view::HorseFormPage {
            chrome,
            heading: format!("Edit {name}"),
            action: format!("/horses/{id}/edit"),
            cancel: format!("/horses/{id}"),
            fields,
            problems,
        },
    }
}

/// The form again with the problems (422), or another error page.
fn horse_form_error(
    e: ApiError,
    chrome: Chrome,
    id: Option<&str>,
    name: &str,
    values: &BTreeMap<String, String>,
) -> Response {
    if e.status == StatusCode::UNPROCESSABLE_ENTITY && !e.errors.is_empty() {
        let page = horse_form_page(chrome, id, name, values, &e.errors);
        (StatusCode::UNPROCESSABLE_ENTITY, render(&page)).into_response()
    } else {
        WebError::api(e, &chrome).into_response()
    }
}

/// `GET /horses/new`.
pub async fn new_horse(principal: MaybePrincipal) -> Response {
    let chrome = Chrome::new(&principal, "horses");
    render(&horse_form_page(chrome, None, "", &BTreeMap::new(), &[]))
}

/// `POST /horses`: through the API's `create_horse`, then to the new horse's page.
pub async fn create_horse(
    State(state): State<AppState>,
    principal: MaybePrincipal,
    Form(values): Form<BTreeMap<String, String>>,
) -> Response {
    let chrome = Chrome::new(&principal, "horses");
    if let Err(e) = csrf(
        &principal,
        values.get(CSRF_FIELD).map(String::as_str),
        &chrome,
    ) {
        return e.into_response();
    }
    let mut problems = Vec::new();
    let mass_kg = form_number(&values, "mass_kg", &mut problems);
    let height_m = form_number(&values, "height_m", &mut problems);
    let age_years = form_number(&values, "age_years", &mut problems);
    if mass_kg.is_none()
        && !problems
            .iter()
            .any(|p| p.field.as_deref() == Some("mass_kg"))
    {
        problems.push(Problem {
            field: Some("mass_kg".into()),
            column: None,
            line: None,
            message: "give the body mass in kg; it scales the whole model".into(),
        });
    }
    let body = CreateHorse {
        name: values.get("name").cloned().unwrap_or_default(),
        breed: values.get("breed").cloned().unwrap_or_default(),
        mass_kg: mass_kg.unwrap_or(f64::NAN),
        height_m,
        age_years,
        sex: text(&values, "sex"),
        notes: text(&values, "notes"),
    };
    // The API's own checks, so that every problem shows at once.
    if let Err(e) = body.clone().validate() {
        for p in e.problems {
            if !problems.iter().any(|q| q.field == p.field) {
                problems.push(p);
            }
        }
    }
    if !problems.is_empty() {
        let e = ApiError::invalid("the form has problems", problems);
        return horse_form_error(e, chrome, None, "", &values);
    }
    match crate::service::horses::create(&state.db, &state.queue, body).await {
        Ok(horse) => Redirect::to(&format!("/horses/{}", horse.id)).into_response(),
        Err(e) => horse_form_error(e.into(), chrome, None, "", &values),
    }
}

fn horse_values(h: &db::horses::Horse) -> BTreeMap<String, String> {
    [
        ("name", h.name.clone()),
        ("breed", h.breed.clone()),
        ("mass_kg", input_num(Some(h.mass_kg))),
        ("height_m", input_num(h.height_m)),
        ("age_years", input_num(h.age_years)),
        ("sex", h.sex.clone().unwrap_or_default()),
        ("notes", h.notes.clone().unwrap_or_default()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

async fn find_horse(
    state: &AppState,
    id: &str,
    chrome: &Chrome,
) -> Result<db::horses::Horse, WebError> {
    let id = page_id(id, "horse", chrome)?;
    db::horses::find(&state.db, &id)
        .await
        .map_err(|e| db_error(e, chrome))?
        .ok_or_else(|| WebError::not_found("horse", chrome))
}

/// `GET /horses/{id}/edit`.
pub async fn edit_horse(
    State(state): State<AppState>,
    principal: MaybePrincipal,
    Path(id): Path<String>,
) -> Result<Response, WebError> {
    let chrome = Chrome::new(&principal, "horses");
    let h = find_horse(&state, &id, &chrome).await?;
    Ok(render(&horse_form_page(
        chrome,
        Some(&h.id),
        &h.name,
        &horse_values(&h),
        &[],
    )))
}

/// `POST /horses/{id}/edit`: through the API's `update_horse` (every field is sent; an
/// empty optional field clears it).
pub async fn update_horse(
    State(state): State<AppState>,
    principal: MaybePrincipal,
    Path(id): Path<String>,
    Form(values): Form<BTreeMap<String, String>>,
) -> Result<Response, WebError> {
    let chrome = Chrome::new(&principal, "horses");
    csrf(
        &principal,
        values.get(CSRF_FIELD).map(String::as_str),
        &chrome,
    )?;
    let h = find_horse(&state, &id, &chrome).await?;
    let mut problems = Vec::new();
    let mass_kg = form_number(&values, "mass_kg", &mut problems);
    let height_m = form_number(&values, "height_m", &mut problems);
    let age_years = form_number(&values, "age_years", &mut problems);
    let body = UpdateHorse {
        name: Some(values.get("name").cloned()),
        breed: Some(values.get("breed").cloned()),
        mass_kg: Some(mass_kg),
        height_m: Some(height_m),
        age_years: Some(age_years),
        sex: Some(text(&values, "sex")),
        notes: Some(text(&values, "notes")),
    };
    if let Err(e) = body.clone().validate() {
        for p in e.problems {
            if !problems.iter().any(|q| q.field == p.field) {
                problems.push(p);
            }
        }
    }
    if !problems.is_empty() {
        let e = ApiError::invalid("the form has problems", problems);
        return Ok(horse_form_error(e, chrome, Some(&h.id), &h.name, &values));
    }
    match crate::service::horses::update(&state.db, &state.queue, &h.id, body).await {
        Ok(_) => Ok(Redirect::to(&format!("/horses/{}", h.id)).into_response()),
        Err(e) => Ok(horse_form_error(e.into(), chrome, Some(&h.id), &h.name, &values)),
    }
}

// ------------------------------------------------------------------ upload

/// The metadata fields of docs/trial-format.md#metadata, in its order.
fn metadata_fields() -> Vec<Field> {
    let choice = |v: &[(&str, &str)]| {
        Kind::Select(
            v.iter()
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect(),
        )
    };
    let fields = vec![
        Field::new(
            "side",
            "Side the markers and platform saw",
            choice(&[("left", "Left"), ("right", "Right")]),
        )
        .value("left"),
        Field::new(
            "gait",
            "Gait",
            choice(&[
                ("walk", "Walk"),
                ("trot", "Trot (stored, not modelled)"),
                ("canter", "Canter (stored, not modelled)"),
            ]),
        )
        .value("walk")
        .help("Only the walk is modelled."),
        Field::new("speed_m_s", "Walking speed (m/s)", Kind::Number)
            .help("From 0 to 10 m/s, for the record; the thesis walked at 1.2 to 2.0 m/s."),
        Field::new(
            "condition",
            "Condition",
            choice(&[
                ("unloaded", "Unloaded"),
                ("surcingle", "Surcingle"),
                ("loaded", "Loaded"),
            ]),
        )
        .value("unloaded"),
        Field::new("load_kg", "Load on the back (kg)", Kind::Number)
            .help("More than 0 and at most 200 kg. Leave empty for 12 kg when the file has back sensors."),
        Field::new("stride_time_s", "Stride time (s)", Kind::Number)
            .help("From 0.3 to 5 s. Leave empty to find it from the data."),
        Field::new(
            "filter_cutoff_hz",
            "Marker filter cut-off (Hz)",
            Kind::Number,
        )
        .help("From 0 to 100 Hz; 6 Hz when left empty."),
        Field::new("grf_threshold_n", "Stance threshold (N)", Kind::Number)
            .help("The ground reaction force above which a hoof counts as on the ground: more than 0 and at most 10,000 N; 50 N when left empty."),
        Field::new("area_factor", "Back sensor area factor", Kind::Number)
            .help("Turns the sum of the back sensors into the total force: more than 0 and at most 1,000; 32/π (about 10.2) when left empty."),
        Field::new("recorded_at", "Recorded at", Kind::Text)
            .help("Free text, e.g. 2026-05-14 10:30."),
        Field::new("notes", "Notes", Kind::Textarea),
    ];
    debug_assert!(fields
        .iter()
        .all(|f| crate::ingest::METADATA_FIELDS.contains(&f.name.as_str())));
    fields
}

/// Each metadata field's name and its label, for the trial page.
pub(crate) fn metadata_labels() -> Vec<(String, String)> {
    metadata_fields()
        .into_iter()
        .map(|f| (f.name, f.label))
        .collect()
}

/// A stored metadata value in words: a choice's label ("loaded" → "Loaded"), else as typed.
pub(crate) fn metadata_value_words(name: &str, value: &str) -> String {
    metadata_fields()
        .into_iter()
        .find(|f| f.name == name)
        .and_then(|f| {
            f.options()
                .iter()
                .find(|(v, _)| v.eq_ignore_ascii_case(value.trim()))
                .map(|(_, label)| label.clone())
        })
        .unwrap_or_else(|| value.to_string())
}

fn option_fields() -> Vec<Field> {
    vec![
        Field::new(
            "model",
            "Model",
            Kind::Select(vec![
                (String::new(), "Full when the file has markers".into()),
                ("full".into(), "Full (markers needed)".into()),
                ("approximate".into(), "Approximate (GRF only)".into()),
            ]),
        ),
        Field::new("marker_map", "Marker names (JSON)", Kind::Textarea)
            .help("Only when your markers have other names than the trial format gives: a JSON object that maps each of your names to the format's name (see the trial format)."),
        Field::new("axes", "C3D axes (forward, up)", Kind::Text)
            .help("C3D files only: the lab axes pointing forward and up, e.g. x,z (the default) or y,z."),
        Field::new(
            "travel",
            "C3D direction of travel",
            Kind::Select(vec![
                (String::new(), "Found from the markers".into()),
                ("+".into(), "Along the forward axis (+)".into()),
                ("-".into(), "Against it (−)".into()),
            ]),
        )
        .help("C3D files only."),
    ]
}

fn upload_page(
    chrome: Chrome,
    horse: &db::horses::Horse,
    values: &BTreeMap<String, String>,
    problems: &[Problem],
) -> view::UploadPage {
    let mut fields = metadata_fields();
    let mut options = option_fields();
    if !values.is_empty() {
        view::fill(&mut fields, values);
        view::fill(&mut options, values);
    }
    let mut file_error = None;
    let listed = view::place_problems(
        fields.iter_mut().chain(options.iter_mut()),
        Some(&mut file_error),
        problems,
        |f| f.trim().to_ascii_lowercase(),
    );
    view::UploadPage {
        chrome,
        horse_id: horse.id.clone(),
        horse_name: horse.name.clone(),
        file_error,
        fields,
        options_open: options
            .iter()
            .any(|f| f.error.is_some() || !f.value.is_empty()),
        options,
        problems: listed,
    }
}

/// `GET /horses/{id}/upload`.
pub async fn upload_form(
    State(state): State<AppState>,
    principal: MaybePrincipal,
    Path(id): Path<String>,
) -> Result<Response, WebError> {
    let chrome = Chrome::new(&principal, "horses");
    let h = find_horse(&state, &id, &chrome).await?;
    Ok(render(&upload_page(chrome, &h, &BTreeMap::new(), &[])))
}

/// `POST /horses/{id}/upload`: read the form as the API does ([`read_upload`]), check the
/// CSRF token, accept it through [`intake::accept`], and follow its job; a rejected file
/// draws the form again, filled in, with each problem in words.
pub async fn upload(
    State(state): State<AppState>,
    principal: MaybePrincipal,
    Path(id): Path<String>,
    req: Request,
) -> Result<Response, WebError> {
    let chrome = Chrome::new(&principal, "horses");
    let h = find_horse(&state, &id, &chrome).await?;
    let mut upload = match read_upload(&state, QueryMap(BTreeMap::new()), req).await {
        Ok(u) => u,
        Err(e) if e.status == StatusCode::UNPROCESSABLE_ENTITY => {
            // The CSRF token is unknown here (the form was not fully read): nothing changes.
            let page = upload_page(chrome, &h, &BTreeMap::new(), &e.errors);
            return Ok((StatusCode::UNPROCESSABLE_ENTITY, render(&page)).into_response());
        }
        Err(e) => return Err(WebError::api(e, &chrome)),
    };
    let token = upload.fields.remove(CSRF_FIELD);
    csrf(&principal, token.as_deref(), &chrome)?;
    // What to fill the form with again if the file is rejected.
    let mut values = upload.fields.clone();
    if let Some(m) = upload.options.model {
        values.insert(
            "model".into(),
            match m {
                ModelKind::Full => "full",
                ModelKind::Approximate => "approximate",
            }
            .into(),
        );
    }
    if !upload.options.marker_map.is_empty() {
        values.insert(
            "marker_map".into(),
            serde_json::to_string(&upload.options.marker_map).unwrap_or_default(),
        );
    }
    // An empty file input sends an empty part: say so beside the file input.
    if upload.bytes.is_empty() {
        let p = Problem {
            field: Some("file".into()),
            column: None,
            line: None,
            message: "choose the trial file (CSV or JSON) to upload".into(),
        };
        let page = upload_page(chrome, &h, &values, &[p]);
        return Ok((StatusCode::UNPROCESSABLE_ENTITY, render(&page)).into_response());
    }
    upload.fields.retain(|_, v| !v.trim().is_empty());
    match intake::accept(&state.db, &state.queue, &h, upload).await.map_err(ApiError::from) {
        Ok(Accepted::Created { job_id, .. }) => {
            Ok(Redirect::to(&format!("/jobs/{job_id}")).into_response())
        }
        Ok(Accepted::Duplicate { trial_id }) => {
            Ok(Redirect::to(&format!("/trials/{trial_id}?duplicate=1")).into_response())
        }
        Err(e) if e.status.is_client_error() => {
            let problems = if e.errors.is_empty() {
                vec![Problem {
                    field: Some("file".into()),
                    column: None,
                    line: None,
                    message: e.detail.clone(),
                }]
            } else {
                e.errors.clone()
            };
            let page = upload_page(chrome, &h, &values, &problems);
            Ok((e.status, render(&page)).into_response())
        }
        Err(e) => Err(WebError::api(e, &chrome)),
    }
}

// ------------------------------------------------------------------ match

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
fn match_field(f: &str) -> String {
    let f = f.strip_prefix("needs.").unwrap_or(f);
    let f = f.split('[').next().unwrap_or(f);
    f.replace('.', "_")
}

const SOURCES: [(&str, &str); 3] = [
    ("fitted", "Measured on the horse itself (its back was measured under a load)"),
    ("breed_mass", "Estimated from its breed and body mass, on its own trials"),
    ("breed_template", "Estimated from other horses of its breed (no trial of its own yet)"),
];

const INTENSITIES: [(&str, &str); 4] = [
    ("", "Any"),
    ("gentle", "Gentle: the lowest third of the herd"),
    ("moderate", "Moderate: the middle third of the herd"),
    ("strong", "Strong: the highest third of the herd"),
];

/// `GET /match`: the rider form; with a rider's mass, the ranking through the API's
/// `create_match`.
pub async fn matching(
    State(state): State<AppState>,
    principal: MaybePrincipal,
    Query(pairs): Query<Vec<(String, String)>>,
) -> Result<Response, WebError> {
    let chrome = Chrome::new(&principal, "match");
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
        .help("Picks horses by their dynamic load factor against your other horses. A dynamic load factor range below wins over it."),
    ];
    let mut needs: Vec<Field> = [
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
            "Largest rider-to-horse mass ratio",
            Kind::Number,
        )
        .help("Between 0 and 1. The usual 0.20 means the rider weighs at most a fifth of the horse."),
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
            .help("The demo horses carry made-up data from a study, not measurements of your horses.")
            .value(if no_demo { "on" } else { "" }),
    );
    let sources: Vec<Field> = SOURCES
        .iter()
        .map(|(v, l)| {
            let mut f = Field::new(&format!("source_{v}"), l, Kind::Checkbox);
            f.value = if !from_form || chosen.contains(v) {
                "on".into()
            } else {
                String::new()
            };
            f
        })
        .collect();
    let mut page = view::MatchPage {
        chrome: chrome.clone(),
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
    };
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
        let mut target = |name: &str| {
            let min = form_number(&values, &format!("{name}_min"), &mut problems);
            let max = form_number(&values, &format!("{name}_max"), &mut problems);
            (min.is_some() || max.is_some()).then_some(TargetIn { min, max })
        };
        let peak = target("peak_force_n");
        let range = target("range_n");
        let dlf = target("dynamic_load_factor");
        let freq = target("stride_frequency_hz");
        let height = target("horse_height_m");
        let height_m = form_number(&values, "rider_height_m", &mut problems);
        let ratio = form_number(&values, "max_load_ratio", &mut problems);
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
        let req = MatchRequest {
            rider: Rider {
                mass_kg: mass.unwrap_or(f64::NAN),
                height_m,
            },
            needs: Needs {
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
            },
            limit: None,
            excluded_limit: None,
        };
        let outcome = if problems.is_empty() {
            crate::service::matching::answer(&state, req).await.map_err(ApiError::from)
        } else {
            Err(ApiError::invalid("the form has problems", problems))
        };
        match outcome {
            Ok(r) => {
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
                page.items = r
                    .items
                    .into_iter()
                    .enumerate()
                    .map(|(i, m)| match_row(i + 1, m, herd, mass.unwrap_or(0.0), y_max))
                    .collect();
                // "Soundness: soundness unknown: …" says it twice: the rule's name goes
                // first only when the reason does not start with it.
                let reason_words = |r: crate::model::matching::Reason| {
                    let name = view::criterion_words(r.criterion);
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
                    .map(|c| {
                        format!(
                            "{}: {} {}",
                            view::criterion_words(c.criterion),
                            c.count,
                            if c.count == 1 { "horse" } else { "horses" }
                        )
                    })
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
                format!("{} N", num(Some(p.peak_force_n), 0)),
            ),
            view::item("Force range for this rider", format!("{} N", num(Some(p.range_n), 0))),
            view::item("Dynamic load factor", num(Some(p.dynamic_load_factor), 2)),
            view::item(
                "Strides per second",
                num(Some(p.stride_frequency_hz), 2),
            ),
        ],
        checks: m
            .checks
            .iter()
            .map(|c| {
                let target = c.criterion.target_words(&c.target);
                view::CheckRow {
                    criterion: view::criterion_words(c.criterion).to_string(),
                    value: match (c.criterion, c.value) {
                        (crate::model::matching::Criterion::LoadRatio, Some(v)) => {
                            format!("{}% of the horse's mass", num(Some(v * 100.0), 0))
                        }
                        (crate::model::matching::Criterion::Soundness, Some(v)) => {
                            format!("left and right differ by {}%", num(Some(v), 1))
                        }
                        (cr, Some(v)) => cr.value_words(v),
                        (_, None) => "not known".into(),
                    },
                    target: match c.criterion {
                        crate::model::matching::Criterion::LoadRatio => format!(
                            "at most {}%",
                            num(c.target.max.map(|v| v * 100.0), 0)
                        ),
                        crate::model::matching::Criterion::Soundness => format!(
                            "at most {}% difference",
                            num(c.target.max, 0)
                        ),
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
                    note: c.note.clone().map(|n| view::sentence(&n)).unwrap_or_default(),
                }
            })
            .collect(),
    }
}
