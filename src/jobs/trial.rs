//! The `process_trial` job: one stored upload parsed again and run through the model
//! ([`crate::pipeline::process`]) off the async threads, its result encoded there too and
//! stored in one short transaction with its breed's recompute queued; and, at start, the
//! reprocessing of trials that another model version stored.

use crate::domain::TrialId;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use crate::db::Pool;
use tracing::{error, info, warn};

use super::{db_failure, Failure, Queue};
use crate::db;
use crate::db::jobs::Claimed;
use crate::db::results::Stored;
use crate::db::trials::Work;
use crate::ingest::Format;
use crate::pipeline::field::{analyse_recording, FieldResult};
use crate::pipeline::{process, TrialOptions, TrialResult};

/// Queue a reprocess of every trial whose stored result was made by another model version
/// (its fit, series and metrics would differ now); returns how many were queued. The old
/// result stays readable until the new one replaces it; the trial jobs run before the
/// prediction recompute, and each queues its breed's recompute when it is stored. Stops
/// early, leaving the rest for the next start, when the queue is full.
pub async fn reprocess_stale_trials(db: &Pool, queue: &Queue) -> Result<usize, sqlx::Error> {
    let stale = db::results::stale_trials(db, crate::model::MODEL_VERSION).await?;
    let mut queued = 0;
    for id in &stale {
        match db::trials::requeue(db, id, queue.config.max_attempts, queue.config.queue_limit)
            .await?
        {
            db::trials::Requeued::Queued { .. } => queued += 1,
            db::trials::Requeued::QueueFull => {
                warn!(left = stale.len() - queued, "the queue is full: the remaining stale trials are reprocessed at a later start");
                break;
            }
            db::trials::Requeued::AlreadyActive { .. } | db::trials::Requeued::NotFound => {}
        }
    }
    if queued > 0 {
        info!(
            trials = queued,
            model_version = crate::model::MODEL_VERSION,
            "trials stored by another model version are queued for reprocessing"
        );
        queue.wake();
    }
    Ok(queued)
}

/// Process a trial; `Ok(true)` when the result was stored (with its breed's recompute
/// queued, and the workers woken for it), `Ok(false)` when the worker no longer held the
/// job.
pub(super) async fn process_trial(
    db: &Pool,
    queue: &Queue,
    job: &Claimed,
    trial_id: &TrialId,
) -> Result<bool, Failure> {
    let worker = queue.instance.as_str();
    let work = match db::trials::work(db, trial_id).await {
        Ok(Some(w)) => w,
        Ok(None) => return Ok(false),
        Err(e) => return Err(db_failure("loading the trial", e)),
    };
    // (no progress write here: the claim marked it running; see docs/PERFORMANCE.md)
    let (breed_key, mass_kg) = (
        crate::model::reference::breed_key(&work.breed),
        work.mass_kg,
    );
    let started = Instant::now();
    let computed = queue.compute.run(move || compute(&work)).await;
    queue
        .outcomes
        .compute_us
        .fetch_add(started.elapsed().as_micros() as u64, Ordering::Relaxed);
    let result = match computed {
        Ok(Ok(r)) => r,
        Ok(Err(reason)) => return Err(Failure::Final(reason)),
        Err(join) => {
            error!(error = %join, "processing the trial panicked");
            return Err(Failure::Final(
                "processing this trial hit an internal error (logged); reprocess it after an upgrade".to_string(),
            ));
        }
    };
    // (no progress write before the store either: the store follows within milliseconds)
    // The computation is done: retry a busy write a few times here rather than redo it.
    let mut tries = 0;
    loop {
        let stored = match &result {
            Computed::Lab(r, encoded) => {
                db::results::store(db, job, worker, trial_id, mass_kg, r, encoded, &breed_key).await
            }
            Computed::Field(r) => {
                let version = crate::model::MODEL_VERSION;
                db::imu_results::store(db, job, worker, trial_id, version, r, &breed_key).await
            }
        };
        match stored {
            Ok(Stored::Done { recompute_queued }) => {
                if recompute_queued {
                    queue.wake();
                }
                return Ok(true);
            }
            Ok(Stored::NotHeld) => return Ok(false),
            Err(e) if db::is_transient(&e) && tries < 3 => {
                tries += 1;
                tokio::time::sleep(Duration::from_millis(100 << tries)).await;
            }
            Err(e) => return Err(db_failure("storing the result", e)),
        }
    }
}

/// What processing a stored upload gave: a lab trial's result (with its JSON columns,
/// encoded on the blocking thread too) or a phone recording's.
#[allow(clippy::large_enum_variant)] // one a job, for the milliseconds until it is stored
enum Computed {
    Lab(TrialResult, db::results::Encoded),
    Field(FieldResult),
}

/// Parse the stored upload and run the model (blocking: call off the async threads).
fn compute(work: &Work) -> Result<Computed, String> {
    let format = work.format;
    if format == Format::Imu {
        // The same reading and analysis as the upload's check (service::intake).
        return analyse_recording(&work.raw, &work.metadata_fields)
            .map(|(_, r)| Computed::Field(r))
            .map_err(|e| format!("the recording no longer passes the field analysis: {e}"));
    }
    let options: TrialOptions = serde_json::from_value(work.options.clone())
        .map_err(|e| format!("the trial's stored options are unreadable: {e}"))?;
    let ingest = options.ingest();
    let trial = crate::ingest::parse(format, &work.raw, &work.metadata_fields, &ingest)
        .map_err(|e| format!("the upload no longer passes validation: {e}"))?;
    let mut result =
        process(&trial, &options.process(work.mass_kg, &work.breed)).map_err(|e| e.to_string())?;
    let encoded = db::results::encode(&work.trial_id, &mut result)
        .map_err(|e| format!("the result could not be encoded for storing: {e}"))?;
    Ok(Computed::Lab(result, encoded))
}
