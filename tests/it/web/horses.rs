//! `/horses` (the list and its filters), `/horses/new`, `/horses/{id}` and
//! `/horses/{id}/edit`: a horse added and edited through the form, a wrong form shown
//! again with each problem beside its field, a missing horse as a page, and the forms'
//! CSRF token checked in a signed-in session (the upload form's too).

use axum::body::Body;
use axum::http::{header, Method, Request, StatusCode};
use horseback::auth::Role;

use super::{assert_page, form, post_form};
use crate::api_helpers::{horse_with_trial, multipart, synth_csv, Answer, TestApp};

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
    assert!(location.ends_with("?saved=horse-added"), "{location}");
    let page = app.get(&location).await;
    assert_page(
        &page,
        200,
        &["<h1>Bella</h1>", "512 kg", "1.52 m", "The horse is saved."],
    );
    // A new horse, nothing measured anywhere: the page says so, and what to do; its
    // symmetry section says what it needs rather than standing empty.
    assert_page(
        &page,
        200,
        &[
            "Nothing can be predicted for Bella yet",
            "Upload one to begin.",
            "Symmetry needs processed trials of both the left and the right side.",
        ],
    );
    // Without `saved`, or with a word the page does not know, no confirmation.
    let id = location.trim_end_matches("?saved=horse-added");
    for uri in [id.to_string(), format!("{id}?saved=%3Cb%3Eyes")] {
        let again = app.get(&uri).await.text();
        assert!(!again.contains("is saved"), "{uri}: {again}");
    }
}

#[tokio::test]
async fn a_new_horse_in_a_herd_with_predictions_is_told_its_prediction_is_coming() {
    let app = TestApp::demo().await;
    let id = app.horse("Newcomer", "Thoroughbred", 540.0).await;
    let page = app.get(&format!("/horses/{id}")).await;
    assert_page(
        &page,
        200,
        &["The first prediction for Newcomer is being worked out from the other horses"],
    );
    assert!(!page.text().contains("Nothing can be predicted"));
    app.run_jobs().await;
    let page = app.get(&format!("/horses/{id}")).await.text();
    assert!(!page.contains("being worked out"), "{page}");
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
            "above the tallest horse this service accepts",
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

/// An unusual number (docs/plausible-input.md) shows its problem and the box "Yes, this
/// value is right", every typed value kept; ticked and sent again, the horse is saved.
/// The edit form does the same.
#[tokio::test]
async fn an_unusual_mass_asks_for_confirmation_keeps_the_values_and_saves_once_ticked() {
    let app = TestApp::new().await;
    let typed = [
        ("name", "Pip"),
        ("breed", "Falabella"),
        ("mass_kg", "120"),
        ("height_m", "0.8"),
        ("notes", "a miniature"),
    ];
    let a = post_form(&app, "/horses", &typed).await;
    assert_page(
        &a,
        422,
        &[
            "id=\"mass_kg-error\"",
            "unusual mass for a horse",
            "150 to 1,100 kg",
            "id=\"height_m-error\"",
            "name=\"confirm_unusual\"",
            "Yes, this value is right",
            "value=\"Pip\"",
            "value=\"Falabella\"",
            "value=\"120\"",
            "value=\"0.8\"",
            "a miniature",
        ],
    );
    assert!(!a.text().contains("confirm_unusual: true"), "no API words");
    assert_eq!(app.count("horses").await, 0, "nothing stored");

    let mut ticked = typed.to_vec();
    ticked.push(("confirm_unusual", "on"));
    let a = post_form(&app, "/horses", &ticked).await;
    assert_eq!(a.status, StatusCode::SEE_OTHER, "{}", a.text());
    assert_eq!(app.count("horses").await, 1);
    let id = a
        .header("location")
        .and_then(|l| l.strip_prefix("/horses/"))
        .and_then(|l| l.split('?').next())
        .expect("the new horse's page")
        .to_string();

    let edit = format!("/horses/{id}/edit");
    let mut heavier = typed.to_vec();
    heavier[2] = ("mass_kg", "1300");
    heavier[3] = ("height_m", "1.7");
    let a = post_form(&app, &edit, &heavier).await;
    assert_page(&a, 422, &["value=\"1300\"", "Yes, this value is right"]);
    heavier.push(("confirm_unusual", "on"));
    let a = post_form(&app, &edit, &heavier).await;
    assert_eq!(a.status, StatusCode::SEE_OTHER, "{}", a.text());
    let stored = app.get(&format!("/api/v1/horses/{id}")).await.json();
    assert_eq!(stored["mass_kg"], 1300.0);

    assert_page(
        &app.get("/horses/new").await,
        200,
        &[
            "usually 150 to 1,100 kg",
            "usually 0.95 to 1.9 m",
            "usually 2 to 32 years",
        ],
    );
}
