//! The objective of the fit and its exact Jacobian: the residuals `back − measured` of the
//! discrete back model at log parameters `θ` (centred for the anchored fit), their
//! derivatives from [`crate::model::back`]'s recurrence differentiated, and the normal
//! equations `JᵀJ`, `Jᵀr` (docs/model.md#fitting).

use nalgebra::{SMatrix, SVector};

use crate::model::back::{mean, model_inputs, periodic4_with_derivative};

pub(super) type Mat8 = SMatrix<f64, 8, 8>;
pub(super) type Vec8 = SVector<f64, 8>;

/// One fit's data and work buffers.
pub(super) struct Problem<'a> {
    /// The four spring-damper inputs: fore pattern, hind pattern, fore offset, hind offset.
    inputs: [Vec<f64>; 4],
    pub(super) measured: &'a [f64],
    pub(super) fs_hz: f64,
    /// The anchored objective: residual and Jacobian columns centred (module docs).
    pub(super) centred: bool,
    /// Per spring-damper: `x`, `dx/d ln k`, `dx/d ln b`.
    x: [[Vec<f64>; 3]; 4],
    pub(super) residual: Vec<f64>,
    /// `n × 8`, column-major: `jac[j*n + i] = ∂r_i/∂θ_j`.
    jac: Vec<f64>,
    /// The accepted point's `residual` and `jac` while a trial point is evaluated.
    saved_residual: Vec<f64>,
    saved_jac: Vec<f64>,
}

impl<'a> Problem<'a> {
    pub(super) fn new(f1: &[f64], f2: &[f64], measured: &'a [f64], fs_hz: f64) -> Self {
        let n = measured.len();
        let buf = || [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        Problem {
            inputs: model_inputs(f1, f2),
            measured,
            fs_hz,
            centred: false,
            x: [buf(), buf(), buf(), buf()],
            residual: vec![0.0; n],
            jac: vec![0.0; 8 * n],
            saved_residual: vec![0.0; n],
            saved_jac: vec![0.0; 8 * n],
        }
    }

    /// Exchange the current and the saved residual and Jacobian (no copying).
    pub(super) fn swap_saved(&mut self) {
        std::mem::swap(&mut self.residual, &mut self.saved_residual);
        std::mem::swap(&mut self.jac, &mut self.saved_jac);
    }

    pub(super) fn n(&self) -> usize {
        self.measured.len()
    }

    /// Residuals `back − measured` and their Jacobian at log parameters `theta`;
    /// returns the SSE.
    pub(super) fn evaluate(&mut self, theta: &[f64; 8]) -> f64 {
        let n = self.n();
        let params = std::array::from_fn(|s| (theta[2 * s].exp(), theta[2 * s + 1].exp()));
        periodic4_with_derivative(&self.inputs, params, self.fs_hz, &mut self.x);
        let [u1, u2, o1, o2] = &self.x;
        let (jac_cols, _) = self.jac.split_at_mut(8 * n);
        let mut sse = 0.0;
        for i in 0..n {
            let (a, b) = (u1[0][i], u2[0][i]);
            let (xf, xh) = (a.abs(), b.abs());
            let sigma = sign(xf - xh);
            let back = o1[0][i] + o2[0][i] + (xf - xh).abs();
            let r = back - self.measured[i];
            self.residual[i] = r;
            sse += r * r;
            let sf = sigma * sign(a);
            let sh = -sigma * sign(b);
            jac_cols[i] = sf * u1[1][i];
            jac_cols[n + i] = sf * u1[2][i];
            jac_cols[2 * n + i] = sh * u2[1][i];
            jac_cols[3 * n + i] = sh * u2[2][i];
            jac_cols[4 * n + i] = o1[1][i];
            jac_cols[5 * n + i] = o1[2][i];
            jac_cols[6 * n + i] = o2[1][i];
            jac_cols[7 * n + i] = o2[2][i];
        }
        if self.centred {
            sse = centre(&mut self.residual);
            for col in jac_cols.chunks_exact_mut(n) {
                centre(col);
            }
        }
        sse
    }

    /// `JᵀJ` and `Jᵀr` of the last [`Problem::evaluate`].
    pub(super) fn normal_equations(&self) -> (Mat8, Vec8) {
        let n = self.n();
        let col = |j: usize| &self.jac[j * n..(j + 1) * n];
        let mut a = Mat8::zeros();
        let mut g = Vec8::zeros();
        for j in 0..8 {
            let cj = col(j);
            g[j] = dot(cj, &self.residual);
            for k in 0..=j {
                let v = dot(cj, col(k));
                a[(j, k)] = v;
                a[(k, j)] = v;
            }
        }
        (a, g)
    }
}

/// Subtract the mean from `v` in place; returns the centred sum of squares.
fn centre(v: &mut [f64]) -> f64 {
    let m = mean(v);
    let mut ss = 0.0;
    for x in v.iter_mut() {
        *x -= m;
        ss += *x * *x;
    }
    ss
}

/// `+1` for positive, `−1` for negative, `+1` at zero (one side of the kink).
fn sign(v: f64) -> f64 {
    if v < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// Dot product with four partial sums (lets the compiler use SIMD lanes).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{anchored_measurement, thesis_h1, walk_inputs};
    use super::*;
    use crate::model::back::back_force;

    /// At one θ, the gradient of the normal equations (`d SSE / dθ = 2 Jᵀr`) against
    /// central differences of `p`'s SSE, θ by θ.
    fn assert_gradient_matches_finite_differences(p: &mut Problem<'_>) {
        let theta = [4.5, -0.5, 5.6, 1.2, 3.3, 0.1, 5.0, 2.0];
        p.evaluate(&theta);
        let (_, g) = p.normal_equations();
        for j in 0..8 {
            let eps = 1e-6;
            let (mut tp, mut tm) = (theta, theta);
            tp[j] += eps;
            tm[j] -= eps;
            let num = (p.evaluate(&tp) - p.evaluate(&tm)) / (2.0 * eps);
            assert!(
                (2.0 * g[j] - num).abs() <= 1e-5 * num.abs().max(1.0),
                "θ{j}: {} vs {num}",
                2.0 * g[j]
            );
        }
    }

    #[test]
    fn normal_equations_jacobian_matches_finite_differences_of_the_sse() {
        let (f1, f2) = walk_inputs(64);
        let measured = back_force(&f1, &f2, &thesis_h1(), 200.0).back_force_n;
        let measured: Vec<f64> = measured
            .iter()
            .enumerate()
            .map(|(i, v)| v + (i as f64).sin())
            .collect();
        let mut p = Problem::new(&f1, &f2, &measured, 200.0);
        assert_gradient_matches_finite_differences(&mut p);
    }

    #[test]
    fn centred_jacobian_matches_finite_differences_of_the_centred_sse() {
        let (f1, f2) = walk_inputs(64);
        let measured: Vec<f64> = anchored_measurement(&f1, &f2, 1.0)
            .iter()
            .enumerate()
            .map(|(i, v)| v + (i as f64).sin())
            .collect();
        let mut p = Problem::new(&f1, &f2, &measured, 200.0);
        p.centred = true;
        assert_gradient_matches_finite_differences(&mut p);
    }
}
