//! One phone recording through the field analysis (docs/model.md#field-measurement): its
//! metadata read, the export parsed ([`crate::ingest::imu`]), and the back-force profile
//! made ([`crate::model::imu::analyse`]). The upload check and the worker both run this,
//! so a recording that is accepted is one the worker can process.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::ingest::imu::{imu_metadata, ExportRead, ImuFormat, ImuMetadata};
use crate::model::imu::timeline::Segment;
use crate::model::imu::{analyse, BoutUsed, ImuError, ImuProfile, VerticalTrace};
use crate::problem::{InvalidInput, Problem};

/// What a phone recording gives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct FieldResult {
    /// The export it was read as.
    pub format: ImuFormat,
    /// The readings' rate, Hz (the median step of the time column).
    pub sample_rate_hz: f64,
    /// Readings on that steady time base.
    pub samples: usize,
    pub duration_s: f64,
    /// The back-force profile of the walking bouts.
    pub profile: ImuProfile,
    /// The walking bouts whose strides made the profile.
    #[serde(default)]
    pub bouts: Vec<BoutUsed>,
    /// The whole recording's timeline: what each stretch held (walk, halt, another gait, the
    /// phone handled, a sharp turn, clipped, too short, no readings).
    #[serde(default)]
    pub segments: Vec<Segment>,
    /// The vertical acceleration over the whole recording, for the timeline's picture.
    #[serde(default)]
    pub trace: VerticalTrace,
    /// How the export was read: the files of a zip, the phone's platform, what was combined.
    #[serde(default)]
    pub export: ExportRead,
}

/// Why a recording gives no profile.
#[derive(Debug, Clone, PartialEq)]
pub enum FieldError {
    /// The metadata or the file is unreadable (each problem names its field, column or line).
    Invalid(InvalidInput),
    /// The file reads, but the recording makes no profile (too few strides, not a walk, …).
    Refused(ImuError),
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FieldError::Invalid(e) => e.fmt(f),
            FieldError::Refused(e) => e.fmt(f),
        }
    }
}

impl From<FieldError> for InvalidInput {
    /// A refusal is a problem with the file.
    fn from(e: FieldError) -> Self {
        match e {
            FieldError::Invalid(e) => e,
            FieldError::Refused(reason) => InvalidInput {
                problems: vec![Problem {
                    field: Some("file".to_string()),
                    column: None,
                    line: None,
                    message: reason.to_string(),
                }],
            },
        }
    }
}

/// Read and analyse a phone recording: `fields` are its metadata fields as given.
pub fn analyse_recording(
    bytes: &[u8],
    fields: &BTreeMap<String, String>,
) -> Result<(ImuMetadata, FieldResult), FieldError> {
    let metadata = imu_metadata(fields).map_err(FieldError::Invalid)?;
    let file =
        crate::ingest::imu::parse(bytes, metadata.named_format).map_err(FieldError::Invalid)?;
    let measured = analyse(&file.recording).map_err(FieldError::Refused)?;
    Ok((
        metadata,
        FieldResult {
            format: file.format,
            sample_rate_hz: file.sample_rate_hz,
            samples: file.recording.acc.len(),
            duration_s: file.duration_s,
            profile: measured.profile,
            bouts: measured.bouts,
            segments: measured.segments,
            trace: measured.trace,
            export: file.export,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::imu::{recording, ImuParams};

    #[test]
    fn a_generated_walk_gives_its_profile_and_a_short_one_is_refused_with_the_reason() {
        let (csv, truth) = recording(&ImuParams {
            format: ImuFormat::Phyphox,
            ..ImuParams::default()
        });
        let fields: BTreeMap<String, String> =
            [("placement".to_string(), "surcingle".to_string())].into();
        let (metadata, r) = analyse_recording(csv.as_bytes(), &fields).expect("a 90 s walk");
        assert_eq!(r.format, ImuFormat::Phyphox);
        assert_eq!(metadata.placement, crate::ingest::imu::Placement::Surcingle);
        // The stride frequency within 0.5 % of the truth.
        let hz = r.profile.metrics.stride_frequency_hz;
        assert!(
            (hz - truth.stride_hz).abs() <= 0.005 * truth.stride_hz,
            "{hz} against {}",
            truth.stride_hz
        );
        let (short, _) = recording(&ImuParams {
            seconds: 8.0,
            ..ImuParams::default()
        });
        match analyse_recording(short.as_bytes(), &BTreeMap::new()) {
            Err(FieldError::Refused(ImuError::NoWalk { .. })) => {}
            other => panic!("{other:?}"),
        }
        let bad: BTreeMap<String, String> = [("side".to_string(), "left".to_string())].into();
        let e: InvalidInput = analyse_recording(csv.as_bytes(), &bad)
            .expect_err("a lab field")
            .into();
        assert_eq!(e.problems[0].field.as_deref(), Some("side"));
    }
}
