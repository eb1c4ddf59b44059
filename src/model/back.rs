//! The spring-damper back model (MODEL.md §5): exact first-order-hold periodic steady state
//! of `b·dx/dt + k·x = f`, the pattern and offset terms, and the back force.
//!
//! OWNER: helper "back-fit". Signatures here are the contract the pipeline codes against.

use serde::{Deserialize, Serialize};

/// The eight coefficients of the back model: springs in N/m, dampers in N·s/m.
/// Pattern terms `(ks1, bs1)`, `(kh1, bh1)`; offset terms `(ks2, bs2)`, `(kh2, bh2)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Coefficients {
    pub ks1: f64,
    pub bs1: f64,
    pub kh1: f64,
    pub bh1: f64,
    pub ks2: f64,
    pub bs2: f64,
    pub kh2: f64,
    pub bh2: f64,
}

/// The back force over one stride and its two parts (N), one value per sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BackForce {
    pub back_force_n: Vec<f64>,
    pub offset_n: Vec<f64>,
    pub peak_to_low_n: Vec<f64>,
}

/// Periodic steady state `x[0..N]` of `b·dx/dt + k·x = f` for one stride `f[0..N]`
/// sampled at `fs_hz`, `f` linear between samples and `f[N] = f[0]` (MODEL.md §5).
pub fn spring_damper_periodic(_f: &[f64], _k: f64, _b: f64, _fs_hz: f64) -> Vec<f64> {
    todo!("back-fit helper")
}

/// The right side from the left: delayed by half a stride (MODEL.md §4).
pub fn half_stride_delay(_left: &[f64]) -> Vec<f64> {
    todo!("back-fit helper")
}

/// The back force for one stride of the left fore top force `f1` and left hip force `f2`
/// (same length, same cycle), the right side following by half-stride delay.
pub fn back_force(_f1: &[f64], _f2: &[f64], _c: &Coefficients, _fs_hz: f64) -> BackForce {
    todo!("back-fit helper")
}
