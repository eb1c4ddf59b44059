//! The newer layouts through the real binary's command line: read, and the gravity-free
//! ones refused.

use std::process::{Command, Output};

use horseback::ingest::imu::ImuFormat;
use horseback::model::STANDARD_GRAVITY_M_S2 as G;
use horseback::synth::imu::{recording, zip_export, ImuParams, ZipLayout};
use serde_json::Value;

use super::{f, fixture};

fn horseback(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_horseback"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// `horseback process FILE --kind imu` reads MT Manager's export (named or not) and
/// phyphox's zip of sensors, and refuses an export with gravity removed, exit status 2.
#[test]
fn the_cli_reads_the_newer_layouts_and_refuses_gravity_free_ones() {
    let dir = tempfile::tempdir().unwrap();
    let (mt, truth) = recording(&ImuParams {
        seed: 90,
        format: ImuFormat::XsensMt,
        ..ImuParams::default()
    });
    let mt_path = dir.path().join("MT_walk.txt");
    std::fs::write(&mt_path, mt).unwrap();
    for extra in [&[][..], &["--imu-format", "xsens-mt"][..]] {
        let mut args = vec!["process", mt_path.to_str().unwrap(), "--kind", "imu"];
        args.extend(extra);
        let out = horseback(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["format"], "xsens_mt");
        let hz = f(&v["metrics"]["stride_frequency_hz"]);
        assert!(
            (hz - truth.stride_hz).abs() < 0.005 * truth.stride_hz,
            "{hz}"
        );
        assert!(
            (f(&v["metrics"]["mean_n"]) - 12.0 * G).abs() < 1e-6,
            "{}",
            v["metrics"]
        );
    }
    let (zip, _) = zip_export(
        &ImuParams {
            seed: 91,
            gyro: true,
            ..ImuParams::default()
        },
        ZipLayout::PhyphoxSensorsIos,
    );
    let zip_path = dir.path().join("phyphox.zip");
    std::fs::write(&zip_path, zip).unwrap();
    let out = horseback(&["process", zip_path.to_str().unwrap(), "--kind", "imu"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (v["format"].clone(), v["export"]["files"].clone()),
        (
            "phyphox".into(),
            serde_json::json!(["Accelerometer.csv", "Gyroscope.csv"])
        )
    );
    let out = horseback(&[
        "process",
        fixture("xsens_dot_free_acceleration/free_acceleration.csv")
            .to_str()
            .unwrap(),
        "--kind",
        "imu",
    ]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stdout.is_empty());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("this export has gravity removed"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
