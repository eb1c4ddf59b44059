//! Fitting the eight back-model coefficients to a measured back force (MODEL.md §7).
//!
//! OWNER: helper "back-fit". Signatures here are the contract the pipeline codes against.

use serde::{Deserialize, Serialize};

use super::back::Coefficients;

/// Box bounds on the coefficients; the default is the thesis's search range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    pub lower: Coefficients,
    pub upper: Coefficients,
}

/// The outcome of one fit, as the `/fit` endpoint and a trial's result report it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitResult {
    pub coefficients: Coefficients,
    pub standard_errors: Coefficients,
    pub r: f64,
    pub p_value: f64,
    pub rmse_n: f64,
    pub peak_error_n: f64,
    pub sse_n2: f64,
    pub peaks_measured: usize,
    pub peaks_simulated: usize,
    pub thesis_acceptance: bool,
    pub back_force_n: Vec<f64>,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FitError {
    #[error("{0}")]
    Invalid(String),
}

/// Fit the coefficients to `measured` (N, one stride, same cycle as `f1`, `f2`).
pub fn fit(
    _f1: &[f64],
    _f2: &[f64],
    _measured: &[f64],
    _fs_hz: f64,
    _bounds: &Bounds,
) -> Result<FitResult, FitError> {
    todo!("back-fit helper")
}
