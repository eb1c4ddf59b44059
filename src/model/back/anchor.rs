//! The back model's choice (the thesis's or the anchored) and the weight anchor
//! (docs/model.md#weight-anchor), which moves the stride mean of the back force to the
//! load's weight.

use serde::{Deserialize, Serialize};

use super::{back_force, BackForce, Coefficients};
use crate::model::STANDARD_GRAVITY_M_S2;

/// Which back model turns the spring-damper output into the force under the load
/// (docs/model.md#back-model, #weight-anchor). JSON: `"anchored"` (the default) or `"thesis"`.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum BackModel {
    /// The thesis's model as it stands: `F = f_back`. Its stride mean is
    /// `Σ mean(f)/k₂` of the offset terms, free of the load (a departure kept only to
    /// reproduce the thesis's numbers).
    Thesis,
    /// The weight anchor (docs/model.md#weight-anchor, the default from model version 2 on):
    /// `F = m_load·g + f_back − mean(f_back)`, `g` = [`STANDARD_GRAVITY_M_S2`]. A rigid load
    /// moving periodically with the back averages exactly its weight over a stride; the
    /// thesis's shape is kept newton for newton.
    #[default]
    Anchored,
}

impl BackModel {
    /// The name used in JSON, query parameters and the CLI.
    pub fn as_str(self) -> &'static str {
        match self {
            BackModel::Thesis => "thesis",
            BackModel::Anchored => "anchored",
        }
    }

    /// Parse the JSON/query name (case-insensitive, surrounding blanks ignored).
    pub fn parse(s: &str) -> Option<BackModel> {
        match s.trim().to_ascii_lowercase().as_str() {
            "thesis" => Some(BackModel::Thesis),
            "anchored" => Some(BackModel::Anchored),
            _ => None,
        }
    }

    /// What the stored results of an earlier model version used (serde default for
    /// results that predate the field).
    pub fn thesis() -> BackModel {
        BackModel::Thesis
    }
}

/// The weight of a load of `load_kg` for the anchor, N: `load_kg · 9.80665` (docs/model.md#weight-anchor).
pub fn load_weight_n(load_kg: f64) -> f64 {
    load_kg * STANDARD_GRAVITY_M_S2
}

/// The arithmetic mean of a series (0 for an empty one).
pub fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    x.iter().sum::<f64>() / x.len() as f64
}

/// The weight anchor (docs/model.md#weight-anchor) in place: `back ← load_weight_n + back − mean(back)`,
/// so the stride mean becomes the load's weight (N) and every sample keeps its distance
/// from the mean. `back` is one stride (periodic samples); an empty slice is left alone.
pub fn anchor(back: &mut [f64], load_weight_n: f64) {
    let shift = load_weight_n - mean(back);
    back.iter_mut().for_each(|v| *v += shift);
}

/// The back force under `model` (docs/model.md#back-model, #weight-anchor) for a load of `load_kg`: [`back_force`], then,
/// when anchored, the stride mean moved to the load's weight. The shift goes into the
/// offset part (`offset_n`), so that `back_force_n = offset_n + peak_to_low_n` still
/// holds; the peak-to-low part is the thesis's. `load_kg` is not used by the thesis model.
pub fn model_back_force(
    f1: &[f64],
    f2: &[f64],
    c: &Coefficients,
    fs_hz: f64,
    model: BackModel,
    load_kg: f64,
) -> BackForce {
    let mut bf = back_force(f1, f2, c, fs_hz);
    if model == BackModel::Anchored {
        let shift = load_weight_n(load_kg) - mean(&bf.back_force_n);
        bf.back_force_n.iter_mut().for_each(|v| *v += shift);
        bf.offset_n.iter_mut().for_each(|v| *v += shift);
    }
    bf
}
