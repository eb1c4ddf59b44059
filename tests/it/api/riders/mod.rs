//! `/api/v1/riders` and the routes under it: riders, their saved matches and sessions, the
//! CSV downloads, bad input (a clear 4xx naming the field, nothing stored), the erasure
//! that deleting a rider is, and who may call each operation. The helpers here serve the
//! three files.

mod matches;
mod rider;
mod sessions;

use serde_json::{json, Value};

use crate::api_helpers::{Answer, TestApp};

/// An example rider: R. K., 45 kg, 1.42 m, who needs gentle input.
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
