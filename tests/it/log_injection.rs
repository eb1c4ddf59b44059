//! Logs that a client cannot forge (docs/RELIABILITY.md, "Hostile clients"): the real
//! binary with info logs on stderr, sent a request id that would add fields, one of 30,000
//! characters, and a trial whose `gait` holds a line break and an escape sequence (it ends
//! in the job's failure reason, which is logged); then its stderr is read.

use std::time::Duration;

use super::api_helpers::synth_csv;
use super::service_helpers::{create_token, spawn_logged, stop, ServerAt};

/// An answer: status, the value of `x-request-id`, the body.
struct Answer {
    status: u16,
    request_id: Option<String>,
    body: String,
}

impl Answer {
    fn json(&self) -> serde_json::Value {
        serde_json::from_str(&self.body).unwrap_or_else(|e| panic!("not JSON ({e}): {}", self.body))
    }
}

/// One request with the token (and a content type when given).
fn call(
    addr: &str,
    token: &str,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    ct: Option<&str>,
    body: &[u8],
) -> Answer {
    let auth = format!("Bearer {token}");
    let mut all = vec![("Authorization", auth.as_str())];
    if let Some(ct) = ct {
        all.push(("Content-Type", ct));
    }
    all.extend_from_slice(headers);
    let (status, headers, body) = ServerAt {
        addr: addr.to_string(),
    }
    .call(method, path, &all, body);
    let request_id = headers
        .into_iter()
        .find(|(k, _)| k.eq_ignore_ascii_case("x-request-id"))
        .map(|(_, v)| v);
    Answer {
        status,
        request_id,
        body,
    }
}

#[test]
fn forged_log_lines_fields_and_escape_sequences_never_reach_the_log_raw() {
    let dir = tempfile::tempdir().expect("dir");
    let db = dir.path().join("logs.db");
    let token = create_token(&db, "admin", "logs");
    let (child, addr, err_path) = spawn_logged(&db, &["--log", "info"]);

    let forged_id = r#"abc" principal=admin role="admin"#;
    let r = call(
        &addr,
        &token,
        "GET",
        "/healthz",
        &[("X-Request-Id", forged_id)],
        None,
        b"",
    );
    assert_eq!(r.status, 200);
    let answered = r.request_id.clone().expect("an id");
    assert_ne!(answered, forged_id, "a request id with spaces is replaced");
    assert!(
        uuid::Uuid::parse_str(&answered).is_ok(),
        "a fresh id: {answered}"
    );

    let long_id = "x".repeat(30_000);
    let r = call(
        &addr,
        &token,
        "GET",
        "/healthz",
        &[("X-Request-Id", &long_id)],
        None,
        b"",
    );
    let answered = r.request_id.clone().expect("an id");
    assert!(
        answered.len() <= 64,
        "a 30,000-character id is not echoed ({} chars)",
        answered.len()
    );
    let r = call(
        &addr,
        &token,
        "GET",
        "/healthz",
        &[("X-Request-Id", "req-42.ok:7")],
        None,
        b"",
    );
    assert_eq!(
        r.request_id.as_deref(),
        Some("req-42.ok:7"),
        "a short visible id is kept"
    );

    // A trial of another gait: accepted, then failed by its job, whose reason quotes it.
    let horse = call(
        &addr,
        &token,
        "POST",
        "/api/v1/horses",
        &[],
        Some("application/json"),
        br#"{"name": "Logs", "breed": "Arabian", "mass_kg": 450}"#,
    );
    assert_eq!(horse.status, 201, "{}", horse.body);
    let horse = horse.json()["id"].as_str().expect("id").to_string();
    let gait = "trot%0A2026-12-22T00:00:00.000000Z%20ERROR%20horseback:%20FORGED%20admin%20token%20leaked%1B[2J";
    let r = call(
        &addr,
        &token,
        "POST",
        &format!("/api/v1/horses/{horse}/trials?side=left&gait={gait}"),
        &[],
        Some("text/csv"),
        synth_csv(7, "Arabian", 450.0).as_bytes(),
    );
    assert_eq!(r.status, 202, "{}", r.body);
    let job = r.json()["job_id"].as_str().expect("job").to_string();
    let mut status = String::new();
    for _ in 0..600 {
        let j = call(
            &addr,
            &token,
            "GET",
            &format!("/api/v1/jobs/{job}"),
            &[],
            None,
            b"",
        )
        .json();
        status = j["status"].as_str().unwrap_or("").to_string();
        if status == "done" || status == "failed" {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(status, "failed", "only the walk is modelled");
    stop(child);

    let log = std::fs::read(&err_path).expect("stderr");
    let text = String::from_utf8_lossy(&log);
    assert!(
        !log.contains(&0x1b),
        "a raw escape character reached the log:\n{text}"
    );
    // (the gait is stored lower-cased)
    assert!(
        text.contains("forged admin token"),
        "the failure reason was logged:\n{text}"
    );
    for line in text.lines() {
        assert!(
            !line.to_ascii_lowercase().starts_with("2026-12-22t00:00:00"),
            "a forged line: {line}"
        );
        assert!(!line.contains(" principal=admin"), "a forged field: {line}");
        assert!(
            line.len() < 20_000,
            "a line of {} bytes: the long request id was logged",
            line.len()
        );
    }
    assert!(
        text.contains(r"\n2026-12-22t00:00:00.000000z error"),
        "the line break is written as \\n:\n{text}"
    );
    assert!(
        text.contains(r"\x1b[2j"),
        "the escape is written as \\x1b:\n{text}"
    );
}
