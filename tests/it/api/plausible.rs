//! The plausible ranges of every typed number (docs/plausible-input.md), through the API:
//! for each row of `domain::plausible::TABLE`, generated values below the hard range,
//! inside the usual range, unusual (with and without `confirm_unusual`) and above the
//! hard range, each sent to the bodies that take that number.

use horseback::domain::plausible::{self, Plausible};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::TestRunner;
use serde_json::{json, Value};

use crate::api_helpers::{Answer, TestApp};

/// Values drawn from each kind of range, a few of each.
const DRAWS: usize = 3;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Below,
    Usual,
    Unusual,
    Above,
}

fn draw(runner: &mut TestRunner, row: &Plausible, kind: Kind) -> f64 {
    let (hl, hh) = row.hard;
    let (ul, uh) = row.usual;
    let whole = row.field == "minutes";
    let v = match kind {
        Kind::Below => (hl - 1000.0..hl - 0.01).boxed(),
        Kind::Usual => (ul..=uh).boxed(),
        Kind::Unusual => proptest::prop_oneof![hl..ul - 0.01, uh + 0.01..=hh].boxed(),
        Kind::Above => (hh + 0.01..hh + 1000.0).boxed(),
    }
    .new_tree(runner)
    .expect("a value")
    .current();
    if !whole {
        return (v * 100.0).round() / 100.0;
    }
    // A whole number of minutes of the same kind.
    match kind {
        Kind::Below => v.floor().min(hl - 1.0),
        Kind::Above => v.ceil().max(hh + 1.0),
        Kind::Usual => v.round().clamp(ul, uh),
        Kind::Unusual if v < ul => v.floor().clamp(hl, ul - 1.0),
        Kind::Unusual => v.ceil().clamp(uh + 1.0, hh),
    }
}

/// Where each row's number is sent: (method, uri, body without the number).
async fn targets(app: &TestApp, row: &Plausible) -> Vec<(&'static str, String, Value)> {
    match row.subject {
        "horse" => {
            let id = app.horse("Target", "Haflinger", 500.0).await;
            vec![
                (
                    "POST",
                    "/api/v1/horses".to_string(),
                    json!({"name": "New", "breed": "Haflinger", "mass_kg": 500}),
                ),
                ("PATCH", format!("/api/v1/horses/{id}"), json!({})),
            ]
        }
        "rider" => {
            let a = app
                .post_json("/api/v1/riders", &json!({"mass_kg": 45}))
                .await;
            assert_eq!(a.status, 201, "{}", a.text());
            let id = a.json()["id"].as_str().expect("id").to_string();
            vec![
                ("POST", "/api/v1/riders".to_string(), json!({"mass_kg": 45})),
                ("PATCH", format!("/api/v1/riders/{id}"), json!({})),
            ]
        }
        _ => {
            let horse = app.horse("Ridden", "Haflinger", 500.0).await;
            let a = app
                .post_json("/api/v1/riders", &json!({"mass_kg": 45}))
                .await;
            let rider = a.json()["id"].as_str().expect("id").to_string();
            vec![(
                "POST",
                format!("/api/v1/riders/{rider}/sessions"),
                json!({"horse_id": horse, "date": "2026-01-05", "minutes": 30, "outcome": 4}),
            )]
        }
    }
}

async fn send(app: &TestApp, method: &str, uri: &str, body: &Value) -> Answer {
    match method {
        "POST" => app.post_json(uri, body).await,
        _ => app.patch_json(uri, body).await,
    }
}

/// The messages of the problems that name `field`.
fn messages_of(a: &Answer, field: &str) -> Vec<String> {
    a.json()["errors"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|e| e["field"] == field)
        .filter_map(|e| e["message"].as_str().map(str::to_string))
        .collect()
}

#[tokio::test]
async fn every_typed_number_is_refused_outside_its_hard_range_and_confirmed_outside_its_usual_one()
{
    let app = TestApp::new().await;
    let mut runner = TestRunner::deterministic();
    for row in plausible::TABLE {
        for (method, uri, base) in targets(&app, &row).await {
            for kind in [Kind::Below, Kind::Usual, Kind::Unusual, Kind::Above] {
                for _ in 0..DRAWS {
                    let v = draw(&mut runner, &row, kind);
                    let value = if row.field == "minutes" {
                        json!(v as i64)
                    } else {
                        json!(v)
                    };
                    let what = format!("{method} {uri} {} = {v} ({kind:?})", row.field);
                    for confirm in [false, true] {
                        let mut body = base.clone();
                        body[row.field] = value.clone();
                        if confirm {
                            body["confirm_unusual"] = json!(true);
                        }
                        let a = send(&app, method, &uri, &body).await;
                        let accepted = match kind {
                            Kind::Usual => true,
                            Kind::Unusual => confirm,
                            Kind::Below | Kind::Above => false,
                        };
                        if accepted {
                            assert!(
                                a.status == 200 || a.status == 201,
                                "{what}, confirmed {confirm}: {}",
                                a.text()
                            );
                            continue;
                        }
                        assert_eq!(a.status, 422, "{what}, confirmed {confirm}: {}", a.text());
                        let found = messages_of(&a, row.field);
                        assert_eq!(found.len(), 1, "{what}: {}", a.text());
                        let asks = found[0].contains("confirm_unusual: true");
                        assert_eq!(asks, kind == Kind::Unusual, "{what}: {}", found[0]);
                        if kind != Kind::Unusual {
                            assert!(
                                found[0].contains("this service accepts"),
                                "{what}: {}",
                                found[0]
                            );
                        }
                    }
                }
            }
        }
    }
}

#[tokio::test]
async fn a_five_kg_horse_is_refused_naming_the_lightest_horse_accepted() {
    let app = TestApp::new().await;
    let a = app
        .post_json(
            "/api/v1/horses",
            &json!({"name": "Tiny", "breed": "Pony", "mass_kg": 5, "confirm_unusual": true}),
        )
        .await;
    assert_eq!(a.status, 422, "{}", a.text());
    assert_eq!(
        messages_of(&a, "mass_kg"),
        ["5 kg is below the lightest horse this service accepts, 25 kg: give the mass in kg"]
    );
    let mini = json!({"name": "Mini", "breed": "Falabella", "mass_kg": 120});
    let a = app.post_json("/api/v1/horses", &mini).await;
    assert_eq!(a.status, 422, "{}", a.text());
    assert!(messages_of(&a, "mass_kg")[0].contains("150 to 1,100 kg"));
    let mut confirmed = mini.clone();
    confirmed["confirm_unusual"] = json!(true);
    let a = app.post_json("/api/v1/horses", &confirmed).await;
    assert_eq!(a.status, 201, "{}", a.text());
    assert!(a.json().get("confirm_unusual").is_none(), "not stored");
}

#[tokio::test]
async fn a_match_takes_an_unusual_riders_mass_without_confirmation_but_not_one_outside_the_hard_range(
) {
    let app = TestApp::new().await;
    app.horse("Bella", "Haflinger", 500.0).await;
    let a = app
        .post_json("/api/v1/matches", &json!({"rider": {"mass_kg": 10}}))
        .await;
    assert_eq!(a.status, 200, "{}", a.text());
    let a = app
        .post_json("/api/v1/matches", &json!({"rider": {"mass_kg": 5}}))
        .await;
    assert_eq!(a.status, 422, "{}", a.text());
    assert!(
        messages_of(&a, "rider.mass_kg")[0].contains("below the lightest rider"),
        "{}",
        a.text()
    );
}
