//! The generator's recordings written in each app's layout (docs/trial-format.md#phone-recordings):
//! a CSV export ([`recording`], or [`recording_as`] for an app's other layouts) or a zip
//! ([`zip_export`]), from the readings of [`super::readings`].

use std::f64::consts::PI;
use std::io::Write;

use super::{readings, ImuParams, ImuTruth, Reading};
use crate::ingest::imu::{ImuFormat, Platform};
use crate::model::imu::Vec3;
use crate::model::STANDARD_GRAVITY_M_S2 as G;

/// A recording in `params.format`'s CSV layout, and its truth.
pub fn recording(params: &ImuParams) -> (String, ImuTruth) {
    let (rows, truth) = readings(params);
    let mut rows = rows;
    if params.in_g {
        for r in &mut rows {
            r.acc /= G;
        }
    }
    (
        layout(params.format, &rows, params.gyro, params.fs_hz),
        truth,
    )
}

/// An app's CSV layout, where it writes more than one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CsvLayout {
    /// The layout [`recording`] writes for `params.format`: phyphox's "Acceleration with g"
    /// with semicolons and decimal commas; MT Manager's with `SampleTimeFine` left empty,
    /// timed by its packet counter and `// Update Rate:` line.
    Usual,
    /// phyphox's experiment built from sensors on iOS: `"X (m/s^2)"`, commas.
    PhyphoxIos,
    /// phyphox's experiment built on Android (`"Acceleration x (m/s^2)"`), its "tabulator,
    /// decimal comma" export.
    PhyphoxAndroidTabs,
    /// MT Manager's export with `SampleTimeFine` (ticks of 10 kHz) filled in.
    XsensMtSampleTime,
}

/// A recording in one of an app's CSV layouts, and its truth (`params.format` is read only
/// by [`CsvLayout::Usual`]).
pub fn recording_as(params: &ImuParams, csv: CsvLayout) -> (String, ImuTruth) {
    let (rows, truth) = readings(params);
    let text = match csv {
        CsvLayout::Usual => return recording(params),
        CsvLayout::PhyphoxIos => phyphox_sensors(&rows, Platform::Ios, &|r| r.acc, false),
        CsvLayout::PhyphoxAndroidTabs => {
            phyphox_sensors(&rows, Platform::Android, &|r| r.acc, false)
        }
        CsvLayout::XsensMtSampleTime => mt_manager(&rows, params.fs_hz, true),
    };
    (text, truth)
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
    /// phyphox's experiment built from sensors on iOS: `Accelerometer.csv` (`"X (m/s^2)"`),
    /// `Gyroscope.csv` (`"X (rad/s)"`, when `params.gyro`) on its own time base, `meta/`.
    PhyphoxSensorsIos,
    /// The same built on Android: `"Acceleration x (m/s^2)"` and `"Gyroscope x (rad/s)"`,
    /// tab-separated with decimal commas.
    PhyphoxSensorsAndroid,
    /// Sensor Logger's folder with only `AccelerometerUncalibrated.csv` (in g on an
    /// unstandardised iPhone, m/s² otherwise) and `GyroscopeUncalibrated.csv` (when
    /// `params.gyro`): no total acceleration, no gravity.
    SensorLoggerUncalibrated,
}

/// A recording as an app's zip export, and its truth. Sensor Logger's folder has
/// `Metadata.csv` naming `params.platform`, `Gyroscope.csv` when `params.gyro`, and the
/// platform's own signs.
pub fn zip_export(params: &ImuParams, layout_of: ZipLayout) -> (Vec<u8>, ImuTruth) {
    let (rows, truth) = readings(params);
    let mut files: Vec<(String, String)> = Vec::new();
    match layout_of {
        ZipLayout::Phyphox => {
            files.push((
                "Raw Data.csv".into(),
                layout(ImuFormat::Phyphox, &rows, false, params.fs_hz),
            ));
            files.extend(phyphox_meta());
        }
        ZipLayout::PhyphoxSensorsIos | ZipLayout::PhyphoxSensorsAndroid => {
            let platform = if layout_of == ZipLayout::PhyphoxSensorsIos {
                Platform::Ios
            } else {
                Platform::Android
            };
            files.push((
                "Accelerometer.csv".into(),
                phyphox_sensors(&rows, platform, &|r| r.acc, false),
            ));
            if params.gyro {
                // The gyroscope ticks on its own: its first reading after the accelerometer's,
                // its last before.
                let own = &rows[1..rows.len() - 1];
                files.push((
                    "Gyroscope.csv".into(),
                    phyphox_sensors(own, platform, &|r| r.gyro, true),
                ));
            }
            files.extend(phyphox_meta());
        }
        ZipLayout::SensorLoggerTotal
        | ZipLayout::SensorLoggerPair
        | ZipLayout::SensorLoggerUncalibrated => {
            files.extend(logger_files(params, &rows, layout_of));
        }
    }
    (zip_of(&files), truth)
}

/// phyphox's `meta/` folder, as its zip export writes it.
fn phyphox_meta() -> [(String, String); 2] {
    [
        ("meta/device.csv".into(), "\"property\",\"value\"\n\"deviceModel\",\"synthetic (horseback synth)\"\n".into()),
        ("meta/time.csv".into(), "\"event\",\"experiment time\",\"system time\",\"system time text\"\n\"START\",0.000000000E0,1765000000.000,\"2026-12-16 10:00:00.000 UTC+00:00\"\n".into()),
    ]
}

/// Sensor Logger's files of a recording in `layout_of` (one of its layouts), with the
/// platform's own signs and units.
fn logger_files(
    params: &ImuParams,
    rows: &[Reading],
    layout_of: ZipLayout,
) -> Vec<(String, String)> {
    // An unstandardised iPhone writes every acceleration with the opposite sign.
    let unstandardised_ios = params.platform == Platform::Ios && !params.standardised;
    let sign = if unstandardised_ios { -1.0 } else { 1.0 };
    let dir = "2026-12-16_10-00-00";
    let sensor = |f: &dyn Fn(&Reading) -> Vec3| logger_csv(rows, f);
    let mut files = Vec::new();
    match layout_of {
        ZipLayout::SensorLoggerTotal => files.push((
            format!("{dir}/TotalAcceleration.csv"),
            sensor(&|r| r.acc * sign),
        )),
        ZipLayout::SensorLoggerPair => files.push((
            format!("{dir}/Accelerometer.csv"),
            sensor(&|r| (r.acc - r.gravity) * sign),
        )),
        _ => {
            // Its uncalibrated accelerometer is in g on such an iPhone.
            let unit = if unstandardised_ios { G } else { 1.0 };
            files.push((
                format!("{dir}/AccelerometerUncalibrated.csv"),
                sensor(&|r| r.acc * sign / unit),
            ));
        }
    }
    let uncalibrated = layout_of == ZipLayout::SensorLoggerUncalibrated;
    if !uncalibrated {
        files.push((format!("{dir}/Gravity.csv"), sensor(&|r| r.gravity * sign)));
    }
    if params.gyro {
        let name = if uncalibrated {
            "GyroscopeUncalibrated.csv"
        } else {
            "Gyroscope.csv"
        };
        files.push((format!("{dir}/{name}"), sensor(&|r| r.gyro)));
    }
    let platform = if params.platform == Platform::Ios {
        "ios"
    } else {
        "android"
    };
    files.push((
        format!("{dir}/Metadata.csv"),
        format!("version,device name,recording time,platform,standardisation\n3,synthetic (horseback synth),{dir},{platform},{}\n", params.standardised),
    ));
    files
}

/// A sensor's readings (`value`, the gyroscope's when `rotation`) in the layout of a
/// phyphox experiment built from sensors on `platform`: iOS's names with commas, Android's
/// with tabs and decimal commas (one of the CSV forms phyphox offers).
fn phyphox_sensors(
    rows: &[Reading],
    platform: Platform,
    value: &dyn Fn(&Reading) -> Vec3,
    rotation: bool,
) -> String {
    let (names, sep, comma) = match (platform, rotation) {
        (Platform::Ios, false) => (["X (m/s^2)", "Y (m/s^2)", "Z (m/s^2)"], ',', false),
        (Platform::Ios, true) => (["X (rad/s)", "Y (rad/s)", "Z (rad/s)"], ',', false),
        (Platform::Android, false) => (
            [
                "Acceleration x (m/s^2)",
                "Acceleration y (m/s^2)",
                "Acceleration z (m/s^2)",
            ],
            '\t',
            true,
        ),
        (Platform::Android, true) => (
            [
                "Gyroscope x (rad/s)",
                "Gyroscope y (rad/s)",
                "Gyroscope z (rad/s)",
            ],
            '\t',
            true,
        ),
    };
    let mut out = std::iter::once("Time (s)")
        .chain(names)
        .map(|n| format!("\"{n}\""))
        .collect::<Vec<_>>()
        .join(&sep.to_string());
    out.push('\n');
    for r in rows {
        let v = value(r);
        let line = [r.t, v.x, v.y, v.z]
            .map(|x| format!("{x:.9E}"))
            .join(&sep.to_string());
        out.push_str(&if comma { line.replace('.', ",") } else { line });
        out.push('\n');
    }
    out
}

/// The readings in Xsens MT Manager's text export: its `//` lines, then tab-separated
/// `PacketCounter` (16 bits, zero-padded, starting near its wrap), `SampleTimeFine` (ticks
/// of 10 kHz, or left empty as MT Manager leaves it when the sample time was not recorded),
/// `Acc_*` in m/s² and `Gyr_*` in rad/s.
fn mt_manager(rows: &[Reading], fs_hz: f64, sample_time: bool) -> String {
    let mut out = format!(
        "// Start Time: Unknown\n// Update Rate: {fs_hz:.1}Hz\n// Filter Profile: human (46.1)\n// Option Flags: AHS Disabled, ICC Disabled\n// Firmware Version: 4.0.2\n"
    );
    out.push_str("PacketCounter\tSampleTimeFine\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\n");
    for (i, r) in rows.iter().enumerate() {
        let fine = if sample_time {
            format!("{}", 90_000 + (r.t * 1e4).round() as u64)
        } else {
            String::new()
        };
        let (a, w) = (r.acc, r.gyro);
        out.push_str(&format!(
            "{:05}\t{fine}\t{:.6}\t{:.6}\t{:.6}\t{:.6}\t{:.6}\t{:.6}\n",
            (65_000 + i) % 65_536,
            a.x,
            a.y,
            a.z,
            w.x,
            w.y,
            w.z
        ));
    }
    out
}

/// A zip of `files` (name, text), deflated as the apps write them.
pub fn zip_of(files: &[(String, String)]) -> Vec<u8> {
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for (name, text) in files {
        w.start_file(name.as_str(), options)
            .expect("a zip in memory");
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

/// `rows` (at `fs_hz`) written as the app writes them; `gyro` adds the plain format's
/// gyroscope columns.
fn layout(format: ImuFormat, rows: &[Reading], gyro: bool, fs_hz: f64) -> String {
    let mut out = String::new();
    match format {
        ImuFormat::Phyphox => {
            out.push_str("\"Time (s)\";\"Acceleration x (m/s^2)\";\"Acceleration y (m/s^2)\";\"Acceleration z (m/s^2)\";\"Absolute acceleration (m/s^2)\"\n");
            for r in rows {
                let (t, a) = (r.t, r.acc);
                let line = format!(
                    "{t:.9E};{:.9E};{:.9E};{:.9E};{:.9E}\n",
                    a.x,
                    a.y,
                    a.z,
                    a.norm()
                );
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
                out.push_str(&format!(
                    "{i},{us},{},{},{},{},{},{}\n",
                    a.x, a.y, a.z, w.x, w.y, w.z
                ));
            }
        }
        ImuFormat::XsensMt => out = mt_manager(rows, fs_hz, false),
        ImuFormat::Plain => {
            // At a logger's precision, not a double's: a microsecond, a µm/s² (a phone's
            // accelerometer resolves about 0.5 mm/s²) and 0.1 µrad/s, so that a long
            // recording is the size a real one is (20 minutes at 500 Hz: about 45 MB).
            out.push_str("time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2");
            out.push_str(if gyro {
                ",gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s\n"
            } else {
                "\n"
            });
            for r in rows {
                let a = r.acc;
                out.push_str(&format!("{:.6},{:.6},{:.6},{:.6}", r.t, a.x, a.y, a.z));
                if gyro {
                    out.push_str(&format!(",{:.7},{:.7},{:.7}", r.gyro.x, r.gyro.y, r.gyro.z));
                }
                out.push('\n');
            }
        }
    }
    out
}
