//! Trial intake (docs/api.md#trials): an upload is checked at once (nothing is stored when
//! it is rejected), stored as received with the job that will process it in one
//! transaction, and a worker is woken. The API's upload, the web form, and the demo loader
//! all come through [`accept`]; the worker parses the stored bytes again with the same
//! [`crate::ingest::parse`].

use crate::domain::{JobId, TrialId};
use std::collections::BTreeMap;

use crate::db::Pool;

use super::ServiceError;
use crate::db;
use crate::db::trials::{NewTrial, Stored};
use crate::ingest::{Format, MAX_UPLOAD_BYTES};
use crate::jobs::Queue;
use crate::pipeline::TrialOptions;
use crate::pipeline::{precheck, ProcessError};
use crate::problem::Problem;

/// The seconds a client is told to wait when the queue is full.
pub const QUEUE_FULL_RETRY_AFTER_S: u64 = 30;

/// An upload, as read from a request, a form or the demo set.
#[derive(Debug, Clone)]
pub struct Upload {
    pub bytes: bytes::Bytes,
    pub format: Format,
    pub file_name: Option<String>,
    /// Metadata fields (query parameters and form fields, the form's winning).
    pub fields: BTreeMap<String, String>,
    pub options: TrialOptions,
}

/// What accepting an upload did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Accepted {
    /// Stored, with its job queued.
    Created {
        trial_id: TrialId,
        job_id: JobId,
        warnings: Vec<String>,
    },
    /// These bytes were already uploaded for this horse: the existing trial.
    Duplicate { trial_id: TrialId },
}

/// The queue holds as many jobs as it may: nothing was stored.
pub fn queue_full() -> ServiceError {
    ServiceError::Busy {
        detail: "the processing queue is full; nothing was stored: send the upload again later"
            .to_string(),
        retry_after_s: QUEUE_FULL_RETRY_AFTER_S,
    }
}

/// A problem from a model refusal message: messages that begin with a column name
/// (`grf_z_n: …`) name it.
fn process_problem(message: &str) -> Problem {
    let column = message.split_once(": ").map(|(head, _)| head).filter(|h| {
        !h.is_empty()
            && h.len() <= 40
            && h.bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_')
    });
    Problem {
        field: column.is_none().then(|| "file".to_string()),
        column: column.map(str::to_string),
        line: None,
        message: message.to_string(),
    }
}

/// What the check of an upload found.
struct Checked {
    metadata: serde_json::Value,
    side: Option<crate::ingest::Side>,
    sample_rate_hz: f64,
    row_count: i64,
    warnings: Vec<String>,
}

/// The lower-case hex SHA-256 of the bytes (the duplicate check's key).
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    let digest = Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// Read and analyse a phone recording in full (docs/model.md#field-measurement): every
/// reason it would give no profile is a 422 now, and nothing is stored.
fn check_recording(upload: &Upload) -> Result<Checked, ServiceError> {
    let (metadata, r) = crate::pipeline::field::analyse_recording(&upload.bytes, &upload.fields)
        .map_err(crate::problem::InvalidInput::from)?;
    let mut warnings = r.profile.warnings.clone();
    if r.duration_s < 60.0 {
        warnings.push(format!(
            "the recording is {:.0} s long: a minute or more of steady walking gives a steadier profile",
            r.duration_s
        ));
    }
    Ok(Checked {
        metadata: serde_json::to_value(&metadata)
            .map_err(|e| ServiceError::Internal(format!("the metadata as JSON: {e}")))?,
        // A phone sees the whole back, no side.
        side: None,
        sample_rate_hz: r.sample_rate_hz,
        row_count: r.samples as i64,
        warnings,
    })
}

/// Parse and pre-check an upload (blocking: a 64 MiB CSV takes a while).
fn check(upload: &Upload, mass_kg: f64, breed: &str) -> Result<Checked, ServiceError> {
    if upload.format == Format::Imu {
        return check_recording(upload);
    }
    let ingest = upload.options.ingest();
    let trial = crate::ingest::parse(upload.format, &upload.bytes, &upload.fields, &ingest)?;
    let mut warnings = trial.warnings.clone();
    match precheck(&trial, &upload.options.process(mass_kg, breed)) {
        Ok(w) => warnings = w,
        // Stored, and refused with this reason when processed (docs/trial-format.md#metadata:
        // "another gait is stored and refused for modelling with a clear reason").
        Err(ProcessError::Refused(reason)) => {
            warnings.push(format!("the model will refuse this trial: {reason}"))
        }
        Err(ProcessError::Unusable(reason)) => {
            return Err(ServiceError::Invalid {
                detail: Some(format!("the trial cannot be processed: {reason}")),
                problems: vec![process_problem(&reason)],
            })
        }
    }
    Ok(Checked {
        metadata: serde_json::to_value(&trial.metadata)
            .map_err(|e| ServiceError::Internal(format!("the metadata as JSON: {e}")))?,
        side: Some(trial.metadata.side),
        sample_rate_hz: trial.sample_rate_hz,
        row_count: trial.len() as i64,
        warnings,
    })
}

/// Accept an upload for `horse` (looked up by the caller, who answers 404 before reading
/// a body): refuse it with the reason, or store it as received with its job and wake a
/// worker. The same bytes uploaded again for the same horse answer the existing trial.
pub async fn accept(
    db: &Pool,
    queue: &Queue,
    horse: &db::horses::Horse,
    upload: Upload,
) -> Result<Accepted, ServiceError> {
    if upload.bytes.len() > MAX_UPLOAD_BYTES {
        return Err(ServiceError::TooLarge(format!(
            "the trial file is {} bytes; at most {MAX_UPLOAD_BYTES} ({} MiB) are accepted: split the recording into trials",
            upload.bytes.len(),
            MAX_UPLOAD_BYTES >> 20
        )));
    }
    if upload.bytes.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(ServiceError::field(
            "file",
            "the upload is empty: send a trial file (docs/trial-format.md)",
        ));
    }
    // Hashed once, off the async threads (a 64 MiB body takes ~200 ms).
    let upload = std::sync::Arc::new(upload);
    let sha256 = {
        let upload = upload.clone();
        tokio::task::spawn_blocking(move || sha256_hex(&upload.bytes)).await?
    };
    if let Some(existing) = db::trials::find_by_hash(db, &horse.id, &sha256).await? {
        return Ok(Accepted::Duplicate { trial_id: existing });
    }
    if db::jobs::queue_depth(db).await? >= queue.config.queue_limit as i64 {
        return Err(queue_full());
    }
    let checked = {
        let (upload, mass_kg, breed) = (upload.clone(), horse.mass_kg, horse.breed.clone());
        tokio::task::spawn_blocking(move || check(&upload, mass_kg, &breed)).await??
    };
    let new = NewTrial {
        horse_id: horse.id,
        file_name: upload.file_name.clone(),
        content_type: upload.format.content_type_of(&upload.bytes).to_string(),
        format: upload.format,
        sha256,
        raw: upload.bytes.clone(),
        metadata_fields: upload.fields.clone(),
        metadata: checked.metadata,
        options: serde_json::to_value(&upload.options)
            .map_err(|e| ServiceError::Internal(format!("the options as JSON: {e}")))?,
        side: checked.side,
        sample_rate_hz: checked.sample_rate_hz,
        row_count: checked.row_count,
        warnings: checked.warnings.clone(),
    };
    let limits = &queue.config;
    match db::trials::insert_with_job(db, &new, limits.max_attempts, limits.queue_limit).await? {
        Stored::Created { trial_id, job_id } => {
            queue.wake();
            tracing::info!(trial.id = %trial_id, job.id = %job_id, horse.id = %horse.id, "trial accepted");
            Ok(Accepted::Created {
                trial_id,
                job_id,
                warnings: checked.warnings,
            })
        }
        Stored::Duplicate { trial_id } => Ok(Accepted::Duplicate { trial_id }),
        Stored::QueueFull => Err(queue_full()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hash_is_sha256_in_lower_case_hex() {
        // FIPS 180-2's example: SHA-256("abc").
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn a_refusal_that_starts_with_a_column_names_it() {
        let p = process_problem("grf_z_n: no stance found");
        assert_eq!(p.column.as_deref(), Some("grf_z_n"));
        assert_eq!(p.field, None);
        let p = process_problem("The trial has no stride: record a longer pass");
        assert_eq!(p.field.as_deref(), Some("file"));
        assert_eq!(p.column, None);
    }
}
