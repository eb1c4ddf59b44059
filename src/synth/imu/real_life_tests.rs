//! The analysis on generated recordings of what a centre records (docs/model.md#segments):
//! halts, gaps, the phone put in place and taken off, a trot and a canter with a clipped
//! sensor, a lean on a circle, a sharp turn, symmetric walks, a drifting phone, and random
//! mixtures of them. Each against its truth: the walk's profile within 2 % RMS of its peak,
//! the stride frequency within 0.5 %, each walk found as a bout within one stride of where
//! it was, and every other part found as what it was.

use proptest::prelude::*;

use super::*;
use crate::ingest::imu;
use crate::model::imu::{analyse, bouts, Measurement};
use crate::model::stats::rmse;

/// Read and analyse a generated recording (the plain layout, with its gyroscope when asked).
fn measured(params: &ImuParams) -> (Measurement, ImuTruth) {
    let (text, truth) = recording(params);
    let file = imu::parse(text.as_bytes(), None).unwrap_or_else(|e| panic!("{params:?}: {e}"));
    let found = analyse(&file.recording).unwrap_or_else(|e| panic!("{:?}: {e}", params.parts));
    (found, truth)
}

/// The walk's profile, peak and stride frequency against the truth.
fn check_profile(found: &Measurement, truth: &ImuTruth, what: &str) {
    let want = &truth.force_n;
    let peak = want.iter().copied().fold(f64::MIN, f64::max);
    let p = &found.profile;
    let rms = rmse(&p.force_n[..100], want);
    assert!(
        rms < 0.02 * peak,
        "{what}: profile RMS {rms:.3} N of a {peak:.1} N peak"
    );
    let hz = p.metrics.stride_frequency_hz;
    assert!(
        (hz - truth.stride_hz).abs() < 0.005 * truth.stride_hz,
        "{what}: {hz} Hz for {}: {:?}",
        truth.stride_hz,
        found.bouts
    );
    assert!(
        p.metrics.peak_n >= p.metrics.mean_n,
        "{what}: a peak below the weight it carries"
    );
}

/// Every walk of the truth long enough to measure (with a stride to spare at each end) is
/// one bout, within a stride of its start and end (a stride and a half beside the phone
/// being handled: the hand's jolts before and after the turn blur the edge, and may pass
/// for a stride); no bout lies outside a walk by more.
fn check_bouts(found: &Measurement, truth: &ImuTruth, what: &str) {
    let stride_s = 1.0 / truth.stride_hz;
    let handled = |at: f64| {
        truth
            .parts
            .iter()
            .any(|p| p.2 == SegmentKind::Handling && (p.0 - at).abs().min((p.1 - at).abs()) < 0.1)
    };
    let tolerance = |at: f64| {
        if handled(at) {
            1.5 * stride_s
        } else {
            stride_s
        }
    };
    let measurable: Vec<&(f64, f64)> = truth
        .walks
        .iter()
        .filter(|w| w.1 - w.0 > (bouts::MIN_BOUT_STRIDES as f64 + 2.0) * stride_s)
        .collect();
    for w in &measurable {
        let hits: Vec<_> = found
            .bouts
            .iter()
            .filter(|b| b.start_s < w.1 && b.end_s > w.0)
            .collect();
        assert_eq!(
            hits.len(),
            1,
            "{what}: walk {w:?}: bouts {:?}, segments {:?}",
            found.bouts,
            found.segments
        );
        let b = hits[0];
        assert!(
            (b.start_s - w.0).abs() <= tolerance(w.0),
            "{what}: walk {w:?} found from {}: {:?}",
            b.start_s,
            found.segments
        );
        assert!(
            (b.end_s - w.1).abs() <= tolerance(w.1),
            "{what}: walk {w:?} found to {}: {:?}",
            b.end_s,
            found.segments
        );
    }
    for b in &found.bouts {
        let within =
            |w: &&(f64, f64)| b.start_s >= w.0 - tolerance(w.0) && b.end_s <= w.1 + tolerance(w.1);
        assert!(
            truth.walks.iter().any(|w| within(&w)),
            "{what}: bout {b:?} outside the walks {:?}",
            truth.walks
        );
    }
}

/// Each part that is not a walk is found as its kind: a segment of that kind lies mostly
/// within it.
fn check_parts(found: &Measurement, truth: &ImuTruth, kinds: &[SegmentKind], what: &str) {
    for &(start, end, kind) in truth.parts.iter().filter(|p| kinds.contains(&p.2)) {
        let covered: f64 = found
            .segments
            .iter()
            .filter(|s| s.kind == kind)
            .map(|s| (s.end_s.min(end) - s.start_s.max(start)).max(0.0))
            .sum();
        assert!(
            covered > 0.5 * (end - start),
            "{what}: {kind:?} at {start}–{end} s: {:?}",
            found.segments
        );
    }
}

/// The walks' profile and bouts ([`check_profile`], [`check_bouts`]), and each part of
/// `kinds` found as its kind ([`check_parts`]).
fn check_all(found: &Measurement, truth: &ImuTruth, kinds: &[SegmentKind], what: &str) {
    check_profile(found, truth, what);
    check_bouts(found, truth, what);
    check_parts(found, truth, kinds, what);
}

fn walking(seconds: f64) -> Part {
    Part::Walk { seconds }
}

#[test]
fn a_halt_between_two_walks_is_left_out_and_the_walks_are_measured() {
    let params = ImuParams {
        seed: 71,
        parts: vec![walking(40.0), Part::Halt { seconds: 25.0 }, walking(40.0)],
        ..ImuParams::default()
    };
    let (found, truth) = measured(&params);
    check_all(&found, &truth, &[SegmentKind::Halt], "halt");
    assert_eq!(found.bouts.len(), 2);
}

#[test]
fn gaps_in_the_readings_end_bouts_and_are_not_refused() {
    let parts = vec![
        walking(30.0),
        Part::Gap { seconds: 1.2 },
        walking(30.0),
        Part::Gap { seconds: 0.4 },
        walking(30.0),
    ];
    let (found, truth) = measured(&ImuParams {
        seed: 72,
        parts,
        ..ImuParams::default()
    });
    check_all(&found, &truth, &[SegmentKind::Gap], "gaps");
}

#[test]
fn the_phone_put_in_place_and_taken_off_is_handling_at_both_ends() {
    for gyro in [false, true] {
        let parts = vec![
            Part::Handling { seconds: 6.0 },
            walking(60.0),
            Part::Handling { seconds: 5.0 },
        ];
        let (found, truth) = measured(&ImuParams {
            seed: 73,
            gyro,
            parts,
            ..ImuParams::default()
        });
        let what = format!("handling, gyroscope {gyro}");
        check_all(&found, &truth, &[SegmentKind::Handling], &what);
    }
}

#[test]
fn a_trot_and_a_clipped_canter_are_other_gaits_and_the_walks_beside_them_are_measured() {
    let parts = vec![
        walking(40.0),
        Part::Trot {
            seconds: 20.0,
            stride_hz: 1.4,
        },
        Part::Canter {
            seconds: 15.0,
            stride_hz: 1.9,
        },
        walking(30.0),
    ];
    // Flat on the saddle, so that the canter's peaks (above 2 g) reach the range of one axis.
    let params = ImuParams {
        seed: 74,
        parts,
        range_g: Some(2.0),
        upright: true,
        ..ImuParams::default()
    };
    let (found, truth) = measured(&params);
    check_profile(&found, &truth, "gaits");
    check_bouts(&found, &truth, "gaits");
    // The trot is another gait; the canter, clipped at every peak, a clipped stretch (never
    // measured, whatever it was).
    let mut canter_clipped = truth.clone();
    canter_clipped.parts[2].2 = SegmentKind::Clipped;
    check_parts(
        &found,
        &canter_clipped,
        &[SegmentKind::OtherGait, SegmentKind::Clipped],
        "gaits",
    );
}

#[test]
fn a_lean_on_a_circle_is_a_walk() {
    for gyro in [false, true] {
        let parts = vec![
            walking(25.0),
            Part::Circle {
                seconds: 40.0,
                lean_deg: 6.0,
                turn_deg_s: 15.0,
            },
            walking(25.0),
        ];
        let (found, truth) = measured(&ImuParams {
            seed: 75,
            gyro,
            parts,
            ..ImuParams::default()
        });
        let what = format!("circle, gyroscope {gyro}");
        check_profile(&found, &truth, &what);
        assert_eq!(found.bouts.len(), 1, "{what}: {:?}", found.segments);
        check_bouts(&found, &truth, &what);
    }
}

#[test]
fn a_sharp_turn_with_a_gyroscope_ends_a_bout() {
    let parts = vec![
        walking(30.0),
        Part::Turn {
            seconds: 4.0,
            degrees: 180.0,
        },
        walking(30.0),
    ];
    let (found, truth) = measured(&ImuParams {
        seed: 76,
        gyro: true,
        parts,
        ..ImuParams::default()
    });
    check_all(&found, &truth, &[SegmentKind::Turn], "turn");
}

#[test]
fn a_symmetric_walk_is_measured_at_its_stride_not_its_step() {
    // The halves alike: the vertical repeats at the step as well as at the stride. The
    // side-to-side sway (and the twist, with a gyroscope) repeat only at the stride.
    for (seed, gyro, stride_hz) in [
        (77, false, 0.82),
        (78, true, 0.85),
        (79, false, 0.6),
        (80, true, 1.1),
    ] {
        let params = ImuParams {
            seed,
            gyro,
            stride_hz,
            asymmetry: 0.02,
            list_deg: 2.0,
            twist_deg: 3.0,
            ..ImuParams::default()
        };
        let (found, truth) = measured(&params);
        check_profile(
            &found,
            &truth,
            &format!("symmetric at {stride_hz} Hz, gyroscope {gyro}"),
        );
    }
}

#[test]
fn a_phone_drifting_on_the_saddle_is_followed() {
    let params = ImuParams {
        seed: 81,
        drift_deg_per_min: 8.0,
        seconds: 120.0,
        ..ImuParams::default()
    };
    let (found, truth) = measured(&params);
    check_profile(&found, &truth, "drift");
    assert_eq!(found.bouts.len(), 1, "{:?}", found.segments);
}

/// A part of a random mixture: what may come between walks.
fn interlude() -> impl Strategy<Value = Part> {
    prop_oneof![
        (8.0..30.0f64).prop_map(|seconds| Part::Halt { seconds }),
        (0.3..2.0f64).prop_map(|seconds| Part::Gap { seconds }),
        (3.0..8.0f64).prop_map(|seconds| Part::Handling { seconds }),
        (8.0..20.0f64, 1.25..1.6f64)
            .prop_map(|(seconds, stride_hz)| Part::Trot { seconds, stride_hz }),
        (6.0..15.0f64, 1.7..2.1f64)
            .prop_map(|(seconds, stride_hz)| Part::Canter { seconds, stride_hz }),
        (20.0..40.0f64, 2.0..7.0f64, 8.0..18.0f64).prop_map(|(seconds, lean_deg, turn_deg_s)| {
            Part::Circle {
                seconds,
                lean_deg,
                turn_deg_s,
            }
        }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]

    /// Walks of 25–50 s with random parts between them, random phones and paces: the walks'
    /// profile and stride frequency, and each walk found where it was.
    #[test]
    fn random_mixtures_are_measured_from_their_walks(
        seed in 0u64..10_000,
        stride_hz in 0.65..1.05f64,
        walks in proptest::collection::vec(25.0..50.0f64, 2..4),
        between in proptest::collection::vec(interlude(), 3),
        gyro in any::<bool>(),
        asymmetry in 0.0..1.0f64,
    ) {
        let mut parts = Vec::new();
        for (k, w) in walks.iter().enumerate() {
            parts.push(walking(*w));
            if k + 1 < walks.len() {
                parts.push(between[k]);
            }
        }
        let params = ImuParams { seed, stride_hz, gyro, asymmetry, list_deg: 2.0, twist_deg: 3.0, parts, range_g: Some(2.0), ..ImuParams::default() };
        let (found, truth) = measured(&params);
        let what = format!("{params:?}");
        check_profile(&found, &truth, &what);
        check_bouts(&found, &truth, &what);
    }
}
