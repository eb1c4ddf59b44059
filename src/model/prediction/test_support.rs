//! Builders for this module's unit tests: a processed trial and a horse, with defaults for
//! everything a test does not look at.

use super::{HorseData, TrialSummary};
use crate::model::Side;

/// A left trial of a 1 s stride at 200 Hz, peak vertical GRFs 5000 N fore and 4000 N
/// hind, under 12 kg, of this model version; no joint forces and no fit.
pub(super) fn trial(id: &str) -> TrialSummary {
    TrialSummary {
        trial_id: id.into(),
        side: Side::Left,
        stride_time_s: 1.0,
        fs_hz: 200.0,
        fore_top_force_n: None,
        hip_force_n: None,
        fore_grf_z_peak_n: 5000.0,
        hind_grf_z_peak_n: 4000.0,
        fit: None,
        fit_r: None,
        load_kg: 12.0,
        model_version: crate::model::MODEL_VERSION.into(),
    }
}

/// [`trial`] with the fore top force `f1` and the hip force `f2`, N.
pub(super) fn with_jrfs(id: &str, f1: Vec<f64>, f2: Vec<f64>) -> TrialSummary {
    TrialSummary {
        fore_top_force_n: Some(f1),
        hip_force_n: Some(f2),
        ..trial(id)
    }
}

/// A horse of `breed` and `mass_kg` with `trials`.
pub(super) fn horse(id: &str, breed: &str, mass_kg: f64, trials: Vec<TrialSummary>) -> HorseData {
    HorseData {
        id: id.into(),
        name: id.into(),
        breed: breed.into(),
        mass_kg,
        height_m: None,
        trials,
        recordings: Vec::new(),
    }
}
