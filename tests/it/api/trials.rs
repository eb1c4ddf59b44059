//! Trials: upload as CSV, JSON and a form; the job; results, series (JSON and CSV), plots
//! and raw bytes; duplicates; reprocessing; refusals; the bounded queue.

use axum::http::Method;
use serde_json::{json, Value};

use crate::api_helpers::{assert_documented, multipart, synth_csv, synth_json, TestApp};

async fn upload_csv(
    app: &TestApp,
    horse: &str,
    csv: &str,
    query: &str,
) -> crate::api_helpers::Answer {
    app.body(
        Method::POST,
        &format!("/api/v1/horses/{horse}/trials{query}"),
        "text/csv",
        csv.as_bytes().to_vec(),
    )
    .await
}

/// Check a processed trial end to end: status, results, series JSON and CSV, raw bytes, plot.
async fn check_done(app: &TestApp, trial_id: &str, raw: &[u8], raw_type: &str) -> Value {
    let a = app.get(&format!("/api/v1/trials/{trial_id}")).await;
    assert_eq!(a.status, 200, "{}", a.text());
    let t = a.json();
    assert_documented("GET", "/api/v1/trials/{id}", 200, &t);
    assert_eq!(t["status"], "done", "{t}");
    assert!(t["error"].is_null());
    assert!(t["model_version"]
        .as_str()
        .is_some_and(|v| v.starts_with("horseback-model/")));
    assert!(
        t["stride"]["time_s"]
            .as_f64()
            .is_some_and(|s| (0.7..1.7).contains(&s)),
        "{}",
        t["stride"]
    );
    let peak = t["results"]["metrics"]["peak_n"].as_f64().expect("peak_n");
    assert!(peak > 0.0);
    // Back sensors were present: the fit exists, with standard errors and the thesis test.
    assert_eq!(t["results"]["coefficients_source"]["kind"], "fit");
    assert!(
        t["fit"]["r"].as_f64().is_some_and(|r| r > 0.9),
        "{}",
        t["fit"]
    );
    assert!(t["fit"]["standard_errors"].is_object());
    assert!(
        t["fit"].get("back_force_n").is_none(),
        "the trial's fit leaves the series to /series"
    );

    let s = app.get(&format!("/api/v1/trials/{trial_id}/series")).await;
    assert_eq!(s.status, 200);
    assert_eq!(s.header("content-type"), Some("application/json"));
    let series = s.json();
    let doc = crate::api_helpers::openapi_json();
    crate::api_helpers::conforms(
        doc,
        &json!({"$ref": "#/components/schemas/Series"}),
        &series,
        "$",
    )
    .expect("the series match their schema");
    let n = series["phase_pct"].as_array().expect("phase").len();
    assert!(n > 100);
    assert_eq!(
        series["back_force_model_n"].as_array().map(Vec::len),
        Some(n)
    );
    assert_eq!(
        series["back_force_measured_n"].as_array().map(Vec::len),
        Some(n)
    );
    assert!(!series["joints"].as_array().expect("joints").is_empty());
    let model_peak = series["back_force_model_n"]
        .as_array()
        .expect("model")
        .iter()
        .filter_map(Value::as_f64)
        .fold(f64::MIN, f64::max);
    assert!(
        (model_peak - peak).abs() < 1e-9,
        "series peak {model_peak} vs metrics {peak}"
    );

    let c = app
        .get(&format!("/api/v1/trials/{trial_id}/series?format=csv"))
        .await;
    assert_eq!(c.status, 200);
    assert!(c
        .header("content-type")
        .is_some_and(|t| t.starts_with("text/csv")));
    let text = c.text();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    assert_eq!(header[0], "phase_pct");
    assert!(header.contains(&"back_force_model_n") && header.contains(&"back_force_measured_n"));
    assert!(header.iter().any(|h| h.ends_with("_moment_nm")));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), n);
    let col = header
        .iter()
        .position(|h| *h == "back_force_model_n")
        .expect("column");
    let csv_peak = rows
        .iter()
        .map(|r| {
            r.split(',')
                .nth(col)
                .expect("cell")
                .parse::<f64>()
                .expect("number")
        })
        .fold(f64::MIN, f64::max);
    assert!((csv_peak - peak).abs() < 1e-9);

    let r = app.get(&format!("/api/v1/trials/{trial_id}/raw")).await;
    assert_eq!(r.status, 200);
    assert_eq!(r.body, raw, "raw bytes as uploaded");
    assert_eq!(r.header("content-type"), Some(raw_type));

    for kind in ["back", "jrf", "grf"] {
        let p = app
            .get(&format!("/api/v1/trials/{trial_id}/plot.svg?kind={kind}"))
            .await;
        assert_eq!(p.status, 200, "{kind}: {}", p.text());
        assert_eq!(p.header("content-type"), Some("image/svg+xml"));
        let svg = p.text();
        assert!(svg.contains("<svg") && svg.contains("</svg>"), "{kind}");
    }
    t
}

#[tokio::test]
async fn a_csv_upload_is_queued_processed_and_readable_in_every_form() {
    let app = TestApp::new().await;
    let horse = app.horse("Bella", "Quarter Horse", 500.0).await;
    let csv = synth_csv(1, "Quarter Horse", 500.0);
    let a = upload_csv(
        &app,
        &horse,
        &csv,
        "?side=left&load_kg=12&file_name=bella-1.csv",
    )
    .await;
    assert_eq!(a.status, 202, "{}", a.text());
    let body = a.json();
    assert_documented("POST", "/api/v1/horses/{id}/trials", 202, &body);
    assert_eq!(body["status"], "queued");
    let trial_id = body["trial_id"].as_str().expect("trial id").to_string();
    let job_id = body["job_id"].as_str().expect("job id").to_string();
    assert_eq!(
        a.header("location"),
        Some(format!("/api/v1/trials/{trial_id}").as_str())
    );

    // Stored before any processing: queued, raw bytes there, results not yet.
    let t = app.get(&format!("/api/v1/trials/{trial_id}")).await.json();
    assert_eq!(t["status"], "queued");
    assert!(t["results"].is_null());
    assert_eq!(t["file_name"], "bella-1.csv");
    app.get(&format!("/api/v1/trials/{trial_id}/series"))
        .await
        .problem(409);
    let j = app.get(&format!("/api/v1/jobs/{job_id}")).await;
    assert_eq!(j.status, 200);
    assert_documented("GET", "/api/v1/jobs/{id}", 200, &j.json());
    assert_eq!(j.json()["status"], "queued");
    assert_eq!(j.json()["attempts"], 0);

    assert_eq!(app.run_jobs().await, 1);
    let j = app.get(&format!("/api/v1/jobs/{job_id}")).await.json();
    assert_eq!(j["status"], "done");
    assert_eq!(j["progress"], 1.0);
    assert_eq!(j["attempts"], 1);
    assert!(j["started_at"].is_string() && j["finished_at"].is_string());

    check_done(&app, &trial_id, csv.as_bytes(), "text/csv").await;
    let h = app.get(&format!("/api/v1/horses/{horse}")).await.json();
    assert_eq!(h["summary"]["trials"]["done"], 1);

    let list = app.get(&format!("/api/v1/horses/{horse}/trials")).await;
    assert_eq!(list.status, 200);
    let list = list.json();
    assert_documented("GET", "/api/v1/horses/{id}/trials", 200, &list);
    assert_eq!(list["items"][0]["id"], trial_id.as_str());
    assert!(list["items"][0]["back_force_peak_n"].as_f64().is_some());
    let done = app
        .get(&format!("/api/v1/horses/{horse}/trials?status=failed"))
        .await
        .json();
    assert_eq!(done["items"].as_array().map(Vec::len), Some(0));
}

#[tokio::test]
async fn a_json_upload_is_processed_and_its_raw_bytes_kept() {
    let app = TestApp::new().await;
    let horse = app.horse("Jet", "Thoroughbred", 535.0).await;
    let body = synth_json(2, "Thoroughbred", 535.0)
        .to_string()
        .into_bytes();
    let a = app
        .body(
            Method::POST,
            &format!("/api/v1/horses/{horse}/trials"),
            "application/json",
            body.clone(),
        )
        .await;
    assert_eq!(a.status, 202, "{}", a.text());
    let trial_id = a.json()["trial_id"].as_str().expect("id").to_string();
    app.run_jobs().await;
    let t = check_done(&app, &trial_id, &body, "application/json").await;
    assert_eq!(t["format"], "json");
    assert_eq!(t["metadata"]["condition"], "loaded");
}

#[tokio::test]
async fn a_multipart_upload_takes_metadata_from_its_form_fields() {
    let app = TestApp::new().await;
    let horse = app.horse("Form", "Quarter Horse", 500.0).await;
    let csv = synth_csv(4, "Quarter Horse", 500.0);
    let (ct, body) = multipart(
        "walk-04.csv",
        "text/csv",
        csv.as_bytes(),
        &[("side", "right"), ("load_kg", "12"), ("notes", "")],
    );
    let a = app
        .body(
            Method::POST,
            &format!("/api/v1/horses/{horse}/trials"),
            &ct,
            body,
        )
        .await;
    assert_eq!(a.status, 202, "{}", a.text());
    let trial_id = a.json()["trial_id"].as_str().expect("id").to_string();
    app.run_jobs().await;
    let t = check_done(&app, &trial_id, csv.as_bytes(), "text/csv").await;
    assert_eq!(t["file_name"], "walk-04.csv");
    assert_eq!(t["side"], "right");
    assert_eq!(t["metadata"]["side"], "right");
    assert_eq!(t["metadata_fields"]["load_kg"], "12");
}

#[tokio::test]
async fn the_same_bytes_twice_answer_200_with_the_existing_trial() {
    let app = TestApp::new().await;
    let horse = app.horse("Twice", "Quarter Horse", 500.0).await;
    let csv = synth_csv(5, "Quarter Horse", 500.0);
    let first = upload_csv(&app, &horse, &csv, "").await;
    assert_eq!(first.status, 202);
    let id = first.json()["trial_id"].as_str().expect("id").to_string();
    let before = app.fingerprint().await;
    let again = upload_csv(&app, &horse, &csv, "?side=right").await;
    assert_eq!(again.status, 200, "{}", again.text());
    assert_documented("POST", "/api/v1/horses/{id}/trials", 200, &again.json());
    assert_eq!(again.json()["id"], id.as_str());
    assert_eq!(
        again.header("location"),
        Some(format!("/api/v1/trials/{id}").as_str())
    );
    assert_eq!(
        app.fingerprint().await,
        before,
        "a duplicate stores nothing"
    );
    // Another horse may have the same file.
    let other = app.horse("Other", "Quarter Horse", 500.0).await;
    assert_eq!(upload_csv(&app, &other, &csv, "").await.status, 202);
}

#[tokio::test]
async fn reprocessing_queues_a_new_job_and_keeps_one_result() {
    let app = TestApp::new().await;
    let horse = app.horse("Again", "Quarter Horse", 500.0).await;
    let csv = synth_csv(6, "Quarter Horse", 500.0);
    let a = upload_csv(&app, &horse, &csv, "").await;
    let trial_id = a.json()["trial_id"].as_str().expect("id").to_string();
    let first_job = a.json()["job_id"].as_str().expect("id").to_string();
    app.run_jobs().await;
    let r = app
        .body(
            Method::POST,
            &format!("/api/v1/trials/{trial_id}/reprocess"),
            "",
            Vec::new(),
        )
        .await;
    assert_eq!(r.status, 202, "{}", r.text());
    assert_documented("POST", "/api/v1/trials/{id}/reprocess", 202, &r.json());
    let job = r.json()["job_id"].as_str().expect("id").to_string();
    assert_ne!(job, first_job);
    // Asking again while it is queued answers the same job.
    let r2 = app
        .body(
            Method::POST,
            &format!("/api/v1/trials/{trial_id}/reprocess"),
            "",
            Vec::new(),
        )
        .await;
    assert_eq!(r2.json()["job_id"], job.as_str());
    assert_eq!(
        app.get(&format!("/api/v1/trials/{trial_id}")).await.json()["status"],
        "queued"
    );
    assert_eq!(app.run_jobs().await, 1);
    let t = app.get(&format!("/api/v1/trials/{trial_id}")).await.json();
    assert_eq!(t["status"], "done");
    assert_eq!(t["job_id"], job.as_str());
    assert_eq!(app.count("jobs WHERE trial_id IS NOT NULL").await, 2);
    assert_eq!(app.count("trial_results").await, 1);
    assert_eq!(app.count("fits").await, 1);
}

#[tokio::test]
async fn a_trot_is_stored_and_its_job_fails_with_the_reason() {
    let app = TestApp::new().await;
    let horse = app.horse("Trotter", "Quarter Horse", 500.0).await;
    let csv = synth_csv(7, "Quarter Horse", 500.0);
    let a = upload_csv(&app, &horse, &csv, "?gait=trot").await;
    assert_eq!(a.status, 202, "{}", a.text());
    let body = a.json();
    assert!(body["warnings"]
        .as_array()
        .expect("warnings")
        .iter()
        .any(|w| w.as_str().is_some_and(|w| w.contains("trot"))));
    app.run_jobs().await;
    let t = app
        .get(&format!(
            "/api/v1/trials/{}",
            body["trial_id"].as_str().expect("id")
        ))
        .await
        .json();
    assert_eq!(t["status"], "failed");
    assert!(
        t["error"]
            .as_str()
            .is_some_and(|e| e.contains("gait `trot`")),
        "{}",
        t["error"]
    );
    let j = app
        .get(&format!(
            "/api/v1/jobs/{}",
            body["job_id"].as_str().expect("id")
        ))
        .await
        .json();
    assert_eq!(j["status"], "failed");
    assert_eq!(j["attempts"], 1, "a model refusal is not retried");
    let p = app
        .get(&format!(
            "/api/v1/trials/{}/series",
            body["trial_id"].as_str().expect("id")
        ))
        .await
        .problem(409);
    assert!(p["detail"].as_str().is_some_and(|d| d.contains("trot")));
    // Raw bytes are kept for a later model version.
    assert_eq!(
        app.get(&format!(
            "/api/v1/trials/{}/raw",
            body["trial_id"].as_str().expect("id")
        ))
        .await
        .body,
        csv.as_bytes()
    );
}

#[tokio::test]
async fn a_full_queue_answers_503_with_retry_after_and_stores_nothing() {
    let app = TestApp::new().queue(|q| q.queue_limit = 1).await;
    let horse = app.horse("Busy", "Quarter Horse", 500.0).await;
    assert_eq!(
        upload_csv(&app, &horse, &synth_csv(8, "Quarter Horse", 500.0), "")
            .await
            .status,
        202
    );
    let before = app.fingerprint().await;
    let a = upload_csv(&app, &horse, &synth_csv(9, "Quarter Horse", 500.0), "").await;
    let p = a.problem(503);
    assert!(
        a.header("retry-after")
            .is_some_and(|s| s.parse::<u64>().is_ok()),
        "Retry-After"
    );
    assert_documented("POST", "/api/v1/horses/{id}/trials", 503, &p);
    assert_eq!(app.fingerprint().await, before);
    // Accepted work is not dropped: it runs, and the queue takes uploads again.
    assert_eq!(app.run_jobs().await, 1);
    assert_eq!(
        upload_csv(&app, &horse, &synth_csv(9, "Quarter Horse", 500.0), "")
            .await
            .status,
        202
    );
}

#[tokio::test]
async fn a_trial_without_back_sensors_uses_the_breed_mean_and_has_no_fit() {
    let app = TestApp::new().await;
    let horse = app.horse("Plain", "Thoroughbred", 520.0).await;
    let mut p = horseback::synth::SynthParams::new(10, "Thoroughbred", 520.0);
    p.sensors = false;
    let csv = horseback::synth::generate(&p).expect("trial").to_csv();
    let a = upload_csv(&app, &horse, &csv, "").await;
    assert_eq!(a.status, 202, "{}", a.text());
    app.run_jobs().await;
    let t = app
        .get(&format!(
            "/api/v1/trials/{}",
            a.json()["trial_id"].as_str().expect("id")
        ))
        .await
        .json();
    assert_documented("GET", "/api/v1/trials/{id}", 200, &t);
    assert_eq!(t["status"], "done");
    assert!(t["fit"].is_null());
    assert_eq!(t["results"]["coefficients_source"]["kind"], "thesis_mean");
    assert_eq!(app.count("fits").await, 0);
}

#[tokio::test]
async fn the_model_option_is_stored_with_the_trial_and_used_by_its_job() {
    let app = TestApp::new().await;
    let horse = app.horse("Approx", "Quarter Horse", 500.0).await;
    let a = upload_csv(
        &app,
        &horse,
        &synth_csv(14, "Quarter Horse", 500.0),
        "?model=approximate",
    )
    .await;
    assert_eq!(a.status, 202, "{}", a.text());
    let id = a.json()["trial_id"].as_str().expect("id").to_string();
    app.run_jobs().await;
    let t = app.get(&format!("/api/v1/trials/{id}")).await.json();
    assert_documented("GET", "/api/v1/trials/{id}", 200, &t);
    assert_eq!(t["options"]["model"], "approximate");
    assert!(
        t["metadata_fields"].get("model").is_none(),
        "an option is not metadata"
    );
    assert_eq!(t["results"]["model"], "approximate");
    assert!(t["results"]["peaks"]["fore_top_force_n"].is_null());
    let s = app.get(&format!("/api/v1/trials/{id}/series")).await.json();
    assert!(s["fore_top_force_n"].is_null());
    assert_eq!(s["joints"].as_array().map(Vec::len), Some(0));
    let csv = app
        .get(&format!("/api/v1/trials/{id}/series?format=csv"))
        .await
        .text();
    let header = csv.lines().next().expect("header");
    assert!(
        header.starts_with("phase_pct,fore_top_force_n,hip_force_n,"),
        "{header}"
    );
    let first = csv.lines().nth(1).expect("row");
    assert!(
        first.split(',').nth(1) == Some(""),
        "an absent series is an empty cell: {first}"
    );
}

#[test]
fn series_csv_text_cells_cannot_become_spreadsheet_formulas() {
    use horseback::api::trials::csv_text;
    assert_eq!(csv_text("=HYPERLINK(\"x\")"), "\"'=HYPERLINK(\"\"x\"\")\"");
    assert_eq!(csv_text("+1"), "'+1");
    assert_eq!(csv_text("-cmd"), "'-cmd");
    assert_eq!(csv_text("@sum"), "'@sum");
    assert_eq!(csv_text("fore_fetlock_force_n"), "fore_fetlock_force_n");
    assert_eq!(csv_text("a,b"), "\"a,b\"");
}
