//! The breed models (docs/model.md#predictions): per breed, springs proportional to body
//! mass (`k = κ·M`, κ by least squares through the origin) and dampers as the breed mean,
//! from the breed's fitted horses, else all fitted horses, else the thesis's sound horses.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{mean, sample_sd, HorseData};
use crate::model::back::Coefficients;
use crate::model::reference::{breed_key, THESIS_HORSES};

/// The breed key of the all-horses model in [`breed_models`]' output; no real breed key
/// can contain `*` ([`breed_key`] keeps only letters, digits and `_`).
pub const ALL_HORSES_KEY: &str = "*";

/// The four springs of the back model, here as `κ` (N/m per kg of body mass).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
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
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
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
    let member = |h: &crate::model::reference::ThesisHorse| Member {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::prediction::test_support::with_jrfs;
    use crate::model::prediction::TrialSummary;

    fn coefficients(ks1: f64, kh1: f64, ks2: f64, kh2: f64, b: [f64; 4]) -> Coefficients {
        Coefficients {
            ks1,
            bs1: b[0],
            kh1,
            bh1: b[1],
            ks2,
            bs2: b[2],
            kh2,
            bh2: b[3],
        }
    }

    /// A horse with one trial that has joint forces and, when given, a good fit.
    fn horse(id: &str, breed: &str, mass_kg: f64, fit: Option<Coefficients>) -> HorseData {
        let trial = TrialSummary {
            fit,
            fit_r: fit.map(|_| 0.9),
            ..with_jrfs(&format!("{id}-t1"), vec![1.0; 100], vec![1.0; 100])
        };
        crate::model::prediction::test_support::horse(id, breed, mass_kg, vec![trial])
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn a_horse_s_springs_are_kappa_times_its_mass_and_its_dampers_the_breed_mean() {
        let model = BreedModel {
            breed_key: "arab".into(),
            breed: "Arab".into(),
            horses: 1,
            fitted_horses: 1,
            source: BreedModelSource::Breed,
            kappa: Springs {
                ks1: 0.25,
                kh1: 0.5,
                ks2: 0.125,
                kh2: 0.375,
            },
            kappa_sd: None,
            dampers: Dampers {
                bs1: 1.0,
                bh1: 2.0,
                bs2: 3.0,
                bh2: 4.0,
            },
            dampers_sd: None,
            from_horses: vec!["a".into()],
        };
        // k = κ·M with M = 500 kg: 0.25·500 = 125, 0.5·500 = 250, 0.125·500 = 62.5, 0.375·500 = 187.5.
        assert_eq!(
            model.coefficients_for(500.0),
            coefficients(125.0, 250.0, 62.5, 187.5, [1.0, 2.0, 3.0, 4.0])
        );
    }

    #[test]
    fn kappa_is_the_least_squares_slope_through_the_origin() {
        // Two Arabs: 400 kg with ks1 = 80 (k/M = 0.2), 600 kg with ks1 = 150 (k/M = 0.25).
        let a = horse(
            "a",
            "Arab",
            400.0,
            Some(coefficients(80.0, 200.0, 20.0, 200.0, [1.0, 5.0, 1.0, 5.0])),
        );
        let b = horse(
            "b",
            "Arab",
            600.0,
            Some(coefficients(
                150.0,
                300.0,
                30.0,
                300.0,
                [3.0, 7.0, 3.0, 7.0],
            )),
        );
        let fjord = horse("c", "Fjord", 500.0, None);
        let models = breed_models(&[fjord, b, a]);
        let keys: Vec<&str> = models.iter().map(|m| m.breed_key.as_str()).collect();
        assert_eq!(keys, ["arab", "fjord", ALL_HORSES_KEY]);
        let arab = &models[0];
        assert_eq!(arab.source, BreedModelSource::Breed);
        assert_eq!((arab.horses, arab.fitted_horses), (2, 2));
        assert_eq!(arab.from_horses, ["a", "b"]);
        // κ = Σ M k / Σ M² = (400·80 + 600·150) / (400² + 600²) = 122000 / 520000.
        assert!(
            close(arab.kappa.ks1, 122_000.0 / 520_000.0),
            "{}",
            arab.kappa.ks1
        );
        // kh1: (400·200 + 600·300) / 520000 = 260000 / 520000 = 0.5.
        assert!(close(arab.kappa.kh1, 0.5), "{}", arab.kappa.kh1);
        // The spread of k/M over {0.2, 0.25}: |0.25 − 0.2| / √2.
        let sd = arab.kappa_sd.expect("two horses");
        assert!(close(sd.ks1, 0.05 / 2f64.sqrt()), "{}", sd.ks1);
        // Dampers: the mean of 1 and 3, with sample SD 2 / √2.
        assert!(close(arab.dampers.bs1, 2.0));
        assert!(close(arab.dampers_sd.expect("two horses").bs1, 2f64.sqrt()));
        // The Fjord, with no fitted horse, takes the all-horses values (the same two Arabs).
        let (fjord, all) = (&models[1], &models[2]);
        assert_eq!(fjord.source, BreedModelSource::AllHorses);
        assert_eq!((fjord.horses, fjord.fitted_horses), (1, 0));
        assert_eq!(fjord.kappa, all.kappa);
        assert_eq!((all.horses, all.fitted_horses), (3, 2));
    }

    #[test]
    fn one_fitted_horse_gives_kappa_k_over_m_and_no_spread() {
        let models = breed_models(&[horse(
            "a",
            "Arab",
            400.0,
            Some(coefficients(80.0, 200.0, 20.0, 100.0, [1.0; 4])),
        )]);
        // Σ M k / Σ M² = M k / M² = k / M.
        assert!(close(models[0].kappa.ks1, 80.0 / 400.0));
        assert!(close(models[0].kappa.kh2, 100.0 / 400.0));
        assert_eq!(models[0].kappa_sd, None);
        assert_eq!(models[0].dampers_sd, None);
    }

    #[test]
    fn with_no_fitted_horse_the_thesis_s_sound_horses_of_the_breed_are_used() {
        let models = breed_models(&[horse("q", "quarter horse", 500.0, None)]);
        let qh = &models[0];
        assert_eq!(qh.source, BreedModelSource::Thesis);
        assert_eq!(
            qh.from_horses,
            [
                "thesis:Quarter Horse H1",
                "thesis:Quarter Horse H2",
                "thesis:Quarter Horse H3"
            ]
        );
        // Table 1 masses 454, 541, 513 kg; Table 3 Ks1 61.5, 92.5, 68.0 N/m.
        let num = 454.0 * 61.5 + 541.0 * 92.5 + 513.0 * 68.0;
        let den = 454.0f64.powi(2) + 541.0f64.powi(2) + 513.0f64.powi(2);
        assert!(
            close(qh.kappa.ks1, num / den),
            "{} vs {}",
            qh.kappa.ks1,
            num / den
        );
        // Table 3 Bs1 of the three: 1.8, 0.8, 1.5 N·s/m; their mean is 4.1 / 3.
        assert!(close(qh.dampers.bs1, 4.1 / 3.0), "{}", qh.dampers.bs1);
        // A breed the thesis did not study: its six sound horses (thoroughbred H3 was lame).
        let fjord = thesis_model("fjord", "Fjord", 1);
        assert_eq!(fjord.from_horses.len(), 6);
        assert!(!fjord
            .from_horses
            .contains(&"thesis:Thoroughbred H3".to_string()));
    }

    #[test]
    fn the_model_for_a_breed_is_its_own_else_all_horses_else_the_thesis_s() {
        let a = horse(
            "a",
            "Arab",
            400.0,
            Some(coefficients(80.0, 200.0, 20.0, 100.0, [1.0; 4])),
        );
        let models = breed_models(&[a]);
        assert_eq!(model_for(" ARAB ", &models).breed_key, "arab");
        assert_eq!(model_for("Fjord", &models).breed_key, ALL_HORSES_KEY);
        let none = model_for("Paso Fino", &[]);
        assert!(matches!(none, std::borrow::Cow::Owned(_)));
        assert_eq!(none.source, BreedModelSource::Thesis);
        assert_eq!(none.from_horses, ["thesis:Paso Fino H1"]);
    }
}
