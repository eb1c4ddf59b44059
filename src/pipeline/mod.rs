//! One trial through the whole model (`horseback process`, and the service's worker):
//! stance detection, stride time, segment scaling, filtering, inverse dynamics of both
//! chains, the stride cycle, the back model (fitted when the trial has back sensors) and
//! the profile metrics.
//!
//! Pure: a [`Trial`](crate::ingest::Trial) and [`ProcessOptions`] in, a [`TrialResult`] or a [`ProcessError`]
//! that says what is missing and how to fix it out.
//!
//! Conventions (README, "Model assumptions"): the observed side is treated as the model's
//! "left" (the other side follows by half-stride symmetry, so the series starts at the
//! observed fore hoof's strike); the GRF acts at the centre of pressure on the ground
//! (`z = 0`, the platform surface) when the trial gives one, else at the toe marker, else
//! at the coffin joint; the back model's inputs are the magnitudes of the fore chain's top
//! force and the hip force.
//!
//! The back force is the weight-anchored model (docs/model.md#weight-anchor) unless
//! [`ProcessOptions::back_model`] asks for the thesis's: its stride mean is the load's
//! weight. A trial with back sensors reports its sensor gain (docs/model.md#sensor-gain, [`TrialResult::sensor_gain`]),
//! is warned about when the gain lies outside 0.9–1.1, and, anchored, is fitted to the
//! measured series divided by the gain.
//!
//! This file holds the request side ([`ProcessOptions`], [`ModelKind`], [`ProcessError`]).
//! `result.rs` is what a processed trial reports ([`TrialResult`]); `precheck.rs` the cheap
//! first stage that an upload is checked by ([`precheck`]); `hooves.rs` the stances and
//! each hoof's forces; `process.rs` the full run ([`process`]); `chains.rs` the inverse
//! dynamics of the fore and hind chains.

use serde::{Deserialize, Serialize};

use crate::model::back::{BackModel, Coefficients};
use crate::model::fit::Bounds;
use crate::model::segments::SegmentTable;

mod chains;
pub mod field;
mod hooves;
mod precheck;
mod process;
mod result;
mod trial_options;

pub use precheck::precheck;
pub use process::{process, sensor_gain_warning};
pub use result::{
    CoefficientSource, JointSeries, Peaks, SegmentInfo, Series, StrideInfo, TrialResult,
};
pub use trial_options::TrialOptions;

/// Which back-model inputs to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// Joint forces from inverse dynamics (docs/model.md#back-model).
    Full,
    /// The vertical GRFs in place of the joint forces (thesis section 6): for trials
    /// without kinematics; patterns approximate, amplitudes shifted.
    Approximate,
}

/// How to process a trial.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcessOptions {
    pub body_mass_kg: f64,
    pub breed: Option<String>,
    /// `None`: full when the trial has markers, approximate when it has none.
    pub model: Option<ModelKind>,
    pub segment_table: SegmentTable,
    /// Coefficients for the back force when the trial has no back sensors to fit;
    /// default: the thesis's mean for the breed.
    pub coefficients: Option<Coefficients>,
    pub bounds: Bounds,
    /// The back model (docs/model.md#weight-anchor); default anchored.
    pub back_model: BackModel,
}

impl ProcessOptions {
    pub fn new(body_mass_kg: f64) -> Self {
        ProcessOptions {
            body_mass_kg,
            breed: None,
            model: None,
            segment_table: SegmentTable::default_horse(),
            coefficients: None,
            bounds: Bounds::default(),
            back_model: BackModel::default(),
        }
    }
}

/// Why a trial could not be processed. Each message names what is missing or wrong and
/// what to do.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProcessError {
    /// The trial is stored but this model does not apply to it (e.g. a trot).
    #[error("{0}")]
    Refused(String),
    /// The trial lacks something the model needs.
    #[error("{0}")]
    Unusable(String),
}
