//! `/api/v1/riders/{id}/matches`, `/matches/{match_id}` and its CSV: a rider's match is the
//! match of their mass, height and needs; a saved one reads back as it was answered, also
//! past a later change of the bounds; the download has a row per ranked horse.

use serde_json::json;

use super::{csv_rows, fields, rider, rider_rows, rk};
use crate::api_helpers::{assert_documented, TestApp};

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
async fn an_intensity_needs_no_herd_and_a_match_of_an_empty_herd_is_saved_as_answered() {
    // The words' thresholds are fixed (docs/model.md#intensity), so a gentle rider can be
    // matched before any horse is there: nothing ranks, and the saved match says so.
    let app = TestApp::new().await;
    let id = rider(&app, &rk()).await;
    let saved = app
        .post_json(
            &format!("/api/v1/riders/{id}/matches?save=true"),
            &json!({}),
        )
        .await;
    assert_eq!(saved.status, 201, "{}", saved.text());
    let a = &saved.json()["answer"];
    assert_eq!(a["items"], json!([]), "{a}");
    assert_eq!(
        a["intensity"]["dynamic_load_factor"],
        json!({"max": 1.19}),
        "{a}"
    );
    assert_eq!(rider_rows(&app).await, [1, 1, 0]);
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

/// `excluded_limit` is capped at 500; a match saved with a larger one (stored as it was,
/// before the cap) still reads on the API, the page and the download.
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
    let saved = horseback::db::saved_matches::insert(
        &app.state.db,
        &id.parse().expect("a rider id"),
        request,
        &answer,
        "2",
    )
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
    assert!(
        page.text().contains("Left out by the rules ("),
        "{}",
        page.text()
    );
    let csv = app.get(&format!("{location}/ranking.csv")).await;
    assert_eq!(csv.status, 200, "{}", csv.text());
}
