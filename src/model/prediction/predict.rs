//! The prediction itself (docs/model.md#predictions): the hierarchy of sources, best first
//! (the horse's own fit, breed-and-mass coefficients on its own joint forces, the breed
//! template), the [`Prediction`] it answers, and the sentences that say what was assumed
//! or skipped.

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

use super::agreement::{agreement, FieldAgreement};
use super::breed::{model_for, BreedModel, BreedModelSource};
use super::measured::{measured_sentences, measured_summary};
use super::profile::{pointwise_mean_n, profile_101, Profile};
use super::template::{scale_inputs, TemplateInput, Templates, TEMPLATE_FS_HZ};
use super::uncertainty::{own_members, summarise, Members, Uncertainty, UncertaintyBasis};
use super::{HorseData, RecordingSummary, TrialSummary, MIN_FIT_R};
use crate::model::back::Coefficients;
use crate::model::metrics::ProfileMetrics;
use crate::model::reference::breed_key;
use crate::model::MODEL_VERSION;

/// The load assumed for the dynamic load factor when none is given: the thesis's 12 kg.
pub const DEFAULT_LOAD_KG: f64 = 12.0;

wire_enum! {
    /// Where a prediction's profile came from (docs/model.md#predictions), best first.
    #[serde(rename_all = "snake_case")]
    pub enum PredictionSource {
        /// The horse's own fitted coefficients on its own trials' JRFs.
        Fitted,
        /// The horse's own phone recordings on the saddle (docs/model.md#field-measurement).
        MeasuredImu,
        /// Breed-and-mass coefficients on the horse's own trials' JRFs.
        BreedMass,
        /// Breed-and-mass coefficients on the breed's JRFs scaled by body mass.
        BreedTemplate,
    }
}

impl PredictionSource {
    /// Confidence rank: 0 is the most confident.
    pub fn rank(self) -> u8 {
        match self {
            PredictionSource::Fitted => 0,
            PredictionSource::MeasuredImu => 1,
            PredictionSource::BreedMass => 2,
            PredictionSource::BreedTemplate => 3,
        }
    }

    /// Its key, as the API writes it (`fitted`, `measured_imu`, `breed_mass`, `breed_template`).
    pub fn key(self) -> &'static str {
        match self {
            PredictionSource::Fitted => "fitted",
            PredictionSource::MeasuredImu => "measured_imu",
            PredictionSource::BreedMass => "breed_mass",
            PredictionSource::BreedTemplate => "breed_template",
        }
    }

    /// Where the prediction comes from, in words for people (pages and plot subtitles).
    pub fn in_words(self) -> &'static str {
        match self {
            PredictionSource::Fitted => "Measured and fitted on this horse",
            PredictionSource::MeasuredImu => "Measured with a phone on this horse's saddle",
            PredictionSource::BreedMass => "From its breed and body mass, on its own trials",
            PredictionSource::BreedTemplate => "Breed template, no trial of its own",
        }
    }
}

/// The breed model a prediction's coefficients came from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct BreedModelRef {
    pub breed_key: String,
    pub source: BreedModelSource,
}

/// A horse's predicted back force (docs/model.md#predictions, docs/api.md#predictions).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Prediction {
    pub horse_id: String,
    pub source: PredictionSource,
    /// The back model's coefficients used (N/m, N·s/m); null for a profile measured with a
    /// phone, which needs no back model.
    pub coefficients: Option<Coefficients>,
    pub profile: Profile,
    /// Metrics of the profile under `load_kg`.
    pub metrics: ProfileMetrics,
    /// The load the dynamic load factor refers to, kg.
    pub load_kg: f64,
    pub uncertainty: Uncertainty,
    /// The breed model behind breed-and-mass and template coefficients.
    pub breed_model: Option<BreedModelRef>,
    /// Every horse whose data entered (coefficients or JRFs), sorted.
    pub from_horses: Vec<String>,
    /// The trials whose JRFs entered.
    pub from_trials: Vec<String>,
    pub model_version: String,
    /// Everything assumed or skipped, in words.
    pub assumptions: Vec<String>,
    /// For a horse with both a lab fit and phone recordings: how the phone's profile
    /// agrees with the fit's under the same load (docs/model.md#field-agreement).
    #[serde(default)]
    pub field_agreement: Option<FieldAgreement>,
}

/// Predict a horse's back force (docs/model.md#predictions; hierarchy in the module docs) for the
/// dynamic load factor under `load_kg` (default [`DEFAULT_LOAD_KG`]). `models` are
/// [`breed_models`](super::breed_models) of the population, `all` the population (for the template). `None`
/// when no trial with joint forces exists anywhere, or the horse's mass is not positive.
pub fn predict(
    horse: &HorseData,
    models: &[BreedModel],
    all: &[HorseData],
    load_kg: Option<f64>,
) -> Option<Prediction> {
    predict_with(horse, models, &Templates::new(all), load_kg)
}

/// [`predict`] with the population's templates prepared once ([`Templates::new`]), for
/// predicting many horses of one population.
pub fn predict_with(
    horse: &HorseData,
    models: &[BreedModel],
    templates: &Templates<'_>,
    load_kg: Option<f64>,
) -> Option<Prediction> {
    if !(horse.mass_kg > 0.0 && horse.mass_kg.is_finite()) {
        return None;
    }
    let load_kg = load_kg
        .filter(|l| *l > 0.0 && l.is_finite())
        .unwrap_or(DEFAULT_LOAD_KG);
    let mut own = Own::of(horse, load_kg);
    if let Some((c, fitted)) = horse.fitted_coefficients() {
        own.assumptions.push(format!(
            "coefficients: the mean of the horse's {} fitted trial(s): {}",
            fitted.len(),
            fitted.join(", ")
        ));
        return own.fitted(c);
    }
    if !own.recordings.is_empty() {
        return own.measured();
    }
    let model = model_for(&horse.breed, models);
    own.assumptions.push(breed_model_sentence(&model, horse));
    let breed = FromBreed {
        coefficients: model.coefficients_for(horse.mass_kg),
        breed_model: BreedModelRef {
            breed_key: model.breed_key.clone(),
            source: model.source,
        },
        from_horses: model.from_horses.clone(),
    };
    if !own.with_jrfs.is_empty() {
        return own.breed_mass(breed);
    }
    own.template(breed, templates)
}

/// What a horse brings to its own prediction: its trials with joint forces, its usable
/// phone recordings, and the assumptions said so far.
struct Own<'h> {
    horse: &'h HorseData,
    load_kg: f64,
    with_jrfs: Vec<&'h TrialSummary>,
    recordings: Vec<&'h RecordingSummary>,
    assumptions: Vec<String>,
}

/// The coefficients of the horse's breed model at its mass, the model, and the horses
/// whose fits made it.
struct FromBreed {
    coefficients: Coefficients,
    breed_model: BreedModelRef,
    from_horses: Vec<String>,
}

impl<'h> Own<'h> {
    fn of(horse: &'h HorseData, load_kg: f64) -> Own<'h> {
        Own {
            horse,
            load_kg,
            with_jrfs: horse.trials.iter().filter(|t| t.jrfs().is_some()).collect(),
            recordings: horse.recordings.iter().filter(|r| r.usable()).collect(),
            assumptions: skipped_trials(horse),
        }
    }

    /// The ids of the trials with joint forces.
    fn jrf_trials(&self) -> Vec<String> {
        self.with_jrfs.iter().map(|t| t.trial_id.clone()).collect()
    }

    /// The horse's own fitted coefficients `c` on its own trials' JRFs, with the phone's
    /// agreement when it has recordings too.
    fn fitted(self, c: Coefficients) -> Option<Prediction> {
        let summary = own_trials_summary(&self.with_jrfs, &c, self.load_kg)?;
        let entered = Entered {
            source: PredictionSource::Fitted,
            coefficients: Some(c),
            breed_model: None,
            from_horses: vec![self.horse.id.clone()],
            from_trials: self.jrf_trials(),
            checked: &self.with_jrfs,
        };
        let mut p = answer(self.horse, self.load_kg, summary, entered, self.assumptions);
        p.field_agreement = field_agreement(&p, &self.recordings, self.load_kg);
        Some(p)
    }

    /// The horse's own phone recordings on the saddle.
    fn measured(mut self) -> Option<Prediction> {
        let summary = measured_summary(&self.recordings, self.load_kg)?;
        self.assumptions
            .extend(measured_sentences(&self.recordings, self.load_kg));
        let entered = Entered {
            source: PredictionSource::MeasuredImu,
            coefficients: None,
            breed_model: None,
            from_horses: vec![self.horse.id.clone()],
            from_trials: self.recordings.iter().map(|r| r.trial_id.clone()).collect(),
            checked: &[],
        };
        Some(answer(
            self.horse,
            self.load_kg,
            summary,
            entered,
            self.assumptions,
        ))
    }

    /// The breed-and-mass coefficients on the horse's own trials' JRFs.
    fn breed_mass(self, breed: FromBreed) -> Option<Prediction> {
        let c = breed.coefficients;
        let summary = own_trials_summary(&self.with_jrfs, &c, self.load_kg)?;
        let mut from_horses = breed.from_horses;
        from_horses.push(self.horse.id.clone());
        let entered = Entered {
            source: PredictionSource::BreedMass,
            coefficients: Some(c),
            breed_model: Some(breed.breed_model),
            from_horses,
            from_trials: self.jrf_trials(),
            checked: &self.with_jrfs,
        };
        Some(answer(
            self.horse,
            self.load_kg,
            summary,
            entered,
            self.assumptions,
        ))
    }

    /// No trial of its own with joint forces: the breed-and-mass coefficients on the
    /// breed's template (all breeds' when it has none), scaled by body mass.
    fn template(mut self, breed: FromBreed, templates: &Templates<'_>) -> Option<Prediction> {
        let horse = self.horse;
        let c = breed.coefficients;
        let template = templates.for_breed(&breed_key(&horse.breed))?;
        let prepared = template.prepared();
        let (n, stride_s) = (prepared.n, prepared.stride_s);
        let inputs = scale_inputs(&prepared.per_kg, horse.mass_kg);
        let trials = prepared.trials.clone();
        let whose = if template.same_breed {
            format!("of the breed `{}`", horse.breed)
        } else {
            format!(
                "of all breeds (no horse of the breed `{}` has one)",
                horse.breed
            )
        };
        self.assumptions.push(format!(
            "no trial of its own with joint forces: a template from the JRFs of {} trial(s) of {} horse(s) {whose}, scaled by body mass (M_horse / M_trial_horse), resampled to their mean stride of {stride_s:.3} s at {TEMPLATE_FS_HZ} Hz and averaged per horse, then over horses; the stride time is not scaled with size",
            trials.len(),
            inputs.len(),
        ));
        let summary = template_summary(&inputs, &c, n, stride_s, self.load_kg)?;
        let mut from_horses = breed.from_horses;
        from_horses.extend(inputs.iter().map(|i| i.horse_id.clone()));
        let template_trials: Vec<&TrialSummary> = template.pairs.iter().map(|(_, t)| *t).collect();
        let entered = Entered {
            source: PredictionSource::BreedTemplate,
            coefficients: Some(c),
            breed_model: Some(breed.breed_model),
            from_horses,
            from_trials: trials,
            checked: &template_trials,
        };
        Some(answer(
            horse,
            self.load_kg,
            summary,
            entered,
            self.assumptions,
        ))
    }
}

/// The template's profile and spread: the profile is the back force of the mean input
/// (the back model is not linear in its input, so this differs from the mean of the
/// horses' profiles); the spread is over the horses' own profiles.
fn template_summary(
    inputs: &[TemplateInput],
    c: &Coefficients,
    n: usize,
    stride_s: f64,
    load_kg: f64,
) -> Option<(Profile, ProfileMetrics, Uncertainty)> {
    let mean_f1 = pointwise_mean_n(inputs.iter().map(|i| &i.fore_top_force_n), n);
    let mean_f2 = pointwise_mean_n(inputs.iter().map(|i| &i.hip_force_n), n);
    let central = Members {
        profiles: vec![profile_101(&mean_f1, &mean_f2, c, TEMPLATE_FS_HZ, load_kg)],
        stride_times_s: vec![stride_s],
    };
    let per_horse = Members {
        profiles: inputs
            .iter()
            .map(|i| {
                profile_101(
                    &i.fore_top_force_n,
                    &i.hip_force_n,
                    c,
                    TEMPLATE_FS_HZ,
                    load_kg,
                )
            })
            .collect(),
        stride_times_s: vec![stride_s; inputs.len()],
    };
    let note = "spread over the template's horses, each through the back model; it does not include the coefficients' uncertainty";
    let (profile, metrics, _) = summarise(&central, load_kg, UncertaintyBasis::BreedHorses, note)?;
    let (_, _, uncertainty) = summarise(&per_horse, load_kg, UncertaintyBasis::BreedHorses, note)?;
    Some((profile, metrics, uncertainty))
}

/// What entered a prediction besides its profile: the source and its coefficients, the
/// breed model behind them, the horses and trials whose data entered, and the trials whose
/// model version the assumptions check.
struct Entered<'t> {
    source: PredictionSource,
    coefficients: Option<Coefficients>,
    breed_model: Option<BreedModelRef>,
    from_horses: Vec<String>,
    from_trials: Vec<String>,
    checked: &'t [&'t TrialSummary],
}

/// The prediction of `horse` under `load_kg` from its summary (profile, metrics,
/// uncertainty), what entered it and the assumptions so far.
fn answer(
    horse: &HorseData,
    load_kg: f64,
    (profile, metrics, uncertainty): (Profile, ProfileMetrics, Uncertainty),
    entered: Entered<'_>,
    assumptions: Vec<String>,
) -> Prediction {
    Prediction {
        horse_id: horse.id.clone(),
        source: entered.source,
        coefficients: entered.coefficients,
        profile,
        metrics,
        load_kg,
        uncertainty,
        breed_model: entered.breed_model,
        from_horses: sorted_unique(entered.from_horses),
        from_trials: entered.from_trials,
        model_version: MODEL_VERSION.to_string(),
        assumptions: finish_assumptions(
            assumptions,
            entered.checked,
            entered.coefficients.is_some(),
        ),
        field_agreement: None,
    }
}

/// The mean profile, metrics and spread of the horse's own trials (with joint forces)
/// under coefficients `c` (sources 1 and 2).
fn own_trials_summary(
    with_jrfs: &[&TrialSummary],
    c: &Coefficients,
    load_kg: f64,
) -> Option<(Profile, ProfileMetrics, Uncertainty)> {
    let own_note = "spread of the horse's own trials under one coefficient set; it does not include the coefficients' own uncertainty";
    summarise(
        &own_members(with_jrfs, c, load_kg),
        load_kg,
        UncertaintyBasis::HorseTrials,
        own_note,
    )
}

fn sorted_unique(mut v: Vec<String>) -> Vec<String> {
    v.sort();
    v.dedup();
    v
}

/// Sentences for the horse's trials that cannot feed a prediction.
fn skipped_trials(horse: &HorseData) -> Vec<String> {
    let mut out = Vec::new();
    let skipped: Vec<&str> = horse
        .trials
        .iter()
        .filter(|t| t.jrfs().is_none())
        .map(|t| t.trial_id.as_str())
        .collect();
    if !skipped.is_empty() {
        out.push(format!(
            "{} trial(s) without joint forces (no kinematics: approximate model) were skipped, with any fit they have: {}",
            skipped.len(),
            skipped.join(", ")
        ));
    }
    let poor: Vec<&str> = horse
        .trials
        .iter()
        .filter(|t| t.jrfs().is_some() && t.fit.is_some() && t.usable_fit().is_none())
        .map(|t| t.trial_id.as_str())
        .collect();
    if !poor.is_empty() {
        out.push(format!(
            "fits with r below {MIN_FIT_R} were not used as the horse's coefficients: {}",
            poor.join(", ")
        ));
    }
    out
}

fn breed_model_sentence(model: &BreedModel, horse: &HorseData) -> String {
    let from = match model.source {
        BreedModelSource::Breed => format!("the breed's {} fitted horse(s)", model.from_horses.len()),
        BreedModelSource::AllHorses => format!(
            "all {} fitted horse(s), because no horse of the breed `{}` is fitted",
            model.from_horses.len(),
            horse.breed
        ),
        BreedModelSource::Thesis => format!(
            "the thesis's {} sound horse(s) (Table 1 mass, Table 3 coefficients), because no horse is fitted yet",
            model.from_horses.len()
        ),
    };
    format!(
        "coefficients: springs proportional to body mass (k = κ·M, κ fitted through the origin) and dampers as the mean, from {from}; M = {} kg",
        horse.mass_kg
    )
}

/// The agreement of the horse's phone recordings with its fitted prediction `p`, when it
/// has both.
fn field_agreement(
    p: &Prediction,
    recordings: &[&RecordingSummary],
    load_kg: f64,
) -> Option<FieldAgreement> {
    if recordings.is_empty() {
        return None;
    }
    let (phone, _, _) = measured_summary(recordings, load_kg)?;
    agreement(
        &p.profile.back_force_n,
        &phone.back_force_n,
        recordings.len(),
    )
}

/// Adds the sentences every prediction carries.
/// `back_model`: the profile came through the back model (every source but a phone's).
fn finish_assumptions(
    mut a: Vec<String>,
    trials: &[&TrialSummary],
    back_model: bool,
) -> Vec<String> {
    let versions: BTreeSet<&str> = trials.iter().map(|t| t.model_version.as_str()).collect();
    if versions.iter().any(|v| *v != MODEL_VERSION) {
        a.push(format!(
            "some trials were processed by another model version ({}); reprocess them for {MODEL_VERSION}",
            versions.into_iter().collect::<Vec<_>>().join(", ")
        ));
    }
    if !back_model {
        return a;
    }
    a.push("the back-force model's output (m) is read as the force under the load on the back, in N, as the thesis does".to_string());
    a.push("weight anchor (a departure from the thesis, docs/model.md#weight-anchor): the profile keeps the thesis model's shape, with its stride mean moved to the load's weight (load_kg × 9.80665 N), because a load moving with the back averages its own weight over a stride".to_string());
    a
}

#[cfg(test)]
mod tests;
