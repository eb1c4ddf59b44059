//! The cheap first stage of processing, and all that an upload is checked by before it is
//! queued: the gait, the body mass, the stances, the model (full or approximate), the
//! filtered markers, the stride time and whether the markers cover a whole stride
//! (docs/model.md#pipeline, #gait-and-stride).

use super::hooves::{split_hooves, HoofForces};
use super::{ModelKind, ProcessError, ProcessOptions, StrideInfo};
use crate::ingest::Trial;
use crate::model::filter::filter_points;
use crate::model::gait::{
    hind_phase, marker_contacts, stride_samples, stride_time_from_strikes, strikes,
    StrideTimeSource, WALK_DUTY_FACTOR,
};
use crate::model::segments::Chain;
use crate::model::Vec2;

/// What the cheap first stage found: everything up to inverse dynamics.
pub(super) struct Plan {
    pub(super) forces: HoofForces,
    pub(super) model: ModelKind,
    pub(super) filtered: Option<std::collections::BTreeMap<String, Vec<Vec2>>>,
    pub(super) stride: StrideInfo,
    pub(super) warnings: Vec<String>,
}

/// The checks that need no inverse dynamics (gait, stances, stride time, markers, stride
/// coverage): what an upload can be told at once, before it is queued. Returns the
/// warnings that processing will also report.
pub fn precheck(trial: &Trial, opts: &ProcessOptions) -> Result<Vec<String>, ProcessError> {
    plan(trial, opts).map(|p| p.warnings)
}

pub(super) fn plan(trial: &Trial, opts: &ProcessOptions) -> Result<Plan, ProcessError> {
    if trial.metadata.gait != "walk" {
        return Err(ProcessError::Refused(format!(
            "gait `{}` is stored but only the walk is modelled; the back model and its stride assembly assume the walk's footfall sequence",
            trial.metadata.gait
        )));
    }
    if !(opts.body_mass_kg.is_finite() && opts.body_mass_kg > 0.0) {
        return Err(ProcessError::Unusable(format!(
            "body mass must be a positive number of kg, got {}",
            opts.body_mass_kg
        )));
    }
    let fs = trial.sample_rate_hz;
    let mut warnings = trial.warnings.clone();
    let forces = split_hooves(trial, &mut warnings)?;
    let model = choose_model(trial, opts, &mut warnings)?;
    let filtered = match model {
        ModelKind::Full => Some(filter_markers(trial, opts)?),
        ModelKind::Approximate => None,
    };
    let (stride_time, source) = stride_time(trial, &forces, filtered.as_ref(), &mut warnings);
    let n = stride_samples(stride_time, fs);
    if n < 16 {
        return Err(ProcessError::Unusable(format!(
            "a stride of {stride_time:.3} s is only {n} samples at {fs:.1} Hz; record at a higher sample rate"
        )));
    }
    let t_fore = forces.fore_stance.start as f64 / fs;
    let t_hind = forces.hind_stance.start as f64 / fs;
    if model == ModelKind::Full {
        check_covers(
            trial,
            &(forces.fore_stance.start..forces.fore_stance.start + n),
            "fore",
            t_fore,
            stride_time,
        )?;
        check_covers(
            trial,
            &(forces.hind_stance.start..forces.hind_stance.start + n),
            "hind",
            t_hind,
            stride_time,
        )?;
    }
    let stride = StrideInfo {
        time_s: stride_time,
        estimated: source == StrideTimeSource::DutyFactor,
        source,
        samples: n,
        fore_strike_s: t_fore,
        hind_strike_s: t_hind,
        fore_stance_s: forces.fore_stance.len() as f64 / fs,
        hind_stance_s: forces.hind_stance.len() as f64 / fs,
        hind_phase: hind_phase(t_fore, t_hind, stride_time),
    };
    Ok(Plan {
        forces,
        model,
        filtered,
        stride,
        warnings,
    })
}

fn choose_model(
    trial: &Trial,
    opts: &ProcessOptions,
    warnings: &mut Vec<String>,
) -> Result<ModelKind, ProcessError> {
    let needed: Vec<&str> = [Chain::Fore, Chain::Hind]
        .iter()
        .flat_map(|&c| opts.segment_table.landmarks(c))
        .collect();
    let missing: Vec<&str> = needed
        .iter()
        .copied()
        .filter(|m| !trial.markers.contains_key(*m))
        .collect();
    match opts.model {
        Some(ModelKind::Approximate) => Ok(ModelKind::Approximate),
        Some(ModelKind::Full) | None if missing.is_empty() => Ok(ModelKind::Full),
        None if missing.len() == needed.len() => {
            warnings.push(
                "no marker columns: processed with the approximate model (vertical GRFs in place of the joint forces, thesis section 6); patterns are approximate and amplitudes shifted".to_string(),
            );
            Ok(ModelKind::Approximate)
        }
        _ => Err(ProcessError::Unusable(format!(
            "the full model needs the markers {}; missing: {} (columns `<marker>_y_mm` and `<marker>_z_mm`); add them, map your marker names onto them, or use the approximate model",
            needed.join(", "),
            missing.iter().map(|m| format!("`{m}`")).collect::<Vec<_>>().join(", ")
        ))),
    }
}

fn filter_markers(
    trial: &Trial,
    opts: &ProcessOptions,
) -> Result<std::collections::BTreeMap<String, Vec<Vec2>>, ProcessError> {
    let cutoff = trial.metadata.filter_cutoff_hz;
    let mut out = std::collections::BTreeMap::new();
    let mut wanted: Vec<String> = [Chain::Fore, Chain::Hind]
        .iter()
        .flat_map(|&c| opts.segment_table.landmarks(c))
        .map(str::to_string)
        .collect();
    wanted.extend(["fore_toe".to_string(), "hind_toe".to_string()]);
    for name in wanted {
        if let Some(points) = trial.markers.get(&name) {
            let f = filter_points(points, trial.sample_rate_hz, cutoff)
                .map_err(|e| ProcessError::Unusable(format!("filter_cutoff_hz: {e}")))?;
            out.insert(name, f);
        }
    }
    Ok(out)
}

fn stride_time(
    trial: &Trial,
    forces: &HoofForces,
    filtered: Option<&std::collections::BTreeMap<String, Vec<Vec2>>>,
    warnings: &mut Vec<String>,
) -> (f64, StrideTimeSource) {
    let fs = trial.sample_rate_hz;
    if let Some(t) = trial.metadata.stride_time_s {
        return (t, StrideTimeSource::Metadata);
    }
    let fore_stance_s = forces.fore_stance.len() as f64 / fs;
    if let Some(markers) = filtered {
        let hoof = |c: Chain| {
            let p = c.as_str();
            markers
                .get(&format!("{p}_toe"))
                .or_else(|| markers.get(&format!("{p}_coffin")))
        };
        let s = |c: Chain| {
            hoof(c)
                .map(|m| strikes(&marker_contacts(m, fs), fs))
                .unwrap_or_default()
        };
        if let Some(t) = stride_time_from_strikes(&s(Chain::Fore), &s(Chain::Hind)) {
            if t > fore_stance_s && t < 3.0 {
                return (t, StrideTimeSource::Kinematics);
            }
            warnings.push(format!(
                "hoof markers give a stride time of {t:.3} s, implausible beside a stance of {fore_stance_s:.3} s; using the duty-factor estimate"
            ));
        }
    }
    let t = fore_stance_s / WALK_DUTY_FACTOR;
    warnings.push(format!(
        "stride time estimated as the fore stance ({fore_stance_s:.3} s) / {WALK_DUTY_FACTOR} = {t:.3} s: give stride_time_s, or record two strikes of one hoof, for a measured value"
    ));
    (t, StrideTimeSource::DutyFactor)
}

fn check_covers(
    trial: &Trial,
    w: &std::ops::Range<usize>,
    limb: &str,
    t_strike: f64,
    stride_time: f64,
) -> Result<(), ProcessError> {
    if w.end > trial.len() {
        let fs = trial.sample_rate_hz;
        return Err(ProcessError::Unusable(format!(
            "the trial does not cover a full {limb} stride: the {limb} hoof strikes at t = {t_strike:.3} s and the stride lasts {stride_time:.3} s, so the markers are needed until t = {:.3} s, but the trial ends at t = {:.3} s; record a longer pass (or use the approximate model, which needs only the GRFs)",
            t_strike + stride_time,
            (trial.len() - 1) as f64 / fs
        )));
    }
    Ok(())
}
