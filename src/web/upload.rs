//! `/horses/{id}/upload`: upload a trial through a form, read as the API reads an upload
//! ([`read_upload`]) and accepted by [`crate::service::intake::accept`]; a rejected file draws the form
//! again, filled in, with each problem in words.

use crate::domain::HorseId;
use std::collections::BTreeMap;

use axum::extract::{Request, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Redirect, Response};

use super::form::csrf;
use super::view::{self, Chrome, Field, Kind};
use super::PageOf;
use super::{find_horse, render, MaybePrincipal, PagePath, WebError};
use crate::app::AppState;
use crate::auth::CSRF_FIELD;
use crate::http::extract::QueryMap;
use crate::http::upload::{accept_charged, read_upload};
use crate::model::Side;
use crate::pipeline::ModelKind;
use crate::problem::Problem;
use crate::service::horses::Horse;
use crate::service::intake::Accepted;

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
            choice(&[
                (Side::Left.as_str(), "Left"),
                (Side::Right.as_str(), "Right"),
            ]),
        )
        .value(Side::default().as_str()),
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

/// Each field's name and its label.
fn labels_of(fields: Vec<Field>) -> Vec<(String, String)> {
    fields.into_iter().map(|f| (f.name, f.label)).collect()
}

/// A stored value of field `name` in words: a choice's label ("loaded" → "Loaded"), else as
/// typed.
fn value_words(fields: Vec<Field>, name: &str, value: &str) -> String {
    fields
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

/// Each metadata field's name and its label, for the trial page.
pub(crate) fn metadata_labels() -> Vec<(String, String)> {
    labels_of(metadata_fields())
}

/// A stored metadata value in words: a choice's label ("loaded" → "Loaded"), else as typed.
pub(crate) fn metadata_value_words(name: &str, value: &str) -> String {
    value_words(metadata_fields(), name, value)
}

/// The fields of a phone recording (docs/model.md#field-measurement), in words.
fn phone_fields() -> Vec<Field> {
    let fields = vec![
        Field::new(
            "placement",
            "Where the phone was strapped",
            Kind::Select(vec![
                (
                    "saddle".into(),
                    "On the saddle, over the rider's seat".into(),
                ),
                ("surcingle".into(), "On a surcingle (no saddle)".into()),
                ("withers".into(), "Over the withers".into()),
            ]),
        )
        .value("saddle")
        .help("Strap it flat and firmly: a phone that moves on the saddle is refused."),
        Field::new(
            "imu_format",
            "App the file came from",
            Kind::Select(vec![
                (String::new(), "Find out from the file".into()),
                ("phyphox".into(), "phyphox (Acceleration with g)".into()),
                (
                    "sensor_logger".into(),
                    "Sensor Logger (TotalAcceleration)".into(),
                ),
                ("xsens_dot".into(), "Xsens DOT".into()),
                ("xsens_mt".into(), "Xsens MT Manager (text export)".into()),
                ("plain".into(), "A plain CSV (time and three axes)".into()),
            ]),
        )
        .help("Usually found from the file's first line; choose only when it is not."),
        Field::new("recorded_at", "Recorded at", Kind::Text)
            .help("e.g. 2026-05-14 10:30, or 14.05.2026."),
        Field::new("notes", "Notes", Kind::Textarea)
            .help("e.g. arena, left rein, with or without a rider."),
    ];
    debug_assert!(fields
        .iter()
        .all(|f| crate::ingest::imu::IMU_METADATA_FIELDS.contains(&f.name.as_str())));
    fields
}

/// Each phone-recording field's name and label, for the trial page.
pub(crate) fn phone_labels() -> Vec<(String, String)> {
    labels_of(phone_fields())
}

/// A stored phone-recording value in words (a choice's label, else as typed).
pub(crate) fn phone_value_words(name: &str, value: &str) -> String {
    value_words(phone_fields(), name, value)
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
    horse: &crate::service::horses::Horse,
    values: &BTreeMap<String, String>,
    problems: &[Problem],
    phone: bool,
) -> view::UploadPage {
    let mut fields = if phone {
        phone_fields()
    } else {
        metadata_fields()
    };
    let mut options = if phone { Vec::new() } else { option_fields() };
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
        horse_id: horse.id.to_string(),
        horse_name: horse.name.clone(),
        file_error,
        fields,
        options_open: options
            .iter()
            .any(|f| f.error.is_some() || !f.value.is_empty()),
        options,
        problems: listed,
        phone,
        columns: if phone { Vec::new() } else { column_rows() },
    }
}

/// The lab trial's columns as the ingest layer reads them, in words.
fn column_rows() -> Vec<view::ColumnRow> {
    use crate::ingest::Need;
    crate::ingest::column_docs()
        .into_iter()
        .map(|d| view::ColumnRow {
            names: d.names,
            what: d.what.to_string(),
            unit: d.unit.to_string(),
            need: match d.need {
                Need::Always => "Required",
                Need::OnePlatform => "Required (one platform)",
                Need::TwoPlatforms => "Or, with two platforms, these instead",
                Need::Optional => "Optional",
            },
        })
        .collect()
}

/// `GET /horses/{id}/upload`.
pub async fn upload_form(PageOf { chrome, record, .. }: PageOf<Horse>) -> Response {
    render(&upload_page(chrome, &record, &BTreeMap::new(), &[], false))
}

/// `GET /horses/{id}/upload-phone`: the form for a phone recording on the saddle.
pub async fn phone_form(PageOf { chrome, record, .. }: PageOf<Horse>) -> Response {
    render(&upload_page(chrome, &record, &BTreeMap::new(), &[], true))
}

/// `POST /horses/{id}/upload-phone`: as [`upload`], the form read with `kind=imu`.
pub async fn upload_phone(
    state: State<AppState>,
    principal: MaybePrincipal,
    id: PagePath<HorseId>,
    req: Request,
) -> Result<Response, WebError> {
    receive(state, principal, id, req, true).await
}

/// `POST /horses/{id}/upload`: a lab trial.
pub async fn upload(
    state: State<AppState>,
    principal: MaybePrincipal,
    id: PagePath<HorseId>,
    req: Request,
) -> Result<Response, WebError> {
    receive(state, principal, id, req, false).await
}

/// `POST /horses/{id}/upload`: read the form as the API does ([`read_upload`]), check the
/// CSRF token, accept it through [`crate::service::intake::accept`], and follow its job; a rejected file
/// draws the form again, filled in, with each problem in words.
async fn receive(
    State(state): State<AppState>,
    principal: MaybePrincipal,
    PagePath(id): PagePath<HorseId>,
    req: Request,
    phone: bool,
) -> Result<Response, WebError> {
    let chrome = Chrome::new(&principal, "horses");
    let h = find_horse(&state, &id, &chrome).await?;
    let kind: BTreeMap<String, String> = if phone {
        [("kind".to_string(), "imu".to_string())].into()
    } else {
        BTreeMap::new()
    };
    let (mut upload, charge) =
        match read_upload(&state, &state.upload_budget, QueryMap(kind), req).await {
            Ok(u) => u,
            Err(e) if e.status == StatusCode::UNPROCESSABLE_ENTITY => {
                // The CSRF token is unknown here (the form was not fully read): nothing changes.
                let page = upload_page(chrome, &h, &BTreeMap::new(), &e.errors, phone);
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
            message: if phone {
                "choose the phone's recording (the app's CSV export) to upload".into()
            } else {
                "choose the trial file (CSV or JSON) to upload".into()
            },
        };
        let page = upload_page(chrome, &h, &values, &[p], phone);
        return Ok((StatusCode::UNPROCESSABLE_ENTITY, render(&page)).into_response());
    }
    upload.fields.retain(|_, v| !v.trim().is_empty());
    match accept_charged(&state, h.clone(), upload, charge).await {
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
            let page = upload_page(chrome, &h, &values, &problems, phone);
            Ok((e.status, render(&page)).into_response())
        }
        Err(e) => Err(WebError::api(e, &chrome)),
    }
}
