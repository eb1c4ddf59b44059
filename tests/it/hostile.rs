//! Hostile uploads (issue 6): every case of `tests/fixtures/hostile/manifest.json` goes
//! through the router (`oneshot`), a selection through the real binary over TCP. Each
//! rejection is a 4xx problem+json whose `type` and `errors` name the problem; the service
//! stays up; the database is unchanged (a checksum of every row of every table). The cases
//! marked 202 are valid input (CRLF, a formula in free text) and must be accepted.
//!
//! Also: property tests that the CSV and JSON parsers answer `Ok` or a named error, never
//! a panic, on arbitrary bytes and on mutations of a valid trial; and the formula
//! neutralisation of the CSV export.

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::time::Duration;

use axum::body::Body;
use axum::http::{header, Request};
use horseback::db::{Backend, Pool};
use horseback::ingest::{parse_csv, parse_json, IngestOptions};
use proptest::prelude::*;
use serde_json::{json, Value};
use sha2::{Digest, Sha256};
use sqlx::Row;

use super::api_helpers::{multipart, synth_csv, synth_json, Answer, TestApp};
use super::service_helpers::Server;

/// The formula of the issue, as a spreadsheet would run it.
const FORMULA: &str = "=cmd|' /C calc'!A0";

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/hostile")
}

/// One manifest case.
#[derive(Debug, Clone)]
struct Case {
    name: String,
    file: Option<String>,
    generate: Option<String>,
    content_type: String,
    query: Option<String>,
    status: u16,
    slug: String,
    error: Option<Value>,
}

fn manifest() -> Vec<Case> {
    let path = fixtures().join("manifest.json");
    let text = std::fs::read_to_string(&path).expect("read the hostile manifest");
    let doc: Value = serde_json::from_str(&text).expect("the manifest is JSON");
    doc["cases"]
        .as_array()
        .expect("cases")
        .iter()
        .map(|c| {
            let s = |k: &str| c[k].as_str().map(str::to_string);
            Case {
                name: s("name").expect("name"),
                file: s("file"),
                generate: s("generate"),
                content_type: s("content_type").unwrap_or_default(),
                query: s("query"),
                status: c["status"].as_u64().expect("status") as u16,
                slug: s("type").unwrap_or_default(),
                error: c.get("error").cloned(),
            }
        })
        .collect()
}

/// A request body and any headers beyond `Content-Type`.
struct Made {
    content_type: String,
    body: Vec<u8>,
    /// `Content-Length` to claim instead of the body's own.
    claimed_length: Option<u64>,
}

/// The synthetic trial every mutation starts from (valid: it is accepted as is).
fn base_csv() -> String {
    synth_csv(606, "Quarter Horse", 500.0)
}

fn lines_of(csv: &str) -> Vec<String> {
    csv.lines().map(str::to_string).collect()
}

/// The 1-based file line of the CSV header (comment lines come first).
fn header_index(lines: &[String]) -> usize {
    lines
        .iter()
        .position(|l| !l.starts_with('#'))
        .expect("a header")
}

fn column_index(lines: &[String], name: &str) -> usize {
    let h = header_index(lines);
    lines[h]
        .split(',')
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("the base trial has no column {name}"))
}

/// Replace the cell of `column` at 1-based file `line`.
fn set_cell(csv: &str, line: usize, column: &str, value: &str) -> String {
    let mut lines = lines_of(csv);
    let k = column_index(&lines, column);
    let mut cells: Vec<String> = lines[line - 1].split(',').map(str::to_string).collect();
    cells[k] = value.to_string();
    lines[line - 1] = cells.join(",");
    lines.join("\n") + "\n"
}

/// Apply `f` to each cell of the marker columns (`*_mm`, not the centre of pressure).
fn map_markers(csv: &str, f: impl Fn(&str, f64) -> String) -> String {
    let lines = lines_of(csv);
    let h = header_index(&lines);
    let names: Vec<String> = lines[h].split(',').map(str::to_string).collect();
    let marker = |n: &str| n.ends_with("_mm") && !n.contains("cop");
    let mut out: Vec<String> = lines[..=h].to_vec();
    for l in &lines[h + 1..] {
        let cells: Vec<String> = l
            .split(',')
            .zip(&names)
            .map(|(c, n)| {
                if marker(n) {
                    f(n, c.parse::<f64>().expect("a number"))
                } else {
                    c.to_string()
                }
            })
            .collect();
        out.push(cells.join(","));
    }
    out.join("\n") + "\n"
}

fn csv_case(body: String) -> Made {
    Made {
        content_type: "text/csv".into(),
        body: body.into_bytes(),
        claimed_length: None,
    }
}

/// A many-row table of the four GRF columns at 1 kHz.
fn many_rows(rows: usize) -> String {
    let mut s = String::with_capacity(rows * 18 + 64);
    s.push_str("time_s,fore_grf_y_n,fore_grf_z_n,hind_grf_y_n,hind_grf_z_n\n");
    for i in 0..rows {
        use std::fmt::Write as _;
        let _ = writeln!(s, "{:.3},0,0,0,0", i as f64 / 1000.0);
    }
    s
}

/// The body of a generated case (`"generate"` in the manifest).
fn generate(name: &str) -> Made {
    let base = base_csv();
    let lines = lines_of(&base);
    let h = header_index(&lines);
    match name {
        "gen_body_too_large" => {
            let mut s = many_rows(10);
            while s.len() <= horseback::http::BODY_LIMIT_BYTES {
                s.push_str("0.001,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n");
            }
            csv_case(s)
        }
        "gen_too_many_rows" => csv_case(many_rows(1_000_001)),
        "gen_huge_line" => {
            let mut l = lines.clone();
            // One cell of 100,000 digits: the line is longer than MAX_LINE_BYTES.
            l[h + 40].push_str(&"9".repeat(100_000));
            csv_case(l.join("\n"))
        }
        "gen_deep_json" => Made {
            content_type: "application/json".into(),
            body: format!(
                "{{\"columns\": {{\"time_s\": {}{}}}}}",
                "[".repeat(100_000),
                "]".repeat(100_000)
            )
            .into_bytes(),
            claimed_length: None,
        },
        "gen_deep_json_metadata" => Made {
            content_type: "application/json".into(),
            body: format!(
                "{{\"metadata\": {}1{}, \"columns\": {{}}}}",
                "{\"a\":".repeat(100_000),
                "}".repeat(100_000)
            )
            .into_bytes(),
            claimed_length: None,
        },
        "gen_json_too_many_rows" => {
            let n = 1_000_001;
            let t: Vec<String> = (0..n)
                .map(|i| format!("{:.3}", i as f64 / 1000.0))
                .collect();
            let zeros = vec!["0"; n].join(",");
            let body = format!(
                "{{\"columns\": {{\"time_s\": [{}], \"fore_grf_y_n\": [{zeros}], \"fore_grf_z_n\": [{zeros}], \"hind_grf_y_n\": [{zeros}], \"hind_grf_z_n\": [{zeros}]}}}}",
                t.join(",")
            );
            Made {
                content_type: "application/json".into(),
                body: body.into_bytes(),
                claimed_length: None,
            }
        }
        "gen_content_length_2gb" => Made {
            content_type: "text/csv".into(),
            body: lines[..h + 30].join("\n").into_bytes(),
            claimed_length: Some(2_147_483_648),
        },
        "gen_multipart_no_file" => {
            let (ct, body) = multipart_fields_only(&[("side", "left")]);
            Made {
                content_type: ct,
                body,
                claimed_length: None,
            }
        }
        "gen_multipart_two_files" => {
            let (ct, mut body) = multipart("a.csv", "text/csv", base.as_bytes(), &[]);
            // A second `file` part before the closing boundary.
            let close = body.len() - "--horseback-test-boundary-7f3a--\r\n".len();
            body.truncate(close);
            body.extend_from_slice(b"--horseback-test-boundary-7f3a\r\nContent-Disposition: form-data; name=\"file\"; filename=\"b.csv\"\r\nContent-Type: text/csv\r\n\r\n");
            body.extend_from_slice(base.as_bytes());
            body.extend_from_slice(b"\r\n--horseback-test-boundary-7f3a--\r\n");
            Made {
                content_type: ct,
                body,
                claimed_length: None,
            }
        }
        "gen_multipart_bad_boundary" => {
            let (_, body) = multipart("a.csv", "text/csv", base.as_bytes(), &[]);
            Made {
                content_type: "multipart/form-data; boundary=not-the-one-used".into(),
                body,
                claimed_length: None,
            }
        }
        "gen_multipart_part_claims_2gb" => {
            let b = "horseback-test-boundary-7f3a";
            let mut body = format!("--{b}\r\nContent-Disposition: form-data; name=\"file\"; filename=\"big.csv\"\r\nContent-Type: text/csv\r\nContent-Length: 2147483648\r\n\r\n").into_bytes();
            body.extend_from_slice(lines[h].as_bytes());
            body.extend_from_slice(format!("\r\n--{b}--\r\n").as_bytes());
            Made {
                content_type: format!("multipart/form-data; boundary={b}"),
                body,
                claimed_length: None,
            }
        }
        "gen_mm_declared_m" => {
            let mut l = lines.clone();
            l[h] = l[h]
                .split(',')
                .map(|c| {
                    if c.ends_with("_mm") && !c.contains("cop") {
                        c.trim_end_matches("mm").to_string() + "m"
                    } else {
                        c.to_string()
                    }
                })
                .collect::<Vec<_>>()
                .join(",");
            csv_case(l.join("\n") + "\n")
        }
        "gen_m_declared_mm" => csv_case(map_markers(&base, |_, v| format!("{:.7}", v / 1000.0))),
        "gen_nan_in_trial" => csv_case(set_cell(&base, 103, "grf_z_n", "NaN")),
        "gen_inf_in_marker" => csv_case(set_cell(&base, 203, "hind_hip_y_mm", "inf")),
        "gen_time_swapped_rows" => {
            let mut l = lines.clone();
            l.swap(h + 100, h + 101);
            csv_case(l.join("\n") + "\n")
        }
        "gen_time_reversed" => {
            let mut l = lines.clone();
            l[h + 1..].reverse();
            csv_case(l.join("\n") + "\n")
        }
        "gen_duplicated_marker_column" => {
            let k = column_index(&lines, "fore_coffin_y_mm");
            let l: Vec<String> = lines
                .iter()
                .enumerate()
                .map(|(i, line)| {
                    if i < h {
                        line.clone()
                    } else {
                        let cell = line.split(',').nth(k).expect("cell").to_string();
                        format!("{line},{cell}")
                    }
                })
                .collect();
            csv_case(l.join("\n") + "\n")
        }
        "gen_utf16_trial" => {
            let mut body = vec![0xFF, 0xFE];
            for u in base.encode_utf16() {
                body.extend_from_slice(&u.to_le_bytes());
            }
            Made {
                content_type: "text/csv".into(),
                body,
                claimed_length: None,
            }
        }
        "gen_latin1_trial" => {
            let mut body = b"# Gel\xE4nde 20\xB0C\n".to_vec();
            body.extend_from_slice(base.as_bytes());
            Made {
                content_type: "text/csv".into(),
                body,
                claimed_length: None,
            }
        }
        "gen_nul_in_trial" => {
            let mut l = lines.clone();
            l[h + 50].insert(3, '\0');
            csv_case(l.join("\n") + "\n")
        }
        "gen_negative_load_json" => {
            let mut j = synth_json(606, "Quarter Horse", 500.0);
            j["metadata"]["load_kg"] = json!(-12);
            Made {
                content_type: "application/json".into(),
                body: j.to_string().into_bytes(),
                claimed_length: None,
            }
        }
        "ok_crlf" => csv_case(lines.join("\r\n") + "\r\n"),
        "ok_mixed_line_endings" => {
            let mut s = String::new();
            for (i, l) in lines.iter().enumerate() {
                s.push_str(l);
                s.push_str(if i % 3 == 0 { "\r\n" } else { "\n" });
            }
            csv_case(s)
        }
        "ok_utf8_bom" => csv_case(format!("\u{FEFF}{base}")),
        "ok_formula_in_notes" => csv_case(base.clone()),
        "ok_formula_in_ignored_column" => {
            let formulas = [
                FORMULA,
                "+1+1",
                "@SUM(A1:A9)",
                "-2+3",
                "=HYPERLINK(\"http://x\")",
            ];
            let l: Vec<String> = lines
                .iter()
                .enumerate()
                .map(|(i, line)| match i.cmp(&h) {
                    std::cmp::Ordering::Less => line.clone(),
                    std::cmp::Ordering::Equal => format!("{line},comment"),
                    std::cmp::Ordering::Greater => {
                        format!(
                            "{line},\"{}\"",
                            formulas[i % formulas.len()].replace('"', "\"\"")
                        )
                    }
                })
                .collect();
            csv_case(l.join("\n") + "\n")
        }
        other => panic!("the manifest names an unknown generated case `{other}`"),
    }
}

/// A form with text fields only.
fn multipart_fields_only(fields: &[(&str, &str)]) -> (String, Vec<u8>) {
    let b = "horseback-test-boundary-7f3a";
    let mut body = Vec::new();
    for (name, value) in fields {
        body.extend_from_slice(
            format!("--{b}\r\nContent-Disposition: form-data; name=\"{name}\"\r\n\r\n{value}\r\n")
                .as_bytes(),
        );
    }
    body.extend_from_slice(format!("--{b}--\r\n").as_bytes());
    (format!("multipart/form-data; boundary={b}"), body)
}

fn make(case: &Case) -> Made {
    match (&case.file, &case.generate) {
        (Some(f), _) => Made {
            content_type: case.content_type.clone(),
            body: std::fs::read(fixtures().join(f))
                .unwrap_or_else(|e| panic!("read fixture {f}: {e}")),
            claimed_length: None,
        },
        (None, Some(g)) => generate(g),
        (None, None) => panic!("case {} has neither file nor generate", case.name),
    }
}

/// Check a rejection against its case: status, problem+json, `type`, and the named error.
fn check_problem(case: &Case, status: u16, content_type: Option<&str>, body: &[u8]) {
    let text = String::from_utf8_lossy(&body[..body.len().min(2000)]).into_owned();
    assert_eq!(
        status, case.status,
        "case {}: status; body: {text}",
        case.name
    );
    assert_eq!(
        content_type,
        Some("application/problem+json"),
        "case {}: content type; body: {text}",
        case.name
    );
    let p: Value = serde_json::from_slice(body)
        .unwrap_or_else(|e| panic!("case {}: body is not JSON ({e}): {text}", case.name));
    assert_eq!(
        p["type"],
        format!("urn:horseback:problem:{}", case.slug),
        "case {}: problem type; body: {text}",
        case.name
    );
    assert_eq!(p["status"], case.status, "case {}: {text}", case.name);
    assert!(
        p["detail"].as_str().is_some_and(|d| !d.is_empty()),
        "case {}: a detail; body: {text}",
        case.name
    );
    let Some(want) = &case.error else { return };
    let errors = p["errors"].as_array().cloned().unwrap_or_default();
    let matches = |e: &Value| {
        ["field", "column", "line"]
            .iter()
            .all(|k| want.get(*k).is_none() || want.get(*k) == e.get(*k))
            && want["message"].as_str().is_none_or(|m| {
                e["message"]
                    .as_str()
                    .is_some_and(|s| s.to_lowercase().contains(&m.to_lowercase()))
            })
    };
    let in_detail = errors.is_empty()
        && want.get("field").is_none()
        && want.get("column").is_none()
        && want["message"].as_str().is_some_and(|m| {
            p["detail"]
                .as_str()
                .is_some_and(|d| d.to_lowercase().contains(&m.to_lowercase()))
        });
    assert!(
        errors.iter().any(matches) || in_detail,
        "case {}: no listed problem matches {want}; body: {text}",
        case.name
    );
}

/// A checksum of every row of every table (sqlx's migration table excepted), with the row
/// counts: any write shows.
/// Columns [`db_checksum`] leaves out.
const BOOKKEEPING: [(&str, &str); 2] = [("tokens", "last_used_at"), ("sessions", "expires_at")];

async fn db_checksum(pool: &Pool) -> (BTreeMap<String, i64>, String) {
    let pg = Backend::of(pool) == Backend::Postgres;
    let tables: Vec<String> = sqlx::query_scalar(if pg {
        "SELECT table_name::text FROM information_schema.tables
         WHERE table_schema = current_schema() AND table_name NOT LIKE '_sqlx%' ORDER BY 1"
    } else {
        "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%' AND name NOT LIKE '_sqlx%' ORDER BY name"
    })
    .fetch_all(pool)
    .await
    .expect("list tables");
    let mut counts = BTreeMap::new();
    let mut hash = Sha256::new();
    for t in tables {
        let cols: Vec<String> = if pg {
            sqlx::query_scalar(
                "SELECT column_name::text FROM information_schema.columns
                 WHERE table_schema = current_schema() AND table_name = $1 ORDER BY ordinal_position",
            )
            .bind(&t)
            .fetch_all(pool)
            .await
            .expect("table columns")
        } else {
            sqlx::query(&format!("PRAGMA table_info(\"{t}\")"))
                .fetch_all(pool)
                .await
                .expect("table info")
                .iter()
                .map(|r| r.get::<String, _>("name"))
                .collect()
        };
        let cols: Vec<String> = cols
            .into_iter()
            // Access bookkeeping, written at most once a minute by any authenticated
            // request (auth::tokens::LAST_USED_EVERY), not data an upload could change.
            .filter(|c| !BOOKKEEPING.contains(&(t.as_str(), c.as_str())))
            .collect();
        let quote = if pg { "quote_nullable" } else { "quote" };
        let expr = cols
            .iter()
            .map(|c| format!("{quote}(\"{c}\")"))
            .collect::<Vec<_>>()
            .join(" || '|' || ");
        let rows: Vec<String> =
            sqlx::query_scalar(&format!("SELECT {expr} FROM \"{t}\" ORDER BY 1"))
                .fetch_all(pool)
                .await
                .expect("read rows");
        counts.insert(t.clone(), rows.len() as i64);
        hash.update(t.as_bytes());
        for r in rows {
            hash.update(r.as_bytes());
            hash.update(b"\n");
        }
    }
    let digest = hash.finalize().iter().map(|b| format!("{b:02x}")).collect();
    (counts, digest)
}

async fn send_case(app: &TestApp, horse: &str, case: &Case, made: &Made) -> Answer {
    let uri = match &case.query {
        Some(q) => format!("/api/v1/horses/{horse}/trials?{q}"),
        None => format!("/api/v1/horses/{horse}/trials"),
    };
    let mut req = Request::post(uri);
    if !made.content_type.is_empty() {
        req = req.header(header::CONTENT_TYPE, &made.content_type);
    }
    if let Some(n) = made.claimed_length {
        req = req.header(header::CONTENT_LENGTH, n);
    }
    app.send(req.body(Body::from(made.body.clone())).expect("request"))
        .await
}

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

/// Request headers over 32 KiB in total (`horseback::http::HEADER_LIMIT_BYTES`, counted
/// as sent: name, ": ", value, CRLF) answer 431 problem+json from the real server, whether
/// in one header or spread over many, before authentication; just under the limit passes.
#[test]
fn request_headers_over_32_kib_in_total_answer_431_over_tcp() {
    let dir = tempfile::tempdir().expect("temp dir");
    let server = Server::start(&dir.path().join("headers.db"), 1);
    let limit = 32 * 1024;
    // What the helper sends besides: Host, Connection, Content-Length and Authorization.
    let auth = format!("Bearer {}", server.token);
    let base = format!("host: {}\r\n", server.addr).len()
        + "connection: close\r\n".len()
        + "content-length: 0\r\n".len()
        + format!("authorization: {auth}\r\n").len();
    // One x-pad header making the total exactly `total` bytes.
    let pad = |total: usize| "a".repeat(total - base - "x-pad: \r\n".len());
    let many: Vec<(String, String)> = (0..40)
        .map(|i| (format!("x-pad-{i:02}"), "b".repeat(1000)))
        .collect();
    type Case<'a> = (&'a str, Vec<(String, String)>, u16);
    let cases: Vec<Case> = vec![
        ("exactly 32 KiB", vec![("x-pad".into(), pad(limit))], 200),
        ("one byte over", vec![("x-pad".into(), pad(limit + 1))], 431),
        (
            "one 200 KB header",
            vec![("x-pad".into(), "c".repeat(200_000))],
            431,
        ),
        ("40 headers of 1 KB", many, 431),
    ];
    for (what, extra, want) in cases {
        let mut headers: Vec<(&str, &str)> = vec![("Authorization", &auth)];
        headers.extend(extra.iter().map(|(k, v)| (k.as_str(), v.as_str())));
        let a = server.request_as("GET", "/api/v1/horses", None, b"", &headers);
        assert_eq!(a.status, want, "{what}: {}", a.text());
        if want == 431 {
            assert_eq!(
                a.header("content-type"),
                Some("application/problem+json"),
                "{what}"
            );
            let p = a.json();
            assert_eq!(
                p["type"], "urn:horseback:problem:headers-too-large",
                "{what}: {p}"
            );
            assert!(
                p["detail"].as_str().is_some_and(|d| d.contains("32768")),
                "{what}: {p}"
            );
        }
    }
    assert_eq!(
        server.get("/readyz").status,
        200,
        "the server is up after the large headers"
    );
}

#[tokio::test]
async fn a_formula_in_text_is_stored_as_text_and_neutralised_in_the_csv_export() {
    let app = TestApp::new().await;
    let horse = app.horse(FORMULA, "Quarter Horse", 500.0).await;
    let notes = "%3Dcmd%7C%27%20%2FC%20calc%27%21A0";
    let a = app
        .body(
            axum::http::Method::POST,
            &format!("/api/v1/horses/{horse}/trials?notes={notes}&file_name=%3DHYPERLINK.csv"),
            "text/csv",
            base_csv().into_bytes(),
        )
        .await;
    assert_eq!(a.status.as_u16(), 202, "{}", a.text());
    let trial = a.json()["trial_id"].as_str().expect("id").to_string();
    app.run_jobs().await;
    // JSON keeps the text as given: it is data, and JSON is no spreadsheet.
    let t = app.get(&format!("/api/v1/trials/{trial}")).await.json();
    assert_eq!(t["metadata"]["notes"], FORMULA, "{t}");
    assert_eq!(t["status"], "done", "{t}");
    let csv = app
        .get(&format!("/api/v1/trials/{trial}/series?format=csv"))
        .await
        .text();
    let mut cells = 0;
    for line in csv.lines() {
        for cell in line.split(',') {
            cells += 1;
            let numeric = cell.is_empty() || cell.parse::<f64>().is_ok();
            assert!(
                numeric || !cell.starts_with(['=', '+', '-', '@', '\t', '\r']),
                "a text cell a spreadsheet would run: {cell:?}"
            );
        }
    }
    assert!(cells > 1000, "the export has its cells");
    // Numbers stay numbers: a negative force is not prefixed.
    assert!(
        csv.lines().skip(1).any(|l| l
            .split(',')
            .any(|c| c.starts_with('-') && c.parse::<f64>().is_ok())),
        "negative numbers are written as numbers"
    );
    assert_eq!(
        horseback::api::trials::csv_text(FORMULA),
        format!("'{FORMULA}"),
        "the text-cell writer neutralises"
    );
    assert_eq!(horseback::api::trials::csv_text("-1.5 N"), "'-1.5 N");
}

#[test]
fn a_cell_of_many_digits_is_a_number_not_a_panic() {
    // Found by the hostile corpus: a cell of more than 19 digits overflowed the fast
    // decimal path's u64 (a panic with overflow checks, so a 500 in debug builds).
    let mut csv = String::from("time_s,fore_grf_y_n,fore_grf_z_n,hind_grf_y_n,hind_grf_z_n\n");
    for i in 0..40 {
        csv.push_str(&format!("{}.{i:02},0,0,0,0\n", "1".repeat(25)));
    }
    let r = parse_csv(csv.as_bytes(), &BTreeMap::new(), &IngestOptions::default());
    let e = r.expect_err("a time step lost to rounding is not uniform");
    assert!(
        e.problems
            .iter()
            .any(|p| p.column.as_deref() == Some("time_s")),
        "{e}"
    );
}

fn assert_named(r: Result<horseback::ingest::Trial, horseback::ingest::IngestError>) {
    if let Err(e) = r {
        assert!(!e.problems.is_empty(), "a rejection names its problem");
        assert!(
            e.problems.iter().all(|p| !p.message.trim().is_empty()),
            "every problem has a message: {e:?}"
        );
    }
}

/// A small valid trial (60 samples at 100 Hz) to mutate.
fn small_valid() -> String {
    let mut s = String::from("time_s,fore_grf_y_n,fore_grf_z_n,hind_grf_y_n,hind_grf_z_n,fore_coffin_y_mm,fore_coffin_z_mm\n");
    for i in 0..60 {
        let f = if i < 30 {
            900.0 * (std::f64::consts::PI * i as f64 / 30.0).sin()
        } else {
            0.0
        };
        let hz = if i >= 30 {
            800.0 * (std::f64::consts::PI * (i - 30) as f64 / 30.0).sin()
        } else {
            0.0
        };
        s.push_str(&format!(
            "{:.2},{:.2},{f:.2},{:.2},{hz:.2},{:.1},{:.1}\n",
            i as f64 / 100.0,
            0.1 * f,
            -0.1 * hz,
            100.0 + 3.0 * i as f64,
            20.0 + 10.0 * (i as f64 / 5.0).sin()
        ));
    }
    s
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn the_parsers_answer_ok_or_a_named_error_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        let none = BTreeMap::new();
        assert_named(parse_csv(&bytes, &none, &IngestOptions::default()));
        assert_named(parse_json(&bytes, &none, &IngestOptions::default()));
    }

    #[test]
    fn the_csv_parser_answers_ok_or_a_named_error_on_a_mutated_valid_trial(
        edits in proptest::collection::vec((any::<proptest::sample::Index>(), prop_oneof![
            Just(b','), Just(b'\n'), Just(b'\r'), Just(b'"'), Just(b'-'), Just(b'.'), Just(b'e'),
            Just(b'9'), Just(b'0'), Just(b';'), Just(b'\t'), Just(b'#'), Just(b' '), any::<u8>()
        ], 0..3u8), 1..12)
    ) {
        let mut bytes = small_valid().into_bytes();
        for (at, byte, op) in edits {
            if bytes.is_empty() { break; }
            let i = at.index(bytes.len());
            match op {
                0 => bytes[i] = byte,
                1 => bytes.insert(i, byte),
                _ => { bytes.remove(i); }
            }
        }
        let none = BTreeMap::new();
        assert_named(parse_csv(&bytes, &none, &IngestOptions::default()));
    }

    #[test]
    fn the_json_parser_answers_ok_or_a_named_error_on_a_mutated_valid_trial(
        edits in proptest::collection::vec((any::<proptest::sample::Index>(), prop_oneof![
            Just(b'{'), Just(b'}'), Just(b'['), Just(b']'), Just(b','), Just(b':'), Just(b'"'),
            Just(b'-'), Just(b'e'), Just(b'9'), Just(b'n'), any::<u8>()
        ], 0..3u8), 1..8)
    ) {
        let csv = small_valid();
        let mut lines = csv.lines();
        let names: Vec<&str> = lines.next().expect("header").split(',').collect();
        let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|c| c.parse().expect("number")).collect()).collect();
        let columns: serde_json::Map<String, Value> = names.iter().enumerate()
            .map(|(k, n)| (n.to_string(), json!(rows.iter().map(|r| r[k]).collect::<Vec<_>>())))
            .collect();
        let mut bytes = json!({"metadata": {"side": "left"}, "columns": columns}).to_string().into_bytes();
        for (at, byte, op) in edits {
            if bytes.is_empty() { break; }
            let i = at.index(bytes.len());
            match op {
                0 => bytes[i] = byte,
                1 => bytes.insert(i, byte),
                _ => { bytes.remove(i); }
            }
        }
        let none = BTreeMap::new();
        assert_named(parse_json(&bytes, &none, &IngestOptions::default()));
    }
}
