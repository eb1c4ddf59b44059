//! One fit of the back model's eight coefficients (docs/model.md#fitting) to a 200 Hz stride of
//! 240 samples (1.2 s) with the default 16 starts, with the thesis's objective
//! (`fit_240_samples_16_starts`) and with the anchored one, the default
//! (`fit_anchored_240_samples_16_starts`: docs/model.md#weight-anchor, the same stride moved
//! to the 12 kg load's weight and read by sensors 10 % low). docs/PERFORMANCE.md quotes both.
//!
//! Run: `cargo bench --bench fit`. Before measuring it writes the data and the 16
//! starting points to `target/fit-bench-data.json`, which `scripts/fit_scipy.py` reads
//! so that the scipy comparison fits the same series from the same starts.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use horseback::model::back::{back_force, model_back_force, BackModel};
use horseback::model::fit::{
    fit_back_model, fit_with, start_points, Bounds, FitOptions, FitTarget,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const FS_HZ: f64 = 200.0;
const SAMPLES: usize = 240;

/// Fore top force up to ~3500 N (62.5% stance, two humps, 80 N swing) and hip force up
/// to ~2500 N with the hind cycle 0.75 stride later; the measured back force is the
/// model at the thesis's thoroughbred H1 coefficients plus 3 N white noise.
fn data() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (f1, f2) = horseback::synth::idealised_walk_forces(SAMPLES);
    let truth = horseback::model::reference::THESIS_HORSES[0].coefficients;
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let noise = Normal::new(0.0, 3.0).expect("σ > 0");
    let measured = back_force(&f1, &f2, &truth, FS_HZ)
        .back_force_n
        .into_iter()
        .map(|v| v + noise.sample(&mut rng))
        .collect();
    (f1, f2, measured)
}

fn write_data(f1: &[f64], f2: &[f64], measured: &[f64], options: &FitOptions) {
    let bounds = Bounds::default();
    let result = fit_with(f1, f2, measured, FS_HZ, &bounds, options).expect("valid data");
    let json = serde_json::json!({
        "fs_hz": FS_HZ,
        "shoulder_jrf_n": f1,
        "hip_jrf_n": f2,
        "measured_back_force_n": measured,
        "bounds": bounds,
        "starts": start_points(&bounds, options),
        "rust_fit": {"coefficients": result.coefficients, "sse_n2": result.sse_n2},
    });
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target");
    let path = dir.join("fit-bench-data.json");
    match std::fs::create_dir_all(&dir).and_then(|_| std::fs::write(&path, json.to_string())) {
        Ok(()) => eprintln!(
            "wrote {} (Rust fit SSE {:.6} N²)",
            path.display(),
            result.sse_n2
        ),
        Err(e) => eprintln!("could not write {}: {e}", path.display()),
    }
}

fn bench_fit(c: &mut Criterion) {
    let (f1, f2, measured) = data();
    let options = FitOptions::default();
    write_data(&f1, &f2, &measured, &options);
    let bounds = Bounds::default();
    c.bench_function("fit_240_samples_16_starts", |b| {
        b.iter(|| {
            fit_with(
                black_box(&f1),
                black_box(&f2),
                black_box(&measured),
                FS_HZ,
                &bounds,
                &options,
            )
            .expect("valid data")
        })
    });
}

/// The anchored data: the same stride and noise as [`data`], anchored at 12 kg, × 0.9.
fn anchored_data() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (f1, f2, thesis) = data();
    let truth = horseback::model::reference::THESIS_HORSES[0].coefficients;
    let clean = back_force(&f1, &f2, &truth, FS_HZ).back_force_n;
    let anchored =
        model_back_force(&f1, &f2, &truth, FS_HZ, BackModel::Anchored, 12.0).back_force_n;
    let measured = thesis
        .iter()
        .zip(clean.iter().zip(&anchored))
        .map(|(m, (c, a))| 0.9 * (a + (m - c)))
        .collect();
    (f1, f2, measured)
}

fn bench_fit_anchored(c: &mut Criterion) {
    let (f1, f2, measured) = anchored_data();
    let options = FitOptions::default();
    let bounds = Bounds::default();
    let target = FitTarget {
        back_model: BackModel::Anchored,
        load_kg: 12.0,
    };
    c.bench_function("fit_anchored_240_samples_16_starts", |b| {
        b.iter(|| {
            fit_back_model(
                black_box(&f1),
                black_box(&f2),
                black_box(&measured),
                FS_HZ,
                &bounds,
                &target,
                &options,
            )
            .expect("valid data")
        })
    });
}

criterion_group!(benches, bench_fit, bench_fit_anchored);
criterion_main!(benches);
