//! Scenarios on the demo's seven thesis horses (through the pipeline, prediction and
//! symmetry): strong and gentle input, a rider too heavy for the paso fino, the lame
//! thoroughbred left out while soundness is required.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::OnceLock;

use horseback::demo::demo_set;
use horseback::ingest::{parse_csv, IngestOptions};
use horseback::model::matching::{Criterion, HorseCandidate, PredictedNumbers};
use horseback::model::prediction::{breed_models, predict, symmetry, HorseData, PredictionSource};
use horseback::model::reference::{breed_key, THESIS_HORSES};
use horseback::model::G_M_S2;
use horseback::pipeline::{process, ProcessOptions};
use horseback::requests::matching::Needs;

use super::{ids, request, run_match, t};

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
