//! The newer layouts uploaded through the API with `kind=imu`: each measured to its truth,
//! the fixtures read as their apps wrote them, the gravity-free exports refused in words
//! naming what to export instead, and a zip that unpacks past the bound of one upload
//! refused naming it.

use std::io::Write;

use horseback::ingest::imu::{self, ImuFormat, Platform};
use horseback::synth::imu::{
    recording, recording_as, zip_export, zip_of, CsvLayout, ImuParams, ImuTruth, ZipLayout,
};
use serde_json::Value;

use super::{f, fixture, read_fixture, text, zip_fixture};
use crate::api_helpers::{multipart, TestApp};

/// The tolerances (docs/model.md#field-measurement) on a stored phone result against its truth: the profile within
/// 2 % RMS of the peak, the peak within 2 %, the stride frequency within 0.5 %.
fn assert_truth(result: &Value, truth: &ImuTruth, what: &str) {
    let p = &result["profile"];
    let force: Vec<f64> = p["force_n"]
        .as_array()
        .expect("force")
        .iter()
        .map(f)
        .collect();
    let peak = truth.force_n.iter().copied().fold(f64::MIN, f64::max);
    let rms = (force[..100]
        .iter()
        .zip(&truth.force_n)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / 100.0)
        .sqrt();
    assert!(
        rms < 0.02 * peak,
        "{what}: profile RMS {rms:.3} N of a {peak:.1} N peak"
    );
    assert!(
        (f(&p["metrics"]["peak_n"]) - peak).abs() < 0.02 * peak,
        "{what}: peak {}",
        p["metrics"]["peak_n"]
    );
    let hz = f(&p["metrics"]["stride_frequency_hz"]);
    assert!(
        (hz - truth.stride_hz).abs() < 0.005 * truth.stride_hz,
        "{what}: {hz} Hz"
    );
}

/// Each newer layout, uploaded raw and by form, is processed to the profile of its truth,
/// and the answer says which export and which files were read.
#[tokio::test]
async fn each_newer_layout_is_uploaded_and_measured_to_its_truth() {
    let app = TestApp::new().await;
    let horse = app.horse("Layouts", "Haflinger", 450.0).await;
    let csv = |p: &ImuParams, l: CsvLayout| recording_as(p, l);
    let zip = |p: &ImuParams, l: ZipLayout| zip_export(p, l);
    let params = |seed: u64| ImuParams {
        seed,
        gyro: true,
        pitch_deg: 2.0,
        ..ImuParams::default()
    };
    let ios = ImuParams {
        platform: Platform::Ios,
        ..params(84)
    };
    // name, the file and its truth, its file name, the format read, the notes expected
    type Case<'a> = (
        &'a str,
        (Vec<u8>, ImuTruth),
        &'a str,
        ImuFormat,
        Vec<&'a str>,
    );
    let cases: Vec<Case> = vec![
        (
            "phyphox iOS CSV",
            text(csv(
                &ImuParams {
                    format: ImuFormat::Phyphox,
                    ..params(80)
                },
                CsvLayout::PhyphoxIos,
            )),
            "text/csv",
            ImuFormat::Phyphox,
            vec![],
        ),
        (
            "phyphox Android tabs",
            text(csv(
                &ImuParams {
                    format: ImuFormat::Phyphox,
                    ..params(81)
                },
                CsvLayout::PhyphoxAndroidTabs,
            )),
            "text/csv",
            ImuFormat::Phyphox,
            vec![],
        ),
        (
            "MT Manager, packet counter",
            text(recording(&ImuParams {
                format: ImuFormat::XsensMt,
                ..params(82)
            })),
            "text/plain",
            ImuFormat::XsensMt,
            vec![],
        ),
        (
            "MT Manager, sample time",
            text(csv(
                &ImuParams {
                    format: ImuFormat::XsensMt,
                    ..params(83)
                },
                CsvLayout::XsensMtSampleTime,
            )),
            "text/csv",
            ImuFormat::XsensMt,
            vec![],
        ),
        (
            "phyphox iOS zip",
            zip(&ios, ZipLayout::PhyphoxSensorsIos),
            "application/zip",
            ImuFormat::Phyphox,
            vec!["Accelerometer.csv", "Gyroscope.csv"],
        ),
        (
            "phyphox Android zip",
            zip(&params(85), ZipLayout::PhyphoxSensorsAndroid),
            "application/zip",
            ImuFormat::Phyphox,
            vec!["Accelerometer.csv", "Gyroscope.csv"],
        ),
        (
            "Sensor Logger uncalibrated",
            zip(
                &ImuParams {
                    seed: 86,
                    ..ios.clone()
                },
                ZipLayout::SensorLoggerUncalibrated,
            ),
            "application/zip",
            ImuFormat::SensorLogger,
            vec!["AccelerometerUncalibrated.csv", "GyroscopeUncalibrated.csv"],
        ),
    ];
    let mut uploaded = Vec::new();
    for (i, (what, (body, truth), ct, format, files)) in cases.into_iter().enumerate() {
        let a = if i % 2 == 0 {
            app.upload_trial(&horse, "?kind=imu", ct, body).await
        } else {
            let name = if ct == "application/zip" {
                "walk.zip"
            } else {
                "walk.txt"
            };
            let (form_ct, form) = multipart(name, ct, &body, &[("kind", "imu")]);
            app.upload_trial(&horse, "", &form_ct, form).await
        };
        assert_eq!(a.status, 202, "{what}: {}", a.text());
        uploaded.push((
            what,
            a.json()["trial_id"].as_str().expect("id").to_string(),
            truth,
            format,
            files,
        ));
    }
    app.run_jobs().await;
    for (what, id, truth, format, files) in uploaded {
        let t = app.get(&format!("/api/v1/trials/{id}")).await.json();
        assert_eq!(t["status"], "done", "{what}: {t}");
        let r = &t["phone"]["result"];
        assert_eq!(
            r["format"],
            serde_json::to_value(format).expect("name"),
            "{what}"
        );
        assert_eq!(r["export"]["files"], serde_json::json!(files), "{what}");
        assert_truth(r, &truth, what);
    }
}

/// The exports with gravity removed, and phyphox's gyroscope alone, are refused with a 422
/// that says so in words and names the export to choose instead; nothing is stored.
#[tokio::test]
async fn exports_with_gravity_removed_are_refused_in_words_naming_what_to_export_instead() {
    let app = TestApp::new().await;
    let horse = app.horse("Gravity", "Haflinger", 450.0).await;
    let before = app.fingerprint().await;
    // Sensor Logger's `Accelerometer.csv` loose: the generator's total acceleration less
    // its gravity, in Sensor Logger's layout.
    let logger_user = minus_gravity(
        &recording(&ImuParams {
            format: ImuFormat::SensorLogger,
            ..ImuParams::default()
        })
        .0,
    );
    let gravity_free = "this export has gravity removed";
    let cases: Vec<(&str, Vec<u8>, &str, Vec<&str>)> = vec![
        (
            "phyphox Linear Acceleration",
            read_fixture("phyphox_linear_acceleration/Raw Data.csv").into_bytes(),
            "text/csv",
            vec![gravity_free, "Acceleration with g"],
        ),
        (
            "phyphox Linear Acceleration zip",
            zip_fixture("phyphox_linear_acceleration", &["Raw Data.csv"]),
            "application/zip",
            vec![gravity_free, "Acceleration with g"],
        ),
        (
            "Xsens DOT free acceleration",
            read_fixture("xsens_dot_free_acceleration/free_acceleration.csv").into_bytes(),
            "text/csv",
            vec![gravity_free, "`Acc_X`"],
        ),
        (
            "Sensor Logger Accelerometer.csv",
            logger_user.into_bytes(),
            "text/csv",
            vec![gravity_free, "TotalAcceleration.csv"],
        ),
        (
            "Sensor Logger zip without gravity",
            logger_user_zip(),
            "application/zip",
            vec![gravity_free, "Gravity.csv"],
        ),
        (
            "phyphox gyroscope alone",
            read_fixture("phyphox_ios_sensors/Gyroscope.csv").into_bytes(),
            "text/csv",
            vec!["gyroscope alone", "Accelerometer.csv"],
        ),
    ];
    for (what, body, ct, says) in cases {
        let a = app.upload_trial(&horse, "?kind=imu", ct, body).await;
        let p = a.problem(422);
        for s in says {
            assert!(p.to_string().contains(s), "{what}: {p} lacks {s:?}");
        }
    }
    assert_eq!(
        app.fingerprint().await,
        before,
        "a refused recording stored something"
    );
}

/// Sensor Logger's layout with gravity taken out of the `z, y, x` columns: each reading
/// less its mean (the generator's phone does not turn, so gravity is the mean).
fn minus_gravity(text: &str) -> String {
    let rows: Vec<Vec<String>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let mean = |k: usize| {
        rows.iter()
            .map(|r| r[k].parse::<f64>().expect("number"))
            .sum::<f64>()
            / rows.len() as f64
    };
    let means = [mean(2), mean(3), mean(4)];
    let mut out = "time,seconds_elapsed,z,y,x\n".to_string();
    for r in &rows {
        let v: Vec<String> = (0..3)
            .map(|k| format!("{}", r[2 + k].parse::<f64>().expect("number") - means[k]))
            .collect();
        out.push_str(&format!("{},{},{}\n", r[0], r[1], v.join(",")));
    }
    out
}

/// A Sensor Logger zip with only its `Accelerometer.csv` (gravity removed) and metadata.
fn logger_user_zip() -> Vec<u8> {
    let text = recording(&ImuParams {
        format: ImuFormat::SensorLogger,
        ..ImuParams::default()
    })
    .0;
    let meta = "version,device name,recording time,platform,standardisation\n3,phone,2026-12-16_10-00-00,android,false\n";
    zip_of(&[
        ("rec/Accelerometer.csv".to_string(), minus_gravity(&text)),
        ("rec/Metadata.csv".to_string(), meta.to_string()),
    ])
}

/// The fixtures read as their apps wrote them: the real MT Manager export (OpenSim's
/// OpenSense example) at its 100 Hz with the values of its lines, and the samples written
/// by hand from phyphox's and Sensor Logger's export code with the values of the formulas
/// in their SOURCE.md; each is a few seconds, so the upload is refused by the analysis,
/// never for its layout.
#[tokio::test]
async fn the_fixtures_are_read_as_their_apps_wrote_them() {
    // OpenSense's export: lines 7 and 505 are readings 1 and 499 (its lines, read by eye).
    let mt = std::fs::read(fixture(
        "xsens_mt_opensense/MT_012005D6_009-001_00B421E6.txt",
    ))
    .expect("fixture");
    let file = imu::parse(&mt, None).expect("MT Manager's export");
    assert_eq!(file.format, ImuFormat::XsensMt);
    assert!(
        (file.recording.fs_hz - 100.0).abs() < 1e-9 && file.recording.acc.len() == 499,
        "{} Hz, {}",
        file.recording.fs_hz,
        file.recording.acc.len()
    );
    assert!((file.duration_s - 4.98).abs() < 1e-9, "{}", file.duration_s);
    let (first, last) = (file.recording.acc[0], file.recording.acc[498]);
    // On the steady time base: the file's values, to the rounding of the times.
    let near = |a: horseback::model::imu::Vec3, b: [f64; 3]| {
        (a.x - b[0]).abs() < 1e-6 && (a.y - b[1]).abs() < 1e-6 && (a.z - b[2]).abs() < 1e-6
    };
    assert!(
        near(first, [0.102257, 4.888482, -8.503300]) && near(last, [0.066550, 4.861727, -8.539141]),
        "{first:?} {last:?}"
    );
    assert!(
        file.recording.gyro.is_none(),
        "this export has no `Gyr_*` columns"
    );

    // phyphox on iOS: x = 0.5 sin(2πt), y = 0.2, z = 9.81 + 0.8 cos(3.2πt); the gyroscope
    // x = 0.1 t, y = -0.05, 4 ms after the accelerometer.
    let phyphox = zip_fixture(
        "phyphox_ios_sensors",
        &[
            "Accelerometer.csv",
            "Gyroscope.csv",
            "meta/device.csv",
            "meta/time.csv",
        ],
    );
    let file = imu::parse(&phyphox, None).expect("phyphox's zip");
    // 300 readings; the steady time base may end one short (rounding of the times).
    assert_eq!(file.format, ImuFormat::Phyphox);
    assert!(
        (299..=300).contains(&file.recording.acc.len()),
        "{}",
        file.recording.acc.len()
    );
    assert!(
        (file.recording.fs_hz - 100.0).abs() < 1e-9,
        "{} Hz",
        file.recording.fs_hz
    );
    let sensor_logger = zip_fixture(
        "sensor_logger_ios_uncalibrated",
        &[
            "AccelerometerUncalibrated.csv",
            "GyroscopeUncalibrated.csv",
            "Metadata.csv",
        ],
    );
    let logger = imu::parse(&sensor_logger, None).expect("Sensor Logger's zip");
    assert_eq!(logger.export.platform, Some(Platform::Ios));
    for file in [&file, &logger] {
        let gyro = file.recording.gyro.as_ref().expect("the gyroscope");
        for k in [50, 125, 250] {
            let t = k as f64 / 100.0;
            let a = file.recording.acc[k];
            let want = [
                0.5 * (2.0 * std::f64::consts::PI * t).sin(),
                0.2,
                9.81 + 0.8 * (3.2 * std::f64::consts::PI * t).cos(),
            ];
            assert!(
                (a.x - want[0]).abs() < 1e-8
                    && (a.y - want[1]).abs() < 1e-8
                    && (a.z - want[2]).abs() < 1e-8,
                "{:?} {k}: {a:?}",
                file.format
            );
            assert!(
                (gyro[k].x - 0.1 * t).abs() < 1e-8 && (gyro[k].y + 0.05).abs() < 1e-8,
                "{:?} {k}: {:?}",
                file.format,
                gyro[k]
            );
        }
    }

    let app = TestApp::new().await;
    let horse = app.horse("Fixtures", "Haflinger", 450.0).await;
    for (what, body, ct) in [
        ("MT Manager", mt, "text/plain"),
        ("phyphox", phyphox, "application/zip"),
        ("Sensor Logger", sensor_logger, "application/zip"),
    ] {
        // Read, then refused by the analysis: its reasons are the file's as a whole (field
        // `file`), where the reader's name a line or column and no field.
        let p = app
            .upload_trial(&horse, "?kind=imu", ct, body)
            .await
            .problem(422);
        assert_eq!(p["errors"][0]["field"], "file", "{what}: {p}");
        let detail = p.to_string();
        assert!(
            !detail.contains("no header") && !detail.contains("gravity removed"),
            "{what}: {p}"
        );
    }
}

/// A zip whose files are each under the bound of one file but together pass the bound of
/// one upload is refused with a 422 that names the bound, and nothing is stored.
#[tokio::test]
async fn a_zip_that_unpacks_past_the_bound_of_one_upload_is_refused_naming_it() {
    let app = TestApp::new().await;
    let horse = app.horse("Bomb", "Haflinger", 450.0).await;
    // Three of Sensor Logger's files, each a header and 100 MiB of empty lines.
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let block = vec![b'\n'; 1 << 20];
    for name in ["TotalAcceleration.csv", "Gravity.csv", "Gyroscope.csv"] {
        w.start_file(name, options).unwrap();
        w.write_all(b"time,seconds_elapsed,z,y,x\n").unwrap();
        for _ in 0..100 {
            w.write_all(&block).unwrap();
        }
    }
    let bomb = w.finish().unwrap().into_inner();
    assert!(bomb.len() < 2 << 20, "{} bytes", bomb.len());
    let before = app.fingerprint().await;
    let p = app
        .upload_trial(&horse, "?kind=imu", "application/zip", bomb)
        .await
        .problem(422);
    assert!(p.to_string().contains("more than 256 MiB together"), "{p}");
    assert_eq!(app.fingerprint().await, before);
}
