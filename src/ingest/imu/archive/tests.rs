//! The zip exports' reading: phyphox's and Sensor Logger's files found, joined and bounded.

use std::io::{Cursor, Write};

use super::*;

/// A zip of `files` (name, text), deflated as the apps do.
fn zip_of(files: &[(&str, &str)]) -> Vec<u8> {
    let mut w = zip::ZipWriter::new(Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for (name, text) in files {
        w.start_file(*name, options).unwrap();
        w.write_all(text.as_bytes()).unwrap();
    }
    w.finish().unwrap().into_inner()
}

/// `n` readings of Sensor Logger's layout at 100 Hz from `t0`: `f(t)` gives x, y, z.
fn logger(n: usize, t0: f64, f: impl Fn(f64) -> [f64; 3]) -> String {
    let mut out = "time,seconds_elapsed,z,y,x\n".to_string();
    for i in 0..n {
        let t = t0 + i as f64 / 100.0;
        let [x, y, z] = f(t);
        out.push_str(&format!(
            "{},{t},{z},{y},{x}\n",
            1_700_000_000_000_000_000u64 + (t * 1e9) as u64
        ));
    }
    out
}

#[test]
fn phyphox_zip_reads_its_raw_data_and_a_mismatched_name_is_refused() {
    let mut csv = "\"Time (s)\",\"Acceleration x (m/s^2)\",\"Acceleration y (m/s^2)\",\"Acceleration z (m/s^2)\",\"Absolute acceleration (m/s^2)\"\n".to_string();
    for i in 0..500 {
        csv.push_str(&format!(
            "{:.9E},1.0E-1,2.0E-1,9.8E0,9.8E0\n",
            i as f64 / 100.0
        ));
    }
    let zip = zip_of(&[
        ("Raw Data.csv", &csv),
        ("meta/device.csv", "property,value\n"),
        ("meta/time.csv", "event,experiment time\n"),
    ]);
    assert!(is_zip(&zip));
    let file = super::super::parse(&zip, None).expect("phyphox zip");
    assert_eq!(file.format, ImuFormat::Phyphox);
    assert_eq!(file.export.files, vec!["Raw Data.csv"]);
    assert!(
        (file.recording.fs_hz - 100.0).abs() < 0.01 && file.recording.acc.len() >= 499,
        "{} readings",
        file.recording.acc.len()
    );
    assert!((file.recording.acc[7].y - 0.2).abs() < 1e-12);
    let e = super::super::parse(&zip, Some(ImuFormat::XsensDot)).unwrap_err();
    assert_eq!(e.problems[0].field.as_deref(), Some("imu_format"), "{e}");
}

#[test]
fn sensor_loggers_two_files_are_added_on_one_time_base_and_an_iphone_turned() {
    // Android-convention truth: gravity +9.81 along z, the motion along x; the gravity
    // channel starts 3 ms later at its own rate, as a second sensor does.
    let user = logger(1000, 0.0, |t| [0.5 * (3.0 * t).sin(), 0.0, 0.0]);
    let gravity = logger(1000, 0.003, |_| [0.0, 0.0, 9.81]);
    let gyro = logger(1000, 0.001, |t| [0.1 * t, 0.0, 0.0]);
    for (platform, standardise, sign) in [
        ("android", "", 1.0),
        ("iOS", "false", -1.0),
        ("iOS", "true", 1.0),
    ] {
        let meta = format!("version,device name,recording time,platform,standardisation\n3,phone,2026-12-16_10-00-00,{platform},{standardise}\n");
        // The platform's own signs in the files.
        let flip = |text: &str| {
            if sign < 0.0 {
                negate(text)
            } else {
                text.to_string()
            }
        };
        let zip = zip_of(&[
            ("2026-12-16_10-00-00/Accelerometer.csv", &flip(&user)),
            ("2026-12-16_10-00-00/Gravity.csv", &flip(&gravity)),
            ("2026-12-16_10-00-00/Gyroscope.csv", &gyro),
            ("2026-12-16_10-00-00/Metadata.csv", &meta),
            (
                "2026-12-16_10-00-00/Location.csv",
                "time,seconds_elapsed,latitude\n",
            ),
        ]);
        let file = super::super::parse(&zip, None).unwrap_or_else(|e| panic!("{platform}: {e}"));
        assert_eq!(file.format, ImuFormat::SensorLogger);
        assert_eq!(
            file.export.files,
            vec!["Accelerometer.csv", "Gravity.csv", "Gyroscope.csv"]
        );
        let expected = if platform == "android" {
            Platform::Android
        } else {
            Platform::Ios
        };
        assert_eq!(file.export.platform, Some(expected));
        assert_eq!(
            file.export.notes.len(),
            if sign < 0.0 { 2 } else { 1 },
            "{:?}",
            file.export.notes
        );
        let rec = &file.recording;
        for k in [10, 500, 990] {
            let t = k as f64 / 100.0;
            let a = rec.acc[k];
            assert!(
                (a.z - 9.81).abs() < 1e-9 && (a.x - 0.5 * (3.0 * t).sin()).abs() < 1e-9,
                "{platform} {k}: {a:?}"
            );
            let g = rec.gravity.as_ref().expect("gravity channel")[k];
            assert!((g.z - 9.81).abs() < 1e-9, "{platform}: {g:?}");
            let w = rec.gyro.as_ref().expect("gyroscope")[k];
            assert!(
                (w.x - 0.1 * t).abs() < 1e-9,
                "{platform} {k}: {w:?} (the gyroscope keeps its sign)"
            );
        }
    }
}

/// Every value after the two time columns negated (the other platform's signs).
fn negate(text: &str) -> String {
    text.lines()
        .enumerate()
        .map(|(i, line)| {
            if i == 0 {
                return line.to_string() + "\n";
            }
            let cells: Vec<String> = line
                .split(',')
                .enumerate()
                .map(|(j, c)| {
                    if j < 2 {
                        c.to_string()
                    } else {
                        format!("{}", -c.parse::<f64>().unwrap())
                    }
                })
                .collect();
            cells.join(",") + "\n"
        })
        .collect()
}

#[test]
fn a_zip_without_the_files_or_with_bad_ones_is_refused_naming_them() {
    let e = super::super::parse(&zip_of(&[("notes.txt", "hello")]), None).unwrap_err();
    assert!(
        e.to_string().contains("Raw Data.csv") && e.to_string().contains("notes.txt"),
        "{e}"
    );
    let user = logger(500, 0.0, |_| [0.0, 0.0, 0.0]);
    let e = super::super::parse(&zip_of(&[("Accelerometer.csv", &user)]), None).unwrap_err();
    assert!(e.to_string().contains("Gravity.csv"), "{e}");
    // A gravity channel that stops half-way.
    let short = logger(250, 0.0, |_| [0.0, 0.0, 9.81]);
    let e = super::super::parse(
        &zip_of(&[("Accelerometer.csv", &user), ("Gravity.csv", &short)]),
        None,
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("in `Gravity.csv` of the zip") && e.to_string().contains("together"),
        "{e}"
    );
    // A word among the numbers names the file, line and column.
    let bad = "time,seconds_elapsed,z,y,x\n1,0,9.8,0,0\n2,0.01,nine,0,0\n";
    let e = super::super::parse(&zip_of(&[("TotalAcceleration.csv", bad)]), None).unwrap_err();
    assert_eq!(
        (e.problems[0].line, e.problems[0].column.as_deref()),
        (Some(3), Some("z")),
        "{e}"
    );
    assert!(e.to_string().contains("TotalAcceleration.csv"), "{e}");
    // Not a zip after its first bytes.
    let e = super::super::parse(b"PK\x03\x04 and then nothing of a zip", None).unwrap_err();
    assert!(e.to_string().contains("zip could not be read"), "{e}");
}

/// A zip of `files`: each a header line, then `blank_mib` MiB of empty lines (which
/// read as no readings, so only the bounds stop them), deflated about a thousandfold.
fn blanks_zip(files: &[(&str, u64)]) -> Vec<u8> {
    let mut w = zip::ZipWriter::new(Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let block = vec![b'\n'; 1 << 20];
    for (name, blank_mib) in files {
        w.start_file(*name, options).unwrap();
        w.write_all(b"time,seconds_elapsed,z,y,x\n").unwrap();
        for _ in 0..*blank_mib {
            w.write_all(&block).unwrap();
        }
    }
    w.finish().unwrap().into_inner()
}

#[test]
fn a_file_that_unpacks_beyond_the_bound_is_refused_unread() {
    let zip = blanks_zip(&[("TotalAcceleration.csv", (MAX_ENTRY_BYTES >> 20) + 1)]);
    assert!(
        zip.len() < crate::ingest::MAX_UPLOAD_BYTES,
        "{} bytes",
        zip.len()
    );
    let e = super::super::parse(&zip, None).unwrap_err();
    assert!(
        e.to_string()
            .contains("`TotalAcceleration.csv` in the zip unpacks to more than 128 MiB"),
        "{e}"
    );
}

#[test]
fn files_each_under_the_bound_are_refused_once_their_sum_passes_the_bound_of_the_upload() {
    // Three of Sensor Logger's files of 100 MiB each: each under the 128 MiB of one file,
    // 300 MiB together. Read in the order gravity, acceleration, gyroscope, the sum
    // passes the 256 MiB of one upload in the third.
    let each = 100;
    assert!(
        each << 20 < MAX_ENTRY_BYTES
            && 3 * (each << 20) > MAX_UNPACKED_BYTES
            && 2 * (each << 20) < MAX_UNPACKED_BYTES
    );
    let zip = blanks_zip(&[
        ("TotalAcceleration.csv", each),
        ("Gravity.csv", each),
        ("Gyroscope.csv", each),
    ]);
    let e = super::super::parse(&zip, None).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("unpack to more than 256 MiB together")
            && text.contains("in `Gyroscope.csv`"),
        "{e}"
    );
    // Two of them fit, and the reading goes on to the next problem (no readings).
    let zip = blanks_zip(&[("TotalAcceleration.csv", each), ("Gravity.csv", each)]);
    let e = super::super::parse(&zip, None).unwrap_err();
    assert!(!e.to_string().contains("MiB"), "{e}");
}

/// `n` readings of phyphox's layout `head` at 100 Hz from `t0`: `f(t)` gives x, y, z.
fn phyphox_csv(head: &str, n: usize, t0: f64, f: impl Fn(f64) -> [f64; 3]) -> String {
    let mut out = format!("{head}\n");
    for i in 0..n {
        let t = t0 + i as f64 / 100.0;
        let [x, y, z] = f(t);
        out.push_str(&format!("{t:.9E},{x:.9E},{y:.9E},{z:.9E}\n"));
    }
    out
}

const IOS_ACC: &str = "\"Time (s)\",\"X (m/s^2)\",\"Y (m/s^2)\",\"Z (m/s^2)\"";
const IOS_GYRO: &str = "\"Time (s)\",\"X (rad/s)\",\"Y (rad/s)\",\"Z (rad/s)\"";
const META: [(&str, &str); 2] = [
    ("meta/device.csv", "\"property\",\"value\"\n"),
    (
        "meta/time.csv",
        "\"event\",\"experiment time\",\"system time\",\"system time text\"\n",
    ),
];

#[test]
fn a_phyphox_zip_of_sensors_reads_its_accelerometer_and_its_gyroscope_on_the_accelerometers_times()
{
    // The gyroscope ticks on its own: 5 ms later, and a reading shorter at the end.
    let acc = phyphox_csv(IOS_ACC, 1000, 0.0, |t| [0.3 * (2.0 * t).sin(), 0.0, 9.81]);
    let gyro = phyphox_csv(IOS_GYRO, 998, 0.005, |t| [0.1 * t, -0.2 * t, 0.0]);
    let zip = zip_of(&[
        ("Accelerometer.csv", &acc),
        ("Gyroscope.csv", &gyro),
        ("Magnetometer.csv", "\"Time (s)\"\n"),
        META[0],
        META[1],
    ]);
    let file = super::super::parse(&zip, None).expect("phyphox's sensors");
    assert_eq!(
        (file.format, file.export.files.clone()),
        (
            ImuFormat::Phyphox,
            vec!["Accelerometer.csv".to_string(), "Gyroscope.csv".to_string()]
        )
    );
    let g = file.recording.gyro.as_ref().expect("the gyroscope");
    for k in [10, 500, 990] {
        // Linear in time, so the interpolation onto the accelerometer's times is exact.
        let t = k as f64 / 100.0;
        assert!(
            (g[k].x - 0.1 * t).abs() < 1e-9 && (g[k].y + 0.2 * t).abs() < 1e-9,
            "{k}: {:?}",
            g[k]
        );
        assert!(
            (file.recording.acc[k].x - 0.3 * (2.0 * t).sin()).abs() < 1e-8,
            "{k}"
        );
    }
    // A gyroscope that stopped half-way is named.
    let short = phyphox_csv(IOS_GYRO, 500, 0.0, |_| [0.0; 3]);
    let zip = zip_of(&[
        ("Accelerometer.csv", &acc),
        ("Gyroscope.csv", &short),
        META[1],
    ]);
    let e = super::super::parse(&zip, None).unwrap_err();
    assert!(
        e.to_string().contains("in `Gyroscope.csv` of the zip"),
        "{e}"
    );
}

#[test]
fn phyphox_zips_without_gravity_are_refused_saying_so() {
    // An experiment built with the linear accelerometer only (iOS names its file so);
    // the ready-made "Linear Acceleration" experiment's `Raw Data.csv`.
    let linear = phyphox_csv(IOS_ACC, 500, 0.0, |t| [0.0, 0.0, (3.0 * t).sin()]);
    let raw = "\"Time (s)\",\"Linear Acceleration x (m/s^2)\",\"Linear Acceleration y (m/s^2)\",\"Linear Acceleration z (m/s^2)\",\"Absolute acceleration (m/s^2)\"\n0,0,0,0,0\n";
    for zip in [
        zip_of(&[("Linear Accelerometer.csv", &linear), META[0]]),
        zip_of(&[("Raw Data.csv", raw), META[0]]),
    ] {
        let e = super::super::parse(&zip, None).unwrap_err();
        assert!(
            e.to_string().contains("this export has gravity removed")
                && e.to_string().contains("Acceleration with g"),
            "{e}"
        );
    }
}

#[test]
fn sensor_loggers_uncalibrated_accelerometer_is_read_when_nothing_better_is_in_the_zip() {
    // An iPhone without "Standardise Units & Frames": in g, with iOS's signs (-1 g along
    // z at rest). The Android-convention truth: +9.81 m/s² along z, motion along x.
    let g0 = crate::model::STANDARD_GRAVITY_M_S2;
    let ios = logger(1000, 0.0, |t| [-0.05 * (3.0 * t).sin(), 0.0, -1.0]);
    let gyro = logger(1000, 0.002, |t| [0.1 * t, 0.0, 0.0]);
    let meta = "version,device name,recording time,platform,standardisation\n3,phone,2026-12-16_10-00-00,ios,false\n";
    let zip = zip_of(&[
        ("rec/AccelerometerUncalibrated.csv", &ios),
        ("rec/GyroscopeUncalibrated.csv", &gyro),
        ("rec/Metadata.csv", meta),
        ("rec/Accelerometer.csv", &logger(1000, 0.0, |_| [0.0; 3])),
    ]);
    let file = super::super::parse(&zip, None).expect("the uncalibrated accelerometer");
    assert_eq!(
        file.export.files,
        vec!["AccelerometerUncalibrated.csv", "GyroscopeUncalibrated.csv"]
    );
    assert_eq!(file.export.notes.len(), 3, "{:?}", file.export.notes);
    for k in [10, 500] {
        let t = k as f64 / 100.0;
        let a = file.recording.acc[k];
        assert!(
            (a.z - g0).abs() < 1e-9 && (a.x - 0.05 * g0 * (3.0 * t).sin()).abs() < 1e-9,
            "{k}: {a:?}"
        );
        assert!(
            (file.recording.gyro.as_ref().expect("gyroscope")[k].x - 0.1 * t).abs() < 1e-9,
            "{k}"
        );
    }
    // Android writes it in m/s² with its own signs: read as it is.
    let android = logger(1000, 0.0, |_| [0.0, 0.0, 9.81]);
    let meta = meta.replace(",ios,false", ",android,");
    let file = super::super::parse(
        &zip_of(&[
            ("AccelerometerUncalibrated.csv", &android),
            ("Metadata.csv", &meta),
        ]),
        None,
    )
    .expect("Android");
    assert!(
        (file.recording.acc[5].z - 9.81).abs() < 1e-9 && file.export.notes.len() == 1,
        "{:?}",
        file.export.notes
    );
    // `Accelerometer.csv` alone has gravity removed.
    let e = super::super::parse(
        &zip_of(&[("Accelerometer.csv", &logger(500, 0.0, |_| [0.0; 3]))]),
        None,
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("this export has gravity removed")
            && e.to_string().contains("Gravity.csv"),
        "{e}"
    );
}
