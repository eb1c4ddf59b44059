//! Horse–rider matching (`horseback::requests::matching` over `model::matching`): the
//! score formula by hand, validation, properties of the ranking (proptest), and scenarios
//! on the demo's seven thesis horses that a therapist would recognise. The candidates and
//! requests built here serve the files of this folder.

mod demo_horses;
mod properties;
mod score;

use horseback::model::matching::{Candidates, HorseCandidate, PredictedNumbers};
use horseback::model::prediction::{PredictionSource, Symmetry};
use horseback::model::reference::breed_key;
use horseback::model::G_M_S2;
use horseback::problem::InvalidInput;
use horseback::requests::matching::{MatchRequest, MatchResponse, Needs, Rider, TargetIn};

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
