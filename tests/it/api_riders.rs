//! `/api/v1/riders` (issue 13): riders, their saved matches and sessions, the CSV
//! downloads, bad input (a clear 4xx naming the field, nothing stored), the erasure that
//! deleting a rider is, and who may call each operation.

use axum::body::Body;
use axum::http::{header, Method, Request};
use horseback::auth::Role;
use serde_json::{json, Value};

use super::api_helpers::{assert_documented, openapi_json, Answer, TestApp};

/// The issue's example rider.
fn rk() -> Value {
    json!({"name": "R. K.", "mass_kg": 45, "height_m": 1.42, "needs": {"intensity": "gentle"}})
}

async fn rider(app: &TestApp, body: &Value) -> String {
    let a = app.post_json("/api/v1/riders", body).await;
    assert_eq!(a.status, 201, "{}", a.text());
    a.json()["id"].as_str().expect("id").to_string()
}

/// Rows of the three rider tables.
async fn rider_rows(app: &TestApp) -> [i64; 3] {
    [
        app.count("riders").await,
        app.count("saved_matches").await,
        app.count("rider_sessions").await,
    ]
}

fn fields(p: &Value) -> Vec<String> {
    p["errors"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|e| e["field"].as_str().map(str::to_string))
        .collect()
}

async fn session(app: &TestApp, rider: &str, body: &Value) -> Answer {
    app.post_json(&format!("/api/v1/riders/{rider}/sessions"), body)
        .await
}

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
async fn a_riders_match_is_the_match_of_their_mass_height_and_needs_and_a_saved_one_reads_back_as_answered(
) {
    let app = TestApp::demo().await;
    let id = rider(&app, &rk()).await;
    let uri = format!("/api/v1/riders/{id}/matches");
    // Unsaved: byte for byte what POST /matches answers for the same rider and needs.
    let ran = app.post_json(&uri, &json!({})).await;
    assert_eq!(ran.status, 200, "{}", ran.text());
    assert_documented("POST", "/api/v1/riders/{id}/matches", 200, &ran.json());
    let direct = app
        .post_json(
            "/api/v1/matches",
            &json!({"rider": {"mass_kg": 45, "height_m": 1.42}, "needs": {"intensity": "gentle"}}),
        )
        .await;
    assert_eq!(direct.status, 200);
    assert_eq!(ran.text(), direct.text());
    assert!(ran.json()["items"]
        .as_array()
        .is_some_and(|i| !i.is_empty()));
    assert_eq!(
        rider_rows(&app).await,
        [1, 0, 0],
        "nothing saved without save=true"
    );
    // save=maybe is refused and stores nothing.
    let p = app
        .post_json(&format!("{uri}?save=maybe"), &json!({}))
        .await
        .problem(422);
    assert_eq!(fields(&p), ["save"]);
    assert_eq!(rider_rows(&app).await, [1, 0, 0]);

    // Saved: 201, Location, the request as made from the rider, the answer as answered.
    let saved = app.post_json(&format!("{uri}?save=true"), &json!({})).await;
    assert_eq!(saved.status, 201, "{}", saved.text());
    let s = saved.json();
    assert_documented("POST", "/api/v1/riders/{id}/matches", 201, &s);
    let match_id = s["id"].as_str().expect("id").to_string();
    let location = format!("/api/v1/riders/{id}/matches/{match_id}");
    assert_eq!(saved.header("location"), Some(location.as_str()));
    assert_eq!(s["rider_id"], id.as_str());
    assert_eq!(s["model_version"], horseback::model::MODEL_VERSION);
    assert_eq!(
        s["request"],
        json!({"rider": {"mass_kg": 45.0, "height_m": 1.42}, "needs": {"intensity": "gentle"}})
    );
    assert_eq!(s["answer"], direct.json());
    let stored: String = sqlx::query_scalar("SELECT answer FROM saved_matches")
        .fetch_one(&app.state.db)
        .await
        .expect("the stored answer");
    assert_eq!(stored, direct.text(), "stored byte for byte as answered");

    // The horses change: the best horse goes, and the rider gets heavier. A new match
    // differs; the saved one reads back byte for byte as it was.
    let best = direct.json()["items"][0]["horse"]["id"]
        .as_str()
        .expect("best")
        .to_string();
    assert_eq!(
        app.delete(&format!("/api/v1/horses/{best}")).await.status,
        204
    );
    app.run_jobs().await;
    app.patch_json(&format!("/api/v1/riders/{id}"), &json!({"mass_kg": 52}))
        .await;
    let now = app.post_json(&uri, &json!({})).await;
    assert_ne!(now.text(), direct.text());
    let read = app.get(&location).await;
    assert_eq!(read.status, 200);
    assert_documented(
        "GET",
        "/api/v1/riders/{id}/matches/{match_id}",
        200,
        &read.json(),
    );
    assert_eq!(read.text(), saved.text());

    // The list: in brief, with the request, the number ranked and the best horse's name.
    app.post_json(&format!("{uri}?save=true"), &json!({})).await;
    let list = app.get(&format!("{uri}?limit=1")).await;
    assert_eq!(list.status, 200, "{}", list.text());
    let page = list.json();
    assert_documented("GET", "/api/v1/riders/{id}/matches", 200, &page);
    assert_eq!(page["items"][0]["id"], match_id.as_str());
    assert_eq!(
        page["items"][0]["ranked_total"],
        direct.json()["ranked_total"]
    );
    assert_eq!(
        page["items"][0]["best"],
        direct.json()["items"][0]["horse"]["name"]
    );
    assert_eq!(page["items"][0]["request"], s["request"]);
    assert!(page["items"][0].get("answer").is_none());
    let next = page["next"].as_str().expect("a second page");
    let rest = app.get(&format!("{uri}?limit=1&after={next}")).await.json();
    assert_eq!(rest["items"].as_array().map(Vec::len), Some(1));
    assert!(rest["next"].is_null());
    for bad in ["limit=0", "after=x", "save=true"] {
        app.get(&format!("{uri}?{bad}")).await.problem(422);
    }

    // Another rider's saved match is not found under this rider.
    let other = rider(&app, &json!({"mass_kg": 30})).await;
    app.get(&format!("/api/v1/riders/{other}/matches/{match_id}"))
        .await
        .problem(404);
}

#[tokio::test]
async fn an_intensity_with_too_few_horses_is_a_422_and_saves_nothing() {
    let app = TestApp::new().await;
    let id = rider(&app, &rk()).await;
    let p = app
        .post_json(
            &format!("/api/v1/riders/{id}/matches?save=true"),
            &json!({}),
        )
        .await
        .problem(422);
    assert_eq!(fields(&p), ["needs.intensity"], "{p}");
    assert_eq!(rider_rows(&app).await, [1, 0, 0]);
}

#[tokio::test]
async fn sessions_are_recorded_listed_and_refused_when_wrong() {
    let app = TestApp::new().await;
    let horse = app.horse("Bella", "Quarter Horse", 500.0).await;
    let id = rider(&app, &rk()).await;
    let body = json!({"horse_id": horse, "date": "2026-01-05", "minutes": 30, "outcome": 4, "note": " settled "});
    let a = session(&app, &id, &body).await;
    assert_eq!(a.status, 201, "{}", a.text());
    let s = a.json();
    assert_documented("POST", "/api/v1/riders/{id}/sessions", 201, &s);
    assert_eq!(
        (
            &s["horse_id"],
            &s["horse_name"],
            &s["date"],
            &s["minutes"],
            &s["outcome"],
            &s["note"]
        ),
        (
            &json!(horse),
            &json!("Bella"),
            &json!("2026-01-05"),
            &json!(30),
            &json!(4),
            &json!("settled")
        )
    );
    let second = session(
        &app,
        &id,
        &json!({"horse_id": horse, "date": "2026-01-12", "minutes": 45, "outcome": 2}),
    )
    .await;
    assert_eq!(second.status, 201);
    let list = app.get(&format!("/api/v1/riders/{id}/sessions")).await;
    assert_eq!(list.status, 200);
    assert_documented("GET", "/api/v1/riders/{id}/sessions", 200, &list.json());
    let items = list.json()["items"].as_array().expect("items").clone();
    assert_eq!(items.len(), 2);
    assert_eq!(items[0]["id"], s["id"]);
    assert!(items[1]["note"].is_null());
    let one = app
        .get(&format!("/api/v1/riders/{id}/sessions?limit=1"))
        .await
        .json();
    assert_eq!(one["next"], s["id"]);

    let nobody = uuid::Uuid::now_v7().to_string();
    let tomorrow_but_one =
        (time::OffsetDateTime::now_utc().date() + time::Duration::days(2)).to_string();
    for (change, field) in [
        (json!({"horse_id": nobody}), "horse_id"),
        (json!({"horse_id": "Bella"}), "horse_id"),
        (json!({"date": "2026-02-30"}), "date"),
        (json!({"date": "5.1.2026"}), "date"),
        (json!({"date": tomorrow_but_one}), "date"),
        (json!({"minutes": 0}), "minutes"),
        (json!({"minutes": 601}), "minutes"),
        (json!({"outcome": 0}), "outcome"),
        (json!({"outcome": 6}), "outcome"),
        (json!({"note": "x".repeat(501)}), "note"),
        (json!({"diagnosis": "x"}), "diagnosis"),
    ] {
        let mut b = body.clone();
        for (k, v) in change.as_object().expect("object") {
            b[k] = v.clone();
        }
        let p = session(&app, &id, &b).await.problem(422);
        assert!(fields(&p).iter().any(|f| f == field), "{change}: {p}");
        assert_eq!(app.count("rider_sessions").await, 2, "{change}");
    }
    session(&app, &nobody, &body).await.problem(404);
    assert_eq!(app.count("rider_sessions").await, 2);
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

/// A CSV's rows as cells (the simple quoting `csv_text` writes).
fn csv_rows(text: &str) -> Vec<Vec<String>> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(text.as_bytes());
    reader
        .records()
        .map(|r| r.expect("a CSV row").iter().map(str::to_string).collect())
        .collect()
}

#[tokio::test]
async fn the_sessions_download_has_a_row_per_session_and_escapes_formulas() {
    let app = TestApp::new().await;
    let horse = app.horse("+Evil, the horse", "Quarter Horse", 500.0).await;
    let id = rider(&app, &rk()).await;
    for (date, outcome, note) in [
        ("2026-01-05", 4, Some("=HYPERLINK(\"http://x\")")),
        ("2026-01-12", 1, None),
    ] {
        let mut b = json!({"horse_id": horse, "date": date, "minutes": 30, "outcome": outcome});
        if let Some(n) = note {
            b["note"] = json!(n);
        }
        assert_eq!(session(&app, &id, &b).await.status, 201);
    }
    let a = app.get(&format!("/api/v1/riders/{id}/sessions.csv")).await;
    assert_eq!(a.status, 200, "{}", a.text());
    assert_eq!(a.header("content-type"), Some("text/csv; charset=utf-8"));
    assert!(a
        .header("content-disposition")
        .is_some_and(|d| d.starts_with("attachment;")));
    let rows = csv_rows(&a.text());
    assert_eq!(
        rows[0],
        [
            "date",
            "horse_id",
            "horse_name",
            "minutes",
            "outcome",
            "outcome_in_words",
            "note",
            "recorded_at"
        ]
    );
    assert_eq!(rows.len(), 3, "a header and one row per session");
    assert_eq!(
        rows[1][..6],
        [
            "2026-01-05",
            horse.as_str(),
            "'+Evil, the horse",
            "30",
            "4",
            "went well"
        ]
    );
    assert_eq!(rows[1][6], "'=HYPERLINK(\"http://x\")");
    assert_eq!(rows[2][4..7], ["1", "went badly", ""]);
    for r in &rows[1..] {
        assert!(
            !r.iter().any(|c| c.starts_with(['=', '+', '-', '@'])),
            "{r:?}"
        );
    }
}

#[tokio::test]
async fn the_saved_match_download_has_a_row_per_ranked_horse_in_the_saved_order() {
    let app = TestApp::demo().await;
    // A horse of a demo breed, named like a formula: a breed template ranks it once the
    // soundness rule is off (it has no trials of its own).
    app.horse("@SUM(A1)", "Quarter Horse", 480.0).await;
    app.run_jobs().await;
    let id = rider(
        &app,
        &json!({"mass_kg": 45, "needs": {"require_sound": false}}),
    )
    .await;
    let saved = app
        .post_json(
            &format!("/api/v1/riders/{id}/matches?save=true"),
            &json!({}),
        )
        .await;
    assert_eq!(saved.status, 201, "{}", saved.text());
    let s = saved.json();
    let match_id = s["id"].as_str().expect("id");
    let a = app
        .get(&format!(
            "/api/v1/riders/{id}/matches/{match_id}/ranking.csv"
        ))
        .await;
    assert_eq!(a.status, 200, "{}", a.text());
    assert_eq!(a.header("content-type"), Some("text/csv; charset=utf-8"));
    let rows = csv_rows(&a.text());
    let header = &rows[0];
    assert_eq!(
        header[..6],
        ["rank", "horse_id", "horse_name", "breed", "demo", "score"]
    );
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let items = s["answer"]["items"].as_array().expect("items");
    assert_eq!(
        rows.len(),
        items.len() + 1,
        "a header and one row per ranked horse"
    );
    let mut formula = false;
    for (i, (row, item)) in rows[1..].iter().zip(items).enumerate() {
        assert_eq!(row[col("rank")], (i + 1).to_string());
        assert_eq!(
            row[col("horse_id")],
            item["horse"]["id"].as_str().expect("id")
        );
        let name = item["horse"]["name"].as_str().expect("name");
        if name.starts_with('@') {
            formula = true;
            assert_eq!(row[col("horse_name")], format!("'{name}"));
        } else {
            assert_eq!(row[col("horse_name")], name);
        }
        let score: f64 = row[col("score")].parse().expect("a number");
        assert!((score - item["score"].as_f64().expect("score")).abs() <= 5e-5);
        let peak: f64 = row[col("peak_force_n")].parse().expect("a number");
        assert!((peak - item["predicted"]["peak_force_n"].as_f64().expect("peak")).abs() <= 0.05);
        assert_eq!(
            row[col("headline")],
            item["headline"].as_str().expect("headline")
        );
        assert_eq!(
            row[col("meets_all_targets")],
            item["meets_all_targets"].to_string()
        );
        assert_eq!(row[col("source")], item["source"].as_str().expect("source"));
        assert_eq!(
            row[col("confidence")],
            item["confidence"].as_str().expect("confidence")
        );
    }
    assert!(formula, "the formula-named horse is ranked");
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

/// `excluded_limit` is capped at 500 since issue 16; a match saved with a larger one
/// before (stored as it was) still reads on the API, the page and the download.
#[tokio::test]
async fn a_match_saved_with_an_excluded_limit_above_todays_cap_still_reads() {
    let app = TestApp::demo().await;
    let id = rider(&app, &rk()).await;
    app.post_json(
        "/api/v1/matches",
        &json!({"rider": {"mass_kg": 100}, "excluded_limit": 501}),
    )
    .await
    .problem(422);
    let ran = app
        .post_json(
            "/api/v1/matches",
            &json!({"rider": {"mass_kg": 100}, "excluded_limit": 500}),
        )
        .await;
    assert_eq!(ran.status, 200, "{}", ran.text());
    let mut answer = ran.json();
    assert!(
        answer["excluded"]["total"].as_u64().unwrap_or(0) > 0,
        "{answer}"
    );
    answer["excluded"]["limit"] = json!(5000);
    let (request, answer) = (
        r#"{"rider": {"mass_kg": 100}, "excluded_limit": 5000}"#,
        answer.to_string(),
    );
    let saved = horseback::db::saved_matches::insert(&app.state.db, &id, request, &answer, "2")
        .await
        .expect("insert")
        .expect("the rider exists");
    let location = format!("/api/v1/riders/{id}/matches/{}", saved.id);
    let read = app.get(&location).await;
    assert_eq!(read.status, 200, "{}", read.text());
    assert_eq!(
        read.json()["answer"].to_string(),
        answer,
        "read back as stored"
    );
    assert_eq!(read.json()["request"]["excluded_limit"], 5000);
    let page = app.get(&format!("/riders/{id}/matches/{}", saved.id)).await;
    assert_eq!(page.status, 200, "{}", page.text());
    assert!(page.text().contains("Excluded horses ("), "{}", page.text());
    let csv = app.get(&format!("{location}/ranking.csv")).await;
    assert_eq!(csv.status, 200, "{}", csv.text());
}
