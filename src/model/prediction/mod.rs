//! Predictions for every horse (docs/model.md#predictions): the per-breed mass-proportional back-model
//! coefficients, the horse's predicted back-force profile from the best source available,
//! its uncertainty, the GRF symmetry index of its left and right trials (docs/model.md#profile-metrics), and the
//! profile scaled to a rider (docs/model.md#rider-scaling, linear-scaling assumption).
//!
//! Pure: the service gathers each horse's processed trials into [`HorseData`] and stores
//! what these functions return.
//!
//! # The hierarchy (best first; every [`Prediction`] says which it used)
//!
//! 1. [`PredictionSource::Fitted`]: the mean of the horse's own fitted coefficients (over
//!    its trials whose fit has `r ≥` [`MIN_FIT_R`]) applied to each of its own trials'
//!    joint reaction forces.
//! 2. [`PredictionSource::MeasuredImu`]: with no usable lab fit, the horse's phone
//!    recordings (docs/model.md#field-measurement): each recording's measured profile for
//!    the reference 12 kg, scaled to the load and anchored, averaged. A horse with both a
//!    fit and recordings keeps the fit and shows their agreement ([`FieldAgreement`]).
//! 3. [`PredictionSource::BreedMass`]: springs `k = κ_breed · M`, dampers the breed mean
//!    ([`BreedModel`]), applied to the horse's own trials' JRFs.
//! 4. [`PredictionSource::BreedTemplate`]: with no trial of its own that has joint forces,
//!    the JRFs of the breed's trials (all horses' trials when the breed has none), each
//!    scaled by body mass `M_horse / M_trial_horse`, resampled to a common stride (the
//!    mean stride time of those trials, at [`TEMPLATE_FS_HZ`]), averaged per horse and then
//!    over horses, and run through the back model with the breed-and-mass coefficients.
//!
//! In 1 and 3 the back model runs on each trial at its own sample rate and stride, and
//! the per-trial profiles, normalised to 101 points (0..=100 % of the stride), are
//! averaged. The metrics are those of the mean profile (its first 100 points, the 101st
//! repeating the first), so that the numbers and the plot agree.
//!
//! Trials without joint forces (the approximate GRF model) cannot feed a JRF-based
//! prediction: they are skipped and the prediction says so. Their fits are skipped too,
//! because coefficients fitted to GRF inputs do not apply to joint forces.
//!
//! # The weight anchor (docs/model.md#weight-anchor)
//!
//! Every profile here (the horse's own fit, breed-and-mass, the template, and each member
//! behind the spread and the band) is the anchored back force under the prediction's load
//! (`load_kg`, the reference 12 kg unless asked otherwise): after the 101-point
//! normalisation its stride mean (the mean of points 0–99) is moved to `load_kg · 9.80665`
//! N, so the profile's mean is the load's weight, its dynamic load factor is at least 1
//! (see [`crate::model::STANDARD_GRAVITY_M_S2`] for the 0.034 % between the two g's), and a
//! rider's profile, scaled by `m_r / load_kg`, averages the rider's weight and peaks at no
//! less than it. The thesis model left the mean free, which let a horse's predicted peak
//! fall below the load's own weight.
//!
//! # Mass scaling of the template, and what it implies
//!
//! With the JRFs scaled by `s = M/M_t` and the springs `k = κ·M = s·κ·M_t`, each
//! spring-damper `b·x' + s·k_t·x = s·f` is `(b/s)·x' + k_t·x = f`: the template for a
//! horse of mass `M` is the template horse's own-mass model with its dampers divided by
//! `s`. The static part (`b → 0`, and the stride mean of every term) does not change
//! with mass; only the dynamics do. So, by this model, a heavier horse of the same breed
//! does not pass on larger back forces unless its own JRFs or fit say so.
//!
//! # The files
//!
//! - `data.rs`: what prediction needs from the service ([`TrialSummary`], [`HorseData`]).
//! - `breed.rs`: the breed models ([`BreedModel`], [`breed_models`], [`model_for`]).
//! - `profile.rs`: one anchored 101-point profile and the pointwise means.
//! - `uncertainty.rs`: the mean profile of the members, its metrics and their spread.
//! - `template.rs`: the breed template's mass-scaled inputs ([`Templates`]).
//! - `predict.rs`: the hierarchy itself ([`predict`], [`Prediction`]).
//! - `symmetry.rs`: the GRF symmetry index of a horse ([`symmetry`]).
//! - `rider.rs`: a profile scaled to a rider ([`rider_profile`]).

mod agreement;
mod breed;
mod data;
mod measured;
mod predict;
mod profile;
mod rider;
mod symmetry;
mod template;
mod uncertainty;

pub use agreement::{agreement, FieldAgreement};
pub use breed::{
    breed_models, model_for, thesis_model, BreedModel, BreedModelSource, Dampers, Springs,
    ALL_HORSES_KEY,
};
pub use data::{HorseData, RecordingSummary, TrialSummary, MIN_FIT_R};
pub use predict::{
    predict, predict_with, BreedModelRef, Prediction, PredictionSource, DEFAULT_LOAD_KG,
};
pub use profile::{Profile, PROFILE_POINTS};
pub use rider::{rider_profile, RiderProfile};
pub use symmetry::{symmetry, symmetry_of, SidePeaks, Soundness, Symmetry, SOUND_SI_PCT};
pub use template::{template_inputs, TemplateInput, Templates, TEMPLATE_FS_HZ};
pub use uncertainty::{Band, MetricSpread, Uncertainty, UncertaintyBasis};

#[cfg(test)]
mod test_support;

fn mean(v: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x;
        n += 1;
    }
    (n > 0).then(|| s / n as f64)
}

/// Sample standard deviation (`n − 1`); `None` below two values.
fn sample_sd(v: &[f64]) -> Option<f64> {
    if v.len() < 2 {
        return None;
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    Some((v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mean_is_the_sum_over_the_count_and_none_when_empty() {
        // (1 + 2 + 3 + 4) / 4 = 2.5
        assert_eq!(mean([1.0, 2.0, 3.0, 4.0]), Some(2.5));
        assert_eq!(mean(std::iter::empty()), None);
    }

    #[test]
    fn the_sample_sd_divides_by_n_minus_one() {
        // Mean 5; squared deviations 9+1+1+1+0+0+4+16 = 32; 32 / 7 under the root.
        let sd = sample_sd(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]).expect("eight values");
        assert!((sd - (32.0f64 / 7.0).sqrt()).abs() < 1e-12, "{sd}");
        // Two values a apart: sd = a / √2.
        let two = sample_sd(&[10.0, 13.0]).expect("two values");
        assert!((two - 3.0 / 2f64.sqrt()).abs() < 1e-12, "{two}");
        assert_eq!(sample_sd(&[1.0]), None);
    }
}
