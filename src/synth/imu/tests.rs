//! The generator's recordings read and analysed against their truth.

use super::export::{recording, zip_export, ZipLayout};
use super::*;
use crate::ingest::imu;
use crate::model::imu::test_support::assert_profile_near;
use crate::model::imu::{analyse, analyse_with, ImuProfile, UpChoice, UP_CHOICE};
use crate::model::stats::rmse;

/// The profile's RMS error against the truth, N, and the truth's peak.
fn profile_error(found: &ImuProfile, truth: &ImuTruth) -> (f64, f64) {
    let want = &truth.force_n;
    let peak = want.iter().copied().fold(f64::MIN, f64::max);
    let rms = rmse(&found.force_n[..100], want);
    (rms, peak)
}

/// Check a profile against the truth: its RMS error and peak within 2 % of the peak, the
/// stride frequency and the mean force within 0.5 %, the sensor gain within 0.005, and the
/// horizontal travel within 3 %.
fn check(found: &ImuProfile, truth: &ImuTruth, what: &str) {
    assert_profile_near(found, &truth.force_n, truth.stride_hz, what);
    assert!(
        (found.sensor_gain - truth.gain).abs() < 0.005,
        "{what}: gain {} vs {}",
        found.sensor_gain,
        truth.gain
    );
    if found.horizontal_source.is_none() {
        // The mean up cannot separate the saddle's pitching from fore-aft motion.
        assert_eq!(
            (found.fore_aft_range_mm, found.side_to_side_range_mm),
            (None, None),
            "{what}"
        );
        return;
    }
    let fore = found
        .fore_aft_range_mm
        .unwrap_or_else(|| panic!("{what}: no fore-aft travel"));
    let side = found
        .side_to_side_range_mm
        .unwrap_or_else(|| panic!("{what}: no side-to-side travel"));
    assert!(
        (fore - truth.ap_range_mm).abs() < 0.03 * truth.ap_range_mm,
        "{what}: fore-aft {fore:.2} mm, truth {:.2}",
        truth.ap_range_mm
    );
    assert!(
        (side - truth.ml_range_mm).abs() < 0.03 * truth.ml_range_mm,
        "{what}: side {side:.2} mm, truth {:.2}",
        truth.ml_range_mm
    );
}

/// Read and analyse a CSV; check against the truth.
fn recovered(params: &ImuParams) {
    let (text, truth) = recording(params);
    let file = imu::parse(text.as_bytes(), None).unwrap_or_else(|e| panic!("{params:?}: {e}"));
    assert_eq!(file.format, params.format);
    let found = analyse(&file.recording)
        .unwrap_or_else(|e| panic!("{params:?}: {e}"))
        .profile;
    check(&found, &truth, &format!("{params:?}"));
}

#[test]
fn every_format_is_read_and_its_profile_recovered() {
    for (seed, format) in ImuFormat::ALL.into_iter().enumerate() {
        recovered(&ImuParams {
            seed: seed as u64 + 10,
            format,
            ..ImuParams::default()
        });
    }
    // In g, at 50 Hz, a quicker walk.
    recovered(&ImuParams {
        seed: 3,
        in_g: true,
        fs_hz: 50.0,
        stride_hz: 1.1,
        ..ImuParams::default()
    });
    // Xsens DOT at its 60 Hz, a slow walk.
    recovered(&ImuParams {
        seed: 4,
        format: ImuFormat::XsensDot,
        fs_hz: 60.0,
        stride_hz: 0.65,
        ..ImuParams::default()
    });
    // The plain CSV with its gyroscope columns, the saddle pitching.
    recovered(&ImuParams {
        seed: 5,
        gyro: true,
        pitch_deg: 3.0,
        ..ImuParams::default()
    });
}

/// The zip export of a walk with the saddle pitching 2° (`seed`, and the layout, platform,
/// standardisation and gyroscope of `case`) read back; its truth; and the words the
/// assertions name the case by.
fn read_zip_export(
    seed: u64,
    (layout_of, platform, standardised, gyro): (ZipLayout, Platform, bool, bool),
) -> (imu::ImuFile, ImuTruth, String) {
    let params = ImuParams {
        seed,
        platform,
        standardised,
        gyro,
        pitch_deg: 2.0,
        ..ImuParams::default()
    };
    let (zip, truth) = zip_export(&params, layout_of);
    let what = format!("{layout_of:?} {platform:?} standardised {standardised} gyro {gyro}");
    let file = imu::parse(&zip, None).unwrap_or_else(|e| panic!("{what}: {e}"));
    (file, truth, what)
}

#[test]
fn every_zip_export_is_read_and_its_profile_recovered() {
    let cases = [
        (ZipLayout::Phyphox, Platform::Android, false, false),
        (ZipLayout::SensorLoggerTotal, Platform::Android, false, true),
        (ZipLayout::SensorLoggerTotal, Platform::Ios, false, false),
        (ZipLayout::SensorLoggerPair, Platform::Ios, false, true),
        (ZipLayout::SensorLoggerPair, Platform::Ios, true, false),
        (ZipLayout::SensorLoggerPair, Platform::Android, false, true),
    ];
    for (i, case) in cases.into_iter().enumerate() {
        let (layout_of, platform, standardised, gyro) = case;
        let (file, truth, what) = read_zip_export(40 + i as u64, case);
        let turned = platform == Platform::Ios && !standardised;
        assert_eq!(
            file.export.notes.iter().any(|n| n.contains("iPhone")),
            turned,
            "{what}: {:?}",
            file.export.notes
        );
        if layout_of != ZipLayout::Phyphox {
            assert_eq!(file.export.platform, Some(platform), "{what}");
            assert_eq!(file.recording.gyro.is_some(), gyro, "{what}");
            assert!(file.recording.gravity.is_some(), "{what}");
        }
        let found = analyse(&file.recording)
            .unwrap_or_else(|e| panic!("{what}: {e}"))
            .profile;
        check(&found, &truth, &what);
    }
}

/// The mean errors over generated walks with the saddle pitching `pitch_deg` and a
/// gyroscope (three stride frequencies, two seeds each), analysed with `choice`: the
/// profile's RMS error, % of the peak, and the fore-aft and side-to-side travel's, %.
fn errors(choice: UpChoice, pitch_deg: f64) -> (f64, f64, f64) {
    let (mut profile_e, mut fore_e, mut side_e) = (0.0, 0.0, 0.0);
    let runs = 6;
    for k in 0..runs {
        let params = ImuParams {
            seed: 300 + k,
            gyro: true,
            pitch_deg,
            stride_hz: [0.65, 0.8, 1.0][k as usize % 3],
            ..ImuParams::default()
        };
        let (text, truth) = recording(&params);
        let rec = imu::parse(text.as_bytes(), None)
            .expect("a generated recording")
            .recording;
        let found = analyse_with(&rec, choice)
            .expect("a generated walk")
            .profile;
        let (rms, peak) = profile_error(&found, &truth);
        profile_e += 100.0 * rms / peak;
        let fore = found
            .fore_aft_range_mm
            .expect("a gyroscope gives the travel");
        let side = found
            .side_to_side_range_mm
            .expect("a gyroscope gives the travel");
        fore_e += 100.0 * (fore - truth.ap_range_mm).abs() / truth.ap_range_mm;
        side_e += 100.0 * (side - truth.ml_range_mm).abs() / truth.ml_range_mm;
    }
    let n = runs as f64;
    (profile_e / n, fore_e / n, side_e / n)
}

/// docs/model.md#gyroscope: the gyroscope's filter measured against the low-pass, over
/// walks with the saddle pitching 0–6° either side and a gyroscope with noise and bias.
/// [`UP_CHOICE`] must be what measured best: the vertical from the low-pass unless the
/// filter's profile error is lower, and the filter's gain the one (of those tried) with
/// the smallest error of the horizontal travel, which stays within 3 %.
#[test]
fn the_up_direction_is_found_the_way_that_measured_best_with_the_saddle_pitching() {
    let pitches = [0.0, 2.0, 4.0, 6.0];
    let betas = [0.003, UP_CHOICE.beta_rad_s, 0.033];
    eprintln!("gain rad/s | pitch ± deg | profile RMS, % of peak: low-pass, filter | fore-aft error % | side-to-side error %");
    let mut totals = Vec::new();
    for beta in betas {
        let (mut low_sum, mut gyro_sum, mut travel_sum) = (0.0, 0.0, 0.0);
        for pitch in pitches {
            let low = errors(
                UpChoice {
                    vertical_from_gyroscope: false,
                    beta_rad_s: beta,
                },
                pitch,
            );
            let gyro = errors(
                UpChoice {
                    vertical_from_gyroscope: true,
                    beta_rad_s: beta,
                },
                pitch,
            );
            eprintln!(
                "{beta:.3} | {pitch:.0} | {:.3}, {:.3} | {:.2} | {:.2}",
                low.0, gyro.0, low.1, low.2
            );
            low_sum += low.0;
            gyro_sum += gyro.0;
            travel_sum += low.1 + low.2;
            if beta == UP_CHOICE.beta_rad_s {
                assert!(
                    low.1 < 3.0 && low.2 < 3.0,
                    "pitch {pitch}: fore-aft {:.2} %, side {:.2} %",
                    low.1,
                    low.2
                );
            }
        }
        totals.push((beta, low_sum, gyro_sum, travel_sum));
    }
    let chosen = totals
        .iter()
        .find(|t| t.0 == UP_CHOICE.beta_rad_s)
        .expect("the chosen gain is tried");
    assert_eq!(
        UP_CHOICE.vertical_from_gyroscope,
        chosen.2 < chosen.1,
        "profile error summed: low-pass {:.3}, filter {:.3}",
        chosen.1,
        chosen.2
    );
    let best = totals
        .iter()
        .min_by(|a, b| a.3.total_cmp(&b.3))
        .expect("gains");
    assert_eq!(
        best.0, UP_CHOICE.beta_rad_s,
        "the travel's error is smallest at {} rad/s: {totals:?}",
        best.0
    );
}

#[test]
fn the_newer_csv_layouts_are_read_and_their_profile_recovered() {
    use super::export::{recording_as, CsvLayout};
    // phyphox's experiments built from sensors on iOS and on Android (tabs, decimal
    // commas), and MT Manager's export with its sample time (the usual one, timed by its
    // packet counter, is among every format's above).
    let cases = [
        (CsvLayout::PhyphoxIos, ImuFormat::Phyphox),
        (CsvLayout::PhyphoxAndroidTabs, ImuFormat::Phyphox),
        (CsvLayout::XsensMtSampleTime, ImuFormat::XsensMt),
    ];
    for (i, (csv, format)) in cases.into_iter().enumerate() {
        let params = ImuParams {
            seed: 60 + i as u64,
            format,
            ..ImuParams::default()
        };
        let (text, truth) = recording_as(&params, csv);
        let file = imu::parse(text.as_bytes(), None).unwrap_or_else(|e| panic!("{csv:?}: {e}"));
        assert_eq!(file.format, format, "{csv:?}");
        assert_eq!(
            file.recording.gyro.is_some(),
            format == ImuFormat::XsensMt,
            "{csv:?}"
        );
        let found = analyse(&file.recording)
            .unwrap_or_else(|e| panic!("{csv:?}: {e}"))
            .profile;
        check(&found, &truth, &format!("{csv:?}"));
    }
    // MT Manager at 200 Hz for 6 minutes: its 16-bit packet counter wraps once.
    recovered(&ImuParams {
        seed: 63,
        format: ImuFormat::XsensMt,
        fs_hz: 200.0,
        seconds: 360.0,
        ..ImuParams::default()
    });
}

#[test]
fn the_newer_zip_layouts_are_read_and_their_profile_recovered() {
    let cases = [
        (ZipLayout::PhyphoxSensorsIos, Platform::Ios, false, true),
        (ZipLayout::PhyphoxSensorsIos, Platform::Ios, false, false),
        (
            ZipLayout::PhyphoxSensorsAndroid,
            Platform::Android,
            false,
            true,
        ),
        (
            ZipLayout::SensorLoggerUncalibrated,
            Platform::Ios,
            false,
            true,
        ),
        (
            ZipLayout::SensorLoggerUncalibrated,
            Platform::Ios,
            true,
            false,
        ),
        (
            ZipLayout::SensorLoggerUncalibrated,
            Platform::Android,
            false,
            true,
        ),
    ];
    for (i, case) in cases.into_iter().enumerate() {
        let (layout_of, _, _, gyro) = case;
        let (file, truth, what) = read_zip_export(70 + i as u64, case);
        assert_eq!(file.recording.gyro.is_some(), gyro, "{what}");
        assert!(
            file.recording.gravity.is_none(),
            "{what}: neither writes a gravity channel"
        );
        let main = match layout_of {
            ZipLayout::SensorLoggerUncalibrated => "AccelerometerUncalibrated.csv",
            _ => "Accelerometer.csv",
        };
        assert_eq!(file.export.files[0], main, "{what}");
        let found = analyse(&file.recording)
            .unwrap_or_else(|e| panic!("{what}: {e}"))
            .profile;
        check(&found, &truth, &what);
    }
}
