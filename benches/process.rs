//! `process` of a 2 s synthetic walk trial without a fit (no back sensors): target median
//! ≤ 1 ms on one core (docs/PERFORMANCE.md). Also parse + process, and process with a fit.
//!
//! Run: `cargo bench --bench process`.

use std::collections::BTreeMap;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use horseback::ingest::{parse_csv, IngestOptions};
use horseback::pipeline::{process, ProcessOptions};
use horseback::synth::{generate, SynthParams};

fn trial_csv(sensors: bool) -> String {
    // A paso fino's short stride: 0.25 s lead-in + 0.75 T + T + 0.25 s ≈ 2.0 s at 200 Hz.
    let mut p = SynthParams::new(42, "Paso Fino", 368.0);
    p.stride_time_s = Some(0.9);
    p.sensors = sensors;
    p.marker_noise_mm = 0.5;
    p.grf_noise_n = 2.0;
    p.noise_n = 2.0;
    generate(&p).expect("valid parameters").to_csv()
}

fn bench(c: &mut Criterion) {
    let none = BTreeMap::new();
    let opts = ProcessOptions::new(368.0);
    let csv = trial_csv(false);
    let trial =
        parse_csv(csv.as_bytes(), &none, &IngestOptions::default()).expect("synthetic CSV parses");
    eprintln!(
        "trial: {} samples, {:.2} s",
        trial.len(),
        trial.len() as f64 / trial.sample_rate_hz
    );
    c.bench_function("process_2s_trial_no_fit", |b| {
        b.iter(|| process(black_box(&trial), &opts).expect("processes"))
    });
    c.bench_function("parse_and_process_2s_trial_no_fit", |b| {
        b.iter(|| {
            let t = parse_csv(black_box(csv.as_bytes()), &none, &IngestOptions::default())
                .expect("parses");
            process(&t, &opts).expect("processes")
        })
    });
    let csv = trial_csv(true);
    let trial =
        parse_csv(csv.as_bytes(), &none, &IngestOptions::default()).expect("synthetic CSV parses");
    c.bench_function("process_2s_trial_with_fit", |b| {
        b.iter(|| process(black_box(&trial), &opts).expect("processes"))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
