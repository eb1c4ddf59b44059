//! `/api/v1/horses`: create, find, list with filters and pages, update, delete (cascading).

use serde_json::json;

use crate::api_helpers::{assert_documented, TestApp};

#[tokio::test]
async fn a_created_horse_is_found_with_its_normalised_breed_and_location() {
    let app = TestApp::new().await;
    let a = app
        .post_json(
            "/api/v1/horses",
            &json!({"name": " Bella ", "breed": "Quarter Horse", "mass_kg": 500, "height_m": 1.52, "age_years": 9, "sex": "mare"}),
        )
        .await;
    assert_eq!(a.status, 201, "{}", a.text());
    let h = a.json();
    assert_documented("POST", "/api/v1/horses", 201, &h);
    let id = h["id"].as_str().expect("id");
    assert_eq!(
        a.header("location"),
        Some(format!("/api/v1/horses/{id}").as_str())
    );
    assert_eq!(h["name"], "Bella");
    assert_eq!(h["breed_key"], "quarter_horse");
    assert_eq!(h["demo"], false);
    assert_eq!(h["summary"]["trials"]["total"], 0);
    assert!(h["summary"]["prediction"].is_null());

    let found = app.get(&format!("/api/v1/horses/{id}")).await;
    assert_eq!(found.status, 200);
    assert_documented("GET", "/api/v1/horses/{id}", 200, &found.json());
    assert_eq!(found.json()["mass_kg"], 500.0);
    assert_eq!(found.json()["height_m"], 1.52);
}

#[tokio::test]
async fn listing_pages_through_every_horse_once_in_creation_order() {
    let app = TestApp::new().await;
    let mut ids = Vec::new();
    for i in 0..5 {
        ids.push(
            app.horse(&format!("H{i}"), "Thoroughbred", 500.0 + i as f64)
                .await,
        );
    }
    let mut seen = Vec::new();
    let mut uri = "/api/v1/horses?limit=2".to_string();
    let mut pages = 0;
    loop {
        let a = app.get(&uri).await;
        assert_eq!(a.status, 200, "{}", a.text());
        let page = a.json();
        assert_documented("GET", "/api/v1/horses", 200, &page);
        pages += 1;
        let items = page["items"].as_array().expect("items");
        assert!(items.len() <= 2);
        seen.extend(
            items
                .iter()
                .map(|h| h["id"].as_str().expect("id").to_string()),
        );
        match page["next"].as_str() {
            Some(next) => uri = format!("/api/v1/horses?limit=2&after={next}"),
            None => break,
        }
        assert!(pages < 10, "pagination does not end");
    }
    assert_eq!(seen, ids);
    assert_eq!(pages, 3);
    let all = app.get("/api/v1/horses").await.json();
    assert_eq!(all["items"].as_array().map(Vec::len), Some(5));
    assert!(all["next"].is_null());
}

#[tokio::test]
async fn listing_filters_by_normalised_breed_and_by_text() {
    let app = TestApp::new().await;
    let qh = app.horse("Dusty Rose", "Quarter Horse", 480.0).await;
    app.horse("Blaze", "Thoroughbred", 520.0).await;
    let a = app.get("/api/v1/horses?breed=quarter%20HORSE").await.json();
    let ids: Vec<&str> = a["items"]
        .as_array()
        .expect("items")
        .iter()
        .map(|h| h["id"].as_str().expect("id"))
        .collect();
    assert_eq!(ids, vec![qh.as_str()]);
    let a = app.get("/api/v1/horses?q=ROSE").await.json();
    assert_eq!(a["items"].as_array().map(Vec::len), Some(1));
    assert_eq!(a["items"][0]["name"], "Dusty Rose");
    let a = app.get("/api/v1/horses?q=nobody").await.json();
    assert_eq!(a["items"].as_array().map(Vec::len), Some(0));
}

#[tokio::test]
async fn patch_changes_only_the_given_fields_and_null_clears_an_optional_one() {
    let app = TestApp::new().await;
    let a = app
        .post_json(
            "/api/v1/horses",
            &json!({"name": "Max", "breed": "Paso Fino", "mass_kg": 350, "notes": "calm"}),
        )
        .await;
    let id = a.json()["id"].as_str().expect("id").to_string();
    let a = app
        .patch_json(
            &format!("/api/v1/horses/{id}"),
            &json!({"mass_kg": 360, "notes": null, "breed": "Paso  Fino!"}),
        )
        .await;
    assert_eq!(a.status, 200, "{}", a.text());
    let h = a.json();
    assert_documented("PATCH", "/api/v1/horses/{id}", 200, &h);
    assert_eq!(h["mass_kg"], 360.0);
    assert!(h["notes"].is_null());
    assert_eq!(h["name"], "Max");
    assert_eq!(h["breed_key"], "paso_fino");
}

#[tokio::test]
async fn deleting_a_horse_deletes_its_trials_uploads_results_fits_and_jobs() {
    let app = TestApp::new().await;
    let id = app.horse("Gone", "Quarter Horse", 500.0).await;
    let csv = crate::api_helpers::synth_csv(3, "Quarter Horse", 500.0);
    let a = app
        .body(
            axum::http::Method::POST,
            &format!("/api/v1/horses/{id}/trials"),
            "text/csv",
            csv.into_bytes(),
        )
        .await;
    assert_eq!(a.status, 202, "{}", a.text());
    app.run_jobs().await;
    // Trial jobs only: the recompute jobs of the breed are not the horse's.
    let trial_jobs = "jobs WHERE trial_id IS NOT NULL";
    for table in [
        "trials",
        "trial_uploads",
        "trial_results",
        "fits",
        trial_jobs,
    ] {
        assert_eq!(app.count(table).await, 1, "{table} before the delete");
    }
    let a = app.delete(&format!("/api/v1/horses/{id}")).await;
    assert_eq!(a.status, 204);
    for table in [
        "horses",
        "trials",
        "trial_uploads",
        "trial_results",
        "fits",
        "jobs WHERE trial_id IS NOT NULL",
        "predictions",
    ] {
        assert_eq!(app.count(table).await, 0, "{table} after the delete");
    }
    app.get(&format!("/api/v1/horses/{id}")).await.problem(404);
    app.delete(&format!("/api/v1/horses/{id}"))
        .await
        .problem(404);
}
