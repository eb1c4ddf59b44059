//! The demo set: loaded into an empty database only, marked as demo data, its trials
//! uploaded through the API's path and processed by the jobs.

use crate::api_helpers::TestApp;

#[tokio::test]
async fn an_empty_database_gets_the_demo_horses_with_trials_on_both_sides_and_fits() {
    let app = TestApp::new().await;
    let loaded = horseback::server::load_demo(&app.state)
        .await
        .expect("load the demo");
    let expected = horseback::model::reference::THESIS_HORSES.len();
    assert_eq!(loaded, expected);
    assert_eq!(app.run_jobs().await as i64, app.count("trials").await);

    let horses = app.get("/api/v1/horses").await.json();
    let items = horses["items"].as_array().expect("items");
    assert_eq!(items.len(), expected);
    for h in items {
        assert_eq!(h["demo"], true, "{h}");
        let id = h["id"].as_str().expect("id");
        let trials = app.get(&format!("/api/v1/horses/{id}/trials")).await.json();
        let trials = trials["items"].as_array().expect("trials");
        let sides: std::collections::BTreeSet<&str> =
            trials.iter().filter_map(|t| t["side"].as_str()).collect();
        assert!(
            sides.contains("left") && sides.contains("right"),
            "{}: {sides:?}",
            h["name"]
        );
        assert!(
            trials.iter().all(|t| t["status"] == "done"),
            "{}: {trials:?}",
            h["name"]
        );
        assert!(
            trials.iter().any(|t| t["fit_r"].is_number()),
            "{}: no fitted trial",
            h["name"]
        );
    }
    // Loaded once: a database with horses gets nothing more.
    assert_eq!(
        horseback::server::load_demo(&app.state)
            .await
            .expect("again"),
        0
    );
    assert_eq!(app.count("horses").await as usize, expected);
}

#[tokio::test]
async fn a_database_with_a_horse_of_its_own_gets_no_demo() {
    let app = TestApp::new().await;
    app.horse("Mine", "Arabian", 420.0).await;
    assert_eq!(
        horseback::server::load_demo(&app.state)
            .await
            .expect("load"),
        0
    );
    assert_eq!(app.count("horses").await, 1);
    assert_eq!(app.count("trials").await, 0);
}
