//! The score by hand: each criterion's closeness, the score and shares, ties, unknown height
//! and soundness, every failed hard criterion listed, invalid requests naming their
//! fields, and the answer's JSON in the shape of docs/api.md.

use std::collections::{BTreeMap, BTreeSet};

use approx::assert_relative_eq;
use horseback::model::matching::{Criterion, Fit, Target};
use horseback::model::prediction::PredictionSource;
use horseback::model::G_M_S2;
use horseback::requests::matching::{MatchRequest, Needs, Rider};

use super::{cand, ids, numbers, request, run_match, t};

#[test]
fn the_criterion_score_is_one_inside_and_one_over_one_plus_distance_over_tolerance_outside() {
    // docs/model.md#matching: c = 1 / (1 + d / t), t = 5 % of the bound missed.
    let band = Target {
        min: Some(100.0),
        max: Some(200.0),
    };
    assert_eq!(band.score(150.0), 1.0);
    assert_eq!(band.score(100.0), 1.0);
    assert_relative_eq!(band.score(210.0), 0.5, epsilon = 1e-15); // d = 10, t = 10
    assert_relative_eq!(band.score(95.0), 0.5, epsilon = 1e-15); // d = 5, t = 5
    assert_relative_eq!(band.score(300.0), 1.0 / 11.0, epsilon = 1e-15); // d = 100, t = 10
    let at_least = Target {
        min: Some(100.0),
        max: None,
    };
    assert_relative_eq!(at_least.score(90.0), 1.0 / 3.0, epsilon = 1e-15); // d = 10, t = 5
    assert_eq!(at_least.score(1e6), 1.0);
    let exact = Target {
        min: Some(2.0),
        max: Some(2.0),
    };
    assert_relative_eq!(exact.score(3.0), 1.0 / 11.0, epsilon = 1e-15); // d = 1, t = 0.1
    let at_most_zero = Target {
        min: None,
        max: Some(0.0),
    };
    assert_relative_eq!(at_most_zero.score(0.05), 0.5, epsilon = 1e-15); // bound 0: t = 0.05
}

#[test]
fn the_score_counts_the_targets_met_and_the_worst_miss_and_the_shares_add_up_to_it() {
    // 50 kg rider; DLF 1.2 → peak 1.2 · 50 · 9.81 = 588.6 N; range 60 N at 12 kg → 250 N.
    let c = cand(
        "a",
        "Arab",
        450.0,
        Some(1.5),
        Some(numbers(PredictionSource::Fitted, 1.2, 60.0, 0.9)),
        Some(1.0),
    );
    let needs = Needs {
        peak_force_n: t(Some(700.0), Some(800.0)), // d = 111.4, t = 5 % of 700 = 35
        range_n: t(None, Some(300.0)),             // inside
        ..Needs::default()
    };
    let r = run_match(&request(50.0, needs), &[c]).unwrap();
    let item = &r.items[0];
    assert_relative_eq!(
        item.predicted.peak_force_n,
        1.2 * 50.0 * G_M_S2,
        epsilon = 1e-9
    );
    assert_relative_eq!(item.predicted.range_n, 60.0 * 50.0 / 12.0, epsilon = 1e-9);
    let c_peak = 1.0 / (1.0 + (700.0 - 588.6) / 35.0);
    // One of two met, plus the closeness of the one miss, over two.
    assert_relative_eq!(item.score, (1.0 + c_peak) / 2.0, epsilon = 1e-9);
    let share_sum: f64 = item.checks.iter().map(|c| c.share).sum();
    assert_relative_eq!(share_sum, item.score, epsilon = 1e-12);
    let peak = item
        .checks
        .iter()
        .find(|c| c.criterion == Criterion::PeakForceN)
        .unwrap();
    assert_eq!(peak.pass, Some(false));
    assert_relative_eq!(peak.share, c_peak / 2.0, epsilon = 1e-9);
    assert_relative_eq!(peak.missed_by.unwrap(), 700.0 - 588.6, epsilon = 1e-9);
    assert_relative_eq!(peak.tolerance.unwrap(), 35.0, epsilon = 1e-12);
    assert_eq!(item.fit, Some(Fit::FitsPartly), "meets the range");
    assert!(
        item.headline.contains("by 111 N, well outside it"),
        "{}",
        item.headline
    );
    assert!(item
        .checks
        .iter()
        .any(|c| c.criterion == Criterion::LoadRatio && c.hard && c.pass == Some(true)));
    assert!(r.assumption.contains("linearly"));
}

#[test]
fn the_worst_of_two_misses_sets_the_score() {
    // DLF 1.2 for a 50 kg rider: peak 588.6 N. Peak wanted at most 580 (d = 8.6, t = 29:
    // just outside); DLF wanted at most 1.1 (d = 0.1, t = 0.055: well outside).
    let c = cand(
        "a",
        "Arab",
        450.0,
        None,
        Some(numbers(PredictionSource::Fitted, 1.2, 60.0, 0.9)),
        Some(1.0),
    );
    let needs = Needs {
        peak_force_n: t(None, Some(580.0)),
        dynamic_load_factor: t(None, Some(1.1)),
        ..Needs::default()
    };
    let item = &run_match(&request(50.0, needs), &[c]).unwrap().items[0];
    let c_dlf = 1.0 / (1.0 + 0.1 / 0.055);
    assert_relative_eq!(item.score, c_dlf / 2.0, epsilon = 1e-9);
    assert_eq!(
        item.fit,
        Some(Fit::DoesNotFit),
        "meets none, one well outside"
    );
    let share_sum: f64 = item.checks.iter().map(|c| c.share).sum();
    assert_relative_eq!(share_sum, item.score, epsilon = 1e-12);
}

#[test]
fn ties_are_broken_by_the_confidence_of_the_source_then_by_id() {
    let same = |id: &str, s| {
        cand(
            id,
            "Arab",
            450.0,
            None,
            Some(numbers(s, 1.2, 60.0, 0.9)),
            Some(1.0),
        )
    };
    let cands = vec![
        same("a", PredictionSource::BreedTemplate),
        same("d", PredictionSource::Fitted),
        same("b", PredictionSource::BreedMass),
        same("c", PredictionSource::Fitted),
    ];
    let r = run_match(
        &request(
            50.0,
            Needs {
                peak_force_n: t(Some(2000.0), None),
                ..Needs::default()
            },
        ),
        &cands,
    )
    .unwrap();
    assert_eq!(ids(&r), vec!["c", "d", "b", "a"]);
}

#[test]
fn unknown_height_flags_a_horse_but_unknown_soundness_excludes_it_while_soundness_is_required() {
    let p = || Some(numbers(PredictionSource::Fitted, 1.2, 60.0, 0.9));
    let cands = vec![
        cand("no_height", "Arab", 450.0, None, p(), Some(1.0)),
        cand("unknown", "Arab", 450.0, Some(1.50), p(), None),
        cand("short", "Arab", 450.0, Some(1.30), p(), Some(1.0)),
        cand("lame", "Arab", 450.0, Some(1.50), p(), Some(9.0)),
    ];
    let needs = Needs {
        horse_height_m: t(Some(1.40), Some(1.60)),
        ..Needs::default()
    };
    let r = run_match(&request(50.0, needs.clone()), &cands).unwrap();
    assert_eq!(ids(&r), vec!["no_height"]);
    let height = r.items[0]
        .checks
        .iter()
        .find(|c| c.criterion == Criterion::HorseHeightM)
        .unwrap();
    assert_eq!((height.pass, height.value), (None, None));
    let reasons: BTreeMap<&str, Vec<&horseback::model::matching::Reason>> = r
        .excluded
        .horses
        .iter()
        .map(|e| (e.horse_id.as_str(), e.reasons.iter().collect()))
        .collect();
    assert_eq!(reasons["short"].len(), 1);
    assert_eq!(reasons["short"][0].criterion, Criterion::HorseHeightM);
    assert_eq!(reasons["lame"][0].criterion, Criterion::Soundness);
    // Unknown soundness: excluded, and the reason says what to record.
    assert_eq!(reasons["unknown"].len(), 1);
    assert_eq!(reasons["unknown"][0].criterion, Criterion::Soundness);
    let why = &reasons["unknown"][0].message;
    assert!(
        why.contains("unknown") && why.contains("a left and a right trial"),
        "{why}"
    );
    // Soundness not required: the lame and the unchecked horse are ranked, and their
    // headlines say so.
    let needs = Needs {
        require_sound: Some(false),
        ..needs
    };
    let r = run_match(&request(50.0, needs), &cands).unwrap();
    let by_id: BTreeMap<&str, &str> = r
        .items
        .iter()
        .map(|i| (i.horse.id.as_str(), i.headline.as_str()))
        .collect();
    assert!(
        by_id["lame"].contains("possibly unsound"),
        "{}",
        by_id["lame"]
    );
    assert!(
        by_id["unknown"].contains("Soundness not checked"),
        "{}",
        by_id["unknown"]
    );
}

#[test]
fn every_failed_hard_criterion_is_listed() {
    let c = cand("x", "Arab", 300.0, Some(1.2), None, Some(10.0));
    let needs = Needs {
        breeds: Some(vec!["Quarter Horse".into()]),
        horse_height_m: t(Some(1.4), None),
        ..Needs::default()
    };
    let r = run_match(&request(90.0, needs), &[c]).unwrap();
    let got: Vec<Criterion> = r.excluded.horses[0]
        .reasons
        .iter()
        .map(|r| r.criterion)
        .collect();
    assert_eq!(
        got,
        vec![
            Criterion::Prediction,
            Criterion::LoadRatio,
            Criterion::Breed,
            Criterion::Soundness,
            Criterion::HorseHeightM
        ]
    );
    assert!(
        r.excluded.horses[0].reasons[1].message.contains("0.300"),
        "{}",
        r.excluded.horses[0].reasons[1].message
    );
}

#[test]
fn invalid_requests_name_their_fields() {
    let bad = MatchRequest {
        rider: Rider {
            mass_kg: 0.0,
            height_m: Some(3.0),
        },
        needs: Needs {
            peak_force_n: t(Some(500.0), Some(400.0)),
            range_n: t(Some(-1.0), None),
            max_load_ratio: Some(1.5),
            breeds: Some(vec![]),
            sources: Some(vec![]),
            ..Needs::default()
        },
        limit: Some(501),
        excluded_limit: Some(501),
    };
    let err = run_match(&bad, &[]).unwrap_err();
    let fields: BTreeSet<String> = err
        .problems
        .iter()
        .filter_map(|p| p.field.clone())
        .collect();
    for f in [
        "rider.mass_kg",
        "rider.height_m",
        "needs.peak_force_n.min",
        "needs.range_n.min",
        "needs.max_load_ratio",
        "needs.breeds",
        "needs.sources",
        "limit",
        "excluded_limit",
    ] {
        assert!(fields.contains(f), "{f} missing from {fields:?}");
    }
    assert!(run_match(&request(250.0, Needs::default()), &[]).is_ok());
    assert!(run_match(&request(250.1, Needs::default()), &[]).is_err());
    // A misspelt need is refused, not ignored.
    let typo = r#"{"rider": {"mass_kg": 50}, "needs": {"peak_force": {"min": 1}}}"#;
    assert!(serde_json::from_str::<MatchRequest>(typo).is_err());
    let ok = r#"{"rider": {"mass_kg": 50}, "needs": {"sources": ["fitted", "breed_mass"], "breeds": ["paso fino"]}}"#;
    let req: MatchRequest = serde_json::from_str(ok).unwrap();
    assert_eq!(req.needs.sources.as_ref().unwrap().len(), 2);
}

#[test]
fn the_answer_serialises_to_the_shape_of_api_md() {
    let cands = vec![
        cand(
            "a",
            "Arab",
            450.0,
            Some(1.5),
            Some(numbers(PredictionSource::BreedMass, 1.2, 60.0, 0.9)),
            Some(1.0),
        ),
        cand(
            "b",
            "Arab",
            250.0,
            Some(1.5),
            Some(numbers(PredictionSource::Fitted, 1.2, 60.0, 0.9)),
            Some(1.0),
        ),
    ];
    let needs = Needs {
        peak_force_n: t(Some(500.0), None),
        ..Needs::default()
    };
    let v = serde_json::to_value(run_match(&request(60.0, needs), &cands).unwrap()).unwrap();
    let item = &v["items"][0];
    assert_eq!(item["horse"]["id"], "a");
    assert_eq!(item["source"], "breed_mass");
    for k in [
        "peak_force_n",
        "range_n",
        "dynamic_load_factor",
        "stride_frequency_hz",
    ] {
        assert!(item["predicted"][k].is_number(), "predicted.{k}");
    }
    assert_eq!(item["checks"][0]["criterion"], "peak_force_n");
    assert_eq!(item["checks"][0]["target"]["min"], 500.0);
    assert_eq!(item["checks"][0]["pass"], true);
    assert!(item["score"].is_number());
    assert_eq!(v["excluded"]["horses"][0]["horse_id"], "b");
    assert_eq!(
        v["excluded"]["horses"][0]["reasons"][0]["criterion"],
        "load_ratio"
    );
    assert_eq!(v["excluded"]["total"], 1);
    assert_eq!(
        v["excluded"]["by_reason"],
        serde_json::json!([{"criterion": "load_ratio", "count": 1}])
    );
    assert!(v["assumption"].as_str().unwrap().contains("linearly"));
}
