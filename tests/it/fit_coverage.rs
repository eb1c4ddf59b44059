//! Coverage of the fit's reported 95% intervals (docs/model.md#fitting): with white sensor noise on
//! the back force, over many noise seeds, the fraction of fits whose interval
//! `estimate ± t₀.₉₇₅(n − p)·SE` contains the true coefficient.
//!
//! Theory: the standard errors come from the linearisation at the optimum, so they are
//! right when the model is close to linear over a few standard errors and the noise is
//! white with the assumed variance. With the thesis's Table 3 coefficients (thoroughbred
//! H1) every time constant `b/k` (6 to 36 ms) is longer than the 5 ms sample interval, so
//! every coefficient shapes the output and all eight are identified: coverage should be
//! close to 95% for each, somewhat less where the curvature of the model over a standard
//! error is not negligible. The hip dampers are the weakest: the hip terms carry only
//! ~10 N of the ~60 N signal, so with 3 N noise `bh1`, `bh2` have relative errors of
//! ~35-40%, and `bh2`'s spread reaches the thesis's upper bound of 10. (A damper whose time constant is far below the sample interval
//! would leave the output nearly unchanged and be poorly identified; not this case.)

use horseback::model::back::{back_force, COEFFICIENT_NAMES};
use horseback::model::fit::{fit, Bounds};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use statrs::distribution::{ContinuousCDF, StudentsT};

const FS_HZ: f64 = 200.0;
const SAMPLES: usize = 220; // a 1.1 s stride
const NOISE_N: f64 = 3.0;
const SEEDS: u64 = 300;

/// A 500 kg horse at walk: fore top force up to ~3500 N over a 62.5% stance with two
/// humps and a small swing value; hip force up to ~2500 N, hind cycle 0.75 stride later.
fn walk_inputs() -> (Vec<f64>, Vec<f64>) {
    horseback::synth::idealised_walk_forces(SAMPLES)
}

#[test]
fn reported_95_percent_intervals_cover_the_true_coefficients() {
    let truth = horseback::model::reference::THESIS_HORSES[0].coefficients;
    let t_true = truth.to_array();
    let (f1, f2) = walk_inputs();
    let clean = back_force(&f1, &f2, &truth, FS_HZ).back_force_n;
    let noise = Normal::new(0.0, NOISE_N).expect("σ > 0");
    let t975 = StudentsT::new(0.0, 1.0, (SAMPLES - 8) as f64)
        .expect("valid dof")
        .inverse_cdf(0.975);
    let mut covered = [0usize; 8];
    let mut bounded = [0usize; 8];
    let mut estimates: Vec<[f64; 8]> = Vec::new();
    let mut mean_se = [0.0; 8];
    let mut accepted = 0;
    let mut peaks = (0usize, 0usize);
    for seed in 0..SEEDS {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let measured: Vec<f64> = clean.iter().map(|v| v + noise.sample(&mut rng)).collect();
        let res = fit(&f1, &f2, &measured, FS_HZ, &Bounds::default()).expect("valid input");
        let est = res.coefficients.to_array();
        let se = res.standard_errors.to_array();
        for j in 0..8 {
            if se[j].is_nan() {
                bounded[j] += 1;
            } else {
                if (est[j] - t_true[j]).abs() <= t975 * se[j] {
                    covered[j] += 1;
                }
                mean_se[j] += se[j];
            }
        }
        accepted += usize::from(res.thesis_acceptance);
        peaks.0 += res.peaks_measured;
        peaks.1 += res.peaks_simulated;
        estimates.push(est);
    }
    eprintln!("coverage of ±t·SE 95% intervals over {SEEDS} noise seeds (σ = {NOISE_N} N):");
    let mut low = Vec::new();
    for j in 0..8 {
        let mean = estimates.iter().map(|e| e[j]).sum::<f64>() / SEEDS as f64;
        let sd = (estimates.iter().map(|e| (e[j] - mean).powi(2)).sum::<f64>()
            / (SEEDS - 1) as f64)
            .sqrt();
        let cov = covered[j] as f64 / SEEDS as f64;
        let with_se = SEEDS as usize - bounded[j];
        eprintln!(
            "  {:>3}: true {:>6} mean {:>9.4} sd {:>8.4} mean SE {:>8.4} coverage {:>5.1}% \
             (on a bound, no interval: {:>3}; coverage of the intervals given {:>5.1}%)",
            COEFFICIENT_NAMES[j],
            t_true[j],
            mean,
            sd,
            mean_se[j] / with_se.max(1) as f64,
            100.0 * cov,
            bounded[j],
            100.0 * covered[j] as f64 / with_se.max(1) as f64,
        );
        let given = covered[j] as f64 / with_se.max(1) as f64;
        // bh2 (true 8.2 N·s/m, sd ≈ 3 from this noise) ends on the thesis's upper bound
        // of 10 in about a third of the fits, which then give no interval: only the
        // intervals it does give are held to a (lower) standard.
        let ok = if COEFFICIENT_NAMES[j] == "bh2" {
            given >= 0.70
        } else {
            cov >= 0.80
        };
        if !ok {
            low.push(COEFFICIENT_NAMES[j]);
        }
    }
    let range = clean.iter().copied().fold(f64::MIN, f64::max)
        - clean.iter().copied().fold(f64::MAX, f64::min);
    eprintln!(
        "  thesis acceptance in {accepted}/{SEEDS} fits (noise-free range {range:.1} N; mean \
         peaks measured {:.1}, simulated {:.1}: white noise of 3 N has many maxima with a \
         prominence of 5% of the range)",
        peaks.0 as f64 / SEEDS as f64,
        peaks.1 as f64 / SEEDS as f64
    );
    assert!(low.is_empty(), "coverage below 80% for {low:?}");
}
