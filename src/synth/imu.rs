//! Synthetic phone recordings with a known truth (issue 15, docs/model.md#field-measurement):
//! a back-force profile under the 12 kg reference load, its vertical acceleration
//! `a_v = F/m − g` with fore-aft and side-to-side motion, seen by a phone held in a random
//! fixed orientation with a gain error and noise, written in each app's layout
//! ([`crate::ingest::imu::ImuFormat`]). The truth comes back beside the file, so tests can
//! check the reader and the analysis against it.

use std::f64::consts::PI;
use std::io::Write;

use nalgebra::Rotation3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::ingest::imu::{ImuFormat, Platform};
use crate::model::imu::{Vec3, REFERENCE_LOAD_KG};
use crate::model::STANDARD_GRAVITY_M_S2 as G;

/// What to record.
#[derive(Debug, Clone)]
pub struct ImuParams {
    pub seed: u64,
    pub format: ImuFormat,
    pub seconds: f64,
    pub fs_hz: f64,
    pub stride_hz: f64,
    /// Noise SD on each axis, m/s².
    pub noise_m_s2: f64,
    /// Readings in g instead of m/s² (the plain format only; the apps write m/s²).
    pub in_g: bool,
    /// The saddle's pitching, degrees either side, twice per stride (with each step), which
    /// the phone follows; 0 keeps the phone's orientation fixed.
    pub pitch_deg: f64,
    /// Write the gyroscope: the plain format's `gyr_*_rad_s` columns, Sensor Logger's
    /// `Gyroscope.csv`. Xsens DOT always writes its `Gyr_*` columns.
    pub gyro: bool,
    /// Noise SD of the gyroscope on each axis, rad/s.
    pub gyro_noise_rad_s: f64,
    /// A constant bias of the gyroscope, rad/s, in a random direction (a phone's calibrated
    /// gyroscope keeps about 0.1°/s).
    pub gyro_bias_rad_s: f64,
    /// The phone's platform (Sensor Logger): an iPhone's readings carry the opposite sign
    /// unless `standardised`.
    pub platform: Platform,
    pub standardised: bool,
}

impl Default for ImuParams {
    fn default() -> Self {
        ImuParams {
            seed: 1,
            format: ImuFormat::Plain,
            seconds: 90.0,
            fs_hz: 100.0,
            stride_hz: 0.8,
            noise_m_s2: 0.05,
            in_g: false,
            pitch_deg: 0.0,
            gyro: false,
            gyro_noise_rad_s: 0.005,
            gyro_bias_rad_s: 0.002,
            platform: Platform::Android,
            standardised: false,
        }
    }
}

/// The truth of a recording.
#[derive(Debug, Clone)]
pub struct ImuTruth {
    /// The 12 kg force over one stride, N, 100 points from phase 0.
    pub force_n: Vec<f64>,
    pub stride_hz: f64,
    pub gain: f64,
    /// The fore-aft and side-to-side travel of the load over a stride, mm (peak to trough).
    pub ap_range_mm: f64,
    pub ml_range_mm: f64,
}

/// The vertical acceleration of the load at stride phase `p`, m/s²: two rises per stride,
/// the halves a little unequal (RMS near 1 m/s², as saddle recordings at the walk).
pub fn vertical_at(p: f64) -> f64 {
    let w = 2.0 * PI * p;
    1.2 * (2.0 * w).sin() + 0.3 * (w + 0.5).sin() + 0.25 * (4.0 * w + 1.0).cos()
}

/// The 12 kg force over one stride of [`vertical_at`], 100 points, phase 0 at its lowest
/// force as the analysis puts it (docs/model.md#field-measurement): the trough found by
/// looking at every 100,000th of the stride, so to a thousandth of a point.
pub fn force_from_trough() -> Vec<f64> {
    const LOOK: usize = 100_000;
    let trough = (0..LOOK)
        .map(|i| i as f64 / LOOK as f64)
        .min_by(|a, b| vertical_at(*a).total_cmp(&vertical_at(*b)))
        .unwrap_or(0.0);
    (0..100).map(|i| REFERENCE_LOAD_KG * (G + vertical_at(trough + i as f64 / 100.0))).collect()
}

/// Amplitudes of the fore-aft (twice per stride) and side-to-side (once) acceleration, m/s².
const AP_M_S2: f64 = 0.8;
const ML_M_S2: f64 = 0.4;

/// Fore-aft and side-to-side acceleration at stride phase `p`, m/s².
fn horizontal_at(p: f64) -> (f64, f64) {
    let w = 2.0 * PI * p;
    (AP_M_S2 * (2.0 * w + 1.2).sin(), ML_M_S2 * (w - 0.3).sin())
}

/// The saddle's pitch at stride phase `p`, radians, and its rate, rad/s.
fn pitch_at(p: f64, amplitude_rad: f64, stride_hz: f64) -> (f64, f64) {
    let w = 2.0 * PI * (2.0 * p) + 0.7;
    (amplitude_rad * w.sin(), amplitude_rad * 2.0 * PI * 2.0 * stride_hz * w.cos())
}

/// One reading as the phone sees it: acceleration with gravity, the gravity it senses
/// (an app's gravity channel: exact, of gravity's magnitude), and its rotation rate, all in
/// its own frame and Android's convention.
#[derive(Debug, Clone, Copy)]
pub struct Reading {
    pub t: f64,
    pub acc: Vec3,
    pub gravity: Vec3,
    pub gyro: Vec3,
}

/// The readings of a recording with `params`, and its truth.
pub fn readings(params: &ImuParams) -> (Vec<Reading>, ImuTruth) {
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let rot = Rotation3::from_euler_angles(
        rng.random_range(-PI..PI),
        rng.random_range(-PI / 2.0..PI / 2.0),
        rng.random_range(-PI..PI),
    );
    let gain = rng.random_range(0.98..1.02);
    let noise = Normal::new(0.0, params.noise_m_s2.max(0.0)).expect("a finite SD");
    let gyro_noise = Normal::new(0.0, params.gyro_noise_rad_s.max(0.0)).expect("a finite SD");
    // The gyroscope's noise from its own stream, so the accelerometer's readings of a seed
    // are the same with or without it.
    let mut gyro_rng = ChaCha8Rng::seed_from_u64(params.seed ^ 0x9E37_79B9_7F4A_7C15);
    let bias = {
        let unit = Normal::new(0.0, 1.0).expect("a finite SD");
        let d = Vec3::new(unit.sample(&mut gyro_rng), unit.sample(&mut gyro_rng), unit.sample(&mut gyro_rng));
        d.normalize() * params.gyro_bias_rad_s
    };
    let n = (params.seconds * params.fs_hz) as usize;
    let mut rows = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 / params.fs_hz;
        let p = (params.stride_hz * t).fract();
        let (ap, ml) = horizontal_at(p);
        let (pitch, pitch_rate) = pitch_at(p, params.pitch_deg.to_radians(), params.stride_hz);
        // The phone's frame in the world: the saddle's pitch (about the side-to-side axis),
        // then the phone's fixed orientation on the saddle.
        let to_phone = (Rotation3::from_axis_angle(&Vec3::y_axis(), pitch) * rot).inverse();
        let world = Vec3::new(ap, ml, G + vertical_at(p));
        let mut acc = to_phone * world * gain;
        let mut gyro = rot.inverse() * Vec3::new(0.0, pitch_rate, 0.0) + bias;
        for k in 0..3 {
            acc[k] += noise.sample(&mut rng);
            gyro[k] += gyro_noise.sample(&mut gyro_rng);
        }
        let gravity = to_phone * Vec3::new(0.0, 0.0, G);
        rows.push(Reading { t, acc, gravity, gyro });
    }
    let two_pi_f = 2.0 * PI * params.stride_hz;
    let truth = ImuTruth {
        force_n: force_from_trough(),
        stride_hz: params.stride_hz,
        gain,
        // A sinusoid of amplitude A at ω travels A/ω² either side.
        ap_range_mm: 1000.0 * 2.0 * AP_M_S2 / (2.0 * two_pi_f).powi(2),
        ml_range_mm: 1000.0 * 2.0 * ML_M_S2 / two_pi_f.powi(2),
    };
    (rows, truth)
}

/// A recording in `params.format`'s CSV layout, and its truth.
pub fn recording(params: &ImuParams) -> (String, ImuTruth) {
    let (rows, truth) = readings(params);
    let mut rows = rows;
    if params.in_g {
        for r in &mut rows {
            r.acc /= G;
        }
    }
    (layout(params.format, &rows, params.gyro), truth)
}

/// Which zip export to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ZipLayout {
    /// phyphox's experiment export: `Raw Data.csv` and `meta/`.
    Phyphox,
    /// Sensor Logger's folder with `TotalAcceleration.csv` (and `Gravity.csv`).
    SensorLoggerTotal,
    /// Sensor Logger's folder with `Accelerometer.csv` (without gravity) and `Gravity.csv`.
    SensorLoggerPair,
}

/// A recording as an app's zip export, and its truth. Sensor Logger's folder has
/// `Metadata.csv` naming `params.platform`, `Gyroscope.csv` when `params.gyro`, and the
/// platform's own signs.
pub fn zip_export(params: &ImuParams, layout_of: ZipLayout) -> (Vec<u8>, ImuTruth) {
    let (rows, truth) = readings(params);
    let mut files: Vec<(String, String)> = Vec::new();
    match layout_of {
        ZipLayout::Phyphox => {
            files.push(("Raw Data.csv".into(), layout(ImuFormat::Phyphox, &rows, false)));
            files.push(("meta/device.csv".into(), "\"property\",\"value\"\n\"deviceModel\",\"synthetic (horseback synth)\"\n".into()));
            files.push(("meta/time.csv".into(), "\"event\",\"experiment time\"\n\"START\",0.000000000E0\n".into()));
        }
        ZipLayout::SensorLoggerTotal | ZipLayout::SensorLoggerPair => {
            // An unstandardised iPhone writes every acceleration with the opposite sign.
            let sign = if params.platform == Platform::Ios && !params.standardised { -1.0 } else { 1.0 };
            let dir = "2026-12-16_10-00-00";
            let sensor = |f: &dyn Fn(&Reading) -> Vec3| logger_csv(&rows, f);
            if layout_of == ZipLayout::SensorLoggerTotal {
                files.push((format!("{dir}/TotalAcceleration.csv"), sensor(&|r| r.acc * sign)));
            } else {
                files.push((format!("{dir}/Accelerometer.csv"), sensor(&|r| (r.acc - r.gravity) * sign)));
            }
            files.push((format!("{dir}/Gravity.csv"), sensor(&|r| r.gravity * sign)));
            if params.gyro {
                files.push((format!("{dir}/Gyroscope.csv"), sensor(&|r| r.gyro)));
            }
            let platform = if params.platform == Platform::Ios { "ios" } else { "android" };
            files.push((
                format!("{dir}/Metadata.csv"),
                format!("version,device name,recording time,platform,standardisation\n3,synthetic (horseback synth),{dir},{platform},{}\n", params.standardised),
            ));
        }
    }
    (zip_of(&files), truth)
}

/// A zip of `files` (name, text), deflated as the apps write them.
pub fn zip_of(files: &[(String, String)]) -> Vec<u8> {
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for (name, text) in files {
        w.start_file(name.as_str(), options).expect("a zip in memory");
        w.write_all(text.as_bytes()).expect("a zip in memory");
    }
    w.finish().expect("a zip in memory").into_inner()
}

/// A sensor's readings in Sensor Logger's layout.
fn logger_csv(rows: &[Reading], value: &dyn Fn(&Reading) -> Vec3) -> String {
    let mut out = String::from("time,seconds_elapsed,z,y,x\n");
    for r in rows {
        let a = value(r);
        let ns = 1_765_000_000_000_000_000u64 + (r.t * 1e9).round() as u64;
        out.push_str(&format!("{ns},{},{},{},{}\n", r.t, a.z, a.y, a.x));
    }
    out
}

/// `rows` written as the app writes them; `gyro` adds the plain format's gyroscope columns.
fn layout(format: ImuFormat, rows: &[Reading], gyro: bool) -> String {
    let mut out = String::new();
    match format {
        ImuFormat::Phyphox => {
            out.push_str("\"Time (s)\";\"Acceleration x (m/s^2)\";\"Acceleration y (m/s^2)\";\"Acceleration z (m/s^2)\";\"Absolute acceleration (m/s^2)\"\n");
            for r in rows {
                let (t, a) = (r.t, r.acc);
                let line = format!("{t:.9E};{:.9E};{:.9E};{:.9E};{:.9E}\n", a.x, a.y, a.z, a.norm());
                out.push_str(&line.replace('.', ","));
            }
        }
        ImuFormat::SensorLogger => out = logger_csv(rows, &|r| r.acc),
        ImuFormat::XsensDot => {
            out.push_str("DeviceTag: synthetic (horseback synth)\nFirmware Version: 2.6.0\n");
            out.push_str("PacketCounter,SampleTimeFine,Acc_X,Acc_Y,Acc_Z,Gyr_X,Gyr_Y,Gyr_Z\n");
            for (i, r) in rows.iter().enumerate() {
                // The µs counter starts near its wrap, as a long-running sensor's does.
                let us = (4_290_000_000u64 + (r.t * 1e6).round() as u64) % (1u64 << 32);
                let (a, w) = (r.acc, r.gyro * (180.0 / PI));
                out.push_str(&format!("{i},{us},{},{},{},{},{},{}\n", a.x, a.y, a.z, w.x, w.y, w.z));
            }
        }
        ImuFormat::Plain => {
            out.push_str("time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2");
            out.push_str(if gyro { ",gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s\n" } else { "\n" });
            for r in rows {
                let a = r.acc;
                out.push_str(&format!("{},{},{},{}", r.t, a.x, a.y, a.z));
                if gyro {
                    out.push_str(&format!(",{},{},{}", r.gyro.x, r.gyro.y, r.gyro.z));
                }
                out.push('\n');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ingest::imu;
    use crate::model::imu::{analyse, analyse_with, ImuProfile, UpChoice, UP_CHOICE};

    /// The profile's RMS error against the truth, N, and the truth's peak.
    fn profile_error(found: &ImuProfile, truth: &ImuTruth) -> (f64, f64) {
        let want = &truth.force_n;
        let peak = want.iter().copied().fold(f64::MIN, f64::max);
        let rms = (found.force_n[..100].iter().zip(want).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / 100.0).sqrt();
        (rms, peak)
    }

    /// Check the tolerances against the truth, and the horizontal travel within 3 %.
    fn check(found: &ImuProfile, truth: &ImuTruth, what: &str) {
        let (rms, peak) = profile_error(found, truth);
        assert!(rms < 0.02 * peak, "{what}: profile RMS {rms:.3} N of a {peak:.1} N peak");
        assert!((found.metrics.peak_n - peak).abs() < 0.02 * peak, "{what}: peak {}", found.metrics.peak_n);
        let hz = found.metrics.stride_frequency_hz;
        assert!((hz - truth.stride_hz).abs() < 0.005 * truth.stride_hz, "{what}: {hz} Hz");
        let weight = REFERENCE_LOAD_KG * G;
        assert!((found.metrics.mean_n - weight).abs() < 0.005 * weight, "{what}: mean {}", found.metrics.mean_n);
        assert!((found.sensor_gain - truth.gain).abs() < 0.005, "{what}: gain {} vs {}", found.sensor_gain, truth.gain);
        if found.horizontal_source.is_none() {
            // The mean up cannot separate the saddle's pitching from fore-aft motion.
            assert_eq!((found.fore_aft_range_mm, found.side_to_side_range_mm), (None, None), "{what}");
            return;
        }
        let fore = found.fore_aft_range_mm.unwrap_or_else(|| panic!("{what}: no fore-aft travel"));
        let side = found.side_to_side_range_mm.unwrap_or_else(|| panic!("{what}: no side-to-side travel"));
        assert!((fore - truth.ap_range_mm).abs() < 0.03 * truth.ap_range_mm, "{what}: fore-aft {fore:.2} mm, truth {:.2}", truth.ap_range_mm);
        assert!((side - truth.ml_range_mm).abs() < 0.03 * truth.ml_range_mm, "{what}: side {side:.2} mm, truth {:.2}", truth.ml_range_mm);
    }

    /// Read and analyse a CSV; check against the truth.
    fn recovered(params: &ImuParams) {
        let (text, truth) = recording(params);
        let file = imu::parse(text.as_bytes(), None).unwrap_or_else(|e| panic!("{params:?}: {e}"));
        assert_eq!(file.format, params.format);
        let found = analyse(&file.recording).unwrap_or_else(|e| panic!("{params:?}: {e}"));
        check(&found, &truth, &format!("{params:?}"));
    }

    #[test]
    fn every_format_is_read_and_its_profile_recovered() {
        for (seed, format) in ImuFormat::ALL.into_iter().enumerate() {
            recovered(&ImuParams { seed: seed as u64 + 10, format, ..ImuParams::default() });
        }
        // In g, at 50 Hz, a quicker walk.
        recovered(&ImuParams { seed: 3, in_g: true, fs_hz: 50.0, stride_hz: 1.1, ..ImuParams::default() });
        // Xsens DOT at its 60 Hz, a slow walk.
        recovered(&ImuParams { seed: 4, format: ImuFormat::XsensDot, fs_hz: 60.0, stride_hz: 0.65, ..ImuParams::default() });
        // The plain CSV with its gyroscope columns, the saddle pitching.
        recovered(&ImuParams { seed: 5, gyro: true, pitch_deg: 3.0, ..ImuParams::default() });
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
        for (i, (layout_of, platform, standardised, gyro)) in cases.into_iter().enumerate() {
            let params = ImuParams { seed: 40 + i as u64, platform, standardised, gyro, pitch_deg: 2.0, ..ImuParams::default() };
            let (zip, truth) = zip_export(&params, layout_of);
            let what = format!("{layout_of:?} {platform:?} standardised {standardised} gyro {gyro}");
            let file = imu::parse(&zip, None).unwrap_or_else(|e| panic!("{what}: {e}"));
            let turned = platform == Platform::Ios && !standardised;
            assert_eq!(file.export.notes.iter().any(|n| n.contains("iPhone")), turned, "{what}: {:?}", file.export.notes);
            if layout_of != ZipLayout::Phyphox {
                assert_eq!(file.export.platform, Some(platform), "{what}");
                assert_eq!(file.recording.gyro.is_some(), gyro, "{what}");
                assert!(file.recording.gravity.is_some(), "{what}");
            }
            let found = analyse(&file.recording).unwrap_or_else(|e| panic!("{what}: {e}"));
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
            let rec = imu::parse(text.as_bytes(), None).expect("a generated recording").recording;
            let found = analyse_with(&rec, choice).expect("a generated walk");
            let (rms, peak) = profile_error(&found, &truth);
            profile_e += 100.0 * rms / peak;
            let fore = found.fore_aft_range_mm.expect("a gyroscope gives the travel");
            let side = found.side_to_side_range_mm.expect("a gyroscope gives the travel");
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
                let low = errors(UpChoice { vertical_from_gyroscope: false, beta_rad_s: beta }, pitch);
                let gyro = errors(UpChoice { vertical_from_gyroscope: true, beta_rad_s: beta }, pitch);
                eprintln!("{beta:.3} | {pitch:.0} | {:.3}, {:.3} | {:.2} | {:.2}", low.0, gyro.0, low.1, low.2);
                low_sum += low.0;
                gyro_sum += gyro.0;
                travel_sum += low.1 + low.2;
                if beta == UP_CHOICE.beta_rad_s {
                    assert!(low.1 < 3.0 && low.2 < 3.0, "pitch {pitch}: fore-aft {:.2} %, side {:.2} %", low.1, low.2);
                }
            }
            totals.push((beta, low_sum, gyro_sum, travel_sum));
        }
        let chosen = totals.iter().find(|t| t.0 == UP_CHOICE.beta_rad_s).expect("the chosen gain is tried");
        assert_eq!(UP_CHOICE.vertical_from_gyroscope, chosen.2 < chosen.1, "profile error summed: low-pass {:.3}, filter {:.3}", chosen.1, chosen.2);
        let best = totals.iter().min_by(|a, b| a.3.total_cmp(&b.3)).expect("gains");
        assert_eq!(best.0, UP_CHOICE.beta_rad_s, "the travel's error is smallest at {} rad/s: {totals:?}", best.0);
    }
}
