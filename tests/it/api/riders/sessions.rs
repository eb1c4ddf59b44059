//! `/api/v1/riders/{id}/sessions` and `sessions.csv`: sessions recorded, listed and refused
//! when wrong; the download has a row per session and neutralises formulas.

use serde_json::json;

use super::{csv_rows, fields, rider, rk, session};
use crate::api_helpers::{assert_documented, TestApp};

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
        (json!({"date": "2026-12-2323.12.2026"}), "date"),
        (json!({"date": "31.02.2026"}), "date"),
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
async fn a_session_date_is_taken_as_year_month_day_or_day_month_year_and_stored_iso() {
    let app = TestApp::new().await;
    let horse = app.horse("Bella", "Quarter Horse", 500.0).await;
    let id = rider(&app, &rk()).await;
    for (typed, stored) in [
        ("23.12.2025", "2025-12-23"),
        ("5.1.2026", "2026-01-05"),
        (" 2026-01-07 ", "2026-01-07"),
    ] {
        let body = json!({"horse_id": horse, "date": typed, "minutes": 30, "outcome": 4});
        let a = session(&app, &id, &body).await;
        assert_eq!(a.status, 201, "{typed}: {}", a.text());
        assert_eq!(a.json()["date"], stored, "{typed}");
    }
    let listed: Vec<_> = app
        .get(&format!("/api/v1/riders/{id}/sessions"))
        .await
        .json()["items"]
        .as_array()
        .expect("items")
        .iter()
        .map(|s| s["date"].as_str().expect("date").to_string())
        .collect();
    assert_eq!(
        listed,
        ["2025-12-23", "2026-01-05", "2026-01-07"],
        "in recorded order"
    );

    let glued =
        json!({"horse_id": horse, "date": "2026-12-2323.12.2026", "minutes": 30, "outcome": 4});
    let p = session(&app, &id, &glued).await.problem(422);
    assert_eq!(fields(&p), ["date"], "{p}");
    let message = p["errors"][0]["message"].as_str().expect("message");
    for part in [
        "2026-12-2323.12.2026",
        "YYYY-MM-DD",
        "DD.MM.YYYY",
        "2026-12-23",
        "23.12.2026",
    ] {
        assert!(message.contains(part), "{part}: {message}");
    }
    assert_eq!(app.count("rider_sessions").await, 3);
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
