//! Predictions, breed models and horse–rider matching (docs/api.md#predictions, #breeds,
//! "Matching"): read the predictions the workers stored (the recompute jobs:
//! [`crate::jobs::recompute_breeds`]) and run the pure model on them.

use axum::extract::State;
use axum::response::Response;
use axum::Json;

use super::answer::{json_text, svg};
use super::horses::stored_horse;
use super::schemas::JsonBodyRefused;
use crate::app::AppState;
use crate::domain::{HorseId, TrialId};
use crate::http::extract::{ApiJson, IdPath, QueryMap};
use crate::http::ApiError;
use crate::model::prediction::{rider_profile, BreedModel, Prediction, RiderProfile};
use crate::plot::{parse_y_max, profile_plot_svg, Marks};
use crate::requests::matching::{run_match, MatchRequest, MatchResponse};
use crate::service::{matching, ServiceError};

/// The stored prediction of a horse, or a 404 saying why there is none.
async fn stored(state: &AppState, id: &HorseId) -> Result<(String, Prediction), ApiError> {
    let horse = stored_horse(state, id).await?;
    match crate::service::predictions::find(&state.db, id).await? {
        Some(p) => Ok((horse.name, p.prediction)),
        None => Err(ApiError::not_found(format!(
            "horse `{id}` has no prediction yet: nothing can be predicted until a trial with joint forces \
             (a processed trial with markers) exists for it, its breed or any horse; {} of its trials are queued or running",
            horse.trials.queued + horse.trials.running
        ))),
    }
}

/// When the hind hoof strikes in a prediction's stride, % (the fore hoof strikes at 0 %):
/// the circular mean of the hind phase of the trials it rests on (at most the first 50),
/// `None` when none of them has a stored result.
async fn hind_strike_pct(state: &AppState, trials: &[String]) -> Result<Option<f64>, ApiError> {
    let (mut sin, mut cos, mut n) = (0.0, 0.0, 0usize);
    // The model names its trials by their ids' text; a name that is no id names no result.
    for id in trials
        .iter()
        .take(50)
        .filter_map(|t| t.parse::<TrialId>().ok())
    {
        let Some(stored) = crate::service::trials::summary(&state.db, &id).await? else {
            continue;
        };
        let phase = stored
            .summary
            .get("stride")
            .and_then(|s| s.get("hind_phase"))
            .and_then(|p| p.as_f64())
            .filter(|p| p.is_finite());
        if let Some(p) = phase {
            let a = std::f64::consts::TAU * p;
            sin += a.sin();
            cos += a.cos();
            n += 1;
        }
    }
    Ok((n > 0).then(|| 100.0 * (sin.atan2(cos) / std::f64::consts::TAU).rem_euclid(1.0)))
}

/// The least and the most a rider may weigh in `rider_mass_kg`, kg: a rider's hard range
/// (docs/plausible-input.md), as for a rider's record and a match.
pub const MIN_RIDER_MASS_KG: f64 = crate::domain::plausible::RIDER_MASS_KG.hard.0;
pub const MAX_RIDER_MASS_KG: f64 = crate::domain::plausible::RIDER_MASS_KG.hard.1;

/// `rider_mass_kg` of the query, when given: a positive number of kilograms.
fn rider_mass(query: &QueryMap) -> Result<Option<f64>, ApiError> {
    query.only(&["rider_mass_kg"])?;
    rider_mass_of(query)
}

/// `rider_mass_kg` of a query whose other keys were checked.
pub(crate) fn rider_mass_of(query: &QueryMap) -> Result<Option<f64>, ApiError> {
    let Some(v) = query.given("rider_mass_kg") else {
        return Ok(None);
    };
    match v.parse::<f64>() {
        Ok(m) if (MIN_RIDER_MASS_KG..=MAX_RIDER_MASS_KG).contains(&m) => Ok(Some(m)),
        _ => Err(ApiError::field(
            "rider_mass_kg",
            format!("`{v}` is not a rider's mass: give kilograms, from {MIN_RIDER_MASS_KG} to {MAX_RIDER_MASS_KG}"),
        )),
    }
}

/// `y_max` of a query whose other keys were checked: the top of a plot's force axis, N.
pub(crate) fn y_max_of(query: &QueryMap) -> Result<Option<f64>, ApiError> {
    query
        .get("y_max")
        .map(|v| parse_y_max(v).map_err(|m| ApiError::field("y_max", m)))
        .transpose()
}

/// A prediction and, when a rider's mass was asked for, its profile for that rider.
#[derive(Debug, serde::Serialize, utoipa::ToSchema)]
pub struct PredictionAnswer {
    #[serde(flatten)]
    pub prediction: Prediction,
    /// The profile and its peak and range for `rider_mass_kg` (docs/model.md#rider-scaling: the forces
    /// scale linearly with the load; `assumption` says so).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rider_profile: Option<RiderProfile>,
}

/// A horse's predicted back force (docs/model.md#predictions), and with `rider_mass_kg` its profile for
/// that rider (§9).
#[utoipa::path(
    get, path = "/api/v1/horses/{id}/prediction", tag = "predictions",
    params(
        ("id" = String, Path, description = "Horse id"),
        ("rider_mass_kg" = Option<f64>, Query, minimum = 8, maximum = 250, description = "A rider's mass, kg (8 ≤ m ≤ 250): adds `rider_profile`, the profile scaled linearly from the prediction's load to this rider"),
    ),
    responses(
        (status = 200, description = "The prediction: source, coefficients, 101-point profile, metrics, load, uncertainty, provenance; with `rider_mass_kg`, also `rider_profile`", body = PredictionAnswer),
        (status = 404, description = "No such horse, or nothing can be predicted yet (the reason says which)"),
        (status = 422, description = "`rider_mass_kg` is not a mass, or an unknown query parameter"),
    )
)]
pub async fn find_prediction(
    State(state): State<AppState>,
    IdPath(id): IdPath<HorseId>,
    query: QueryMap,
) -> Result<Json<PredictionAnswer>, ApiError> {
    let rider = rider_mass(&query)?;
    let prediction = stored(&state, &id).await?.1;
    let rider_profile = rider.and_then(|m| rider_profile(&prediction, m));
    Ok(Json(PredictionAnswer {
        prediction,
        rider_profile,
    }))
}

/// A labelled SVG plot of a horse's predicted back force, with its uncertainty band.
#[utoipa::path(
    get, path = "/api/v1/horses/{id}/prediction/plot.svg", tag = "predictions",
    params(
        ("id" = String, Path, description = "Horse id"),
        ("rider_mass_kg" = Option<f64>, Query, minimum = 8, maximum = 250, description = "Plot the profile for a rider of this mass, kg (8 ≤ m ≤ 250; linear scaling from the prediction's load)"),
        ("y_max" = Option<f64>, Query, exclusive_minimum = 0, maximum = 100000, description = "The top of the force axis, N (its bottom is then 0), so that several horses' plots share one axis: a number above 0 and at most 100000. Default: fitted to the data"),
    ),
    responses(
        (status = 200, description = "The plot: force against % of the stride from the fore hoof's strike, a dashed line at the load's (or rider's) weight, and the hind hoof's strike marked", content_type = "image/svg+xml", body = String),
        (status = 422, description = "`rider_mass_kg` is not a mass, or `y_max` is not a positive number of newtons (at most 100000)"),
        (status = 404, description = "No such horse, or no prediction yet"),
    )
)]
pub async fn find_prediction_plot(
    State(state): State<AppState>,
    IdPath(id): IdPath<HorseId>,
    query: QueryMap,
) -> Result<Response, ApiError> {
    query.only(&["rider_mass_kg", "y_max"])?;
    let rider = rider_mass_of(&query)?;
    let y_max_n = y_max_of(&query)?;
    let (name, p) = stored(&state, &id).await?;
    let hind_strike_pct = hind_strike_pct(&state, &p.from_trials).await?;
    let body = tokio::task::spawn_blocking(move || {
        let source = p.source.in_words();
        // For a rider, the profile and its band scale by the same factor (linear in the load).
        let (scale, title, subtitle, weight) = match rider {
            Some(m) => (
                m / p.load_kg,
                format!("Predicted back force of {name} for a {m} kg rider"),
                format!("{source}. Assumes the back responds linearly to the load."),
                Marks::load_weight(m, "the rider"),
            ),
            None => (
                1.0,
                format!("Predicted back force of {name}"),
                format!("Under the {} kg reference load. {source}.", p.load_kg),
                Marks::load_weight(p.load_kg, "the load"),
            ),
        };
        let scaled = |v: &[f64]| v.iter().map(|x| x * scale).collect::<Vec<f64>>();
        let band = p
            .uncertainty
            .band
            .as_ref()
            .map(|b| (scaled(&b.lower_n), scaled(&b.upper_n)));
        // A profile measured with a phone starts at its lowest force: no hoof events.
        let phone = p.source == crate::model::prediction::PredictionSource::MeasuredImu;
        let marks = Marks {
            subtitle: Some(subtitle),
            weight,
            hind_strike_pct: hind_strike_pct.filter(|_| !phone),
            y_max_n,
            no_hoof_events: phone,
        };
        profile_plot_svg(
            &p.profile.phase_pct,
            &scaled(&p.profile.back_force_n),
            band.as_ref().map(|(l, u)| (l.as_slice(), u.as_slice())),
            &title,
            &marks,
        )
    })
    .await?;
    Ok(svg(body))
}

/// The breed models of the stored population.
#[utoipa::path(
    get, path = "/api/v1/breeds", tag = "predictions",
    responses(
        (status = 200, description = "Per breed: horse and fitted-horse counts, κ springs (k = κ·M), damper means, spreads, and the horses they came from", body = Vec<BreedModel>),
    )
)]
pub async fn list_breeds(State(state): State<AppState>) -> Result<Json<Vec<BreedModel>>, ApiError> {
    Ok(Json(matching::breed_models(&state.db).await?))
}

/// Rank the stored horses for a rider (docs/api.md#matching).
#[utoipa::path(
    post, path = "/api/v1/matches", tag = "predictions",
    request_body = MatchRequest,
    responses(
        (status = 200, description = "Ranked horses, best first; the excluded horses counted per rule and the first excluded_limit listed with their reasons; the nearest horses when none passes; the herd bands", body = MatchResponse),
        (status = 422, description = "A field is missing or wrong (`errors` names it)"),
        JsonBodyRefused,
    )
)]
pub async fn create_match(
    State(state): State<AppState>,
    ApiJson(req): ApiJson<MatchRequest>,
) -> Result<Response, ApiError> {
    // Ranked and written to JSON off the async threads: an answer that lists thousands of
    // excluded horses takes a few milliseconds to write.
    let body = matching::with_candidates(&state, move |candidates| {
        let response = run_match(&req, candidates)?;
        let mut body = Vec::with_capacity(
            1024 + 900 * response.items.len() + 160 * response.excluded.horses.len(),
        );
        serde_json::to_writer(&mut body, &response)
            .map_err(|e| ServiceError::Internal(format!("writing the match answer: {e}")))?;
        Ok(body)
    })
    .await?;
    Ok(json_text(body))
}
