//! `/horses/new` and `/horses/{id}/edit`: add and edit a horse. The form is checked by
//! the same rules as the API ([`crate::service::horses`]); a problem is shown beside its
//! field, with the values kept.

use crate::domain::HorseId;
use std::collections::BTreeMap;

use axum::extract::State;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Redirect, Response};

use super::form::PageForm;
use super::form::{confirm_box, confirmed, form_number, range_words, text, with_checks};
use super::page::saved_at;
use super::view::{self, input_num, Chrome, Field, Kind};
use super::PageOf;
use super::{find_horse, render, MaybePrincipal, PagePath, WebError};
use crate::app::AppState;
use crate::http::ApiError;
use crate::problem::Problem;
use crate::service::horses::{CreateHorse, Horse, UpdateHorse};

fn horse_fields() -> Vec<Field> {
    use crate::domain::plausible::{HORSE_AGE_YEARS, HORSE_HEIGHT_M, HORSE_MASS_KG};
    vec![
        Field::new("name", "Name", Kind::Text).required(),
        Field::new("breed", "Breed", Kind::Text)
            .required()
            .help("As you call it, e.g. Quarter Horse; horses of one breed share a breed model."),
        Field::new("mass_kg", "Body mass (kg)", Kind::Number)
            .required()
            .help(&format!(
                "{}, e.g. 520. It scales the whole model.",
                range_words(&HORSE_MASS_KG)
            )),
        Field::new("height_m", "Height at the withers (m)", Kind::Number)
            .help(&format!("{}, e.g. 1.55.", range_words(&HORSE_HEIGHT_M))),
        Field::new("age_years", "Age (years)", Kind::Number)
            .help(&format!("{}.", range_words(&HORSE_AGE_YEARS))),
        Field::new("sex", "Sex", Kind::Text).help("Mare, gelding, stallion …"),
        Field::new("notes", "Notes", Kind::Textarea),
    ]
}

fn horse_form_page(
    chrome: Chrome,
    id: Option<&HorseId>,
    name: &str,
    values: &BTreeMap<String, String>,
    problems: &[Problem],
) -> view::HorseFormPage {
    let mut fields = horse_fields();
    fields.extend(confirm_box(problems));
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
    id: Option<&HorseId>,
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

/// `POST /horses`: through [`crate::service::horses::create`], then to the new horse's page.
pub async fn create_horse(
    State(state): State<AppState>,
    PageForm { chrome, values, .. }: PageForm,
) -> Response {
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
        confirm_unusual: confirmed(&values),
    };
    // The same checks as the API's (`CreateHorse::validate`), so that every problem shows at once.
    let problems = with_checks(problems, body.clone().validate().map(drop));
    if !problems.is_empty() {
        let e = ApiError::invalid("the form has problems", problems);
        return horse_form_error(e, chrome, None, "", &values);
    }
    match crate::service::horses::create(&state.db, &state.queue, body).await {
        Ok(horse) => {
            Redirect::to(&saved_at(&format!("/horses/{}", horse.id), "horse-added")).into_response()
        }
        Err(e) => horse_form_error(e.into(), chrome, None, "", &values),
    }
}

fn horse_values(h: &crate::service::horses::Horse) -> BTreeMap<String, String> {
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

/// `GET /horses/{id}/edit`.
pub async fn edit_horse(
    PageOf {
        chrome, record: h, ..
    }: PageOf<Horse>,
) -> Response {
    render(&horse_form_page(
        chrome,
        Some(&h.id),
        &h.name,
        &horse_values(&h),
        &[],
    ))
}

/// `POST /horses/{id}/edit`: through [`crate::service::horses::update`] (every field is sent; an
/// empty optional field clears it).
pub async fn update_horse(
    State(state): State<AppState>,
    PagePath(id): PagePath<HorseId>,
    PageForm { chrome, values, .. }: PageForm,
) -> Result<Response, WebError> {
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
        confirm_unusual: confirmed(&values),
    };
    let problems = with_checks(problems, body.clone().validate().map(drop));
    if !problems.is_empty() {
        let e = ApiError::invalid("the form has problems", problems);
        return Ok(horse_form_error(e, chrome, Some(&h.id), &h.name, &values));
    }
    match crate::service::horses::update(&state.db, &state.queue, &h.id, body).await {
        Ok(_) => Ok(
            Redirect::to(&saved_at(&format!("/horses/{}", h.id), "horse-changed")).into_response(),
        ),
        Err(e) => Ok(horse_form_error(
            e.into(),
            chrome,
            Some(&h.id),
            &h.name,
            &values,
        )),
    }
}
