//! `POST /matches` scoring over 10,000 candidates: target p99 < 20 ms including the
//! database, so the pure ranking must take a small part of it. Three requests: typical soft
//! targets (most horses ranked, top 50 returned), a heavy rider for whom most horses are
//! excluded (all counted per rule, the default first 50 listed with their reasons: the
//! answer is bounded), and the answer serialised to JSON. `cargo test --benches` (.ci/run)
//! runs each once.
//!
//! Run: `cargo bench --bench matching`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use horseback::model::matching::{Candidates, HorseCandidate, PredictedNumbers};
use horseback::model::prediction::{PredictionSource, Symmetry};
use horseback::model::reference::breed_key;
use horseback::requests::matching::{run_match, MatchRequest};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const BREEDS: [&str; 5] = [
    "Thoroughbred",
    "Quarter Horse",
    "Paso Fino",
    "Haflinger",
    "Arab",
];

/// 10,000 horses with realistic figures: mass 350–650 kg, DLF 0.7–1.6, 80% with a
/// recorded height, 70% with both sides (5% of those lame).
fn population(n: usize) -> Vec<HorseCandidate> {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    (0..n)
        .map(|i| {
            let breed = BREEDS[rng.random_range(0..BREEDS.len())];
            let dlf = rng.random_range(0.7..1.6);
            let si: f64 = if rng.random_bool(0.05) {
                rng.random_range(6.0..15.0)
            } else {
                rng.random_range(0.0..4.0)
            };
            let source = [
                PredictionSource::Fitted,
                PredictionSource::BreedMass,
                PredictionSource::BreedTemplate,
            ][rng.random_range(0..3)];
            HorseCandidate {
                horse_id: format!("0190c3a2-0000-7000-8000-{i:012}"),
                name: format!("Horse {i}"),
                breed: breed.to_string(),
                breed_key: breed_key(breed),
                mass_kg: rng.random_range(350.0..650.0),
                height_m: rng.random_bool(0.8).then(|| rng.random_range(1.3..1.8)),
                prediction: rng.random_bool(0.95).then(|| PredictedNumbers {
                    source,
                    peak_force_n: dlf * 12.0 * 9.81,
                    load_kg: 12.0,
                    dynamic_load_factor: dlf,
                    range_n: rng.random_range(25.0..75.0),
                    stride_frequency_hz: rng.random_range(0.75..1.1),
                    peak_force_sd_n: Some(5.0),
                    range_sd_n: Some(3.0),
                    dynamic_load_factor_sd: Some(0.04),
                    stride_frequency_sd_hz: Some(0.02),
                    own_trials: 2,
                }),
                symmetry: rng.random_bool(0.7).then(|| Symmetry {
                    si_fore_pct: Some(si),
                    si_hind_pct: Some(si / 2.0),
                    left_fore_peak_n: 3000.0,
                    right_fore_peak_n: 3000.0,
                    left_hind_peak_n: 2000.0,
                    right_hind_peak_n: 2000.0,
                    left_trials: 1,
                    right_trials: 1,
                    possibly_unsound: si > 5.0,
                    si_max_pct: Some(si),
                    note: format!("GRF symmetry index fore {si:.1}%"),
                }),
                demo: false,
            }
        })
        .collect()
}

fn request(json: &str) -> MatchRequest {
    serde_json::from_str(json).expect("a valid request")
}

fn bench(c: &mut Criterion) {
    let horses = Candidates::new(population(10_000));
    let typical = request(
        r#"{"rider": {"mass_kg": 55}, "needs": {"peak_force_n": {"min": 600, "max": 800},
            "stride_frequency_hz": {"max": 0.95}, "horse_height_m": {"max": 1.7}}, "limit": 50}"#,
    );
    let heavy = request(
        r#"{"rider": {"mass_kg": 110}, "needs": {"dynamic_load_factor": {"max": 1.0}}, "limit": 500}"#,
    );
    let r = run_match(&typical, &horses).expect("valid");
    eprintln!(
        "typical: {} ranked, {} excluded",
        r.ranked_total, r.excluded.total
    );
    let r = run_match(&heavy, &horses).expect("valid");
    eprintln!(
        "heavy rider: {} ranked, {} excluded",
        r.ranked_total, r.excluded.total
    );
    c.bench_function("match_10000_typical", |b| {
        b.iter(|| run_match(black_box(&typical), black_box(&horses)).expect("valid"))
    });
    c.bench_function("match_10000_heavy_rider_most_excluded", |b| {
        b.iter(|| run_match(black_box(&heavy), black_box(&horses)).expect("valid"))
    });
    c.bench_function("match_10000_typical_to_json", |b| {
        b.iter(|| {
            serde_json::to_vec(&run_match(black_box(&typical), black_box(&horses)).expect("valid"))
                .expect("serialises")
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
