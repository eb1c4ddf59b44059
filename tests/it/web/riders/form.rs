//! `/riders`, `/riders/new` and `/riders/{id}/edit`: a rider added through the form keeps
//! the needs as typed and is listed; a wrong form shows each problem beside its field and
//! stores nothing; an edit shows the rider's values and replaces them.

use horseback::auth::Role;
use serde_json::{json, Value};

use super::{api_rider, html, location, page, post, rider_rows};
use crate::api_helpers::TestApp;

/// Today as the pages write a day: "16 Dec 2026".
fn today_words() -> String {
    let d = time::OffsetDateTime::now_utc().date();
    let month = [
        "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
    ][u8::from(d.month()) as usize - 1];
    format!("{} {month} {}", d.day(), d.year())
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
            "Gentle: peak under 19 % above the weight",
            "Only horses known to be sound",
            "From 8 to 250 kg, usually 12 to 150 kg",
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
        .and_then(|rest| rest.strip_suffix("?saved=rider-added"))
        .expect("the rider's page, confirming")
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
            "The rider is saved.",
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
            ("max_load_pct", "200"),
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
            "Must be more than 0 % and at most 100 % of the horse&#39;s mass, is 200 %",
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
    assert_eq!(location(&a), format!("/riders/{id}?saved=rider-changed"));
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
