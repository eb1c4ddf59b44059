//! `/jobs/{id}`: a job's progress (live with `progress.js`, else the page reloads itself);
//! once done, the trial's result in brief.

use axum::extract::State;
use axum::response::Response;

use super::trial::sensor_check;
use super::view::{self, item, num};
use super::PageChrome;
use super::{render, OnPage, PagePath, WebError};
use crate::app::AppState;
use crate::domain::{JobId, Status};

/// `/jobs/{id}`: a job's progress; once done, the trial's result in brief.
pub async fn job(
    State(state): State<AppState>,
    PageChrome { chrome, .. }: PageChrome,
    PagePath(id): PagePath<JobId>,
) -> Result<Response, WebError> {
    let j = crate::service::jobs::find(&state.db, &id)
        .await
        .on_page(&chrome)?
        .ok_or_else(|| WebError::not_found("job", &chrome))?;
    let trial = match &j.trial_id {
        Some(t) => crate::service::trials::find(&state.db, t)
            .await
            .on_page(&chrome)?,
        None => None,
    };
    let horse = match &trial {
        Some(t) => crate::service::horses::find(&state.db, &t.horse_id)
            .await
            .on_page(&chrome)?,
        None => None,
    };
    let finished = j.status.is_finished();
    let mut result = Vec::new();
    let mut warnings = Vec::new();
    if j.status == Status::Done {
        if let Some(t) = &trial {
            if let Some(r) = crate::service::trials::result(&state.db, &t.id)
                .await
                .on_page(&chrome)?
            {
                result.push(
                    item(
                        "Peak back force",
                        format!("{} N", num(Some(r.metrics.peak_n), 0)),
                    )
                    .help("peak"),
                );
                result.push(
                    item("Dynamic load factor", num(r.metrics.dynamic_load_factor, 2)).help("dlf"),
                );
                result.push(
                    item(
                        "Stride time",
                        format!("{} s", num(Some(r.stride.time_s), 2)),
                    )
                    .help("stride"),
                );
                if let Some(f) = &r.fit {
                    result.push(
                        item(
                            "Fit to the back sensors",
                            format!("r = {:.3}, RMSE = {:.1} N", f.r, f.rmse_n),
                        )
                        .help("fit"),
                    );
                }
                result.extend(sensor_check(&r));
                warnings = r.warnings.clone();
            }
        }
    }
    Ok(render(&view::JobPage {
        chrome,
        status_words: view::status_words(j.status).to_string(),
        progress: j.progress.clamp(0.0, 1.0),
        progress_pct: format!("{:.0} %", 100.0 * j.progress.clamp(0.0, 1.0)),
        finished,
        attempts: format!("{} of {}", j.attempts, j.max_attempts),
        error: j.error.clone().unwrap_or_default(),
        trial_id: j.trial_id.map(|t| t.to_string()).unwrap_or_default(),
        horse_id: horse.as_ref().map(|h| h.id.to_string()).unwrap_or_default(),
        horse_name: horse.map(|h| h.name).unwrap_or_default(),
        status: j.status,
        id: j.id.to_string(),
        result,
        warnings,
    }))
}
