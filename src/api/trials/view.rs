//! Reading a stored trial into the shape the API shows ([`super::types::Trial`]).

use super::types::*;
use crate::app::App;
use crate::db;
use crate::http::ApiError;

/// A trial as the API shows it.
pub(super) async fn trial_view(app: &App, id: &str) -> Result<Trial, ApiError> {
    let t = db::trials::find(&app.db, id)
        .await?
        .ok_or_else(|| no_trial(id))?;
    let stored = db::results::find_summary(&app.db, id).await?;
    let (mut stride, mut results, mut fit, mut model_version) = (None, None, None, None);
    if let Some(s) = stored {
        let mut m = s.summary;
        let mut take = |k: &str| m.remove(k).unwrap_or(serde_json::Value::Null);
        stride = Some(take("stride"));
        fit = match take("fit") {
            serde_json::Value::Null => None,
            mut f => {
                // The series carry the fitted back force (`back_force_model_n`).
                if let Some(o) = f.as_object_mut() {
                    o.remove("back_force_n");
                }
                Some(f)
            }
        };
        let strings =
            |v: serde_json::Value| -> Vec<String> { serde_json::from_value(v).unwrap_or_default() };
        results = Some(TrialResults {
            model: take("model"),
            side: take("side").as_str().unwrap_or_default().to_string(),
            body_mass_kg: s.body_mass_kg,
            load_kg: take("load_kg").as_f64().unwrap_or(f64::NAN),
            back_model: match take("back_model") {
                serde_json::Value::Null => serde_json::json!("thesis"),
                v => v,
            },
            sensor_gain: take("sensor_gain").as_f64(),
            peaks: take("peaks"),
            metrics: take("metrics"),
            coefficients: take("coefficients"),
            coefficients_source: take("coefficients_source"),
            segments: take("segments"),
            ignored_columns: strings(take("ignored_columns")),
            warnings: strings(take("warnings")),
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
        job: t.job_id.as_ref().map(|j| crate::api::jobs::job_location(j)),
    };
    Ok(Trial {
        status: TrialStatus::parse(&t.status),
        id: t.id,
        horse_id: t.horse_id,
        error: t.error,
        file_name: t.file_name,
        content_type: t.content_type,
        format: t.format,
        size_bytes: t.size_bytes,
        sha256: t.sha256,
        metadata: t.metadata,
        metadata_fields: t.metadata_fields,
        options: t.options,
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
pub(super) async fn not_processed(app: &App, id: &str) -> ApiError {
    match db::trials::find(&app.db, id).await {
        Ok(Some(t)) if t.status == "failed" => ApiError::conflict(format!(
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


/// 404 for a trial id that names no trial.
pub(crate) fn no_trial(id: &str) -> ApiError {
    ApiError::not_found(format!("there is no trial `{id}`"))
}
