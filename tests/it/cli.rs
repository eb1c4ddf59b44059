//! The command line as a user runs it: the real binary, JSON in and out, exit status 2
//! with a message on stderr and nothing on stdout for bad input; and `horseback match`
//! through `horseback::cli::run`.

use std::io::Write;
use std::process::{Command, Output, Stdio};

use serde_json::{json, Value};

fn horseback(args: &[&str], stdin: &[u8]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_horseback"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    child.stdin.take().unwrap().write_all(stdin).unwrap();
    child.wait_with_output().unwrap()
}

fn assert_bad_input(out: &Output, needle: &str) {
    assert_eq!(
        out.status.code(),
        Some(2),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stdout.is_empty(), "stdout must be empty on bad input");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(needle),
        "stderr `{err}` should mention `{needle}`"
    );
}

#[test]
fn synth_then_process_gives_a_trial_result() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("trial.csv");
    let out = horseback(
        &[
            "synth",
            "--seed",
            "3",
            "--breed",
            "Quarter Horse",
            "--mass-kg",
            "500",
            "-o",
            csv.to_str().unwrap(),
        ],
        b"",
    );
    assert!(out.status.success());
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(
        text.starts_with("# SYNTHETIC"),
        "the file says it is synthetic"
    );
    let out = horseback(
        &[
            "process",
            csv.to_str().unwrap(),
            "--mass-kg",
            "500",
            "--breed",
            "Quarter Horse",
        ],
        b"",
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "model_version",
        "sample_rate_hz",
        "stride",
        "segments",
        "peaks",
        "series",
        "metrics",
        "fit",
        "warnings",
    ] {
        assert!(v.get(key).is_some(), "result lacks `{key}`");
    }
    assert_eq!(v["segments"].as_array().unwrap().len(), 9);
    assert!(v["fit"]["r"].as_f64().unwrap() > 0.9);
    // Anchored by default (docs/model.md#weight-anchor): the mean is 12 kg × 9.80665 N.
    assert_eq!(v["back_model"], "anchored");
    assert!(
        (v["metrics"]["mean_n"].as_f64().unwrap() - 117.6798).abs() < 1e-6,
        "{}",
        v["metrics"]
    );
    assert!(
        v["sensor_gain"]
            .as_f64()
            .is_some_and(|g| (0.9..=1.1).contains(&g)),
        "{}",
        v["sensor_gain"]
    );
    let out = horseback(
        &[
            "process",
            csv.to_str().unwrap(),
            "--mass-kg",
            "500",
            "--breed",
            "Quarter Horse",
            "--back-model",
            "thesis",
        ],
        b"",
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let t: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(t["back_model"], "thesis");
    assert_eq!(t["fit"]["back_model"], "thesis");
    assert_bad_input(
        &horseback(
            &[
                "process",
                csv.to_str().unwrap(),
                "--mass-kg",
                "500",
                "--back-model",
                "fixed",
            ],
            b"",
        ),
        "back-model",
    );
}

#[test]
fn simulate_reads_a_request_on_stdin() {
    let (f1, f2) = horseback::synth::idealised_walk_forces(200);
    let req = serde_json::json!({
        "fs_hz": 200.0, "shoulder_jrf_n": f1, "hip_jrf_n": f2,
        "coefficients": horseback::model::reference::THESIS_HORSES[0].coefficients,
    });
    let out = horseback(&["simulate"], req.to_string().as_bytes());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["back_force_n"].as_array().unwrap().len(), 200);
    assert!(v["metrics"]["peak_n"].as_f64().unwrap() > 0.0);
    assert_eq!(v["back_model"], "anchored");
    let mut thesis = req.clone();
    thesis["back_model"] = serde_json::json!("thesis");
    let out = horseback(&["simulate"], thesis.to_string().as_bytes());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let t: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(t["back_model"], "thesis");
    assert!(
        t["metrics"]["load_kg"].is_null(),
        "the thesis model has no default load"
    );
}

#[test]
fn bad_input_exits_2_with_the_reason_and_no_output() {
    assert_bad_input(&horseback(&["simulate"], b""), "expected a JSON request");
    assert_bad_input(
        &horseback(&["simulate"], b"{\"fs_hz\": 200}"),
        "shoulder_jrf_n",
    );
    assert_bad_input(&horseback(&["fit"], b"[1,2"), "not valid");
    assert_bad_input(&horseback(&["inverse-dynamics"], b"{}"), "segments");
    assert_bad_input(
        &horseback(&["process", "/no/such/file.csv", "--mass-kg", "500"], b""),
        "cannot read trial file",
    );
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "time_s,grf_y_n,grf_z_n\n0,0,0\n0.005,0,abc\n").unwrap();
    assert_bad_input(
        &horseback(&["process", bad.to_str().unwrap(), "--mass-kg", "500"], b""),
        "line 3",
    );
    assert_bad_input(&horseback(&["synth", "--mass-kg", "5"], b""), "--mass-kg");
    assert_bad_input(
        &horseback(&["process", bad.to_str().unwrap()], b""),
        "--mass-kg",
    );
}

#[test]
fn a_phone_recording_is_processed_with_kind_imu() {
    use horseback::ingest::imu::ImuFormat;
    use horseback::synth::imu::{recording, ImuParams};
    let dir = tempfile::tempdir().unwrap();
    let (text, truth) = recording(&ImuParams {
        seed: 21,
        format: ImuFormat::SensorLogger,
        ..ImuParams::default()
    });
    let file = dir.path().join("TotalAcceleration.csv");
    std::fs::write(&file, text).unwrap();
    let out = horseback(&["process", file.to_str().unwrap(), "--kind", "imu"], b"");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["kind"], "imu");
    assert_eq!(v["format"], "sensor_logger");
    assert_eq!(v["force_n"].as_array().unwrap().len(), 101);
    // The mean of each stride is the 12 kg load's weight (docs/model.md#field-measurement).
    assert!(
        (v["metrics"]["mean_n"].as_f64().unwrap() - 12.0 * 9.80665).abs() < 1e-6,
        "{}",
        v["metrics"]
    );
    let hz = v["metrics"]["stride_frequency_hz"].as_f64().unwrap();
    assert!(
        (hz - truth.stride_hz).abs() < 0.005 * truth.stride_hz,
        "{hz}"
    );
    // The walks used and the whole timeline: one walk, the whole recording.
    assert_eq!(v["bouts"].as_array().unwrap().len(), 1, "{}", v["bouts"]);
    assert_eq!(v["segments"][0]["kind"], "walk", "{}", v["segments"]);
    // A recording with a halt lists it among its segments.
    let parts = vec![
        horseback::synth::imu::Part::Walk { seconds: 30.0 },
        horseback::synth::imu::Part::Halt { seconds: 20.0 },
        horseback::synth::imu::Part::Walk { seconds: 30.0 },
    ];
    let (text, _) = recording(&ImuParams {
        seed: 23,
        parts,
        ..ImuParams::default()
    });
    let halted = dir.path().join("halted.csv");
    std::fs::write(&halted, text).unwrap();
    let out = horseback(&["process", halted.to_str().unwrap(), "--kind", "imu"], b"");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let kinds: Vec<&str> = v["segments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["kind"].as_str().unwrap())
        .collect();
    assert_eq!(kinds, ["walk", "halt", "walk"], "{}", v["segments"]);
    assert_eq!(v["bouts"].as_array().unwrap().len(), 2);
    // A lab trial still needs the horse's mass; a phone file named as another format is refused.
    assert_bad_input(
        &horseback(&["process", file.to_str().unwrap()], b""),
        "--mass-kg is required",
    );
    assert_bad_input(
        &horseback(
            &[
                "process",
                file.to_str().unwrap(),
                "--kind",
                "imu",
                "--imu-format",
                "xsens-dot",
            ],
            b"",
        ),
        "SampleTimeFine",
    );
    // Sensor Logger's zip, with its gyroscope: the files it read and the horizontal travel.
    use horseback::synth::imu::{zip_export, ZipLayout};
    let (zip, truth) = zip_export(
        &ImuParams {
            seed: 22,
            gyro: true,
            pitch_deg: 2.0,
            ..ImuParams::default()
        },
        ZipLayout::SensorLoggerTotal,
    );
    let file = dir.path().join("walk.zip");
    std::fs::write(&file, zip).unwrap();
    let out = horseback(&["process", file.to_str().unwrap(), "--kind", "imu"], b"");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["format"], "sensor_logger");
    assert_eq!(
        v["export"]["files"],
        serde_json::json!(["TotalAcceleration.csv", "Gravity.csv", "Gyroscope.csv"])
    );
    let side = v["side_to_side_range_mm"]
        .as_f64()
        .expect("the travel, with a gravity channel");
    assert!(
        (side - truth.ml_range_mm).abs() < 0.03 * truth.ml_range_mm,
        "{side} mm against {}",
        truth.ml_range_mm
    );
}

/// `synth-phone` writes a phone recording that `process --kind imu` measures at the stride
/// frequency asked for (the field analysis's 0.5 %, docs/model.md#field-measurement), with
/// the 12 kg profile averaging the load's weight (12 × 9.80665 N), and its truth beside it;
/// a walk it cannot be, or more readings than a recording may hold, is bad input.
#[test]
fn synth_phone_writes_a_recording_that_process_measures_at_its_stride() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, truth) = (dir.path().join("walk.csv"), dir.path().join("truth.json"));
    let out = horseback(
        &[
            "synth-phone",
            "--seed",
            "4",
            "--seconds",
            "120",
            "--fs-hz",
            "100",
            "--stride-hz",
            "0.9",
            "--gyro",
            "-o",
            csv.to_str().unwrap(),
            "--truth",
            truth.to_str().unwrap(),
        ],
        b"",
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let known: serde_json::Value = serde_json::from_slice(&std::fs::read(&truth).unwrap()).unwrap();
    assert_eq!(known["stride_hz"], 0.9);
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(
        text.starts_with("time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_rad_s"),
        "{}",
        &text[..80]
    );
    let out = horseback(&["process", csv.to_str().unwrap(), "--kind", "imu"], b"");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let f = r["metrics"]["stride_frequency_hz"].as_f64().unwrap();
    assert!((f - 0.9).abs() < 0.9 * 0.005, "stride frequency {f}");
    let mean = r["metrics"]["mean_n"].as_f64().unwrap();
    assert!((mean - 12.0 * 9.80665).abs() < 1e-6, "mean {mean}");
    assert_bad_input(
        &horseback(&["synth-phone", "--stride-hz", "2"], b""),
        "--stride-hz",
    );
    assert_bad_input(
        &horseback(&["synth-phone", "--seconds", "3000", "--fs-hz", "500"], b""),
        "1,000,000",
    );
}

#[test]
fn horseback_match_reads_a_matches_request_and_names_a_bad_field() {
    use horseback::cli::{run, CliError, Command};
    let dir = tempfile::tempdir().expect("a temporary directory");
    let url = format!("sqlite://{}", dir.path().join("m.db").display());
    let mut out = Vec::new();
    let bad = run(
        Command::Match {
            database_url: url.clone(),
        },
        &mut r#"{"rider": {"mass_kg": 0}, "needs": {}}"#.as_bytes(),
        &mut out,
    );
    match bad {
        Err(CliError::Input(msg)) => assert!(msg.contains("rider.mass_kg"), "{msg}"),
        other => panic!("expected a bad-input error, got {other:?}"),
    }
    assert!(out.is_empty());
    run(
        Command::Match { database_url: url },
        &mut r#"{"rider": {"mass_kg": 60}, "needs": {}}"#.as_bytes(),
        &mut out,
    )
    .expect("a match on an empty database");
    let r: Value = serde_json::from_slice(&out).expect("JSON out");
    assert_eq!(r["items"], json!([]));
    assert_eq!(r["excluded"]["horses"], json!([]));
    assert_eq!(r["excluded"]["total"], 0);
    assert!(r["assumption"].is_string(), "{r}");
}
