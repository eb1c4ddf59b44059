//! The cases of `tests/fixtures/hostile/manifest.json`: each read, its body made (from the
//! fixture file, or generated from a valid synthetic trial), sent, and its answer checked
//! (a 4xx problem+json whose `type` and `errors` name the problem); and a checksum of every
//! row of every table, to show that the database is unchanged.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use axum::body::Body;
use axum::http::{header, Request};
use horseback::db::{Backend, Pool};
use serde_json::{json, Value};
use sha2::{Digest, Sha256};
use sqlx::Row;

use crate::api_helpers::{multipart, synth_csv, synth_json, Answer, TestApp};

/// A formula that a spreadsheet would run (a DDE command), kept in free text.
pub(super) const FORMULA: &str = "=cmd|' /C calc'!A0";

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/hostile")
}

/// One manifest case.
#[derive(Debug, Clone)]
pub(super) struct Case {
    pub(super) name: String,
    file: Option<String>,
    generate: Option<String>,
    content_type: String,
    pub(super) query: Option<String>,
    pub(super) status: u16,
    slug: String,
    error: Option<Value>,
}

pub(super) fn manifest() -> Vec<Case> {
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
pub(super) struct Made {
    pub(super) content_type: String,
    pub(super) body: Vec<u8>,
    /// `Content-Length` to claim instead of the body's own.
    pub(super) claimed_length: Option<u64>,
}

/// The synthetic trial every mutation starts from (valid: it is accepted as is).
pub(super) fn base_csv() -> String {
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

pub(super) fn make(case: &Case) -> Made {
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
pub(super) fn check_problem(case: &Case, status: u16, content_type: Option<&str>, body: &[u8]) {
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

pub(super) async fn db_checksum(pool: &Pool) -> (BTreeMap<String, i64>, String) {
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

pub(super) async fn send_case(app: &TestApp, horse: &str, case: &Case, made: &Made) -> Answer {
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
