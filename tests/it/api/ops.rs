//! Operations and cross-cutting layers: health, readiness, metrics, request ids,
//! compression, the OpenAPI document (and its committed copy), the offline docs page.

use std::time::Duration;

use axum::body::Body;
use axum::http::Request;
use horseback::jobs::WorkerPool;
use serde_json::Value;

use crate::api_helpers::{assert_documented, openapi_json, TestApp};

#[tokio::test]
async fn healthz_answers_and_readyz_needs_the_workers() {
    let app = TestApp::new().await;
    let h = app.get("/healthz").await;
    assert_eq!(h.status, 200);
    assert_documented("GET", "/healthz", 200, &h.json());
    // No worker pool yet: not ready.
    let p = app.get("/readyz").await.problem(503);
    assert!(
        p["detail"].as_str().is_some_and(|d| d.contains("workers")),
        "{p}"
    );
    let pool = WorkerPool::start(app.state.db.clone(), app.state.queue.clone(), 2);
    let r = app.get("/readyz").await;
    assert_eq!(r.status, 200, "{}", r.text());
    assert_documented("GET", "/readyz", 200, &r.json());
    assert_eq!(r.json()["workers"]["alive"], 2);
    pool.shutdown(Duration::from_secs(5)).await;
    app.get("/readyz").await.problem(503);
}

#[tokio::test]
async fn the_pool_processes_an_upload_while_the_client_polls_the_job() {
    let app = TestApp::new().await;
    let pool = WorkerPool::start(app.state.db.clone(), app.state.queue.clone(), 2);
    let horse = app.horse("Polled", "Quarter Horse", 500.0).await;
    let csv = crate::api_helpers::synth_csv(21, "Quarter Horse", 500.0);
    let a = app
        .body(
            axum::http::Method::POST,
            &format!("/api/v1/horses/{horse}/trials"),
            "text/csv",
            csv.into_bytes(),
        )
        .await;
    assert_eq!(a.status, 202);
    let job = a.json()["job_id"].as_str().expect("job").to_string();
    let mut status = String::new();
    for _ in 0..600 {
        status = app.get(&format!("/api/v1/jobs/{job}")).await.json()["status"]
            .as_str()
            .unwrap_or("")
            .to_string();
        if status == "done" || status == "failed" {
            break;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert_eq!(status, "done");
    let report = pool.shutdown(Duration::from_secs(5)).await;
    assert_eq!(report.finished, 2);
    assert_eq!(report.requeued, 0);
}

#[tokio::test]
async fn metrics_count_requests_by_route_and_status_and_show_the_queue() {
    let app = TestApp::new().await;
    let horse = app.horse("Counted", "Quarter Horse", 500.0).await;
    app.get(&format!("/api/v1/horses/{horse}")).await;
    app.get(&format!("/api/v1/horses/{horse}")).await;
    app.get("/api/v1/horses/not-an-id").await;
    let m = app.get("/metrics").await;
    assert_eq!(m.status, 200);
    assert!(m
        .header("content-type")
        .is_some_and(|t| t.starts_with("text/plain")));
    let text = m.text();
    assert!(
        text.contains("horseback_http_requests_total{method=\"GET\",route=\"/api/v1/horses/{id}\",status=\"200\"} 2"),
        "{text}"
    );
    assert!(text.contains("horseback_http_requests_total{method=\"GET\",route=\"/api/v1/horses/{id}\",status=\"404\"} 1"));
    assert!(text.contains(
        "horseback_http_requests_total{method=\"POST\",route=\"/api/v1/horses\",status=\"201\"} 1"
    ));
    assert!(text.contains("horseback_http_request_duration_seconds_bucket{method=\"GET\",route=\"/api/v1/horses/{id}\",status=\"200\",le=\"+Inf\"} 2"));
    assert!(text.contains("horseback_jobs_queue_depth 0"));
    assert!(text.contains("horseback_job_outcomes_total{outcome=\"done\"} 0"));
    // The new horse queued its breed's recompute: counted apart from the trial jobs, so a
    // benchmark can wait for every prediction to be current (scripts/match_load.sh).
    assert!(
        text.contains("horseback_recompute_jobs{status=\"queued\"} 1"),
        "{text}"
    );
    app.run_jobs().await;
    let text = app.get("/metrics").await.text();
    assert!(
        text.contains("horseback_recompute_jobs{status=\"queued\"} 0"),
        "{text}"
    );
    assert!(
        text.contains("horseback_recompute_jobs{status=\"done\"} 1"),
        "{text}"
    );
    assert!(text.contains("horseback_jobs{status=\"done\"} 0"), "{text}");
}

#[tokio::test]
async fn a_request_id_is_made_when_absent_and_kept_when_given() {
    let app = TestApp::new().await;
    let a = app.get("/healthz").await;
    let made = a.header("x-request-id").expect("a request id");
    assert_eq!(made.len(), 36, "a UUID: {made}");
    let req = Request::get("/api/v1/horses/nope")
        .header("x-request-id", "abc-123")
        .body(Body::empty())
        .expect("request");
    let a = app.send(req).await;
    assert_eq!(a.header("x-request-id"), Some("abc-123"));
    a.problem(404);
}

#[tokio::test]
async fn answers_are_gzipped_when_the_client_accepts_it() {
    let app = TestApp::new().await;
    let req = Request::get("/openapi.json")
        .header("accept-encoding", "gzip")
        .body(Body::empty())
        .expect("request");
    let a = app.send(req).await;
    assert_eq!(a.status, 200);
    assert_eq!(a.header("content-encoding"), Some("gzip"));
    assert_eq!(&a.body[..2], &[0x1f, 0x8b], "gzip magic");
}

#[tokio::test]
async fn the_docs_page_and_its_scripts_are_served_from_the_binary() {
    let app = TestApp::new().await;
    let page = app.get("/docs/").await;
    assert_eq!(page.status, 200);
    let html = page.text();
    assert!(html.contains("swagger-ui"), "{html}");
    // Every script and stylesheet the page loads is local (no CDN): fetch them.
    for asset in [
        "swagger-ui.css",
        "swagger-ui-bundle.js",
        "swagger-ui-standalone-preset.js",
        "swagger-initializer.js",
    ] {
        let a = app.get(&format!("/docs/{asset}")).await;
        assert_eq!(a.status, 200, "{asset}");
        assert!(!a.body.is_empty(), "{asset}");
    }
    assert!(
        !html.contains("https://"),
        "the page must not load anything from the internet"
    );
    let init = app.get("/docs/swagger-initializer.js").await.text();
    assert!(init.contains("/openapi.json"), "{init}");
}

#[tokio::test]
async fn the_served_openapi_document_is_the_generated_one_and_is_3_1() {
    let app = TestApp::new().await;
    let served = app.get("/openapi.json").await.json();
    assert_eq!(&served, openapi_json());
    assert!(
        served["openapi"]
            .as_str()
            .is_some_and(|v| v.starts_with("3.1")),
        "{}",
        served["openapi"]
    );
}

/// The committed copy at `openapi/openapi.json` must equal the generated document.
/// Regenerate it with `UPDATE_OPENAPI=1 cargo test --test it openapi_committed`.
#[test]
fn openapi_committed_copy_matches_the_generated_document() {
    let generated =
        serde_json::to_string_pretty(&horseback::router::openapi()).expect("serialise") + "\n";
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("openapi/openapi.json");
    if std::env::var_os("UPDATE_OPENAPI").is_some() {
        std::fs::create_dir_all(path.parent().expect("parent")).expect("mkdir openapi");
        std::fs::write(&path, &generated).expect("write openapi/openapi.json");
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "openapi/openapi.json differs from the document the code generates; if the API change is intended, run\n  UPDATE_OPENAPI=1 cargo test --test it openapi_committed\nand commit the file"
    );
}

#[test]
fn every_operation_documents_its_errors_as_problems() {
    let doc = openapi_json();
    let paths = doc["paths"].as_object().expect("paths");
    let mut operations = 0;
    for (path, item) in paths {
        for (method, op) in item.as_object().expect("path item") {
            operations += 1;
            let responses = op["responses"].as_object().expect("responses");
            for code in ["500", "503"] {
                assert!(responses.contains_key(code), "{method} {path} lacks {code}");
            }
            for (code, r) in responses {
                // hyper's own answer to an address past 64 KiB, before any layer of ours:
                // documented as it is, with no body (everything this server answers is a
                // problem, below).
                if code == "414" {
                    assert!(
                        r.get("content").is_none(),
                        "{method} {path} 414 has no body: {r}"
                    );
                    continue;
                }
                if code.starts_with('4') || code.starts_with('5') {
                    let schema = &r["content"]["application/problem+json"]["schema"];
                    assert_eq!(
                        schema["$ref"], "#/components/schemas/Problem",
                        "{method} {path} {code}: {r}"
                    );
                }
            }
            assert!(
                responses.keys().any(|c| c.starts_with('2')),
                "{method} {path} has no success answer"
            );
        }
    }
    // docs/api.md's endpoints of horses, trials, jobs, the model and operations.
    for (method, path) in [
        ("post", "/api/v1/horses"),
        ("get", "/api/v1/horses"),
        ("get", "/api/v1/horses/{id}"),
        ("patch", "/api/v1/horses/{id}"),
        ("delete", "/api/v1/horses/{id}"),
        ("post", "/api/v1/horses/{id}/trials"),
        ("get", "/api/v1/horses/{id}/trials"),
        ("get", "/api/v1/trials/{id}"),
        ("get", "/api/v1/trials/{id}/series"),
        ("get", "/api/v1/trials/{id}/raw"),
        ("post", "/api/v1/trials/{id}/reprocess"),
        ("get", "/api/v1/trials/{id}/plot.svg"),
        ("get", "/api/v1/jobs/{id}"),
        ("post", "/api/v1/simulate"),
        ("post", "/api/v1/fit"),
        ("post", "/api/v1/inverse-dynamics"),
        ("get", "/healthz"),
        ("get", "/readyz"),
        ("get", "/metrics"),
    ] {
        assert!(
            doc["paths"][path][method].is_object(),
            "{method} {path} is not in the document"
        );
    }
    assert!(operations >= 19);
    let _: &Value = doc;
}

#[tokio::test]
async fn a_request_over_the_timeout_is_a_503_problem() {
    let app = TestApp::new()
        .config(|c| c.request_timeout = Duration::from_millis(1))
        .await;
    // A fit of one stride takes well over a millisecond (16 starts of least squares).
    let (f1, f2) = horseback::synth::idealised_walk_forces(400);
    let measured: Vec<f64> = f1
        .iter()
        .zip(&f2)
        .map(|(a, b)| 0.02 * a + 0.01 * b)
        .collect();
    let body = serde_json::json!({"fs_hz": 200, "shoulder_jrf_n": f1, "hip_jrf_n": f2, "measured_back_force_n": measured});
    let a = app.post_json("/api/v1/fit", &body).await;
    let p = a.problem(503);
    assert!(
        p["detail"].as_str().is_some_and(|d| d.contains("too long")),
        "{p}"
    );
}
