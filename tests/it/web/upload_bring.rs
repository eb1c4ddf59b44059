//! What to bring to the upload forms: the lab form lists the columns the reader takes and
//! offers a sample; both samples download as CSV and upload as they are; a picture, a PDF
//! or an Excel workbook is named as such (API and page alike); and a header of no known
//! column is "not recognised", listing the columns found.

use axum::http::StatusCode;

use super::{assert_page, post_multipart};
use crate::api_helpers::{multipart, TestApp};

/// A zip holding what an Excel workbook holds first.
fn xlsx_like() -> Vec<u8> {
    let mut out = b"PK\x03\x04\x14\0\0\0\x08\0".to_vec();
    out.extend_from_slice(&[0; 20]);
    out.extend_from_slice(b"[Content_Types].xml....xl/workbook.xml....");
    out
}

/// The wrong kinds of file: (file name, media type, bytes, what the message calls it).
fn wrong_files() -> Vec<(&'static str, &'static str, Vec<u8>, &'static str)> {
    vec![
        (
            "photo.png",
            "image/png",
            b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\0\x01".to_vec(),
            "This is a picture (PNG), not a trial file: export the recording as CSV (comma-separated text) and upload that.",
        ),
        (
            "report.pdf",
            "application/pdf",
            b"%PDF-1.7\n%\xE2\xE3\xCF\xD3\n".to_vec(),
            "This is a PDF document, not a trial file",
        ),
        (
            "walk.xlsx",
            "application/vnd.openxmlformats-officedocument.spreadsheetml.sheet",
            xlsx_like(),
            "This is an Excel workbook (.xlsx), not a trial file",
        ),
    ]
}

#[tokio::test]
async fn a_file_of_the_wrong_kind_is_named_by_the_api_and_the_pages() {
    let app = TestApp::new().await;
    let id = app.horse("Bella", "Quarter Horse", 500.0).await;
    for (name, media, bytes, words) in wrong_files() {
        let (ct, body) = multipart(name, media, &bytes, &[]);
        let a = app.upload_trial(&id, "", &ct, body).await;
        assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", a.text());
        let problem = a.json();
        assert_eq!(problem["errors"][0]["field"], "file", "{problem}");
        let message = problem["errors"][0]["message"].as_str().expect("a message");
        assert!(message.starts_with(words), "{name}: {message}");
        assert!(!message.contains("UTF-8"), "{name}: {message}");

        for form in ["upload", "upload-phone"] {
            let body = multipart(name, media, &bytes, &[("csrf_token", "")]);
            let a = post_multipart(&app, &format!("/horses/{id}/{form}"), body).await;
            assert_page(&a, 422, &[words, "What file to bring"]);
        }
    }
    assert_eq!(app.count("trials").await, 0, "nothing stored");
}

#[tokio::test]
async fn a_header_of_no_known_column_is_not_recognised_and_its_columns_are_listed() {
    let app = TestApp::new().await;
    let id = app.horse("Bella", "Quarter Horse", 500.0).await;
    let text = "Zeit;Kraft vorne;Kraft hinten\n0,0;1,5;2,5\n0,1;1,6;2,4\n";
    let (ct, body) = multipart("export.csv", "text/csv", text.as_bytes(), &[]);
    let a = app.upload_trial(&id, "", &ct, body).await;
    assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", a.text());
    let problem = a.json();
    let messages: Vec<&str> = problem["errors"]
        .as_array()
        .expect("errors")
        .iter()
        .filter_map(|p| p["message"].as_str())
        .collect();
    assert_eq!(messages.len(), 1, "{messages:?}");
    let m = messages[0];
    assert!(m.starts_with("the header was not recognised"), "{m}");
    assert!(m.contains("“Zeit”, “Kraft vorne”, “Kraft hinten”"), "{m}");
    assert!(m.contains("`time_s`") && m.contains("`grf_z_n`"), "{m}");
    assert!(!m.contains("is missing"), "{m}");

    let body = multipart(
        "export.csv",
        "text/csv",
        text.as_bytes(),
        &[("csrf_token", "")],
    );
    let a = post_multipart(&app, &format!("/horses/{id}/upload"), body).await;
    assert_page(
        &a,
        422,
        &["header was not recognised", "“Zeit”, “Kraft vorne”"],
    );
}

#[tokio::test]
async fn the_lab_form_lists_the_columns_and_offers_a_sample() {
    let app = TestApp::new().await;
    let id = app.horse("Bella", "Quarter Horse", 500.0).await;
    let a = app.get(&format!("/horses/{id}/upload")).await;
    let mut needles = vec![
        "What file to bring".to_string(),
        "href=\"/samples/lab-trial.csv\"".to_string(),
        "Required".to_string(),
        "Optional".to_string(),
    ];
    for doc in horseback::ingest::column_docs() {
        needles.extend(doc.names.iter().map(|n| {
            format!(
                "<code>{}</code>",
                n.replace('<', "&#60;").replace('>', "&#62;")
            )
        }));
    }
    let needles: Vec<&str> = needles.iter().map(String::as_str).collect();
    assert_page(&a, 200, &needles);
    for n in [
        "<code>time_s</code>",
        "<code>grf_z_n</code>",
        "seconds",
        "newtons",
    ] {
        assert!(a.text().contains(n), "{n}");
    }
    let a = app.get(&format!("/horses/{id}/upload-phone")).await;
    assert_page(&a, 200, &["href=\"/samples/phone-recording.csv\""]);
}

/// `GET uri`: a CSV download; its bytes.
async fn download(app: &TestApp, uri: &str, file_name: &str) -> Vec<u8> {
    let a = app.get(uri).await;
    assert_eq!(a.status, StatusCode::OK, "{uri}");
    assert_eq!(a.header("content-type"), Some("text/csv; charset=utf-8"));
    assert_eq!(
        a.header("content-disposition"),
        Some(format!("attachment; filename=\"{file_name}\"").as_str())
    );
    assert!(a.body.len() < 1 << 20, "{uri}: {} bytes", a.body.len());
    a.body.to_vec()
}

/// Send `file` (a CSV) and `fields` to the form at `uri`: it must go on to its job.
async fn sent_to_its_job(
    app: &TestApp,
    uri: &str,
    name: &str,
    file: &[u8],
    fields: &[(&str, &str)],
) {
    let mut fields = fields.to_vec();
    fields.push(("csrf_token", ""));
    let a = post_multipart(app, uri, multipart(name, "text/csv", file, &fields)).await;
    assert_eq!(a.status, StatusCode::SEE_OTHER, "{uri}: {}", a.text());
}

#[tokio::test]
async fn the_samples_download_as_csv_and_upload_as_they_are() {
    let app = TestApp::new().await;
    let id = app.horse("Bella", "Quarter Horse", 500.0).await;
    let lab = download(&app, "/samples/lab-trial.csv", "lab-trial.csv").await;
    assert_eq!(
        lab,
        download(&app, "/samples/lab-trial.csv", "lab-trial.csv").await,
        "the same bytes every time"
    );
    let phone = download(&app, "/samples/phone-recording.csv", "phone-recording.csv").await;

    let lab_form = format!("/horses/{id}/upload");
    sent_to_its_job(&app, &lab_form, "lab-trial.csv", &lab, &[]).await;
    let phone_form = format!("/horses/{id}/upload-phone");
    let placement = [("placement", "saddle")];
    sent_to_its_job(&app, &phone_form, "phone-recording.csv", &phone, &placement).await;
    app.run_jobs().await;
    let trials = app.get(&format!("/api/v1/horses/{id}/trials")).await.json();
    let items = trials["items"].as_array().expect("items");
    assert_eq!(items.len(), 2, "{trials}");
    for t in items {
        assert_eq!(t["status"], "done", "{t}");
    }

    // Through the API too (a second horse: the same bytes would be a duplicate).
    let other = app.horse("Pip", "Quarter Horse", 480.0).await;
    let (ct, body) = multipart("lab-trial.csv", "text/csv", &lab, &[]);
    let a = app.upload_trial(&other, "", &ct, body).await;
    assert_eq!(a.status, StatusCode::ACCEPTED, "{}", a.text());
}
