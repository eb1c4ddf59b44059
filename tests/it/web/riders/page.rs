//! `/riders/{id}`, `/riders/{id}/sessions` and `/riders/{id}/delete`: a session recorded
//! through the rider's page is listed in words; only an admin deletes a rider, after the
//! page says what goes with them.

use horseback::auth::Role;
use serde_json::json;

use super::{api_rider, html, location, page, post, rider_rows};
use crate::api_helpers::TestApp;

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
    let today = horseback::domain::dates::iso(time::OffsetDateTime::now_utc().date());
    assert!(
        text.contains(&format!(
            r#"<input type="date" id="date" name="date" value="{today}" required"#
        )),
        "a date picker holding today: {text}"
    );
    assert!(
        text.contains("day.month.year (23.12.2026) or year-month-day (2026-12-23)"),
        "the typed forms"
    );
    let a = post(
        &app,
        &s,
        &format!("{uri}/sessions"),
        &[
            ("csrf_token", &s.csrf),
            ("horse_id", &horse),
            ("date", "05.01.2026"),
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
            ("date", "30.02.2026"),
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
            "February 2026 has no day 30",
            r#"name="date" value="30.02.2026""#,
            ">kept</textarea>",
        ],
    );
    assert_eq!(rider_rows(&app).await, [1, 0, 1]);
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
