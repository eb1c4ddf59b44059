//! Every page: the root's redirect and the static assets, what each page shows, and a
//! horse's name escaped wherever it appears.

use axum::http::StatusCode;

use super::assert_page;
use crate::api_helpers::{horse_with_trial, TestApp};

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
