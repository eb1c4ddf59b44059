//! A prediction's profile scaled to a rider (docs/model.md#rider-scaling): the profile, its
//! peak and its range times `m_r / load_kg`, linear in the load, with the assumption stated
//! in the answer.

use serde::{Deserialize, Serialize};

use super::Prediction;
use crate::model::metrics::{LINEAR_SCALING_ASSUMPTION, PHONE_RIDER_ASSUMPTION};

/// A prediction's profile scaled to a rider (docs/model.md#rider-scaling).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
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
        assumption: if pred.source == super::PredictionSource::MeasuredImu {
            PHONE_RIDER_ASSUMPTION.to_string()
        } else {
            LINEAR_SCALING_ASSUMPTION.to_string()
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::metrics::profile_metrics;
    use crate::model::prediction::{
        MetricSpread, PredictionSource, Profile, Uncertainty, UncertaintyBasis,
    };

    const G: f64 = 9.80665;

    /// A prediction under 12 kg whose profile is `12·g + 10·sin(2π·i/100)`: its stride
    /// mean is the load's weight, its peak 10 N above it, its range 20 N.
    fn prediction() -> Prediction {
        let w = 12.0 * G;
        let back: Vec<f64> = (0..=100)
            .map(|i| w + 10.0 * (2.0 * std::f64::consts::PI * i as f64 / 100.0).sin())
            .collect();
        let metrics = profile_metrics(&back[..100], 1.0, Some(12.0)).expect("finite");
        Prediction {
            horse_id: "h".into(),
            source: PredictionSource::Fitted,
            coefficients: Some(crate::model::reference::THESIS_HORSES[0].coefficients),
            profile: Profile {
                phase_pct: (0..=100).map(f64::from).collect(),
                back_force_n: back,
            },
            metrics,
            load_kg: 12.0,
            uncertainty: Uncertainty {
                basis: UncertaintyBasis::HorseTrials,
                n: 1,
                sd: MetricSpread {
                    peak_n: None,
                    min_n: None,
                    mean_n: None,
                    range_n: None,
                    dynamic_load_factor: None,
                    stride_frequency_hz: None,
                },
                band: None,
                note: String::new(),
            },
            breed_model: None,
            from_horses: vec!["h".into()],
            from_trials: vec!["t".into()],
            model_version: crate::model::MODEL_VERSION.into(),
            assumptions: Vec::new(),
            field_agreement: None,
        }
    }

    #[test]
    fn a_rider_s_profile_averages_the_rider_s_weight() {
        let p = prediction();
        let r = rider_profile(&p, 60.0).expect("a positive mass");
        // Scaled by m_r / load = 60 / 12 = 5: the mean 12·g becomes 60·g = 588.399 N.
        let mean = r.back_force_n[..100].iter().sum::<f64>() / 100.0;
        assert!((mean - 60.0 * G).abs() < 1e-9, "{mean}");
        // Peak 5 · (12·g + 10) and range 5 · 20 N.
        assert!(
            (r.peak_force_n - 5.0 * (12.0 * G + 10.0)).abs() < 1e-9,
            "{}",
            r.peak_force_n
        );
        assert!((r.range_n - 100.0).abs() < 1e-9, "{}", r.range_n);
        assert_eq!(r.phase_pct, p.profile.phase_pct);
        assert_eq!(r.rider_mass_kg, 60.0);
        assert_eq!(r.assumption, LINEAR_SCALING_ASSUMPTION);
    }

    #[test]
    fn the_rider_s_peak_is_dlf_times_the_rider_s_weight() {
        let p = prediction();
        let r = rider_profile(&p, 45.0).expect("a positive mass");
        // docs/model.md#rider-scaling: peak_rider = DLF · m_r · g, with DLF's g = 9.81.
        let dlf = p.metrics.dynamic_load_factor.expect("a load");
        assert!((r.peak_force_n - dlf * 45.0 * 9.81).abs() < 1e-9);
    }

    #[test]
    fn a_rider_without_a_positive_mass_gets_nothing() {
        let p = prediction();
        for m in [0.0, -70.0, f64::NAN, f64::INFINITY] {
            assert!(rider_profile(&p, m).is_none(), "{m}");
        }
    }
}
