//! What a rider's therapy needs, as a match is asked for and as a rider's record keeps it:
//! soft targets, hard limits and filters, before they are checked. The checking, which
//! names each field that is wrong, is `crate::requests::matching`; the criteria the
//! ranking uses once they are checked are [`super::Criteria`].

use serde::{Deserialize, Serialize};

use crate::model::bands::Intensity;
use crate::model::prediction::PredictionSource;

/// A target range in the request (`{min?, max?}`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = TargetRangeIn)]
#[serde(deny_unknown_fields)]
pub struct TargetIn {
    /// Not negative; at most `max`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0.0)]
    pub min: Option<f64>,
    /// Not negative.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0.0)]
    pub max: Option<f64>,
}

/// What the rider's therapy needs. Forces are for this rider (docs/model.md#profile-metrics).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Needs {
    /// Peak back force for this rider, N (soft target).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub peak_force_n: Option<TargetIn>,
    /// Dynamic load factor, peak / (load · g) (soft target).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamic_load_factor: Option<TargetIn>,
    /// Peak-to-trough range for this rider, N (soft target).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range_n: Option<TargetIn>,
    /// Stride frequency, Hz (soft target).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stride_frequency_hz: Option<TargetIn>,
    /// Horse height at the withers, m (hard: excludes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub horse_height_m: Option<TargetIn>,
    /// Largest rider mass / horse mass, in (0, 1]; default 0.20.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0.0, maximum = 1.0)]
    pub max_load_ratio: Option<f64>,
    /// Allowed breeds (free text, compared by normalised key, each with a letter or
    /// digit); default any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(min_items = 1)]
    pub breeds: Option<Vec<String>>,
    /// Exclude horses whose GRF symmetry index is above 5 %, or unknown (no left and right
    /// trials); default true.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub require_sound: Option<bool>,
    /// Allowed prediction sources; default any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(min_items = 1)]
    pub sources: Option<Vec<PredictionSource>>,
    /// A preset for the dynamic load factor: the herd band's range (the lower, middle or
    /// upper third of the herd, docs/model.md#profile-metrics). An explicit `dynamic_load_factor` wins.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intensity: Option<Intensity>,
    /// Leave out the demo set's horses; default false (they are marked in every answer).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exclude_demo: Option<bool>,
}
