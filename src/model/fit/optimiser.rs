//! The search: starting points from a seeded Latin hypercube in log space, and from each a
//! projected Levenberg–Marquardt run that holds the parameters on a bound whose gradient
//! points out of the box; the lowest SSE wins (docs/model.md#fitting). A cancelled fit
//! ([`FitOptions::cancel`]) stops before its next iteration.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::problem::{Mat8, Problem, Vec8};
use super::{Bounds, FitOptions, FitResult};
use crate::model::cancel::Cancel;

/// `count` points of a Latin hypercube in the box `[lo, hi]` (log parameters): every
/// coordinate takes each of `count` equal strata once, at a random place inside it.
pub(super) fn latin_hypercube(
    lo: &[f64; 8],
    hi: &[f64; 8],
    count: usize,
    seed: u64,
) -> Vec<[f64; 8]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut points = vec![[0.0; 8]; count];
    for d in 0..8 {
        let mut strata: Vec<usize> = (0..count).collect();
        // Fisher–Yates with the seeded generator (portable across rand versions).
        for i in (1..count).rev() {
            strata.swap(i, rng.random_range(0..=i));
        }
        for (point, s) in points.iter_mut().zip(strata) {
            let u = (s as f64 + rng.random::<f64>()) / count as f64;
            point[d] = lo[d] + u * (hi[d] - lo[d]);
        }
    }
    points
}

impl Problem<'_> {
    /// The fit from every start of `options` inside `bounds`: the lowest SSE, reported.
    pub(super) fn solve(&mut self, bounds: &Bounds, options: &FitOptions) -> FitResult {
        let lo = bounds.lower.to_array().map(f64::ln);
        let hi = bounds.upper.to_array().map(f64::ln);
        let mut best: Option<(f64, [f64; 8])> = None;
        let cancel = options.cancel.as_ref();
        for start in latin_hypercube(&lo, &hi, options.starts.max(1), options.seed) {
            let (theta, sse) =
                self.levenberg_marquardt(start, &lo, &hi, options.max_iterations, cancel);
            if best.is_none_or(|(b, _)| sse < b) {
                best = Some((sse, theta));
            }
            if cancel.is_some_and(Cancel::is_cancelled) {
                break;
            }
        }
        let (_, theta) = best.expect("at least one start ran");
        self.report(theta, &lo, &hi)
    }

    /// One projected Levenberg–Marquardt run from `start`; the final log parameters
    /// and their SSE.
    fn levenberg_marquardt(
        &mut self,
        start: [f64; 8],
        lo: &[f64; 8],
        hi: &[f64; 8],
        max_iterations: usize,
        cancel: Option<&Cancel>,
    ) -> ([f64; 8], f64) {
        let mut theta = clamp(start, lo, hi);
        let mut sse = self.evaluate(&theta);
        let (mut a, mut g) = self.normal_equations();
        let mut lambda = 1e-3;
        let mut nu = 2.0;
        for _ in 0..max_iterations {
            if cancel.is_some_and(Cancel::is_cancelled) {
                break;
            }
            let free = free_mask(&theta, &g, lo, hi);
            let grad_norm = (0..8)
                .filter(|&j| free[j])
                .fold(0.0f64, |m, j| m.max(g[j].abs()));
            if grad_norm <= 1e-12 * sse.max(1e-300) {
                break;
            }
            let Some(delta) = damped_step(&a, &g, &free, lambda) else {
                lambda *= nu;
                nu *= 2.0;
                continue;
            };
            let trial = clamp(std::array::from_fn(|j| theta[j] + delta[j]), lo, hi);
            let step = Vec8::from_fn(|j, _| trial[j] - theta[j]);
            if step.amax() < 1e-12 {
                break;
            }
            // Reduction the linear model predicts for the clipped step.
            let predicted = -(2.0 * g.dot(&step) + step.dot(&(a * step)));
            self.swap_saved();
            let trial_sse = self.evaluate(&trial);
            if trial_sse < sse {
                let rho = if predicted > 0.0 {
                    (sse - trial_sse) / predicted
                } else {
                    1.0
                };
                let gain = sse - trial_sse;
                // Converged: the gain is negligible against the SSE, or (with a model
                // that predicts well, in the linear tail of a large-residual problem)
                // below 1e-6 of the residual variance, where the remaining change of
                // the parameters is about 1e-3 of a standard error.
                let variance = sse / (self.n() as f64 - 8.0).max(1.0);
                let converged = gain <= 1e-12 * sse || (rho > 0.25 && gain <= 1e-6 * variance);
                theta = trial;
                sse = trial_sse;
                if converged {
                    break;
                }
                (a, g) = self.normal_equations();
                lambda *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                nu = 2.0;
            } else {
                self.swap_saved();
                lambda *= nu;
                nu *= 2.0;
                if lambda > 1e16 {
                    break;
                }
            }
        }
        (theta, sse)
    }
}

fn clamp(theta: [f64; 8], lo: &[f64; 8], hi: &[f64; 8]) -> [f64; 8] {
    std::array::from_fn(|j| theta[j].clamp(lo[j], hi[j]))
}

/// The parameters free to move: not on a bound with the descent direction `−g` pointing
/// out of the box.
fn free_mask(theta: &[f64; 8], g: &Vec8, lo: &[f64; 8], hi: &[f64; 8]) -> [bool; 8] {
    std::array::from_fn(|j| {
        let at_lo = theta[j] <= lo[j] && g[j] > 0.0;
        let at_hi = theta[j] >= hi[j] && g[j] < 0.0;
        !(at_lo || at_hi)
    })
}

/// Solve `(A + λ·diag A) δ = −g` for the free parameters (the held ones get `δ = 0`).
fn damped_step(a: &Mat8, g: &Vec8, free: &[bool; 8], lambda: f64) -> Option<Vec8> {
    let scale = a.diagonal().max().max(1e-300);
    let mut m = *a;
    let mut rhs = -g;
    for j in 0..8 {
        m[(j, j)] += lambda * a[(j, j)].max(1e-12 * scale);
        if !free[j] {
            for k in 0..8 {
                m[(j, k)] = 0.0;
                m[(k, j)] = 0.0;
            }
            m[(j, j)] = 1.0;
            rhs[j] = 0.0;
        }
    }
    m.cholesky().map(|c| c.solve(&rhs))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn latin_hypercube_fills_every_stratum_once_and_is_seeded() {
        let lo = [0.0; 8];
        let hi = [1.0; 8];
        let pts = latin_hypercube(&lo, &hi, 16, 7);
        assert_eq!(pts, latin_hypercube(&lo, &hi, 16, 7));
        assert_ne!(pts, latin_hypercube(&lo, &hi, 16, 8));
        for d in 0..8 {
            let mut strata: Vec<usize> = pts.iter().map(|p| (p[d] * 16.0) as usize).collect();
            strata.sort();
            assert_eq!(strata, (0..16).collect::<Vec<_>>());
        }
    }
}
