//! `/horses/{id}/upload` and `/jobs/{id}`: a bad file explained by line and column with the
//! form kept filled in, an upload followed through its job to the result (and the same file
//! again), and a C3D file processed like a CSV.

use axum::http::StatusCode;

use super::{assert_page, post_multipart};
use crate::api_helpers::{multipart, synth_csv, TestApp};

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
