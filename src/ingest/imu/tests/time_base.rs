//! The time base of a single CSV export: gaps marked, a fast recording averaged down, the
//! clipped stretches marked, a jittery one resampled.

use super::super::grid::resample;
use super::*;

#[test]
fn a_gap_is_marked_on_the_time_base_and_bridged_by_a_straight_line() {
    // 100 Hz readings from 0 to 10 s with none from 4.00 to 5.50 s (exclusive): a pause
    // of 1.5 s, more than MAX_GAP_S, is a gap of the grid, not a refusal. A pause of
    // 0.2 s at 8 s is bridged as before.
    let head = "time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2\n";
    let mut text = head.to_string();
    for i in 0..=1000 {
        let t = i as f64 / 100.0;
        if (t > 4.0 && t < 5.5) || (t > 8.0 && t < 8.2) {
            continue;
        }
        text.push_str(&format!("{t},{t},0,9.8\n"));
    }
    let file = parse(text.as_bytes(), None).expect("a recording with a gap");
    let rec = &file.recording;
    assert!((rec.fs_hz - 100.0).abs() < 1e-6, "{}", rec.fs_hz);
    assert_eq!(rec.acc.len(), 1001, "the grid spans the gap");
    // The grid samples from the last reading before (4.00 s, sample 400) to the first
    // after (5.50 s, sample 550), both ends included.
    assert_eq!(rec.gaps, vec![400..551]);
    // The straight line across the gap: x is the time on both sides, so also between.
    assert!((rec.acc[475].x - 4.75).abs() < 1e-9, "{:?}", rec.acc[475]);
    assert!(rec.clipped.is_empty());
}

#[test]
fn a_fast_recording_is_analysed_at_200_hz_or_below_by_averaging_whole_groups() {
    for (fs, k) in [
        (25.0, 1),
        (100.0, 1),
        (200.0, 1),
        (208.0, 2),
        (400.0, 2),
        (500.0, 3),
        (1000.0, 5),
    ] {
        assert_eq!(averaged_by(fs), k, "{fs} Hz");
    }
    // 1000 Hz for 20 s: a ramp on x (a mean of k samples of a straight line is its value
    // at their middle time), and the walk's 20th harmonic, 20 Hz, on z, whose amplitude
    // a mean of 5 samples at 1 kHz keeps at sin(π·20·5/1000)/(5·sin(π·20/1000)) = 0.99342.
    let fs = 1000.0;
    let mut text = "time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2\n".to_string();
    for i in 0..20_000 {
        let t = i as f64 / fs;
        text.push_str(&format!(
            "{t:.3},{},0,{}\n",
            0.1 * t,
            9.81 + (2.0 * std::f64::consts::PI * 20.0 * t).sin()
        ));
    }
    let file = parse(text.as_bytes(), None).expect("reads");
    let rec = &file.recording;
    assert!(
        (file.sample_rate_hz - 1000.0).abs() < 1e-6,
        "the recording's own rate is reported: {}",
        file.sample_rate_hz
    );
    assert!((rec.fs_hz - 200.0).abs() < 1e-6, "{}", rec.fs_hz);
    assert_eq!(rec.acc.len(), 4000);
    for (m, a) in rec.acc.iter().enumerate() {
        let middle = (5 * m) as f64 / fs + 2.0 / fs;
        assert!(
            (a.x - 0.1 * middle).abs() < 1e-9,
            "sample {m}: {} against {}",
            a.x,
            0.1 * middle
        );
    }
    let amplitude = rec.acc[1000..3000]
        .iter()
        .map(|a| (a.z - 9.81).abs())
        .fold(0.0, f64::max);
    let expected = (std::f64::consts::PI * 0.1).sin() / (5.0 * (std::f64::consts::PI * 0.02).sin());
    assert!(
        (amplitude - expected).abs() < 2e-3,
        "{amplitude} against {expected}"
    );
}

#[test]
fn the_stretches_where_the_sensor_was_clipped_are_marked_and_the_rest_kept() {
    // A vertical axis of 9.81 + 12 sin(2π·1.6 t) m/s² cut off at 19.6 (a ±2 g sensor)
    // from 20 to 30 s only: every peak there sits at the cut for several readings, and
    // nowhere else does a reading reach it.
    let (fs, cut) = (100.0, 19.6);
    // The large motion from 20 s to `until`, elsewhere 1 m/s², all of it cut at `cut`.
    let recording = |until: f64| {
        let mut text = "time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2\n".to_string();
        for i in 0..5000 {
            let t = i as f64 / fs;
            let amplitude = if (20.0..until).contains(&t) {
                12.0
            } else {
                1.0
            };
            let z = (9.81 + amplitude * (2.0 * std::f64::consts::PI * 1.6 * t).sin()).min(cut);
            text.push_str(&format!("{t},0.1,0.2,{z}\n"));
        }
        text
    };
    let text = recording(30.0);
    let rec = parse(text.as_bytes(), None)
        .expect("clipped stretches are marked, not refused")
        .recording;
    assert_eq!(rec.acc.len(), 5000);
    // 16 peaks in the 10 s at 1.6 Hz, each a stretch of its own within 20–30 s.
    assert_eq!(rec.clipped.len(), 16, "{:?}", rec.clipped);
    for r in &rec.clipped {
        assert!(r.start >= 2000 && r.end <= 3001 && r.len() >= 3, "{r:?}");
        assert!(
            rec.acc[r.start..r.end]
                .iter()
                .all(|a| (a.z - cut).abs() < 1e-9),
            "{r:?}"
        );
    }
    assert!(rec.gaps.is_empty());
    // Two flat tops are not enough to call the sensor clipped: the large motion only from
    // 20 to 21.25 s, where the sine peaks twice (at 20.16 and 20.78 s).
    let rec = parse(recording(21.25).as_bytes(), None)
        .expect("a recording")
        .recording;
    assert!(rec.clipped.is_empty(), "{:?}", rec.clipped);
}

#[test]
fn a_jittery_time_base_is_resampled_onto_a_steady_one() {
    let t: Vec<f64> = (0..200)
        .map(|i| i as f64 * 0.01 + if i % 2 == 1 { 0.002 } else { 0.0 })
        .collect();
    let acc: Vec<Vec3> = t.iter().map(|&x| Vec3::new(x, 2.0 * x, 9.8)).collect();
    let out = resample(&t, &acc, 100.0);
    for (k, a) in out.iter().enumerate() {
        let at = k as f64 / 100.0;
        assert!(
            (a.x - at).abs() < 1e-12 && (a.y - 2.0 * at).abs() < 1e-12,
            "{k}: {a:?}"
        );
    }
}
