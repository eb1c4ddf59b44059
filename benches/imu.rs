//! A phone recording through the field analysis: a 5-minute plain export at
//! 100 Hz with its gyroscope (30,000 readings of seven columns) read, put on a steady time
//! base and analysed (the vertical, the strides, the 12 kg profile, the gyroscope's filter
//! and the horizontal travel), target under 20 ms. The read and the analysis are measured
//! apart too. And a 20-minute recording at 500 Hz, target under 2 s (docs/PERFORMANCE.md, "A long phone recording").
//! `cargo test --bench '*'` (.ci/run) runs each once, the long one at a minute.
//!
//! Run: `cargo bench --bench imu`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};

// The service's allocator (src/main.rs), so that the bench measures what a job does there:
// the analysis makes and drops buffers of a few hundred kilobytes each.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;
use horseback::ingest::imu::{parse, ImuFormat};
use horseback::model::imu::analyse;
use horseback::synth::imu::{recording, ImuParams};

/// `cargo bench` passes `--bench`; `cargo test` runs each bench once without it, at a size
/// that keeps the run to a moment (the long recording's minute instead of its twenty).
fn measuring() -> bool {
    std::env::args().any(|a| a == "--bench")
}

fn bench(c: &mut Criterion) {
    let params = ImuParams {
        format: ImuFormat::Plain,
        seconds: 300.0,
        fs_hz: 100.0,
        gyro: true,
        pitch_deg: 2.0,
        ..ImuParams::default()
    };
    let (text, _) = recording(&params);
    let bytes = text.into_bytes();
    let read = parse(&bytes, None).expect("the synthetic export reads");
    c.bench_function(
        "imu: read and analyse a 5-minute 100 Hz export with gyroscope",
        |b| {
            b.iter(|| {
                analyse(&parse(black_box(&bytes), None).expect("reads").recording).expect("a walk")
            })
        },
    );
    c.bench_function("imu: read a 5-minute 100 Hz export", |b| {
        b.iter(|| parse(black_box(&bytes), None).expect("reads"))
    });
    c.bench_function("imu: analyse 5 minutes at 100 Hz", |b| {
        b.iter(|| analyse(black_box(&read.recording)).expect("a walk"))
    });

    // A 20-minute recording at 500 Hz with its gyroscope (600,000 readings, about
    // 45 MB), target under 2 s read and analysed (docs/PERFORMANCE.md, "A long phone
    // recording"); its memory through the service is scripts/phone_load.sh's.
    let minutes = if measuring() { 20.0 } else { 1.0 };
    let long = ImuParams {
        seconds: minutes * 60.0,
        fs_hz: 500.0,
        list_deg: 2.0,
        twist_deg: 3.0,
        ..params
    };
    let bytes = recording(&long).0.into_bytes();
    let mut group = c.benchmark_group("imu long");
    group.sample_size(10);
    group.bench_function(
        format!(
            "imu: read and analyse {minutes} min at 500 Hz with gyroscope ({} MB)",
            bytes.len() / 1_000_000
        ),
        |b| {
            b.iter(|| {
                analyse(&parse(black_box(&bytes), None).expect("reads").recording).expect("a walk")
            })
        },
    );
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
