//! Which source each horse's prediction comes from, best first, and the load it is for.

use super::*;
use crate::model::prediction::breed_models;
use crate::model::prediction::test_support::{self as support, with_jrfs};

const G: f64 = 9.80665;

/// A trial at 200 Hz, with the idealised walk's joint forces when `jrfs`.
fn trial(id: &str, fit: Option<Coefficients>, jrfs: bool) -> TrialSummary {
    let (f1, f2) = crate::model::reference::idealised_walk_forces(200);
    let t = if jrfs {
        with_jrfs(id, f1, f2)
    } else {
        support::trial(id)
    };
    TrialSummary {
        fit,
        fit_r: fit.map(|_| 0.9),
        ..t
    }
}

fn horse(id: &str, mass_kg: f64, trials: Vec<TrialSummary>) -> HorseData {
    support::horse(id, "Arab", mass_kg, trials)
}

fn stride_mean(p: &Prediction) -> f64 {
    p.profile.back_force_n[..100].iter().sum::<f64>() / 100.0
}

/// A fitted 400 kg Arab, an unfitted 500 kg one with joint forces, a 450 kg one with a
/// GRF-only trial.
fn herd() -> Vec<HorseData> {
    let fit = crate::model::reference::THESIS_HORSES[0].coefficients;
    vec![
        horse("a", 400.0, vec![trial("a1", Some(fit), true)]),
        horse("b", 500.0, vec![trial("b1", None, true)]),
        horse("c", 450.0, vec![trial("c1", None, false)]),
    ]
}

#[test]
fn sources_rank_fitted_then_phone_then_breed_mass_then_template() {
    use PredictionSource::*;
    assert_eq!(
        [
            Fitted.rank(),
            MeasuredImu.rank(),
            BreedMass.rank(),
            BreedTemplate.rank()
        ],
        [0, 1, 2, 3]
    );
    assert!(Fitted < BreedMass && BreedMass < BreedTemplate);
}

#[test]
fn each_horse_gets_the_best_source_it_has_data_for() {
    let all = herd();
    let models = breed_models(&all);
    let fit = crate::model::reference::THESIS_HORSES[0].coefficients;
    let p: Vec<Prediction> = all
        .iter()
        .map(|h| predict(h, &models, &all, None).expect("a prediction"))
        .collect();
    assert_eq!(p[0].source, PredictionSource::Fitted);
    assert_eq!(p[0].coefficients, Some(fit));
    assert_eq!(p[0].breed_model, None);
    // One fitted horse: κ = k/400, so b's springs are k·500/400 and its dampers a's.
    assert_eq!(p[1].source, PredictionSource::BreedMass);
    assert!((p[1].coefficients.expect("coefficients").ks1 - fit.ks1 * 500.0 / 400.0).abs() < 1e-9);
    assert!((p[1].coefficients.expect("coefficients").kh2 - fit.kh2 * 500.0 / 400.0).abs() < 1e-9);
    assert!((p[1].coefficients.expect("coefficients").bs1 - fit.bs1).abs() < 1e-12);
    assert_eq!(p[1].from_horses, ["a", "b"]);
    // c has no joint forces of its own: the breed template of a's and b's trials.
    assert_eq!(p[2].source, PredictionSource::BreedTemplate);
    assert!((p[2].coefficients.expect("coefficients").ks1 - fit.ks1 * 450.0 / 400.0).abs() < 1e-9);
    assert_eq!(p[2].from_trials, ["a1", "b1"]);
    assert_eq!(p[2].uncertainty.basis, UncertaintyBasis::BreedHorses);
    assert_eq!(p[2].uncertainty.n, 2);
    assert!(p[2]
        .assumptions
        .iter()
        .any(|a| a.contains("1 trial(s) without joint forces")));
    // Every profile is anchored: its stride mean is the 12 kg load's weight.
    for pred in &p {
        assert_eq!(pred.load_kg, DEFAULT_LOAD_KG);
        assert!(
            (stride_mean(pred) - 12.0 * G).abs() < 1e-9,
            "{}",
            pred.horse_id
        );
        assert!((pred.metrics.mean_n - 12.0 * G).abs() < 1e-9);
    }
}

#[test]
fn another_load_moves_the_mean_to_its_weight() {
    let all = herd();
    let models = breed_models(&all);
    let p = predict(&all[0], &models, &all, Some(60.0)).expect("a prediction");
    assert_eq!(p.load_kg, 60.0);
    // 60 kg · 9.80665 m/s² = 588.399 N.
    assert!(
        (stride_mean(&p) - 588.399).abs() < 1e-9,
        "{}",
        stride_mean(&p)
    );
    // A load that is not positive falls back to the default.
    let p = predict(&all[0], &models, &all, Some(-1.0)).expect("a prediction");
    assert_eq!(p.load_kg, 12.0);
}

#[test]
fn no_mass_or_no_joint_forces_anywhere_gives_no_prediction() {
    let all = herd();
    let models = breed_models(&all);
    assert!(predict(&horse("z", 0.0, vec![]), &models, &all, None).is_none());
    let grf_only = vec![horse("c", 450.0, vec![trial("c1", None, false)])];
    let models = breed_models(&grf_only);
    assert!(predict(&grf_only[0], &models, &grf_only, None).is_none());
}
