//! `POST /api/v1/matches` (docs/api.md#matching), through the service on the demo set and
//! horses added to it: the ranking, exclusions by load ratio and soundness, and bad
//! requests refused naming the field; herd bands and the intensity presets, soundness that
//! must be known, demo horses marked and excludable, confidence, "misses" headlines,
//! bounded exclusions and the nearest horses when none passes; a horse's change seen by
//! the next match.

use serde_json::{json, Value};

use super::demo_id;
use crate::api_helpers::TestApp;

fn ranked(r: &Value) -> Vec<String> {
    r["items"]
        .as_array()
        .expect("items")
        .iter()
        .map(|i| i["horse"]["id"].as_str().expect("horse id").to_string())
        .collect()
}

async fn matches(app: &TestApp, req: Value) -> Value {
    let a = app.post_json("/api/v1/matches", &req).await;
    assert_eq!(a.status, 200, "{}", a.text());
    a.json()
}

fn items(r: &Value) -> &Vec<Value> {
    r["items"].as_array().expect("items")
}

fn ids(r: &Value) -> Vec<String> {
    items(r)
        .iter()
        .map(|i| i["horse"]["id"].as_str().expect("an id").to_string())
        .collect()
}

/// The demo horses' dynamic load factors at 12 kg, from their stored predictions.
async fn herd_dlfs(app: &TestApp) -> Vec<f64> {
    let horses = app.get("/api/v1/horses?limit=500").await.json();
    let mut out = Vec::new();
    for h in horses["items"].as_array().expect("items") {
        let id = h["id"].as_str().expect("id");
        let p = app.get(&format!("/api/v1/horses/{id}/prediction")).await;
        if p.status == 200 {
            out.push(
                p.json()["metrics"]["dynamic_load_factor"]
                    .as_f64()
                    .expect("a DLF"),
            );
        }
    }
    out.sort_by(f64::total_cmp);
    out
}

/// docs/model.md#intensity, written again: the DLF cuts 1.19 and 1.26, the range cuts 0.38
/// and 0.52 of the rider's weight (g = 9.81), cuts in the middle band.
fn band(v: f64, lower: f64, upper: f64) -> &'static str {
    if v < lower {
        "gentle"
    } else if v > upper {
        "strong"
    } else {
        "moderate"
    }
}

/// The stronger of two words.
fn stronger(a: &'static str, b: &'static str) -> &'static str {
    let order = ["gentle", "moderate", "strong"];
    let at = |w| order.iter().position(|x| *x == w).unwrap();
    order[at(a).max(at(b))]
}

#[tokio::test]
async fn the_answer_gives_fixed_intensity_thresholds_one_word_per_horse_and_its_herd_position() {
    let app = TestApp::demo().await;
    let dlfs = herd_dlfs(&app).await;
    assert_eq!(dlfs.len(), 7);
    let r = matches(
        &app,
        json!({"rider": {"mass_kg": 50}, "needs": {"require_sound": false}}),
    )
    .await;
    let b = &r["bands"];
    assert_eq!(b["horses"], 7, "{b}");
    assert_eq!(
        b["dynamic_load_factor"],
        json!({"lower": 1.19, "upper": 1.26})
    );
    // 0.38 and 0.52 of 50 kg · 9.81 m/s² = 490.5 N.
    let w = 50.0 * 9.81;
    assert!(
        (b["range_n"]["lower"].as_f64().unwrap() - 0.38 * w).abs() < 1e-9,
        "{b}"
    );
    assert!(
        (b["range_n"]["upper"].as_f64().unwrap() - 0.52 * w).abs() < 1e-9,
        "{b}"
    );
    assert!(
        b["basis"].as_str().unwrap().contains(
            "fixed thresholds, the same for every herd: by dynamic load factor, gentle below 1.19 and strong above 1.26"
        ) && b["basis"].as_str().unwrap().contains("gentle below 0.38 and strong above 0.52"),
        "{b}"
    );
    let mut words = Vec::new();
    for i in items(&r) {
        let d = i["predicted"]["dynamic_load_factor"].as_f64().unwrap();
        let range = i["predicted"]["range_n"].as_f64().unwrap();
        let by_dlf = band(d, 1.19, 1.26);
        let by_range = band(range / w, 0.38, 0.52);
        assert_eq!(i["bands"]["dynamic_load_factor"], by_dlf, "{i}");
        assert_eq!(i["bands"]["range"], by_range, "{i}");
        assert_eq!(i["intensity"], stronger(by_dlf, by_range), "{i}");
        words.push(stronger(by_dlf, by_range));
        // Its place: how many of the other six have a higher DLF.
        let higher = dlfs.iter().filter(|x| **x > d).count();
        assert_eq!(
            i["herd_position"],
            json!({"gentler_than": higher, "others": 6}),
            "{i}"
        );
    }
    assert_eq!(words.len(), 7);
}

#[tokio::test]
async fn adding_a_horse_changes_no_other_horse_s_word() {
    let app = TestApp::demo().await;
    let ask = json!({"rider": {"mass_kg": 50}, "needs": {"require_sound": false}});
    let words = |r: &Value| -> std::collections::BTreeMap<String, Value> {
        items(r)
            .iter()
            .map(|i| {
                (
                    i["horse"]["id"].as_str().unwrap().to_string(),
                    i["intensity"].clone(),
                )
            })
            .collect()
    };
    let before = words(&matches(&app, ask.clone()).await);
    // Two more quarter horses, each with a trial of its own, join the herd.
    for (name, mass) in [("Newcomer", 520.0), ("Second", 600.0)] {
        let id = app.horse(name, "Quarter Horse", mass).await;
        app.upload_synth(&id, 7, "Quarter Horse", mass, true).await;
    }
    app.run_jobs().await;
    let after_r = matches(&app, ask).await;
    assert_eq!(after_r["bands"]["horses"], 9, "{after_r}");
    let after = words(&after_r);
    for (id, w) in &before {
        assert_eq!(after.get(id), Some(w), "{id}");
    }
}

#[tokio::test]
async fn an_intensity_preset_becomes_the_word_s_bands_and_an_explicit_target_wins() {
    let app = TestApp::demo().await;
    let w = 50.0 * 9.81;
    for (word, lo, hi) in [
        ("gentle", None, Some(1.19)),
        ("moderate", Some(1.19), Some(1.26)),
        ("strong", Some(1.26), None),
    ] {
        let r = matches(
            &app,
            json!({"rider": {"mass_kg": 50}, "needs": {"intensity": word, "require_sound": false}}),
        )
        .await;
        let t = &r["intensity"]["dynamic_load_factor"];
        assert_eq!(r["intensity"]["applied"], true, "{r}");
        assert_eq!(t["min"].as_f64(), lo, "{word}: {t}");
        assert_eq!(t["max"].as_f64(), hi, "{word}: {t}");
        let rt = &r["intensity"]["range_n"];
        let cut = |c: Option<f64>| c.map(|c| if c == 1.19 { 0.38 * w } else { 0.52 * w });
        for (got, want) in [(rt["min"].as_f64(), cut(lo)), (rt["max"].as_f64(), cut(hi))] {
            assert!(
                got.zip(want).is_some_and(|(g, w)| (g - w).abs() < 1e-9)
                    || got.is_none() && want.is_none(),
                "{word}: {rt}"
            );
        }
        // The horses whose both bands are the word meet both targets and rank first, as fits.
        let in_band = items(&r)
            .iter()
            .filter(|i| i["bands"]["dynamic_load_factor"] == word && i["bands"]["range"] == word)
            .count();
        for (k, i) in items(&r).iter().enumerate() {
            let meets = i["meets_all_targets"].as_bool().unwrap();
            assert_eq!(meets, k < in_band, "{word}: {i}");
            assert_eq!(i["fit"] == "fits", meets, "{i}");
            let h = i["headline"].as_str().unwrap();
            assert_eq!(h.starts_with("Misses"), !meets, "{h}");
            if !meets {
                assert!(i["score"].as_f64().unwrap() < 1.0, "{i}");
            }
        }
    }
    // An explicit DLF target wins over the preset's; the range still comes from it.
    let r = matches(
        &app,
        json!({"rider": {"mass_kg": 50}, "needs": {"intensity": "gentle", "dynamic_load_factor": {"min": 1.0, "max": 9.0}, "require_sound": false}}),
    )
    .await;
    assert_eq!(r["intensity"]["applied"], true, "{r}");
    assert_eq!(
        r["intensity"]["dynamic_load_factor"],
        json!({"min": 1.0, "max": 9.0})
    );
    // Both given: the preset sets nothing.
    let r = matches(
        &app,
        json!({"rider": {"mass_kg": 50}, "needs": {"intensity": "gentle", "dynamic_load_factor": {"max": 9.0}, "range_n": {"max": 900.0}, "require_sound": false}}),
    )
    .await;
    assert_eq!(r["intensity"]["applied"], false, "{r}");
    assert_eq!(r["intensity"]["range_n"], json!({"max": 900.0}));
    // A preset that is not a band is refused, naming the field.
    let p = app
        .post_json(
            "/api/v1/matches",
            &json!({"rider": {"mass_kg": 50}, "needs": {"intensity": "wild"}}),
        )
        .await
        .problem(422);
    assert!(p.to_string().contains("intensity"), "{p}");
}

#[tokio::test]
async fn an_intensity_preset_works_with_a_herd_of_one() {
    let app = TestApp::new().await;
    let a = app.horse("Solo", "Quarter Horse", 480.0).await;
    app.upload_synth(&a, 5, "Quarter Horse", 480.0, true).await;
    let r = matches(
        &app,
        json!({"rider": {"mass_kg": 50}, "needs": {"intensity": "gentle", "require_sound": false}}),
    )
    .await;
    assert_eq!(r["intensity"]["applied"], true, "{r}");
    assert_eq!(r["bands"]["horses"], 1, "{r}");
    let i = &items(&r)[0];
    assert!(i["intensity"].is_string(), "{i}");
    assert_eq!(i["herd_position"], Value::Null, "no other horse: {i}");
}

#[tokio::test]
async fn a_horse_recorded_on_one_side_only_is_excluded_while_soundness_is_required_with_what_to_record(
) {
    let app = TestApp::demo().await;
    let one_side = app.horse("One side", "Quarter Horse", 470.0).await;
    app.upload_synth(&one_side, 11, "Quarter Horse", 470.0, true)
        .await;
    let r = matches(&app, json!({"rider": {"mass_kg": 45}, "needs": {}})).await;
    assert!(!ids(&r).contains(&one_side), "{r}");
    let e = r["excluded"]["horses"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["horse_id"] == one_side.as_str())
        .unwrap_or_else(|| panic!("not excluded: {r}"));
    assert_eq!(e["reasons"][0]["criterion"], "soundness");
    let why = e["reasons"][0]["message"].as_str().unwrap();
    assert!(
        why.contains("unknown") && why.contains("a left and a right trial"),
        "{why}"
    );
    // Counted per rule: the lame demo thoroughbred and this horse.
    let by: Vec<(String, u64)> = r["excluded"]["by_reason"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["criterion"].as_str().unwrap().to_string(),
                c["count"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(by, vec![("soundness".to_string(), 2)], "{r}");
    assert_eq!(r["excluded"]["total"], 2);
    // Not required: ranked, and its headline says soundness is not checked.
    let r = matches(
        &app,
        json!({"rider": {"mass_kg": 45}, "needs": {"require_sound": false}}),
    )
    .await;
    let item = items(&r)
        .iter()
        .find(|i| i["horse"]["id"] == one_side.as_str())
        .expect("ranked");
    assert!(
        item["headline"]
            .as_str()
            .unwrap()
            .contains("Soundness not checked"),
        "{item}"
    );
    // One fitted trial: moderate confidence, said in the headline.
    assert_eq!(item["source"], "fitted");
    assert_eq!(item["confidence"], "moderate", "{item}");
    assert!(
        item["headline"]
            .as_str()
            .unwrap()
            .contains("one trial only"),
        "{item}"
    );
}

#[tokio::test]
async fn demo_horses_are_marked_in_every_answer_and_can_be_left_out() {
    let app = TestApp::demo().await;
    let r = matches(&app, json!({"rider": {"mass_kg": 50}, "needs": {}})).await;
    assert_eq!(items(&r).len(), 6);
    for i in items(&r) {
        assert_eq!(i["horse"]["demo"], true, "{i}");
        assert!(
            i["headline"].as_str().unwrap().contains("demo horse"),
            "{i}"
        );
    }
    assert_eq!(r["excluded"]["horses"][0]["demo"], true);
    let r = matches(
        &app,
        json!({"rider": {"mass_kg": 50}, "needs": {"exclude_demo": true}}),
    )
    .await;
    assert!(items(&r).is_empty(), "{r}");
    assert_eq!(r["excluded"]["total"], 7);
    let demo_count = r["excluded"]["by_reason"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["criterion"] == "demo")
        .expect("demo counted");
    assert_eq!(demo_count["count"], 7);
    // Without the demo there is no herd to place a horse in; the thresholds stand.
    assert_eq!(r["bands"]["horses"], 0, "{r}");
    assert_eq!(r["bands"]["dynamic_load_factor"]["lower"], 1.19, "{r}");
}

#[tokio::test]
async fn a_breed_template_prediction_has_low_confidence_in_its_summary() {
    let app = TestApp::demo().await;
    // No trial: its prediction is its breed's template.
    let t = app.horse("Template", "Thoroughbred", 500.0).await;
    app.run_jobs().await;
    let r = matches(
        &app,
        json!({"rider": {"mass_kg": 50}, "needs": {"require_sound": false}}),
    )
    .await;
    let item = items(&r)
        .iter()
        .find(|i| i["horse"]["id"] == t.as_str())
        .unwrap_or_else(|| panic!("template horse not ranked: {r}"));
    assert_eq!(item["source"], "breed_template");
    assert_eq!(item["confidence"], "low");
    let h = item["headline"].as_str().unwrap();
    assert!(
        h.contains("Low confidence: ") && h.contains("no trial of this horse"),
        "{h}"
    );
    // A demo horse with trials on both sides, fitted: high confidence, no caution.
    let fitted = items(&r)
        .iter()
        .find(|i| i["source"] == "fitted")
        .expect("a fitted horse");
    assert_eq!(fitted["confidence"], "high", "{fitted}");
    assert!(!fitted["headline"]
        .as_str()
        .unwrap()
        .contains(" confidence: "));
}

#[tokio::test]
async fn when_no_horse_passes_the_three_nearest_are_answered_each_with_the_rule_it_breaks() {
    let app = TestApp::demo().await;
    // 200 kg is above a fifth of every demo horse's mass, and no horse is at most 1 m tall.
    let r = matches(
        &app,
        json!({"rider": {"mass_kg": 200}, "needs": {"horse_height_m": {"max": 1.0}}}),
    )
    .await;
    assert!(items(&r).is_empty(), "{r}");
    let near = r["nearest"].as_array().expect("nearest");
    assert_eq!(near.len(), 3, "{r}");
    let broken = |n: &Value| n["reasons"].as_array().unwrap().len();
    // Fewest broken rules first.
    assert!(
        near.windows(2).all(|w| broken(&w[0]) <= broken(&w[1])),
        "{near:?}"
    );
    for n in near {
        assert_eq!(
            broken(n),
            2,
            "the load and the height, not the lame horse's three: {n}"
        );
        assert!(n["horse"]["name"].is_string());
    }
    // A horse in reach of the rider but too tall breaks that one rule only.
    let r = matches(
        &app,
        json!({"rider": {"mass_kg": 50}, "needs": {"horse_height_m": {"max": 1.0}, "require_sound": false}}),
    )
    .await;
    let near = r["nearest"].as_array().expect("nearest");
    assert_eq!(near.len(), 3);
    for n in near {
        assert_eq!(n["reasons"].as_array().unwrap().len(), 1, "{n}");
        assert_eq!(n["reasons"][0]["criterion"], "horse_height_m", "{n}");
        assert!(
            n["score"].is_number() && n["predicted"]["peak_force_n"].is_number(),
            "{n}"
        );
    }
    // A match with ranked horses answers no nearest.
    let r = matches(&app, json!({"rider": {"mass_kg": 50}, "needs": {}})).await;
    assert_eq!(r["nearest"], json!([]));
}

#[tokio::test]
async fn the_excluded_horses_are_all_counted_and_the_first_excluded_limit_listed() {
    let app = TestApp::demo().await;
    let r = matches(
        &app,
        json!({"rider": {"mass_kg": 100}, "needs": {}, "excluded_limit": 2}),
    )
    .await;
    let total = r["excluded"]["total"].as_u64().unwrap();
    assert_eq!(total + r["ranked_total"].as_u64().unwrap(), 7, "{r}");
    assert_eq!(r["excluded"]["limit"], 2);
    assert_eq!(
        r["excluded"]["horses"].as_array().unwrap().len(),
        2.min(total as usize)
    );
    let r = matches(
        &app,
        json!({"rider": {"mass_kg": 100}, "needs": {}, "excluded_limit": 0}),
    )
    .await;
    assert_eq!(r["excluded"]["horses"], json!([]));
    assert_eq!(r["excluded"]["total"].as_u64().unwrap(), total);
    let p = app
        .post_json(
            "/api/v1/matches",
            &json!({"rider": {"mass_kg": 60}, "excluded_limit": 501}),
        )
        .await
        .problem(422);
    assert!(p["errors"].to_string().contains("excluded_limit"), "{p}");
}

#[tokio::test]
async fn a_horse_that_misses_a_target_by_a_hair_says_misses_and_never_scores_one() {
    let app = TestApp::demo().await;
    let dlfs = herd_dlfs(&app).await;
    // A DLF ceiling just below the herd's lowest: every horse misses it, by a hair for
    // the lowest.
    let ceiling = dlfs[0] - 1e-6;
    let r = matches(
        &app,
        json!({"rider": {"mass_kg": 50}, "needs": {"dynamic_load_factor": {"max": ceiling}, "require_sound": false}}),
    )
    .await;
    for i in items(&r) {
        assert_eq!(i["meets_all_targets"], false, "{i}");
        assert!(i["score"].as_f64().unwrap() < 1.0, "{i}");
        assert!(
            i["headline"]
                .as_str()
                .unwrap()
                .starts_with("Misses the dynamic load factor target"),
            "{i}"
        );
        let d = i["predicted"]["dynamic_load_factor"].as_f64().unwrap();
        if d == dlfs[0] {
            assert_eq!(i["fit"], "fits_partly", "within 5 % of the ceiling: {i}");
        }
    }
    // A ceiling 0.2 below the lowest: every horse misses it by more than its tolerance (5 %
    // of the ceiling, under 0.05), so none fits, and none scores near a full match.
    let r = matches(
        &app,
        json!({"rider": {"mass_kg": 50}, "needs": {"dynamic_load_factor": {"max": dlfs[0] - 0.2}, "require_sound": false}}),
    )
    .await;
    assert!(!items(&r).is_empty());
    for i in items(&r) {
        assert_eq!(i["fit"], "does_not_fit", "{i}");
        assert!(i["score"].as_f64().unwrap() < 0.5, "{i}");
        assert!(
            i["headline"].as_str().unwrap().contains("well outside it"),
            "{i}"
        );
    }
}

#[tokio::test]
async fn matches_rank_exclude_and_reject_bad_requests_over_the_demo() {
    let app = TestApp::demo().await;
    let paso = demo_id(&app, "paso_fino", 368.0).await;
    let lame = demo_id(&app, "thoroughbred", 431.0).await;

    // Strong input (a floor above every horse): the nearest, i.e. the highest predicted
    // peaks, first. (Before the weight anchor, docs/model.md#weight-anchor, this was the paso fino, as in
    // the thesis's Table 2; anchored, every demo horse's 12 kg mean is the load's weight and
    // the order is that of the stride pattern's height, where QH H1 and the paso fino lie
    // within 0.3 % of each other.)
    let a = app
        .post_json(
            "/api/v1/matches",
            &json!({"rider": {"mass_kg": 60}, "needs": {"peak_force_n": {"min": 3000}, "require_sound": false}}),
        )
        .await;
    assert_eq!(a.status, 200, "{}", a.text());
    let r = a.json();
    assert_eq!(ranked(&r).len(), 7, "{r}");
    let peaks: Vec<f64> = r["items"]
        .as_array()
        .expect("items")
        .iter()
        .map(|i| i["predicted"]["peak_force_n"].as_f64().expect("a peak"))
        .collect();
    assert!(
        peaks.windows(2).all(|w| w[0] >= w[1]),
        "not by peak: {peaks:?}"
    );
    // Every peak is at least the 60 kg rider's weight (60 × 9.81 N).
    assert!(peaks.iter().all(|p| *p >= 60.0 * 9.81), "{peaks:?}");

    // 80 kg over 368 kg = 0.217 > 0.20: the paso fino is excluded by the load ratio.
    let r = app
        .post_json(
            "/api/v1/matches",
            &json!({"rider": {"mass_kg": 80}, "needs": {"require_sound": false}}),
        )
        .await
        .json();
    let excluded = r["excluded"]["horses"].as_array().expect("excluded");
    assert_eq!(excluded.len(), 1, "{r}");
    assert_eq!(excluded[0]["horse_id"], paso.as_str());
    assert_eq!(excluded[0]["reasons"][0]["criterion"], "load_ratio", "{r}");
    assert!(!ranked(&r).contains(&paso));

    // Soundness required (the default): the lame TB H3 is excluded for it.
    let r = app
        .post_json(
            "/api/v1/matches",
            &json!({"rider": {"mass_kg": 50}, "needs": {}}),
        )
        .await
        .json();
    let e = r["excluded"]["horses"]
        .as_array()
        .expect("excluded")
        .iter()
        .find(|e| e["horse_id"] == lame.as_str())
        .unwrap_or_else(|| panic!("TB H3 not excluded: {r}"))
        .clone();
    assert!(
        e["reasons"]
            .as_array()
            .expect("reasons")
            .iter()
            .any(|x| x["criterion"] == "soundness"),
        "{e}"
    );
    assert!(!ranked(&r).contains(&lame));
    assert_eq!(ranked(&r).len(), 6, "{r}");

    // A bad request: 422 naming the field, nothing changed.
    let before = app.fingerprint().await;
    let p = app
        .post_json(
            "/api/v1/matches",
            &json!({"rider": {"mass_kg": -5}, "needs": {}}),
        )
        .await
        .problem(422);
    assert!(p["errors"].to_string().contains("rider.mass_kg"), "{p}");
    let p = app
        .post_json(
            "/api/v1/matches",
            &json!({"rider": {"mass_kg": 60}, "needs": {"max_load_ratio": 3}}),
        )
        .await
        .problem(422);
    assert!(
        p["errors"].to_string().contains("needs.max_load_ratio"),
        "{p}"
    );
    assert_eq!(app.fingerprint().await, before);
}

#[tokio::test]
async fn matching_sees_a_horse_change_at_once() {
    let app = TestApp::demo().await;
    let paso = demo_id(&app, "paso_fino", 368.0).await;
    let req = json!({"rider": {"mass_kg": 60}, "needs": {"horse_height_m": {"max": 1.7}, "require_sound": false}});
    let r = app.post_json("/api/v1/matches", &req).await.json();
    assert!(ranked(&r).contains(&paso), "{r}");
    // Taller than the rider's limit: excluded for height on the next query (the
    // in-memory candidates follow the database's change counter).
    app.patch_json(&format!("/api/v1/horses/{paso}"), &json!({"height_m": 1.8}))
        .await;
    let r = app.post_json("/api/v1/matches", &req).await.json();
    assert!(!ranked(&r).contains(&paso), "{r}");
    let why = r["excluded"]["horses"]
        .as_array()
        .expect("excluded")
        .iter()
        .find(|e| e["horse_id"] == paso.as_str())
        .unwrap_or_else(|| panic!("paso fino not excluded: {r}"));
    assert!(why.to_string().contains("height"), "{why}");
}
