//! `/compare?horses=a,b,c`: up to four horses side by side. Their predicted
//! back force on one axis (the API's plot, `/api/v1/compare/plot.svg`), under the 12 kg
//! reference load or scaled for a rider (`&rider_mass_kg=60`, or `&rider=<id>` for editors
//! and admins: a rider is personal data), and a table of their figures, herd bands,
//! soundness and where each prediction comes from, in words. The list of horses is read
//! by [`crate::service::compare`], as the plot reads it.

use std::collections::BTreeMap;

use askama::Template;
use axum::extract::{Query, State};
use axum::http::StatusCode;
use axum::response::Response;

use super::riders::{find_rider, mass_words, rider_name};
use super::view::{self, num, Chrome};
use super::PageChrome;
use super::{may, render, OnPage, WebError};
use crate::app::AppState;
use crate::auth::Role;
use crate::domain::RiderId;
use crate::model::metrics::ProfileMetrics;
use crate::model::prediction::Prediction;
use crate::model::prediction::{rider_profile, RiderProfile, Soundness};
use crate::service::compare::Compared;
use crate::service::ServiceError;

/// One horse's column.
#[derive(Debug, Clone)]
pub struct Column {
    pub id: String,
    pub name: String,
    pub demo: bool,
}

/// One line of the table: what it is, its glossary anchor ("" for none), a cell per horse.
#[derive(Debug, Clone)]
pub struct Row {
    pub what: String,
    pub help: &'static str,
    pub cells: Vec<String>,
}

#[derive(Template)]
#[template(path = "compare.html")]
pub struct ComparePage {
    pub chrome: Chrome,
    pub columns: Vec<Column>,
    pub rows: Vec<Row>,
    /// The plot's URL; empty when no horse has a prediction.
    pub plot: String,
    pub plot_alt: String,
    /// "for a rider of 45 kg (R. K.)", or "under the 12 kg reference load".
    pub load_words: String,
    /// The `horses` list, for the form that rescales.
    pub horses: String,
    pub rider_mass: String,
    /// `(id, name)` of the riders an editor may choose; empty for a viewer.
    pub riders: Vec<(String, String)>,
    pub rider: String,
    /// What the intensity words mean.
    pub herd_note: String,
}

/// The page for a list of horses that cannot be compared. The API's messages quote the
/// ids; a page says the same without them.
fn refused(status: StatusCode, e: ServiceError, chrome: &Chrome) -> WebError {
    let message = match &e {
        ServiceError::Invalid { problems, .. } if !problems.is_empty() => problems
            .iter()
            .map(|p| {
                if p.message.starts_with("there is no horse") {
                    "One of these horses does not exist any more: it may have been deleted. Choose the horses again on the horses list.".to_string()
                } else if p.message.starts_with("no horse to compare") {
                    "There is no horse to compare: tick 1 to 4 horses on the horses list, then “Compare selected”.".to_string()
                } else if p.message.contains("is not a horse's id") {
                    "This address does not name horses to compare: choose up to four on the horses list.".to_string()
                } else {
                    view::sentence(&super::words::plain(&p.message))
                }
            })
            .collect::<Vec<_>>()
            .join(" "),
        _ => return WebError::api(e.into(), chrome),
    };
    WebError::new(status, message, chrome)
}

/// `GET /compare?horses=a,b,c[&rider_mass_kg=60 | &rider=<id>]`.
pub async fn compare(
    State(state): State<AppState>,
    PageChrome { principal, chrome }: PageChrome,
    Query(pairs): Query<Vec<(String, String)>>,
) -> Result<Response, WebError> {
    // The horse list's checkboxes send `horses=a&horses=b`; a link sends `horses=a,b`.
    let horses: Vec<&str> = pairs
        .iter()
        .filter(|(k, _)| k == "horses")
        .map(|(_, v)| v.as_str())
        .collect();
    let horses = horses.join(",");
    let q: BTreeMap<String, String> = pairs.iter().cloned().collect();
    let get = |k: &str| q.get(k).map(|v| v.trim()).filter(|v| !v.is_empty());
    let compared = crate::service::compare::compare(&state.db, &state.candidates, &horses)
        .await
        .map_err(|e| refused(StatusCode::UNPROCESSABLE_ENTITY, e, &chrome))?;
    let editor = may(&principal, Role::Editor);
    let (rider_mass_kg, rider_label) =
        chosen_rider(&state, get("rider"), get("rider_mass_kg"), editor, &chrome).await?;
    let names: Vec<&str> = compared.iter().map(|c| c.horse.name.as_str()).collect();
    let mut what = format!("Horses compared: {}", names.join(", "));
    if rider_mass_kg.is_some() {
        what.push_str(&format!(", for a rider of {rider_label}"));
    }
    let chrome = chrome.printable(&state, what);
    let riders = if editor {
        rider_choices(&state, &chrome).await?
    } else {
        Vec::new()
    };

    let ids: Vec<String> = compared.iter().map(|c| c.horse.id.to_string()).collect();
    let load_words = load_words(rider_mass_kg, &rider_label);
    Ok(render(&ComparePage {
        plot_alt: format!(
            "Predicted back force over one stride of {}, on one axis, {load_words}.",
            names.join(", ")
        ),
        chrome,
        columns: columns(&compared),
        rows: compare_rows(&compared, rider_mass_kg),
        plot: plot_url(&compared, &ids, rider_mass_kg),
        load_words,
        rider_mass: if get("rider").is_none() {
            get("rider_mass_kg").unwrap_or("").to_string()
        } else {
            String::new()
        },
        rider: get("rider").unwrap_or("").to_string(),
        riders,
        horses: ids.join(","),
        herd_note: super::words::intensity_note(),
    }))
}

/// The rider's mass and its words, from a rider's record (editors) or a mass typed in;
/// `(None, "")` for neither, and the page that refuses both or a bad one.
async fn chosen_rider(
    state: &AppState,
    rider: Option<&str>,
    rider_mass_kg: Option<&str>,
    editor: bool,
    chrome: &Chrome,
) -> Result<(Option<f64>, String), WebError> {
    // The rider: a rider's record (editors) or a mass typed in; not both.
    Ok(match (rider, rider_mass_kg) {
        (Some(_), Some(_)) => {
            return Err(WebError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "Choose either a rider or a rider's mass, not both.",
                chrome,
            ))
        }
        (Some(_), None) if !editor => {
            return Err(WebError::new(
                StatusCode::FORBIDDEN,
                "Only editors and admins may compare horses for a rider's record: riders are personal data. Give a rider's mass instead.",
                chrome,
            ))
        }
        (Some(id), None) => {
            let id: RiderId = id
                .parse()
                .map_err(|_| WebError::not_found("rider", chrome))?;
            let r = find_rider(state, &id, chrome).await?;
            (Some(r.mass_kg), format!("{} ({})", mass_words(r.mass_kg), rider_name(&r)))
        }
        (None, Some(m)) => match m.parse::<f64>() {
            Ok(kg)
                if (crate::api::predictions::MIN_RIDER_MASS_KG
                    ..=crate::api::predictions::MAX_RIDER_MASS_KG)
                    .contains(&kg) =>
            {
                (Some(kg), mass_words(kg))
            }
            _ => {
                return Err(WebError::new(
                    StatusCode::UNPROCESSABLE_ENTITY,
                    format!(
                        "“{m}” is not a rider's mass: give kilograms, from {} to {}.",
                        crate::api::predictions::MIN_RIDER_MASS_KG,
                        crate::api::predictions::MAX_RIDER_MASS_KG
                    ),
                    chrome,
                ))
            }
        },
        (None, None) => (None, String::new()),
    })
}

/// `(id, "name (mass)")` of the riders an editor may compare for.
async fn rider_choices(
    state: &AppState,
    chrome: &Chrome,
) -> Result<Vec<(String, String)>, WebError> {
    let filter = crate::service::riders::RiderFilter {
        limit: 200,
        ..Default::default()
    };
    Ok(crate::service::riders::list(&state.db, &filter)
        .await
        .on_page(chrome)?
        .items
        .iter()
        .map(|r| {
            (
                r.id.to_string(),
                format!("{} ({})", rider_name(r), mass_words(r.mass_kg)),
            )
        })
        .collect())
}

/// One column per horse compared.
fn columns(compared: &[Compared]) -> Vec<Column> {
    compared
        .iter()
        .map(|c| Column {
            id: c.horse.id.to_string(),
            name: c.horse.name.clone(),
            demo: c.horse.demo,
        })
        .collect()
}

/// A table row.
fn row(what: &str, help: &'static str, cells: Vec<String>) -> Row {
    Row {
        what: what.to_string(),
        help,
        cells,
    }
}

/// A cell per horse, as `f` says it.
fn each(compared: &[Compared], f: impl Fn(&Compared) -> String) -> Vec<String> {
    compared.iter().map(f).collect()
}

/// What a cell says of a horse without a prediction.
const NONE: &str = "No prediction yet";

/// The horse's prediction under its load, if it has one.
fn load(c: &Compared) -> Option<&Prediction> {
    c.prediction.as_ref().map(|p| &p.prediction)
}

/// Every row of the table, top to bottom.
fn compare_rows(compared: &[Compared], rider_mass_kg: Option<f64>) -> Vec<Row> {
    let mut rows = horse_rows(compared);
    rows.extend(force_rows(compared, rider_mass_kg));
    rows.extend(herd_rows(compared));
    rows
}

/// The rows of the horses' own figures and where their predictions come from.
fn horse_rows(compared: &[Compared]) -> Vec<Row> {
    vec![
        row("Breed", "", each(compared, |c| c.horse.breed.clone())),
        row(
            "Mass",
            "",
            each(compared, |c| {
                format!("{} kg", num(Some(c.horse.mass_kg), 0))
            }),
        ),
        row(
            "Height at the withers",
            "",
            each(compared, |c| {
                c.horse
                    .height_m
                    .map_or("not given".into(), |h| format!("{h:.2} m"))
            }),
        ),
        row(
            "Where the prediction comes from",
            "sources",
            each(compared, |c| {
                c.prediction.as_ref().map_or(NONE.to_string(), |p| {
                    p.prediction.source.in_words().to_string()
                })
            }),
        ),
        row(
            "How far to trust it",
            "sources",
            each(compared, |c| {
                c.prediction.as_ref().map_or(NONE.to_string(), |p| {
                    let p = &p.prediction;
                    let (_, why) = crate::model::matching::Confidence::of(
                        p.source,
                        crate::model::matching::own_trials(p),
                    );
                    view::sentence(&why)
                })
            }),
        ),
    ]
}

/// The rows of the predicted forces, for the rider or under the prediction's load.
fn force_rows(compared: &[Compared], rider_mass_kg: Option<f64>) -> Vec<Row> {
    let for_whom = if rider_mass_kg.is_some() {
        "for the rider"
    } else {
        "under 12 kg"
    };
    // A force for the rider (the rider's profile) or under the prediction's load, N; a peak
    // is set beside the weight it lifts.
    let force =
        |of_rider: fn(&RiderProfile) -> f64, of_load: fn(&ProfileMetrics) -> f64, peak: bool| {
            each(compared, |c| match load(c) {
                None => NONE.to_string(),
                Some(p) => match rider_mass_kg.and_then(|m| rider_profile(p, m).map(|r| (m, r))) {
                    Some((m, r)) if peak => super::words::rider_peak(of_rider(&r), m),
                    Some((m, r)) => super::words::rider_range(of_rider(&r), m),
                    None if peak => super::words::load_peak(of_load(&p.metrics), p.load_kg),
                    None => super::words::load_range(of_load(&p.metrics), p.load_kg),
                },
            })
        };
    vec![
        row(
            &format!("Peak back force ({for_whom})"),
            "peak",
            force(|r| r.peak_force_n, |m| m.peak_n, true),
        ),
        row(
            &format!("Range, peak to trough ({for_whom})"),
            "range",
            force(|r| r.range_n, |m| m.range_n, false),
        ),
        row(
            "Dynamic load factor (peak ÷ the weight carried)",
            "dlf",
            each(compared, |c| {
                load(c).map_or(NONE.to_string(), |p| num(p.metrics.dynamic_load_factor, 2))
            }),
        ),
        row(
            "Strides per second",
            "stride",
            each(compared, |c| {
                load(c).map_or(NONE.to_string(), |p| {
                    format!("{} Hz", num(Some(p.metrics.stride_frequency_hz), 2))
                })
            }),
        ),
    ]
}

/// The rows of each horse's place in the herd, its symmetry and soundness.
fn herd_rows(compared: &[Compared]) -> Vec<Row> {
    vec![
        row(
            "Movement",
            "bands",
            each(compared, |c| match c.bands {
                Some(b) => super::words::intensity(b, c.position),
                None => NONE.to_string(),
            }),
        ),
        row(
            "Symmetry index",
            "si",
            each(compared, |c| {
                c.prediction
                    .as_ref()
                    .and_then(|p| p.symmetry.as_ref())
                    .and_then(|s| s.si_max_pct)
                    .map_or("Not known (needs trials of both sides)".into(), |s| {
                        format!("{s:.1} %")
                    })
            }),
        ),
        row(
            "Soundness",
            "soundness",
            each(compared, |c| {
                Soundness::of(c.prediction.as_ref().and_then(|p| p.symmetry.as_ref()))
                    .in_words()
                    .to_string()
            }),
        ),
    ]
}

/// The plot's URL; empty when no horse has a prediction.
fn plot_url(compared: &[Compared], ids: &[String], rider_mass_kg: Option<f64>) -> String {
    if !compared.iter().any(|c| c.prediction.is_some()) {
        return String::new();
    }
    let mut url = format!("/api/v1/compare/plot.svg?horses={}", ids.join(","));
    if let Some(m) = rider_mass_kg {
        url.push_str(&format!("&rider_mass_kg={m}"));
    }
    url
}

/// Under which load the forces are given, in words.
fn load_words(rider_mass_kg: Option<f64>, rider_label: &str) -> String {
    match rider_mass_kg {
        Some(_) => {
            format!("for a rider of {rider_label}, each horse's force scaled to the rider's weight")
        }
        None => "under the 12 kg reference load of the thesis".to_string(),
    }
}
