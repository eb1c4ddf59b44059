//! One spring-damper's periodic steady state over a stride, solved exactly for an input
//! linear between samples, with its derivatives for a fit.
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

/// Below this `z = k·h/b` the weights are summed as series (cancellation above ~1 is
/// less than a bit).
pub(super) const SERIES_BELOW_Z: f64 = 1.0;
/// Terms of the series: `z^21/22!` is below 1e-21 for `z < 1`.
const SERIES_TERMS: i32 = 22;

/// The first-order-hold weights `(p0, p1)` of one spring-damper, and `q0 = z·dp0/dz`
/// (`z·dp1/dz` equals `p0`, see [`periodic_with_derivative`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct Weights {
    /// `e^{−z}`
    pub(super) e: f64,
    /// `1 − e^{−zN}`
    pub(super) one_minus_en: f64,
    pub(super) p0: f64,
    pub(super) p1: f64,
    pub(super) q0: f64,
}

/// The weights of one spring-damper at `z = k·h/b`, over a stride of `n` samples.
pub(super) fn weights(z: f64, n: usize) -> Weights {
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
pub(super) fn weights_series(z: f64) -> (f64, f64, f64) {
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
pub(super) fn weights_closed(z: f64, e: f64) -> (f64, f64, f64) {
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
/// [`super::back_force`]). Exact for the piecewise-linear input (no time-stepping error), solved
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
