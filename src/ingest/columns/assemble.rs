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
    data: Vec<Vec<f64>>,
    rows: &Rows,
    metadata: Metadata,
    options: &IngestOptions,
    problems: &mut Problems,
) -> Option<Trial> {
    let before = problems.len();
    let mut columns = Columns { layout, data, rows };
    let (time_s, sample_rate_hz) = columns.time_base(&metadata, problems)?;
    let mut warnings = Vec::new();
    let mut grf = columns.grf();
    columns.centres_of_pressure(&mut grf, metadata.grf_threshold_n, problems, &mut warnings);
    let back_sensors_n = columns.back_sensors(problems);
    let markers = markers(
        layout,
        &mut columns.data,
        rows,
        options,
        problems,
        &mut warnings,
    );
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

/// The parsed columns, each taken out as it becomes part of the trial.
struct Columns<'a> {
    layout: &'a Layout,
    data: Vec<Vec<f64>>,
    rows: &'a Rows,
}

impl Columns<'_> {
    /// Column `i`'s values, taken out.
    fn take(&mut self, i: usize) -> Vec<f64> {
        std::mem::take(&mut self.data[i])
    }

    /// The time column and the sample rate it gives (`None` when it is wrong, the problem
    /// said), with the filter's cutoff checked against the rate; `None` with fewer samples
    /// than one stride.
    fn time_base(
        &mut self,
        metadata: &Metadata,
        problems: &mut Problems,
    ) -> Option<(Vec<f64>, Option<f64>)> {
        let time_col = self
            .layout
            .time
            .expect("assemble runs only on a complete layout");
        let n = self.data[time_col].len();
        if n < MIN_SAMPLES {
            problems.general(format!(
                "fewer samples than one stride: {n} samples, at least {MIN_SAMPLES} needed"
            ));
            return None;
        }
        let time_s = self.take(time_col);
        let sample_rate_hz = check_time(&time_s, self.layout.name(time_col), self.rows, problems);
        if let Some(fs) = sample_rate_hz {
            let cutoff = metadata.filter_cutoff_hz;
            if cutoff > 0.0 && cutoff >= fs / 2.0 {
                problems.field(
                    "filter_cutoff_hz",
                    format!("{cutoff} Hz is at or above half the sample rate ({:.4} Hz): use a lower cutoff, or 0 for no filtering", fs / 2.0),
                );
            }
        }
        Some((time_s, sample_rate_hz))
    }

    /// The ground reaction forces, two hooves' or one platform's (empty cells are 0), their
    /// centres of pressure still to come.
    fn grf(&mut self) -> Grf {
        let grf = self.layout.grf.clone();
        let grf = grf.expect("assemble runs only on a complete layout");
        let mut grf_col = |i: usize| -> Vec<f64> {
            let mut v = self.take(i);
            v.iter_mut().filter(|x| x.is_nan()).for_each(|x| *x = 0.0);
            v
        };
        match grf {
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
        }
    }

    /// The centres of pressure into `grf`, each checked against its vertical force; a
    /// centre of pressure of the other kind of platform is a problem.
    fn centres_of_pressure(
        &mut self,
        grf: &mut Grf,
        threshold: f64,
        problems: &mut Problems,
        warnings: &mut Vec<String>,
    ) {
        let (layout, rows) = (self.layout, self.rows);
        let mut cop = |which: Cop, fz: &[f64], problems: &mut Problems| -> Option<Vec<f64>> {
            let (i, unit) = layout.cop[which as usize]?;
            let values = self.take(i);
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
        match grf {
            Grf::TwoHooves {
                fore_z_n,
                hind_z_n,
                fore_cop_y_m,
                hind_cop_y_m,
                ..
            } => {
                *fore_cop_y_m = cop(Cop::Fore, fore_z_n, problems);
                *hind_cop_y_m = cop(Cop::Hind, hind_z_n, problems);
                if layout.cop[Cop::Single as usize].is_some() {
                    problems.column("cop_y_mm", rows.header_line(), "`cop_y_mm` belongs to a single platform (`grf_y_n`, `grf_z_n`): with two hooves use `fore_cop_y_mm` and `hind_cop_y_mm`");
                }
            }
            Grf::SinglePlatform { z_n, cop_y_m, .. } => {
                *cop_y_m = cop(Cop::Single, z_n, problems);
                if layout.cop[Cop::Fore as usize].is_some()
                    || layout.cop[Cop::Hind as usize].is_some()
                {
                    problems.column("fore_cop_y_mm", rows.header_line(), "`fore_cop_y_mm`/`hind_cop_y_mm` belong to two hooves' GRF: with a single platform use `cop_y_mm`");
                }
            }
        }
    }

    /// The four back sensors' columns, when the file has them; an empty cell is a problem.
    fn back_sensors(&mut self, problems: &mut Problems) -> Option<[Vec<f64>; 4]> {
        let (layout, rows) = (self.layout, self.rows);
        layout.back.map(|cols| {
            cols.map(|i| {
                let v = self.take(i);
                report_empty(
                    &v,
                    layout.name(i),
                    rows,
                    problems,
                    "an empty back-sensor cell cannot be filled: give a value (0 when unloaded)",
                );
                v
            })
        })
    }
}

/// The markers, renamed by `marker_map`, converted from mm and their gaps filled.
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
