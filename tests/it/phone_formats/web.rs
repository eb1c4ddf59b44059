//! The newer layouts through the web form (`/horses/{id}/upload-phone`), and the page that
//! says why a gravity-free one is refused.

use axum::http::{Method, StatusCode};
use horseback::ingest::imu::ImuFormat;
use horseback::synth::imu::{recording, ImuParams};

use super::zip_fixture;
use crate::api_helpers::{multipart, TestApp};

/// Through the web form: MT Manager's export is measured and its page names the app; a
/// phyphox zip of the linear accelerometer comes back with the form and the reason.
#[tokio::test]
async fn the_web_form_takes_the_newer_layouts_and_says_why_a_gravity_free_one_is_refused() {
    let app = TestApp::new().await;
    let id = app.horse("Juniper", "Haflinger", 450.0).await;
    let form = app.get(&format!("/horses/{id}/upload-phone")).await;
    assert!(
        form.text().contains("Xsens MT Manager"),
        "the form offers MT Manager's export"
    );
    let uri = format!("/horses/{id}/upload-phone");

    let linear = zip_fixture("phyphox_linear_acceleration", &["Raw Data.csv"]);
    let (ct, body) = multipart(
        "linear.zip",
        "application/zip",
        &linear,
        &[("csrf_token", ""), ("placement", "saddle")],
    );
    let a = app.body(Method::POST, &uri, &ct, body).await;
    assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", a.text());
    let page = a.text();
    assert!(
        page.contains("this export has gravity removed")
            && page.contains("Acceleration with g")
            && page.contains("Upload a phone recording for Juniper"),
        "{page}"
    );
    assert_eq!(app.count("trials").await, 0);

    let (mt, _) = recording(&ImuParams {
        seed: 92,
        format: ImuFormat::XsensMt,
        ..ImuParams::default()
    });
    let (ct, body) = multipart(
        "MT_juniper.txt",
        "text/plain",
        mt.as_bytes(),
        &[
            ("csrf_token", ""),
            ("placement", "saddle"),
            ("imu_format", "xsens_mt"),
        ],
    );
    let a = app.body(Method::POST, &uri, &ct, body).await;
    assert_eq!(a.status, StatusCode::SEE_OTHER, "{}", a.text());
    app.run_jobs().await;
    let trial = app.get(&format!("/api/v1/horses/{id}/trials")).await.json()["items"][0]["id"]
        .as_str()
        .expect("the trial")
        .to_string();
    let page = app.get(&format!("/trials/{trial}")).await;
    assert_eq!(page.status, StatusCode::OK);
    assert!(
        page.text().contains("Xsens MT Manager")
            && page.text().contains("Back force measured with a phone"),
        "{}",
        page.text()
    );
}
