//! The timeline's segments on made-up recordings: short runs joined, and halts, gaits,
//! handling, gaps and turns told apart.

use super::*;
use std::f64::consts::PI;

const G: f64 = crate::model::STANDARD_GRAVITY_M_S2;

/// `n` readings at `fs` Hz of a phone upright on a walk: 1.2 m/s² up and down at 1.6 Hz.
fn upright_walk(n: usize, fs: f64) -> Vec<Vec3> {
    (0..n)
        .map(|i| Vec3::new(0.0, 0.0, G + 1.2 * (2.0 * PI * 1.6 * i as f64 / fs).sin()))
        .collect()
}

/// `found`'s segments are of `kinds`, in order.
fn assert_kinds(found: &[Span], kinds: &[SegmentKind]) {
    let found_kinds: Vec<SegmentKind> = found.iter().map(|s| s.kind).collect();
    assert_eq!(found_kinds, kinds, "{found:?}");
}

/// Runs of short soft kinds go to their longer soft neighbour; hard kinds stay.
#[test]
fn short_runs_join_their_longer_neighbour_and_hard_kinds_stay() {
    use SegmentKind::*;
    let runs = vec![
        (0..10, Walk),
        (10..11, Halt),
        (11..30, Walk),
        (30..31, Gap),
        (31..32, Halt),
        (32..40, OtherGait),
    ];
    let got = absorb_short_runs(runs, 3);
    assert_eq!(got, vec![(0..30, Walk), (30..31, Gap), (31..40, OtherGait)]);
}

/// A phone lying still, then walking-like motion along one axis (RMS 0.85 m/s²), then a
/// trot's (6.4 m/s²), read in
/// a fixed orientation: halt, walk, other gait, with the changes placed within a quarter
/// of a second.
#[test]
fn halts_walks_and_other_gaits_are_told_by_their_motion() {
    let fs = 100.0;
    let up = Vec3::new(0.3, -0.5, 0.81).normalize();
    let acc: Vec<Vec3> = (0..(60.0 * fs) as usize)
        .map(|i| {
            let t = i as f64 / fs;
            let a = if t < 20.0 {
                0.0
            } else if t < 40.0 {
                1.2 * (2.0 * PI * 1.6 * t).sin()
            } else {
                9.0 * (2.0 * PI * 2.8 * t).sin()
            };
            up * (G + a)
        })
        .collect();
    let (found, _) = spans(&acc, None, fs, &[], &[]);
    assert_kinds(
        &found,
        &[SegmentKind::Halt, SegmentKind::Walk, SegmentKind::OtherGait],
    );
    assert!(
        (found[1].range.start as f64 / fs - 20.0).abs() < 0.25,
        "{found:?}"
    );
    assert!(
        (found[2].range.start as f64 / fs - 40.0).abs() < 0.25,
        "{found:?}"
    );
    assert_eq!(found[2].range.end, acc.len());
}

/// The phone turned by 90° in half a second in the middle of a walk: handling, between
/// two walks; a steady lean of 6° coming on over 4 s is not.
#[test]
fn the_phone_turned_is_handling_and_a_lean_is_not() {
    let fs = 100.0;
    let walk = |t: f64| 1.2 * (2.0 * PI * 1.6 * t).sin();
    let tilted = |deg: f64| Vec3::new(deg.to_radians().sin(), 0.0, deg.to_radians().cos());
    let acc: Vec<Vec3> = (0..(60.0 * fs) as usize)
        .map(|i| {
            let t = i as f64 / fs;
            let deg = (90.0 * (t - 30.0) / 0.5).clamp(0.0, 90.0);
            tilted(deg) * (G + walk(t))
        })
        .collect();
    let (found, _) = spans(&acc, None, fs, &[], &[]);
    assert_kinds(
        &found,
        &[SegmentKind::Walk, SegmentKind::Handling, SegmentKind::Walk],
    );
    let handling = &found[1].range;
    assert!(
        handling.start as f64 / fs > 28.0 && (handling.end as f64 / fs) < 33.0,
        "{found:?}"
    );
    let lean: Vec<Vec3> = (0..(60.0 * fs) as usize)
        .map(|i| {
            let t = i as f64 / fs;
            tilted((6.0 * (t - 30.0) / 4.0).clamp(0.0, 6.0)) * (G + walk(t))
        })
        .collect();
    let (found, _) = spans(&lean, None, fs, &[], &[]);
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(
        found[0],
        Span {
            range: 0..lean.len(),
            kind: SegmentKind::Walk
        }
    );
}

/// Gaps and clipped stretches are cut out exactly (a clipped one with its margin).
#[test]
fn gaps_and_clipped_stretches_are_segments_of_their_own() {
    let fs = 100.0;
    let acc = upright_walk(6000, fs);
    let (gap, clipped) = (2000..2150, 4000..4010);
    let (found, _) = spans(
        &acc,
        None,
        fs,
        std::slice::from_ref(&gap),
        std::slice::from_ref(&clipped),
    );
    use SegmentKind::*;
    assert_kinds(&found, &[Walk, Gap, Walk, Clipped, Walk]);
    assert_eq!(found[1].range, 2000..2152, "to whole blocks of 4 readings");
    assert_eq!(
        found[3].range,
        3948..4060,
        "half a second either side, to whole blocks"
    );
}

/// With a gyroscope, the heading turning at 60°/s for 3 s is a sharp turn; at 15°/s
/// (a circle) it is not.
#[test]
fn a_sharp_turn_is_told_from_a_circle_by_its_rate() {
    let fs = 100.0;
    let acc = upright_walk(6000, fs);
    let gyro: Vec<Vec3> = (0..6000)
        .map(|i| {
            let t = i as f64 / fs;
            let deg_s = if (30.0..33.0).contains(&t) {
                60.0
            } else {
                15.0
            };
            Vec3::new(0.01, -0.02, f64::to_radians(deg_s))
        })
        .collect();
    let (found, _) = spans(&acc, Some(&gyro), fs, &[], &[]);
    assert_kinds(
        &found,
        &[SegmentKind::Walk, SegmentKind::Turn, SegmentKind::Walk],
    );
    let turn = &found[1].range;
    assert!(
        (turn.start as f64 / fs - 30.0).abs() < 1.0 && (turn.end as f64 / fs - 33.0).abs() < 1.0,
        "{found:?}"
    );
}
