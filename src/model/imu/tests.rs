//! The whole analysis on recordings made from a known back-force profile: the profile, its
//! peak, the stride frequency and the mean are recovered, whatever the phone's orientation,
//! gain and noise, within the tolerances of docs/model.md#field-measurement.

use std::f64::consts::PI;

use nalgebra::Rotation3;
use proptest::prelude::*;

use super::test_support::assert_profile_near;
use super::*;
use crate::model::STANDARD_GRAVITY_M_S2 as G;

/// The true vertical acceleration at stride phase `p` (0..1): two rises per stride, the
/// halves a little unequal, m/s² (RMS near 1, as published saddle recordings at the walk).
fn truth_av(p: f64) -> f64 {
    let w = 2.0 * PI * p;
    1.2 * (2.0 * w).sin() + 0.3 * (w + 0.5).sin() + 0.25 * (4.0 * w + 1.0).cos()
}

/// The true horizontal acceleration: fore-aft twice per stride, side to side once.
fn truth_horizontal(p: f64) -> (f64, f64) {
    let w = 2.0 * PI * p;
    (0.8 * (2.0 * w + 1.2).sin(), 0.4 * (w - 0.3).sin())
}

struct Phone {
    rot: Rotation3<f64>,
    gain: f64,
    noise: f64,
    in_g: bool,
}

/// `seconds` of walking at stride frequency `f` seen by `phone` at `fs`, with Gaussian-ish
/// noise of SD `phone.noise` m/s² (a sum of uniforms from a fixed LCG, so it repeats).
fn record(f: f64, fs: f64, seconds: f64, phone: &Phone) -> Recording {
    let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
    let mut uniform = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let acc = (0..(fs * seconds) as usize)
        .map(|i| {
            let p = (f * i as f64 / fs).fract();
            let (ap, ml) = truth_horizontal(p);
            let world = Vec3::new(ap, ml, G + truth_av(p));
            let mut n = Vec3::zeros();
            for k in 0..3 {
                n[k] = phone.noise * (uniform() + uniform() + uniform()) * 2.0;
            }
            let read = phone.rot.inverse() * world * phone.gain + n;
            if phone.in_g {
                read / G
            } else {
                read
            }
        })
        .collect();
    Recording {
        fs_hz: fs,
        acc,
        gravity: None,
        gyro: None,
        gaps: Vec::new(),
        clipped: Vec::new(),
    }
}

/// The true 12 kg profile on the 100-point grid, phase 0 at its lowest point: the trough
/// of `truth_av` looked for at every millionth of the stride.
fn truth_profile() -> Vec<f64> {
    let trough = (0..1_000_000u32)
        .map(|i| f64::from(i) / 1e6)
        .min_by(|a, b| truth_av(*a).total_cmp(&truth_av(*b)))
        .expect("a stride");
    (0..100)
        .map(|i| 12.0 * (G + truth_av(trough + i as f64 / 100.0)))
        .collect()
}

/// `found` against the truth of a walk at `f` strides a second
/// ([`assert_profile_near`]), its peak above its mean, and its 101 points closed.
fn check(found: &ImuProfile, f: f64) {
    assert_profile_near(found, &truth_profile(), f, "the made-up walk");
    assert!(
        found.metrics.peak_n >= found.metrics.mean_n,
        "no peak below the weight it carries"
    );
    assert_eq!(found.force_n.len(), 101);
    assert_eq!(found.force_n[0], found.force_n[100]);
}

#[test]
fn a_phone_upright_on_the_saddle_gives_the_profile() {
    let phone = Phone {
        rot: Rotation3::identity(),
        gain: 1.0,
        noise: 0.0,
        in_g: false,
    };
    let found = analyse(&record(0.8, 100.0, 90.0, &phone)).unwrap().profile;
    check(&found, 0.8);
    // 90 s at 0.8 Hz: 72 strides, less the part of one at the end.
    assert!((70..=72).contains(&found.strides), "{}", found.strides);
    assert!(found.warnings.is_empty(), "{:?}", found.warnings);
    assert!(found.stride_regularity > 0.95 && found.stride_regularity > found.step_regularity);
    // Twice-integrated truth: the range of Σ −A_k/ω_k² · (…) over the stride.
    let stride_s = 1.0 / 0.8;
    let d = profile::displacement(
        &(0..100)
            .map(|i| truth_av(i as f64 / 100.0))
            .collect::<Vec<_>>(),
        stride_s,
    );
    let expected_mm = 1000.0 * profile::range(&d);
    assert!(
        (found.vertical_range_mm - expected_mm).abs() < 0.03 * expected_mm,
        "{} vs {expected_mm}",
        found.vertical_range_mm
    );
}

#[test]
fn readings_in_g_are_converted_and_said_so() {
    let phone = Phone {
        rot: Rotation3::from_euler_angles(0.3, 2.0, -1.0),
        gain: 1.02,
        noise: 0.05,
        in_g: true,
    };
    let found = analyse(&record(1.0, 50.0, 60.0, &phone)).unwrap().profile;
    check(&found, 1.0);
    assert_eq!(found.unit, vertical::AccelerationUnit::StandardGravity);
    assert!(found.warnings.iter().any(|w| w.contains("in g")));
    assert!(
        (found.sensor_gain - 1.02).abs() < 2e-3,
        "{}",
        found.sensor_gain
    );
}

#[test]
fn bad_recordings_are_refused_with_the_reason() {
    let upright = Phone {
        rot: Rotation3::identity(),
        gain: 1.0,
        noise: 0.0,
        in_g: false,
    };
    let slow = analyse(&record(0.8, 20.0, 60.0, &upright)).unwrap_err();
    assert!(matches!(slow, ImuError::RateTooLow { .. }), "{slow}");
    let short = analyse(&record(0.8, 100.0, 10.0, &upright)).unwrap_err();
    assert!(
        matches!(short, ImuError::NoWalk { strides: 6..=7, .. }),
        "{short}"
    );
    assert!(short.to_string().contains("0–10 s: steady walk"), "{short}");
    // A trot: strides at 1.4 Hz with four times the motion.
    let mut trot = record(1.4, 100.0, 60.0, &upright);
    for a in &mut trot.acc {
        a.z = G + (a.z - G) * 4.0;
    }
    let e = analyse(&trot).unwrap_err();
    assert!(matches!(e, ImuError::NoWalk { strides: 0, .. }), "{e}");
    assert!(
        e.to_string()
            .contains("0–60 s: another gait (trot or canter)"),
        "{e}"
    );
    let mg = Recording {
        fs_hz: 100.0,
        acc: vec![Vec3::new(0.0, 0.0, 1000.0); 6000],
        gravity: None,
        gyro: None,
        gaps: Vec::new(),
        clipped: Vec::new(),
    };
    assert!(matches!(analyse(&mg), Err(ImuError::Magnitude { .. })));
}

#[test]
fn a_phone_that_turns_slowly_on_the_saddle_is_followed_and_said_so() {
    // The phone turning 30° on the saddle over 90 s: no handling (a third of a degree a
    // second), the up direction followed over three strides at a time.
    let upright = Phone {
        rot: Rotation3::identity(),
        gain: 1.0,
        noise: 0.0,
        in_g: false,
    };
    let mut slipping = record(0.8, 100.0, 90.0, &upright);
    let n = slipping.acc.len() as f64;
    for (i, a) in slipping.acc.iter_mut().enumerate() {
        *a = Rotation3::from_euler_angles(0.0, (30.0 * i as f64 / n).to_radians(), 0.0) * *a;
    }
    let found = analyse(&slipping).unwrap();
    assert_eq!(found.segments.len(), 1, "{:?}", found.segments);
    check(&found.profile, 0.8);
    assert!(
        found
            .profile
            .warnings
            .iter()
            .any(|w| w.contains("orientation changed by")),
        "{:?}",
        found.profile.warnings
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Any orientation, a gain within 3 %, noise up to 0.15 m/s², a stride of 0.6–1.2 Hz.
    #[test]
    fn any_orientation_and_noise(
        roll in -PI..PI, pitch in -PI / 2.0..PI / 2.0, yaw in -PI..PI,
        gain in 0.97..1.03f64, noise in 0.0..0.15f64, f in 0.6..1.2f64,
    ) {
        let phone = Phone { rot: Rotation3::from_euler_angles(roll, pitch, yaw), gain, noise, in_g: false };
        let found = analyse(&record(f, 100.0, 60.0, &phone)).unwrap().profile;
        check(&found, f);
    }
}
