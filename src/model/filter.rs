//! Zero-lag Butterworth low-pass filtering of marker trajectories (MODEL.md §2).
//!
//! OWNER: helper "invdyn".

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FilterError {
    #[error("filter cutoff {cutoff_hz} Hz must be below the Nyquist frequency {nyquist_hz} Hz; choose a lower filter_cutoff_hz")]
    CutoffAboveNyquist { cutoff_hz: f64, nyquist_hz: f64 },
    #[error("filter cutoff {0} Hz must be finite and non-negative (0 means no filtering)")]
    BadCutoff(f64),
}

/// 4th-order zero-lag Butterworth low-pass (a 2nd-order filter forward and backward, the
/// cutoff being the single pass's design frequency), ends padded by reflection.
/// `cutoff_hz == 0` returns the input unchanged.
pub fn low_pass_zero_lag(_x: &[f64], _fs_hz: f64, _cutoff_hz: f64) -> Result<Vec<f64>, FilterError> {
    todo!("invdyn helper")
}
