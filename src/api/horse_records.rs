//! A horse over time and horses side by side (docs/api.md#horse-history,
//! #compare, #exports): `GET /horses/{id}/history` and its plot, the horse list as a
//! spreadsheet (`GET /horses.csv`), and the plot of up to four horses' profiles on one
//! axis (`GET /compare/plot.svg`). Viewers may read all of it: none of it holds rider
//! data.

use crate::domain::HorseId;
use axum::extract::State;
use axum::response::Response;
use axum::Json;

use super::answer::svg;
use super::horses::NoSuchHorse;
use super::schemas::UnknownQueryParameter;
use super::trials::{csv_download, csv_text};
use crate::app::AppState;
use crate::http::extract::{IdPath, QueryMap};
use crate::http::ApiError;
use crate::model::history::HorseHistory;
use crate::model::prediction::Soundness;
use crate::model::reference::breed_key;
use crate::plot::{compare_plot_svg, history_plot_svg, Marks};
use crate::service;
use crate::service::horses::HorseFilter;

/// A horse's history: mass over time, each processed trial's dynamic load factor and the
/// symmetry index of each day with both sides (docs/api.md#horse-history).
#[utoipa::path(
    get, path = "/api/v1/horses/{id}/history", tag = "horses",
    params(("id" = String, Path, description = "Horse id")),
    responses(
        (status = 200, description = "Its mass changes, its processed trials by the time they were recorded (excluded ones marked), and the symmetry of each day with trials of both sides, oldest first", body = HorseHistory),
        NoSuchHorse,
        UnknownQueryParameter,
    )
)]
pub async fn find_horse_history(
    State(state): State<AppState>,
    IdPath(id): IdPath<HorseId>,
    query: QueryMap,
) -> Result<Json<HorseHistory>, ApiError> {
    query.only(&[])?;
    Ok(Json(service::horses::history(&state.db, &id).await?))
}

/// The history as a plot: three panels (body mass, each trial's dynamic load factor, each
/// day's symmetry index) over one time axis; trials left out of predictions are hollow.
#[utoipa::path(
    get, path = "/api/v1/horses/{id}/history/plot.svg", tag = "horses",
    params(("id" = String, Path, description = "Horse id")),
    responses(
        (status = 200, description = "The plot", content_type = "image/svg+xml", body = String),
        NoSuchHorse,
        UnknownQueryParameter,
    )
)]
pub async fn find_horse_history_plot(
    State(state): State<AppState>,
    IdPath(id): IdPath<HorseId>,
    query: QueryMap,
) -> Result<Response, ApiError> {
    query.only(&[])?;
    let history = service::horses::history(&state.db, &id).await?;
    let name = crate::service::horses::find(&state.db, &id)
        .await?
        .map(|h| h.name)
        .unwrap_or_default();
    Ok(svg(history_plot_svg(&history, &name)))
}

/// The columns of `horses.csv`, in order (docs/api.md#exports).
pub const HORSES_CSV_COLUMNS: &[&str] = &[
    "horse_id",
    "name",
    "breed",
    "mass_kg",
    "height_m",
    "age_years",
    "sex",
    "demo",
    "prediction_source",
    "prediction_source_in_words",
    "load_kg",
    "peak_force_n",
    "range_n",
    "dynamic_load_factor",
    "stride_frequency_hz",
    "symmetry_index_pct",
    "soundness",
    "dynamic_load_factor_band",
    "range_band",
    "intensity",
    "trials_done",
    "trials_total",
];

/// Every horse (or those of `breed` and `q`, as the list filters them) with its figures,
/// as CSV: one row a horse, oldest first.
#[utoipa::path(
    get, path = "/api/v1/horses.csv", tag = "horses",
    params(
        ("breed" = Option<String>, Query, description = "Only this breed (normalised like the stored key)"),
        ("q" = Option<String>, Query, description = "Only horses whose name or notes contain this text (case-insensitive)"),
    ),
    responses(
        (status = 200, description = "CSV with a header row: the horse's record, its prediction's source and figures under the reference load, its symmetry index, soundness and intensity bands (fixed thresholds, docs/model.md#intensity) with its one intensity word, its trial counts", content_type = "text/csv", body = String),
        UnknownQueryParameter,
    )
)]
pub async fn list_horses_csv(
    State(state): State<AppState>,
    query: QueryMap,
) -> Result<Response, ApiError> {
    query.only(&["breed", "q"])?;
    let mut filter = HorseFilter {
        breed_key: query.get("breed").map(breed_key),
        q: query.get("q").map(str::to_string),
        after: None,
        limit: 500,
    };
    let candidates = state.candidates.get(&state.db).await?;
    let mut out = HORSES_CSV_COLUMNS.join(",");
    out.push('\n');
    let num = |v: Option<f64>| {
        v.filter(|x| x.is_finite())
            .map(|x| x.to_string())
            .unwrap_or_default()
    };
    loop {
        let page = crate::service::horses::list(&state.db, &filter).await?;
        for h in &page.items {
            let key = h.id.to_string();
            let c = candidates
                .as_slice()
                .binary_search_by(|c| c.horse_id.as_str().cmp(&key))
                .ok()
                .map(|i| &candidates.as_slice()[i]);
            let p = c.and_then(|c| c.prediction.as_ref());
            let sym = c.and_then(|c| c.symmetry.as_ref());
            let bands = c.and_then(|c| candidates.bands_of(c));
            let t = &h.trials;
            let cells = [
                csv_text(&key),
                csv_text(&h.name),
                csv_text(&h.breed),
                num(Some(h.mass_kg)),
                num(h.height_m),
                num(h.age_years),
                csv_text(h.sex.as_deref().unwrap_or("")),
                h.demo.to_string(),
                p.map(|p| p.source.key()).unwrap_or("").to_string(),
                csv_text(p.map(|p| p.source.in_words()).unwrap_or("")),
                num(p.map(|p| p.load_kg)),
                num(p.map(|p| p.peak_force_n)),
                num(p.map(|p| p.range_n)),
                num(p.map(|p| p.dynamic_load_factor)),
                num(p.map(|p| p.stride_frequency_hz)),
                num(sym.and_then(|s| s.si_max_pct)),
                Soundness::of(sym).key().to_string(),
                bands
                    .map(|b| b.dynamic_load_factor.word())
                    .unwrap_or("")
                    .to_string(),
                bands.map(|b| b.range.word()).unwrap_or("").to_string(),
                bands.map(|b| b.word().word()).unwrap_or("").to_string(),
                t.done.to_string(),
                (t.queued + t.running + t.done + t.failed).to_string(),
            ];
            out.push_str(&cells.join(","));
            out.push('\n');
        }
        match page.next.as_deref().map(uuid::Uuid::parse_str) {
            Some(Ok(next)) => filter.after = Some(next),
            _ => break,
        }
    }
    csv_download("horses.csv", out)
}

/// Up to four horses' predicted back force on one axis: under the 12 kg reference load, or
/// scaled to a rider of `rider_mass_kg` (docs/api.md#compare).
#[utoipa::path(
    get, path = "/api/v1/compare/plot.svg", tag = "predictions",
    params(
        ("horses" = String, Query, pattern = r"[^\s,]", description = "1 to 4 horse ids, separated by commas (or spaces); a repeated id counts once"),
        ("rider_mass_kg" = Option<f64>, Query, minimum = 8, maximum = 250, description = "Scale every profile to a rider of this mass, kg (linear scaling from the prediction's load)"),
    ),
    responses(
        (status = 200, description = "The plot: one line per horse with a prediction (own colour and dash), the load's or rider's weight dashed", content_type = "image/svg+xml", body = String),
        (status = 422, description = "`horses` names no horse, more than 4, or one that is not an id or does not exist; `rider_mass_kg` is not a mass; an unknown query parameter"),
    )
)]
pub async fn find_compare_plot(
    State(state): State<AppState>,
    query: QueryMap,
) -> Result<Response, ApiError> {
    query.only(&["horses", "rider_mass_kg"])?;
    let rider = super::predictions::rider_mass_of(&query)?;
    let compared = service::compare::compare(
        &state.db,
        &state.candidates,
        query.get("horses").unwrap_or(""),
    )
    .await?;
    let body = tokio::task::spawn_blocking(move || {
        let predicted: Vec<_> = compared
            .iter()
            .filter_map(|c| c.prediction.as_ref().map(|p| (c.horse.name.as_str(), &p.prediction)))
            .collect();
        let load_kg = predicted.first().map_or(crate::model::prediction::DEFAULT_LOAD_KG, |p| p.1.load_kg);
        // For a rider, each profile is the prediction's rider profile (linear in the load).
        let scaled: Vec<(String, Vec<f64>)> = predicted
            .iter()
            .map(|(name, p)| {
                let y = match rider.and_then(|m| crate::model::prediction::rider_profile(p, m)) {
                    Some(r) => r.back_force_n,
                    None => p.profile.back_force_n.clone(),
                };
                (name.to_string(), y)
            })
            .collect();
        let lines: Vec<(&str, &[f64], &[f64])> = predicted
            .iter()
            .zip(&scaled)
            .map(|((_, p), (name, y))| (name.as_str(), p.profile.phase_pct.as_slice(), y.as_slice()))
            .collect();
        let (title, subtitle, weight) = match rider {
            Some(m) => (
                format!("Predicted back force for a {m} kg rider"),
                "Each horse's profile scaled to the rider. Assumes the back responds linearly to the load.".to_string(),
                Marks::load_weight(m, "the rider"),
            ),
            None => (
                "Predicted back force, horses compared".to_string(),
                format!("Under the {load_kg} kg reference load of the thesis."),
                Marks::load_weight(load_kg, "the load"),
            ),
        };
        let marks = Marks {
            subtitle: Some(subtitle),
            weight,
            ..Marks::default()
        };
        compare_plot_svg(&lines, &title, &marks)
    })
    .await?;
    Ok(svg(body))
}
