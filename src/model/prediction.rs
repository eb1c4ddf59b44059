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
//! 2. [`PredictionSource::BreedMass`]: springs `k = κ_breed · M`, dampers the breed mean
//!    ([`BreedModel`]), applied to the horse's own trials' JRFs.
//! 3. [`PredictionSource::BreedTemplate`]: with no trial of its own that has joint forces,
//!    the JRFs of the breed's trials (all horses' trials when the breed has none), each
//!    scaled by body mass `M_horse / M_trial_horse`, resampled to a common stride (the
//!    mean stride time of those trials, at [`TEMPLATE_FS_HZ`]), averaged per horse and then
//!    over horses, and run through the back model with the breed-and-mass coefficients.
//!
//! In 1 and 2 the back model runs on each trial at its own sample rate and stride, and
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

use std::collections::{BTreeMap, BTreeSet};

use serde::{Deserialize, Serialize};

use super::back::{back_force, load_weight_n, Coefficients};
use super::metrics::{
    normalise_101, profile_metrics, resample_periodic, ProfileMetrics, LINEAR_SCALING_ASSUMPTION,
};
use super::reference::{breed_key, THESIS_HORSES};
use super::Side;
use super::MODEL_VERSION;

/// The load assumed for the dynamic load factor when none is given: the thesis's 12 kg.
pub const DEFAULT_LOAD_KG: f64 = 12.0;
/// A fit whose Pearson `r` is below this is not used as the horse's coefficients (it
/// explains less than a quarter of the measured variance; the thesis's hand tuning
/// reached 0.81 ± 0.04).
pub const MIN_FIT_R: f64 = 0.5;
/// Sample rate of the breed template's common stride, Hz.
pub const TEMPLATE_FS_HZ: f64 = 200.0;
/// Points of a profile: 0, 1, …, 100 % of the stride.
pub const PROFILE_POINTS: usize = 101;
/// Soundness threshold on the GRF symmetry index, % (docs/model.md#profile-metrics: sound horses are above
/// 95% symmetric).
pub const SOUND_SI_PCT: f64 = 5.0;
/// The breed key of the all-horses model in [`breed_models`]' output; no real breed key
/// can contain `*` ([`breed_key`] keeps only letters, digits and `_`).
pub const ALL_HORSES_KEY: &str = "*";

/// What prediction needs from one processed trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialSummary {
    pub trial_id: String,
    /// The observed side (the model's "left").
    pub side: Side,
    /// Stride time, s.
    pub stride_time_s: f64,
    /// Sample rate of the series, Hz.
    pub fs_hz: f64,
    /// `|P_top|` of the fore chain over one stride from the fore strike, N; `None` for a
    /// trial without kinematics (approximate model).
    pub fore_top_force_n: Option<Vec<f64>>,
    /// `|P_hip|` on the same (fore) cycle, N; `None` without kinematics.
    pub hip_force_n: Option<Vec<f64>>,
    /// Peak vertical GRF of the observed fore hoof, N.
    pub fore_grf_z_peak_n: f64,
    /// Peak vertical GRF of the observed hind hoof, N.
    pub hind_grf_z_peak_n: f64,
    /// The fitted coefficients when the trial had back sensors.
    pub fit: Option<Coefficients>,
    /// Pearson `r` of that fit.
    pub fit_r: Option<f64>,
    /// Load on the back during the trial, kg (the pipeline's, 12 kg when none was given).
    pub load_kg: f64,
    /// The model version that processed the trial.
    pub model_version: String,
}

impl TrialSummary {
    /// The fore top and hip forces when the trial has both, of equal length (≥ 2
    /// samples) and a usable stride.
    pub fn jrfs(&self) -> Option<(&[f64], &[f64])> {
        let f1 = self.fore_top_force_n.as_deref()?;
        let f2 = self.hip_force_n.as_deref()?;
        let usable = f1.len() == f2.len()
            && f1.len() >= 2
            && self.fs_hz > 0.0
            && self.stride_time_s > 0.0
            && f1.iter().chain(f2).all(|v| v.is_finite());
        usable.then_some((f1, f2))
    }

    /// The fit, when it is of joint forces and good enough ([`MIN_FIT_R`]).
    pub fn usable_fit(&self) -> Option<&Coefficients> {
        self.jrfs()?;
        let good = self.fit_r.is_some_and(|r| r >= MIN_FIT_R);
        self.fit.as_ref().filter(|_| good)
    }
}

/// One horse and its processed trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HorseData {
    pub id: String,
    pub name: String,
    /// Breed as entered (free text); grouped by [`breed_key`].
    pub breed: String,
    pub mass_kg: f64,
    pub height_m: Option<f64>,
    pub trials: Vec<TrialSummary>,
}

impl HorseData {
    /// The element-wise mean of the horse's usable fits and the trials they came from.
    pub fn fitted_coefficients(&self) -> Option<(Coefficients, Vec<String>)> {
        let fitted: Vec<&TrialSummary> = self
            .trials
            .iter()
            .filter(|t| t.usable_fit().is_some())
            .collect();
        let mean =
            super::reference::mean_coefficients(fitted.iter().filter_map(|t| t.usable_fit()))?;
        Some((mean, fitted.iter().map(|t| t.trial_id.clone()).collect()))
    }
}

/// The four springs of the back model, here as `κ` (N/m per kg of body mass).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Springs {
    pub ks1: f64,
    pub kh1: f64,
    pub ks2: f64,
    pub kh2: f64,
}

impl Springs {
    fn from_array(v: [f64; 4]) -> Self {
        Springs {
            ks1: v[0],
            kh1: v[1],
            ks2: v[2],
            kh2: v[3],
        }
    }
}

/// The four dampers of the back model, N·s/m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Dampers {
    pub bs1: f64,
    pub bh1: f64,
    pub bs2: f64,
    pub bh2: f64,
}

impl Dampers {
    fn from_array(v: [f64; 4]) -> Self {
        Dampers {
            bs1: v[0],
            bh1: v[1],
            bs2: v[2],
            bh2: v[3],
        }
    }
}

/// Which horses a breed model's coefficients came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BreedModelSource {
    /// The breed's own fitted horses.
    Breed,
    /// Every fitted horse (the breed has none).
    AllHorses,
    /// No horse is fitted at all: the thesis's sound horses of the breed (Table 1 mass,
    /// Table 3 coefficients), or all six sound ones for a breed it did not study.
    Thesis,
}

/// A breed's mass-proportional back model (docs/model.md#predictions): `k = κ·M` for each spring, the
/// dampers as the breed mean.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BreedModel {
    /// Normalised key ([`breed_key`]); [`ALL_HORSES_KEY`] for the all-horses model.
    pub breed_key: String,
    /// The breed as first entered (by horse id), for display.
    pub breed: String,
    /// Horses of the breed.
    pub horses: usize,
    /// Of those, horses with at least one usable fit.
    pub fitted_horses: usize,
    pub source: BreedModelSource,
    /// `κ = Σ M_i k_i / Σ M_i²` per spring (least squares through the origin over the
    /// source horses, one `k_i` per horse = the mean of its fits), N/m per kg.
    pub kappa: Springs,
    /// Spread of the horses' own `k_i / M_i` about it (sample standard deviation), N/m
    /// per kg; `None` with fewer than two horses.
    pub kappa_sd: Option<Springs>,
    /// Mean damper of the source horses, N·s/m.
    pub dampers: Dampers,
    /// Sample standard deviation of the horses' dampers, N·s/m; `None` below two horses.
    pub dampers_sd: Option<Dampers>,
    /// Ids of the horses the coefficients came from (thesis horses as `thesis:<breed> H1`).
    pub from_horses: Vec<String>,
}

impl BreedModel {
    /// The coefficients for a horse of `mass_kg`: `k = κ·M`, `b` the breed mean.
    pub fn coefficients_for(&self, mass_kg: f64) -> Coefficients {
        let (k, b) = (self.kappa, self.dampers);
        Coefficients {
            ks1: k.ks1 * mass_kg,
            bs1: b.bs1,
            kh1: k.kh1 * mass_kg,
            bh1: b.bh1,
            ks2: k.ks2 * mass_kg,
            bs2: b.bs2,
            kh2: k.kh2 * mass_kg,
            bh2: b.bh2,
        }
    }
}

/// One horse's contribution to a breed model: mass and coefficients.
struct Member {
    id: String,
    mass_kg: f64,
    coefficients: Coefficients,
}

fn springs_of(c: &Coefficients) -> [f64; 4] {
    [c.ks1, c.kh1, c.ks2, c.kh2]
}

fn dampers_of(c: &Coefficients) -> [f64; 4] {
    [c.bs1, c.bh1, c.bs2, c.bh2]
}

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

/// κ, its spread, the damper means and their spread over `members` (non-empty).
#[allow(clippy::type_complexity)]
fn fit_members(members: &[Member]) -> (Springs, Option<Springs>, Dampers, Option<Dampers>) {
    let m2: f64 = members.iter().map(|m| m.mass_kg * m.mass_kg).sum();
    let mut kappa = [0.0; 4];
    let mut kappa_sd = [0.0; 4];
    let mut damp = [0.0; 4];
    let mut damp_sd = [0.0; 4];
    let mut have_sd = true;
    for j in 0..4 {
        kappa[j] = members
            .iter()
            .map(|m| m.mass_kg * springs_of(&m.coefficients)[j])
            .sum::<f64>()
            / m2;
        let ratios: Vec<f64> = members
            .iter()
            .map(|m| springs_of(&m.coefficients)[j] / m.mass_kg)
            .collect();
        let ds: Vec<f64> = members
            .iter()
            .map(|m| dampers_of(&m.coefficients)[j])
            .collect();
        damp[j] = mean(ds.iter().copied()).expect("members are non-empty");
        match (sample_sd(&ratios), sample_sd(&ds)) {
            (Some(a), Some(b)) => {
                kappa_sd[j] = a;
                damp_sd[j] = b;
            }
            _ => have_sd = false,
        }
    }
    (
        Springs::from_array(kappa),
        have_sd.then(|| Springs::from_array(kappa_sd)),
        Dampers::from_array(damp),
        have_sd.then(|| Dampers::from_array(damp_sd)),
    )
}

fn build_model(
    key: &str,
    breed: &str,
    horses: usize,
    fitted: usize,
    source: BreedModelSource,
    members: &[Member],
) -> BreedModel {
    let (kappa, kappa_sd, dampers, dampers_sd) = fit_members(members);
    BreedModel {
        breed_key: key.to_string(),
        breed: breed.to_string(),
        horses,
        fitted_horses: fitted,
        source,
        kappa,
        kappa_sd,
        dampers,
        dampers_sd,
        from_horses: members.iter().map(|m| m.id.clone()).collect(),
    }
}

/// The thesis's sound horses of a breed key (all six sound ones when it studied none of
/// that breed) as breed-model members.
fn thesis_members(key: Option<&str>) -> Vec<Member> {
    let member = |h: &super::reference::ThesisHorse| Member {
        id: format!("thesis:{} {}", h.breed, h.label),
        mass_kg: h.mass_kg,
        coefficients: h.coefficients,
    };
    let of_breed: Vec<Member> = THESIS_HORSES
        .iter()
        .filter(|h| h.sound && key.is_some_and(|k| breed_key(h.breed) == k))
        .map(member)
        .collect();
    if !of_breed.is_empty() {
        return of_breed;
    }
    THESIS_HORSES
        .iter()
        .filter(|h| h.sound)
        .map(member)
        .collect()
}

/// The model from the thesis's horses for a breed key (see [`BreedModelSource::Thesis`]).
pub fn thesis_model(key: &str, breed: &str, horses: usize) -> BreedModel {
    let k = (key != ALL_HORSES_KEY).then_some(key);
    build_model(
        key,
        breed,
        horses,
        0,
        BreedModelSource::Thesis,
        &thesis_members(k),
    )
}

/// One model per breed among `horses` (sorted by breed key), then the all-horses model
/// (key [`ALL_HORSES_KEY`]). A breed with no fitted horse gets the all-horses values
/// (source `AllHorses`); with no fitted horse at all, the thesis's (source `Thesis`).
/// Each fitted horse enters once, with the mean of its usable fits.
pub fn breed_models(horses: &[HorseData]) -> Vec<BreedModel> {
    let mut sorted: Vec<&HorseData> = horses
        .iter()
        .filter(|h| h.mass_kg > 0.0 && h.mass_kg.is_finite())
        .collect();
    sorted.sort_by(|a, b| a.id.cmp(&b.id));
    let mut groups: BTreeMap<String, Vec<&HorseData>> = BTreeMap::new();
    for h in &sorted {
        groups.entry(breed_key(&h.breed)).or_default().push(h);
    }
    let member = |h: &HorseData| {
        h.fitted_coefficients().map(|(c, _)| Member {
            id: h.id.clone(),
            mass_kg: h.mass_kg,
            coefficients: c,
        })
    };
    let all_members: Vec<Member> = sorted.iter().filter_map(|h| member(h)).collect();
    let all = if all_members.is_empty() {
        thesis_model(ALL_HORSES_KEY, "All horses", sorted.len())
    } else {
        build_model(
            ALL_HORSES_KEY,
            "All horses",
            sorted.len(),
            all_members.len(),
            BreedModelSource::AllHorses,
            &all_members,
        )
    };
    let mut out = Vec::with_capacity(groups.len() + 1);
    for (key, group) in &groups {
        let display = &group[0].breed;
        let members: Vec<Member> = group.iter().filter_map(|h| member(h)).collect();
        let model = if !members.is_empty() {
            build_model(
                key,
                display,
                group.len(),
                members.len(),
                BreedModelSource::Breed,
                &members,
            )
        } else if !all_members.is_empty() {
            BreedModel {
                breed_key: key.clone(),
                breed: display.clone(),
                horses: group.len(),
                fitted_horses: 0,
                ..all.clone()
            }
        } else {
            thesis_model(key, display, group.len())
        };
        out.push(model);
    }
    out.push(all);
    out
}

/// The model for `breed`: its own entry in `models`, else the all-horses entry, else the
/// thesis's.
pub fn model_for<'m>(breed: &str, models: &'m [BreedModel]) -> std::borrow::Cow<'m, BreedModel> {
    let key = breed_key(breed);
    models
        .iter()
        .find(|m| m.breed_key == key)
        .or_else(|| models.iter().find(|m| m.breed_key == ALL_HORSES_KEY))
        .map(std::borrow::Cow::Borrowed)
        .unwrap_or_else(|| std::borrow::Cow::Owned(thesis_model(&key, breed, 0)))
}

/// Where a prediction's profile came from (docs/model.md#predictions), best first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum PredictionSource {
    /// The horse's own fitted coefficients on its own trials' JRFs.
    Fitted,
    /// Breed-and-mass coefficients on the horse's own trials' JRFs.
    BreedMass,
    /// Breed-and-mass coefficients on the breed's JRFs scaled by body mass.
    BreedTemplate,
}

impl PredictionSource {
    /// Confidence rank: 0 is the most confident.
    pub fn rank(self) -> u8 {
        match self {
            PredictionSource::Fitted => 0,
            PredictionSource::BreedMass => 1,
            PredictionSource::BreedTemplate => 2,
        }
    }
}

/// A back-force profile over one stride, 101 points at 0, 1, …, 100 %.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    pub phase_pct: Vec<f64>,
    /// Force under the load on the back, N.
    pub back_force_n: Vec<f64>,
}

/// The envelope of the members' profiles (pointwise lowest and highest), N, 101 points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Band {
    pub lower_n: Vec<f64>,
    pub upper_n: Vec<f64>,
}

/// Sample standard deviations of the metrics over the members; `None` below two members.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricSpread {
    pub peak_n: Option<f64>,
    pub min_n: Option<f64>,
    pub mean_n: Option<f64>,
    pub range_n: Option<f64>,
    pub dynamic_load_factor: Option<f64>,
    pub stride_frequency_hz: Option<f64>,
}

/// What the spread is taken over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UncertaintyBasis {
    /// The horse's own trials, each run through the back model with the prediction's
    /// coefficients.
    HorseTrials,
    /// The template's horses, each (the mean of its scaled JRFs) run through the back
    /// model.
    BreedHorses,
}

/// The uncertainty of a prediction's metrics and profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Uncertainty {
    pub basis: UncertaintyBasis,
    /// Members the spread is taken over.
    pub n: usize,
    pub sd: MetricSpread,
    /// `None` below two members.
    pub band: Option<Band>,
    /// What the spread does not cover.
    pub note: String,
}

/// The breed model a prediction's coefficients came from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct BreedModelRef {
    pub breed_key: String,
    pub source: BreedModelSource,
}

/// A horse's predicted back force (docs/model.md#predictions, docs/api.md#predictions).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Prediction {
    pub horse_id: String,
    pub source: PredictionSource,
    /// The coefficients used (N/m, N·s/m).
    pub coefficients: Coefficients,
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
}

/// The per-member profiles, 101 points each, and each member's stride time (s).
struct Members {
    profiles: Vec<Vec<f64>>,
    stride_times_s: Vec<f64>,
}

/// The anchored back force (docs/model.md#weight-anchor) of one stride under `load_kg`, normalised to
/// 101 points: the thesis's back force, normalised, then shifted so that the mean of
/// points 0–99 (the stride, the 101st repeating the first) is the load's weight. Anchoring
/// after the normalisation makes the profile's own mean, which [`metrics_101`] reports,
/// exactly the weight.
fn profile_101(f1: &[f64], f2: &[f64], c: &Coefficients, fs_hz: f64, load_kg: f64) -> Vec<f64> {
    let mut p = normalise_101(&back_force(f1, f2, c, fs_hz).back_force_n);
    anchor_profile_101(&mut p, load_weight_n(load_kg));
    p
}

/// Shift a 101-point profile so that its stride mean (points 0–99) is `weight_n`.
fn anchor_profile_101(p: &mut [f64], weight_n: f64) {
    let stride = &p[..PROFILE_POINTS - 1];
    let shift = weight_n - stride.iter().sum::<f64>() / stride.len() as f64;
    p.iter_mut().for_each(|v| *v += shift);
}

fn pointwise_mean(profiles: &[Vec<f64>]) -> Vec<f64> {
    let n = profiles.len() as f64;
    (0..PROFILE_POINTS)
        .map(|i| profiles.iter().map(|p| p[i]).sum::<f64>() / n)
        .collect()
}

/// Metrics of a 101-point profile (its first 100 points: the 101st repeats the first).
fn metrics_101(profile: &[f64], stride_time_s: f64, load_kg: f64) -> Option<ProfileMetrics> {
    profile_metrics(&profile[..PROFILE_POINTS - 1], stride_time_s, Some(load_kg))
}

/// The mean profile, its metrics and the spread over the members (non-empty).
fn summarise(
    members: &Members,
    load_kg: f64,
    basis: UncertaintyBasis,
    note: &str,
) -> Option<(Profile, ProfileMetrics, Uncertainty)> {
    let mean_profile = pointwise_mean(&members.profiles);
    let stride = mean(members.stride_times_s.iter().copied())?;
    let metrics = metrics_101(&mean_profile, stride, load_kg)?;
    let each: Vec<ProfileMetrics> = members
        .profiles
        .iter()
        .zip(&members.stride_times_s)
        .filter_map(|(p, t)| metrics_101(p, *t, load_kg))
        .collect();
    let sd = |f: fn(&ProfileMetrics) -> f64| sample_sd(&each.iter().map(f).collect::<Vec<_>>());
    let spread = MetricSpread {
        peak_n: sd(|m| m.peak_n),
        min_n: sd(|m| m.min_n),
        mean_n: sd(|m| m.mean_n),
        range_n: sd(|m| m.range_n),
        dynamic_load_factor: sd(|m| m.dynamic_load_factor.unwrap_or(f64::NAN))
            .filter(|v| v.is_finite()),
        stride_frequency_hz: sd(|m| m.stride_frequency_hz),
    };
    let band = (members.profiles.len() >= 2).then(|| Band {
        lower_n: (0..PROFILE_POINTS)
            .map(|i| {
                members
                    .profiles
                    .iter()
                    .map(|p| p[i])
                    .fold(f64::INFINITY, f64::min)
            })
            .collect(),
        upper_n: (0..PROFILE_POINTS)
            .map(|i| {
                members
                    .profiles
                    .iter()
                    .map(|p| p[i])
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect(),
    });
    let profile = Profile {
        phase_pct: (0..PROFILE_POINTS).map(|i| i as f64).collect(),
        back_force_n: mean_profile,
    };
    let uncertainty = Uncertainty {
        basis,
        n: members.profiles.len(),
        sd: spread,
        band,
        note: note.to_string(),
    };
    Some((profile, metrics, uncertainty))
}

/// Profiles of `trials` (each with JRFs) under coefficients `c`, anchored at `load_kg`.
fn own_members(trials: &[&TrialSummary], c: &Coefficients, load_kg: f64) -> Members {
    let mut m = Members {
        profiles: Vec::new(),
        stride_times_s: Vec::new(),
    };
    for t in trials {
        if let Some((f1, f2)) = t.jrfs() {
            m.profiles.push(profile_101(f1, f2, c, t.fs_hz, load_kg));
            m.stride_times_s.push(t.stride_time_s);
        }
    }
    m
}

/// One stride resampled periodically to `n` samples at phases `i/n`.
fn resample_stride(series: &[f64], n: usize) -> Vec<f64> {
    let mut r = resample_periodic(series, n + 1);
    r.truncate(n);
    r
}

/// One template horse's back-model inputs, scaled to the predicted horse's mass, on the
/// common stride (N).
#[derive(Debug, Clone, PartialEq)]
pub struct TemplateInput {
    pub horse_id: String,
    pub fore_top_force_n: Vec<f64>,
    pub hip_force_n: Vec<f64>,
}

/// The breed template's inputs for a horse of `mass_kg`: per template horse (sorted by
/// id), the mean of its trials' JRFs resampled to `n` samples and scaled by
/// `mass_kg / M_trial_horse`; and the trial ids used.
pub fn template_inputs(
    template: &[(&HorseData, &TrialSummary)],
    mass_kg: f64,
    n: usize,
) -> (Vec<TemplateInput>, Vec<String>) {
    let (per_kg, trials) = inputs_per_kg(template, n);
    (scale_inputs(&per_kg, mass_kg), trials)
}

/// [`template_inputs`] for a horse of 1 kg (N/kg): the mass-free part, which a template
/// computes once for all the horses it predicts.
fn inputs_per_kg(
    template: &[(&HorseData, &TrialSummary)],
    n: usize,
) -> (Vec<TemplateInput>, Vec<String>) {
    let mut per_horse: BTreeMap<&str, (Vec<f64>, Vec<f64>, usize)> = BTreeMap::new();
    let mut trials = Vec::new();
    for (h, t) in template {
        let Some((f1, f2)) = t.jrfs() else { continue };
        let s = 1.0 / h.mass_kg;
        let e = per_horse
            .entry(h.id.as_str())
            .or_insert_with(|| (vec![0.0; n], vec![0.0; n], 0));
        for (acc, v) in e.0.iter_mut().zip(resample_stride(f1, n)) {
            *acc += s * v;
        }
        for (acc, v) in e.1.iter_mut().zip(resample_stride(f2, n)) {
            *acc += s * v;
        }
        e.2 += 1;
        trials.push(t.trial_id.clone());
    }
    let horses = per_horse
        .into_iter()
        .map(|(id, (a, b, k))| {
            let k = k as f64;
            TemplateInput {
                horse_id: id.to_string(),
                fore_top_force_n: a.into_iter().map(|v| v / k).collect(),
                hip_force_n: b.into_iter().map(|v| v / k).collect(),
            }
        })
        .collect();
    (horses, trials)
}

fn scale_inputs(per_kg: &[TemplateInput], mass_kg: f64) -> Vec<TemplateInput> {
    let scale = |v: &[f64]| v.iter().map(|x| x * mass_kg).collect();
    per_kg
        .iter()
        .map(|i| TemplateInput {
            horse_id: i.horse_id.clone(),
            fore_top_force_n: scale(&i.fore_top_force_n),
            hip_force_n: scale(&i.hip_force_n),
        })
        .collect()
}

/// One breed template (module docs, source 3): the trials it draws on and, computed on
/// first use, their mass-free inputs on the common stride.
struct Template<'a> {
    /// `false`: the all-horses template, for a breed with no trial that has JRFs.
    same_breed: bool,
    pairs: Vec<(&'a HorseData, &'a TrialSummary)>,
    prepared: std::sync::OnceLock<PreparedTemplate>,
}

struct PreparedTemplate {
    /// Samples of the common stride, and its length `n / TEMPLATE_FS_HZ`, s.
    n: usize,
    stride_s: f64,
    per_kg: Vec<TemplateInput>,
    trials: Vec<String>,
}

impl Template<'_> {
    fn prepared(&self) -> &PreparedTemplate {
        self.prepared.get_or_init(|| {
            let stride_s = mean(self.pairs.iter().map(|(_, t)| t.stride_time_s))
                .expect("a template has trials");
            let n = ((stride_s * TEMPLATE_FS_HZ).round() as usize).max(2);
            let (per_kg, trials) = inputs_per_kg(&self.pairs, n);
            PreparedTemplate {
                n,
                stride_s: n as f64 / TEMPLATE_FS_HZ,
                per_kg,
                trials,
            }
        })
    }
}

/// The breed templates of a population, grouped once (by breed key, and over all horses)
/// so that predicting each of many horses does not search the whole population again.
pub struct Templates<'a> {
    by_breed: std::collections::HashMap<String, Template<'a>>,
    all: Option<Template<'a>>,
}

impl<'a> Templates<'a> {
    /// The templates of `all`: the trials with JRFs of horses with a usable mass.
    pub fn new(all: &'a [HorseData]) -> Self {
        let mut by_breed: std::collections::HashMap<String, Template<'a>> =
            std::collections::HashMap::new();
        let mut every = Vec::new();
        for h in all
            .iter()
            .filter(|h| h.mass_kg > 0.0 && h.mass_kg.is_finite())
        {
            let with_jrfs: Vec<&TrialSummary> =
                h.trials.iter().filter(|t| t.jrfs().is_some()).collect();
            if with_jrfs.is_empty() {
                continue;
            }
            let breed = by_breed
                .entry(breed_key(&h.breed))
                .or_insert_with(|| Template {
                    same_breed: true,
                    pairs: Vec::new(),
                    prepared: std::sync::OnceLock::new(),
                });
            for t in with_jrfs {
                breed.pairs.push((h, t));
                every.push((h, t));
            }
        }
        let all = (!every.is_empty()).then(|| Template {
            same_breed: false,
            pairs: every,
            prepared: std::sync::OnceLock::new(),
        });
        Templates { by_breed, all }
    }

    /// The template for a breed key: the breed's own, else the all-horses one.
    fn for_breed(&self, key: &str) -> Option<&Template<'a>> {
        self.by_breed.get(key).or(self.all.as_ref())
    }
}

/// Predict a horse's back force (docs/model.md#predictions; hierarchy in the module docs) for the
/// dynamic load factor under `load_kg` (default [`DEFAULT_LOAD_KG`]). `models` are
/// [`breed_models`] of the population, `all` the population (for the template). `None`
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
    let mut assumptions = skipped_trials(horse);
    let with_jrfs: Vec<&TrialSummary> =
        horse.trials.iter().filter(|t| t.jrfs().is_some()).collect();
    let own_note = "spread of the horse's own trials under one coefficient set; it does not include the coefficients' own uncertainty";
    let from_trials: Vec<String> = with_jrfs.iter().map(|t| t.trial_id.clone()).collect();

    if let Some((c, fitted)) = horse.fitted_coefficients() {
        assumptions.push(format!(
            "coefficients: the mean of the horse's {} fitted trial(s): {}",
            fitted.len(),
            fitted.join(", ")
        ));
        let (profile, metrics, uncertainty) = summarise(
            &own_members(&with_jrfs, &c, load_kg),
            load_kg,
            UncertaintyBasis::HorseTrials,
            own_note,
        )?;
        return Some(Prediction {
            horse_id: horse.id.clone(),
            source: PredictionSource::Fitted,
            coefficients: c,
            profile,
            metrics,
            load_kg,
            uncertainty,
            breed_model: None,
            from_horses: vec![horse.id.clone()],
            from_trials,
            model_version: MODEL_VERSION.to_string(),
            assumptions: finish_assumptions(assumptions, &with_jrfs),
        });
    }

    let model = model_for(&horse.breed, models);
    let c = model.coefficients_for(horse.mass_kg);
    assumptions.push(breed_model_sentence(&model, horse));
    let breed_model = Some(BreedModelRef {
        breed_key: model.breed_key.clone(),
        source: model.source,
    });
    let mut from_horses = model.from_horses.clone();

    if !with_jrfs.is_empty() {
        let (profile, metrics, uncertainty) = summarise(
            &own_members(&with_jrfs, &c, load_kg),
            load_kg,
            UncertaintyBasis::HorseTrials,
            own_note,
        )?;
        from_horses.push(horse.id.clone());
        return Some(Prediction {
            horse_id: horse.id.clone(),
            source: PredictionSource::BreedMass,
            coefficients: c,
            profile,
            metrics,
            load_kg,
            uncertainty,
            breed_model,
            from_horses: sorted_unique(from_horses),
            from_trials,
            model_version: MODEL_VERSION.to_string(),
            assumptions: finish_assumptions(assumptions, &with_jrfs),
        });
    }

    let template = templates.for_breed(&breed_key(&horse.breed))?;
    let same_breed = template.same_breed;
    let prepared = template.prepared();
    let (n, stride_s) = (prepared.n, prepared.stride_s);
    let inputs = scale_inputs(&prepared.per_kg, horse.mass_kg);
    let trials = prepared.trials.clone();
    let whose = if same_breed {
        format!("of the breed `{}`", horse.breed)
    } else {
        format!(
            "of all breeds (no horse of the breed `{}` has one)",
            horse.breed
        )
    };
    assumptions.push(format!(
        "no trial of its own with joint forces: a template from the JRFs of {} trial(s) of {} horse(s) {whose}, scaled by body mass (M_horse / M_trial_horse), resampled to their mean stride of {stride_s:.3} s at {TEMPLATE_FS_HZ} Hz and averaged per horse, then over horses; the stride time is not scaled with size",
        trials.len(),
        inputs.len(),
    ));
    // The profile is the back force of the mean input (the back model is not linear in
    // its input, so this differs from the mean of the horses' profiles); the spread is
    // over the horses' own profiles.
    let mean_f1 = pointwise_mean_n(inputs.iter().map(|i| &i.fore_top_force_n), n);
    let mean_f2 = pointwise_mean_n(inputs.iter().map(|i| &i.hip_force_n), n);
    let central = Members {
        profiles: vec![profile_101(&mean_f1, &mean_f2, &c, TEMPLATE_FS_HZ, load_kg)],
        stride_times_s: vec![stride_s],
    };
    let per_horse = Members {
        profiles: inputs
            .iter()
            .map(|i| profile_101(&i.fore_top_force_n, &i.hip_force_n, &c, TEMPLATE_FS_HZ, load_kg))
            .collect(),
        stride_times_s: vec![stride_s; inputs.len()],
    };
    let note = "spread over the template's horses, each through the back model; it does not include the coefficients' uncertainty";
    let (profile, metrics, _) = summarise(&central, load_kg, UncertaintyBasis::BreedHorses, note)?;
    let (_, _, uncertainty) = summarise(&per_horse, load_kg, UncertaintyBasis::BreedHorses, note)?;
    from_horses.extend(inputs.iter().map(|i| i.horse_id.clone()));
    let template_trials: Vec<&TrialSummary> = template.pairs.iter().map(|(_, t)| *t).collect();
    Some(Prediction {
        horse_id: horse.id.clone(),
        source: PredictionSource::BreedTemplate,
        coefficients: c,
        profile,
        metrics,
        load_kg,
        uncertainty,
        breed_model,
        from_horses: sorted_unique(from_horses),
        from_trials: trials,
        model_version: MODEL_VERSION.to_string(),
        assumptions: finish_assumptions(assumptions, &template_trials),
    })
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

fn pointwise_mean_n<'a>(series: impl Iterator<Item = &'a Vec<f64>>, n: usize) -> Vec<f64> {
    let mut acc = vec![0.0; n];
    let mut k = 0.0;
    for s in series {
        for (a, v) in acc.iter_mut().zip(s) {
            *a += v;
        }
        k += 1.0;
    }
    acc.into_iter().map(|v| v / k).collect()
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

/// Adds the sentences every prediction carries.
fn finish_assumptions(mut a: Vec<String>, trials: &[&TrialSummary]) -> Vec<String> {
    let versions: BTreeSet<&str> = trials.iter().map(|t| t.model_version.as_str()).collect();
    if versions.iter().any(|v| *v != MODEL_VERSION) {
        a.push(format!(
            "some trials were processed by another model version ({}); reprocess them for {MODEL_VERSION}",
            versions.into_iter().collect::<Vec<_>>().join(", ")
        ));
    }
    a.push("the back-force model's output (m) is read as the force under the load on the back, in N, as the thesis does".to_string());
    a.push("weight anchor (a departure from the thesis, docs/model.md#weight-anchor): the profile keeps the thesis model's shape, with its stride mean moved to the load's weight (load_kg × 9.80665 N), because a load moving with the back averages its own weight over a stride".to_string());
    a
}

/// The GRF symmetry of a horse's left and right trials (docs/model.md#profile-metrics).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Symmetry {
    /// `SI = |L − R| / (0.5 (L + R)) · 100 %` of the mean peak vertical fore GRF per side.
    pub si_fore_pct: Option<f64>,
    /// The same for the hind hooves.
    pub si_hind_pct: Option<f64>,
    /// Mean peak vertical GRF of the left trials' fore hoof, N.
    pub left_fore_peak_n: f64,
    pub right_fore_peak_n: f64,
    pub left_hind_peak_n: f64,
    pub right_hind_peak_n: f64,
    pub left_trials: usize,
    pub right_trials: usize,
    /// Either index above [`SOUND_SI_PCT`].
    pub possibly_unsound: bool,
    /// The larger of the two indices, %.
    pub si_max_pct: Option<f64>,
    pub note: String,
}

/// The symmetry of a horse with trials on both sides (`None` otherwise). The horse is
/// flagged when the fore or the hind index exceeds 5 %: a lameness of either pair of
/// limbs shows in its own GRFs.
pub fn symmetry(horse: &HorseData) -> Option<Symmetry> {
    let side_mean = |side: Side, f: fn(&TrialSummary) -> f64| {
        let v: Vec<f64> = horse
            .trials
            .iter()
            .filter(|t| t.side == side)
            .map(f)
            .filter(|v| v.is_finite())
            .collect();
        mean(v.iter().copied()).map(|m| (m, v.len()))
    };
    let (lf, nl) = side_mean(Side::Left, |t| t.fore_grf_z_peak_n)?;
    let (rf, nr) = side_mean(Side::Right, |t| t.fore_grf_z_peak_n)?;
    let (lh, _) = side_mean(Side::Left, |t| t.hind_grf_z_peak_n)?;
    let (rh, _) = side_mean(Side::Right, |t| t.hind_grf_z_peak_n)?;
    let si_fore = super::metrics::symmetry_index_pct(lf, rf);
    let si_hind = super::metrics::symmetry_index_pct(lh, rh);
    let si_max = match (si_fore, si_hind) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    };
    let possibly_unsound = si_max.is_some_and(|s| s > SOUND_SI_PCT);
    let fmt = |v: Option<f64>| v.map_or("unknown".to_string(), |v| format!("{v:.1}%"));
    let note = if possibly_unsound {
        format!(
            "possibly unsound: GRF symmetry index fore {}, hind {} (sound horses are below {SOUND_SI_PCT}%); have the horse examined",
            fmt(si_fore),
            fmt(si_hind)
        )
    } else {
        format!(
            "GRF symmetry index fore {}, hind {}: below {SOUND_SI_PCT}%",
            fmt(si_fore),
            fmt(si_hind)
        )
    };
    Some(Symmetry {
        si_fore_pct: si_fore,
        si_hind_pct: si_hind,
        left_fore_peak_n: lf,
        right_fore_peak_n: rf,
        left_hind_peak_n: lh,
        right_hind_peak_n: rh,
        left_trials: nl,
        right_trials: nr,
        possibly_unsound,
        si_max_pct: si_max,
        note,
    })
}

/// A prediction's profile scaled to a rider (docs/model.md#rider-scaling).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RiderProfile {
    pub rider_mass_kg: f64,
    pub phase_pct: Vec<f64>,
    /// The prediction's profile times `rider_mass_kg / load_kg`, N.
    pub back_force_n: Vec<f64>,
    /// `DLF · m_r · g`, N (the peak of `back_force_n`).
    pub peak_force_n: f64,
    /// Its range, N.
    pub range_n: f64,
    pub assumption: String,
}

/// The profile for a rider of `rider_mass_kg`: linear in the load (the assumption is
/// stated in the answer). `None` for a non-positive mass.
pub fn rider_profile(pred: &Prediction, rider_mass_kg: f64) -> Option<RiderProfile> {
    if !(rider_mass_kg > 0.0 && rider_mass_kg.is_finite()) {
        return None;
    }
    let scale = rider_mass_kg / pred.load_kg;
    let back_force_n: Vec<f64> = pred
        .profile
        .back_force_n
        .iter()
        .map(|v| v * scale)
        .collect();
    Some(RiderProfile {
        rider_mass_kg,
        phase_pct: pred.profile.phase_pct.clone(),
        back_force_n,
        peak_force_n: pred.metrics.peak_n * scale,
        range_n: pred.metrics.range_n * scale,
        assumption: LINEAR_SCALING_ASSUMPTION.to_string(),
    })
}
