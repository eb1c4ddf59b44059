//! `/api/v1/riders` and `/api/v1/riders/{id}`: a rider created, found, listed, changed and
//! deleted (erasing their sessions and saved matches, nothing else), bad riders refused
//! naming the field, and who may call each rider operation.

use axum::body::Body;
use axum::http::{header, Method, Request};
use horseback::auth::Role;
use serde_json::{json, Value};

use super::{fields, rider, rider_rows, rk, session};
use crate::api_helpers::{assert_documented, openapi_json, Answer, TestApp};

#[tokio::test]
async fn a_rider_is_created_found_listed_changed_and_documented() {
    let app = TestApp::new().await;
    let a = app.post_json("/api/v1/riders", &rk()).await;
    assert_eq!(a.status, 201, "{}", a.text());
    let r = a.json();
    assert_documented("POST", "/api/v1/riders", 201, &r);
    let id = r["id"].as_str().expect("id");
    assert_eq!(
        a.header("location"),
        Some(format!("/api/v1/riders/{id}").as_str())
    );
    assert_eq!(r["name"], "R. K.");
    assert_eq!(
        (r["mass_kg"].as_f64(), r["height_m"].as_f64()),
        (Some(45.0), Some(1.42))
    );
    assert_eq!(r["needs"], json!({"intensity": "gentle"}));
    let found = app.get(&format!("/api/v1/riders/{id}")).await;
    assert_eq!(found.status, 200);
    assert_documented("GET", "/api/v1/riders/{id}", 200, &found.json());
    assert_eq!(found.json(), r);

    // A rider needs no name; the list pages oldest first and filters by name.
    let anon = rider(&app, &json!({"mass_kg": 30})).await;
    let lou = rider(&app, &json!({"name": "Lou", "mass_kg": 38})).await;
    let first = app.get("/api/v1/riders?limit=2").await;
    assert_eq!(first.status, 200);
    let page = first.json();
    assert_documented("GET", "/api/v1/riders", 200, &page);
    let ids: Vec<&str> = page["items"]
        .as_array()
        .expect("items")
        .iter()
        .filter_map(|r| r["id"].as_str())
        .collect();
    assert_eq!(ids, [id, anon.as_str()]);
    assert!(page["items"][1]["name"].is_null());
    let next = page["next"].as_str().expect("a next page");
    let rest = app
        .get(&format!("/api/v1/riders?limit=2&after={next}"))
        .await
        .json();
    assert_eq!(rest["items"][0]["id"], lou.as_str());
    assert!(rest["next"].is_null());
    let q = app.get("/api/v1/riders?q=LOU").await.json();
    assert_eq!(q["items"].as_array().map(Vec::len), Some(1));

    // PATCH changes what it names; null clears the name and the height; needs are
    // replaced as a whole.
    let a = app
        .patch_json(
            &format!("/api/v1/riders/{id}"),
            &json!({"mass_kg": 46.5, "name": null, "height_m": null, "needs": {"exclude_demo": true}}),
        )
        .await;
    assert_eq!(a.status, 200, "{}", a.text());
    assert_documented("PATCH", "/api/v1/riders/{id}", 200, &a.json());
    let u = a.json();
    assert_eq!(
        (
            u["mass_kg"].as_f64(),
            u["name"].clone(),
            u["height_m"].clone()
        ),
        (Some(46.5), Value::Null, Value::Null)
    );
    assert_eq!(u["needs"], json!({"exclude_demo": true}));
}

#[tokio::test]
async fn a_bad_rider_is_a_4xx_naming_the_field_and_nothing_is_stored() {
    let app = TestApp::new().await;
    for (body, field) in [
        (json!({"mass_kg": 0}), "mass_kg"),
        (json!({"mass_kg": 250.5}), "mass_kg"),
        (json!({"name": "R. K."}), "mass_kg"),
        (json!({"mass_kg": 45, "height_m": 2.6}), "height_m"),
        (json!({"mass_kg": 45, "name": "x".repeat(61)}), "name"),
        (json!({"mass_kg": 45, "name": "R.\nK."}), "name"),
        (
            json!({"mass_kg": 45, "diagnosis": "none of your business"}),
            "diagnosis",
        ),
        (
            json!({"mass_kg": 45, "needs": {"max_load_ratio": 2}}),
            "needs.max_load_ratio",
        ),
        (
            json!({"mass_kg": 45, "needs": {"intensity": "wild"}}),
            "needs.intensity",
        ),
        (
            json!({"mass_kg": 45, "needs": {"peak_force_n": {"min": 700, "max": 600}}}),
            "needs.peak_force_n.min",
        ),
    ] {
        let a = app.post_json("/api/v1/riders", &body).await;
        let p = a.problem(422);
        assert!(fields(&p).iter().any(|f| f == field), "{body}: {p}");
        assert_eq!(rider_rows(&app).await, [0, 0, 0], "{body}");
    }
    let a = app
        .body(
            Method::POST,
            "/api/v1/riders",
            "application/json",
            b"{\"mass_kg\": ".to_vec(),
        )
        .await;
    a.problem(400);
    let a = app
        .body(
            Method::POST,
            "/api/v1/riders",
            "text/plain",
            b"mass=45".to_vec(),
        )
        .await;
    a.problem(415);
    for uri in [
        "/api/v1/riders?limit=0",
        "/api/v1/riders?limit=501",
        "/api/v1/riders?after=x",
        "/api/v1/riders?limt=5",
    ] {
        app.get(uri).await.problem(422);
    }
    // A patch that breaks a bound or clears the mass changes nothing.
    let id = rider(&app, &rk()).await;
    let before = app.get(&format!("/api/v1/riders/{id}")).await.json();
    for (body, field) in [
        (json!({"mass_kg": null}), "mass_kg"),
        (json!({"mass_kg": -1, "name": "New name"}), "mass_kg"),
        (json!({"needs": {"breeds": []}}), "needs.breeds"),
    ] {
        let p = app
            .patch_json(&format!("/api/v1/riders/{id}"), &body)
            .await
            .problem(422);
        assert!(fields(&p).iter().any(|f| f == field), "{body}: {p}");
        assert_eq!(
            app.get(&format!("/api/v1/riders/{id}")).await.json(),
            before,
            "{body}"
        );
    }
    // Ids: not a UUID, or nobody's, is a 404.
    let nobody = uuid::Uuid::now_v7();
    for uri in [
        "/api/v1/riders/not-an-id".to_string(),
        format!("/api/v1/riders/{nobody}"),
        format!("/api/v1/riders/{nobody}/sessions"),
        format!("/api/v1/riders/{nobody}/sessions.csv"),
        format!("/api/v1/riders/{nobody}/matches"),
        format!("/api/v1/riders/{id}/matches/{nobody}"),
        format!("/api/v1/riders/{id}/matches/{nobody}/ranking.csv"),
    ] {
        app.get(&uri).await.problem(404);
    }
    app.patch_json(&format!("/api/v1/riders/{nobody}"), &json!({"mass_kg": 40}))
        .await
        .problem(404);
    app.post_json(&format!("/api/v1/riders/{nobody}/matches"), &json!({}))
        .await
        .problem(404);
    app.delete(&format!("/api/v1/riders/{nobody}"))
        .await
        .problem(404);
    assert_eq!(rider_rows(&app).await, [1, 0, 0]);
}

#[tokio::test]
async fn deleting_a_rider_erases_their_sessions_and_saved_matches_only() {
    let app = TestApp::demo().await;
    let horse = app.horse("Bella", "Quarter Horse", 500.0).await;
    let gone = rider(&app, &json!({"mass_kg": 40, "name": "Gone"})).await;
    let kept = rider(&app, &json!({"mass_kg": 50, "name": "Kept"})).await;
    for r in [&gone, &kept] {
        let s = json!({"horse_id": horse, "date": "2026-01-05", "minutes": 30, "outcome": 3});
        assert_eq!(session(&app, r, &s).await.status, 201);
        let m = app
            .post_json(&format!("/api/v1/riders/{r}/matches?save=true"), &json!({}))
            .await;
        assert_eq!(m.status, 201, "{}", m.text());
    }
    assert_eq!(
        session(
            &app,
            &gone,
            &json!({"horse_id": horse, "date": "2026-01-06", "minutes": 20, "outcome": 5})
        )
        .await
        .status,
        201
    );
    let horses = app.count("horses").await;
    assert_eq!(rider_rows(&app).await, [2, 2, 3]);
    assert_eq!(
        app.delete(&format!("/api/v1/riders/{gone}")).await.status,
        204
    );
    assert_eq!(rider_rows(&app).await, [1, 1, 1]);
    app.get(&format!("/api/v1/riders/{gone}"))
        .await
        .problem(404);
    app.get(&format!("/api/v1/riders/{gone}/sessions"))
        .await
        .problem(404);
    assert_eq!(
        app.get(&format!("/api/v1/riders/{kept}/sessions"))
            .await
            .json()["items"]
            .as_array()
            .map(Vec::len),
        Some(1)
    );
    assert_eq!(app.count("horses").await, horses, "the horses stay");
    let left: i64 = sqlx::query_scalar("SELECT count(*) FROM rider_sessions WHERE rider_id = $1")
        .bind(&gone)
        .fetch_one(&app.state.db)
        .await
        .expect("count");
    assert_eq!(left, 0);
}

/// A request to `uri` with `token` (and a JSON body for writes).
async fn call_as(app: &TestApp, method: &str, uri: &str, token: &str) -> Answer {
    let m: Method = method.to_ascii_uppercase().parse().expect("method");
    let mut req = Request::builder()
        .method(m.clone())
        .uri(uri)
        .header(header::AUTHORIZATION, format!("Bearer {token}"));
    let body = if m == Method::GET || m == Method::DELETE {
        Body::empty()
    } else {
        req = req.header(header::CONTENT_TYPE, "application/json");
        Body::from("{}")
    };
    app.send_raw(req.body(body).expect("request")).await
}

#[tokio::test]
async fn viewers_get_no_rider_data_editors_do_and_only_admins_delete() {
    let app = TestApp::new().await;
    let id = rider(&app, &json!({"mass_kg": 45})).await;
    let saved = app
        .post_json(
            &format!("/api/v1/riders/{id}/matches?save=true"),
            &json!({}),
        )
        .await;
    assert_eq!(saved.status, 201, "{}", saved.text());
    let m = saved.json()["id"].as_str().expect("id").to_string();
    let (viewer, editor) = (app.token(Role::Viewer).await, app.token(Role::Editor).await);
    let mut operations = 0;
    for (template, item) in openapi_json()["paths"].as_object().expect("paths") {
        if !template.starts_with("/api/v1/riders") {
            continue;
        }
        let uri = template.replace("{id}", &id).replace("{match_id}", &m);
        for method in item.as_object().expect("item").keys() {
            operations += 1;
            let before = rider_rows(&app).await;
            let need = if method == "delete" {
                "admin"
            } else {
                "editor"
            };
            let p = call_as(&app, method, &uri, &viewer).await.problem(403);
            assert!(
                p["detail"]
                    .as_str()
                    .is_some_and(|d| d.contains(&format!("needs the {need} role"))),
                "{method} {template}: {p}"
            );
            assert_eq!(rider_rows(&app).await, before, "{method} {template}");
            let a = call_as(&app, method, &uri, &editor).await;
            if method == "delete" {
                a.problem(403);
            } else {
                assert!(
                    ![401, 403].contains(&a.status.as_u16()) && a.status.as_u16() < 500,
                    "{method} {template} as editor: {} {}",
                    a.status,
                    a.text()
                );
            }
        }
    }
    assert_eq!(operations, 12, "every rider operation was walked");
    assert_eq!(
        app.delete(&format!("/api/v1/riders/{id}")).await.status,
        204,
        "an admin deletes"
    );
}
