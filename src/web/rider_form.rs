//! `/riders/new` and `/riders/{id}/edit`: add and edit a rider. The needs are asked for
//! with the match form's own fields ([`super::matching::needs_fields`]) and read the same
//! way; the form is checked by the API's rules ([`crate::service::riders`]), each problem
//! shown beside its field with the values kept.

use crate::domain::RiderId;
use std::collections::BTreeMap;

use askama::Template;
use axum::extract::State;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Redirect, Response};

use super::form::PageForm;
use super::form::{confirm_box, confirmed, form_number, range_words, text, with_checks};
use super::matching::{intensity_field, match_field, needs_fields, needs_from_form, NeedsFields};
use super::page::saved_at;
use super::riders::{find_rider, rider_name};
use super::view::{self, input_num, Chrome, Field, Kind};
use super::PageOf;
use super::{render, MaybePrincipal, PagePath, WebError};
use crate::app::AppState;
use crate::domain::plausible;
use crate::http::ApiError;
use crate::problem::Problem;
use crate::requests::matching::Needs;
use crate::requests::riders::{NewRider, RiderPatch};
use crate::service::riders;
use crate::service::riders::Rider;

#[derive(Template)]
#[template(path = "rider_form.html")]
pub struct RiderFormPage {
    pub chrome: Chrome,
    pub heading: String,
    pub action: String,
    pub cancel: String,
    pub rider: Vec<Field>,
    pub needs: Vec<Field>,
    pub constraints: Vec<Field>,
    pub sources: Vec<Field>,
    pub problems: Vec<String>,
}

fn rider_fields() -> Vec<Field> {
    vec![
        Field::new("name", "Pseudonym or initials", Kind::Text)
            .help("No full names needed: a pseudonym or initials such as R. K. is enough, or leave it empty. At most 60 letters."),
        Field::new("mass_kg", "Rider's mass (kg)", Kind::Number)
            .required()
            .help(&format!(
                "{}, e.g. 45. It scales the forces the rider feels.",
                range_words(&plausible::RIDER_MASS_KG)
            )),
        Field::new("height_m", "Rider's height (m)", Kind::Number).help(&format!(
            "{}. Recorded, not used in the ranking.",
            range_words(&plausible::RIDER_HEIGHT_M)
        )),
        intensity_field(),
    ]
}

/// The form's values for a rider's record.
fn rider_values(r: &Rider) -> BTreeMap<String, String> {
    let n = &r.needs;
    let mut v: BTreeMap<String, String> = [
        ("name", r.name.clone().unwrap_or_default()),
        ("mass_kg", input_num(Some(r.mass_kg))),
        ("height_m", input_num(r.height_m)),
        (
            "intensity",
            n.intensity
                .map(|i| i.word().to_string())
                .unwrap_or_default(),
        ),
        (
            super::matching::LOAD_PCT,
            super::matching::load_pct_input(n.max_load_ratio),
        ),
        ("breeds", n.breeds.clone().unwrap_or_default().join(", ")),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    for (name, t) in [
        ("peak_force_n", n.peak_force_n),
        ("range_n", n.range_n),
        ("dynamic_load_factor", n.dynamic_load_factor),
        ("stride_frequency_hz", n.stride_frequency_hz),
        ("horse_height_m", n.horse_height_m),
    ] {
        v.insert(format!("{name}_min"), input_num(t.and_then(|t| t.min)));
        v.insert(format!("{name}_max"), input_num(t.and_then(|t| t.max)));
    }
    ticks(&mut v, n);
    v
}

/// The boxes of `n` as a form sends them: ticked is `on`, unticked absent.
fn ticks(v: &mut BTreeMap<String, String>, n: &Needs) {
    let on = |v: &mut BTreeMap<String, String>, k: String, yes: bool| {
        if yes {
            v.insert(k, "on".to_string());
        }
    };
    on(v, "require_sound".into(), n.require_sound != Some(false));
    on(v, "exclude_demo".into(), n.exclude_demo == Some(true));
    for (s, _) in super::matching::SOURCES {
        let yes = n
            .sources
            .as_ref()
            .is_none_or(|list| list.iter().any(|x| view::source_key(*x) == s));
        on(v, format!("source_{s}"), yes);
    }
}

/// The form for a new rider (`id` none) or for rider `id` called `name`, filled with
/// `values`, each of `problems` beside its field.
fn form_page(
    chrome: Chrome,
    rider: Option<(&RiderId, &str)>,
    values: &BTreeMap<String, String>,
    problems: &[Problem],
) -> RiderFormPage {
    let mut fields = rider_fields();
    fields.extend(confirm_box(problems));
    let NeedsFields {
        mut needs,
        mut constraints,
        sources,
    } = needs_fields(values.contains_key("exclude_demo"), |v| {
        values.contains_key(&format!("source_{v}"))
    });
    view::fill(&mut fields, values);
    view::fill(&mut needs, values);
    view::fill(&mut constraints, values);
    let problems = view::place_problems(
        fields
            .iter_mut()
            .chain(needs.iter_mut())
            .chain(constraints.iter_mut()),
        None,
        problems,
        match_field,
    );
    let (heading, action, cancel) = match rider {
        None => (
            "Add a rider".to_string(),
            "/riders".to_string(),
            "/riders".to_string(),
        ),
        Some((id, name)) => (
            format!("Edit {name}"),
            format!("/riders/{id}/edit"),
            format!("/riders/{id}"),
        ),
    };
    RiderFormPage {
        chrome,
        heading,
        action,
        cancel,
        rider: fields,
        needs,
        constraints,
        sources,
        problems,
    }
}

/// What a submitted form says: the name, mass, height and needs, and the problems of
/// values that are not numbers (or no mass).
struct Submitted {
    name: Option<String>,
    mass_kg: Option<f64>,
    height_m: Option<f64>,
    needs: Needs,
    problems: Vec<Problem>,
}

fn read(values: &BTreeMap<String, String>) -> Submitted {
    let mut problems = Vec::new();
    let mass_kg = form_number(values, "mass_kg", &mut problems);
    if mass_kg.is_none()
        && !problems
            .iter()
            .any(|p| p.field.as_deref() == Some("mass_kg"))
    {
        problems.push(Problem {
            field: Some("mass_kg".into()),
            column: None,
            line: None,
            message: "give the rider's mass in kg: it scales the forces the rider feels".into(),
        });
    }
    let height_m = form_number(values, "height_m", &mut problems);
    let chosen: Vec<&str> = values
        .keys()
        .filter_map(|k| k.strip_prefix("source_"))
        .collect();
    let needs = needs_from_form(
        values,
        &chosen,
        values.contains_key("require_sound"),
        values.contains_key("exclude_demo"),
        &mut problems,
    );
    Submitted {
        name: text(values, "name"),
        mass_kg,
        height_m,
        needs,
        problems,
    }
}

/// The form again with the problems (422), or another error page.
fn form_error(
    e: ApiError,
    chrome: Chrome,
    rider: Option<(&RiderId, &str)>,
    values: &BTreeMap<String, String>,
) -> Response {
    if e.status == StatusCode::UNPROCESSABLE_ENTITY && !e.errors.is_empty() {
        let page = form_page(chrome, rider, values, &e.errors);
        (StatusCode::UNPROCESSABLE_ENTITY, render(&page)).into_response()
    } else {
        WebError::api(e, &chrome).into_response()
    }
}

/// `GET /riders/new`: an empty form, with the match form's defaults ticked.
pub async fn new_rider(principal: MaybePrincipal) -> Response {
    let chrome = Chrome::new(&principal, "riders");
    let mut defaults = BTreeMap::new();
    ticks(&mut defaults, &Needs::default());
    render(&form_page(chrome, None, &defaults, &[]))
}

/// `POST /riders`: store the rider, then open their page.
pub async fn create_rider(
    State(state): State<AppState>,
    PageForm { chrome, values, .. }: PageForm,
) -> Response {
    let s = read(&values);
    let body = NewRider {
        name: s.name,
        mass_kg: s.mass_kg.unwrap_or(f64::NAN),
        height_m: s.height_m,
        needs: Some(s.needs),
        confirm_unusual: confirmed(&values),
    };
    if !s.problems.is_empty() {
        let problems = with_checks(s.problems, body.validate().map(drop));
        let e = ApiError::invalid("the form has problems", problems);
        return form_error(e, chrome, None, &values);
    }
    match riders::create(&state.db, &body).await {
        Ok(r) => {
            Redirect::to(&saved_at(&format!("/riders/{}", r.id), "rider-added")).into_response()
        }
        Err(e) => form_error(e.into(), chrome, None, &values),
    }
}

/// `GET /riders/{id}/edit`.
pub async fn edit_rider(
    PageOf {
        chrome, record: r, ..
    }: PageOf<Rider>,
) -> Response {
    let name = rider_name(&r);
    render(&form_page(
        chrome,
        Some((&r.id, &name)),
        &rider_values(&r),
        &[],
    ))
}

/// `POST /riders/{id}/edit`: every field is sent; an empty optional one clears it, and
/// the needs are replaced as the form shows them.
pub async fn update_rider(
    State(state): State<AppState>,
    PagePath(id): PagePath<RiderId>,
    PageForm { chrome, values, .. }: PageForm,
) -> Result<Response, WebError> {
    let r = find_rider(&state, &id, &chrome).await?;
    let name = rider_name(&r);
    let s = read(&values);
    let body = RiderPatch {
        name: Some(s.name),
        mass_kg: s.mass_kg.map(Some),
        height_m: Some(s.height_m),
        needs: Some(Some(s.needs)),
        confirm_unusual: confirmed(&values),
    };
    if !s.problems.is_empty() {
        let problems = with_checks(s.problems, body.validate().map(drop));
        let e = ApiError::invalid("the form has problems", problems);
        return Ok(form_error(e, chrome, Some((&r.id, &name)), &values));
    }
    Ok(match riders::update(&state.db, &r.id, &body).await {
        Ok(_) => {
            Redirect::to(&saved_at(&format!("/riders/{}", r.id), "rider-changed")).into_response()
        }
        Err(e) => form_error(e.into(), chrome, Some((&r.id, &name)), &values),
    })
}
