//! The spring-damper back model (docs/model.md#back-model): exact first-order-hold periodic steady state
//! of `b·dx/dt + k·x = f`, the pattern and offset terms, and the back force; and the
//! weight anchor (docs/model.md#weight-anchor, [`BackModel::Anchored`], the default), which moves the stride mean
//! of the thesis's back force to the load's weight.
//!
//! In three parts: [`periodic`] solves one spring-damper's periodic steady state exactly,
//! this file combines the four into the back force, and [`anchor`] moves it to the load's
//! weight.

use serde::{Deserialize, Serialize};

mod anchor;
mod periodic;

pub use anchor::{anchor, load_weight_n, mean, model_back_force, BackModel};
pub(crate) use periodic::periodic4_with_derivative;
#[cfg(test)]
use periodic::periodic_with_derivative;
pub use periodic::spring_damper_periodic;

/// The eight coefficients of the back model: springs in N/m, dampers in N·s/m, each above 0.
/// Pattern terms `(ks1, bs1)`, `(kh1, bh1)`; offset terms `(ks2, bs2)`, `(kh2, bh2)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Coefficients {
    #[schema(exclusive_minimum = 0)]
    pub ks1: f64,
    #[schema(exclusive_minimum = 0)]
    pub bs1: f64,
    #[schema(exclusive_minimum = 0)]
    pub kh1: f64,
    #[schema(exclusive_minimum = 0)]
    pub bh1: f64,
    #[schema(exclusive_minimum = 0)]
    pub ks2: f64,
    #[schema(exclusive_minimum = 0)]
    pub bs2: f64,
    #[schema(exclusive_minimum = 0)]
    pub kh2: f64,
    #[schema(exclusive_minimum = 0)]
    pub bh2: f64,
}

/// The coefficient names in the order of [`Coefficients::to_array`].
pub const COEFFICIENT_NAMES: [&str; 8] = ["ks1", "bs1", "kh1", "bh1", "ks2", "bs2", "kh2", "bh2"];

impl Coefficients {
    /// `[ks1, bs1, kh1, bh1, ks2, bs2, kh2, bh2]`: each spring followed by its damper.
    pub fn to_array(&self) -> [f64; 8] {
        [
            self.ks1, self.bs1, self.kh1, self.bh1, self.ks2, self.bs2, self.kh2, self.bh2,
        ]
    }

    /// The inverse of [`Coefficients::to_array`].
    pub fn from_array(v: [f64; 8]) -> Self {
        Coefficients {
            ks1: v[0],
            bs1: v[1],
            kh1: v[2],
            bh1: v[3],
            ks2: v[4],
            bs2: v[5],
            kh2: v[6],
            bh2: v[7],
        }
    }
}

/// The back force over one stride and its two parts (N), one value per sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BackForce {
    pub back_force_n: Vec<f64>,
    pub offset_n: Vec<f64>,
    pub peak_to_low_n: Vec<f64>,
}

/// The right side from the left: delayed by half a stride (docs/model.md#gait-and-stride).
///
/// Right sample `n` = left sample `(n − N/2) mod N`; for odd `N`, the mean of left
/// samples `(n − (N−1)/2) mod N` and `(n − (N+1)/2) mod N`.
#[allow(clippy::manual_div_ceil)] // (N + 1)/2 as docs/model.md#gait-and-stride writes it
pub fn half_stride_delay(left: &[f64]) -> Vec<f64> {
    let n = left.len();
    if n == 0 {
        return Vec::new();
    }
    let at = |i: usize, back: usize| left[(i + n - back % n) % n];
    if n.is_multiple_of(2) {
        (0..n).map(|i| at(i, n / 2)).collect()
    } else {
        (0..n)
            .map(|i| 0.5 * (at(i, (n - 1) / 2) + at(i, (n + 1) / 2)))
            .collect()
    }
}

/// The four inputs the back model's four spring-dampers see, by linearity of `H`:
/// `H(f1) − H(f1r) = H(f1 − f1r)` and `H(f1) + H(f1r) = H(f1 + f1r)` (same for `f2`).
/// Order: fore pattern, hind pattern, fore offset, hind offset.
pub(crate) fn model_inputs(f1: &[f64], f2: &[f64]) -> [Vec<f64>; 4] {
    let f1r = half_stride_delay(f1);
    let f2r = half_stride_delay(f2);
    let diff = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x - y).collect::<Vec<_>>();
    let sum = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x + y).collect::<Vec<_>>();
    [diff(f1, &f1r), diff(f2, &f2r), sum(f1, &f1r), sum(f2, &f2r)]
}

/// The back force for one stride of the left fore top force `f1` and left hip force `f2`
/// (same length, same cycle; N), the right side following by half-stride delay
/// (docs/model.md#back-model):
///
/// ```text
/// x_f   = |H(f1; ks1,bs1) − H(f1r; ks1,bs1)|,  x_h = |H(f2; kh1,bh1) − H(f2r; kh1,bh1)|
/// f_pl  = |x_f − x_h|
/// f_off = H(f1; ks2,bs2) + H(f1r; ks2,bs2) + H(f2; kh2,bh2) + H(f2r; kh2,bh2)
/// back  = f_off + f_pl
/// ```
///
/// `H` is [`spring_damper_periodic`]; its output (m) is read as the force under the load
/// on the back, in N, as the thesis does. The hip offset terms take `f2` (the thesis's
/// typo fixed). `H` is linear, so `H(f1) ± H(f1r)` is computed as `H(f1 ± f1r)`.
/// If `f2` is shorter or longer than `f1`, only the common length is used; the requests
/// reject unequal lengths before calling this.
pub fn back_force(f1: &[f64], f2: &[f64], c: &Coefficients, fs_hz: f64) -> BackForce {
    let n = f1.len().min(f2.len());
    let [d1, d2, s1, s2] = model_inputs(&f1[..n], &f2[..n]);
    let xf = spring_damper_periodic(&d1, c.ks1, c.bs1, fs_hz);
    let xh = spring_damper_periodic(&d2, c.kh1, c.bh1, fs_hz);
    let of = spring_damper_periodic(&s1, c.ks2, c.bs2, fs_hz);
    let oh = spring_damper_periodic(&s2, c.kh2, c.bh2, fs_hz);
    let peak_to_low_n: Vec<f64> = xf
        .iter()
        .zip(&xh)
        .map(|(a, b)| (a.abs() - b.abs()).abs())
        .collect();
    let offset_n: Vec<f64> = of.iter().zip(&oh).map(|(a, b)| a + b).collect();
    let back_force_n = offset_n
        .iter()
        .zip(&peak_to_low_n)
        .map(|(a, b)| a + b)
        .collect();
    BackForce {
        back_force_n,
        offset_n,
        peak_to_low_n,
    }
}

#[cfg(test)]
mod tests;
