//! Turning the parsed columns into a checked [`Trial`] in SI units: the time base, the
//! ground reaction forces (empty cells are 0), the centres of pressure, the back sensors
//! and the markers (renamed by `marker_map`, converted from mm, gaps filled).

use std::collections::{BTreeMap, BTreeSet};

use super::checks::{centre_of_pressure, check_marker_units, check_time, fill_gaps, report_empty};
use super::classify::{normalise, Cop};
use super::layout::{GrfLayout, Layout};
use super::MIN_SAMPLES;
use crate::ingest::problems::{Problems, Rows};
use crate::ingest::{Grf, IngestOptions, Metadata, Trial};
use crate::model::Vec2;

/// Build the trial from the parsed columns (`data[i]` holds column `i`'s values, empty for
/// unneeded columns; `n` samples each). Problems go to `problems`; `None` when any.
pub(crate) fn assemble(
    layout: &Layout,
    mut data: Vec<Vec<f64>>,
    rows: &Rows,
    metadata: Metadata,
    options: &IngestOptions,
    problems: &mut Problems,
) -> Option<Trial> {
    let before = problems.len();
    let time_col = layout
        .time
        .expect("assemble runs only on a complete layout");
    let n = data[time_col].len();
    if n < MIN_SAMPLES {
        problems.general(format!(
            "fewer samples than one stride: {n} samples, at least {MIN_SAMPLES} needed"
        ));
        return None;
    }
    let mut warnings = Vec::new();
    let time_s = std::mem::take(&mut data[time_col]);
    let sample_rate_hz = check_time(&time_s, layout.name(time_col), rows, problems);
    if let Some(fs) = sample_rate_hz {
        let cutoff = metadata.filter_cutoff_hz;
        if cutoff > 0.0 && cutoff >= fs / 2.0 {
            problems.field(
                "filter_cutoff_hz",
                format!("{cutoff} Hz is at or above half the sample rate ({:.4} Hz): use a lower cutoff, or 0 for no filtering", fs / 2.0),
            );
        }
    }

    let mut grf_col = |i: usize| -> Vec<f64> {
        let mut v = std::mem::take(&mut data[i]);
        v.iter_mut().filter(|x| x.is_nan()).for_each(|x| *x = 0.0);
        v
    };
    let mut grf = match layout
        .grf
        .clone()
        .expect("assemble runs only on a complete layout")
    {
        GrfLayout::Two {
            fore_y,
            fore_z,
            hind_y,
            hind_z,
        } => Grf::TwoHooves {
            fore_y_n: grf_col(fore_y),
            fore_z_n: grf_col(fore_z),
            hind_y_n: grf_col(hind_y),
            hind_z_n: grf_col(hind_z),
            fore_cop_y_m: None,
            hind_cop_y_m: None,
        },
        GrfLayout::Single { y, z } => Grf::SinglePlatform {
            y_n: grf_col(y),
            z_n: grf_col(z),
            cop_y_m: None,
        },
    };
    let threshold = metadata.grf_threshold_n;
    let mut cop = |which: Cop, fz: &[f64], warnings: &mut Vec<String>| -> Option<Vec<f64>> {
        let (i, unit) = layout.cop[which as usize]?;
        let values = std::mem::take(&mut data[i]);
        centre_of_pressure(
            values,
            unit,
            fz,
            threshold,
            layout.name(i),
            rows,
            problems,
            warnings,
        )
    };
    match &mut grf {
        Grf::TwoHooves {
            fore_z_n,
            hind_z_n,
            fore_cop_y_m,
            hind_cop_y_m,
            ..
        } => {
            *fore_cop_y_m = cop(Cop::Fore, fore_z_n, &mut warnings);
            *hind_cop_y_m = cop(Cop::Hind, hind_z_n, &mut warnings);
            if layout.cop[Cop::Single as usize].is_some() {
                problems.column("cop_y_mm", rows.header_line(), "`cop_y_mm` belongs to a single platform (`grf_y_n`, `grf_z_n`): with two hooves use `fore_cop_y_mm` and `hind_cop_y_mm`");
            }
        }
        Grf::SinglePlatform { z_n, cop_y_m, .. } => {
            *cop_y_m = cop(Cop::Single, z_n, &mut warnings);
            if layout.cop[Cop::Fore as usize].is_some() || layout.cop[Cop::Hind as usize].is_some()
            {
                problems.column("fore_cop_y_mm", rows.header_line(), "`fore_cop_y_mm`/`hind_cop_y_mm` belong to two hooves' GRF: with a single platform use `cop_y_mm`");
            }
        }
    }

    let back_sensors_n = layout.back.map(|cols| {
        cols.map(|i| {
            let v = std::mem::take(&mut data[i]);
            report_empty(
                &v,
                layout.name(i),
                rows,
                problems,
                "an empty back-sensor cell cannot be filled: give a value (0 when unloaded)",
            );
            v
        })
    });

    let markers = markers(layout, &mut data, rows, options, problems, &mut warnings);

    if problems.len() > before {
        return None;
    }
    Some(Trial {
        time_s,
        sample_rate_hz: sample_rate_hz.expect("no problems, so the time column was checked"),
        grf,
        markers,
        back_sensors_n,
        metadata,
        ignored_columns: layout.ignored.clone(),
        warnings,
    })
}

fn markers(
    layout: &Layout,
    data: &mut [Vec<f64>],
    rows: &Rows,
    options: &IngestOptions,
    problems: &mut Problems,
    warnings: &mut Vec<String>,
) -> BTreeMap<String, Vec<Vec2>> {
    let map: BTreeMap<String, String> = options
        .marker_map
        .iter()
        .map(|(k, v)| (normalise(k), normalise(v)))
        .collect();
    let uploaded: BTreeSet<&str> = layout.markers.iter().map(|m| m.name.as_str()).collect();
    for key in map.keys() {
        if !uploaded.contains(key.as_str()) {
            warnings.push(format!(
                "marker_map names `{key}`, but the upload has no `{key}_y_mm`/`{key}_z_mm` (or `_m`) columns"
            ));
        }
    }
    let mut out: BTreeMap<String, Vec<Vec2>> = BTreeMap::new();
    let mut source: BTreeMap<String, String> = BTreeMap::new();
    for m in &layout.markers {
        let target = map.get(&m.name).cloned().unwrap_or_else(|| m.name.clone());
        if let Some(first) = source.get(&target) {
            problems.field(
                "marker_map",
                format!("two uploaded markers, `{first}` and `{}`, would both become `{target}`: map only one onto it", m.name),
            );
            continue;
        }
        source.insert(target.clone(), m.name.clone());
        let (yi, unit) = m.y;
        let (zi, _) = m.z;
        let mut y = std::mem::take(&mut data[yi]);
        let mut z = std::mem::take(&mut data[zi]);
        if !check_marker_units(m, &target, &y, &z, layout, rows, problems, warnings) {
            continue;
        }
        let y_ok = fill_gaps(&mut y, &m.name, layout.name(yi), rows, problems, warnings);
        let z_ok = fill_gaps(&mut z, &m.name, layout.name(zi), rows, problems, warnings);
        if !(y_ok && z_ok) {
            continue;
        }
        let k = unit.to_m();
        out.insert(
            target,
            y.iter()
                .zip(&z)
                .map(|(&y, &z)| Vec2::new(y * k, z * k))
                .collect(),
        );
    }
    out
}
