//! `/riders/{id}/match`, `/riders/{id}/matches` and `/riders/{id}/matches/{match_id}`:
//! today's match for a rider, saved and shown later as it was; needs that cannot be matched
//! now are said, and nothing is saved.

use horseback::auth::Role;
use serde_json::json;

use super::{api_rider, html, location, page, post, rider_rows};
use crate::api_helpers::TestApp;

#[tokio::test]
async fn finding_horses_for_a_rider_shows_the_match_and_saving_keeps_it_as_it_was() {
    let app = TestApp::demo().await;
    let s = app.login_cookie(Role::Editor).await;
    let id = api_rider(
        &app,
        json!({"name": "R. K.", "mass_kg": 45, "needs": {"intensity": "gentle"}}),
    )
    .await;
    let direct = app
        .post_json(
            "/api/v1/matches",
            &json!({"rider": {"mass_kg": 45}, "needs": {"intensity": "gentle"}}),
        )
        .await
        .json();
    let best = direct["items"][0]["horse"]["name"]
        .as_str()
        .expect("a best horse")
        .to_string();
    let text = html(
        &page(&app, &s, &format!("/riders/{id}/match")).await,
        200,
        &[
            "Horses for R. K.",
            "For a rider of 45 kg",
            "Gentle movement",
            "Save this match",
            &format!("Ranked horses ({})", direct["ranked_total"]),
            &best,
            "Left out by the rules",
        ],
    );
    assert!(text.contains(&s.csrf));
    assert_eq!(rider_rows(&app).await, [1, 0, 0], "looking saves nothing");
    let a = post(
        &app,
        &s,
        &format!("/riders/{id}/matches"),
        &[("csrf_token", &s.csrf)],
    )
    .await;
    let to = location(&a);
    assert!(to.starts_with(&format!("/riders/{id}/matches/")), "{to}");
    assert_eq!(rider_rows(&app).await, [1, 1, 0]);
    let saved = html(
        &page(&app, &s, &to).await,
        200,
        &[
            "Saved match for R. K.",
            "Saved on ",
            horseback::model::MODEL_VERSION,
            "ranking.csv",
            &best,
        ],
    );
    assert!(!saved.contains("Save this match"));
    // The horses change; the saved match still shows the best horse of then.
    let best_id = direct["items"][0]["horse"]["id"].as_str().expect("id");
    assert_eq!(
        app.delete(&format!("/api/v1/horses/{best_id}"))
            .await
            .status,
        204
    );
    app.run_jobs().await;
    html(&page(&app, &s, &to).await, 200, &[&best]);
    html(
        &page(&app, &s, &format!("/riders/{id}")).await,
        200,
        &[
            "passed the rules; best: ",
            &best,
            horseback::model::MODEL_VERSION,
        ],
    );
    // Another rider's saved match is not this rider's.
    let other = api_rider(&app, json!({"mass_kg": 30})).await;
    let mid = to.rsplit('/').next().expect("id");
    html(
        &page(&app, &s, &format!("/riders/{other}/matches/{mid}")).await,
        404,
        &["There is no saved match"],
    );
}

#[tokio::test]
async fn needs_that_cannot_be_matched_now_are_said_and_nothing_is_saved() {
    let app = TestApp::new().await;
    let s = app.login_cookie(Role::Editor).await;
    let id = api_rider(&app, json!({"mass_kg": 45, "needs": {}})).await;
    // Needs stored under older, looser rules than today's: a load limit of 300 % of the
    // horse's mass, which a match now refuses.
    sqlx::query("UPDATE riders SET needs = '{\"max_load_ratio\": 3}'")
        .execute(&app.state.db)
        .await
        .expect("loosen the stored needs");
    html(
        &page(&app, &s, &format!("/riders/{id}/match")).await,
        422,
        &[
            "No match can be made with these needs now",
            "Change the rider's needs",
        ],
    );
    let a = post(
        &app,
        &s,
        &format!("/riders/{id}/matches"),
        &[("csrf_token", &s.csrf)],
    )
    .await;
    html(&a, 422, &["No match can be made"]);
    assert_eq!(rider_rows(&app).await, [1, 0, 0]);
}

/// A rider's match, today's and saved, sets each peak beside the rider's own weight, and
/// the rider's load limit reads as a percentage of the horse's mass on every rider page.
#[tokio::test]
async fn a_riders_match_sets_each_peak_beside_their_weight_and_the_limit_in_percent() {
    let app = TestApp::demo().await;
    let s = app.login_cookie(Role::Editor).await;
    let id = api_rider(
        &app,
        json!({"name": "J. P.", "mass_kg": 52.5, "needs": {"max_load_ratio": 0.15}}),
    )
    .await;
    let today = html(
        &page(&app, &s, &format!("/riders/{id}/match")).await,
        200,
        &[],
    );
    let shown = crate::web::assert_peaks_beside_weight(&today, "the rider's weight", 52.5, 0);
    assert!(shown >= 1, "{today}");
    let text = today.replace("&#39;", "'");
    assert!(
        text.contains("The rider weighs at most 15 % of the horse's mass"),
        "{text}"
    );
    assert!(text.contains("at most 15 % of the horse's mass"), "{text}");
    assert_eq!(crate::web::fraction_of_the_horse(&today), None);
    let a = post(
        &app,
        &s,
        &format!("/riders/{id}/matches"),
        &[("csrf_token", &s.csrf)],
    )
    .await;
    let saved = html(&page(&app, &s, &location(&a)).await, 200, &[]);
    assert_eq!(
        crate::web::assert_peaks_beside_weight(&saved, "the rider's weight", 52.5, 0),
        shown,
        "{saved}"
    );
    assert_eq!(crate::web::fraction_of_the_horse(&saved), None);
    for uri in [format!("/riders/{id}"), format!("/riders/{id}/edit")] {
        let p = html(&page(&app, &s, &uri).await, 200, &[]);
        assert_eq!(crate::web::fraction_of_the_horse(&p), None, "{uri}");
        assert!(
            p.replace("&#39;", "'").contains("15 % of the horse's mass") || uri.ends_with("edit"),
            "{uri}: {p}"
        );
    }
}

/// A match saved before the verdicts and the fixed movement words (its horses banded by the
/// herd's thirds, no `fit`, no `intensity`) reads as it was answered, and its page says
/// that its scores and words were worked out differently then.
#[tokio::test]
async fn a_match_saved_before_the_fixed_words_keeps_its_words_and_says_so() {
    let app = TestApp::demo().await;
    let s = app.login_cookie(Role::Editor).await;
    let id = api_rider(
        &app,
        json!({"mass_kg": 45, "needs": {"require_sound": false}}),
    )
    .await;
    let mut answer = app
        .post_json(
            "/api/v1/matches",
            &json!({"rider": {"mass_kg": 45}, "needs": {"require_sound": false}}),
        )
        .await
        .json();
    // The answer as the earlier version gave it: every horse "strong" by both thirds (no
    // demo horse is strong by today's thresholds), and the basis of the thirds.
    for item in answer["items"].as_array_mut().expect("items") {
        let o = item.as_object_mut().expect("an item");
        for gone in ["fit", "intensity", "herd_position"] {
            o.remove(gone);
        }
        o.insert(
            "bands".into(),
            json!({"dynamic_load_factor": "strong", "range": "strong"}),
        );
    }
    answer["bands"] = json!({"horses": 7, "dynamic_load_factor": {"lower": 1.12, "upper": 1.16},
        "range_n": {"lower": 150.0, "upper": 170.0},
        "basis": "among these 7 horses with a prediction: the lowest third is gentle, the middle third moderate, the highest third strong"});
    let stored = answer.to_string();
    let saved = horseback::db::saved_matches::insert(
        &app.state.db,
        &id.parse().expect("a rider id"),
        r#"{"rider": {"mass_kg": 45}, "needs": {"require_sound": false}}"#,
        &stored,
        "horseback-model/3+0.1.0",
    )
    .await
    .expect("insert")
    .expect("the rider exists");
    let shown = html(
        &page(&app, &s, &format!("/riders/{id}/matches/{}", saved.id)).await,
        200,
        &[
            "This match was saved before each horse was called fits, fits partly or does not fit",
            "Strong by dynamic load factor and strong by force range, among the horses at the time",
            "the lowest, middle and highest third of the 7 horses then",
            "Today the words come from fixed thresholds",
        ],
    );
    assert!(
        !shown.contains("Gentler than"),
        "no position it was not saved with"
    );
    // The API reads it back byte for byte.
    let read = app
        .get(&format!("/api/v1/riders/{id}/matches/{}", saved.id))
        .await;
    assert_eq!(read.json()["answer"].to_string(), stored);
}
