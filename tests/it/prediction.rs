//! Predictions (docs/model.md#predictions): breed models through the origin, the hierarchy of
//! sources, mass scaling of the template, symmetry and the rider profile. Expected values
//! are derived by hand or from the back model's own (validated) function with transformed
//! inputs, never pasted from a run.

use approx::assert_relative_eq;
use horseback::ingest::{parse_csv, IngestOptions, Side};
use horseback::model::back::{back_force, Coefficients};
use horseback::model::metrics::{normalise_101, LINEAR_SCALING_ASSUMPTION};
use horseback::model::prediction::{
    breed_models, model_for, predict, rider_profile, symmetry, template_inputs, BreedModelSource,
    HorseData, PredictionSource, TrialSummary, UncertaintyBasis, ALL_HORSES_KEY,
};
use horseback::model::reference::THESIS_HORSES;
use horseback::model::G_M_S2;
use horseback::pipeline::{process, ProcessOptions};
use horseback::synth::{generate, idealised_walk_forces, SynthParams};

const FS: f64 = 200.0;
const N: usize = 240;

/// docs/model.md#weight-anchor on a 101-point profile (0..=100 % of the stride, the last point repeating
/// the first): shifted so that the stride, points 0–99, averages the 12 kg load's weight,
/// 12 × 9.80665 = 117.6798 N.
fn anchored_12kg(p: Vec<f64>) -> Vec<f64> {
    let shift = 117.6798 - p[..100].iter().sum::<f64>() / 100.0;
    p.into_iter().map(|v| v + shift).collect()
}

fn coeffs(ks1: f64, kh1: f64, ks2: f64, kh2: f64, b: f64) -> Coefficients {
    Coefficients {
        ks1,
        bs1: b,
        kh1,
        bh1: b,
        ks2,
        bs2: b,
        kh2,
        bh2: b,
    }
}

/// A trial of idealised joint forces (`scale` × the 500 kg walk), `N` samples at 200 Hz.
fn trial(id: &str, side: Side, scale: f64, fit: Option<Coefficients>) -> TrialSummary {
    let (f1, f2) = idealised_walk_forces(N);
    TrialSummary {
        trial_id: id.to_string(),
        side,
        stride_time_s: N as f64 / FS,
        fs_hz: FS,
        fore_top_force_n: Some(f1.iter().map(|v| v * scale).collect()),
        hip_force_n: Some(f2.iter().map(|v| v * scale).collect()),
        fore_grf_z_peak_n: 3000.0 * scale,
        hind_grf_z_peak_n: 2000.0 * scale,
        fit,
        fit_r: fit.map(|_| 0.9),
        load_kg: 12.0,
        model_version: horseback::model::MODEL_VERSION.to_string(),
    }
}

/// A trial without kinematics (approximate model): no joint forces.
fn grf_only(id: &str) -> TrialSummary {
    TrialSummary {
        fore_top_force_n: None,
        hip_force_n: None,
        ..trial(
            id,
            Side::Left,
            1.0,
            Some(coeffs(50.0, 150.0, 30.0, 150.0, 1.0)),
        )
    }
}

fn horse(id: &str, breed: &str, mass_kg: f64, trials: Vec<TrialSummary>) -> HorseData {
    HorseData {
        id: id.to_string(),
        name: format!("Horse {id}"),
        breed: breed.to_string(),
        mass_kg,
        height_m: None,
        trials,
        recordings: Vec::new(),
    }
}

#[test]
fn breed_springs_are_least_squares_through_the_origin_and_dampers_the_mean() {
    // Two horses 400 and 600 kg; the second has two fits, whose mean is its coefficient.
    let a = horse(
        "a",
        "Haflinger",
        400.0,
        vec![trial(
            "a1",
            Side::Left,
            1.0,
            Some(coeffs(80.0, 200.0, 30.0, 150.0, 1.0)),
        )],
    );
    let b = horse(
        "b",
        "Haflinger",
        600.0,
        vec![
            trial(
                "b1",
                Side::Left,
                1.0,
                Some(coeffs(110.0, 230.0, 40.0, 150.0, 2.0)),
            ),
            trial(
                "b2",
                Side::Left,
                1.0,
                Some(coeffs(130.0, 250.0, 40.0, 150.0, 4.0)),
            ),
        ],
    );
    let models = breed_models(&[a, b]);
    let m = models
        .iter()
        .find(|m| m.breed_key == "haflinger")
        .expect("a Haflinger model");
    assert_eq!(m.source, BreedModelSource::Breed);
    assert_eq!((m.horses, m.fitted_horses), (2, 2));
    assert_eq!(m.from_horses, vec!["a".to_string(), "b".to_string()]);
    // κ = Σ M k / Σ M²; horse b: ks1 = 120, kh1 = 240, ks2 = 40.
    let m2 = 400.0f64.powi(2) + 600.0f64.powi(2);
    assert_relative_eq!(
        m.kappa.ks1,
        (400.0 * 80.0 + 600.0 * 120.0) / m2,
        epsilon = 1e-12
    );
    assert_relative_eq!(m.kappa.ks1, 0.2, epsilon = 1e-12);
    assert_relative_eq!(
        m.kappa.kh1,
        (400.0 * 200.0 + 600.0 * 240.0) / m2,
        epsilon = 1e-12
    );
    assert_relative_eq!(
        m.kappa.ks2,
        (400.0 * 30.0 + 600.0 * 40.0) / m2,
        epsilon = 1e-12
    );
    // Dampers: horse means 1 and 3 → 2; spread sd of (1, 3) = √2.
    assert_relative_eq!(m.dampers.bs1, 2.0, epsilon = 1e-12);
    assert_relative_eq!(m.dampers_sd.unwrap().bh2, 2f64.sqrt(), epsilon = 1e-12);
    // κ spread: kh1/M = 0.5 and 0.4 → sd 0.1/√2.
    assert_relative_eq!(m.kappa_sd.unwrap().kh1, 0.1 / 2f64.sqrt(), epsilon = 1e-12);
    // A 500 kg horse of the breed: ks1 = 0.2 · 500 = 100.
    assert_relative_eq!(m.coefficients_for(500.0).ks1, 100.0, epsilon = 1e-9);
    assert_relative_eq!(m.coefficients_for(500.0).bs1, 2.0, epsilon = 1e-12);
}

#[test]
fn a_breed_without_fitted_horses_uses_all_fitted_horses_and_with_none_the_thesis() {
    let fitted = horse(
        "a",
        "Haflinger",
        400.0,
        vec![trial(
            "a1",
            Side::Left,
            1.0,
            Some(coeffs(80.0, 200.0, 30.0, 150.0, 1.0)),
        )],
    );
    let unfitted = horse(
        "b",
        "Thoroughbred",
        500.0,
        vec![trial("b1", Side::Left, 1.0, None)],
    );
    let models = breed_models(&[fitted, unfitted.clone()]);
    let tb = models
        .iter()
        .find(|m| m.breed_key == "thoroughbred")
        .unwrap();
    assert_eq!(tb.source, BreedModelSource::AllHorses);
    assert_eq!((tb.horses, tb.fitted_horses), (1, 0));
    assert_eq!(tb.from_horses, vec!["a".to_string()]);
    assert_relative_eq!(tb.kappa.ks1, 80.0 / 400.0, epsilon = 1e-12);
    let all = models
        .iter()
        .find(|m| m.breed_key == ALL_HORSES_KEY)
        .unwrap();
    assert_eq!(all.horses, 2);

    // Nobody fitted: the thesis's two sound thoroughbreds (576 kg ks1 131, 535 kg ks1 122).
    let models = breed_models(&[unfitted]);
    let tb = models
        .iter()
        .find(|m| m.breed_key == "thoroughbred")
        .unwrap();
    assert_eq!(tb.source, BreedModelSource::Thesis);
    assert_eq!(tb.from_horses.len(), 2);
    let expected = (576.0 * 131.0 + 535.0 * 122.0) / (576.0f64.powi(2) + 535.0f64.powi(2));
    assert_relative_eq!(tb.kappa.ks1, expected, epsilon = 1e-12);
    // A breed the thesis did not study, nothing fitted: its six sound horses.
    let none = breed_models(&[]);
    let m = model_for("Fjord", &none);
    assert_eq!(m.source, BreedModelSource::Thesis);
    assert_eq!(
        m.from_horses.len(),
        THESIS_HORSES.iter().filter(|h| h.sound).count()
    );
}

#[test]
fn each_source_of_the_hierarchy_is_chosen_in_its_situation() {
    let own = coeffs(90.0, 210.0, 35.0, 180.0, 2.0);
    let fitted = horse(
        "f",
        "Haflinger",
        400.0,
        vec![trial("f1", Side::Left, 0.8, Some(own))],
    );
    let measured = horse(
        "m",
        "Haflinger",
        500.0,
        vec![trial("m1", Side::Left, 1.0, None)],
    );
    let none = horse("t", "Haflinger", 450.0, vec![]);
    let grf = horse("g", "Haflinger", 450.0, vec![grf_only("g1")]);
    let mut poor_fit = trial("p1", Side::Left, 1.0, Some(own));
    poor_fit.fit_r = Some(0.3);
    let poor = horse("p", "Haflinger", 480.0, vec![poor_fit]);
    let all = vec![
        fitted.clone(),
        measured.clone(),
        none.clone(),
        grf.clone(),
        poor.clone(),
    ];
    let models = breed_models(&all);

    let p = predict(&fitted, &models, &all, None).unwrap();
    assert_eq!(p.source, PredictionSource::Fitted);
    assert_eq!(p.coefficients, Some(own));
    assert_eq!(p.breed_model, None);
    assert_eq!(p.from_trials, vec!["f1".to_string()]);

    let p = predict(&measured, &models, &all, None).unwrap();
    assert_eq!(p.source, PredictionSource::BreedMass);
    // The breed's only fitted horse: κ = 90/400, so ks1 = 90 · 500/400.
    assert_relative_eq!(
        p.coefficients.expect("breed-and-mass coefficients").ks1,
        90.0 * 500.0 / 400.0,
        epsilon = 1e-9
    );
    assert_relative_eq!(
        p.coefficients.expect("breed-and-mass coefficients").bs1,
        2.0,
        epsilon = 1e-12
    );
    assert_eq!(p.from_trials, vec!["m1".to_string()]);
    assert_eq!(p.from_horses, vec!["f".to_string(), "m".to_string()]);

    let p = predict(&none, &models, &all, None).unwrap();
    assert_eq!(p.source, PredictionSource::BreedTemplate);
    assert_eq!(p.uncertainty.basis, UncertaintyBasis::BreedHorses);
    // Every Haflinger trial with joint forces: f1, m1, p1 (not g1).
    assert_eq!(
        p.from_trials,
        vec!["f1".to_string(), "m1".to_string(), "p1".to_string()]
    );

    let p = predict(&grf, &models, &all, None).unwrap();
    assert_eq!(
        p.source,
        PredictionSource::BreedTemplate,
        "a horse with only GRF trials has no JRFs of its own"
    );
    assert!(
        p.assumptions
            .iter()
            .any(|a| a.contains("without joint forces") && a.contains("g1")),
        "{:?}",
        p.assumptions
    );

    let p = predict(&poor, &models, &all, None).unwrap();
    assert_eq!(
        p.source,
        PredictionSource::BreedMass,
        "a fit with r = 0.3 is not the horse's coefficients"
    );
    assert!(
        p.assumptions.iter().any(|a| a.contains("r below")),
        "{:?}",
        p.assumptions
    );

    // No trial with joint forces anywhere: nothing to predict.
    let alone = vec![
        horse("x", "Haflinger", 450.0, vec![]),
        horse("y", "Arab", 400.0, vec![grf_only("y1")]),
    ];
    let models = breed_models(&alone);
    assert!(predict(&alone[0], &models, &alone, None).is_none());
    assert!(predict(&alone[1], &models, &alone, None).is_none());
}

#[test]
fn a_fitted_horse_with_two_trials_gets_the_mean_fit_on_each_trials_forces() {
    let c1 = coeffs(80.0, 200.0, 30.0, 150.0, 1.0);
    let c2 = coeffs(100.0, 240.0, 40.0, 170.0, 3.0);
    let h = horse(
        "h",
        "Arab",
        420.0,
        vec![
            trial("h1", Side::Left, 0.9, Some(c1)),
            trial("h2", Side::Left, 1.1, Some(c2)),
        ],
    );
    let all = vec![h.clone()];
    let p = predict(&h, &breed_models(&all), &all, Some(12.0)).unwrap();
    let mean = coeffs(90.0, 220.0, 35.0, 160.0, 2.0);
    assert_eq!(p.coefficients, Some(mean));
    let (f1, f2) = idealised_walk_forces(N);
    let profile_of = |s: f64| {
        let a: Vec<f64> = f1.iter().map(|v| v * s).collect();
        let b: Vec<f64> = f2.iter().map(|v| v * s).collect();
        anchored_12kg(normalise_101(&back_force(&a, &b, &mean, FS).back_force_n))
    };
    let (p1, p2) = (profile_of(0.9), profile_of(1.1));
    assert_eq!(p.profile.back_force_n.len(), 101);
    assert_eq!(p.profile.phase_pct[100], 100.0);
    for i in 0..101 {
        assert_relative_eq!(
            p.profile.back_force_n[i],
            0.5 * (p1[i] + p2[i]),
            epsilon = 1e-9
        );
        let band = p.uncertainty.band.as_ref().unwrap();
        assert_relative_eq!(band.lower_n[i], p1[i].min(p2[i]), epsilon = 1e-9);
        assert_relative_eq!(band.upper_n[i], p1[i].max(p2[i]), epsilon = 1e-9);
    }
    // Metrics of the mean profile; the sd of two peaks is |p1 − p2| / √2.
    let max = |v: &[f64]| v.iter().copied().fold(f64::MIN, f64::max);
    let mean_profile: Vec<f64> = (0..101).map(|i| 0.5 * (p1[i] + p2[i])).collect();
    assert_relative_eq!(p.metrics.peak_n, max(&mean_profile), epsilon = 1e-9);
    assert_relative_eq!(
        p.metrics.dynamic_load_factor.unwrap(),
        max(&mean_profile) / (12.0 * G_M_S2),
        epsilon = 1e-12
    );
    assert_relative_eq!(
        p.uncertainty.sd.peak_n.unwrap(),
        (max(&p1) - max(&p2)).abs() / 2f64.sqrt(),
        epsilon = 1e-9
    );
    assert_eq!(p.uncertainty.n, 2);
}

#[test]
fn a_horse_with_its_own_fit_reproduces_that_fits_back_force_profile() {
    // A noise-free synthetic trial through the pipeline: its fit, and the back force the
    // pipeline reports with it, are what the prediction must give back.
    let mut params = SynthParams::new(11, "Quarter Horse", 454.0);
    params.coefficients = Some(THESIS_HORSES[3].coefficients);
    let t = generate(&params).unwrap();
    let trial = parse_csv(
        t.to_csv().as_bytes(),
        &Default::default(),
        &IngestOptions::default(),
    )
    .unwrap();
    let r = process(&trial, &ProcessOptions::new(454.0)).unwrap();
    let fit = r.fit.as_ref().expect("the trial has back sensors");
    let h = HorseData {
        id: "qh1".into(),
        name: "QH H1".into(),
        breed: "Quarter Horse".into(),
        mass_kg: 454.0,
        height_m: Some(1.5),
        trials: vec![r.summary("t1")],
        recordings: Vec::new(),
    };
    let all = vec![h.clone()];
    let p = predict(&h, &breed_models(&all), &all, None).unwrap();
    assert_eq!(p.source, PredictionSource::Fitted);
    assert_eq!(p.coefficients, Some(fit.coefficients));
    let expected = anchored_12kg(normalise_101(&fit.back_force_n));
    for (a, b) in p.profile.back_force_n.iter().zip(&expected) {
        assert_relative_eq!(*a, *b, epsilon = 1e-9);
    }
    // The 1 % grid can only miss the true peak by the curvature between two grid points.
    assert!((p.metrics.peak_n - r.metrics.peak_n).abs() < 0.01 * r.metrics.peak_n);
    assert_relative_eq!(p.metrics.stride_time_s, r.stride.time_s);
    assert_eq!(p.load_kg, 12.0);
}

#[test]
fn the_template_doubles_the_joint_forces_when_the_mass_doubles() {
    let source = horse(
        "s",
        "Arab",
        400.0,
        vec![trial(
            "s1",
            Side::Left,
            1.0,
            Some(coeffs(80.0, 200.0, 30.0, 150.0, 1.0)),
        )],
    );
    let pairs = vec![(&source, &source.trials[0])];
    let (inputs, trials) = template_inputs(&pairs, 800.0, N);
    assert_eq!(trials, vec!["s1".to_string()]);
    let (f1, f2) = idealised_walk_forces(N);
    for i in 0..N {
        assert_relative_eq!(
            inputs[0].fore_top_force_n[i],
            2.0 * f1[i],
            max_relative = 1e-9
        );
        assert_relative_eq!(inputs[0].hip_force_n[i], 2.0 * f2[i], max_relative = 1e-9);
    }
}

#[test]
fn the_template_for_twice_the_mass_is_the_source_horse_with_half_its_dampers() {
    // s = 2: b·x' + 2k·x = 2f  ⇔  (b/2)·x' + k·x = f (module docs), with k = κ·M_t the
    // source horse's own springs (one fitted horse: κ = k/M_t).
    let c = coeffs(80.0, 200.0, 30.0, 150.0, 4.0);
    let source = horse(
        "s",
        "Arab",
        400.0,
        vec![trial("s1", Side::Left, 1.0, Some(c))],
    );
    let target = horse("t", "Arab", 800.0, vec![]);
    let all = vec![source, target.clone()];
    let p = predict(&target, &breed_models(&all), &all, None).unwrap();
    assert_eq!(p.source, PredictionSource::BreedTemplate);
    assert_relative_eq!(
        p.coefficients.expect("breed-and-mass coefficients").ks1,
        160.0,
        epsilon = 1e-9
    );
    let half_dampers = coeffs(80.0, 200.0, 30.0, 150.0, 2.0);
    let (f1, f2) = idealised_walk_forces(N);
    let expected = anchored_12kg(normalise_101(
        &back_force(&f1, &f2, &half_dampers, FS).back_force_n,
    ));
    for (a, b) in p.profile.back_force_n.iter().zip(&expected) {
        assert_relative_eq!(*a, *b, max_relative = 1e-9);
    }
}

#[test]
fn in_the_static_limit_the_template_back_force_does_not_change_with_mass() {
    // Dampers with b/k ≪ one sample: x ≈ f/k, and f/k = (s f)/(s k) for any mass ratio s.
    let c = coeffs(80.0, 200.0, 30.0, 150.0, 0.01);
    let source = horse(
        "s",
        "Arab",
        400.0,
        vec![trial("s1", Side::Left, 1.0, Some(c))],
    );
    let light = horse("l", "Arab", 300.0, vec![]);
    let heavy = horse("h", "Arab", 900.0, vec![]);
    let all = vec![source, light.clone(), heavy.clone()];
    let models = breed_models(&all);
    let pl = predict(&light, &models, &all, None).unwrap();
    let ph = predict(&heavy, &models, &all, None).unwrap();
    let scale = ph.metrics.peak_n;
    for (a, b) in pl.profile.back_force_n.iter().zip(&ph.profile.back_force_n) {
        assert!((a - b).abs() < 1e-3 * scale, "{a} vs {b}");
    }
}

#[test]
fn a_breed_without_trials_takes_its_template_from_all_breeds_and_says_so() {
    let other = horse(
        "o",
        "Arab",
        400.0,
        vec![trial(
            "o1",
            Side::Left,
            1.0,
            Some(coeffs(80.0, 200.0, 30.0, 150.0, 1.0)),
        )],
    );
    let lonely = horse("n", "Fjord", 450.0, vec![]);
    let all = vec![other, lonely.clone()];
    let p = predict(&lonely, &breed_models(&all), &all, None).unwrap();
    assert_eq!(p.source, PredictionSource::BreedTemplate);
    assert!(
        p.assumptions.iter().any(|a| a.contains("of all breeds")),
        "{:?}",
        p.assumptions
    );
    assert_eq!(
        p.breed_model.as_ref().unwrap().source,
        BreedModelSource::AllHorses
    );
}

#[test]
fn an_si_of_105_against_95_is_ten_percent_and_flagged() {
    let mut l1 = trial("l1", Side::Left, 1.0, None);
    let mut l2 = trial("l2", Side::Left, 1.0, None);
    let mut r1 = trial("r1", Side::Right, 1.0, None);
    // Left fore peaks 104 and 106 (mean 105), right 95: SI = 10 / 100 = 10 %.
    (
        l1.fore_grf_z_peak_n,
        l2.fore_grf_z_peak_n,
        r1.fore_grf_z_peak_n,
    ) = (104.0, 106.0, 95.0);
    (
        l1.hind_grf_z_peak_n,
        l2.hind_grf_z_peak_n,
        r1.hind_grf_z_peak_n,
    ) = (80.0, 80.0, 80.0);
    let s = symmetry(&horse("h", "Arab", 400.0, vec![l1.clone(), l2, r1.clone()])).unwrap();
    assert_relative_eq!(s.si_fore_pct.unwrap(), 10.0, epsilon = 1e-12);
    assert_relative_eq!(s.si_hind_pct.unwrap(), 0.0, epsilon = 1e-12);
    assert_relative_eq!(s.left_fore_peak_n, 105.0, epsilon = 1e-12);
    assert_eq!((s.left_trials, s.right_trials), (2, 1));
    assert!(s.possibly_unsound);
    assert!(s.note.contains("possibly unsound"), "{}", s.note);

    // 101 / 99: 2 / 100 = 2 %, sound.
    r1.fore_grf_z_peak_n = 99.0;
    l1.fore_grf_z_peak_n = 101.0;
    let s = symmetry(&horse("h", "Arab", 400.0, vec![l1.clone(), r1])).unwrap();
    assert_relative_eq!(s.si_fore_pct.unwrap(), 2.0, epsilon = 1e-12);
    assert!(!s.possibly_unsound);
    // One side only: no index.
    assert!(symmetry(&horse("h", "Arab", 400.0, vec![l1])).is_none());
}

#[test]
fn the_rider_profile_scales_by_rider_mass_over_the_load_and_says_the_assumption() {
    let h = horse(
        "h",
        "Arab",
        420.0,
        vec![trial(
            "h1",
            Side::Left,
            1.0,
            Some(coeffs(80.0, 200.0, 30.0, 150.0, 1.0)),
        )],
    );
    let all = vec![h.clone()];
    let p = predict(&h, &breed_models(&all), &all, Some(12.0)).unwrap();
    let r = rider_profile(&p, 60.0).unwrap();
    for (a, b) in r.back_force_n.iter().zip(&p.profile.back_force_n) {
        assert_relative_eq!(*a, 5.0 * b, epsilon = 1e-9);
    }
    // docs/model.md#rider-scaling: DLF · m_r · g.
    assert_relative_eq!(
        r.peak_force_n,
        p.metrics.dynamic_load_factor.unwrap() * 60.0 * G_M_S2,
        epsilon = 1e-9
    );
    assert_eq!(r.assumption, LINEAR_SCALING_ASSUMPTION);
    assert!(rider_profile(&p, 0.0).is_none());
}

#[test]
fn a_prediction_serialises_to_the_shape_of_api_md() {
    // docs/api.md#predictions: {source: "fitted" | "breed_mass" | "breed_template", coefficients,
    // profile: {phase_pct: [101], back_force_n: [101]}, metrics, load_kg}.
    let h = horse("h", "Arab", 420.0, vec![trial("h1", Side::Left, 1.0, None)]);
    let all = vec![h.clone()];
    let p = predict(&h, &breed_models(&all), &all, None).unwrap();
    let v = serde_json::to_value(&p).unwrap();
    assert_eq!(v["source"], "breed_mass");
    assert_eq!(v["profile"]["phase_pct"].as_array().unwrap().len(), 101);
    assert_eq!(v["profile"]["back_force_n"].as_array().unwrap().len(), 101);
    assert!(v["coefficients"]["ks1"].is_number());
    assert!(v["metrics"]["peak_n"].is_number());
    assert_eq!(v["load_kg"], 12.0);
    let back: horseback::model::prediction::Prediction = serde_json::from_value(v).unwrap();
    assert_eq!(back, p);
}
