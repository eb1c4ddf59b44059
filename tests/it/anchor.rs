//! The weight anchor (docs/model.md#weight-anchor) and the sensor gain (#sensor-gain), as invariants: for every
//! horse, under every prediction source, the 12 kg profile averages the load's weight
//! (12 × 9.80665 = 117.6798 N, within 0.5 %), its dynamic load factor is at least 1, and a
//! rider's predicted peak is at least the rider's weight. Checked on the seven demo horses
//! (through the service), on a generated population of 1,200 horses (through the pure
//! functions), and as a property over random coefficients within the fit's bounds.
//!
//! The numbers come from docs/model.md: 117.6798 N is the weight anchor's `m_load · g` with g = 9.80665; the
//! DLF is the profile metrics' `peak / (load_kg · 9.81)`, and a rider's weight is `m_r · 9.81` as the
//! rider's peak (`DLF · m_r · 9.81`) uses.

use std::collections::BTreeMap;

use axum::http::Method;
use horseback::ingest::imu::ImuFormat;
use horseback::ingest::{parse_csv, IngestOptions, Side};
use horseback::model::back::{model_back_force, BackModel, Coefficients};
use horseback::model::fit::Bounds;
use horseback::model::prediction::{
    breed_models, predict_with, rider_profile, HorseData, Prediction, PredictionSource,
    RecordingSummary, Templates, TrialSummary,
};
use horseback::model::reference::THESIS_HORSES;
use horseback::model::{G_M_S2, MODEL_VERSION};
use horseback::pipeline::field::analyse_recording;
use horseback::pipeline::{process, ProcessOptions};
use horseback::synth::imu::{recording as imu_recording, ImuParams};
use horseback::synth::{generate, idealised_walk_forces, SynthParams};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::api_helpers::TestApp;

/// 12 kg × 9.80665 m/s² (docs/model.md#weight-anchor), N.
const WEIGHT_12_KG_N: f64 = 117.6798;
/// Riders from a small child to a heavy adult, kg.
const RIDERS_KG: [f64; 6] = [20.0, 45.0, 60.0, 80.0, 110.0, 150.0];

/// The three invariants of one prediction; `who` names it in a failure.
fn assert_invariants(p: &Prediction, who: &str) {
    let mean = p.metrics.mean_n;
    assert!(
        (mean - WEIGHT_12_KG_N).abs() <= 0.005 * WEIGHT_12_KG_N,
        "{who} ({:?}): stride mean {mean} N, not 117.68 N within 0.5 %",
        p.source
    );
    assert_eq!(p.load_kg, 12.0, "{who}");
    let dlf = p.metrics.dynamic_load_factor.expect("a load is known");
    assert!(dlf >= 1.0, "{who} ({:?}): DLF {dlf}", p.source);
    for m in RIDERS_KG {
        let r = rider_profile(p, m).expect("a positive mass");
        let weight = m * G_M_S2;
        assert!(
            r.peak_force_n >= weight,
            "{who} ({:?}): a {m} kg rider's peak {} N is below the rider's weight {weight} N",
            p.source,
            r.peak_force_n
        );
        let peak = r.back_force_n.iter().copied().fold(f64::MIN, f64::max);
        assert!(
            peak >= weight,
            "{who}: the rider's profile peaks at {peak} N < {weight} N"
        );
    }
}

#[tokio::test]
async fn every_demo_horse_predicts_the_loads_weight_on_average_a_dlf_of_one_or_more_and_peaks_above_any_riders_weight(
) {
    let app = TestApp::new().await;
    horseback::server::load_demo(&app.state)
        .await
        .expect("load the demo");
    app.run_jobs().await;
    let horses = app.get("/api/v1/horses?limit=500").await.json();
    let items = horses["items"].as_array().expect("a list");
    assert_eq!(items.len(), 7, "{horses}");
    for h in items {
        let id = h["id"].as_str().expect("an id");
        let name = h["name"].as_str().unwrap_or(id);
        let a = app.get(&format!("/api/v1/horses/{id}/prediction")).await;
        assert_eq!(a.status, 200, "{name}: {}", a.text());
        let p: Prediction = serde_json::from_value(a.json()).expect("a prediction");
        assert_invariants(&p, name);
        // The rider's profile the API answers for a 45 kg child (441 N of weight).
        let r = app
            .get(&format!("/api/v1/horses/{id}/prediction?rider_mass_kg=45"))
            .await
            .json();
        let peak = r["rider_profile"]["peak_force_n"].as_f64().expect("a peak");
        assert!(peak >= 45.0 * G_M_S2, "{name}: {peak} N for a 45 kg child");
    }
}

#[test]
fn each_demo_trial_with_sensors_reads_the_loads_weight_and_its_result_averages_it() {
    for h in horseback::demo::demo_set() {
        for t in &h.trials {
            let metadata: BTreeMap<String, String> = t.metadata.iter().cloned().collect();
            let trial = parse_csv(t.csv.as_bytes(), &metadata, &IngestOptions::default())
                .expect("the demo parses");
            let r = process(&trial, &ProcessOptions::new(h.mass_kg)).expect("processes");
            assert_eq!(r.back_model, BackModel::Anchored);
            let weight = r.load_kg * 9.80665;
            assert!(
                (r.metrics.mean_n - weight).abs() < 1e-9 * weight,
                "{}: mean {} N under {} kg",
                t.file_name,
                r.metrics.mean_n,
                r.load_kg
            );
            if let Some(g) = r.sensor_gain {
                assert!((0.9..=1.1).contains(&g), "{}: gain {g}", t.file_name);
                assert!(
                    !r.warnings.iter().any(|w| w.contains("sensor gain")),
                    "{:?}",
                    r.warnings
                );
            }
        }
    }
}

/// One stride of synthetic joint forces per (breed, mass, seed), as a trial summary.
fn synth_trial(id: &str, breed: &str, mass_kg: f64, seed: u64, side: Side) -> TrialSummary {
    let mut p = SynthParams::new(seed, breed, mass_kg);
    p.side = side;
    let t = generate(&p).expect("valid synthetic parameters");
    let n = t.truth.samples_per_stride;
    TrialSummary {
        trial_id: id.to_string(),
        side,
        stride_time_s: t.truth.stride_time_s,
        fs_hz: n as f64 / t.truth.stride_time_s,
        fore_top_force_n: Some(t.truth.fore_top_force_n.clone()),
        hip_force_n: Some(t.truth.hip_force_n.clone()),
        fore_grf_z_peak_n: t.truth.fore_peak_grf_z_n,
        hind_grf_z_peak_n: t.truth.hind_peak_grf_z_n,
        fit: None,
        fit_r: None,
        load_kg: 12.0,
        model_version: MODEL_VERSION.to_string(),
    }
}

/// Log-uniform coefficients inside `bounds` (the fit's search box).
fn random_coefficients(rng: &mut ChaCha8Rng, bounds: &Bounds) -> Coefficients {
    let (lo, hi) = (bounds.lower.to_array(), bounds.upper.to_array());
    Coefficients::from_array(std::array::from_fn(|j| {
        (lo[j].ln() + rng.random::<f64>() * (hi[j].ln() - lo[j].ln())).exp()
    }))
}

#[test]
fn a_generated_population_of_1200_horses_obeys_the_invariants_under_every_prediction_source() {
    // 48 synthetic strides (the thesis's three breeds and others, 350-650 kg, both sides)
    // shared out over 1,200 horses: a quarter fitted (random coefficients within the fit's
    // bounds; every other one with phone recordings too, which it keeps the fit over and
    // compares), a quarter with trials but no fit (breed and mass), a quarter without
    // trials (the breed template), a quarter measured with a phone only: 12 generated
    // recordings of random walks (horseback::synth::imu, stride 0.6-1.3 Hz, random phone
    // orientation, noise), one or two per horse.
    let breeds = [
        "Thoroughbred",
        "Quarter Horse",
        "Paso Fino",
        "Arabian",
        "Haflinger",
        "Fjord",
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let bounds = Bounds::default();
    let strides: Vec<(String, f64, TrialSummary)> = (0..48)
        .map(|i| {
            let breed = breeds[i % breeds.len()];
            let mass = 350.0 + 300.0 * rng.random::<f64>();
            let side = if i % 2 == 0 { Side::Left } else { Side::Right };
            (
                breed.to_string(),
                mass,
                synth_trial("", breed, mass, i as u64 + 1, side),
            )
        })
        .collect();
    let recordings: Vec<RecordingSummary> = (0..12)
        .map(|i| {
            let params = ImuParams {
                seed: 100 + i,
                stride_hz: 0.6 + 0.7 * rng.random::<f64>(),
                noise_m_s2: 0.02 + 0.1 * rng.random::<f64>(),
                format: ImuFormat::ALL[i as usize % 4],
                ..ImuParams::default()
            };
            let (text, _) = imu_recording(&params);
            let (_, r) = analyse_recording(text.as_bytes(), &BTreeMap::new()).expect("a walk");
            RecordingSummary {
                trial_id: format!("r{i}"),
                force_n: r.profile.force_n.clone(),
                spread_n: r.profile.spread_n.clone(),
                load_kg: 12.0,
                stride_time_s: r.profile.metrics.stride_time_s,
                strides: r.profile.strides,
            }
        })
        .collect();
    let phone = |i: usize| -> Vec<RecordingSummary> {
        (0..1 + i % 2)
            .map(|k| recordings[(i + 5 * k) % recordings.len()].clone())
            .collect()
    };
    let population: Vec<HorseData> = (0..1200)
        .map(|i| {
            let (breed, mass, stride) = &strides[i % strides.len()];
            let mass_kg = mass * (0.9 + 0.2 * rng.random::<f64>());
            let scale = mass_kg / mass;
            let trials = match i % 4 {
                2 | 3 => vec![],
                kind => {
                    let mut t = stride.clone();
                    t.trial_id = format!("t{i}");
                    t.fore_top_force_n = t
                        .fore_top_force_n
                        .map(|v| v.iter().map(|x| x * scale).collect());
                    t.hip_force_n = t.hip_force_n.map(|v| v.iter().map(|x| x * scale).collect());
                    if kind == 0 {
                        t.fit = Some(random_coefficients(&mut rng, &bounds));
                        t.fit_r = Some(0.8);
                    }
                    vec![t]
                }
            };
            HorseData {
                id: format!("h{i:04}"),
                name: format!("Horse {i}"),
                // Every sixth breed name has no horse with a fit or a trial of its own for
                // some horses: "Fjord" horses with i % 3 == 2 use the template.
                breed: breed.clone(),
                mass_kg,
                height_m: None,
                trials,
                recordings: match i % 4 {
                    3 => phone(i),
                    0 if i % 8 == 0 => phone(i),
                    _ => Vec::new(),
                },
            }
        })
        .collect();
    let models = breed_models(&population);
    let templates = Templates::new(&population);
    let mut by_source: BTreeMap<PredictionSource, usize> = BTreeMap::new();
    for h in &population {
        let p = predict_with(h, &models, &templates, None).expect("predictable");
        *by_source.entry(p.source).or_default() += 1;
        assert_invariants(&p, &h.id);
        // A fitted horse with recordings shows their agreement; no other does.
        assert_eq!(
            p.field_agreement.is_some(),
            p.source == PredictionSource::Fitted && !h.recordings.is_empty(),
            "{}",
            h.id
        );
        if let Some(a) = &p.field_agreement {
            assert!(
                a.r.is_finite() && a.rmse_n >= 0.0 && (0.0..100.0).contains(&a.phase_shift_pct),
                "{a:?}"
            );
        }
        if p.source == PredictionSource::MeasuredImu {
            assert_eq!(p.coefficients, None, "{}", h.id);
            assert!(
                p.uncertainty.band.is_some(),
                "{}: one recording still has its strides' band",
                h.id
            );
        }
    }
    for s in [
        PredictionSource::Fitted,
        PredictionSource::MeasuredImu,
        PredictionSource::BreedMass,
        PredictionSource::BreedTemplate,
    ] {
        assert_eq!(by_source.get(&s).copied(), Some(300), "{by_source:?}");
    }
}

#[test]
fn a_horse_whose_thesis_profile_peaks_below_the_loads_weight_is_anchored_above_it() {
    // Thesis Table 3, quarter horse H3 (Ks2 = 73 N/m) and 513 kg: the horse whose
    // thesis model predicted a mean of 81.8 N under a 117.7 N load.
    let qh3 = THESIS_HORSES[5];
    let t = synth_trial("q1", "Quarter Horse", qh3.mass_kg, 3, Side::Left);
    let (f1, f2) = t.jrfs().expect("joint forces");
    let thesis = model_back_force(f1, f2, &qh3.coefficients, t.fs_hz, BackModel::Thesis, 12.0);
    let thesis_mean = thesis.back_force_n.iter().sum::<f64>() / thesis.back_force_n.len() as f64;
    assert!(
        thesis_mean < 0.9 * WEIGHT_12_KG_N,
        "thesis mean {thesis_mean} N"
    );
    let mut fitted = t.clone();
    fitted.fit = Some(qh3.coefficients);
    fitted.fit_r = Some(0.82);
    let h = HorseData {
        id: "qh3".into(),
        name: "QH H3".into(),
        breed: "Quarter Horse".into(),
        mass_kg: qh3.mass_kg,
        height_m: Some(qh3.height_m),
        trials: vec![fitted],
        recordings: Vec::new(),
    };
    let all = vec![h.clone()];
    let p =
        predict_with(&h, &breed_models(&all), &Templates::new(&all), None).expect("predictable");
    assert_eq!(p.source, PredictionSource::Fitted);
    assert_invariants(&p, "QH H3");
}

#[test]
fn sensors_reading_30_percent_low_warn_and_the_fitted_prediction_still_averages_the_loads_weight() {
    let mut params = SynthParams::new(21, "Thoroughbred", 535.0);
    params.sensor_gain = 0.7;
    let t = generate(&params).expect("valid");
    let meta: BTreeMap<String, String> = t.metadata().into_iter().collect();
    let trial = parse_csv(t.to_csv().as_bytes(), &meta, &IngestOptions::default()).expect("parses");
    let r = process(&trial, &ProcessOptions::new(535.0)).expect("processes");
    let gain = r.sensor_gain.expect("the trial has sensors");
    assert!((gain - 0.7).abs() < 0.01, "gain {gain}");
    let warning = r
        .warnings
        .iter()
        .find(|w| w.contains("sensor gain"))
        .unwrap_or_else(|| panic!("no gain warning in {:?}", r.warnings));
    for cause in ["area factor", "zeroed", "load"] {
        assert!(
            warning.contains(cause),
            "the warning does not name `{cause}`: {warning}"
        );
    }
    assert!(warning.contains("30% low"), "{warning}");
    let fit = r.fit.as_ref().expect("fitted");
    assert_eq!(fit.sensor_gain, Some(gain));
    assert!(fit.r > 0.99, "r = {}", fit.r);
    let h = HorseData {
        id: "tb2".into(),
        name: "TB".into(),
        breed: "Thoroughbred".into(),
        mass_kg: 535.0,
        height_m: None,
        trials: vec![r.summary("t1")],
        recordings: Vec::new(),
    };
    let all = vec![h.clone()];
    let p =
        predict_with(&h, &breed_models(&all), &Templates::new(&all), None).expect("predictable");
    assert_eq!(p.source, PredictionSource::Fitted);
    assert_invariants(&p, "TB read 30 % low");
    // Divided by its gain, the series is that of the same trial read by calibrated
    // sensors (noise-free: the readings are 0.7 times theirs, sample for sample), so the
    // fit is theirs: a gain error does not pass into the coefficients (a fit of the raw
    // readings would be off by tens of per cent). The CSV rounds each reading, so the two
    // series agree to about 1e-5, and a weakly determined damper moves by a few 1e-5.
    let t1 = generate(&SynthParams::new(21, "Thoroughbred", 535.0)).expect("valid");
    let trial1 =
        parse_csv(t1.to_csv().as_bytes(), &meta, &IngestOptions::default()).expect("parses");
    let r1 = process(&trial1, &ProcessOptions::new(535.0)).expect("processes");
    let calibrated = r1.fit.as_ref().expect("fitted").coefficients.to_array();
    for (j, (a, b)) in fit
        .coefficients
        .to_array()
        .iter()
        .zip(calibrated)
        .enumerate()
    {
        assert!((a - b).abs() <= 1e-3 * b, "coefficient {j}: {a} vs {b}");
    }
}

#[test]
fn sensors_that_read_the_loads_weight_do_not_warn_and_the_thesis_model_still_warns_about_a_low_gain(
) {
    let t = generate(&SynthParams::new(5, "Quarter Horse", 500.0)).expect("valid");
    let meta: BTreeMap<String, String> = t.metadata().into_iter().collect();
    let trial = parse_csv(t.to_csv().as_bytes(), &meta, &IngestOptions::default()).expect("parses");
    let r = process(&trial, &ProcessOptions::new(500.0)).expect("processes");
    assert!((r.sensor_gain.expect("sensors") - 1.0).abs() < 0.01);
    assert!(
        !r.warnings.iter().any(|w| w.contains("sensor gain")),
        "{:?}",
        r.warnings
    );

    let mut low = SynthParams::new(5, "Quarter Horse", 500.0);
    low.sensor_gain = 0.7;
    let t = generate(&low).expect("valid");
    let meta: BTreeMap<String, String> = t.metadata().into_iter().collect();
    let trial = parse_csv(t.to_csv().as_bytes(), &meta, &IngestOptions::default()).expect("parses");
    let mut opts = ProcessOptions::new(500.0);
    opts.back_model = BackModel::Thesis;
    let r = process(&trial, &opts).expect("processes");
    assert_eq!(r.back_model, BackModel::Thesis);
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("sensor gain") && w.contains("thesis")),
        "{:?}",
        r.warnings
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn any_coefficients_within_the_fit_bounds_give_a_12_kg_profile_of_the_loads_weight_and_a_dlf_of_at_least_one(
        raw in proptest::array::uniform8(0.0f64..1.0),
        mass_scale in 0.6f64..1.4,
        samples in 160usize..280,
    ) {
        let bounds = Bounds::default();
        let (lo, hi) = (bounds.lower.to_array(), bounds.upper.to_array());
        let c = Coefficients::from_array(std::array::from_fn(|j| {
            (lo[j].ln() + raw[j] * (hi[j].ln() - lo[j].ln())).exp()
        }));
        let (f1, f2) = idealised_walk_forces(samples);
        let f1: Vec<f64> = f1.iter().map(|v| v * mass_scale).collect();
        let f2: Vec<f64> = f2.iter().map(|v| v * mass_scale).collect();
        let fs = 200.0;
        let bf = model_back_force(&f1, &f2, &c, fs, BackModel::Anchored, 12.0);
        let mean = bf.back_force_n.iter().sum::<f64>() / samples as f64;
        prop_assert!((mean - WEIGHT_12_KG_N).abs() < 1e-9 * WEIGHT_12_KG_N);
        let peak = bf.back_force_n.iter().copied().fold(f64::MIN, f64::max);
        prop_assert!(peak / (12.0 * G_M_S2) >= 1.0, "peak {} N", peak);

        let trial = TrialSummary {
            trial_id: "t".into(),
            side: Side::Left,
            stride_time_s: samples as f64 / fs,
            fs_hz: fs,
            fore_top_force_n: Some(f1),
            hip_force_n: Some(f2),
            fore_grf_z_peak_n: 3000.0,
            hind_grf_z_peak_n: 2000.0,
            fit: Some(c),
            fit_r: Some(0.9),
            load_kg: 12.0,
            model_version: MODEL_VERSION.to_string(),
        };
        let h = HorseData {
            id: "h".into(),
            name: "H".into(),
            breed: "Arabian".into(),
            mass_kg: 500.0 * mass_scale,
            height_m: None,
            trials: vec![trial],
            recordings: Vec::new(),
        };
        let all = vec![h.clone()];
        let p = predict_with(&h, &breed_models(&all), &Templates::new(&all), None).expect("predictable");
        prop_assert_eq!(p.source, PredictionSource::Fitted);
        assert_invariants(&p, "random coefficients");
    }
}

#[tokio::test]
async fn a_start_reprocesses_the_trials_and_predictions_an_older_model_version_stored() {
    use horseback::jobs::recompute_if_stale;
    let app = TestApp::new().await;
    horseback::server::load_demo(&app.state)
        .await
        .expect("load the demo");
    app.run_jobs().await;
    let (db, queue) = (&app.state.db, &app.state.queue);
    assert!(!recompute_if_stale(db, queue).await.expect("check"));
    // One trial's result and every prediction as version 1 (the thesis model) stored them.
    sqlx::query(
        "UPDATE trial_results SET model_version = 'horseback-model/0.1.0'
         WHERE trial_id = (SELECT min(trial_id) FROM trial_results)",
    )
    .execute(db)
    .await
    .expect("age one result");
    sqlx::query("UPDATE predictions SET model_version = 'horseback-model/0.1.0'")
        .execute(db)
        .await
        .expect("age the predictions");
    assert!(recompute_if_stale(db, queue).await.expect("check"));
    assert_eq!(
        app.count("jobs WHERE kind = 'process_trial' AND status = 'queued'")
            .await,
        1,
        "the stale trial is queued for reprocessing"
    );
    // Asked again before the job ran: not queued twice.
    assert!(recompute_if_stale(db, queue).await.expect("check"));
    assert_eq!(
        app.count("jobs WHERE kind = 'process_trial' AND status = 'queued'")
            .await,
        1
    );
    app.run_jobs().await;
    assert_eq!(
        app.count(&format!(
            "trial_results WHERE model_version != '{MODEL_VERSION}'"
        ))
        .await,
        0
    );
    assert_eq!(
        app.count(&format!(
            "predictions WHERE model_version != '{MODEL_VERSION}'"
        ))
        .await,
        0
    );
    assert!(!recompute_if_stale(db, queue).await.expect("check"));
}

#[tokio::test]
async fn an_upload_takes_back_model_thesis_and_the_trial_shows_its_model_and_sensor_gain() {
    let app = TestApp::new().await;
    let horse = app.horse("Gain", "Thoroughbred", 535.0).await;
    let mut low = SynthParams::new(21, "Thoroughbred", 535.0);
    low.sensor_gain = 0.7;
    let t = generate(&low).expect("valid");
    for (model, expected) in [("", "anchored"), ("&back_model=thesis", "thesis")] {
        let uri = format!("/api/v1/horses/{horse}/trials?side=left{model}");
        let csv = if model.is_empty() {
            t.to_csv()
        } else {
            format!("{}\n", t.to_csv())
        };
        let a = app
            .body(Method::POST, &uri, "text/csv", csv.into_bytes())
            .await;
        assert_eq!(a.status, 202, "{}", a.text());
        let id = a.json()["trial_id"].as_str().expect("an id").to_string();
        app.run_jobs().await;
        let trial = app.get(&format!("/api/v1/trials/{id}")).await.json();
        assert_eq!(trial["status"], "done", "{trial}");
        let results = &trial["results"];
        assert_eq!(results["back_model"], expected, "{results}");
        let gain = results["sensor_gain"].as_f64().expect("a gain");
        assert!((gain - 0.7).abs() < 0.01, "{gain}");
        assert_eq!(trial["fit"]["sensor_gain"].as_f64(), Some(gain));
        let warnings = results["warnings"].as_array().expect("warnings");
        assert!(
            warnings
                .iter()
                .any(|w| w.as_str().is_some_and(|w| w.contains("sensor gain"))),
            "{warnings:?}"
        );
    }
    let bad = format!("/api/v1/horses/{horse}/trials?back_model=fixed");
    let a = app
        .body(Method::POST, &bad, "text/csv", t.to_csv().into_bytes())
        .await;
    assert_eq!(a.status, 422, "{}", a.text());
    assert!(a.text().contains("back_model"), "{}", a.text());
}
