//! Each hoof's forces and stance out of the trial: two hooves' columns as recorded, or one
//! platform's record split between the fore and the ipsilateral hind stance, with the
//! checks that one hoof at a time loaded the platform (docs/model.md#gait-and-stride).

use super::ProcessError;
use crate::ingest::{Grf, Trial};
use crate::model::gait::{marker_contacts, stances, Interval};
use crate::model::segments::Chain;
use crate::model::Vec2;

/// A stance longer than this on one platform means two hooves were on it.
const MAX_PLAUSIBLE_STANCE_S: f64 = 1.2;
/// The side of the thesis's platform (AMTI BP900900), m: two hooves closer than this
/// during one loading may both stand on it.
const PLATFORM_SIZE_M: f64 = 0.9;

/// Hoof forces split out of the trial, N, full trial length.
pub(super) struct HoofForces {
    pub(super) fore_y: Vec<f64>,
    pub(super) fore_z: Vec<f64>,
    pub(super) hind_y: Vec<f64>,
    pub(super) hind_z: Vec<f64>,
    pub(super) fore_cop_y: Option<Vec<f64>>,
    pub(super) hind_cop_y: Option<Vec<f64>>,
    pub(super) fore_stance: Interval,
    pub(super) hind_stance: Interval,
}

/// The first stance that begins after the first sample and ends before the last.
fn complete_stance(
    all: &[Interval],
    len: usize,
    column: &str,
    threshold: f64,
    warnings: &mut Vec<String>,
) -> Result<Interval, ProcessError> {
    if let Some(s) = all.first().filter(|s| s.start == 0) {
        warnings.push(format!(
            "{column}: a loading at the start of the trial (to sample {}) has no observed strike and was skipped",
            s.end
        ));
    }
    all.iter().copied().find(|s| s.start > 0 && s.end < len).ok_or_else(|| {
        ProcessError::Unusable(format!(
            "{column}: no complete stance (the vertical force must rise above grf_threshold_n = {threshold} N after the first sample and fall below it before the last); record the whole stance, or lower grf_threshold_n"
        ))
    })
}

/// Each hoof's forces and its analysed stance: the two hooves' columns, or one platform's
/// record split between the fore and the hind stance.
pub(super) fn split_hooves(
    trial: &Trial,
    warnings: &mut Vec<String>,
) -> Result<HoofForces, ProcessError> {
    match &trial.grf {
        Grf::TwoHooves {
            fore_y_n,
            fore_z_n,
            hind_y_n,
            hind_z_n,
            fore_cop_y_m,
            hind_cop_y_m,
        } => {
            let (fore_stance, hind_stance) = hoof_stances(trial, fore_z_n, hind_z_n, warnings)?;
            // Each column is one hoof's: used as recorded, so that the loading below the
            // stance threshold at strike and lift-off still enters the inverse dynamics.
            Ok(HoofForces {
                fore_y: fore_y_n.clone(),
                fore_z: fore_z_n.clone(),
                hind_y: hind_y_n.clone(),
                hind_z: hind_z_n.clone(),
                fore_cop_y: fore_cop_y_m.clone(),
                hind_cop_y: hind_cop_y_m.clone(),
                fore_stance,
                hind_stance,
            })
        }
        Grf::SinglePlatform { y_n, z_n, cop_y_m } => {
            let (fore_stance, hind_stance) = platform_stances(trial, z_n, warnings)?;
            let len = trial.len();
            // The platform's record is split halfway between the two stances, not at the
            // threshold, so that each hoof keeps its loading below the threshold.
            let split = (fore_stance.end + hind_stance.start) / 2;
            let fore_part = Interval {
                start: 0,
                end: split,
            };
            let hind_part = Interval {
                start: split,
                end: len,
            };
            Ok(HoofForces {
                fore_y: mask(y_n, fore_part),
                fore_z: mask(z_n, fore_part),
                hind_y: mask(y_n, hind_part),
                hind_z: mask(z_n, hind_part),
                fore_cop_y: cop_y_m.clone(),
                hind_cop_y: cop_y_m.clone(),
                fore_stance,
                hind_stance,
            })
        }
    }
}

/// The fore and hind stances of two hooves' vertical forces: each hoof's first complete
/// stance, no longer than a walk's.
fn hoof_stances(
    trial: &Trial,
    fore_z_n: &[f64],
    hind_z_n: &[f64],
    warnings: &mut Vec<String>,
) -> Result<(Interval, Interval), ProcessError> {
    let fs = trial.sample_rate_hz;
    let thr = trial.metadata.grf_threshold_n;
    let len = trial.len();
    let fore_stance = complete_stance(
        &stances(fore_z_n, thr, fs),
        len,
        "fore_grf_z_n",
        thr,
        warnings,
    )?;
    let hind_stance = complete_stance(
        &stances(hind_z_n, thr, fs),
        len,
        "hind_grf_z_n",
        thr,
        warnings,
    )?;
    for (name, s) in [("fore_grf_z_n", fore_stance), ("hind_grf_z_n", hind_stance)] {
        if s.len() as f64 / fs > MAX_PLAUSIBLE_STANCE_S {
            return Err(ProcessError::Unusable(format!(
                "{name}: a stance of {:.2} s is longer than any walk stance ({MAX_PLAUSIBLE_STANCE_S} s); check that one hoof at a time loaded the platform",
                s.len() as f64 / fs
            )));
        }
    }
    Ok((fore_stance, hind_stance))
}

/// The fore and the ipsilateral hind stance on one platform's vertical force `z_n`: no
/// loading longer than a walk's stance, the fore's first complete stance and the next one,
/// with no two hooves on the platform at once.
fn platform_stances(
    trial: &Trial,
    z_n: &[f64],
    warnings: &mut Vec<String>,
) -> Result<(Interval, Interval), ProcessError> {
    let fs = trial.sample_rate_hz;
    let thr = trial.metadata.grf_threshold_n;
    let len = trial.len();
    let all = stances(z_n, thr, fs);
    if let Some(s) = all
        .iter()
        .find(|s| s.len() as f64 / fs > MAX_PLAUSIBLE_STANCE_S)
    {
        return Err(ProcessError::Unusable(format!(
            "grf_z_n: the platform was loaded for {:.2} s from t = {:.3} s, longer than any walk stance ({MAX_PLAUSIBLE_STANCE_S} s): both hooves loaded the platform at once, which invalidates inverse dynamics; repeat the pass",
            s.len() as f64 / fs,
            s.start as f64 / fs
        )));
    }
    let fore_stance = complete_stance(&all, len, "grf_z_n", thr, warnings)?;
    let hind_stance = all
        .iter()
        .copied()
        .find(|s| s.start > fore_stance.end && s.end < len)
        .ok_or_else(|| {
            ProcessError::Unusable(format!(
                "grf_z_n: only one complete loading of the platform (samples {}..{}); a single-platform trial needs the fore stance and then the ipsilateral hind stance",
                fore_stance.start, fore_stance.end
            ))
        })?;
    check_two_hooves_on_platform(trial, &[fore_stance, hind_stance])?;
    if all.iter().filter(|s| s.start > hind_stance.end).count() > 0 {
        warnings.push("grf_z_n: loadings after the hind stance were ignored".to_string());
    }
    Ok((fore_stance, hind_stance))
}

/// `v` inside `s`, zero outside.
fn mask(v: &[f64], s: Interval) -> Vec<f64> {
    v.iter()
        .enumerate()
        .map(|(i, &x)| if i >= s.start && i < s.end { x } else { 0.0 })
        .collect()
}

/// The hoof marker of a chain: the toe where given, else the coffin joint.
fn hoof_marker(trial: &Trial, chain: Chain) -> Option<&Vec<Vec2>> {
    let p = chain.as_str();
    trial
        .markers
        .get(&format!("{p}_toe"))
        .or_else(|| trial.markers.get(&format!("{p}_coffin")))
}

/// With a single platform: both hoof markers in ground contact during one loading, within
/// a platform's size of each other, means both stood on the platform.
fn check_two_hooves_on_platform(trial: &Trial, loadings: &[Interval]) -> Result<(), ProcessError> {
    let fs = trial.sample_rate_hz;
    let (Some(fore), Some(hind)) = (
        hoof_marker(trial, Chain::Fore),
        hoof_marker(trial, Chain::Hind),
    ) else {
        return Ok(());
    };
    let fore_contacts = marker_contacts(fore, fs);
    let hind_contacts = marker_contacts(hind, fs);
    for loading in loadings {
        for fc in fore_contacts.iter().filter(|c| c.overlaps(loading)) {
            for hc in hind_contacts
                .iter()
                .filter(|c| c.overlaps(loading) && c.overlaps(fc))
            {
                let from = fc.start.max(hc.start).max(loading.start);
                let to = fc.end.min(hc.end).min(loading.end);
                // Require a real overlap (50 ms), not a hand-over at one sample.
                if (to as f64 - from as f64) / fs < 0.05 {
                    continue;
                }
                let close = (from..to).any(|i| (fore[i].x - hind[i].x).abs() < PLATFORM_SIZE_M);
                if close {
                    return Err(ProcessError::Unusable(format!(
                        "grf_z_n: from t = {:.3} s to {:.3} s the fore and hind hoof markers were both on the ground within {PLATFORM_SIZE_M} m of each other while the platform was loaded: both hooves loaded the platform at once, which invalidates inverse dynamics; repeat the pass",
                        from as f64 / fs,
                        to as f64 / fs
                    )));
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const fn at(start: usize, end: usize) -> Interval {
        Interval { start, end }
    }

    #[test]
    fn a_mask_keeps_the_interval_and_zeroes_the_rest() {
        assert_eq!(
            mask(&[1.0, 2.0, 3.0, 4.0, 5.0], at(1, 3)),
            [0.0, 2.0, 3.0, 0.0, 0.0]
        );
    }

    #[test]
    fn the_first_stance_with_both_ends_inside_the_trial_is_used() {
        let mut warnings = Vec::new();
        let all = [at(0, 10), at(20, 40), at(90, 100)];
        let s = complete_stance(&all, 100, "fore_grf_z_n", 50.0, &mut warnings);
        assert_eq!(s, Ok(at(20, 40)));
        // The loading from the first sample has no observed strike: skipped, and said so.
        assert_eq!(warnings.len(), 1);
        assert!(warnings[0].contains("(to sample 10)"), "{}", warnings[0]);
        match complete_stance(
            &[at(0, 10), at(90, 100)],
            100,
            "grf_z_n",
            50.0,
            &mut warnings,
        ) {
            Err(ProcessError::Unusable(m)) => {
                assert!(m.starts_with("grf_z_n: no complete stance"), "{m}")
            }
            other => panic!("{other:?}"),
        }
    }
}
