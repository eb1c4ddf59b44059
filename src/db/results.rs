//! The `trial_results` and `fits` tables: what processing a trial produced, written in one
//! short transaction together with the job's and the trial's `done`.

use crate::db::Pool;
use crate::domain::TrialId;

use super::jobs::Claimed;
use super::{begin_write_derived, now};
use crate::model::fit::FitResult;
use crate::pipeline::{CoefficientSource, ModelKind, TrialResult};

/// A stored result without its series: the `TrialResult` JSON minus `series`.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredSummary {
    pub trial_id: TrialId,
    pub model_version: String,
    pub body_mass_kg: f64,
    pub computed_at: String,
    pub summary: serde_json::Map<String, serde_json::Value>,
}

from_row!(StoredSummary {
    trial_id,
    model_version,
    body_mass_kg,
    computed_at,
    summary: json
});

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

fn model_name(m: ModelKind) -> &'static str {
    match m {
        ModelKind::Full => "full",
        ModelKind::Approximate => "approximate",
    }
}

fn source_name(s: &CoefficientSource) -> &'static str {
    match s {
        CoefficientSource::Fit => "fit",
        CoefficientSource::Given => "given",
        CoefficientSource::ThesisMean { .. } => "thesis_mean",
    }
}

/// Inside a result's write: mark the claimed job and its trial `done` at `at`; `false`
/// (nothing changed) when this worker no longer holds the job (released at shutdown, or
/// the trial was deleted). Lab results and phone recordings' analyses both end so.
pub(super) async fn mark_done(
    tx: &mut super::Tx,
    job: &Claimed,
    worker: &str,
    trial_id: &TrialId,
    at: &str,
) -> Result<bool, sqlx::Error> {
    let held = sqlx::query(
        "UPDATE jobs SET status = 'done', progress = 1, error = NULL, finished_at = $1, heartbeat_at = $1
         WHERE id = $2 AND status = 'running' AND claimed_by = $3",
    )
    .bind(at)
    .bind(job.id)
    .bind(worker)
    .execute(&mut **tx)
    .await?;
    if held.rows_affected() == 0 {
        return Ok(false);
    }
    sqlx::query("UPDATE trials SET status = 'done', error = NULL, updated_at = $1 WHERE id = $2")
        .bind(at)
        .bind(trial_id)
        .execute(&mut **tx)
        .await?;
    Ok(true)
}

/// The JSON columns of a result's row ([`encode`]): `summary` (the result without its
/// series), `series` and `prediction_input`.
#[derive(Debug, Clone, PartialEq)]
pub struct Encoded {
    summary: String,
    series: String,
    prediction_input: String,
}

/// Encode `result`'s JSON columns for [`store`]. A worker calls it on its blocking thread,
/// beside the computation: a result's JSON is about 190 KB, and encoding it on an async
/// thread would hold up the requests that thread serves. The series is taken out of
/// `result` while the summary is encoded, and put back (so the summary's JSON is made
/// without building the series as a JSON tree first).
pub fn encode(trial_id: &TrialId, result: &mut TrialResult) -> Result<Encoded, serde_json::Error> {
    let prediction_input = serde_json::to_string(&result.summary(trial_id.to_string()))?;
    let series = std::mem::take(&mut result.series);
    let summary = serde_json::to_value(&*result);
    result.series = series;
    let mut summary = summary?;
    if let Some(map) = summary.as_object_mut() {
        map.remove("series");
    }
    Ok(Encoded {
        summary: serde_json::to_string(&summary)?,
        series: serde_json::to_string(&result.series)?,
        prediction_input,
    })
}

/// What [`store`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stored {
    /// The result is stored and the job and its trial are `done`. `recompute_queued`: a
    /// recompute of the horse's breed was queued in the same transaction (none was
    /// waiting), so the workers should be woken.
    Done { recompute_queued: bool },
    /// This worker no longer holds the job (released at shutdown, or the trial deleted):
    /// nothing was stored.
    NotHeld,
}

/// Store the result of a claimed job, mark the job and its trial `done`, and queue the
/// recompute of the predictions of `breed_key` (deduplicated:
/// [`super::jobs::enqueue_recompute`]), all in one short transaction (the computation and
/// [`encode`] are over before it begins): one commit per processed trial, and a crash
/// cannot leave a stored result whose breed's predictions nobody recomputes.
#[allow(clippy::too_many_arguments)]
pub async fn store(
    pool: &Pool,
    job: &Claimed,
    worker: &str,
    trial_id: &TrialId,
    body_mass_kg: f64,
    result: &TrialResult,
    encoded: &Encoded,
    breed_key: &str,
) -> Result<Stored, sqlx::Error> {
    let at = now();
    let mut tx = begin_write_derived(pool).await?;
    if !mark_done(&mut tx, job, worker, trial_id, &at).await? {
        tx.rollback().await?;
        return Ok(Stored::NotHeld);
    }
    upsert_result(&mut tx, trial_id, body_mass_kg, result, encoded, &at).await?;
    match &result.fit {
        None => delete_fit(&mut tx, trial_id).await?,
        Some(f) => upsert_fit(&mut tx, trial_id, f, &result.model_version, &at).await?,
    }
    commit_stored(tx, breed_key, &at).await
}

/// Insert or replace a trial's `trial_results` row.
const UPSERT_RESULT: &str = "INSERT INTO trial_results (trial_id, model_version, model, side, body_mass_kg, load_kg, stride_time_s,
            stride_frequency_hz, stride_estimated, hind_phase, fore_top_force_peak_n, hip_force_peak_n, fore_grf_z_peak_n,
            hind_grf_z_peak_n, back_force_peak_n, back_force_min_n, back_force_mean_n, back_force_range_n, dynamic_load_factor,
            back_force_peaks, coefficients_source, fit_r, fit_rmse_n, fit_thesis_acceptance, summary, series, prediction_input,
            computed_at)
         VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17, $18, $19, $20, $21, $22, $23, $24, $25, $26, $27, $28)
         ON CONFLICT (trial_id) DO UPDATE SET
                 model_version = excluded.model_version, model = excluded.model, side = excluded.side,
                 body_mass_kg = excluded.body_mass_kg, load_kg = excluded.load_kg,
                 stride_time_s = excluded.stride_time_s, stride_frequency_hz = excluded.stride_frequency_hz,
                 stride_estimated = excluded.stride_estimated, hind_phase = excluded.hind_phase,
                 fore_top_force_peak_n = excluded.fore_top_force_peak_n,
                 hip_force_peak_n = excluded.hip_force_peak_n,
                 fore_grf_z_peak_n = excluded.fore_grf_z_peak_n,
                 hind_grf_z_peak_n = excluded.hind_grf_z_peak_n,
                 back_force_peak_n = excluded.back_force_peak_n,
                 back_force_min_n = excluded.back_force_min_n,
                 back_force_mean_n = excluded.back_force_mean_n,
                 back_force_range_n = excluded.back_force_range_n,
                 dynamic_load_factor = excluded.dynamic_load_factor,
                 back_force_peaks = excluded.back_force_peaks,
                 coefficients_source = excluded.coefficients_source, fit_r = excluded.fit_r,
                 fit_rmse_n = excluded.fit_rmse_n, fit_thesis_acceptance = excluded.fit_thesis_acceptance,
                 summary = excluded.summary, series = excluded.series,
                 prediction_input = excluded.prediction_input, computed_at = excluded.computed_at";

/// Insert or replace a trial's `fits` row.
const UPSERT_FIT: &str = "INSERT INTO fits (trial_id, ks1, bs1, kh1, bh1, ks2, bs2, kh2, bh2,
                    ks1_se, bs1_se, kh1_se, bh1_se, ks2_se, bs2_se, kh2_se, bh2_se,
                    r, p_value, rmse_n, peak_error_n, sse_n2, peaks_measured, peaks_simulated, thesis_acceptance, at_bound,
                    model_version, created_at)
                 VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17, $18, $19, $20, $21, $22, $23, $24, $25, $26, $27, $28)
                 ON CONFLICT (trial_id) DO UPDATE SET
                         ks1 = excluded.ks1, bs1 = excluded.bs1, kh1 = excluded.kh1, bh1 = excluded.bh1,
                         ks2 = excluded.ks2, bs2 = excluded.bs2, kh2 = excluded.kh2, bh2 = excluded.bh2,
                         ks1_se = excluded.ks1_se, bs1_se = excluded.bs1_se, kh1_se = excluded.kh1_se,
                         bh1_se = excluded.bh1_se, ks2_se = excluded.ks2_se, bs2_se = excluded.bs2_se,
                         kh2_se = excluded.kh2_se, bh2_se = excluded.bh2_se, r = excluded.r,
                         p_value = excluded.p_value, rmse_n = excluded.rmse_n, peak_error_n = excluded.peak_error_n,
                         sse_n2 = excluded.sse_n2, peaks_measured = excluded.peaks_measured,
                         peaks_simulated = excluded.peaks_simulated, thesis_acceptance = excluded.thesis_acceptance,
                         at_bound = excluded.at_bound, model_version = excluded.model_version,
                         created_at = excluded.created_at";

/// Write the trial's result row ([`UPSERT_RESULT`]) in [`store`]'s transaction.
async fn upsert_result(
    tx: &mut super::Tx,
    trial_id: &TrialId,
    body_mass_kg: f64,
    result: &TrialResult,
    encoded: &Encoded,
    at: &str,
) -> Result<(), sqlx::Error> {
    let Encoded {
        summary,
        series,
        prediction_input,
    } = encoded;
    let m = &result.metrics;
    sqlx::query(UPSERT_RESULT)
        .bind(trial_id)
        .bind(&result.model_version)
        .bind(model_name(result.model))
        .bind(result.side)
        .bind(body_mass_kg)
        .bind(result.load_kg)
        .bind(result.stride.time_s)
        .bind(m.stride_frequency_hz)
        .bind(i64::from(result.stride.estimated))
        .bind(result.stride.hind_phase)
        .bind(super::real(result.peaks.fore_top_force_n.and_then(finite)))
        .bind(super::real(result.peaks.hip_force_n.and_then(finite)))
        .bind(result.peaks.fore_grf_z_n)
        .bind(result.peaks.hind_grf_z_n)
        .bind(m.peak_n)
        .bind(m.min_n)
        .bind(m.mean_n)
        .bind(m.range_n)
        .bind(super::real(m.dynamic_load_factor.and_then(finite)))
        .bind(m.peaks as i64)
        .bind(source_name(&result.coefficients_source))
        .bind(super::real(result.fit.as_ref().and_then(|f| finite(f.r))))
        .bind(super::real(
            result.fit.as_ref().and_then(|f| finite(f.rmse_n)),
        ))
        .bind(result.fit.as_ref().map(|f| i64::from(f.thesis_acceptance)))
        .bind(summary)
        .bind(series)
        .bind(prediction_input)
        .bind(at)
        .execute(&mut **tx)
        .await?;
    Ok(())
}

/// Remove the trial's fit in [`store`]'s transaction: its new result has none.
async fn delete_fit(tx: &mut super::Tx, trial_id: &TrialId) -> Result<(), sqlx::Error> {
    sqlx::query("DELETE FROM fits WHERE trial_id = $1")
        .bind(trial_id)
        .execute(&mut **tx)
        .await?;
    Ok(())
}

/// Write the trial's fit row ([`UPSERT_FIT`]) in [`store`]'s transaction.
async fn upsert_fit(
    tx: &mut super::Tx,
    trial_id: &TrialId,
    f: &FitResult,
    model_version: &str,
    at: &str,
) -> Result<(), sqlx::Error> {
    let c = f.coefficients.to_array();
    let se = f.standard_errors.to_array();
    let mut q = sqlx::query(UPSERT_FIT).bind(trial_id);
    for v in c {
        q = q.bind(v);
    }
    for v in se {
        q = q.bind(super::real(finite(v)));
    }
    q.bind(f.r)
        .bind(f.p_value)
        .bind(f.rmse_n)
        .bind(f.peak_error_n)
        .bind(f.sse_n2)
        .bind(f.peaks_measured as i64)
        .bind(f.peaks_simulated as i64)
        .bind(i64::from(f.thesis_acceptance))
        .bind(super::json_text(&f.at_bound)?)
        .bind(model_version)
        .bind(at)
        .execute(&mut **tx)
        .await?;
    Ok(())
}

/// The end of a stored result's transaction, a lab result's or a phone recording's: queue
/// the recompute of `breed_key`'s predictions in it ([`super::jobs::enqueue_recompute_in`])
/// and commit.
pub(super) async fn commit_stored(
    mut tx: super::Tx,
    breed_key: &str,
    at: &str,
) -> Result<Stored, sqlx::Error> {
    let queued = super::jobs::enqueue_recompute_in(&mut tx, &[breed_key], at).await?;
    tx.commit().await?;
    Ok(Stored::Done {
        recompute_queued: queued > 0,
    })
}

/// The processed trials whose stored result was made by a model version other than
/// `model_version` (and that have no job waiting or running), by id: what a start must
/// reprocess after the model changed (version 2's weight anchor changed every number: docs/model.md#model-version).
pub async fn stale_trials(pool: &Pool, model_version: &str) -> Result<Vec<TrialId>, sqlx::Error> {
    // Phone recordings (imu_results) too: their analysis is part of the model version.
    sqlx::query_scalar(
        "SELECT trial_id FROM (
             SELECT r.trial_id FROM trial_results r JOIN trials t ON t.id = r.trial_id
             WHERE r.model_version != $1 AND t.status = 'done'
             UNION ALL
             SELECT r.trial_id FROM imu_results r JOIN trials t ON t.id = r.trial_id
             WHERE r.model_version != $1 AND t.status = 'done'
         ) s
         WHERE NOT EXISTS (SELECT 1 FROM jobs j WHERE j.trial_id = s.trial_id AND j.status IN ('queued', 'running'))
         ORDER BY trial_id",
    )
    .bind(model_version)
    .fetch_all(pool)
    .await
}

/// The stored result of a trial without its series, if it has one.
pub async fn find_summary(
    pool: &Pool,
    trial_id: &TrialId,
) -> Result<Option<StoredSummary>, sqlx::Error> {
    super::optional_row(
        pool,
        "SELECT trial_id, model_version, body_mass_kg, computed_at, summary FROM trial_results WHERE trial_id = $1",
        trial_id,
    )
    .await
}

/// The stored series of a trial (`pipeline::Series` as JSON text), if it has a result.
pub async fn find_series_json(
    pool: &Pool,
    trial_id: &TrialId,
) -> Result<Option<String>, sqlx::Error> {
    sqlx::query_scalar("SELECT series FROM trial_results WHERE trial_id = $1")
        .bind(trial_id)
        .fetch_optional(pool)
        .await
}

/// The whole stored result of a trial, series included, if it has one.
pub async fn find_full(
    pool: &Pool,
    trial_id: &TrialId,
) -> Result<Option<TrialResult>, sqlx::Error> {
    let row: Option<(String, String)> =
        sqlx::query_as("SELECT summary, series FROM trial_results WHERE trial_id = $1")
            .bind(trial_id)
            .fetch_optional(pool)
            .await?;
    let Some((summary, series)) = row else {
        return Ok(None);
    };
    let decode = |e: serde_json::Error| sqlx::Error::Decode(Box::new(e));
    let mut value: serde_json::Value = serde_json::from_str(&summary).map_err(decode)?;
    let series: serde_json::Value = serde_json::from_str(&series).map_err(decode)?;
    if let Some(map) = value.as_object_mut() {
        map.insert("series".to_string(), series);
    }
    serde_json::from_value(value).map(Some).map_err(decode)
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::ingest::{parse_csv, IngestOptions};
    use crate::pipeline::{process, ProcessOptions};
    use crate::synth::{generate, SynthParams};

    fn processed() -> TrialResult {
        let p = SynthParams::new(5, "Quarter Horse", 500.0);
        let csv = generate(&p).expect("valid synth parameters").to_csv();
        let trial = parse_csv(csv.as_bytes(), &BTreeMap::new(), &IngestOptions::default())
            .expect("the synthetic CSV parses");
        process(&trial, &ProcessOptions::new(500.0)).expect("the synthetic trial processes")
    }

    #[test]
    fn encode_gives_the_result_as_json_split_into_summary_and_series_and_leaves_it_whole() {
        let mut result = processed();
        assert!(
            result.fit.is_some(),
            "the synthetic trial has back sensors, so a fit"
        );
        let before = result.clone();
        let id = TrialId::fresh();
        let e = encode(&id, &mut result).expect("encodes");
        // (the series, not the whole result: a coefficient on a bound has a NaN standard
        // error, and NaN is not equal to itself)
        assert_eq!(result.series, before.series, "the series is put back");
        // Independently: the whole result as one JSON tree, split by hand.
        let mut whole = serde_json::to_value(&before).expect("the result serialises");
        let series = whole
            .as_object_mut()
            .and_then(|m| m.remove("series"))
            .expect("a series field");
        // Compared as text: serde_json reads a float back to within an ulp, not exactly.
        let text = |v: &serde_json::Value| serde_json::to_string(v).expect("serialises");
        assert_eq!(e.summary, text(&whole));
        assert!(
            !e.summary.contains("\"series\""),
            "the summary leaves the series out"
        );
        // The series and the prediction input are written as their types serialise
        // (fields in declaration order), which is how the readers take them.
        assert_eq!(
            e.series,
            serde_json::to_string(&before.series).expect("serialises")
        );
        assert!(series.get("back_force_model_n").is_some(), "{series}");
        let input = serde_json::to_string(&before.summary(id.to_string())).expect("serialises");
        assert_eq!(e.prediction_input, input);
    }
}
