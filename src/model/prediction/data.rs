//! What prediction needs from the service: one processed trial ([`TrialSummary`]) and one
//! horse with its trials ([`HorseData`]), and which of a trial's joint forces and fit are
//! usable (docs/model.md#predictions).

use serde::{Deserialize, Serialize};

use crate::model::back::Coefficients;
use crate::model::Side;

/// A fit whose Pearson `r` is below this is not used as the horse's coefficients (it
/// explains less than a quarter of the measured variance; the thesis's hand tuning
/// reached 0.81 ± 0.04).
pub const MIN_FIT_R: f64 = 0.5;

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
    /// Breed as entered (free text); grouped by [`breed_key`](crate::model::reference::breed_key).
    pub breed: String,
    pub mass_kg: f64,
    pub height_m: Option<f64>,
    pub trials: Vec<TrialSummary>,
    /// Its phone recordings' profiles (docs/model.md#field-measurement).
    #[serde(default)]
    pub recordings: Vec<RecordingSummary>,
}

/// What prediction needs from one phone recording: its measured profile
/// (docs/model.md#field-measurement), `F(t) = m_load · (g + a_v(t))` for the reference load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordingSummary {
    pub trial_id: String,
    /// Force under `load_kg` over one stride, N, 101 points (the 101st repeats the first).
    pub force_n: Vec<f64>,
    /// The stride-to-stride standard deviation at each point, N.
    pub spread_n: Vec<f64>,
    /// The reference load of `force_n`, kg (12).
    pub load_kg: f64,
    pub stride_time_s: f64,
    pub strides: usize,
}

impl RecordingSummary {
    /// Usable: 101 finite points each, a positive load and stride.
    pub fn usable(&self) -> bool {
        self.force_n.len() == super::PROFILE_POINTS
            && self.spread_n.len() == super::PROFILE_POINTS
            && self.load_kg > 0.0
            && self.stride_time_s > 0.0
            && self
                .force_n
                .iter()
                .chain(&self.spread_n)
                .all(|v| v.is_finite())
    }
}

impl HorseData {
    /// The element-wise mean of the horse's usable fits and the trials they came from.
    pub fn fitted_coefficients(&self) -> Option<(Coefficients, Vec<String>)> {
        let fitted: Vec<&TrialSummary> = self
            .trials
            .iter()
            .filter(|t| t.usable_fit().is_some())
            .collect();
        let mean = crate::model::reference::mean_coefficients(
            fitted.iter().filter_map(|t| t.usable_fit()),
        )?;
        Some((mean, fitted.iter().map(|t| t.trial_id.clone()).collect()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::prediction::test_support::{horse, with_jrfs};

    fn coefficients(k: f64, b: f64) -> Coefficients {
        Coefficients {
            ks1: k,
            bs1: b,
            kh1: 2.0 * k,
            bh1: 2.0 * b,
            ks2: 3.0 * k,
            bs2: 3.0 * b,
            kh2: 4.0 * k,
            bh2: 4.0 * b,
        }
    }

    fn trial(id: &str, fit: Option<(Coefficients, f64)>) -> TrialSummary {
        TrialSummary {
            fit: fit.map(|f| f.0),
            fit_r: fit.map(|f| f.1),
            ..with_jrfs(id, vec![1.0; 100], vec![2.0; 100])
        }
    }

    #[test]
    fn joint_forces_are_usable_only_whole_finite_and_of_equal_length() {
        let ok = trial("a", None);
        assert!(ok.jrfs().is_some());
        let mut t = ok.clone();
        t.hip_force_n = Some(vec![2.0; 99]);
        assert!(t.jrfs().is_none(), "unequal lengths");
        let mut t = ok.clone();
        t.fore_top_force_n = None;
        assert!(t.jrfs().is_none(), "approximate model: no joint forces");
        let mut t = ok.clone();
        t.fore_top_force_n.as_mut().expect("set above")[7] = f64::NAN;
        assert!(t.jrfs().is_none(), "a NaN sample");
        let mut t = ok.clone();
        t.stride_time_s = 0.0;
        assert!(t.jrfs().is_none(), "no stride");
        let mut t = ok;
        t.fore_top_force_n = Some(vec![1.0]);
        t.hip_force_n = Some(vec![2.0]);
        assert!(t.jrfs().is_none(), "one sample");
    }

    #[test]
    fn a_fit_is_used_from_r_0_5_and_only_on_joint_forces() {
        let c = coefficients(100.0, 1.0);
        assert!(
            trial("a", Some((c, 0.5))).usable_fit().is_some(),
            "r = MIN_FIT_R counts"
        );
        assert!(trial("a", Some((c, 0.49))).usable_fit().is_none());
        let mut grf_only = trial("a", Some((c, 0.9)));
        grf_only.hip_force_n = None;
        assert!(
            grf_only.usable_fit().is_none(),
            "a fit of GRF inputs does not apply to JRFs"
        );
    }

    #[test]
    fn the_horse_s_coefficients_are_the_element_wise_mean_of_its_usable_fits() {
        let horse = horse(
            "h",
            "Arab",
            450.0,
            vec![
                trial("t1", Some((coefficients(100.0, 1.0), 0.9))),
                trial("t2", Some((coefficients(200.0, 3.0), 0.8))),
                trial("t3", Some((coefficients(900.0, 9.0), 0.1))),
                trial("t4", None),
            ],
        );
        let (mean, from) = horse.fitted_coefficients().expect("two usable fits");
        // (100 + 200) / 2 = 150 per unit of k, (1 + 3) / 2 = 2 per unit of b; t3's r is too low.
        assert_eq!(mean, coefficients(150.0, 2.0));
        assert_eq!(from, ["t1", "t2"]);
        let none = HorseData {
            trials: vec![trial("t4", None)],
            ..horse
        };
        assert_eq!(none.fitted_coefficients(), None);
    }
}
