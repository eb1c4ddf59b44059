//! C3D import: the fixtures made by scripts/make_c3d_fixtures.py (ezc3d) from a
//! synthetic trial's CSV go through the API (raw body and form), the CLI and the pipeline
//! and give that CSV's results; the plates agree with ezc3d's own computation; the public
//! C3D samples in ../shared/validation read as their README says; malformed files are
//! rejected with the parameter named.

use std::collections::BTreeMap;
use std::path::PathBuf;

use axum::http::Method;
use horseback::ingest::c3d::{plate_loads, read};
use horseback::ingest::{parse_c3d, parse_csv, IngestOptions};
use horseback::pipeline::{process, ProcessOptions};
use serde_json::Value;

use super::api_helpers::{multipart, TestApp};
use super::support::validation_dir;

const MARKER_MAP: &str = r#"{"LF_Hoof": "fore_coffin", "LH_Hoof": "hind_coffin"}"#;

fn fixture(name: &str) -> Vec<u8> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/c3d")
        .join(name);
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn options() -> IngestOptions {
    IngestOptions {
        marker_map: serde_json::from_str(MARKER_MAP).expect("map"),
    }
}

fn fields(pairs: &[(&str, &str)]) -> BTreeMap<String, String> {
    pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

/// Every number of `a` equals `b`'s within `abs + rel·|b|`; other values equal. Keys in
/// `skip` are not compared.
fn assert_close(a: &Value, b: &Value, path: &str, skip: &[&str]) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for (k, v) in x {
                if skip.contains(&k.as_str()) {
                    continue;
                }
                let w = y.get(k).unwrap_or_else(|| panic!("{path}/{k} missing"));
                assert_close(v, w, &format!("{path}/{k}"), skip);
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{path}: lengths");
            for (i, (v, w)) in x.iter().zip(y).enumerate() {
                assert_close(v, w, &format!("{path}[{i}]"), skip);
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().expect("f64"), y.as_f64().expect("f64"));
            assert!((x - y).abs() <= 0.02 + 2e-3 * y.abs(), "{path}: {x} vs {y}");
        }
        _ => assert_eq!(a, b, "{path}"),
    }
}

fn result_json(trial: &horseback::ingest::Trial) -> Value {
    let r = process(trial, &ProcessOptions::new(500.0)).expect("processes");
    serde_json::to_value(&r).expect("serialises")
}

#[test]
fn c3d_round_trip_gives_the_results_of_the_same_trials_csv() {
    let csv = parse_csv(
        &fixture("synth_two.csv"),
        &BTreeMap::new(),
        &IngestOptions::default(),
    )
    .expect("the CSV reads");
    let c3d =
        parse_c3d(&fixture("synth_two.c3d"), &BTreeMap::new(), &options()).expect("the C3D reads");
    assert_eq!(c3d.len(), csv.len());
    assert_eq!(
        c3d.markers.keys().collect::<Vec<_>>(),
        csv.markers.keys().collect::<Vec<_>>()
    );
    assert!(
        c3d.back_sensors_n.is_some(),
        "back sensors come from the analog channels"
    );
    assert!(
        c3d.ignored_columns.iter().any(|c| c.contains("Horse:Ref")),
        "{:?}",
        c3d.ignored_columns
    );
    let (a, b) = (result_json(&c3d), result_json(&csv));
    // `sample_rate_hz` differs in the last digits (1/median step of f64 times vs the CSV's
    // six decimals); everything else agrees.
    assert_close(&a, &b, "", &["ignored_columns", "warnings"]);
    assert!(
        a["fit"]["r"].as_f64().is_some_and(|r| r > 0.9),
        "{}",
        a["fit"]
    );

    // The same trial recorded with y craniocaudal, walking towards −y, plates turned.
    let rotated = parse_c3d(
        &fixture("synth_two_rotated.c3d"),
        &fields(&[("axes", "y,z")]),
        &options(),
    )
    .expect("the rotated C3D reads");
    assert_close(
        &result_json(&rotated),
        &b,
        "",
        &["ignored_columns", "warnings"],
    );
    // Given the wrong way round, the horse walks backwards: the result differs.
    let backwards = parse_c3d(
        &fixture("synth_two_rotated.c3d"),
        &fields(&[("axes", "y,z"), ("travel", "+")]),
        &options(),
    );
    let differs = match backwards {
        Err(_) => true,
        Ok(t) => process(&t, &ProcessOptions::new(500.0))
            .map(|r| serde_json::to_value(&r).expect("json")["peaks"] != b["peaks"])
            .unwrap_or(true),
    };
    assert!(
        differs,
        "travel=+ on a trial walking towards −y must not give the same result"
    );
}

#[test]
fn c3d_plates_agree_with_ezc3d_and_the_grf_points_up() {
    let c = read(&fixture("synth_two.c3d")).expect("reads");
    let mut warnings = Vec::new();
    let loads = plate_loads(&c, 0.001, &mut warnings).expect("plates");
    let expected: Value = serde_json::from_slice(&fixture("expected_plates.json")).expect("json");
    let expected = expected.as_array().expect("plates");
    assert_eq!(loads.len(), expected.len());
    for (load, e) in loads.iter().zip(expected) {
        for f in e["frames"].as_array().expect("frames") {
            let i = f["frame"].as_u64().expect("frame") as usize;
            for k in 0..3 {
                let force = f["force"][k].as_f64().expect("n");
                let cop_mm = f["center_of_pressure"][k].as_f64().expect("mm");
                assert!(
                    (load.force_n[i][k] - force).abs() < 1e-3 * force.abs().max(1.0),
                    "plate {} frame {i} force {k}",
                    load.number
                );
                assert!(
                    (load.cop_m[i][k] * 1000.0 - cop_mm).abs() < 0.05,
                    "plate {} frame {i} cop {k}: {} vs {cop_mm}",
                    load.number,
                    load.cop_m[i][k] * 1000.0
                );
            }
        }
    }
    // The GRF on the horse is up in stance (the CSV's sign).
    let csv = parse_csv(
        &fixture("synth_two.csv"),
        &BTreeMap::new(),
        &IngestOptions::default(),
    )
    .expect("csv");
    let t = parse_c3d(&fixture("synth_two.c3d"), &BTreeMap::new(), &options()).expect("c3d");
    let peak = |t: &horseback::ingest::Trial| match &t.grf {
        horseback::ingest::Grf::TwoHooves {
            fore_z_n, hind_z_n, ..
        } => (
            fore_z_n.iter().cloned().fold(f64::MIN, f64::max),
            hind_z_n.iter().cloned().fold(f64::MIN, f64::max),
        ),
        _ => panic!("two hooves expected"),
    };
    let (fc, hc) = peak(&csv);
    let (f3, h3) = peak(&t);
    assert!(
        fc > 1000.0 && (f3 - fc).abs() < 0.01 && (h3 - hc).abs() < 0.01,
        "{f3} vs {fc}, {h3} vs {hc}"
    );
    assert!(
        loads[0]
            .force_n
            .iter()
            .map(|f| f[2])
            .fold(f64::MIN, f64::max)
            > 1000.0
    );
}

async fn upload(
    app: &TestApp,
    horse: &str,
    query: &str,
    ct: &str,
    body: Vec<u8>,
) -> super::api_helpers::Answer {
    app.body(
        Method::POST,
        &format!("/api/v1/horses/{horse}/trials{query}"),
        ct,
        body,
    )
    .await
}

fn encoded_map() -> String {
    MARKER_MAP
        .bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() || b == b'_' {
                (b as char).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect()
}

#[tokio::test]
async fn c3d_raw_and_form_uploads_are_processed_like_the_csv() {
    let app = TestApp::new().await;
    let horse = app.horse("Cee", "Thoroughbred", 500.0).await;
    let bytes = fixture("synth_two.c3d");
    let a = upload(
        &app,
        &horse,
        &format!("?marker_map={}", encoded_map()),
        "application/octet-stream",
        bytes.clone(),
    )
    .await;
    assert_eq!(a.status, 202, "{}", a.text());
    let raw_id = a.json()["trial_id"].as_str().expect("id").to_string();
    // The rotated file as a web form sends it: a `.c3d` file name, octet-stream, fields.
    let (ct, body) = multipart(
        "walk.c3d",
        "application/octet-stream",
        &fixture("synth_two_rotated.c3d"),
        &[
            ("marker_map", MARKER_MAP),
            ("axes", "y,z"),
            ("side", "left"),
        ],
    );
    let a = upload(&app, &horse, "", &ct, body).await;
    assert_eq!(a.status, 202, "{}", a.text());
    let form_id = a.json()["trial_id"].as_str().expect("id").to_string();
    let a = upload(&app, &horse, "", "text/csv", fixture("synth_two.csv")).await;
    assert_eq!(a.status, 202, "{}", a.text());
    let csv_id = a.json()["trial_id"].as_str().expect("id").to_string();
    app.run_jobs().await;

    let get = |id: String| {
        let app = &app;
        async move {
            let a = app.get(&format!("/api/v1/trials/{id}")).await;
            assert_eq!(a.status, 200, "{}", a.text());
            a.json()
        }
    };
    let (raw, form, csv) = (
        get(raw_id.clone()).await,
        get(form_id).await,
        get(csv_id).await,
    );
    for t in [&raw, &form] {
        assert_eq!(t["status"], "done", "{t}");
        assert_eq!(t["format"], "c3d");
        assert_eq!(t["content_type"], "application/octet-stream");
        assert_close(
            &t["results"]["peaks"],
            &csv["results"]["peaks"],
            "peaks",
            &[],
        );
        assert_close(&t["stride"], &csv["stride"], "stride", &[]);
        assert_close(
            &t["fit"]["coefficients"],
            &csv["fit"]["coefficients"],
            "fit",
            &[],
        );
    }
    assert_eq!(form["file_name"], "walk.c3d");
    assert_eq!(form["metadata_fields"]["axes"], "y,z");
    let r = app.get(&format!("/api/v1/trials/{raw_id}/raw")).await;
    assert_eq!(r.status, 200);
    assert_eq!(r.header("content-type"), Some("application/octet-stream"));
    assert!(
        r.header("content-disposition")
            .is_some_and(|d| d.contains(".c3d")),
        "{:?}",
        r.header("content-disposition")
    );
    assert_eq!(r.body, bytes);
}

#[tokio::test]
async fn malformed_c3d_files_answer_422_naming_the_parameter() {
    let app = TestApp::new().await;
    let horse = app.horse("Bad", "Thoroughbred", 500.0).await;
    let good = fixture("synth_two.c3d");
    let renamed: Vec<u8> = {
        let mut b = good.clone();
        let n = b.len();
        for i in 0..n.saturating_sub(4) {
            if &b[i..i + 4] == b"RATE" {
                b[i + 3] = b'X';
            }
        }
        b
    };
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (renamed, "C3D parameter POINT:RATE is missing"),
        (good[..good.len() / 2].to_vec(), "truncated"),
        (good[..3000].to_vec(), "truncated"),
        (b"time_s,grf_z_n\n".repeat(50), "not a C3D file"),
    ];
    for (bytes, needle) in cases {
        let a = upload(
            &app,
            &horse,
            &format!("?marker_map={}", encoded_map()),
            "application/x-c3d",
            bytes,
        )
        .await;
        assert_eq!(a.status, 422, "{}", a.text());
        assert_eq!(a.header("content-type"), Some("application/problem+json"));
        assert!(
            a.text().contains(needle),
            "`{}` should say `{needle}`",
            a.text()
        );
    }
    // Several plates and no hoof markers: which hoof stood where cannot be told.
    let a = upload(&app, &horse, "", "application/octet-stream", good.clone()).await;
    assert_eq!(a.status, 422, "{}", a.text());
    assert!(a.text().contains("fore_coffin"), "{}", a.text());
    let a = upload(&app, &horse, "?axes=x,q", "application/octet-stream", good).await;
    assert_eq!(a.status, 422, "{}", a.text());
    assert!(a.text().contains("axes"), "{}", a.text());
    assert_eq!(app.count("trials").await, 0, "nothing stored");
}

#[test]
fn cli_processes_a_c3d_file_with_a_marker_map_file() {
    let dir = tempfile::tempdir().expect("tmp");
    let map = dir.path().join("map.json");
    std::fs::write(&map, MARKER_MAP).expect("write");
    let c3d =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/c3d/synth_two_rotated.c3d");
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_horseback"))
            .args(args)
            .output()
            .expect("runs")
    };
    let out = run(&[
        "process",
        c3d.to_str().expect("path"),
        "--mass-kg",
        "500",
        "--marker-map",
        map.to_str().expect("path"),
        "--axes",
        "y,z",
        "--travel",
        "-",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(v["model"], "full");
    assert!(v["fit"]["r"].as_f64().is_some_and(|r| r > 0.9));
    let bad = dir.path().join("bad.c3d");
    std::fs::write(&bad, &fixture("synth_two.c3d")[..2048]).expect("write");
    let out = run(&["process", bad.to_str().expect("path"), "--mass-kg", "500"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("truncated"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Upward GRF (the lab `up` component) per plate: peak, and the frames
/// where it exceeds `n` newtons.
fn grf_up(c: &horseback::ingest::c3d::C3d, up: usize) -> Vec<(f64, Vec<usize>)> {
    let mut w = Vec::new();
    let loads = plate_loads(c, 0.001, &mut w).expect("plates");
    loads
        .iter()
        .map(|l| {
            let g: Vec<f64> = l.force_n.iter().map(|f| f[up]).collect();
            let peak = g.iter().cloned().fold(f64::MIN, f64::max);
            (peak, (0..g.len()).filter(|&i| g[i] > 50.0).collect())
        })
        .collect()
}

#[test]
fn validation_c3d_samples_read_as_their_readme_says() {
    let Some(dir) = validation_dir("validation_c3d_samples_read_as_their_readme_says") else {
        return;
    };
    let dir = dir.join("c3d_samples");
    let open = |n: &str| read(&std::fs::read(dir.join(n)).expect("sample")).expect("reads");

    // PiG_Motion3_FF: 97 labels, 293 frames (725–1017) at 100 Hz, mm; 34 analog channels at
    // 1000 Hz; 3 TYPE-2 plates loaded in analog samples 613–1270, 1142–1804, 1691–2354;
    // Fz about −823 N on the plate.
    let c = open("PiG_Motion3_FF.c3d");
    assert_eq!(c.point_labels.len(), 97);
    assert_eq!(
        (c.frames(), c.first_frame, c.point_rate_hz),
        (293, 725, 100.0)
    );
    assert_eq!(c.point_units, "mm");
    assert_eq!(
        (c.analog.len(), c.analog_rate_hz, c.analog_per_frame),
        (34, 1000.0, 10)
    );
    for l in ["LASI", "RASI", "LTOE", "RTOE", "LHEE"] {
        assert!(c.point_labels.iter().any(|p| p == l), "{l}");
    }
    let plates = grf_up(&c, 2);
    assert_eq!(plates.len(), 3);
    for ((peak, frames), (a, b)) in plates.iter().zip([(613, 1270), (1142, 1804), (1691, 2354)]) {
        assert!((780.0..870.0).contains(peak), "peak {peak}");
        let (first, last) = (frames[0], frames[frames.len() - 1]);
        assert!(
            first.abs_diff(a / 10) <= 4 && last.abs_diff(b / 10) <= 4,
            "{first}–{last} vs {a}–{b}"
        );
    }
    // Left then right foot: mapped onto fore and hind, each plate goes to the foot on it
    // (the toe markers); the trial is a human's, so only the reading is checked here.
    let map = IngestOptions {
        marker_map: [
            ("LTOE".to_string(), "fore_toe".to_string()),
            ("RTOE".to_string(), "hind_toe".to_string()),
        ]
        .into(),
    };
    let t = parse_c3d(
        &std::fs::read(dir.join("PiG_Motion3_FF.c3d")).expect("sample"),
        &BTreeMap::new(),
        &map,
    );
    match t {
        Ok(t) => {
            assert_eq!(t.len(), 293);
            assert!((t.time_s[0] - 7.24).abs() < 1e-9);
        }
        Err(e) => assert!(e.to_string().contains("toe"), "{e}"),
    }

    // Eb015pi: INT, POINT:SCALE 0.08333, 450 frames at 50 Hz, 26 points; 16 analog
    // channels at 200 Hz, offset 2048; 2 TYPE-2 plates; peak Fz about −838 N.
    let c = open("Eb015pi.c3d");
    assert_eq!(
        (c.frames(), c.point_rate_hz, c.point_labels.len()),
        (450, 50.0, 26)
    );
    assert_eq!(
        (c.analog.len(), c.analog_rate_hz, c.analog_per_frame),
        (16, 200.0, 4)
    );
    assert_eq!(&c.point_labels[..3], &["RFT1", "RFT2", "RFT3"]);
    assert_eq!(c.analog_labels[0], "FX1");
    let plates = grf_up(&c, 2);
    assert_eq!(plates.len(), 2);
    let peak = plates.iter().map(|p| p.0).fold(f64::MIN, f64::max);
    assert!((800.0..880.0).contains(&peak), "peak {peak}");

    // type1: TYPE-1 plate, 296 frames at 100 Hz, 28 markers, analog 1 per frame, Y up,
    // Fz about −731 N (unverified scale).
    let c = open("type1.C3D");
    assert_eq!(
        (
            c.frames(),
            c.point_rate_hz,
            c.point_labels.len(),
            c.analog_per_frame
        ),
        (296, 100.0, 28, 1)
    );
    assert!(c.point_labels.iter().any(|l| l == "RASI"));
    let mut w = Vec::new();
    let loads = plate_loads(&c, 0.001, &mut w).expect("plates");
    assert_eq!(loads.len(), 1);
    let fz_min = loads[0]
        .force_n
        .iter()
        .map(|f| f[0].abs().max(f[1].abs()).max(f[2].abs()))
        .fold(0.0, f64::max);
    assert!((700.0..760.0).contains(&fz_min), "|F| peak {fz_min}");
}

#[tokio::test]
async fn the_c3d_migration_keeps_the_rows_of_a_database_made_before_it() {
    let dir = tempfile::tempdir().expect("tmp");
    let url = format!("sqlite://{}", dir.path().join("old.db").display());
    let pool = horseback::db::connect(&url, 1).await.expect("connect");
    // The database as the first migration left it, with a horse, a trial, its upload and job.
    let mut first = sqlx::migrate::Migrator::new(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("migrations")
            .join("sqlite"),
    )
    .await
    .expect("migrations");
    first.migrations = std::borrow::Cow::Owned(first.migrations[..1].to_vec());
    first.run(&pool).await.expect("the initial migration");
    for sql in [
        "INSERT INTO horses VALUES ('h', 'n', 'b', 'b', 500, NULL, NULL, NULL, NULL, 0, 't', 't')",
        "INSERT INTO trials VALUES ('t1', 'h', 'done', NULL, NULL, 'text/csv', 'csv', 's', 2, '{}', '{}', '{}', 'left', 200, 10, '[]', 't', 't')",
        "INSERT INTO trial_uploads VALUES ('t1', x'0102')",
        "INSERT INTO jobs (id, kind, trial_id, status, max_attempts, run_after, created_at) VALUES ('j', 'process_trial', 't1', 'done', 3, 't', 't')",
    ] {
        sqlx::query(sql).execute(&pool).await.expect(sql);
    }
    horseback::db::migrate(&pool)
        .await
        .expect("the later migrations");
    for (table, n) in [
        ("trials", 1),
        ("trial_uploads", 1),
        ("jobs", 1),
        ("horses", 1),
    ] {
        let c: i64 = sqlx::query_scalar(&format!("SELECT count(*) FROM {table}"))
            .fetch_one(&pool)
            .await
            .expect("count");
        assert_eq!(c, n, "{table}");
    }
    sqlx::query("INSERT INTO trials (id, horse_id, status, error, file_name, content_type, format, sha256, size_bytes, metadata_fields, metadata, options, side, sample_rate_hz, row_count, warnings, created_at, updated_at) VALUES ('t2', 'h', 'queued', NULL, 'w.c3d', 'application/octet-stream', 'c3d', 's2', 2, '{}', '{}', '{}', 'left', 200, 10, '[]', 't', 't')")
        .execute(&pool)
        .await
        .expect("'c3d' is allowed");
    assert!(
        sqlx::query("UPDATE trials SET format = 'xml' WHERE id = 't2'")
            .execute(&pool)
            .await
            .is_err(),
        "the CHECK stays"
    );
    // The foreign keys still cascade.
    sqlx::query("DELETE FROM trials WHERE id = 't1'")
        .execute(&pool)
        .await
        .expect("delete");
    let c: i64 = sqlx::query_scalar("SELECT count(*) FROM trial_uploads")
        .fetch_one(&pool)
        .await
        .expect("count");
    assert_eq!(c, 0);
}
