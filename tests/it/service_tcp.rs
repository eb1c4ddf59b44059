//! The real binary over TCP, as the README's curl examples use it: create a horse, upload
//! a synthetic trial as CSV, as JSON and as a form, wait for the jobs, read results,
//! series, plots and raw bytes; stop with SIGTERM.

use std::time::Duration;

use serde_json::json;

use super::api_helpers::{multipart, synth_csv, synth_json};
use super::service_helpers::Server;

#[test]
fn the_binary_serves_uploads_in_every_form_over_tcp_and_stops_on_sigterm() {
    let dir = tempfile::tempdir().expect("temp dir");
    let server = Server::start(&dir.path().join("tcp.db"), 2);
    assert_eq!(
        server.get("/readyz").status,
        200,
        "ready once the address is printed"
    );

    let h = server.request(
        "POST",
        "/api/v1/horses",
        Some("application/json"),
        json!({"name": "Tcp", "breed": "Quarter Horse", "mass_kg": 500})
            .to_string()
            .as_bytes(),
    );
    assert_eq!(h.status, 201, "{}", h.text());
    let horse = h.json()["id"].as_str().expect("id").to_string();
    let trials = format!("/api/v1/horses/{horse}/trials");

    let csv = synth_csv(51, "Quarter Horse", 500.0).into_bytes();
    let json_body = synth_json(52, "Quarter Horse", 500.0)
        .to_string()
        .into_bytes();
    let form_file = synth_csv(53, "Quarter Horse", 500.0).into_bytes();
    let (form_type, form) = multipart(
        "walk.csv",
        "text/csv",
        &form_file,
        &[("side", "left"), ("load_kg", "12")],
    );
    let uploads = [
        (
            format!("{trials}?side=left"),
            "text/csv".to_string(),
            csv.clone(),
            csv,
            "text/csv",
        ),
        (
            trials.clone(),
            "application/json".to_string(),
            json_body.clone(),
            json_body,
            "application/json",
        ),
        (trials.clone(), form_type, form, form_file, "text/csv"),
    ];
    let mut accepted = Vec::new();
    for (path, ct, body, raw, raw_type) in uploads {
        let a = server.request("POST", &path, Some(&ct), &body);
        assert_eq!(a.status, 202, "{ct}: {}", a.text());
        let location = a.header("location").expect("Location").to_string();
        let b = a.json();
        assert_eq!(
            location,
            format!("/api/v1/trials/{}", b["trial_id"].as_str().expect("id"))
        );
        accepted.push((b, raw, raw_type));
    }
    for (b, raw, raw_type) in &accepted {
        let job = server.wait_job(b["job_id"].as_str().expect("job"), Duration::from_secs(120));
        assert_eq!(job["status"], "done", "{job}");
        let id = b["trial_id"].as_str().expect("id");
        let t = server.get(&format!("/api/v1/trials/{id}")).json();
        assert_eq!(t["status"], "done");
        assert!(t["results"]["metrics"]["peak_n"]
            .as_f64()
            .is_some_and(|p| p > 0.0));
        assert!(t["fit"]["r"].as_f64().is_some());
        let s = server.get(&format!("/api/v1/trials/{id}/series"));
        assert_eq!(s.status, 200);
        assert!(s.json()["back_force_model_n"]
            .as_array()
            .is_some_and(|a| a.len() > 100));
        let c = server.get(&format!("/api/v1/trials/{id}/series?format=csv"));
        assert!(c.text().starts_with("phase_pct,"));
        let p = server.get(&format!("/api/v1/trials/{id}/plot.svg?kind=back"));
        assert_eq!(p.status, 200);
        assert_eq!(p.header("content-type"), Some("image/svg+xml"));
        assert!(p.text().contains("<svg"));
        let r = server.get(&format!("/api/v1/trials/{id}/raw"));
        assert_eq!(&r.body, raw, "raw bytes");
        assert_eq!(r.header("content-type"), Some(*raw_type));
    }
    let metrics = server.get("/metrics").text();
    assert!(
        metrics.contains("horseback_job_outcomes_total{outcome=\"done\"} 3"),
        "{metrics}"
    );

    let status = server.terminate();
    assert!(status.success(), "exit after SIGTERM: {status:?}");
}
