//! The rider pages (issue 13): the list, the form to add and edit a rider with the match
//! form's needs, the rider's page with their saved matches and sessions and the form to
//! record one, today's match with its save button, a saved match as it was, and the
//! admin's delete; who may see them; the CSRF check of every form.

use axum::body::Body;
use axum::http::{header, Method, Request};
use horseback::auth::Role;
use serde_json::{json, Value};

use crate::api_helpers::{Answer, TestApp, WebSession};

/// `application/x-www-form-urlencoded`: every byte but letters and digits escaped.
fn encoded(pairs: &[(&str, &str)]) -> String {
    let esc = |s: &str| -> String {
        s.bytes()
            .map(|b| {
                if b.is_ascii_alphanumeric() {
                    char::from(b).to_string()
                } else {
                    format!("%{b:02X}")
                }
            })
            .collect()
    };
    let parts: Vec<String> = pairs
        .iter()
        .map(|(k, v)| format!("{}={}", esc(k), esc(v)))
        .collect();
    parts.join("&")
}

/// A page or a form post in a signed-in session.
async fn as_session(
    app: &TestApp,
    s: &WebSession,
    method: Method,
    uri: &str,
    form: Option<&[(&str, &str)]>,
) -> Answer {
    let mut req = Request::builder()
        .method(method)
        .uri(uri)
        .header(header::COOKIE, &s.cookie)
        .header(header::ACCEPT, "text/html");
    let body = match form {
        Some(pairs) => {
            req = req.header(header::CONTENT_TYPE, "application/x-www-form-urlencoded");
            Body::from(encoded(pairs))
        }
        None => Body::empty(),
    };
    app.send(req.body(body).expect("request")).await
}

async fn page(app: &TestApp, s: &WebSession, uri: &str) -> Answer {
    as_session(app, s, Method::GET, uri, None).await
}

async fn post(app: &TestApp, s: &WebSession, uri: &str, pairs: &[(&str, &str)]) -> Answer {
    as_session(app, s, Method::POST, uri, Some(pairs)).await
}

/// An HTML answer with this status holding every needle.
fn html(a: &Answer, status: u16, needles: &[&str]) -> String {
    assert_eq!(a.status.as_u16(), status, "{}", a.text());
    assert!(
        a.header("content-type")
            .is_some_and(|c| c.starts_with("text/html")),
        "not HTML"
    );
    let text = a.text();
    for n in needles {
        assert!(text.contains(n), "the page lacks {n:?}:\n{text}");
    }
    text
}

fn location(a: &Answer) -> String {
    assert_eq!(a.status.as_u16(), 303, "{}", a.text());
    a.header("location").expect("a redirect").to_string()
}

async fn rider_rows(app: &TestApp) -> [i64; 3] {
    [
        app.count("riders").await,
        app.count("saved_matches").await,
        app.count("rider_sessions").await,
    ]
}

/// Today as the pages write a day: "16 Dec 2026".
fn today_words() -> String {
    let d = time::OffsetDateTime::now_utc().date();
    let month = [
        "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
    ][u8::from(d.month()) as usize - 1];
    format!("{} {month} {}", d.day(), d.year())
}

async fn api_rider(app: &TestApp, body: Value) -> String {
    let a = app.post_json("/api/v1/riders", &body).await;
    assert_eq!(a.status, 201, "{}", a.text());
    a.json()["id"].as_str().expect("id").to_string()
}

#[tokio::test]
async fn a_rider_added_through_the_form_keeps_the_needs_as_typed_and_opens_their_page() {
    let app = TestApp::new().await;
    let s = app.login_cookie(Role::Editor).await;
    let form = html(
        &page(&app, &s, "/riders/new").await,
        200,
        &[
            "Add a rider",
            "Pseudonym or initials",
            "No full names needed",
            "How much movement the therapy wants",
            "Gentle: the lowest third of the herd",
            "Only horses known to be sound",
            "More than 0 and at most 250 kg",
            &s.csrf,
        ],
    );
    assert!(
        form.contains(r#"name="require_sound" value="on" checked"#),
        "the match form's default"
    );
    let a = post(
        &app,
        &s,
        "/riders",
        &[
            ("csrf_token", &s.csrf),
            ("name", " R. K. "),
            ("mass_kg", "45"),
            ("height_m", "1,42"),
            ("intensity", "gentle"),
            ("peak_force_n_max", "600"),
            ("exclude_demo", "on"),
            ("source_fitted", "on"),
        ],
    )
    .await;
    let to = location(&a);
    let id = to
        .strip_prefix("/riders/")
        .expect("the rider's page")
        .to_string();
    let r = app.get(&format!("/api/v1/riders/{id}")).await.json();
    assert_eq!(r["name"], "R. K.");
    assert_eq!(
        (r["mass_kg"].as_f64(), r["height_m"].as_f64()),
        (Some(45.0), Some(1.42))
    );
    assert_eq!(
        r["needs"],
        json!({"intensity": "gentle", "peak_force_n": {"max": 600.0}, "require_sound": false, "exclude_demo": true, "sources": ["fitted"]})
    );
    html(
        &page(&app, &s, &to).await,
        200,
        &[
            "R. K.",
            "45 kg",
            "1.42 m",
            &today_words(),
            "Gentle movement",
            "Peak back force for this rider at most 600 N",
            "Horses not known to be sound may be chosen too",
            "Leave out the demo horses",
            "Find horses for this rider",
            "No sessions recorded yet.",
        ],
    );
    // The list: the pseudonym or "Rider without a name", the day, the mass, the needs.
    api_rider(&app, json!({"mass_kg": 38.5})).await;
    html(
        &page(&app, &s, "/riders").await,
        200,
        &[
            "R. K.",
            "Rider without a name",
            "38.5 kg",
            "No particular needs",
            "Gentle movement; Peak back force for this rider at most 600 N",
            &today_words(),
        ],
    );
    html(
        &page(&app, &s, "/riders?q=zz").await,
        200,
        &["No rider's name contains “zz”."],
    );
}

#[tokio::test]
async fn a_wrong_rider_form_shows_each_problem_beside_its_field_and_stores_nothing() {
    let app = TestApp::new().await;
    let s = app.login_cookie(Role::Editor).await;
    let a = post(
        &app,
        &s,
        "/riders",
        &[
            ("csrf_token", &s.csrf),
            ("name", &"x".repeat(61)),
            ("mass_kg", "300"),
            ("height_m", "tall"),
            ("max_load_ratio", "2"),
            ("intensity", "wild"),
        ],
    )
    .await;
    let text = html(
        &a,
        422,
        &[
            "Is 61 characters long, more than the 60 allowed",
            "tall",
            "is not a number",
            "Choose gentle, moderate, strong or any",
        ],
    );
    assert!(text.matches("class=\"error\"").count() >= 4, "{text}");
    assert!(
        text.contains(&format!("value=\"{}\"", "x".repeat(61))),
        "the values are kept"
    );
    assert_eq!(rider_rows(&app).await, [0, 0, 0]);
    let a = post(
        &app,
        &s,
        "/riders",
        &[("csrf_token", &s.csrf), ("mass_kg", "")],
    )
    .await;
    html(&a, 422, &["Give the rider&#39;s mass in kg"]);
    let a = post(
        &app,
        &s,
        "/riders",
        &[
            ("csrf_token", &s.csrf),
            ("mass_kg", "251"),
            ("peak_force_n_min", "700"),
            ("peak_force_n_max", "600"),
        ],
    )
    .await;
    html(&a, 422, &["swap them"]);
    assert_eq!(rider_rows(&app).await, [0, 0, 0]);
}

#[tokio::test]
async fn editing_a_rider_shows_their_values_and_replaces_them() {
    let app = TestApp::new().await;
    let s = app.login_cookie(Role::Editor).await;
    let id = api_rider(&app, json!({"name": "Lou", "mass_kg": 40, "height_m": 1.3, "needs": {"intensity": "strong", "breeds": ["Arabian", "Haflinger"]}})).await;
    let uri = format!("/riders/{id}/edit");
    let form = html(
        &page(&app, &s, &uri).await,
        200,
        &[
            "Edit Lou",
            r#"value="Lou""#,
            r#"value="40""#,
            r#"value="Arabian, Haflinger""#,
        ],
    );
    assert!(
        form.contains(r#"<option value="strong" selected>"#),
        "{form}"
    );
    let a = post(
        &app,
        &s,
        &uri,
        &[
            ("csrf_token", &s.csrf),
            ("name", ""),
            ("mass_kg", "41.5"),
            ("height_m", ""),
            ("require_sound", "on"),
        ],
    )
    .await;
    assert_eq!(location(&a), format!("/riders/{id}"));
    let r = app.get(&format!("/api/v1/riders/{id}")).await.json();
    assert_eq!(
        (
            r["name"].clone(),
            r["mass_kg"].as_f64(),
            r["height_m"].clone()
        ),
        (Value::Null, Some(41.5), Value::Null)
    );
    assert_eq!(
        r["needs"],
        json!({"require_sound": true, "exclude_demo": false})
    );
    // A bad edit changes nothing.
    let before = app.get(&format!("/api/v1/riders/{id}")).await.json();
    let a = post(&app, &s, &uri, &[("csrf_token", &s.csrf), ("mass_kg", "0")]).await;
    html(&a, 422, &["Edit Rider without a name"]);
    assert_eq!(
        app.get(&format!("/api/v1/riders/{id}")).await.json(),
        before
    );
    html(
        &page(&app, &s, &format!("/riders/{}", uuid::Uuid::now_v7())).await,
        404,
        &["There is no rider at this address"],
    );
    html(
        &page(&app, &s, "/riders/not-an-id/edit").await,
        404,
        &["There is no rider"],
    );
}

#[tokio::test]
async fn a_session_recorded_through_the_form_is_listed_in_words() {
    let app = TestApp::new().await;
    let s = app.login_cookie(Role::Editor).await;
    let horse = app.horse("Bella", "Quarter Horse", 500.0).await;
    app.horse("Apollo", "Arabian", 420.0).await;
    let id = api_rider(&app, json!({"name": "R. K.", "mass_kg": 45})).await;
    let uri = format!("/riders/{id}");
    let text = html(
        &page(&app, &s, &uri).await,
        200,
        &[
            "Record a session",
            "Choose the horse",
            "5: went very well",
            "1: went badly",
        ],
    );
    let (apollo, bella) = (
        text.find(">Apollo<").expect("Apollo"),
        text.find(">Bella<").expect("Bella"),
    );
    assert!(apollo < bella, "the horses by name");
    let a = post(
        &app,
        &s,
        &format!("{uri}/sessions"),
        &[
            ("csrf_token", &s.csrf),
            ("horse_id", &horse),
            ("date", "2026-01-05"),
            ("minutes", "30"),
            ("outcome", "4"),
            ("note", "settled after five minutes"),
        ],
    )
    .await;
    assert_eq!(location(&a), format!("{uri}#sessions"));
    assert_eq!(rider_rows(&app).await, [1, 0, 1]);
    let text = html(
        &page(&app, &s, &uri).await,
        200,
        &[
            "5 Jan 2026",
            "4: went well",
            "settled after five minutes",
            &format!("href=\"/horses/{horse}\""),
            &format!("href=\"/api/v1/riders/{id}/sessions.csv\""),
            "href=\"/help#outcome\"",
        ],
    );
    assert!(text.contains(">30<"), "the minutes");
    // Wrong: no horse, minutes in words, no outcome, a day that is not one.
    let a = post(
        &app,
        &s,
        &format!("{uri}/sessions"),
        &[
            ("csrf_token", &s.csrf),
            ("horse_id", ""),
            ("date", "2026-02-30"),
            ("minutes", "half an hour"),
            ("outcome", ""),
            ("note", "kept"),
        ],
    )
    .await;
    html(
        &a,
        422,
        &[
            "Choose the horse the rider rode",
            "is not a whole number",
            "Choose how the session went",
            "is not a date in the calendar",
            ">kept</textarea>",
        ],
    );
    assert_eq!(rider_rows(&app).await, [1, 0, 1]);
}

#[tokio::test]
async fn finding_horses_for_a_rider_shows_the_match_and_saving_keeps_it_as_it_was() {
    let app = TestApp::demo().await;
    let s = app.login_cookie(Role::Editor).await;
    let id = api_rider(
        &app,
        json!({"name": "R. K.", "mass_kg": 45, "needs": {"intensity": "gentle"}}),
    )
    .await;
    let direct = app
        .post_json(
            "/api/v1/matches",
            &json!({"rider": {"mass_kg": 45}, "needs": {"intensity": "gentle"}}),
        )
        .await
        .json();
    let best = direct["items"][0]["horse"]["name"]
        .as_str()
        .expect("a best horse")
        .to_string();
    let text = html(
        &page(&app, &s, &format!("/riders/{id}/match")).await,
        200,
        &[
            "Horses for R. K.",
            "For a rider of 45 kg",
            "Gentle movement",
            "Save this match",
            &format!("Ranked horses ({})", direct["ranked_total"]),
            &best,
            "Excluded horses",
        ],
    );
    assert!(text.contains(&s.csrf));
    assert_eq!(rider_rows(&app).await, [1, 0, 0], "looking saves nothing");
    let a = post(
        &app,
        &s,
        &format!("/riders/{id}/matches"),
        &[("csrf_token", &s.csrf)],
    )
    .await;
    let to = location(&a);
    assert!(to.starts_with(&format!("/riders/{id}/matches/")), "{to}");
    assert_eq!(rider_rows(&app).await, [1, 1, 0]);
    let saved = html(
        &page(&app, &s, &to).await,
        200,
        &[
            "Saved match for R. K.",
            "Saved on ",
            horseback::model::MODEL_VERSION,
            "ranking.csv",
            &best,
        ],
    );
    assert!(!saved.contains("Save this match"));
    // The horses change; the saved match still shows the best horse of then.
    let best_id = direct["items"][0]["horse"]["id"].as_str().expect("id");
    assert_eq!(
        app.delete(&format!("/api/v1/horses/{best_id}"))
            .await
            .status,
        204
    );
    app.run_jobs().await;
    html(&page(&app, &s, &to).await, 200, &[&best]);
    html(
        &page(&app, &s, &format!("/riders/{id}")).await,
        200,
        &[
            "passed the rules; best: ",
            &best,
            horseback::model::MODEL_VERSION,
        ],
    );
    // Another rider's saved match is not this rider's.
    let other = api_rider(&app, json!({"mass_kg": 30})).await;
    let mid = to.rsplit('/').next().expect("id");
    html(
        &page(&app, &s, &format!("/riders/{other}/matches/{mid}")).await,
        404,
        &["There is no saved match"],
    );
}

#[tokio::test]
async fn needs_that_cannot_be_matched_now_are_said_and_nothing_is_saved() {
    let app = TestApp::new().await;
    let s = app.login_cookie(Role::Editor).await;
    let id = api_rider(
        &app,
        json!({"mass_kg": 45, "needs": {"intensity": "gentle"}}),
    )
    .await;
    html(
        &page(&app, &s, &format!("/riders/{id}/match")).await,
        422,
        &[
            "No match can be made with these needs now",
            "Change the rider's needs",
        ],
    );
    let a = post(
        &app,
        &s,
        &format!("/riders/{id}/matches"),
        &[("csrf_token", &s.csrf)],
    )
    .await;
    html(&a, 422, &["No match can be made"]);
    assert_eq!(rider_rows(&app).await, [1, 0, 0]);
}

#[tokio::test]
async fn only_an_admin_deletes_a_rider_after_saying_what_goes_with_them() {
    let app = TestApp::new().await;
    let horse = app.horse("Bella", "Quarter Horse", 500.0).await;
    let id = api_rider(&app, json!({"name": "Gone", "mass_kg": 45})).await;
    let s = json!({"horse_id": horse, "date": "2026-01-05", "minutes": 30, "outcome": 3});
    assert_eq!(
        app.post_json(&format!("/api/v1/riders/{id}/sessions"), &s)
            .await
            .status,
        201
    );
    assert_eq!(
        app.post_json(
            &format!("/api/v1/riders/{id}/matches?save=true"),
            &json!({})
        )
        .await
        .status,
        201
    );
    let editor = app.login_cookie(Role::Editor).await;
    let text = html(
        &page(&app, &editor, &format!("/riders/{id}")).await,
        200,
        &["Gone"],
    );
    assert!(!text.contains("/delete"), "no delete for an editor");
    html(
        &page(&app, &editor, &format!("/riders/{id}/delete")).await,
        403,
        &["Only an admin may delete a rider"],
    );
    let a = post(
        &app,
        &editor,
        &format!("/riders/{id}/delete"),
        &[("csrf_token", &editor.csrf)],
    )
    .await;
    html(&a, 403, &["needs the admin role"]);
    assert_eq!(rider_rows(&app).await, [1, 1, 1]);
    let admin = app.login_cookie(Role::Admin).await;
    html(
        &page(&app, &admin, &format!("/riders/{id}")).await,
        200,
        &[&format!("href=\"/riders/{id}/delete\"")],
    );
    html(
        &page(&app, &admin, &format!("/riders/{id}/delete")).await,
        200,
        &[
            "Delete Gone?",
            "their 1 recorded session and their 1 saved match",
            "cannot be undone",
        ],
    );
    let a = post(
        &app,
        &admin,
        &format!("/riders/{id}/delete"),
        &[("csrf_token", &admin.csrf)],
    )
    .await;
    assert_eq!(location(&a), "/riders");
    assert_eq!(rider_rows(&app).await, [0, 0, 0]);
    assert_eq!(app.count("horses").await, 1);
}

#[tokio::test]
async fn a_viewer_gets_the_refusal_page_on_every_rider_page() {
    let app = TestApp::new().await;
    let id = api_rider(&app, json!({"name": "R. K.", "mass_kg": 45})).await;
    let m = app
        .post_json(
            &format!("/api/v1/riders/{id}/matches?save=true"),
            &json!({}),
        )
        .await
        .json();
    let mid = m["id"].as_str().expect("id");
    let v = app.login_cookie(Role::Viewer).await;
    for uri in [
        "/riders".to_string(),
        "/riders/new".to_string(),
        format!("/riders/{id}"),
        format!("/riders/{id}/edit"),
        format!("/riders/{id}/match"),
        format!("/riders/{id}/matches/{mid}"),
        format!("/riders/{id}/delete"),
    ] {
        let text = html(
            &page(&app, &v, &uri).await,
            403,
            &["Not allowed", "needs the editor role"],
        );
        assert!(!text.contains("R. K."), "{uri} shows the rider");
    }
    for uri in [
        "/riders".to_string(),
        format!("/riders/{id}/edit"),
        format!("/riders/{id}/sessions"),
        format!("/riders/{id}/matches"),
    ] {
        html(
            &post(
                &app,
                &v,
                &uri,
                &[("csrf_token", &v.csrf), ("mass_kg", "50")],
            )
            .await,
            403,
            &["needs the editor role"],
        );
    }
    assert_eq!(rider_rows(&app).await, [1, 1, 0]);
    // The main navigation offers the riders to everyone.
    html(
        &page(&app, &v, "/horses").await,
        200,
        &[r#"<a href="/riders""#],
    );
}

#[tokio::test]
async fn every_rider_form_checks_its_csrf_token_before_it_changes_anything() {
    let app = TestApp::new().await;
    let horse = app.horse("Bella", "Quarter Horse", 500.0).await;
    let id = api_rider(&app, json!({"name": "R. K.", "mass_kg": 45})).await;
    let admin = app.login_cookie(Role::Admin).await;
    let before = (
        rider_rows(&app).await,
        app.get(&format!("/api/v1/riders/{id}")).await.text(),
    );
    let session = [
        ("horse_id", horse.as_str()),
        ("date", "2026-01-05"),
        ("minutes", "30"),
        ("outcome", "4"),
    ];
    let zeros = "0".repeat(64);
    for (uri, fields) in [
        ("/riders".to_string(), vec![("mass_kg", "50")]),
        (format!("/riders/{id}/edit"), vec![("mass_kg", "50")]),
        (format!("/riders/{id}/sessions"), session.to_vec()),
        (format!("/riders/{id}/matches"), vec![]),
        (format!("/riders/{id}/delete"), vec![]),
    ] {
        for token in [None, Some(""), Some(zeros.as_str())] {
            let mut pairs = fields.clone();
            if let Some(t) = token {
                pairs.push(("csrf_token", t));
            }
            let a = post(&app, &admin, &uri, &pairs).await;
            assert_eq!(a.status, 403, "{uri} with {token:?}: {}", a.text());
            let now = (
                rider_rows(&app).await,
                app.get(&format!("/api/v1/riders/{id}")).await.text(),
            );
            assert_eq!(now, before, "{uri} with {token:?}");
        }
    }
    // With the token each works.
    let mut pairs = session.to_vec();
    pairs.push(("csrf_token", &admin.csrf));
    assert_eq!(
        post(&app, &admin, &format!("/riders/{id}/sessions"), &pairs)
            .await
            .status,
        303
    );
    assert_eq!(rider_rows(&app).await, [1, 0, 1]);
}
