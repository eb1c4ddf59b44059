//! Every case of the hostile-upload manifest through the router (`oneshot`), and a
//! selection through the real binary over TCP: each rejection is a named 4xx, the service
//! stays up, the database is unchanged; the cases marked 202 are valid input (CRLF, a
//! formula in free text) and are accepted.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::Duration;

use serde_json::Value;

use super::cases::{check_problem, db_checksum, make, manifest, send_case, FORMULA};
use crate::api_helpers::TestApp;
use crate::service_helpers::Server;

#[tokio::test]
async fn every_hostile_upload_is_a_named_4xx_that_changes_nothing_and_valid_oddities_are_accepted()
{
    let cases = manifest();
    assert!(
        cases.iter().filter(|c| c.status >= 400).count() >= 50,
        "the corpus holds at least 50 malformed uploads"
    );
    let app = TestApp::new().await;
    let horse = app.horse(FORMULA, "Quarter Horse", 500.0).await;
    for case in &cases {
        let made = make(case);
        let before = db_checksum(&app.state.db).await;
        let a = send_case(&app, &horse, case, &made).await;
        if case.status == 202 {
            assert_eq!(a.status.as_u16(), 202, "case {}: {}", case.name, a.text());
            let after = db_checksum(&app.state.db).await;
            assert_eq!(
                after.0["trials"],
                before.0["trials"] + 1,
                "case {}",
                case.name
            );
            continue;
        }
        check_problem(case, a.status.as_u16(), a.header("content-type"), &a.body);
        let after = db_checksum(&app.state.db).await;
        assert_eq!(before, after, "case {}: the database changed", case.name);
        let h = app.get("/healthz").await;
        assert_eq!(h.status.as_u16(), 200, "case {}: healthz", case.name);
    }
}

/// A raw HTTP/1.1 request whose head claims `Content-Length: claimed`; returns the status
/// line and the body of the answer (the server answers before the body is complete).
fn claim_length(
    addr: &str,
    path: &str,
    content_type: &str,
    claimed: u64,
    body: &[u8],
) -> (u16, Vec<u8>) {
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(30)))
        .expect("timeout");
    let head = format!(
        "POST {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: {content_type}\r\nContent-Length: {claimed}\r\n\r\n"
    );
    s.write_all(head.as_bytes()).expect("write head");
    let _ = s.write_all(body);
    let mut raw = Vec::new();
    let mut buf = [0u8; 8192];
    // Read until the answer's body is complete (the connection may stay open, waiting for
    // the rest of the claimed body).
    loop {
        match s.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => raw.extend_from_slice(&buf[..n]),
            Err(_) => break,
        }
        if let Some(split) = raw.windows(4).position(|w| w == b"\r\n\r\n") {
            let head = String::from_utf8_lossy(&raw[..split]).to_ascii_lowercase();
            let len = head
                .lines()
                .find_map(|l| l.strip_prefix("content-length:"))
                .and_then(|v| v.trim().parse::<usize>().ok());
            if len.is_some_and(|n| raw.len() >= split + 4 + n) {
                break;
            }
        }
    }
    let split = raw
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("an answer head");
    let status = String::from_utf8_lossy(&raw[..split])
        .split(' ')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .expect("a status");
    (status, raw[split + 4..].to_vec())
}

#[test]
fn hostile_uploads_over_tcp_leave_the_real_server_up_and_its_database_unchanged() {
    let dir = tempfile::tempdir().expect("temp dir");
    let db = dir.path().join("hostile.db");
    let server = Server::start(&db, 1);
    let horse = server.create_horse(FORMULA, "Quarter Horse", 500.0);
    let rt = tokio::runtime::Runtime::new().expect("runtime");
    let pool = rt.block_on(async {
        horseback::db::connect(&format!("sqlite://{}", db.display()), 1)
            .await
            .expect("open the server's database")
    });
    // Creating the horse queues background work (predictions): let it finish first.
    rt.block_on(async {
        let start = std::time::Instant::now();
        loop {
            let busy: i64 = sqlx::query_scalar(
                "SELECT count(*) FROM jobs WHERE status IN ('queued', 'running')",
            )
            .fetch_one(&pool)
            .await
            .expect("count jobs");
            if busy == 0 {
                break;
            }
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "background jobs did not finish"
            );
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    });
    let before = rt.block_on(db_checksum(&pool));
    let picked = [
        "empty",
        "binary_random",
        "nul_bytes",
        "utf16le_bom",
        "nan_cell",
        "duplicate_column",
        "huge_time_values",
        "json_truncated",
        "gen_deep_json",
        "gen_multipart_part_claims_2gb",
        "gen_multipart_bad_boundary",
        "gen_m_declared_mm",
        "gen_content_length_2gb",
    ];
    let cases = manifest();
    for name in picked {
        let case = cases
            .iter()
            .find(|c| c.name == name)
            .unwrap_or_else(|| panic!("no case {name}"));
        let made = make(case);
        let path = match &case.query {
            Some(q) => format!("/api/v1/horses/{horse}/trials?{q}"),
            None => format!("/api/v1/horses/{horse}/trials"),
        };
        let (status, ct, body) = match made.claimed_length {
            Some(n) => {
                let (status, body) =
                    claim_length(&server.addr, &path, &made.content_type, n, &made.body);
                (status, Some("application/problem+json".to_string()), body)
            }
            None => {
                let r = server.request("POST", &path, Some(&made.content_type), &made.body);
                let ct = r.header("content-type").map(str::to_string);
                (r.status, ct, r.body)
            }
        };
        if made.claimed_length.is_some() && status == 401 {
            // The raw request carries no token: with authentication on, the claim is
            // refused as unauthenticated, also before the body is read (the oneshot test
            // checks the 413 of an authenticated claim).
            let p: Value = serde_json::from_slice(&body).expect("a problem");
            assert_eq!(p["status"], 401, "{p}");
        } else {
            check_problem(case, status, ct.as_deref(), &body);
        }
        let health = server.get("/healthz");
        assert_eq!(health.status, 200, "after {name}: {}", health.text());
    }
    let after = rt.block_on(db_checksum(&pool));
    assert_eq!(before, after, "the server's database changed");
    let ready = server.get("/readyz");
    assert_eq!(ready.status, 200, "{}", ready.text());
}
