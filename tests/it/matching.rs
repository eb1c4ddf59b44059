//! Horse–rider matching: the score formula by hand, validation, properties of the
//! ranking (proptest), and scenarios on the demo's seven thesis horses that a therapist
//! would recognise.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::OnceLock;

use approx::assert_relative_eq;
use horseback::demo::demo_set;
use horseback::ingest::{parse_csv, IngestOptions};
use horseback::model::matching::{Candidates, Criterion, HorseCandidate, PredictedNumbers, Target};
use horseback::model::prediction::{
    breed_models, predict, symmetry, HorseData, PredictionSource, Symmetry,
};
use horseback::model::reference::{breed_key, THESIS_HORSES};
use horseback::model::G_M_S2;
use horseback::pipeline::{process, ProcessOptions};
use horseback::problem::InvalidInput;
use horseback::requests::matching::{MatchRequest, MatchResponse, Needs, Rider, TargetIn};
use proptest::prelude::*;

/// The service's match over these candidates, in whatever order they come (the service
/// packs them into [`Candidates`] once when it loads them).
fn run_match(req: &MatchRequest, cands: &[HorseCandidate]) -> Result<MatchResponse, InvalidInput> {
    horseback::requests::matching::run_match(req, &Candidates::new(cands.to_vec()))
}

const BREEDS: [&str; 3] = ["Thoroughbred", "Quarter Horse", "Paso Fino"];
const SOURCES: [PredictionSource; 3] = [
    PredictionSource::Fitted,
    PredictionSource::BreedMass,
    PredictionSource::BreedTemplate,
];

fn sym(si_pct: f64) -> Symmetry {
    Symmetry {
        si_fore_pct: Some(si_pct),
        si_hind_pct: Some(0.0),
        left_fore_peak_n: 3000.0,
        right_fore_peak_n: 3000.0,
        left_hind_peak_n: 2000.0,
        right_hind_peak_n: 2000.0,
        left_trials: 1,
        right_trials: 1,
        possibly_unsound: si_pct > 5.0,
        si_max_pct: Some(si_pct),
        note: format!("SI {si_pct}%"),
    }
}

fn numbers(
    source: PredictionSource,
    dlf: f64,
    range_at_12_kg_n: f64,
    stride_frequency_hz: f64,
) -> PredictedNumbers {
    PredictedNumbers {
        source,
        peak_force_n: dlf * 12.0 * G_M_S2,
        load_kg: 12.0,
        dynamic_load_factor: dlf,
        range_n: range_at_12_kg_n,
        stride_frequency_hz,
        peak_force_sd_n: None,
        range_sd_n: None,
        dynamic_load_factor_sd: None,
        stride_frequency_sd_hz: None,
        own_trials: 2,
    }
}

fn cand(
    id: &str,
    breed: &str,
    mass_kg: f64,
    height_m: Option<f64>,
    p: Option<PredictedNumbers>,
    si: Option<f64>,
) -> HorseCandidate {
    HorseCandidate {
        horse_id: id.to_string(),
        name: format!("Horse {id}"),
        breed: breed.to_string(),
        breed_key: breed_key(breed),
        mass_kg,
        height_m,
        prediction: p,
        symmetry: si.map(sym),
        demo: false,
    }
}

fn request(rider_mass_kg: f64, needs: Needs) -> MatchRequest {
    MatchRequest {
        rider: Rider {
            mass_kg: rider_mass_kg,
            height_m: None,
        },
        needs,
        limit: Some(500),
        excluded_limit: None,
    }
}

fn t(min: Option<f64>, max: Option<f64>) -> Option<TargetIn> {
    Some(TargetIn { min, max })
}

fn ids(r: &MatchResponse) -> Vec<&str> {
    r.items.iter().map(|i| i.horse.id.as_str()).collect()
}

#[test]
fn the_criterion_score_is_one_inside_and_one_over_one_plus_distance_over_width_outside() {
    let band = Target {
        min: Some(100.0),
        max: Some(200.0),
    };
    assert_eq!(band.score(150.0), 1.0);
    assert_eq!(band.score(100.0), 1.0);
    assert_relative_eq!(band.score(300.0), 0.5, epsilon = 1e-15); // d = 100, w = 100
    assert_relative_eq!(band.score(50.0), 1.0 / 1.5, epsilon = 1e-15);
    let at_least = Target {
        min: Some(100.0),
        max: None,
    };
    assert_relative_eq!(at_least.score(50.0), 1.0 / 1.5, epsilon = 1e-15); // w = |min|
    assert_eq!(at_least.score(1e6), 1.0);
    let exact = Target {
        min: Some(2.0),
        max: Some(2.0),
    };
    assert_relative_eq!(exact.score(3.0), 1.0 / 1.5, epsilon = 1e-15); // zero width: w = |bound|
    let at_most_zero = Target {
        min: None,
        max: Some(0.0),
    };
    assert_relative_eq!(at_most_zero.score(1.0), 0.5, epsilon = 1e-15); // bound 0: w = 1
}

#[test]
fn the_score_is_the_mean_of_the_criteria_and_the_shares_add_up_to_it() {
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
        peak_force_n: t(Some(700.0), Some(800.0)), // d = 111.4, w = 100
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
    let c_peak = 1.0 / (1.0 + (700.0 - 588.6) / 100.0);
    assert_relative_eq!(item.score, (c_peak + 1.0) / 2.0, epsilon = 1e-9);
    let share_sum: f64 = item.checks.iter().map(|c| c.share).sum();
    assert_relative_eq!(share_sum, item.score, epsilon = 1e-12);
    let peak = item
        .checks
        .iter()
        .find(|c| c.criterion == Criterion::PeakForceN)
        .unwrap();
    assert_eq!(peak.pass, Some(false));
    assert_relative_eq!(peak.share, c_peak / 2.0, epsilon = 1e-9);
    assert!(item
        .checks
        .iter()
        .any(|c| c.criterion == Criterion::LoadRatio && c.hard && c.pass == Some(true)));
    assert!(r.assumption.contains("linearly"));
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

// ---------------------------------------------------------------- properties

fn candidate() -> impl Strategy<Value = HorseCandidate> {
    let prediction =
        prop::option::weighted(0.9, (0..3usize, 0.3..2.5f64, 5.0..120.0f64, 0.6..1.1f64));
    (
        250.0..750.0f64,
        prop::option::weighted(0.8, 1.2..1.9f64),
        0..3usize,
        prediction,
        prop::option::weighted(0.7, 0.0..12.0f64),
    )
        .prop_map(|(mass, height, b, p, si)| {
            let p = p.map(|(s, dlf, range, f)| numbers(SOURCES[s], dlf, range, f));
            cand("", BREEDS[b], mass, height, p, si)
        })
}

fn candidates() -> impl Strategy<Value = Vec<HorseCandidate>> {
    prop::collection::vec(candidate(), 0..40).prop_map(|mut v| {
        for (i, c) in v.iter_mut().enumerate() {
            c.horse_id = format!("h{i:03}");
        }
        v
    })
}

fn target_in(lo: f64, hi: f64) -> impl Strategy<Value = Option<TargetIn>> {
    prop::option::of((prop::option::of(lo..hi), prop::option::of(lo..hi))).prop_map(|t| {
        t.map(|(a, b)| match (a, b) {
            (Some(a), Some(b)) => TargetIn {
                min: Some(a.min(b)),
                max: Some(a.max(b)),
            },
            (a, b) => TargetIn { min: a, max: b },
        })
    })
}

fn subset<T: Clone + std::fmt::Debug + 'static>(
    all: &'static [T],
) -> impl Strategy<Value = Option<Vec<T>>> {
    prop::option::of(prop::sample::subsequence(all.to_vec(), 1..=all.len()))
}

fn match_request() -> impl Strategy<Value = MatchRequest> {
    (
        20.0..120.0f64,
        (
            target_in(100.0, 2500.0),
            target_in(0.3, 2.5),
            target_in(10.0, 500.0),
            target_in(0.6, 1.1),
            target_in(1.2, 1.9),
        ),
        prop::option::of(0.1..0.3f64),
        subset(&BREEDS),
        prop::option::of(any::<bool>()),
        subset(&SOURCES),
    )
        .prop_map(
            |(m, (peak, dlf, range, freq, height), ratio, breeds, sound, sources)| {
                request(
                    m,
                    Needs {
                        peak_force_n: peak,
                        dynamic_load_factor: dlf,
                        range_n: range,
                        stride_frequency_hz: freq,
                        horse_height_m: height,
                        max_load_ratio: ratio,
                        breeds: breeds.map(|b| b.iter().map(|s| s.to_string()).collect()),
                        require_sound: sound,
                        sources,
                        ..Needs::default()
                    },
                )
            },
        )
}

/// The hard criteria, written out again from docs/model.md#matching and the module docs.
fn violates_a_hard_criterion(c: &HorseCandidate, req: &MatchRequest) -> bool {
    let n = &req.needs;
    let Some(p) = &c.prediction else { return true };
    let too_heavy = req.rider.mass_kg / c.mass_kg > n.max_load_ratio.unwrap_or(0.2);
    let breed = n
        .breeds
        .as_ref()
        .is_some_and(|b| !b.iter().any(|x| breed_key(x) == c.breed_key));
    let source = n.sources.as_ref().is_some_and(|s| !s.contains(&p.source));
    // Soundness required: a flagged horse, and one whose soundness is unknown.
    let lame = n.require_sound.unwrap_or(true)
        && c.symmetry
            .as_ref()
            .is_none_or(|s| s.si_max_pct.unwrap() > 5.0);
    let height = match (n.horse_height_m, c.height_m) {
        (Some(t), Some(h)) => t.min.is_some_and(|lo| h < lo) || t.max.is_some_and(|hi| h > hi),
        _ => false,
    };
    too_heavy || breed || source || lame || height
}

fn score_of(r: &MatchResponse, id: &str) -> Option<(usize, f64)> {
    r.items
        .iter()
        .position(|i| i.horse.id == id)
        .map(|k| (k, r.items[k].score))
}

proptest! {
    #[test]
    fn no_horse_that_violates_a_hard_criterion_is_ranked_and_every_exclusion_is_justified(
        cands in candidates(), req in match_request()
    ) {
        let r = run_match(&req, &cands).unwrap();
        let by_id: BTreeMap<&str, &HorseCandidate> = cands.iter().map(|c| (c.horse_id.as_str(), c)).collect();
        for item in &r.items {
            prop_assert!(!violates_a_hard_criterion(by_id[item.horse.id.as_str()], &req), "{} ranked", item.horse.id);
            prop_assert!((0.0..=1.0).contains(&item.score));
            let shares: f64 = item.checks.iter().map(|c| c.share).sum();
            if item.checks.iter().any(|c| !c.hard) {
                prop_assert!((shares - item.score).abs() < 1e-12);
            } else {
                prop_assert_eq!(item.score, 1.0, "no soft target: every ranked horse scores 1");
            }
        }
        prop_assert_eq!(r.excluded.total, r.excluded.horses.len());
        for e in &r.excluded.horses {
            prop_assert!(violates_a_hard_criterion(by_id[e.horse_id.as_str()], &req), "{} excluded", e.horse_id);
            prop_assert!(!e.reasons.is_empty());
        }
    }

    #[test]
    fn every_horse_is_ranked_or_excluded_never_both(cands in candidates(), req in match_request()) {
        let r = run_match(&req, &cands).unwrap();
        let ranked: Vec<&str> = r.items.iter().map(|i| i.horse.id.as_str()).collect();
        let excluded: Vec<&str> = r.excluded.horses.iter().map(|e| e.horse_id.as_str()).collect();
        let mut all: Vec<&str> = ranked.iter().chain(&excluded).copied().collect();
        all.sort();
        let mut expected: Vec<&str> = cands.iter().map(|c| c.horse_id.as_str()).collect();
        expected.sort();
        prop_assert_eq!(all, expected);
        prop_assert_eq!(r.ranked_total, ranked.len());
    }

    #[test]
    fn identical_requests_give_identical_answers_whatever_the_candidate_order(
        cands in candidates(), req in match_request(), seed in any::<u64>()
    ) {
        let a = run_match(&req, &cands).unwrap();
        let b = run_match(&req, &cands).unwrap();
        prop_assert_eq!(&a, &b);
        // The database may hand the candidates over in any order.
        let mut shuffled = cands.clone();
        let n = shuffled.len();
        for i in (1..n).rev() {
            shuffled.swap(i, (seed.wrapping_mul(6364136223846793005).wrapping_add(i as u64) % (i as u64 + 1)) as usize);
        }
        let c = run_match(&req, &shuffled).unwrap();
        prop_assert_eq!(&a.items, &c.items);
        let sorted = |r: &MatchResponse| {
            let mut v = r.excluded.horses.clone();
            v.sort_by(|x, y| x.horse_id.cmp(&y.horse_id));
            v
        };
        prop_assert_eq!(sorted(&a), sorted(&c));
    }

    #[test]
    fn moving_a_horses_metric_toward_its_target_never_lowers_its_score_or_its_rank(
        cands in candidates(), req in match_request(), pick in any::<prop::sample::Index>(),
        criterion in 0..4usize, lambda in 0.0..=1.0f64
    ) {
        let mut req = req;
        let m = req.rider.mass_kg;
        let n = &mut req.needs;
        // Peak force and DLF are one metric for a given rider (peak = DLF·m·g): move one
        // with the other's target removed. Give the moved criterion a target.
        let default_target = t(Some(0.9), Some(1.1));
        match criterion {
            0 => { n.dynamic_load_factor = None; n.peak_force_n = n.peak_force_n.or(t(Some(600.0), Some(900.0))); }
            1 => { n.peak_force_n = None; n.dynamic_load_factor = n.dynamic_load_factor.or(default_target); }
            2 => n.range_n = n.range_n.or(t(Some(100.0), Some(200.0))),
            _ => n.stride_frequency_hz = n.stride_frequency_hz.or(t(Some(0.8), Some(0.9))),
        }
        let before = run_match(&req, &cands).unwrap();
        prop_assume!(!before.items.is_empty());
        let id = before.items[pick.index(before.items.len())].horse.id.clone();
        let (rank0, score0) = score_of(&before, &id).unwrap();

        let mut moved = cands.clone();
        let c = moved.iter_mut().find(|c| c.horse_id == id).unwrap();
        let p = c.prediction.as_mut().unwrap();
        let toward = |v: f64, t: TargetIn| {
            let goal = match (t.min, t.max) {
                (Some(lo), _) if v < lo => lo,
                (_, Some(hi)) if v > hi => hi,
                _ => v,
            };
            v + lambda * (goal - v)
        };
        let scale = m / p.load_kg; // rider force per force at the prediction's load
        match criterion {
            0 => {
                let peak = toward(p.dynamic_load_factor * m * G_M_S2, req.needs.peak_force_n.unwrap());
                p.dynamic_load_factor = peak / (m * G_M_S2);
            }
            1 => p.dynamic_load_factor = toward(p.dynamic_load_factor, req.needs.dynamic_load_factor.unwrap()),
            2 => p.range_n = toward(p.range_n * scale, req.needs.range_n.unwrap()) / scale,
            _ => p.stride_frequency_hz = toward(p.stride_frequency_hz, req.needs.stride_frequency_hz.unwrap()),
        }
        let after = run_match(&req, &moved).unwrap();
        let (rank1, score1) = score_of(&after, &id).unwrap();
        // Division and multiplication by the rider's scale can cost an ulp either way.
        prop_assert!(score1 >= score0 - 1e-12, "score {score0} → {score1}");
        if score1 >= score0 {
            prop_assert!(rank1 <= rank0, "rank {rank0} → {rank1}");
        }
    }
}

// ---------------------------------------------------------------- the demo's horses

/// The demo's seven thesis horses through the pipeline, prediction and symmetry, as
/// candidates (ids `tb_h1` … `pf_h1`); computed once.
fn demo_candidates() -> &'static Vec<HorseCandidate> {
    static CANDIDATES: OnceLock<Vec<HorseCandidate>> = OnceLock::new();
    CANDIDATES.get_or_init(|| {
        let horses: Vec<HorseData> = demo_set()
            .iter()
            .enumerate()
            .map(|(i, h)| {
                let t = &THESIS_HORSES[i];
                let id = format!("{}_{}", short(t.breed), t.label.to_lowercase());
                let trials = h
                    .trials
                    .iter()
                    .enumerate()
                    .map(|(k, d)| {
                        let meta: BTreeMap<String, String> = d.metadata.iter().cloned().collect();
                        let trial = parse_csv(d.csv.as_bytes(), &meta, &IngestOptions::default())
                            .expect("demo trials parse");
                        let r = process(&trial, &ProcessOptions::new(h.mass_kg))
                            .expect("demo trials process");
                        r.summary(format!("{id}_t{k}"))
                    })
                    .collect();
                HorseData {
                    id,
                    name: h.name.clone(),
                    breed: h.breed.clone(),
                    mass_kg: h.mass_kg,
                    height_m: Some(h.height_m),
                    trials,
                    recordings: Vec::new(),
                }
            })
            .collect();
        let models = breed_models(&horses);
        horses
            .iter()
            .map(|h| {
                let p = predict(h, &models, &horses, None).expect("every demo horse has trials");
                HorseCandidate {
                    horse_id: h.id.clone(),
                    name: h.name.clone(),
                    breed: h.breed.clone(),
                    breed_key: breed_key(&h.breed),
                    mass_kg: h.mass_kg,
                    height_m: h.height_m,
                    prediction: PredictedNumbers::from_prediction(&p),
                    symmetry: symmetry(h),
                    demo: true,
                }
            })
            .collect()
    })
}

fn short(breed: &str) -> &'static str {
    match breed {
        "Thoroughbred" => "tb",
        "Quarter Horse" => "qh",
        _ => "pf",
    }
}

#[test]
fn the_demo_horses_are_all_predicted_from_their_own_fits_and_only_tb_h3_is_asymmetric() {
    for c in demo_candidates() {
        let p = c.prediction.as_ref().unwrap();
        let s = c.symmetry.as_ref().expect("left and right trials");
        eprintln!(
            "{}: peak {:.1} N at 12 kg (DLF {:.3}), range {:.1} N, stride {:.3} Hz, SI fore {:.1}% hind {:.1}%",
            c.horse_id,
            p.peak_force_n,
            p.dynamic_load_factor,
            p.range_n,
            p.stride_frequency_hz,
            s.si_fore_pct.unwrap(),
            s.si_hind_pct.unwrap()
        );
        assert_eq!(p.source, PredictionSource::Fitted, "{}", c.horse_id);
        assert_eq!(
            s.possibly_unsound,
            c.horse_id == "tb_h3",
            "{}: {}",
            c.horse_id,
            s.note
        );
    }
}

/// The demo horses' ids by their predicted dynamic load factor, highest first.
fn demo_ids_by_dlf_descending() -> Vec<&'static str> {
    let mut v: Vec<(&str, f64)> = demo_candidates()
        .iter()
        .map(|c| {
            (
                c.horse_id.as_str(),
                c.prediction.as_ref().unwrap().dynamic_load_factor,
            )
        })
        .collect();
    v.sort_by(|a, b| b.1.total_cmp(&a.1));
    v.into_iter().map(|(id, _)| id).collect()
}

#[test]
fn a_rider_who_needs_strong_input_gets_the_horses_in_falling_order_of_their_load_factor() {
    // "As strong as possible": a floor above every horse, so the score falls with the
    // distance below it, and for one rider the peak is DLF · m · g. (The thesis's Table 2
    // put the paso fino first by its absolute peak, 153.5 N; with the weight anchor the
    // absolute peak no longer carries the unanchored offset, and the demo's QH H1 and
    // paso fino lie within 0.3 % of each other.) Soundness not required: all seven.
    let needs = Needs {
        peak_force_n: t(Some(3000.0), None),
        require_sound: Some(false),
        ..Needs::default()
    };
    let r = run_match(&request(60.0, needs), demo_candidates()).unwrap();
    assert_eq!(r.items.len(), 7);
    assert_eq!(ids(&r), demo_ids_by_dlf_descending());
    for i in &r.items {
        assert!(
            i.predicted.peak_force_n >= 60.0 * G_M_S2,
            "{}: below the rider's weight",
            i.horse.id
        );
    }
}

#[test]
fn a_rider_who_needs_gentle_input_gets_the_strongest_horse_last() {
    let needs = Needs {
        peak_force_n: t(None, Some(100.0)),
        require_sound: Some(false),
        ..Needs::default()
    };
    let r = run_match(&request(60.0, needs), demo_candidates()).unwrap();
    let mut rising = demo_ids_by_dlf_descending();
    rising.reverse();
    assert_eq!(ids(&r), rising);
}

#[test]
fn an_80_kg_rider_is_too_heavy_for_the_368_kg_paso_fino_by_the_load_ratio() {
    // 80 / 368 = 0.217 > 0.20; the next lightest, TB H3 at 431 kg: 80 / 431 = 0.186.
    let r = run_match(
        &request(
            80.0,
            Needs {
                require_sound: Some(false),
                ..Needs::default()
            },
        ),
        demo_candidates(),
    )
    .unwrap();
    assert_eq!(r.excluded.horses.len(), 1);
    let e = &r.excluded.horses[0];
    assert_eq!(e.horse_id, "pf_h1");
    assert_eq!(e.reasons.len(), 1);
    assert_eq!(e.reasons[0].criterion, Criterion::LoadRatio);
    assert!(
        e.reasons[0].message.contains("0.217"),
        "{}",
        e.reasons[0].message
    );
    assert!(ids(&r).contains(&"tb_h3"));
    // A 90 kg rider: 90/431 = 0.209 excludes TB H3 too, 90/454 = 0.198 not QH H1.
    let r = run_match(
        &request(
            90.0,
            Needs {
                require_sound: Some(false),
                ..Needs::default()
            },
        ),
        demo_candidates(),
    )
    .unwrap();
    let out: BTreeSet<&str> = r
        .excluded
        .horses
        .iter()
        .map(|e| e.horse_id.as_str())
        .collect();
    assert_eq!(out, BTreeSet::from(["pf_h1", "tb_h3"]));
}

#[test]
fn the_lame_thoroughbred_is_excluded_when_soundness_is_required() {
    let r = run_match(&request(50.0, Needs::default()), demo_candidates()).unwrap();
    assert_eq!(r.excluded.horses.len(), 1);
    assert_eq!(r.excluded.horses[0].horse_id, "tb_h3");
    assert_eq!(
        r.excluded.horses[0].reasons[0].criterion,
        Criterion::Soundness
    );
    assert!(r.excluded.horses[0].reasons[0]
        .message
        .contains("possibly unsound"));
    assert_eq!(r.items.len(), 6);
    // Every ranked horse shows its soundness check with its index.
    for i in &r.items {
        let s = i
            .checks
            .iter()
            .find(|c| c.criterion == Criterion::Soundness)
            .unwrap();
        assert_eq!(s.pass, Some(true));
        assert!(s.value.unwrap() < 5.0);
    }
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
