//! `/api/v1/horses/{id}/prediction` and `/api/v1/breeds` (oneshot), on the demo set: the
//! thesis's seven horses with synthetic trials on both sides, processed by the jobs; the
//! recomputes that follow a change to a horse, and those of a start.

use serde_json::{json, Value};

use super::demo_id;
use crate::api_helpers::TestApp;

#[tokio::test]
async fn every_demo_horse_gets_a_fitted_prediction_and_a_summary() {
    let app = TestApp::demo().await;
    let horses = app.get("/api/v1/horses?limit=500").await.json();
    let items = horses["items"].as_array().expect("items");
    assert_eq!(items.len(), 7);
    for h in items {
        let id = h["id"].as_str().expect("id");
        let a = app.get(&format!("/api/v1/horses/{id}/prediction")).await;
        assert_eq!(a.status, 200, "{}", a.text());
        let p = a.json();
        assert_eq!(p["source"], "fitted", "{}", h["name"]);
        assert_eq!(
            p["profile"]["phase_pct"].as_array().map(Vec::len),
            Some(101)
        );
        assert_eq!(
            p["profile"]["back_force_n"].as_array().map(Vec::len),
            Some(101)
        );
        assert!(
            p["metrics"]["peak_n"].as_f64().is_some_and(|v| v > 0.0),
            "{p}"
        );
        assert!(p["load_kg"].as_f64().is_some_and(|v| v > 0.0));
        for k in ["ks1", "bs1", "kh1", "bh1", "ks2", "bs2", "kh2", "bh2"] {
            assert!(p["coefficients"][k].is_number(), "{k}: {p}");
        }
        // The summary carries the source and metrics, and the symmetry (both sides).
        assert_eq!(h["summary"]["prediction"]["source"], "fitted");
        assert_eq!(h["summary"]["prediction"]["metrics"], p["metrics"]);
        assert!(h["summary"]["symmetry_index"].is_number(), "{h}");
        let svg = app
            .get(&format!("/api/v1/horses/{id}/prediction/plot.svg"))
            .await;
        assert_eq!(svg.status, 200);
        assert_eq!(svg.header("content-type"), Some("image/svg+xml"));
        assert!(svg.text().contains("<svg"));
    }
    // The lame TB H3 (about 10 % GRF asymmetry) shows it; a sound one stays under 5 %.
    let h3 = app
        .get(&format!(
            "/api/v1/horses/{}",
            demo_id(&app, "thoroughbred", 431.0).await
        ))
        .await
        .json();
    assert!(
        h3["summary"]["symmetry_index"]
            .as_f64()
            .is_some_and(|si| si > 5.0),
        "{h3}"
    );
    let h1 = app
        .get(&format!(
            "/api/v1/horses/{}",
            demo_id(&app, "thoroughbred", 576.0).await
        ))
        .await
        .json();
    assert!(
        h1["summary"]["symmetry_index"]
            .as_f64()
            .is_some_and(|si| si < 5.0),
        "{h1}"
    );

    // A new horse of a breed with fitted horses, without trials: the breed template.
    let new = app.horse("New", "Quarter Horse", 500.0).await;
    app.run_jobs().await;
    let p = app.get(&format!("/api/v1/horses/{new}/prediction")).await;
    assert_eq!(p.status, 200, "{}", p.text());
    assert_eq!(p.json()["source"], "breed_template");
    let h = app.get(&format!("/api/v1/horses/{new}")).await.json();
    assert_eq!(h["summary"]["prediction"]["source"], "breed_template");
    assert!(h["summary"]["symmetry_index"].is_null());

    // /breeds lists the thesis's three breeds with their horses.
    let breeds = app.get("/api/v1/breeds").await;
    assert_eq!(breeds.status, 200, "{}", breeds.text());
    let breeds = breeds.json();
    let by_key = |k: &str| {
        breeds
            .as_array()
            .expect("a list")
            .iter()
            .find(|b| b["breed_key"] == k)
            .cloned()
            .unwrap_or_else(|| panic!("no breed {k}: {breeds}"))
    };
    for (k, n) in [("thoroughbred", 3), ("quarter_horse", 4), ("paso_fino", 1)] {
        let b = by_key(k);
        assert_eq!(b["horses"], n, "{b}");
    }
    assert_eq!(by_key("thoroughbred")["fitted_horses"], 3);
    assert_eq!(by_key("quarter_horse")["fitted_horses"], 3);
}

#[tokio::test]
async fn a_horse_with_nothing_to_predict_from_is_a_404_with_a_reason() {
    let app = TestApp::new().await;
    let id = app.horse("Alone", "Haflinger", 450.0).await;
    let p = app
        .get(&format!("/api/v1/horses/{id}/prediction"))
        .await
        .problem(404);
    assert!(
        p["detail"]
            .as_str()
            .is_some_and(|d| d.contains("no prediction")),
        "{p}"
    );
    app.get(&format!("/api/v1/horses/{id}/prediction/plot.svg"))
        .await
        .problem(404);
    let missing = "01900000-0000-7000-8000-000000000000";
    app.get(&format!("/api/v1/horses/{missing}/prediction"))
        .await
        .problem(404);
}

async fn prediction(app: &TestApp, id: &str) -> Value {
    let a = app.get(&format!("/api/v1/horses/{id}/prediction")).await;
    assert_eq!(a.status, 200, "{}", a.text());
    a.json()
}

fn breed<'a>(breeds: &'a Value, key: &str) -> &'a Value {
    breeds
        .as_array()
        .expect("a list")
        .iter()
        .find(|b| b["breed_key"] == key)
        .unwrap_or_else(|| panic!("no breed {key}: {breeds}"))
}

#[tokio::test]
async fn a_horse_with_trials_but_no_back_sensors_is_predicted_from_its_breed_and_mass() {
    let app = TestApp::demo().await;
    let id = app.horse("Sensorless", "Quarter Horse", 480.0).await;
    app.upload_synth(&id, 77, "Quarter Horse", 480.0, false)
        .await;
    let p = prediction(&app, &id).await;
    assert_eq!(p["source"], "breed_mass", "{p}");
    assert_eq!(p["breed_model"]["breed_key"], "quarter_horse", "{p}");
    // Its own trial's forces, the breed's fitted horses' coefficients.
    assert_eq!(p["from_trials"].as_array().map(Vec::len), Some(1), "{p}");
    let breeds = app.get("/api/v1/breeds").await.json();
    let qh = breed(&breeds, "quarter_horse");
    // k = κ·M (docs/model.md#predictions): the horse's springs are the breed's κ times its mass.
    let kappa = qh["kappa"]["ks1"]
        .as_f64()
        .unwrap_or_else(|| panic!("no κ ks1 in {qh}"));
    let ks1 = p["coefficients"]["ks1"].as_f64().expect("ks1");
    assert!(
        (ks1 - kappa * 480.0).abs() < 1e-9 * ks1.abs().max(1.0),
        "{ks1} vs {kappa}·480"
    );
    // Counted in its breed, not as fitted.
    assert_eq!(qh["horses"], 4, "{qh}");
    assert_eq!(qh["fitted_horses"], 3, "{qh}");
}

#[tokio::test]
async fn editing_or_deleting_a_horse_recomputes_the_predictions_and_breed_models() {
    let app = TestApp::demo().await;
    let template = app.horse("Newcomer", "Quarter Horse", 500.0).await;
    app.run_jobs().await;
    let before = prediction(&app, &template).await;
    assert_eq!(before["source"], "breed_template");

    // Mass doubled: the springs follow k = κ·M, so they double.
    let a = app
        .patch_json(
            &format!("/api/v1/horses/{template}"),
            &json!({"mass_kg": 1000.0}),
        )
        .await;
    assert_eq!(a.status, 200, "{}", a.text());
    app.run_jobs().await;
    let after = prediction(&app, &template).await;
    for k in ["ks1", "kh1", "ks2", "kh2"] {
        let (b, a) = (
            before["coefficients"][k].as_f64().expect("k"),
            after["coefficients"][k].as_f64().expect("k"),
        );
        assert!((a - 2.0 * b).abs() < 1e-9 * a.abs(), "{k}: {b} → {a}");
    }

    // Breed changed: it now draws on the paso fino, and the counts move.
    app.patch_json(
        &format!("/api/v1/horses/{template}"),
        &json!({"breed": "Paso Fino", "mass_kg": 380.0}),
    )
    .await;
    app.run_jobs().await;
    let moved = prediction(&app, &template).await;
    assert_eq!(moved["breed_model"]["breed_key"], "paso_fino", "{moved}");
    let breeds = app.get("/api/v1/breeds").await.json();
    assert_eq!(breed(&breeds, "paso_fino")["horses"], 2);
    assert_eq!(breed(&breeds, "quarter_horse")["horses"], 3);

    // A fitted quarter horse deleted: its breed has one fitted horse fewer, and no
    // quarter horse's prediction names it any more.
    let gone = demo_id(&app, "quarter_horse", 541.0).await;
    let a = app.delete(&format!("/api/v1/horses/{gone}")).await;
    assert_eq!(a.status, 204);
    app.run_jobs().await;
    let breeds = app.get("/api/v1/breeds").await.json();
    let qh = breed(&breeds, "quarter_horse");
    assert_eq!(qh["horses"], 2, "{qh}");
    assert_eq!(qh["fitted_horses"], 2, "{qh}");
    assert!(!qh["from_horses"].to_string().contains(&gone), "{qh}");
}

#[tokio::test]
async fn a_burst_of_changes_to_one_breed_queues_one_recompute() {
    let app = TestApp::new().await;
    let before: i64 = app.count("jobs WHERE kind = 'recompute_predictions'").await;
    for i in 0..5 {
        app.horse(&format!("H{i}"), "Haflinger", 450.0 + i as f64)
            .await;
    }
    app.horse("A", "Arab", 420.0).await;
    let queued = |kind: &'static str| {
        let app = &app;
        async move {
            app.count(&format!(
                "jobs WHERE kind = 'recompute_predictions' AND status = 'queued' AND subject = '{kind}'"
            ))
            .await
        }
    };
    assert_eq!(before, 0);
    assert_eq!(queued("haflinger").await, 1);
    assert_eq!(queued("arab").await, 1);
    let ran = horseback::jobs::run_until_idle(&app.state.db, &app.state.queue)
        .await
        .expect("run the jobs");
    // The first recompute read the population after both were queued, so it covered the
    // other breed too and marked that job done without running it again.
    assert_eq!(ran, 1);
    assert_eq!(
        app.count("jobs WHERE kind = 'recompute_predictions' AND status = 'done'")
            .await,
        2
    );
    // None left, and a new change queues again.
    assert_eq!(queued("haflinger").await, 0);
    app.horse("H5", "Haflinger", 460.0).await;
    assert_eq!(queued("haflinger").await, 1);
}

#[tokio::test]
async fn the_profile_for_a_rider_scales_linearly_with_the_rider_mass() {
    let app = TestApp::demo().await;
    let id = demo_id(&app, "paso_fino", 368.0).await;
    let base = prediction(&app, &id).await;
    let a = app
        .get(&format!("/api/v1/horses/{id}/prediction?rider_mass_kg=66"))
        .await;
    assert_eq!(a.status, 200, "{}", a.text());
    let p = a.json();
    let r = &p["rider_profile"];
    let load = base["load_kg"].as_f64().expect("load");
    let scale = 66.0 / load;
    let profile = base["profile"]["back_force_n"].as_array().expect("profile");
    let scaled = r["back_force_n"].as_array().expect("rider profile");
    assert_eq!(scaled.len(), 101);
    for (b, s) in profile.iter().zip(scaled) {
        let (b, s) = (b.as_f64().expect("n"), s.as_f64().expect("n"));
        assert!(
            (s - b * scale).abs() < 1e-9 * s.abs().max(1.0),
            "{s} vs {b}·{scale}"
        );
    }
    // docs/model.md#rider-scaling: the rider's peak is DLF · m_r · g.
    let dlf = base["metrics"]["dynamic_load_factor"]
        .as_f64()
        .expect("dlf");
    let peak = r["peak_force_n"].as_f64().expect("peak");
    assert!(
        (peak - dlf * 66.0 * 9.81).abs() < 1e-6 * peak,
        "{peak} vs {dlf}·66·g"
    );
    assert!(
        r["assumption"]
            .as_str()
            .is_some_and(|s| s.contains("linear")),
        "{r}"
    );
    // The same prediction otherwise; no rider profile when not asked for.
    assert_eq!(p["metrics"], base["metrics"]);
    assert!(base.get("rider_profile").is_none());
    let svg = app
        .get(&format!(
            "/api/v1/horses/{id}/prediction/plot.svg?rider_mass_kg=66"
        ))
        .await;
    assert_eq!(svg.status, 200);
    assert!(svg.text().contains("66 kg rider"), "{}", svg.text());
    for bad in ["0", "-5", "abc", "301", "NaN"] {
        let e = app
            .get(&format!(
                "/api/v1/horses/{id}/prediction?rider_mass_kg={bad}"
            ))
            .await
            .problem(422);
        assert!(e.to_string().contains("rider_mass_kg"), "{e}");
    }
    app.get(&format!("/api/v1/horses/{id}/prediction?rider_mass=66"))
        .await
        .problem(422);
}

#[tokio::test]
async fn a_recompute_larger_than_one_chunk_predicts_every_horse() {
    let app = TestApp::demo().await;
    let n = horseback::jobs::RECOMPUTE_CHUNK + 20;
    for i in 0..n {
        app.horse(&format!("Arab {i}"), "Arab", 400.0 + (i % 50) as f64)
            .await;
    }
    app.run_jobs().await;
    // The arab has no trial: every one is on the all-horses template, and every demo
    // horse keeps its fitted prediction.
    assert_eq!(
        app.count(
            "predictions p JOIN horses h ON h.id = p.horse_id
             WHERE h.breed_key = 'arab' AND p.source = 'breed_template'"
        )
        .await,
        n as i64
    );
    assert_eq!(app.count("predictions WHERE source = 'fitted'").await, 7);
    let breeds = app.get("/api/v1/breeds").await.json();
    assert_eq!(breed(&breeds, "arab")["horses"], n);
    assert_eq!(app.count("breed_models").await, 5, "{breeds}");
}

#[tokio::test]
async fn a_result_stored_without_its_prediction_input_is_filled_in_and_predicts_the_same() {
    let app = TestApp::demo().await;
    let id = demo_id(&app, "paso_fino", 368.0).await;
    let before = prediction(&app, &id).await;
    let inputs = || async {
        sqlx::query_scalar::<_, Option<String>>(
            "SELECT prediction_input FROM trial_results ORDER BY trial_id",
        )
        .fetch_all(&app.state.db)
        .await
        .expect("read the inputs")
    };
    let stored = inputs().await;
    assert!(!stored.is_empty() && stored.iter().all(Option::is_some));
    // As a database from before the column holds them.
    sqlx::query("UPDATE trial_results SET prediction_input = NULL")
        .execute(&app.state.db)
        .await
        .expect("clear the inputs");
    let a = app
        .patch_json(&format!("/api/v1/horses/{id}"), &json!({"name": "Renamed"}))
        .await;
    assert_eq!(a.status, 200, "{}", a.text());
    assert!(
        app.count("jobs WHERE kind = 'recompute_predictions' AND status = 'queued'")
            .await
            >= 1
    );
    app.run_jobs().await;
    let parse = |v: &[Option<String>]| -> Vec<Value> {
        v.iter()
            .map(|s| serde_json::from_str(s.as_deref().expect("filled in")).expect("JSON"))
            .collect()
    };
    assert_eq!(parse(&inputs().await), parse(&stored));
    let after = prediction(&app, &id).await;
    assert_eq!(after["metrics"], before["metrics"]);
    assert_eq!(after["profile"], before["profile"]);
    assert_eq!(after["from_trials"], before["from_trials"]);
}

#[tokio::test]
async fn a_start_queues_a_full_recompute_only_when_the_stored_predictions_are_stale() {
    use horseback::db::predictions::stale;
    use horseback::jobs::recompute_if_stale;
    use horseback::model::MODEL_VERSION;
    let app = TestApp::demo().await;
    let (db, queue) = (&app.state.db, &app.state.queue);
    assert!(!stale(db, MODEL_VERSION).await.expect("check"));
    assert!(!recompute_if_stale(db, queue).await.expect("check"));
    assert_eq!(app.count("jobs WHERE status = 'queued'").await, 0);
    // One prediction from an older model version: every horse is recomputed once.
    sqlx::query(
        "UPDATE predictions SET model_version = '0.0.0-old'
         WHERE horse_id = (SELECT min(horse_id) FROM predictions)",
    )
    .execute(db)
    .await
    .expect("age one prediction");
    assert!(recompute_if_stale(db, queue).await.expect("check"));
    assert!(recompute_if_stale(db, queue).await.expect("check"));
    assert_eq!(
        app.count(
            "jobs WHERE kind = 'recompute_predictions' AND status = 'queued' AND subject = '*'"
        )
        .await,
        1,
        "queued once, however often it is asked"
    );
    app.run_jobs().await;
    assert!(!stale(db, MODEL_VERSION).await.expect("check"));
    assert_eq!(
        app.count(&format!(
            "predictions WHERE model_version != '{MODEL_VERSION}'"
        ))
        .await,
        0
    );
    // A horse without a prediction while trials exist is stale too.
    sqlx::query("DELETE FROM predictions WHERE horse_id = (SELECT min(horse_id) FROM predictions)")
        .execute(db)
        .await
        .expect("drop one prediction");
    assert!(stale(db, MODEL_VERSION).await.expect("check"));
}
