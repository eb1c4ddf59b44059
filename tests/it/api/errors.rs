//! Bad input for every endpoint: each answers its 4xx as problem+json, naming the field,
//! column or line where one is to blame, and the database is unchanged afterwards.

use axum::http::Method;
use serde_json::{json, Value};

use crate::api_helpers::{assert_documented, multipart, synth_csv, TestApp};

/// One bad request and what it must answer.
struct Case {
    name: &'static str,
    method: Method,
    uri: String,
    content_type: &'static str,
    body: Vec<u8>,
    status: u16,
    /// ("field" | "column", name) that `errors` must name; `line` when the CSV has one.
    names: Option<(&'static str, &'static str)>,
    line: Option<u64>,
    /// The route template, to check the problem against the OpenAPI document.
    template: Option<&'static str>,
}

fn case(
    name: &'static str,
    method: Method,
    uri: String,
    content_type: &'static str,
    body: impl Into<Vec<u8>>,
    status: u16,
) -> Case {
    Case {
        name,
        method,
        uri,
        content_type,
        body: body.into(),
        status,
        names: None,
        line: None,
        template: None,
    }
}

impl Case {
    fn naming(mut self, kind: &'static str, name: &'static str) -> Self {
        self.names = Some((kind, name));
        self
    }
    fn at_line(mut self, line: u64) -> Self {
        self.line = Some(line);
        self
    }
    fn documented(mut self, template: &'static str) -> Self {
        self.template = Some(template);
        self
    }
}

fn json_bytes(v: Value) -> Vec<u8> {
    v.to_string().into_bytes()
}

/// Replace line `line` (1-based, of the whole file) of a CSV with `f(line)`.
fn edit_line(csv: &str, line: usize, f: impl Fn(&str) -> String) -> String {
    csv.lines()
        .enumerate()
        .map(|(i, l)| if i + 1 == line { f(l) } else { l.to_string() })
        .collect::<Vec<_>>()
        .join("\n")
}

#[tokio::test]
async fn every_endpoint_answers_bad_input_with_a_problem_and_changes_nothing() {
    let app = TestApp::new().await;
    let horse = app.horse("Seed", "Quarter Horse", 500.0).await;
    let csv = synth_csv(11, "Quarter Horse", 500.0);
    let a = app
        .body(
            Method::POST,
            &format!("/api/v1/horses/{horse}/trials"),
            "text/csv",
            csv.clone().into_bytes(),
        )
        .await;
    assert_eq!(a.status, 202);
    let done_trial = a.json()["trial_id"].as_str().expect("id").to_string();
    app.run_jobs().await;
    let a = app
        .body(
            Method::POST,
            &format!("/api/v1/horses/{horse}/trials"),
            "text/csv",
            synth_csv(12, "Quarter Horse", 500.0).into_bytes(),
        )
        .await;
    let queued_trial = a.json()["trial_id"].as_str().expect("id").to_string();
    // Bytes no trial has: the same bytes as a stored trial would be answered as that trial.
    let fresh = synth_csv(13, "Quarter Horse", 500.0);
    let nobody = "0190a0f0-0000-7000-8000-000000000000";
    let trials = format!("/api/v1/horses/{horse}/trials");

    // CSV lines: two comment lines, the header on line 3, data from line 4.
    let header = csv.lines().nth(2).expect("header").to_string();
    let without_time = {
        let drop = header
            .split(',')
            .position(|c| c == "time_s")
            .expect("time_s");
        csv.lines()
            .map(|l| {
                if l.starts_with('#') {
                    l.to_string()
                } else {
                    l.split(',')
                        .enumerate()
                        .filter(|(i, _)| *i != drop)
                        .map(|(_, c)| c)
                        .collect::<Vec<_>>()
                        .join(",")
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    let grf_col = header
        .split(',')
        .position(|c| c == "grf_z_n")
        .expect("grf_z_n");
    let not_a_number = edit_line(&csv, 10, |l| {
        l.split(',')
            .enumerate()
            .map(|(i, c)| {
                if i == grf_col {
                    "heavy".to_string()
                } else {
                    c.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join(",")
    });
    let no_stance = csv
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i < 3 {
                l.to_string()
            } else {
                l.split(',')
                    .enumerate()
                    .map(|(j, c)| {
                        if j == grf_col {
                            "0".to_string()
                        } else {
                            c.to_string()
                        }
                    })
                    .collect::<Vec<_>>()
                    .join(",")
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let (form_no_file_ct, form_no_file) = {
        let boundary = "b0undary";
        (
            "multipart/form-data; boundary=b0undary",
            format!("--{boundary}\r\nContent-Disposition: form-data; name=\"side\"\r\n\r\nleft\r\n--{boundary}--\r\n").into_bytes(),
        )
    };
    let (form_ct, form_bad_side) =
        multipart("t.csv", "text/csv", fresh.as_bytes(), &[("side", "middle")]);
    assert!(form_ct.starts_with("multipart/form-data; boundary="));
    let form_ct: &'static str = Box::leak(form_ct.into_boxed_str());
    let f = |n: usize| vec![100.0; n];
    let coeffs = json!({"ks1": 126.5, "bs1": 1.65, "kh1": 214.5, "bh1": 7.75, "ks2": 33.0, "bs2": 1.35, "kh2": 214.5, "bh2": 7.85});

    let cases = vec![
        // Horses.
        case("horse without a name", Method::POST, "/api/v1/horses".into(), "application/json", json_bytes(json!({"breed": "Arab", "mass_kg": 400})), 422).naming("field", "name").documented("/api/v1/horses"),
        case("horse of 0 kg", Method::POST, "/api/v1/horses".into(), "application/json", json_bytes(json!({"name": "A", "breed": "Arab", "mass_kg": 0})), 422).naming("field", "mass_kg").documented("/api/v1/horses"),
        case("horse of 5000 kg", Method::POST, "/api/v1/horses".into(), "application/json", json_bytes(json!({"name": "A", "breed": "Arab", "mass_kg": 5000})), 422).naming("field", "mass_kg"),
        case("horse of negative height", Method::POST, "/api/v1/horses".into(), "application/json", json_bytes(json!({"name": "A", "breed": "Arab", "mass_kg": 400, "height_m": -1})), 422).naming("field", "height_m"),
        case("horse with a mass in words", Method::POST, "/api/v1/horses".into(), "application/json", json_bytes(json!({"name": "A", "breed": "Arab", "mass_kg": "heavy"})), 422).naming("field", "mass_kg"),
        case("horse with an unknown field", Method::POST, "/api/v1/horses".into(), "application/json", json_bytes(json!({"name": "A", "breed": "Arab", "mass_kg": 400, "colour": "bay"})), 422).naming("field", "colour"),
        case("horse breed without letters", Method::POST, "/api/v1/horses".into(), "application/json", json_bytes(json!({"name": "A", "breed": "!!!", "mass_kg": 400})), 422).naming("field", "breed"),
        case("horse as broken JSON", Method::POST, "/api/v1/horses".into(), "application/json", "{\"name\": ", 400),
        case("horse as a form", Method::POST, "/api/v1/horses".into(), "application/x-www-form-urlencoded", "name=A", 415).documented("/api/v1/horses"),
        case("horse as an array", Method::POST, "/api/v1/horses".into(), "application/json", json_bytes(json!(["A", "Arab", 400])), 422).naming("field", "body").documented("/api/v1/horses"),
        case("horse with a name twice", Method::POST, "/api/v1/horses".into(), "application/json", &br#"{"name": "A", "breed": "Arab", "mass_kg": 400, "name": "B"}"#[..], 422).naming("field", "name"),
        case("horse followed by more text", Method::POST, "/api/v1/horses".into(), "application/json", &br#"{"name": "A", "breed": "Arab", "mass_kg": 400} {}"#[..], 400),
        case("match needs as an array", Method::POST, "/api/v1/matches".into(), "application/json", json_bytes(json!({"rider": {"mass_kg": 40}, "needs": [null, null]})), 422).naming("field", "needs"),
        case("list with an empty limit", Method::GET, "/api/v1/horses?limit=".into(), "", "", 422).naming("field", "limit"),
        case("list with limit 0", Method::GET, "/api/v1/horses?limit=0".into(), "", "", 422).naming("field", "limit").documented("/api/v1/horses"),
        case("list with limit 501", Method::GET, "/api/v1/horses?limit=501".into(), "", "", 422).naming("field", "limit"),
        case("list after a non-id", Method::GET, "/api/v1/horses?after=yesterday".into(), "", "", 422).naming("field", "after"),
        case("list with a typo", Method::GET, "/api/v1/horses?limt=5".into(), "", "", 422).naming("field", "limt"),
        case("find a non-id", Method::GET, "/api/v1/horses/42".into(), "", "", 404).documented("/api/v1/horses/{id}"),
        case("find nobody", Method::GET, format!("/api/v1/horses/{nobody}"), "", "", 404),
        case("patch a negative mass", Method::PATCH, format!("/api/v1/horses/{horse}"), "application/json", json_bytes(json!({"mass_kg": -3})), 422).naming("field", "mass_kg").documented("/api/v1/horses/{id}"),
        case("patch an empty name", Method::PATCH, format!("/api/v1/horses/{horse}"), "application/json", json_bytes(json!({"name": "  "})), 422).naming("field", "name"),
        case("patch a null mass", Method::PATCH, format!("/api/v1/horses/{horse}"), "application/json", json_bytes(json!({"mass_kg": null})), 422).naming("field", "mass_kg"),
        case("patch nobody", Method::PATCH, format!("/api/v1/horses/{nobody}"), "application/json", json_bytes(json!({"mass_kg": 400})), 404),
        case("delete nobody", Method::DELETE, format!("/api/v1/horses/{nobody}"), "", "", 404).documented("/api/v1/horses/{id}"),
        // Uploads.
        case("CSV without time_s", Method::POST, trials.clone(), "text/csv", without_time, 422).naming("column", "time_s").documented("/api/v1/horses/{id}/trials"),
        case("CSV with a word for a force", Method::POST, trials.clone(), "text/csv", not_a_number, 422).naming("column", "grf_z_n").at_line(10),
        case("CSV with no stance", Method::POST, trials.clone(), "text/csv", no_stance, 422).naming("column", "grf_z_n"),
        case("CSV with an unknown metadata field", Method::POST, format!("{trials}?stride_time=1.1"), "text/csv", fresh.clone(), 422).naming("field", "stride_time"),
        case("CSV with a load out of bounds", Method::POST, format!("{trials}?load_kg=-5"), "text/csv", fresh.clone(), 422).naming("field", "load_kg"),
        case("CSV with an unknown model", Method::POST, format!("{trials}?model=magic"), "text/csv", fresh.clone(), 422).naming("field", "model"),
        case("CSV with a marker map that is not JSON", Method::POST, format!("{trials}?marker_map=hoof"), "text/csv", fresh.clone(), 422).naming("field", "marker_map"),
        case("an empty CSV", Method::POST, trials.clone(), "text/csv", "", 422).naming("field", "file"),
        case("JSON that is not a trial", Method::POST, trials.clone(), "application/json", json_bytes(json!({"columns": {"time_s": [0.0, "x"]}})), 422),
        case("a PNG", Method::POST, trials.clone(), "image/png", vec![0x89, b'P', b'N', b'G'], 415).documented("/api/v1/horses/{id}/trials"),
        case("no content type", Method::POST, trials.clone(), "", fresh.clone(), 415),
        case("a form without a file", Method::POST, trials.clone(), form_no_file_ct, form_no_file, 422).naming("field", "file"),
        case("a form with a bad side", Method::POST, trials.clone(), form_ct, form_bad_side, 422).naming("field", "side"),
        case("upload for nobody", Method::POST, format!("/api/v1/horses/{nobody}/trials"), "text/csv", fresh.clone(), 404),
        case("an upload with a misspelt metadata field", Method::POST, format!("{trials}?sidee=left"), "text/csv", fresh.clone(), 422).naming("field", "sidee"),
        // Trials.
        case("trials of nobody", Method::GET, format!("/api/v1/horses/{nobody}/trials"), "", "", 404).documented("/api/v1/horses/{id}/trials"),
        case("trials with a bad status", Method::GET, format!("{trials}?status=lost"), "", "", 422).naming("field", "status"),
        case("no such trial", Method::GET, format!("/api/v1/trials/{nobody}"), "", "", 404).documented("/api/v1/trials/{id}"),
        case("series as XML", Method::GET, format!("/api/v1/trials/{done_trial}/series?format=xml"), "", "", 422).naming("field", "format").documented("/api/v1/trials/{id}/series"),
        case("series of a queued trial", Method::GET, format!("/api/v1/trials/{queued_trial}/series"), "", "", 409).documented("/api/v1/trials/{id}/series"),
        case("series of nobody", Method::GET, format!("/api/v1/trials/{nobody}/series"), "", "", 404),
        case("raw of nobody", Method::GET, format!("/api/v1/trials/{nobody}/raw"), "", "", 404).documented("/api/v1/trials/{id}/raw"),
        case("reprocess nobody", Method::POST, format!("/api/v1/trials/{nobody}/reprocess"), "", "", 404).documented("/api/v1/trials/{id}/reprocess"),
        case("a pie chart", Method::GET, format!("/api/v1/trials/{done_trial}/plot.svg?kind=pie"), "", "", 422).naming("field", "kind").documented("/api/v1/trials/{id}/plot.svg"),
        case("plot of a queued trial", Method::GET, format!("/api/v1/trials/{queued_trial}/plot.svg"), "", "", 409),
        case("plot of nobody", Method::GET, format!("/api/v1/trials/{nobody}/plot.svg"), "", "", 404),
        // Jobs.
        case("no such job", Method::GET, format!("/api/v1/jobs/{nobody}"), "", "", 404).documented("/api/v1/jobs/{id}"),
        case("a job id that is not one", Method::GET, "/api/v1/jobs/first".into(), "", "", 404),
        // Stateless model.
        case("simulate without coefficients", Method::POST, "/api/v1/simulate".into(), "application/json", json_bytes(json!({"fs_hz": 200, "shoulder_jrf_n": f(10), "hip_jrf_n": f(10)})), 422).naming("field", "coefficients").documented("/api/v1/simulate"),
        case("simulate at a negative rate", Method::POST, "/api/v1/simulate".into(), "application/json", json_bytes(json!({"fs_hz": -1, "shoulder_jrf_n": f(10), "hip_jrf_n": f(10), "coefficients": coeffs})), 422).naming("field", "fs_hz"),
        case("simulate with a negative spring", Method::POST, "/api/v1/simulate".into(), "application/json", json_bytes(json!({"fs_hz": 200, "shoulder_jrf_n": f(10), "hip_jrf_n": f(10), "coefficients": {"ks1": -1, "bs1": 1.65, "kh1": 214.5, "bh1": 7.75, "ks2": 33.0, "bs2": 1.35, "kh2": 214.5, "bh2": 7.85}})), 422).naming("field", "coefficients.ks1"),
        case("simulate as text", Method::POST, "/api/v1/simulate".into(), "text/plain", "fs_hz=200", 415),
        case("simulate as broken JSON", Method::POST, "/api/v1/simulate".into(), "application/json", "[", 400),
        case("fit with arrays of different lengths", Method::POST, "/api/v1/fit".into(), "application/json", json_bytes(json!({"fs_hz": 200, "shoulder_jrf_n": f(50), "hip_jrf_n": f(50), "measured_back_force_n": f(40)})), 422).naming("field", "measured_back_force_n").documented("/api/v1/fit"),
        case("inverse dynamics of no segments", Method::POST, "/api/v1/inverse-dynamics".into(), "application/json", json_bytes(json!({"segments": [], "grf": {"y_n": [], "z_n": []}, "fs_hz": 100})), 422).naming("field", "segments").documented("/api/v1/inverse-dynamics"),
        // Anything else.
        case("an unknown route", Method::GET, "/api/v1/unicorns".into(), "", "", 404),
        case("a wrong method", Method::PUT, "/api/v1/horses".into(), "application/json", "{}", 405),
    ];

    for c in cases {
        let before = app.fingerprint().await;
        let a = app
            .body(c.method.clone(), &c.uri, c.content_type, c.body)
            .await;
        let ok = a.status.as_u16() == c.status;
        assert!(
            ok,
            "{}: {} {} answered {} (wanted {}): {}",
            c.name,
            c.method,
            c.uri,
            a.status,
            c.status,
            a.text()
        );
        let p = a.problem(c.status);
        if let Some((kind, name)) = c.names {
            let errors = p["errors"]
                .as_array()
                .unwrap_or_else(|| panic!("{}: no errors in {p}", c.name));
            let hit = errors.iter().find(|e| e[kind] == name);
            let hit = hit
                .unwrap_or_else(|| panic!("{}: errors do not name {kind} `{name}`: {p}", c.name));
            if let Some(line) = c.line {
                assert_eq!(hit["line"], line, "{}: {p}", c.name);
            }
            assert!(hit["message"].as_str().is_some_and(|m| !m.is_empty()));
        }
        if let Some(t) = c.template {
            assert_documented(c.method.as_str(), t, c.status, &p);
        }
        assert_eq!(
            app.fingerprint().await,
            before,
            "{}: the database changed",
            c.name
        );
    }
}

#[tokio::test]
async fn a_body_over_the_limit_is_a_413_problem_with_or_without_a_length() {
    let app = TestApp::new().await;
    let horse = app.horse("Big", "Quarter Horse", 500.0).await;
    let before = app.fingerprint().await;
    let big = vec![b'1'; horseback::http::BODY_LIMIT_BYTES + 10];
    // With Content-Length (refused before reading) ...
    let req = axum::http::Request::post(format!("/api/v1/horses/{horse}/trials"))
        .header("content-type", "text/csv")
        .header("content-length", big.len())
        .body(axum::body::Body::from(big.clone()))
        .expect("request");
    app.send(req).await.problem(413);
    // ... and without (refused while reading).
    app.body(
        Method::POST,
        &format!("/api/v1/horses/{horse}/trials"),
        "text/csv",
        big,
    )
    .await
    .problem(413);
    // A file just over the trial limit inside the body limit: 413 too.
    let file = vec![b'1'; horseback::ingest::MAX_UPLOAD_BYTES + 1];
    app.body(
        Method::POST,
        &format!("/api/v1/horses/{horse}/trials"),
        "text/csv",
        file,
    )
    .await
    .problem(413);
    assert_eq!(app.fingerprint().await, before);
}

/// A NUL character in any text is refused with a 422 naming where it is, on both backends
/// (PostgreSQL's text cannot hold one; schemathesis found the 500 it was): in a JSON body,
/// a query string, and an upload's metadata. Nothing is stored.
#[tokio::test]
async fn a_nul_character_in_text_is_refused_naming_the_field() {
    let app = TestApp::new().await;
    let before = app.fingerprint().await;
    let a = app
        .post_json(
            "/api/v1/horses",
            &serde_json::json!({"name": "Sta\u{0}r", "breed": "Haflinger", "mass_kg": 450.0}),
        )
        .await;
    let p = a.problem(422);
    assert_eq!(p["errors"][0]["field"], "name", "{p}");
    let a = app
        .post_json("/api/v1/horses", &serde_json::json!({"name": "Star", "breed": "Haflinger", "mass_kg": 450.0, "notes": "a\u{0}"}))
        .await;
    assert_eq!(a.problem(422)["errors"][0]["field"], "notes");
    let a = app.get("/api/v1/horses?q=St%00ar").await;
    assert_eq!(a.problem(422)["errors"][0]["field"], "q");
    assert_eq!(
        app.fingerprint().await,
        before,
        "a refused text stored something"
    );
    let horse = app.horse("Star", "Haflinger", 450.0).await;
    let csv = crate::api_helpers::synth_csv(1, "Haflinger", 450.0);
    let a = app
        .upload_trial(&horse, "?notes=left%00rein", "text/csv", csv.into_bytes())
        .await;
    assert_eq!(a.problem(422)["errors"][0]["field"], "notes");
}
