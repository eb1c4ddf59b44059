//! Reading a stored trial into the shape the API shows ([`super::types::Trial`]).

use super::types::*;
use crate::app::App;
use crate::domain::{Status, TrialId};
use crate::http::ApiError;
use crate::ingest::Format;
use crate::model::back::BackModel;
use crate::model::fit::FitResult;
use crate::service::trials;

/// A stored JSON value of trial `id` (`what`: the column or the key) as its type; one
/// that does not read is a 500 naming it (the worker wrote it with the same types).
fn stored<T: serde::de::DeserializeOwned>(
    id: &TrialId,
    what: &str,
    v: serde_json::Value,
) -> Result<T, ApiError> {
    serde_json::from_value(v).map_err(|e| {
        ApiError::internal(format!(
            "the stored `{what}` of trial {id} is unreadable: {e}"
        ))
    })
}

/// A trial as the API shows it.
pub(super) async fn trial_view(app: &App, id: &TrialId) -> Result<Trial, ApiError> {
    let t = stored_trial(app, id).await?;
    let format = t.format;
    // A phone recording has no lab result to look for.
    let stored_result = if format == Format::Imu {
        None
    } else {
        crate::service::trials::summary(&app.db, id).await?
    };
    let (mut stride, mut results, mut fit, mut model_version) = (None, None, None, None);
    if let Some(s) = stored_result {
        let mut m = s.summary;
        let mut take = |k: &str| m.remove(k).unwrap_or(serde_json::Value::Null);
        stride = Some(stored(id, "stride", take("stride"))?);
        // The series carry the fitted back force (`back_force_model_n`).
        fit = stored::<Option<FitResult>>(id, "fit", take("fit"))?.map(|mut f| {
            f.back_force_n.clear();
            f
        });
        results = Some(TrialResults {
            model: stored(id, "model", take("model"))?,
            side: stored(id, "side", take("side"))?,
            body_mass_kg: s.body_mass_kg,
            load_kg: stored(id, "load_kg", take("load_kg"))?,
            // Results stored before the field existed are the thesis's.
            back_model: stored::<Option<BackModel>>(id, "back_model", take("back_model"))?
                .unwrap_or(BackModel::Thesis),
            sensor_gain: stored(id, "sensor_gain", take("sensor_gain"))?,
            peaks: stored(id, "peaks", take("peaks"))?,
            metrics: stored(id, "metrics", take("metrics"))?,
            coefficients: stored(id, "coefficients", take("coefficients"))?,
            coefficients_source: stored(id, "coefficients_source", take("coefficients_source"))?,
            segments: stored(id, "segments", take("segments"))?,
            ignored_columns: stored::<Option<_>>(id, "ignored_columns", take("ignored_columns"))?
                .unwrap_or_default(),
            warnings: stored::<Option<_>>(id, "warnings", take("warnings"))?.unwrap_or_default(),
            computed_at: s.computed_at,
        });
        model_version = Some(s.model_version);
    }
    let links = TrialLinks {
        self_: trial_location(&t.id),
        horse: crate::api::horses::horse_location(&t.horse_id),
        raw: format!("{}/raw", trial_location(&t.id)),
        series: format!("{}/series", trial_location(&t.id)),
        plot: format!("{}/plot.svg", trial_location(&t.id)),
        job: t.job_id.as_ref().map(crate::api::jobs::job_location),
    };
    let (metadata, phone) = if format == Format::Imu {
        let field = crate::service::trials::field_result(&app.db, id).await?;
        if let Some(f) = &field {
            model_version = Some(f.model_version.clone());
        }
        let phone = PhoneRecording {
            metadata: stored(id, "metadata", t.metadata)?,
            computed_at: field.as_ref().map(|f| f.computed_at.clone()),
            result: field.map(|f| f.result),
        };
        (None, Some(phone))
    } else {
        (Some(stored(id, "metadata", t.metadata)?), None)
    };
    let options = stored(id, "options", t.options)?;
    Ok(Trial {
        status: t.status,
        id: t.id,
        horse_id: t.horse_id,
        error: t.error,
        file_name: t.file_name,
        content_type: t.content_type,
        format,
        size_bytes: t.size_bytes,
        sha256: t.sha256,
        metadata,
        phone,
        metadata_fields: t.metadata_fields,
        options,
        excluded: t.excluded,
        recorded_at: t.recorded_at,
        side: t.side,
        sample_rate_hz: t.sample_rate_hz,
        row_count: t.row_count,
        warnings: t.warnings,
        created_at: t.created_at,
        updated_at: t.updated_at,
        job_id: t.job_id,
        model_version,
        stride,
        results,
        fit,
        links,
    })
}

/// 409 for a trial that has no results (yet, or because it failed).
pub(super) async fn not_processed(app: &App, id: &TrialId) -> ApiError {
    match crate::service::trials::find(&app.db, id).await {
        Ok(Some(t)) if t.status == Status::Failed => ApiError::conflict(format!(
            "trial `{id}` failed and has no results: {}",
            t.error.unwrap_or_default()
        )),
        Ok(Some(t)) => ApiError::conflict(format!(
            "trial `{id}` is `{}`: its results appear when its status is `done` (see /api/v1/trials/{id})",
            t.status
        )),
        Ok(None) => no_trial(id),
        Err(e) => e.into(),
    }
}

/// The stored trial, or a 404.
pub(super) async fn stored_trial(app: &App, id: &TrialId) -> Result<trials::Trial, ApiError> {
    trials::find(&app.db, id).await?.ok_or_else(|| no_trial(id))
}

/// 404 for a trial id that names no trial.
pub(crate) fn no_trial(id: &TrialId) -> ApiError {
    ApiError::not_found(format!("there is no trial `{id}`"))
}

/// The answer [`no_trial`], as the operations on a trial's id document it.
#[derive(utoipa::IntoResponses)]
#[response(status = 404, description = "No such trial")]
pub struct NoSuchTrial;
