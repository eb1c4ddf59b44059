//! The staff web pages through `oneshot` (src/web): every page answers HTML with what it
//! should show, values are escaped, forms show their problems beside the fields or with
//! the file's line and column and keep what was typed, and every POST checks the CSRF
//! token before it changes anything.

use axum::body::Body;
use axum::http::{header, Method, Request, StatusCode};
use horseback::auth::{Principal, Role};

use super::api_helpers::{multipart, synth_csv, Answer, TestApp};

fn is_html(a: &Answer) -> bool {
    a.header("content-type")
        .is_some_and(|c| c.starts_with("text/html"))
}

fn assert_page(a: &Answer, status: u16, needles: &[&str]) {
    assert_eq!(a.status.as_u16(), status, "status; body: {}", a.text());
    assert!(is_html(a), "not HTML: {:?}", a.header("content-type"));
    let text = a.text();
    for n in needles {
        assert!(text.contains(n), "the page lacks {n:?}:\n{text}");
    }
}

fn form(pairs: &[(&str, &str)]) -> Vec<u8> {
    let enc = |s: &str| {
        s.bytes()
            .map(|b| match b {
                b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' | b'~' => {
                    (b as char).to_string()
                }
                b' ' => "+".to_string(),
                b => format!("%{b:02X}"),
            })
            .collect::<String>()
    };
    pairs
        .iter()
        .map(|(k, v)| format!("{}={}", enc(k), enc(v)))
        .collect::<Vec<_>>()
        .join("&")
        .into_bytes()
}

async fn post_form(app: &TestApp, uri: &str, pairs: &[(&str, &str)]) -> Answer {
    let req = Request::builder()
        .method(Method::POST)
        .uri(uri)
        .header(header::CONTENT_TYPE, "application/x-www-form-urlencoded")
        .body(Body::from(form(pairs)))
        .expect("request");
    app.send(req).await
}

async fn post_multipart(app: &TestApp, uri: &str, body: (String, Vec<u8>)) -> Answer {
    let req = Request::builder()
        .method(Method::POST)
        .uri(uri)
        .header(header::CONTENT_TYPE, body.0)
        .body(Body::from(body.1))
        .expect("request");
    app.send(req).await
}

async fn get_with_cookie(app: &TestApp, uri: &str, cookie: &str) -> Answer {
    let req = Request::get(uri)
        .header(header::COOKIE, cookie)
        .body(Body::empty())
        .expect("request");
    app.send(req).await
}

async fn post_form_with_cookie(
    app: &TestApp,
    uri: &str,
    pairs: &[(&str, &str)],
    cookie: &str,
) -> Answer {
    let req = Request::builder()
        .method(Method::POST)
        .uri(uri)
        .header(header::CONTENT_TYPE, "application/x-www-form-urlencoded")
        .header(header::COOKIE, cookie)
        .body(Body::from(form(pairs)))
        .expect("request");
    app.send(req).await
}

async fn post_multipart_with_cookie(
    app: &TestApp,
    uri: &str,
    body: (String, Vec<u8>),
    cookie: &str,
) -> Answer {
    let req = Request::builder()
        .method(Method::POST)
        .uri(uri)
        .header(header::CONTENT_TYPE, body.0)
        .header(header::COOKIE, cookie)
        .body(Body::from(body.1))
        .expect("request");
    app.send(req).await
}

/// A horse with one processed synthetic trial; returns (horse id, trial id, job id).
async fn horse_with_trial(app: &TestApp, name: &str) -> (String, String, String) {
    let id = app.horse(name, "Quarter Horse", 500.0).await;
    let (ct, body) = multipart(
        "walk.csv",
        "text/csv",
        synth_csv(21, "Quarter Horse", 500.0).as_bytes(),
        &[("side", "left"), ("condition", "loaded")],
    );
    let a = app
        .body(
            Method::POST,
            &format!("/api/v1/horses/{id}/trials"),
            &ct,
            body,
        )
        .await;
    assert_eq!(a.status, StatusCode::ACCEPTED, "{}", a.text());
    let j = a.json();
    app.run_jobs().await;
    (
        id,
        j["trial_id"].as_str().expect("trial id").to_string(),
        j["job_id"].as_str().expect("job id").to_string(),
    )
}

#[tokio::test]
async fn the_root_redirects_to_the_horses_and_the_assets_are_served() {
    let app = TestApp::new().await;
    let a = app.get("/").await;
    assert!(a.status.is_redirection(), "{}", a.status);
    assert_eq!(a.header("location"), Some("/horses"));
    let css = app.get("/static/style.css").await;
    assert_eq!(css.status, StatusCode::OK);
    assert!(css
        .header("content-type")
        .is_some_and(|c| c.starts_with("text/css")));
    assert!(
        css.text().contains("max-width: 30rem"),
        "the 360 px rules are in the stylesheet"
    );
    let js = app.get("/static/progress.js").await;
    assert_eq!(js.status, StatusCode::OK);
    assert!(js.text().contains("/api/v1/jobs/"));
}

#[tokio::test]
async fn a_horse_named_like_a_script_is_shown_escaped_on_every_page() {
    let app = TestApp::new().await;
    let evil = "<script>alert(1)</script>";
    let (id, trial, job) = horse_with_trial(&app, evil).await;
    for uri in [
        "/horses".to_string(),
        format!("/horses/{id}"),
        format!("/horses/{id}/edit"),
        format!("/horses/{id}/upload"),
        format!("/trials/{trial}"),
        format!("/jobs/{job}"),
        "/breeds".to_string(),
        "/match?rider_mass_kg=60".to_string(),
    ] {
        let a = app.get(&uri).await;
        assert_page(&a, 200, &["&#60;script&#62;alert(1)&#60;/script&#62;"]);
        assert!(!a.text().contains(evil), "{uri} shows the name unescaped");
    }
}

#[tokio::test]
async fn every_page_shows_what_it_is_for() {
    let app = TestApp::new().await;
    let (id, trial, job) = horse_with_trial(&app, "Bella").await;
    assert_page(
        &app.get("/horses").await,
        200,
        &[
            "<h1>Horses</h1>",
            "Bella",
            "Quarter Horse",
            "href=\"/horses/new\"",
            "<label for=\"breed\">",
        ],
    );
    assert_page(
        &app.get("/horses/new").await,
        200,
        &[
            "Add a horse",
            "<label for=\"mass_kg\">",
            "name=\"csrf_token\"",
        ],
    );
    assert_page(
        &app.get(&format!("/horses/{id}")).await,
        200,
        &[
            "<h1>Bella</h1>",
            &format!("/api/v1/horses/{id}/prediction/plot.svg"),
            "Peak back force",
            "Breed model",
            &format!("/trials/{trial}"),
            "Done",
        ],
    );
    assert_page(
        &app.get(&format!("/horses/{id}/upload")).await,
        200,
        &[
            "type=\"file\"",
            "<label for=\"side\">",
            "<label for=\"condition\">",
            "<label for=\"load_kg\">",
            "enctype=\"multipart/form-data\"",
        ],
    );
    assert_page(
        &app.get(&format!("/trials/{trial}")).await,
        200,
        &[
            "Correlation r",
            "RMSE",
            &format!("/api/v1/trials/{trial}/plot.svg?kind=back"),
            &format!("/api/v1/trials/{trial}/plot.svg?kind=grf"),
            &format!("/api/v1/trials/{trial}/plot.svg?kind=jrf"),
            &format!("/api/v1/trials/{trial}/series?format=csv"),
            &format!("/api/v1/trials/{trial}/raw"),
        ],
    );
    let done = app.get(&format!("/jobs/{job}")).await;
    assert_page(
        &done,
        200,
        &["Done", "Open the trial", &format!("/trials/{trial}")],
    );
    assert!(
        !done.text().contains("http-equiv=\"refresh\""),
        "a finished job does not reload"
    );
    assert_page(
        &app.get("/breeds").await,
        200,
        &[
            "Breed models",
            "Quarter Horse",
            &format!("/horses/{id}"),
            "Shoulder pattern spring per kg (ks1)",
            "Hip offset spring per kg (kh2)",
            " N/m per kg",
            "Hip offset damper (bh2)",
            " N·s/m",
        ],
    );
    assert_page(
        &app.get("/match").await,
        200,
        &["<label for=\"rider_mass_kg\">", "Find horses"],
    );
}

#[tokio::test]
async fn a_missing_horse_is_a_page_not_json() {
    let app = TestApp::new().await;
    let a = app
        .get("/horses/0191d2a4-0000-7000-8000-000000000000")
        .await;
    assert_page(&a, 404, &["There is no horse"]);
    assert_page(
        &app.get("/horses/not-an-id").await,
        404,
        &["There is no horse"],
    );
}

#[tokio::test]
async fn the_horses_list_filters_by_height_source_and_soundness() {
    let app = TestApp::new().await;
    let (tall, _, _) = horse_with_trial(&app, "Tall one").await;
    let a = app
        .patch_json(
            &format!("/api/v1/horses/{tall}"),
            &serde_json::json!({"height_m": 1.70}),
        )
        .await;
    assert_eq!(a.status, StatusCode::OK, "{}", a.text());
    app.run_jobs().await;
    let short = app.horse("Short one", "Pony", 300.0).await;
    app.patch_json(
        &format!("/api/v1/horses/{short}"),
        &serde_json::json!({"height_m": 1.20}),
    )
    .await;
    app.run_jobs().await;
    let a = app.get("/horses?height_min=1.5").await;
    assert_page(&a, 200, &["Tall one", "1 of 2 horses"]);
    assert!(!a.text().contains("Short one"));
    let a = app.get("/horses?height_max=1.3").await;
    assert_page(&a, 200, &["Short one"]);
    assert!(!a.text().contains("Tall one"));
    let a = app.get("/horses?source=fitted").await;
    assert_page(&a, 200, &["Tall one"]);
    assert!(!a.text().contains("Short one"));
    // Symmetry needs both sides: neither horse has it.
    let a = app.get("/horses?soundness=unsound").await;
    assert_page(&a, 200, &["0 of 2 horses"]);
    let a = app.get("/horses?height_min=tall").await;
    assert_page(&a, 200, &["height_min-error", "is not a number"]);
}

#[tokio::test]
async fn adding_a_horse_through_the_form_opens_its_page() {
    let app = TestApp::new().await;
    let a = post_form(
        &app,
        "/horses",
        &[
            ("csrf_token", ""),
            ("name", "Bella"),
            ("breed", "Quarter Horse"),
            ("mass_kg", "512"),
            ("height_m", "1.52"),
            ("age_years", ""),
            ("sex", ""),
            ("notes", ""),
        ],
    )
    .await;
    assert_eq!(a.status, StatusCode::SEE_OTHER, "{}", a.text());
    let location = a.header("location").expect("a location").to_string();
    assert!(location.starts_with("/horses/"), "{location}");
    assert_eq!(app.count("horses").await, 1);
    let page = app.get(&location).await;
    assert_page(&page, 200, &["<h1>Bella</h1>", "512 kg", "1.52 m"]);
}

#[tokio::test]
async fn a_wrong_horse_form_shows_each_problem_beside_its_field_and_keeps_the_values() {
    let app = TestApp::new().await;
    let a = post_form(
        &app,
        "/horses",
        &[
            ("name", ""),
            ("breed", "Quarter Horse"),
            ("mass_kg", "heavy"),
            ("height_m", "9"),
            ("notes", "kind <b>horse</b>"),
        ],
    )
    .await;
    assert_page(
        &a,
        422,
        &[
            "id=\"name-error\"",
            "id=\"mass_kg-error\"",
            "“heavy” is not a number",
            "id=\"height_m-error\"",
            "out of range",
            "value=\"Quarter Horse\"",
            "value=\"heavy\"",
            "kind &#60;b&#62;horse&#60;/b&#62;",
            "aria-invalid=\"true\"",
        ],
    );
    assert_eq!(app.count("horses").await, 0, "nothing stored");
}

#[tokio::test]
async fn editing_a_horse_changes_it_and_clears_emptied_fields() {
    let app = TestApp::new().await;
    let id = app.horse("Bella", "Quarter Horse", 500.0).await;
    let edit = app.get(&format!("/horses/{id}/edit")).await;
    assert_page(
        &edit,
        200,
        &[
            "value=\"Bella\"",
            "value=\"500\"",
            &format!("action=\"/horses/{id}/edit\""),
        ],
    );
    let a = post_form(
        &app,
        &format!("/horses/{id}/edit"),
        &[
            ("name", "Bella II"),
            ("breed", "Quarter Horse"),
            ("mass_kg", "520"),
            ("height_m", ""),
            ("age_years", "9"),
            ("sex", "mare"),
            ("notes", ""),
        ],
    )
    .await;
    assert_eq!(a.status, StatusCode::SEE_OTHER, "{}", a.text());
    let h = app.get(&format!("/api/v1/horses/{id}")).await.json();
    assert_eq!(h["name"], "Bella II");
    assert_eq!(h["mass_kg"], 520.0);
    assert_eq!(h["age_years"], 9.0);
    assert_eq!(h["sex"], "mare");
}

#[tokio::test]
async fn a_form_with_a_wrong_csrf_token_is_refused_and_changes_nothing() {
    let app = TestApp::new().await;
    let session = app.login_cookie(Role::Editor).await;
    let page = get_with_cookie(&app, "/horses/new", &session.cookie).await;
    assert_page(
        &page,
        200,
        &[
            &format!("name=\"csrf_token\" value=\"{}\"", session.csrf),
            "Signed in as <strong>",
            "href=\"/logout\"",
        ],
    );
    let horse = [
        ("name", "Bella"),
        ("breed", "Quarter Horse"),
        ("mass_kg", "512"),
    ];
    let mut wrong = horse.to_vec();
    wrong.push(("csrf_token", "stale"));
    let a = post_form_with_cookie(&app, "/horses", &wrong, &session.cookie).await;
    assert_eq!(a.status, StatusCode::FORBIDDEN, "{}", a.text());
    let a = post_form_with_cookie(&app, "/horses", &horse, &session.cookie).await;
    assert_eq!(a.status, StatusCode::FORBIDDEN, "{}", a.text());
    assert_eq!(app.count("horses").await, 0);

    let id = app.horse("Bella", "Quarter Horse", 500.0).await;
    let a = post_form_with_cookie(
        &app,
        &format!("/horses/{id}/edit"),
        &[
            ("name", "X"),
            ("breed", "Y"),
            ("mass_kg", "400"),
            ("csrf_token", "stale"),
        ],
        &session.cookie,
    )
    .await;
    assert_eq!(a.status, StatusCode::FORBIDDEN, "{}", a.text());
    assert_eq!(
        app.get(&format!("/api/v1/horses/{id}")).await.json()["name"],
        "Bella"
    );
    // Uploads are multipart: the page's handler checks the token itself.
    let csv = synth_csv(5, "Quarter Horse", 500.0);
    let body = multipart(
        "t.csv",
        "text/csv",
        csv.as_bytes(),
        &[("csrf_token", "stale"), ("side", "left")],
    );
    let a =
        post_multipart_with_cookie(&app, &format!("/horses/{id}/upload"), body, &session.cookie)
            .await;
    assert_page(&a, 403, &["security token"]);
    let body = multipart("t.csv", "text/csv", csv.as_bytes(), &[("side", "left")]);
    let a =
        post_multipart_with_cookie(&app, &format!("/horses/{id}/upload"), body, &session.cookie)
            .await;
    assert_page(&a, 403, &["security token"]);
    assert_eq!(app.count("trials").await, 0);

    let mut right = horse.to_vec();
    right.push(("csrf_token", session.csrf.as_str()));
    let a = post_form_with_cookie(&app, "/horses", &right, &session.cookie).await;
    assert_eq!(a.status, StatusCode::SEE_OTHER, "{}", a.text());
    let body = multipart(
        "t.csv",
        "text/csv",
        csv.as_bytes(),
        &[("csrf_token", session.csrf.as_str()), ("side", "left")],
    );
    let a =
        post_multipart_with_cookie(&app, &format!("/horses/{id}/upload"), body, &session.cookie)
            .await;
    assert_eq!(a.status, StatusCode::SEE_OTHER, "{}", a.text());
    assert_eq!(app.count("trials").await, 1);
}

#[test]
fn the_csrf_check_is_the_auth_seams() {
    let p = Principal {
        name: "x".into(),
        role: Role::Editor,
        csrf: Some("t".into()),
    };
    assert!(horseback::auth::check_csrf(Some(&p), Some("t")).is_ok());
    assert!(horseback::auth::check_csrf(Some(&p), Some("u")).is_err());
    assert!(horseback::auth::check_csrf(Some(&p), None).is_err());
}

#[tokio::test]
async fn a_bad_file_is_explained_by_line_and_column_and_the_form_stays_filled_in() {
    let app = TestApp::new().await;
    let id = app.horse("Bella", "Quarter Horse", 500.0).await;
    let csv = synth_csv(3, "Quarter Horse", 500.0);
    // Without the comment lines the header is line 1; break `time_s` on line 4.
    let mut lines: Vec<String> = csv
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(str::to_string)
        .collect();
    let time_col = lines[0]
        .split(',')
        .position(|c| c == "time_s")
        .expect("a time_s column");
    let mut cells: Vec<String> = lines[3].split(',').map(str::to_string).collect();
    cells[time_col] = "soon".into();
    lines[3] = cells.join(",");
    let bad = lines.join("\n") + "\n";
    let body = multipart(
        "broken.csv",
        "text/csv",
        bad.as_bytes(),
        &[
            ("side", "right"),
            ("condition", "loaded"),
            ("speed_m_s", "1.6"),
            ("notes", "first <try>"),
        ],
    );
    let a = post_multipart(&app, &format!("/horses/{id}/upload"), body).await;
    assert_page(
        &a,
        422,
        &[
            "Line 4, column “time_s”",
            "&#34;soon&#34; is not a number",
            "<option value=\"right\" selected>",
            "<option value=\"loaded\" selected>",
            "value=\"1.6\"",
            "first &#60;try&#62;",
        ],
    );
    assert_eq!(app.count("trials").await, 0, "nothing stored");

    // A wrong metadata value is shown beside its field.
    let body = multipart(
        "t.csv",
        "text/csv",
        csv.as_bytes(),
        &[("side", "left"), ("load_kg", "-3")],
    );
    let a = post_multipart(&app, &format!("/horses/{id}/upload"), body).await;
    assert_page(&a, 422, &["id=\"load_kg-error\"", "value=\"-3\""]);

    // No file chosen: the problem is beside the file input.
    let body = multipart("", "application/octet-stream", b"", &[("side", "left")]);
    let a = post_multipart(&app, &format!("/horses/{id}/upload"), body).await;
    assert_page(&a, 422, &["id=\"file-error\"", "Choose the trial file"]);
    assert_eq!(app.count("trials").await, 0);
}

#[tokio::test]
async fn an_upload_through_the_form_follows_its_job_to_the_result() {
    let app = TestApp::new().await;
    let id = app.horse("Bella", "Quarter Horse", 500.0).await;
    let csv = synth_csv(8, "Quarter Horse", 500.0);
    let body = multipart(
        "walk.csv",
        "text/csv",
        csv.as_bytes(),
        &[
            ("csrf_token", ""),
            ("side", "left"),
            ("condition", "loaded"),
            ("gait", "walk"),
            ("speed_m_s", ""),
            ("load_kg", ""),
            ("model", ""),
            ("marker_map", ""),
        ],
    );
    let a = post_multipart(&app, &format!("/horses/{id}/upload"), body.clone()).await;
    assert_eq!(a.status, StatusCode::SEE_OTHER, "{}", a.text());
    let job = a.header("location").expect("location").to_string();
    assert!(job.starts_with("/jobs/"), "{job}");
    let waiting = app.get(&job).await;
    assert_page(
        &waiting,
        200,
        &[
            "Waiting",
            "http-equiv=\"refresh\"",
            "/static/progress.js",
            "data-job=",
        ],
    );
    app.run_jobs().await;
    let done = app.get(&job).await;
    assert_page(
        &done,
        200,
        &["Done", "Open the trial", "Peak back force", "r = "],
    );
    // The same file again: the existing trial, said in words.
    let a = post_multipart(&app, &format!("/horses/{id}/upload"), body).await;
    assert_eq!(a.status, StatusCode::SEE_OTHER);
    let again = a.header("location").expect("location").to_string();
    assert!(again.contains("duplicate"), "{again}");
    assert_page(&app.get(&again).await, 200, &["already been uploaded"]);
}

#[tokio::test]
async fn a_match_ranks_horses_with_reasons_and_links_to_them() {
    let app = TestApp::new().await;
    let (id, _, _) = horse_with_trial(&app, "Bella").await;
    let small = app.horse("Tiny", "Quarter Horse", 150.0).await;
    app.run_jobs().await;
    let a = app
        // Soundness not required: Bella has one side recorded, so her soundness is unknown.
        .get("/match?form=match&rider_mass_kg=60&peak_force_n_min=100&peak_force_n_max=&source_fitted=on&source_breed_mass=on&source_breed_template=on")
        .await;
    assert_page(
        &a,
        200,
        &[
            "Ranked horses (1)",
            &format!("<a href=\"/horses/{id}\">Bella</a>"),
            "Why this score",
            "Peak back force",
            "Excluded horses (1)",
            &format!("<a href=\"/horses/{small}\">Tiny</a>"),
            "Rider-to-horse mass",
            "value=\"100\"",
        ],
    );
    let a = app.get("/match?rider_mass_kg=sixty&max_load_ratio=3").await;
    assert_page(
        &a,
        422,
        &[
            "id=\"rider_mass_kg-error\"",
            "“sixty” is not a number",
            "value=\"sixty\"",
        ],
    );
    let a = app.get("/match?rider_mass_kg=60&max_load_ratio=3").await;
    assert_page(&a, 422, &["id=\"max_load_ratio-error\""]);
}

#[tokio::test]
async fn a_c3d_file_uploaded_through_the_form_is_processed_like_a_csv() {
    let app = TestApp::new().await;
    let id = app.horse("Cee", "Thoroughbred", 500.0).await;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/c3d/synth_two_rotated.c3d");
    let bytes = std::fs::read(&path).expect("the C3D fixture");
    let body = multipart(
        "walk.c3d",
        "application/octet-stream",
        &bytes,
        &[
            ("csrf_token", ""),
            ("side", "left"),
            (
                "marker_map",
                r#"{"LF_Hoof": "fore_coffin", "LH_Hoof": "hind_coffin"}"#,
            ),
            ("axes", "y,z"),
            ("travel", ""),
        ],
    );
    let a = post_multipart(&app, &format!("/horses/{id}/upload"), body).await;
    assert_eq!(a.status, StatusCode::SEE_OTHER, "{}", a.text());
    let job = a.header("location").expect("location").to_string();
    assert_eq!(app.run_jobs().await, 1);
    let done = app.get(&job).await;
    assert_page(&done, 200, &["Done", "Open the trial"]);
    let trials = app.get(&format!("/api/v1/horses/{id}/trials")).await.json();
    let t = &trials["items"][0];
    assert_eq!(t["status"], "done", "{trials}");
    assert_eq!(t["file_name"], "walk.c3d", "{trials}");
    let raw = app
        .get(&format!(
            "/api/v1/trials/{}/raw",
            t["id"].as_str().expect("id")
        ))
        .await;
    assert_eq!(raw.header("content-type"), Some("application/octet-stream"));
    assert_eq!(raw.body, bytes, "the upload is kept byte for byte");
    // The upload form shows the C3D fields.
    let form = app.get(&format!("/horses/{id}/upload")).await;
    assert_page(&form, 200, &["name=\"axes\"", "name=\"travel\""]);
}

// ------------------------------------------------------------- plain words (issue 12)

/// The text a reader sees: tags, scripts, styles and `<code>` (literal things to type, such
/// as a CSV's column names) removed, the entities askama writes decoded.
fn visible_text(html: &str) -> String {
    let mut s = html.to_string();
    for (open, close) in [
        ("<script", "</script>"),
        ("<style", "</style>"),
        ("<code", "</code>"),
    ] {
        while let Some(a) = s.find(open) {
            let b = s[a..]
                .find(close)
                .map(|b| a + b + close.len())
                .unwrap_or(s.len());
            s.replace_range(a..b, " ");
        }
    }
    let mut out = String::with_capacity(s.len());
    let mut in_tag = false;
    for c in s.chars() {
        match c {
            '<' => in_tag = true,
            '>' if in_tag => {
                in_tag = false;
                out.push(' ');
            }
            c if !in_tag => out.push(c),
            _ => {}
        }
    }
    out.replace("&#60;", "<")
        .replace("&#62;", ">")
        .replace("&#38;", "&")
        .replace("&#34;", "\"")
        .replace("&#39;", "'")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&")
        .replace("&quot;", "\"")
}

/// What must never reach a reader: code words, field names and paths, Debug output,
/// interval notation and ids. Each is (what it is, does `text` show one: the offending bit).
fn forbidden_in(text: &str) -> Vec<(&'static str, String)> {
    let mut found = Vec::new();
    for (what, needle) in [
        ("a request path", "needs."),
        ("an enum name", "BreedTemplate"),
        ("an enum name", "BreedMass"),
        ("an enum name", "AllHorses"),
        ("an enum name", "HorseTrials"),
        ("an enum name", "BreedHorses"),
        ("an enum name", "ThesisMean"),
        ("an enum name", "PredictionSource"),
        ("Debug output", "Some("),
        ("Debug output", "None)"),
        ("Debug output", "::"),
        ("a field name", "_kg"),
        ("a field name", "_m_s"),
        ("a field name", "_hz"),
        ("a field name", "_pct"),
        ("a field name", "_years"),
        ("a field name", "_n "),
        ("a field name", "_n."),
        ("a field name", "_n,"),
        ("a field name", "_s "),
        ("an interval", "(0,"),
        ("an interval", "[0,"),
        ("a code span", "`"),
    ] {
        if let Some(at) = text.find(needle) {
            let from = text[..at]
                .char_indices()
                .rev()
                .nth(30)
                .map(|(i, _)| i)
                .unwrap_or(0);
            let to = text[at..]
                .char_indices()
                .nth(40)
                .map(|(i, _)| at + i)
                .unwrap_or(text.len());
            found.push((what, text[from..to].to_string()));
        }
    }
    // Interval notation with any numbers: "(12, 200]", "[0.3, 5)".
    let b = text.as_bytes();
    for (i, &c) in b.iter().enumerate() {
        if c == b'(' || c == b'[' {
            let rest = &text[i + 1..];
            let end = rest.find([')', ']']).unwrap_or(0);
            let inner = &rest[..end];
            if let Some((x, y)) = inner.split_once(',') {
                if x.trim().parse::<f64>().is_ok() && y.trim().parse::<f64>().is_ok() {
                    found.push(("an interval", text[i..i + end + 2].to_string()));
                }
            }
        }
    }
    // A UUID (a horse's, trial's or job's id).
    let hex = |s: &str| s.bytes().all(|b| b.is_ascii_hexdigit());
    for word in text.split(|c: char| !(c.is_ascii_hexdigit() || c == '-')) {
        let parts: Vec<&str> = word.split('-').collect();
        if parts.len() == 5
            && parts.iter().map(|p| p.len()).eq([8, 4, 4, 4, 12])
            && parts.iter().all(|p| hex(p))
        {
            found.push(("an id", word.to_string()));
        }
    }
    found
}

#[test]
fn the_forbidden_pattern_scan_finds_what_it_is_for() {
    for bad in [
        "<p>Source: (BreedTemplate)</p>",
        "<p>Give needs.dynamic_load_factor.max</p>",
        "<dd>give a value in (0, 1500] kg</dd>",
        "<dd>mass_kg is wrong</dd>",
        "<dd>Some(1.2)</dd>",
        "<dd>Trial 0191d2a4-0000-7000-8000-000000000000</dd>",
        "<dd>[0.3, 5] s</dd>",
    ] {
        assert!(!forbidden_in(&visible_text(bad)).is_empty(), "{bad} passed");
    }
    for good in [
        "<p>From 0 to 10 m/s</p><code>time_s</code>",
        "<a href=\"/horses/0191d2a4-0000-7000-8000-000000000000\" data-x=\"mass_kg\">Bella</a>",
        "<p>The peak (the highest force) is 1.2 times the weight.</p>",
    ] {
        assert!(
            forbidden_in(&visible_text(good)).is_empty(),
            "{good}: {:?}",
            forbidden_in(&visible_text(good))
        );
    }
}

/// Every page this issue puts in plain words: the demo horses, a horse of one trial, a
/// horse with none, a template-only breed, both forms with their problems, and the 404.
#[tokio::test]
async fn no_page_shows_code_words_field_names_ids_or_interval_notation() {
    let app = TestApp::new().await;
    horseback::server::load_demo(&app.state)
        .await
        .expect("load the demo");
    let (id, trial, job) = horse_with_trial(&app, "Bella").await;
    let pony = app.horse("Pip", "Welsh Pony", 250.0).await;
    app.run_jobs().await;
    let horses = app.get("/api/v1/horses?limit=100").await.json();
    let mut pages: Vec<(String, u16)> = vec![
        ("/horses".into(), 200),
        ("/horses?source=breed_template".into(), 200),
        ("/horses?height_min=tall".into(), 200),
        ("/horses/new".into(), 200),
        (format!("/horses/{id}"), 200),
        (format!("/horses/{id}/edit"), 200),
        (format!("/horses/{id}/upload"), 200),
        (format!("/horses/{pony}"), 200),
        (format!("/trials/{trial}"), 200),
        (format!("/jobs/{job}"), 200),
        ("/breeds".into(), 200),
        ("/help".into(), 200),
        ("/match".into(), 200),
        ("/match?rider_mass_kg=45".into(), 200),
        (
            "/match?form=match&rider_mass_kg=45&intensity=gentle".into(),
            200,
        ),
        (
            "/match?form=match&rider_mass_kg=45&exclude_demo=on".into(),
            200,
        ),
        ("/match?rider_mass_kg=45&horse_height_m_max=1.0".into(), 200),
        ("/match?rider_mass_kg=400&max_load_ratio=3".into(), 422),
        ("/horses/0191d2a4-0000-7000-8000-000000000000".into(), 404),
    ];
    // The rider pages (issue 13): a rider with a session and a saved match.
    let rider = app.post_json("/api/v1/riders", &serde_json::json!({"name": "R. K.", "mass_kg": 45, "needs": {"intensity": "gentle", "peak_force_n": {"max": 600}, "max_load_ratio": 0.15}})).await.json()["id"].as_str().expect("a rider").to_string();
    app.post_json(&format!("/api/v1/riders/{rider}/sessions"), &serde_json::json!({"horse_id": id, "date": "2026-01-05", "minutes": 30, "outcome": 4, "note": "settled"})).await;
    let saved = app
        .post_json(
            &format!("/api/v1/riders/{rider}/matches?save=true"),
            &serde_json::json!({}),
        )
        .await
        .json()["id"]
        .as_str()
        .expect("a saved match")
        .to_string();
    for uri in [
        "/riders".to_string(),
        "/riders/new".to_string(),
        format!("/riders/{rider}"),
        format!("/riders/{rider}/edit"),
        format!("/riders/{rider}/match"),
        format!("/riders/{rider}/matches/{saved}"),
        format!("/riders/{rider}/delete"),
    ] {
        pages.push((uri, 200));
    }
    // The comparison (issue 13): horses with and without a prediction, for a rider's mass
    // and for the rider's record, and its refusals.
    for (uri, status) in [
        (format!("/compare?horses={id},{pony}"), 200),
        (format!("/compare?horses={id},{pony}&rider_mass_kg=45"), 200),
        (format!("/compare?horses={id}&rider={rider}"), 200),
        ("/compare?horses=".to_string(), 422),
        (format!("/compare?horses={id},{pony},{id}x"), 422),
        (format!("/compare?horses={id}&rider_mass_kg=heavy"), 422),
        ("/horses?after=nonsense".to_string(), 422),
    ] {
        pages.push((uri, status));
    }
    for h in horses["items"].as_array().expect("items") {
        let hid = h["id"].as_str().expect("id");
        pages.push((format!("/horses/{hid}"), 200));
        let trials = app
            .get(&format!("/api/v1/horses/{hid}/trials"))
            .await
            .json();
        if let Some(t) = trials["items"][0]["id"].as_str() {
            pages.push((format!("/trials/{t}"), 200));
        }
    }
    let mut answers = Vec::new();
    for (uri, status) in &pages {
        let a = app.get(uri).await;
        assert_eq!(a.status.as_u16(), *status, "{uri}: {}", a.text());
        answers.push((uri.clone(), a));
    }
    // The forms with their problems: the API's interval messages must come out in words.
    let a = post_form(
        &app,
        "/horses",
        &[
            ("csrf_token", ""),
            ("name", ""),
            ("breed", "Arabian"),
            ("mass_kg", "600000"),
            ("height_m", "9"),
            ("age_years", "-1"),
        ],
    )
    .await;
    assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", a.text());
    assert!(
        a.text().contains("more than 0 and at most 1,500 kg"),
        "{}",
        a.text()
    );
    answers.push(("POST /horses with problems".into(), a));
    let (ct, body) = multipart(
        "walk.csv",
        "text/csv",
        synth_csv(22, "Quarter Horse", 500.0).as_bytes(),
        &[
            ("csrf_token", ""),
            ("side", "left"),
            ("load_kg", "0"),
            ("stride_time_s", "99"),
            ("speed_m_s", "-3"),
        ],
    );
    let a = post_multipart(&app, &format!("/horses/{id}/upload"), (ct, body)).await;
    assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", a.text());
    answers.push(("POST upload with problems".into(), a));
    let mut failures = Vec::new();
    for (uri, a) in &answers {
        assert!(is_html(a), "{uri} is not HTML");
        for (what, bit) in forbidden_in(&visible_text(&a.text())) {
            failures.push(format!("{uri}: {what}: …{bit}…"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[tokio::test]
async fn the_help_page_explains_every_term_and_the_pages_link_to_it() {
    let app = TestApp::new().await;
    let (id, trial, _) = horse_with_trial(&app, "Bella").await;
    let help = app.get("/help").await;
    assert_page(
        &help,
        200,
        &[
            "Dynamic load factor (DLF)",
            "1.15 to 1.30",
            "1.0 would mean no extra force",
            "peak minus the lowest force",
            "Symmetry index (SI)",
            "Below 5 % counts as symmetric",
            "Ground reaction force (GRF)",
            "Measured and fitted on this horse",
            "From its breed and body mass, applied to its own trials",
            "No trial of its own yet",
            "Lower confidence",
            "lower, middle and upper third of these horses",
            "among these N horses",
            "the horse's factor times the rider's weight",
            "responds linearly to the load",
            "averages exactly the load's weight",
            "117.7 N",
        ],
    );
    let html = help.text();
    for anchor in horseback::web::help::ANCHORS {
        assert!(
            html.contains(&format!("id=\"{anchor}\"")),
            "#{anchor} is missing"
        );
    }
    // The pages link their terms to anchors that exist.
    for uri in [
        "/horses".to_string(),
        format!("/horses/{id}"),
        format!("/trials/{trial}"),
    ] {
        let text = app.get(&uri).await.text();
        let links: Vec<&str> = text
            .split("href=\"/help#")
            .skip(1)
            .filter_map(|s| s.split('"').next())
            .collect();
        assert!(links.len() >= 3, "{uri} links {links:?}");
        for l in &links {
            assert!(
                horseback::web::help::ANCHORS.contains(l),
                "{uri} links to #{l}, which /help lacks"
            );
        }
        assert!(
            links.contains(&"dlf"),
            "{uri} does not explain the dynamic load factor"
        );
    }
    let horse = app.get(&format!("/horses/{id}")).await.text();
    for anchor in ["si", "weight-anchor", "range", "peak", "source-fitted"] {
        assert!(
            horse.contains(&format!("href=\"/help#{anchor}\""))
                || anchor == "source-fitted" && horse.contains("href=\"/help#source-"),
            "the horse page does not link #{anchor}"
        );
    }
    // A form hint in words.
    assert_page(
        &app.get("/horses/new").await,
        200,
        &["More than 0 and at most 1,500 kg"],
    );
}

#[tokio::test]
async fn an_unknown_path_is_an_html_page_for_a_browser_and_a_problem_for_the_api() {
    let app = TestApp::new().await;
    let browser = |uri: &str| {
        Request::get(uri)
            .header(
                header::ACCEPT,
                "text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8",
            )
            .body(Body::empty())
            .expect("request")
    };
    let a = app.send(browser("/no/such/page")).await;
    assert_page(
        &a,
        404,
        &[
            "Page not found",
            "There is no page at this address",
            "href=\"/help\"",
        ],
    );
    // The API answers problem+json, whatever the client accepts.
    app.send(browser("/api/v1/no-such-thing"))
        .await
        .problem(404);
    app.get("/api/v1/no-such-thing").await.problem(404);
    // A client that does not ask for HTML gets the problem too.
    app.get("/no/such/page").await.problem(404);
    let json = Request::get("/no/such/page")
        .header(header::ACCEPT, "application/json")
        .body(Body::empty())
        .expect("request");
    app.send(json).await.problem(404);
    // Anonymous browsers are sent to sign in first (an unmatched path needs a viewer).
    let a = app.send_raw(browser("/no/such/page")).await;
    assert_eq!(a.status, StatusCode::SEE_OTHER, "{}", a.text());
    assert!(a
        .header("location")
        .is_some_and(|l| l.starts_with("/login")));
    // A signed-in browser (a session cookie) sees the page.
    let session = app.login_cookie(Role::Viewer).await;
    let req = Request::get("/no/such/page")
        .header(header::ACCEPT, "text/html")
        .header(header::COOKIE, &session.cookie)
        .body(Body::empty())
        .expect("request");
    assert_page(&app.send(req).await, 404, &["Page not found", "Sign out"]);
}

// ------------------------------------------------------------------ plots (issue 12)

fn svg_doc(a: &Answer) -> roxmltree::Document<'_> {
    assert_eq!(a.status, StatusCode::OK, "{}", a.text());
    assert_eq!(a.header("content-type"), Some("image/svg+xml"));
    let text = std::str::from_utf8(&a.body).expect("UTF-8");
    roxmltree::Document::parse(text).expect("well-formed SVG")
}

fn class_texts(doc: &roxmltree::Document<'_>, class: &str) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.attribute("class") == Some(class))
        .flat_map(|g| g.descendants().filter(|n| n.has_tag_name("text")))
        .map(|n| n.text().unwrap_or("").to_string())
        .collect()
}

#[tokio::test]
async fn the_plots_titles_fit_their_width_and_the_load_weight_and_strikes_are_drawn() {
    let app = TestApp::new().await;
    let long = "Demo TB H1 (thesis thoroughbred H1), the quiet grey one in the far paddock";
    let (id, trial, _) = horse_with_trial(&app, long).await;
    for uri in [
        format!("/api/v1/horses/{id}/prediction/plot.svg"),
        format!("/api/v1/horses/{id}/prediction/plot.svg?rider_mass_kg=45"),
        format!("/api/v1/trials/{trial}/plot.svg?kind=back"),
        format!("/api/v1/trials/{trial}/plot.svg?kind=grf"),
    ] {
        let a = app.get(&uri).await;
        let doc = svg_doc(&a);
        let root = doc.root_element();
        let width: f64 = root
            .attribute("viewBox")
            .and_then(|v| v.split(' ').nth(2))
            .and_then(|w| w.parse().ok())
            .expect("a viewBox width");
        let title = class_texts(&doc, "title");
        assert!(
            title.join(" ").contains(long),
            "{uri}: the whole name, wrapped: {title:?}"
        );
        for n in doc.descendants().filter(|n| n.has_tag_name("text")) {
            let size: f64 = n
                .ancestors()
                .find_map(|a| a.attribute("font-size"))
                .and_then(|s| s.parse().ok())
                .expect("a font size");
            let bold = n
                .ancestors()
                .any(|a| a.attribute("font-weight") == Some("bold"));
            let text = n.text().unwrap_or("");
            let w = horseback::plot::text_width(text, size, bold);
            assert!(
                w <= width,
                "{uri}: “{text}” is about {w:.0} wide in {width}"
            );
            assert!(
                size / width * 360.0 >= 11.0,
                "{uri}: “{text}” under 11 px on a phone"
            );
        }
        let strikes = class_texts(&doc, "strikes");
        assert!(
            strikes.iter().any(|s| s == "Fore strike"),
            "{uri}: {strikes:?}"
        );
        assert!(
            strikes.iter().any(|s| s == "Hind strike"),
            "{uri}: {strikes:?}"
        );
        let weight = doc
            .descendants()
            .find(|n| n.attribute("class") == Some("weight-line"));
        assert_eq!(
            weight.is_some(),
            !uri.ends_with("grf"),
            "{uri}: the weight line"
        );
        let legend = class_texts(&doc, "weight-legend");
        if uri.ends_with("prediction/plot.svg") {
            assert_eq!(legend, ["Weight of the load (12 kg): 117.7 N"], "{uri}");
        } else if uri.contains("rider_mass_kg=45") {
            assert_eq!(legend, ["Weight of the rider (45 kg): 441.3 N"], "{uri}");
        }
    }
    // No enum names or Debug output in a plot either.
    let svg = app
        .get(&format!("/api/v1/horses/{id}/prediction/plot.svg"))
        .await
        .text();
    for bad in ["(Fitted)", "(BreedMass)", "(BreedTemplate)", "Some("] {
        assert!(!svg.contains(bad), "{bad} in the plot");
    }
}

#[tokio::test]
async fn y_max_sets_a_common_axis_and_anything_but_a_positive_number_of_newtons_is_a_422() {
    let app = TestApp::new().await;
    let (id, trial, _) = horse_with_trial(&app, "Bella").await;
    for base in [
        format!("/api/v1/horses/{id}/prediction/plot.svg?"),
        format!("/api/v1/horses/{id}/prediction/plot.svg?rider_mass_kg=60&"),
        format!("/api/v1/trials/{trial}/plot.svg?kind=back&"),
    ] {
        let a = app.get(&format!("{base}y_max=1000")).await;
        let doc = svg_doc(&a);
        let ticks = class_texts(&doc, "y-ticks");
        assert_eq!(
            ticks.first().map(String::as_str),
            Some("0"),
            "{base}: {ticks:?}"
        );
        assert_eq!(
            ticks.last().map(String::as_str),
            Some("1000"),
            "{base}: {ticks:?}"
        );
        for bad in ["0", "-10", "NaN", "inf", "1e9", "heavy"] {
            let p = app.get(&format!("{base}y_max={bad}")).await.problem(422);
            assert_eq!(p["errors"][0]["field"], "y_max", "{base}{bad}: {p}");
            let message = p["errors"][0]["message"].as_str().expect("a message");
            assert!(
                message.contains("above 0") && message.contains("100000"),
                "{message}"
            );
        }
    }
    // Documented.
    let doc = super::api_helpers::openapi_json();
    for path in [
        "/api/v1/horses/{id}/prediction/plot.svg",
        "/api/v1/trials/{id}/plot.svg",
    ] {
        let params = doc["paths"][path]["get"]["parameters"]
            .as_array()
            .expect("parameters");
        assert!(
            params.iter().any(|p| p["name"] == "y_max"),
            "{path} does not document y_max"
        );
    }
}

#[tokio::test]
async fn the_breeds_page_plots_its_horses_on_one_force_axis() {
    let app = TestApp::new().await;
    horseback::server::load_demo(&app.state)
        .await
        .expect("load the demo");
    app.run_jobs().await;
    let a = app.get("/breeds").await;
    assert_page(&a, 200, &["the same force axis, from 0 to"]);
    let text = a.text();
    let tops: std::collections::BTreeSet<&str> = text
        .split("/prediction/plot.svg?y_max=")
        .skip(1)
        .filter_map(|s| s.split('"').next())
        .collect();
    assert_eq!(tops.len(), 1, "one common axis: {tops:?}");
    let plots = text.matches("/prediction/plot.svg?y_max=").count();
    assert!(plots >= 3, "{plots} plots");
    let top: f64 = tops
        .iter()
        .next()
        .expect("a top")
        .parse()
        .expect("a number");
    let svg = app
        .get(
            &text
                .split("<img src=\"")
                .nth(1)
                .and_then(|s| s.split('"').next())
                .expect("a plot")
                .replace("&#38;", "&"),
        )
        .await;
    let doc = svg_doc(&svg);
    let ticks = class_texts(&doc, "y-ticks");
    assert_eq!(
        ticks.last().map(|t| t.parse::<f64>().expect("n")),
        Some(top)
    );
}
