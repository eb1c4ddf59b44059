//! The spring-damper back model (docs/model.md#back-model): exact first-order-hold periodic steady state
//! of `b·dx/dt + k·x = f`, the pattern and offset terms, and the back force; and the
//! weight anchor (docs/model.md#weight-anchor, [`BackModel::Anchored`], the default), which moves the stride mean
//! of the thesis's back force to the load's weight.
//!
//! # The discretisation
//!
//! With `a = k/b`, `h = 1/fs` and `f` linear between samples, the exact solution over one
//! sample interval is `x(h) = E·x(0) + (1/b)·∫₀ʰ e^{−a(h−s)} f(s) ds`, `E = e^{−a h}`.
//! With `f(s) = f[n] + (f[n+1] − f[n])·s/h`, `∫₀ʰ e^{−a(h−s)} ds = A = (1 − E)/a` and
//! `∫₀ʰ e^{−a(h−s)} s ds = h·A − B`, `B = (1 − E(1 + a h))/a²`, so
//!
//! ```text
//! x[n+1] = E·x[n] + (f[n]·B/h + f[n+1]·(A − B/h)) / b
//! ```
//!
//! which is the recurrence of docs/model.md#back-model (derived again here and found right). Writing
//! `z = a·h = k·h/b`, the weights are `(h/b)·B/h² = p0(z)/k` and `(h/b)(A − B/h)/h = p1(z)/k`
//! with
//!
//! ```text
//! p0(z) = (1 − e^{−z}(1 + z))/z ,   p1(z) = (e^{−z} − 1 + z)/z ,
//! ```
//!
//! so `x = X/k` where `X[n+1] = e^{−z} X[n] + p0 f[n] + p1 f[n+1]` depends on `z` only.
//! Both `p`'s lose digits to cancellation for small `z`; below `z = 1` they are summed
//! as power series. The periodic condition `x[N] = x[0]` is solved in closed form: with
//! `S = Σ_{n<N} e^{−z(N−1−n)} g[n]` (the state after one stride from rest),
//! `x[0] = S / (1 − e^{−zN})`, `1 − e^{−zN}` taken with `expm1`.

use serde::{Deserialize, Serialize};

use super::STANDARD_GRAVITY_M_S2;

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

/// Below this `z = k·h/b` the weights are summed as series (cancellation above ~1 is
/// less than a bit).
const SERIES_BELOW_Z: f64 = 1.0;
/// Terms of the series: `z^21/22!` is below 1e-21 for `z < 1`.
const SERIES_TERMS: i32 = 22;

/// The first-order-hold weights `(p0, p1)` of one spring-damper, and `q0 = z·dp0/dz`
/// (`z·dp1/dz` equals `p0`, see [`periodic_with_derivative`]).
#[derive(Debug, Clone, Copy)]
struct Weights {
    /// `e^{−z}`
    e: f64,
    /// `1 − e^{−zN}`
    one_minus_en: f64,
    p0: f64,
    p1: f64,
    q0: f64,
}

fn weights(z: f64, n: usize) -> Weights {
    let e = (-z).exp();
    let one_minus_en = -(-z * n as f64).exp_m1();
    let (p0, p1, q0) = if z < SERIES_BELOW_Z {
        weights_series(z)
    } else {
        weights_closed(z, e)
    };
    Weights {
        e,
        one_minus_en,
        p0,
        p1,
        q0,
    }
}

/// `(p0, p1, q0)` as power series, for small `z`:
/// `p0 = Σ_{m≥2} (−1)^m (m−1)/m! z^{m−1}`, `p1 = Σ (−1)^m z^{m−1}/m!`,
/// `q0 = Σ (−1)^m (m−1)²/m! z^{m−1}`.
fn weights_series(z: f64) -> (f64, f64, f64) {
    let (mut p0, mut p1, mut q0) = (0.0, 0.0, 0.0);
    // term = (−1)^m z^{m−1} / m!, starting at m = 2.
    let mut term = z / 2.0;
    for m in 2..SERIES_TERMS {
        let mf = m as f64;
        p1 += term;
        p0 += (mf - 1.0) * term;
        q0 += (mf - 1.0) * (mf - 1.0) * term;
        term *= -z / (mf + 1.0);
    }
    (p0, p1, q0)
}

/// `(p0, p1, q0)` from their closed forms, `e = e^{−z}`.
fn weights_closed(z: f64, e: f64) -> (f64, f64, f64) {
    let p0 = (-(-z).exp_m1() - z * e) / z;
    let p1 = ((-z).exp_m1() + z) / z;
    (p0, p1, z * e - p0)
}

/// `x[n+1] = e·x[n] + g(n)` over `n = 0..N` with `x[N] = x[0]`, into `out` (length N).
fn periodic_recurrence(e: f64, one_minus_en: f64, out: &mut [f64], g: impl Fn(usize) -> f64) {
    let n = out.len();
    let mut s = 0.0;
    for i in 0..n {
        s = e * s + g(i);
    }
    let mut x = s / one_minus_en;
    for (i, o) in out.iter_mut().enumerate() {
        *o = x;
        x = e * x + g(i);
    }
}

/// `z = k·h/b`; the `X = k·x` of the module docs into `x`.
fn scaled_periodic(f: &[f64], w: &Weights, x: &mut [f64]) {
    let n = f.len();
    periodic_recurrence(w.e, w.one_minus_en, x, |i| {
        let next = if i + 1 == n { f[0] } else { f[i + 1] };
        w.p0 * f[i] + w.p1 * next
    });
}

/// Periodic steady state `x[0..N]` of `b·dx/dt + k·x = f` for one stride `f[0..N]`
/// sampled at `fs_hz`, `f` linear between samples and `f[N] = f[0]` (docs/model.md#back-model).
///
/// Units: `f` in N, `k` in N/m, `b` in N·s/m, `x` in m (the thesis reads it as N, see
/// [`back_force`]). Exact for the piecewise-linear input (no time-stepping error), solved
/// in closed form for the periodic state. `k`, `b`, `fs_hz` must be positive and finite
/// (the requests validate them); otherwise the output is NaN or infinite.
pub fn spring_damper_periodic(f: &[f64], k: f64, b: f64, fs_hz: f64) -> Vec<f64> {
    let mut x = vec![0.0; f.len()];
    if f.is_empty() {
        return x;
    }
    let w = weights(k / (b * fs_hz), f.len());
    scaled_periodic(f, &w, &mut x);
    let inv_k = 1.0 / k;
    x.iter_mut().for_each(|v| *v *= inv_k);
    x
}

/// [`spring_damper_periodic`] with its exact derivatives with respect to `ln k` and
/// `ln b` (of the discrete solution, so that a fit's Jacobian matches its objective):
/// writes `x`, `dx/d ln k`, `dx/d ln b` into the three slices (each of `f`'s length).
///
/// With `D = z·dX/dz`, `x = X/k`: `dx/d ln k = (D − X)/k`, `dx/d ln b = −D/k`, and `D`
/// is periodic with `D[n+1] = e^{−z} D[n] − z e^{−z} X[n] + q0 f[n] + p0 f[n+1]`
/// (since `z·dp1/dz = −expm1(−z) − p1 = p0`).
#[cfg_attr(not(test), allow(dead_code))] // the reference the fused solver is tested against
pub(crate) fn periodic_with_derivative(
    f: &[f64],
    k: f64,
    b: f64,
    fs_hz: f64,
    x: &mut [f64],
    dx_dlnk: &mut [f64],
    dx_dlnb: &mut [f64],
) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let z = k / (b * fs_hz);
    let w = weights(z, n);
    scaled_periodic(f, &w, x);
    let ze = z * w.e;
    {
        let xs: &[f64] = x;
        periodic_recurrence(w.e, w.one_minus_en, dx_dlnb, |i| {
            let next = if i + 1 == n { f[0] } else { f[i + 1] };
            w.q0 * f[i] + w.p0 * next - ze * xs[i]
        });
    }
    let inv_k = 1.0 / k;
    for i in 0..n {
        let big_x = x[i];
        let d = dx_dlnb[i];
        x[i] = big_x * inv_k;
        dx_dlnk[i] = (d - big_x) * inv_k;
        dx_dlnb[i] = -d * inv_k;
    }
}

/// Four independent [`periodic_with_derivative`] solves in lockstep, for a fit's inner
/// loop: the recurrences are serial in time, so running four (and a value with its
/// derivative) side by side lets the processor overlap them. `inputs[s]` with
/// `(k, b) = params[s]`; `out[s] = [x, dx/d ln k, dx/d ln b]`, all of one length.
///
/// Three passes: the state after one stride from rest (for `x[0]`); `x` forward while
/// summing the derivative's forcing (which needs `x`); the derivative forward.
pub(crate) fn periodic4_with_derivative(
    inputs: &[Vec<f64>; 4],
    params: [(f64, f64); 4],
    fs_hz: f64,
    out: &mut [[Vec<f64>; 3]; 4],
) {
    let n = inputs[0].len();
    if n == 0 {
        return;
    }
    let f: [&[f64]; 4] = std::array::from_fn(|s| &inputs[s][..n]);
    let w: [Weights; 4] = std::array::from_fn(|s| weights(params[s].0 / (params[s].1 * fs_hz), n));
    let e: [f64; 4] = std::array::from_fn(|s| w[s].e);
    let p0: [f64; 4] = std::array::from_fn(|s| w[s].p0);
    let p1: [f64; 4] = std::array::from_fn(|s| w[s].p1);
    let q0: [f64; 4] = std::array::from_fn(|s| w[s].q0);
    let ze: [f64; 4] = std::array::from_fn(|s| params[s].0 / (params[s].1 * fs_hz) * w[s].e);
    let next = |i: usize| if i + 1 == n { 0 } else { i + 1 };
    // Pass 1: X after one stride from rest.
    let mut sx = [0.0; 4];
    for i in 0..n {
        let j = next(i);
        for s in 0..4 {
            sx[s] = e[s] * sx[s] + p0[s] * f[s][i] + p1[s] * f[s][j];
        }
    }
    // Pass 2: X forward from its periodic start, summing D's forcing.
    let mut x: [f64; 4] = std::array::from_fn(|s| sx[s] / w[s].one_minus_en);
    let mut sd = [0.0; 4];
    for i in 0..n {
        let j = next(i);
        for s in 0..4 {
            out[s][0][i] = x[s];
            sd[s] = e[s] * sd[s] + q0[s] * f[s][i] + p0[s] * f[s][j] - ze[s] * x[s];
            x[s] = e[s] * x[s] + p0[s] * f[s][i] + p1[s] * f[s][j];
        }
    }
    // Pass 3: D forward, and the scaling to x and its log-derivatives.
    let mut d: [f64; 4] = std::array::from_fn(|s| sd[s] / w[s].one_minus_en);
    let inv_k: [f64; 4] = std::array::from_fn(|s| 1.0 / params[s].0);
    for i in 0..n {
        let j = next(i);
        for s in 0..4 {
            let [xo, dko, dbo] = &mut out[s];
            let big_x = xo[i];
            let dn = e[s] * d[s] + q0[s] * f[s][i] + p0[s] * f[s][j] - ze[s] * big_x;
            xo[i] = big_x * inv_k[s];
            dko[i] = (d[s] - big_x) * inv_k[s];
            dbo[i] = -d[s] * inv_k[s];
            d[s] = dn;
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    #[test]
    fn anchor_moves_the_stride_mean_to_the_load_weight_and_keeps_the_shape() {
        // [1, 2, 3, 6]: mean 3; anchored at 117.68 N → each sample + 114.68.
        let mut v = vec![1.0, 2.0, 3.0, 6.0];
        anchor(&mut v, 117.68);
        for (a, b) in v.iter().zip([115.68, 116.68, 117.68, 120.68]) {
            assert_relative_eq!(*a, b, epsilon = 1e-12);
        }
        let mut empty: Vec<f64> = Vec::new();
        anchor(&mut empty, 100.0);
        assert!(empty.is_empty());
    }

    #[test]
    fn load_weight_uses_standard_gravity() {
        assert_relative_eq!(load_weight_n(12.0), 12.0 * 9.80665, epsilon = 1e-12);
    }

    #[test]
    fn the_thesis_model_is_the_raw_back_force_and_the_anchored_one_averages_the_weight() {
        let f1 = stride_input(200);
        let f2: Vec<f64> = f1.iter().rev().map(|v| 0.6 * v + 30.0).collect();
        // Quarter horse H3 (Table 3): its Ks2 = 73 N/m gives a low thesis mean.
        let c = crate::model::reference::THESIS_HORSES[5].coefficients;
        let thesis = back_force(&f1, &f2, &c, 200.0);
        assert_eq!(
            model_back_force(&f1, &f2, &c, 200.0, BackModel::Thesis, 12.0),
            thesis
        );
        let a = model_back_force(&f1, &f2, &c, 200.0, BackModel::Anchored, 12.0);
        assert_relative_eq!(mean(&a.back_force_n), 12.0 * 9.80665, max_relative = 1e-12);
        let shift = a.back_force_n[0] - thesis.back_force_n[0];
        for i in 0..200 {
            assert_relative_eq!(
                a.back_force_n[i] - thesis.back_force_n[i],
                shift,
                epsilon = 1e-9
            );
            assert_eq!(a.peak_to_low_n[i], thesis.peak_to_low_n[i]);
            assert_relative_eq!(
                a.back_force_n[i],
                a.offset_n[i] + a.peak_to_low_n[i],
                max_relative = 1e-12
            );
        }
    }

    #[test]
    fn back_model_json_names_and_default() {
        assert_eq!(BackModel::default(), BackModel::Anchored);
        assert_eq!(
            serde_json::to_string(&BackModel::Thesis).unwrap(),
            "\"thesis\""
        );
        assert_eq!(
            serde_json::from_str::<BackModel>("\"anchored\"").unwrap(),
            BackModel::Anchored
        );
        assert!(serde_json::from_str::<BackModel>("\"fixed\"").is_err());
        assert_eq!(BackModel::parse(" Thesis "), Some(BackModel::Thesis));
        assert_eq!(BackModel::parse("x"), None);
    }

    /// A stride-like input: a positive double hump plus a swing value and a ripple.
    fn stride_input(n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let t = i as f64 / n as f64;
                let stance = if t < 0.625 {
                    let u = t / 0.625;
                    (PI * u).sin() * (1.0 + 0.4 * (3.0 * PI * u).sin().abs())
                } else {
                    0.0
                };
                100.0 + 3000.0 * stance + 50.0 * (2.0 * PI * 5.0 * t).cos()
            })
            .collect()
    }

    /// Independent brute force: RK4 on `b x' + k x = f_lin(t)` with `sub` steps per
    /// sample, many strides from rest until periodic.
    fn brute_force(f: &[f64], k: f64, b: f64, fs: f64, sub: usize) -> Vec<f64> {
        let n = f.len();
        let h = 1.0 / fs;
        let dt = h / sub as f64;
        let rhs = |x: f64, fv: f64| (fv - k * x) / b;
        let mut x = 0.0;
        let mut out = vec![0.0; n];
        for _cycle in 0..10_000 {
            let start = x;
            for i in 0..n {
                out[i] = x;
                let (fa, fb) = (f[i], f[(i + 1) % n]);
                let lin = |s: f64| fa + (fb - fa) * s / h;
                for j in 0..sub {
                    let s = j as f64 * dt;
                    let k1 = rhs(x, lin(s));
                    let k2 = rhs(x + 0.5 * dt * k1, lin(s + 0.5 * dt));
                    let k3 = rhs(x + 0.5 * dt * k2, lin(s + 0.5 * dt));
                    let k4 = rhs(x + dt * k3, lin(s + dt));
                    x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
                }
            }
            if (x - start).abs() <= 1e-13 * x.abs().max(1e-300) {
                break;
            }
        }
        out
    }

    fn max_rel_err(a: &[f64], b: &[f64]) -> f64 {
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        a.iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
            / scale
    }

    #[test]
    fn foh_solution_matches_rk4_time_stepping_across_the_stiffness_range() {
        let fs = 200.0;
        let f = stride_input(220);
        // k/b from 1/s to 80000/s; RK4 sub-steps keep k/b·dt ≤ 0.005, where RK4's
        // local error (k/b·dt)⁵/120 accumulates to well below 1e-9.
        for &(k, b) in &[
            (10.0f64, 10.0f64),
            (131.0, 0.8),
            (225.0, 5.3),
            (800.0, 0.01),
            (200.0, 0.01),
            (100.0, 0.5),
        ] {
            let sub = ((k / b / fs / 0.005).ceil() as usize).max(20);
            let x = spring_damper_periodic(&f, k, b, fs);
            let xr = brute_force(&f, k, b, fs, sub);
            let err = max_rel_err(&x, &xr);
            assert!(err < 1e-9, "k={k} b={b}: relative error {err:e}");
        }
    }

    #[test]
    fn constant_force_gives_the_static_deflection_f_over_k() {
        for &(k, b) in &[(10.0, 10.0), (800.0, 0.01), (150.0, 1.0), (1e-3, 1e3)] {
            let x = spring_damper_periodic(&[250.0; 37], k, b, 200.0);
            for v in x {
                assert_relative_eq!(v, 250.0 / k, max_relative = 1e-12);
            }
        }
    }

    #[test]
    fn sinusoid_gives_amplitude_one_over_sqrt_k2_plus_b2w2_and_phase_atan_bw_over_k() {
        // f = sin(ωt), ω = 2π/T. The linear interpolation of the samples differs from the
        // sinusoid by at most (ωh)²/8, and the filter's L1 gain is 1/k, so
        // |x − x_exact| ≤ (ωh)²/(8k).
        let n = 2048;
        let fs = 1000.0;
        let w = 2.0 * PI * fs / n as f64;
        let h = 1.0 / fs;
        let f: Vec<f64> = (0..n).map(|i| (w * i as f64 * h).sin()).collect();
        for &(k, b) in &[(10.0, 10.0), (100.0, 1.0), (800.0, 0.01), (50.0, 3.0)] {
            let x = spring_damper_periodic(&f, k, b, fs);
            let amp = 1.0 / (k * k + (b * w).powi(2)).sqrt();
            let phase = (b * w / k).atan();
            let bound = (w * h).powi(2) / (8.0 * k);
            for (i, v) in x.iter().enumerate() {
                let exact = amp * (w * i as f64 * h - phase).sin();
                assert!(
                    (v - exact).abs() <= bound,
                    "k={k} b={b} i={i}: {v} vs {exact}, bound {bound:e}"
                );
            }
            // The bound must be tight enough to see a wrong phase or amplitude.
            assert!(bound < 0.01 * amp);
        }
    }

    #[test]
    fn small_and_large_z_weights_agree_across_the_series_switch() {
        // At the switch the two formulas must agree (closed forms: p0(1) = 1 − 2/e,
        // p1(1) = 1/e, q0(1) = 1/e − p0(1)).
        let z = SERIES_BELOW_Z;
        let (s0, s1, sq) = weights_series(z);
        let (c0, c1, cq) = weights_closed(z, (-z).exp());
        let e1 = (-1.0f64).exp();
        assert_relative_eq!(s0, 1.0 - 2.0 * e1, max_relative = 1e-14);
        assert_relative_eq!(s1, e1, max_relative = 1e-14);
        assert_relative_eq!(sq, 3.0 * e1 - 1.0, max_relative = 1e-13);
        assert_relative_eq!(s0, c0, max_relative = 1e-14);
        assert_relative_eq!(s1, c1, max_relative = 1e-14);
        assert_relative_eq!(sq, cq, max_relative = 1e-13);
        // Leading terms for tiny z: p0 ≈ z/2, p1 ≈ z/2, q0 ≈ z/2.
        let t = weights(1e-9, 10);
        assert_relative_eq!(t.p0, 0.5e-9, max_relative = 1e-8);
        assert_relative_eq!(t.p1, 0.5e-9, max_relative = 1e-8);
        assert_relative_eq!(t.q0, 0.5e-9, max_relative = 1e-8);
    }

    #[test]
    fn derivatives_match_central_differences() {
        let f = stride_input(60);
        for &(k, b) in &[(131.0, 0.8), (10.0, 10.0), (800.0, 0.01), (100.0, 0.3)] {
            let n = f.len();
            let (mut x, mut dk, mut db) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            periodic_with_derivative(&f, k, b, 200.0, &mut x, &mut dk, &mut db);
            let eps: f64 = 1e-6;
            let xk1 = spring_damper_periodic(&f, k * eps.exp(), b, 200.0);
            let xk0 = spring_damper_periodic(&f, k * (-eps).exp(), b, 200.0);
            let xb1 = spring_damper_periodic(&f, k, b * eps.exp(), 200.0);
            let xb0 = spring_damper_periodic(&f, k, b * (-eps).exp(), 200.0);
            let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for i in 0..n {
                let nk = (xk1[i] - xk0[i]) / (2.0 * eps);
                let nb = (xb1[i] - xb0[i]) / (2.0 * eps);
                assert!((dk[i] - nk).abs() < 1e-7 * scale, "k={k} b={b} i={i}");
                assert!((db[i] - nb).abs() < 1e-7 * scale, "k={k} b={b} i={i}");
            }
        }
    }

    #[test]
    fn four_lane_solver_equals_four_single_solves() {
        let f = stride_input(83);
        let inputs: [Vec<f64>; 4] =
            std::array::from_fn(|s| f.iter().map(|v| v * (s as f64 + 1.0) - 50.0).collect());
        let params = [(131.0, 0.8), (10.0, 10.0), (800.0, 0.01), (34.0, 0.9)];
        let n = f.len();
        let mut out: [[Vec<f64>; 3]; 4] =
            std::array::from_fn(|_| [vec![0.0; n], vec![0.0; n], vec![0.0; n]]);
        periodic4_with_derivative(&inputs, params, 200.0, &mut out);
        for s in 0..4 {
            let (mut x, mut dk, mut db) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            periodic_with_derivative(
                &inputs[s],
                params[s].0,
                params[s].1,
                200.0,
                &mut x,
                &mut dk,
                &mut db,
            );
            for i in 0..n {
                assert_relative_eq!(out[s][0][i], x[i], max_relative = 1e-12, epsilon = 1e-12);
                assert_relative_eq!(out[s][1][i], dk[i], max_relative = 1e-12, epsilon = 1e-12);
                assert_relative_eq!(out[s][2][i], db[i], max_relative = 1e-12, epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn half_stride_delay_even_length_shifts_by_half() {
        // N = 4: right[n] = left[(n − 2) mod 4].
        assert_eq!(
            half_stride_delay(&[1.0, 2.0, 3.0, 4.0]),
            vec![3.0, 4.0, 1.0, 2.0]
        );
        // N = 6: right[0] = left[3], right[1] = left[4], …
        assert_eq!(
            half_stride_delay(&[0.0, 1.0, 2.0, 3.0, 4.0, 5.0]),
            vec![3.0, 4.0, 5.0, 0.0, 1.0, 2.0]
        );
    }

    #[test]
    fn half_stride_delay_odd_length_averages_the_two_neighbours() {
        // N = 5: right[n] = (left[(n−2) mod 5] + left[(n−3) mod 5]) / 2.
        // right[0] = (left[3] + left[2])/2 = (30+20)/2 = 25
        // right[1] = (left[4] + left[3])/2 = 35, right[2] = (left[0] + left[4])/2 = 20,
        // right[3] = (left[1] + left[0])/2 = 5,  right[4] = (left[2] + left[1])/2 = 15.
        assert_eq!(
            half_stride_delay(&[0.0, 10.0, 20.0, 30.0, 40.0]),
            vec![25.0, 35.0, 20.0, 5.0, 15.0]
        );
        // N = 3: right[n] = (left[(n−1) mod 3] + left[(n−2) mod 3]) / 2.
        assert_eq!(half_stride_delay(&[2.0, 4.0, 8.0]), vec![6.0, 5.0, 3.0]);
        assert_eq!(half_stride_delay(&[7.0]), vec![7.0]);
        assert!(half_stride_delay(&[]).is_empty());
    }

    #[test]
    fn back_force_by_hand_with_constant_inputs_per_half_stride() {
        // Tiny dampers (b tiny, k/b·h huge) make H(f) ≈ f/k sample by sample
        // (p1 → 1, p0 → 0, e^{−z} → 0): x[n+1] = f[n+1]/k.
        // f1 = [100, 300, 500, 700] → f1r = [500, 700, 100, 300]
        // f2 = [40, 0, 80, 20]      → f2r = [80, 20, 40, 0]
        // ks1 = 10: H(f1) − H(f1r) = [−40, −40, 40, 40] → x_f = 40 everywhere.
        // kh1 = 4: H(f2) − H(f2r) = [−10, −5, 10, 5] → x_h = [10, 5, 10, 5].
        // f_pl = [30, 35, 30, 35].
        // ks2 = 20: (f1 + f1r)/20 = [30, 50, 30, 50]; kh2 = 8: (f2 + f2r)/8 = [15, 2.5, 15, 2.5].
        // f_off = [45, 52.5, 45, 52.5]; back = [75, 87.5, 75, 87.5].
        let c = Coefficients {
            ks1: 10.0,
            bs1: 1e-9,
            kh1: 4.0,
            bh1: 1e-9,
            ks2: 20.0,
            bs2: 1e-9,
            kh2: 8.0,
            bh2: 1e-9,
        };
        let bf = back_force(
            &[100.0, 300.0, 500.0, 700.0],
            &[40.0, 0.0, 80.0, 20.0],
            &c,
            200.0,
        );
        let close = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .for_each(|(x, y)| assert_relative_eq!(x, y, max_relative = 1e-6))
        };
        close(&bf.peak_to_low_n, &[30.0, 35.0, 30.0, 35.0]);
        close(&bf.offset_n, &[45.0, 52.5, 45.0, 52.5]);
        close(&bf.back_force_n, &[75.0, 87.5, 75.0, 87.5]);
    }

    #[test]
    fn back_force_equals_the_sum_of_the_eight_spring_damper_terms() {
        // Compute the thesis's formula literally (eight H's) and compare with the
        // linearity shortcut.
        let n = 51; // odd: exercises the averaged half-stride delay too
        let f1 = stride_input(n);
        let f2: Vec<f64> = f1.iter().rev().map(|v| 0.7 * v + 10.0).collect();
        let c = crate::model::reference::THESIS_HORSES[0].coefficients;
        let fs = 200.0;
        let (f1r, f2r) = (half_stride_delay(&f1), half_stride_delay(&f2));
        let h = |f: &[f64], k, b| spring_damper_periodic(f, k, b, fs);
        let (a, b) = (h(&f1, c.ks1, c.bs1), h(&f1r, c.ks1, c.bs1));
        let (p, q) = (h(&f2, c.kh1, c.bh1), h(&f2r, c.kh1, c.bh1));
        let (o1, o2) = (h(&f1, c.ks2, c.bs2), h(&f1r, c.ks2, c.bs2));
        let (o3, o4) = (h(&f2, c.kh2, c.bh2), h(&f2r, c.kh2, c.bh2));
        let bf = back_force(&f1, &f2, &c, fs);
        for i in 0..n {
            let xf = (a[i] - b[i]).abs();
            let xh = (p[i] - q[i]).abs();
            let off = o1[i] + o2[i] + o3[i] + o4[i];
            assert_relative_eq!(bf.offset_n[i], off, max_relative = 1e-12);
            assert_relative_eq!(
                bf.back_force_n[i],
                off + (xf - xh).abs(),
                max_relative = 1e-12
            );
        }
    }
}
