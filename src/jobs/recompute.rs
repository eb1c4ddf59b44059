//! The `recompute_predictions` job: after a horse or its trials changed, the predictions
//! of the horses concerned and every breed model, computed off the async threads and
//! stored in chunks; deduplicated per breed, and at start queued once when the stored
//! predictions may be stale.

use std::sync::atomic::Ordering;

use crate::db::Pool;
use tracing::{info, warn};

use super::trial::reprocess_stale_trials;
use super::{db_failure, Failure, Queue};
use crate::db;
use crate::db::jobs::Claimed;

/// Called when a horse's record or trials changed outside the worker (a horse added,
/// edited or deleted, a trial deleted or left out), with the breed keys concerned (the old
/// and the new one when the breed changed): queue a recompute of each breed's predictions
/// ([`JobKind::RecomputePredictions`](crate::domain::JobKind::RecomputePredictions), deduplicated per breed) and wake a worker. A failure is
/// logged; the next change, or the next start, queues it again. (A processed trial queues
/// its breed's recompute in the transaction that stores it: `db::results::store`.)
pub async fn on_horse_changed(db: &Pool, queue: &Queue, breed_keys: &[String]) {
    match db::jobs::enqueue_recompute(db, breed_keys).await {
        Ok(n) if n > 0 => queue.wake(),
        Ok(_) => {}
        Err(e) => {
            warn!(breeds = ?breed_keys, error = %e, "could not queue the prediction recompute; the next change or start retries it")
        }
    }
}

/// At start: reprocess every trial whose stored result another model version made
/// ([`reprocess_stale_trials`]), and queue one recompute of every horse
/// ([`db::jobs::RECOMPUTE_ALL`]) when the stored predictions may be stale (made by another
/// model version, missing breed models, or a horse without a prediction while processed
/// trials exist). A recompute a stopped process left running is re-queued with the other
/// running jobs, so it needs no help. `true` when anything was stale.
pub async fn recompute_if_stale(db: &Pool, queue: &Queue) -> Result<bool, sqlx::Error> {
    let trials = reprocess_stale_trials(db, queue).await?;
    if !db::predictions::stale(db, crate::model::MODEL_VERSION).await? {
        return Ok(trials > 0);
    }
    let n = db::jobs::enqueue_recompute(db, &[db::jobs::RECOMPUTE_ALL.to_string()]).await?;
    if n > 0 {
        queue.wake();
    }
    Ok(true)
}

/// Which horses a recompute for `breed_keys` re-predicts: the breeds' own horses (every
/// horse when they include [`db::jobs::RECOMPUTE_ALL`]), and every horse whose prediction
/// draws on the whole population (its breed has no fitted horse, so it uses the
/// all-horses model, or it has no trial with joint forces and its breed has none, so its
/// template is every horse's trials). Those change whenever any breed does.
pub fn recompute_scope(
    breed_keys: &[String],
    population: &[crate::model::prediction::HorseData],
    models: &[crate::model::prediction::BreedModel],
) -> Vec<usize> {
    use crate::model::prediction::BreedModelSource;
    use crate::model::reference::breed_key as key_of;
    let every = breed_keys.iter().any(|k| k == db::jobs::RECOMPUTE_ALL);
    let breeds_with_jrfs: std::collections::HashSet<String> = population
        .iter()
        .filter(|h| h.trials.iter().any(|t| t.jrfs().is_some()))
        .map(|h| key_of(&h.breed))
        .collect();
    let global_model: std::collections::HashSet<&str> = models
        .iter()
        .filter(|m| m.source != BreedModelSource::Breed)
        .map(|m| m.breed_key.as_str())
        .collect();
    population
        .iter()
        .enumerate()
        .filter(|(_, h)| {
            let key = key_of(&h.breed);
            every
                || breed_keys.contains(&key)
                || (h.fitted_coefficients().is_none() && global_model.contains(key.as_str()))
                || (!breeds_with_jrfs.contains(&key))
        })
        .map(|(i, _)| i)
        .collect()
}

/// Horses whose predictions a recompute writes per transaction: memory stays bounded by
/// this many encoded predictions (about 25 kB each), and other writers (uploads) wait for
/// one chunk at most, not for the whole recompute.
pub const RECOMPUTE_CHUNK: usize = 256;

/// One chunk of a recompute, ready to store.
struct RecomputeChunk {
    scope: Vec<String>,
    rows: Vec<db::predictions::EncodedPrediction>,
    /// Every breed model, with the first chunk.
    models: Option<Vec<crate::model::prediction::BreedModel>>,
}

/// Recompute the predictions and symmetry of the horses [`recompute_scope`] names for
/// `breed_keys`, and every breed model, and store them. Returns how many horses were in
/// scope.
///
/// The population is read once, then computed on a blocking thread that hands over
/// [`RECOMPUTE_CHUNK`] horses at a time; each chunk is stored in its own short
/// transaction (the breed models with the first). So while a recompute runs, a reader can
/// see some horses predicted from the new population and some still from the one before,
/// each prediction complete in itself; when it ends, all are current. A recompute that
/// stops half-way (an error, a killed process) leaves its job to be run again, which
/// writes everything anew.
pub async fn recompute_breeds(db: &Pool, breed_keys: &[String]) -> anyhow::Result<usize> {
    // One recompute at a time in this process: a read made before another worker's write
    // must not overwrite what that worker stored after reading more.
    static RECOMPUTE: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());
    let _serial = RECOMPUTE.lock().await;
    // One read; results stored before the prediction-input column get theirs written, so
    // that later reads (matching's candidates among them) are cheap.
    let (population, derived) = db::predictions::population_to_fill(db).await?;
    db::predictions::store_inputs(db, &derived).await?;
    let keys = breed_keys.to_vec();
    // Room for one chunk ahead: the next is computed while the last is written.
    let (send, mut chunks) = tokio::sync::mpsc::channel::<anyhow::Result<RecomputeChunk>>(1);
    let compute = tokio::task::spawn_blocking(move || {
        use crate::model::prediction::{breed_models, predict_with, symmetry, Templates};
        let models = breed_models(&population);
        let scope = recompute_scope(&keys, &population, &models);
        let templates = Templates::new(&population);
        let parts: Vec<&[usize]> = if scope.is_empty() {
            vec![&[]]
        } else {
            scope.chunks(RECOMPUTE_CHUNK).collect()
        };
        for (n, part) in parts.into_iter().enumerate() {
            let rows = part
                .iter()
                .filter_map(|&i| {
                    let h = &population[i];
                    let prediction = predict_with(h, &models, &templates, None)?;
                    let stored = db::predictions::StoredPrediction {
                        prediction,
                        symmetry: symmetry(h),
                    };
                    Some(
                        stored
                            .encode(&h.id.parse().ok()?)
                            .map_err(anyhow::Error::from),
                    )
                })
                .collect::<anyhow::Result<Vec<_>>>();
            let chunk = rows.map(|rows| RecomputeChunk {
                scope: part.iter().map(|&i| population[i].id.clone()).collect(),
                rows,
                models: (n == 0).then(|| models.clone()),
            });
            if send.blocking_send(chunk).is_err() {
                return; // the writer stopped (a failed write): nothing more to compute
            }
        }
    });
    let mut horses = 0;
    while let Some(chunk) = chunks.recv().await {
        let chunk = chunk?;
        db::predictions::replace_for(db, &chunk.scope, &chunk.rows, chunk.models.as_deref())
            .await?;
        horses += chunk.scope.len();
    }
    compute.await?;
    Ok(horses)
}

/// Run a [`JobKind::RecomputePredictions`](crate::domain::JobKind::RecomputePredictions) job, together with every other recompute waiting now
/// (one read of the population covers them all), then mark them done.
/// `Ok(true)` when recorded, `Ok(false)` when the worker no longer held it.
pub(super) async fn recompute_job(
    db: &Pool,
    queue: &Queue,
    job: &Claimed,
) -> Result<bool, Failure> {
    let Some(key) = job.subject.clone() else {
        return Err(Failure::Final(
            "a recompute job without a breed (its `subject`)".to_string(),
        ));
    };
    let waiting = db::jobs::queued_recomputes(db)
        .await
        .map_err(|e| db_failure("reading the queued recomputes", e))?;
    let mut keys = vec![key.clone()];
    keys.extend(waiting.iter().filter_map(|w| w.subject.clone()));
    keys.sort();
    keys.dedup();
    match recompute_breeds(db, &keys).await {
        Ok(n) => info!(breed_keys = ?keys, horses = n, "predictions recomputed"),
        Err(e) => {
            return match e.downcast::<sqlx::Error>() {
                Ok(e) => Err(db_failure("recomputing predictions", e)),
                Err(e) => Err(Failure::Transient(format!(
                    "recomputing predictions: {e:#}"
                ))),
            }
        }
    }
    match db::jobs::finish_covered(db, &waiting, &queue.instance).await {
        Ok(n) => {
            queue
                .recompute_outcomes
                .done
                .fetch_add(n, Ordering::Relaxed);
        }
        Err(e) => warn!(error = %e, "could not mark the covered recomputes done; they run again"),
    }
    db::jobs::finish(db, job, &queue.instance)
        .await
        .map_err(|e| db_failure("recording the recompute", e))
}
