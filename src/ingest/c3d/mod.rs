//! C3D uploads (motion-capture and force-plate exports) into the same [`Trial`] as CSV and
//! JSON: the file is read by our own parser ([`reader`]), the plates' loads computed by our
//! own code ([`plates`]), and the result turned into the columns of docs/trial-format.md#columns, which
//! then go through exactly the checks a CSV upload goes through (`columns::assemble`).
//!
//! Request options beside the metadata (query parameters, form fields, CLI flags):
//!
//! - `axes` (default `x,z`): which C3D axis is craniocaudal and which is vertical, each
//!   `x`, `y` or `z` with an optional sign (`-x,y` means lab −x is craniocaudal and lab +y
//!   is up). The vertical axis must point up.
//! - `travel` (default `auto`): `+` or `-`, the direction of travel along the
//!   craniocaudal axis. `auto` takes the sign of the mean displacement, first to last
//!   recorded frame, of the mapped landmarks; under [`MIN_TRAVEL_M`] (a treadmill, or no
//!   markers) it assumes `+` with a warning. With `-`, the craniocaudal coordinate of
//!   markers, forces and centres of pressure is negated, so that `y` always points in the
//!   direction of travel as the model expects.
//! - `marker_map` (the upload's [`IngestOptions::marker_map`]): C3D point label → landmark
//!   name. Labels are compared case-insensitively, and a `subject:` prefix is ignored.
//!   Without an entry, a label that is a landmark name (docs/trial-format.md#markers) maps onto itself;
//!   every other label is listed as ignored.
//!
//! Back sensors: analog channels labelled `back_s1_n` … `back_s4_n` (N) are the four back
//! sensors, averaged over each frame's samples like the plates.
//!
//! Units: positions in `POINT:UNITS` (`mm`, `cm`, `m`) become metres. Forces: every plate's
//! ground reaction force (lab frame; see [`plates`] for the sign) is projected onto
//! the sagittal axes, and its centre of pressure dropped (left empty) where the vertical
//! force is below `grf_threshold_n`. Plates to hooves: each contact of a plate (a run of
//! frames with positive vertical force that reaches `grf_threshold_n`; frames outside such
//! runs count as no load) goes to the fore or the hind hoof, whichever hoof marker
//! (`fore_toe`, else `fore_coffin`; `hind_toe`, else `hind_coffin`) lies nearer, in the
//! horizontal plane, to the plate's mean centre of pressure over the contact. The hooves'
//! forces are summed over plates, and their centres of pressure averaged weighted by
//! vertical force. Without both hoof markers, a single plate gives the single-platform
//! columns (`grf_y_n`, `grf_z_n`, `cop_y_m`), and several plates are rejected.

use std::collections::{BTreeMap, BTreeSet};

use super::columns::{self, normalise, Layout};
use super::metadata;
use super::problems::{Problems, Rows};
use super::{is_landmark, IngestError, IngestOptions, Trial, MAX_UPLOAD_BYTES};

pub mod plates;
pub mod reader;

pub use plates::{loads as plate_loads, PlateLoad};
pub use reader::{read, C3d, C3dError};

/// Request options read by the C3D import (taken out of the metadata fields before those
/// are checked as metadata).
pub const C3D_OPTIONS: &[&str] = &["axes", "travel"];

/// Smallest mean landmark displacement, m, from which `travel=auto` trusts the direction.
pub const MIN_TRAVEL_M: f64 = 0.05;

/// A signed lab axis: index 0..3 (x, y, z) and sign ±1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    pub index: usize,
    pub sign: f64,
}

impl Axis {
    fn of(&self, v: [f64; 3]) -> f64 {
        self.sign * v[self.index]
    }
}

/// How the C3D lab frame maps onto the model's sagittal plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axes {
    pub craniocaudal: Axis,
    pub vertical: Axis,
    /// `Some(±1.0)` when given; `None`: detect.
    pub travel: Option<f64>,
}

impl Default for Axes {
    fn default() -> Self {
        Axes {
            craniocaudal: Axis {
                index: 0,
                sign: 1.0,
            },
            vertical: Axis {
                index: 2,
                sign: 1.0,
            },
            travel: None,
        }
    }
}

fn parse_axis(token: &str) -> Option<Axis> {
    let t = token.trim().to_ascii_lowercase();
    let (sign, name) = match t.strip_prefix('-') {
        Some(rest) => (-1.0, rest),
        None => (1.0, t.strip_prefix('+').unwrap_or(&t)),
    };
    let index = match name.trim() {
        "x" => 0,
        "y" => 1,
        "z" => 2,
        _ => return None,
    };
    Some(Axis { index, sign })
}

/// `axes` and `travel` out of the fields (removed from them); problems name the field.
fn take_axes(fields: &mut BTreeMap<String, String>, problems: &mut Problems) -> Axes {
    let mut axes = Axes::default();
    let keys: Vec<String> = fields.keys().cloned().collect();
    for key in keys {
        let norm = normalise(&key);
        if !C3D_OPTIONS.contains(&norm.as_str()) {
            continue;
        }
        let value = fields.remove(&key).unwrap_or_default();
        let value = value.trim();
        if value.is_empty() {
            continue;
        }
        if norm == "axes" {
            let parts: Vec<&str> = value.split(',').collect();
            match (parts.as_slice(), parts.iter().map(|p| parse_axis(p)).collect::<Option<Vec<_>>>()) {
                ([_, _], Some(a)) if a[0].index != a[1].index => {
                    axes.craniocaudal = a[0];
                    axes.vertical = a[1];
                }
                _ => problems.field(
                    &key,
                    format!("`{value}` is not two different C3D axes: give the craniocaudal then the vertical axis, e.g. `x,z` (default), `y,z` or `-x,y`"),
                ),
            }
        } else {
            axes.travel = match value {
                "+" | "+1" | "1" | "positive" => Some(1.0),
                "-" | "-1" | "negative" => Some(-1.0),
                "auto" => None,
                _ => {
                    problems.field(
                        &key,
                        format!("`{value}` is not a direction of travel: use `+`, `-` or `auto`"),
                    );
                    None
                }
            };
        }
    }
    axes
}

/// A label without its `subject:` prefix, normalised.
fn base_label(label: &str) -> String {
    normalise(label.rsplit(':').next().unwrap_or(label))
}

/// Point index → landmark name, from the user's map and the identity on landmark names.
fn map_markers(
    labels: &[String],
    options: &IngestOptions,
    problems: &mut Problems,
    warnings: &mut Vec<String>,
    ignored: &mut Vec<String>,
) -> Vec<(usize, String)> {
    let user: BTreeMap<String, String> = options
        .marker_map
        .iter()
        .map(|(k, v)| (normalise(k), normalise(v)))
        .collect();
    let mut used_keys = BTreeSet::new();
    let mut out: Vec<(usize, String)> = Vec::new();
    let mut source: BTreeMap<String, String> = BTreeMap::new();
    for (i, label) in labels.iter().enumerate() {
        let full = normalise(label);
        let base = base_label(label);
        let target = if let Some(t) = user.get(&full) {
            used_keys.insert(full.clone());
            Some(t.clone())
        } else if let Some(t) = user.get(&base) {
            used_keys.insert(base.clone());
            Some(t.clone())
        } else {
            let b = base.replace([' ', '-'], "_");
            is_landmark(&b).then_some(b)
        };
        let Some(target) = target else {
            ignored.push(format!("C3D point `{label}`"));
            continue;
        };
        if target.is_empty() || target.contains(char::is_whitespace) {
            problems.field("marker_map", format!("`{label}` maps onto `{target}`, which is not a marker name: use a landmark name such as `fore_coffin`"));
            continue;
        }
        if let Some(first) = source.get(&target) {
            problems.field(
                "marker_map",
                format!("C3D points `{first}` and `{label}` would both become `{target}`: map only one onto it"),
            );
            continue;
        }
        source.insert(target.clone(), label.clone());
        out.push((i, target));
    }
    for key in user.keys().filter(|k| !used_keys.contains(*k)) {
        warnings.push(format!(
            "marker_map names `{key}`, but the C3D file has no point labelled so"
        ));
    }
    out
}

/// The run of frames `[a, b)` where `fz > 0` around each frame reaching `threshold`.
fn contacts(fz: &[f64], threshold: f64) -> Vec<(usize, usize)> {
    let mut runs = Vec::new();
    let mut i = 0;
    while i < fz.len() {
        if fz[i] > 0.0 {
            let a = i;
            while i < fz.len() && fz[i] > 0.0 {
                i += 1;
            }
            if fz[a..i].iter().any(|&v| v >= threshold) {
                runs.push((a, i));
            }
        } else {
            i += 1;
        }
    }
    runs
}

/// Parse a C3D upload (see the module docs). `fields` are the metadata fields plus the
/// C3D options `axes` and `travel`.
pub(crate) fn parse(
    bytes: &[u8],
    fields: &BTreeMap<String, String>,
    options: &IngestOptions,
) -> Result<Trial, IngestError> {
    let mut problems = Problems::default();
    if bytes.len() > MAX_UPLOAD_BYTES {
        problems.general(format!(
            "file too large: {} bytes, at most {MAX_UPLOAD_BYTES} ({} MiB); split the recording into trials",
            bytes.len(),
            MAX_UPLOAD_BYTES >> 20
        ));
        return Err(problems.into_error());
    }
    let mut fields = fields.clone();
    let axes = take_axes(&mut fields, &mut problems);
    let metadata = metadata::parse(&fields, &mut problems);
    let c3d = match reader::read(bytes) {
        Ok(c) => c,
        Err(e) => {
            problems.field("file", e.0);
            return Err(problems.into_error());
        }
    };
    let mut warnings = c3d.warnings.clone();
    let Some(length_m) = plates::metres_per(&c3d.point_units) else {
        problems.field(
            "file",
            format!(
                "C3D parameter POINT:UNITS is malformed: `{}`; positions in mm, cm or m are read",
                c3d.point_units
            ),
        );
        return Err(problems.into_error());
    };
    let loads = match plates::loads(&c3d, length_m, &mut warnings) {
        Ok(l) => l,
        Err(e) => {
            problems.field("file", e.0);
            return Err(problems.into_error());
        }
    };
    let mut ignored = Vec::new();
    let mapped = map_markers(
        &c3d.point_labels,
        options,
        &mut problems,
        &mut warnings,
        &mut ignored,
    );
    if problems.len() > 0 {
        return Err(problems.into_error());
    }
    if loads.is_empty() {
        problems.field("file", "the C3D file has no force plates (C3D parameter FORCE_PLATFORM:USED is 0 or missing): the model needs ground reaction forces");
        return Err(problems.into_error());
    }

    let n = c3d.frames();
    let lab = |p: [f64; 3]| p.map(|v| v * length_m);
    let travel = axes
        .travel
        .unwrap_or_else(|| detect_travel(&c3d, &mapped, &axes, length_m, &mut warnings));
    let sag_y = |v: [f64; 3]| travel * axes.craniocaudal.of(v);
    let up = axes.vertical;

    // Columns, in the names of docs/trial-format.md#columns.
    let mut names: Vec<String> = Vec::new();
    let mut data: Vec<Vec<f64>> = Vec::new();
    let first = c3d.first_frame.saturating_sub(1) as f64;
    names.push("time_s".into());
    data.push(
        (0..n)
            .map(|i| (first + i as f64) / c3d.point_rate_hz)
            .collect(),
    );

    let markers: BTreeMap<&str, usize> = mapped.iter().map(|(i, t)| (t.as_str(), *i)).collect();
    for (i, target) in &mapped {
        let pts = &c3d.points[*i];
        names.push(format!("{target}_y_m"));
        data.push(pts.iter().map(|&p| sag_y(lab(p))).collect());
        names.push(format!("{target}_z_m"));
        data.push(pts.iter().map(|&p| up.of(lab(p))).collect());
    }

    for (k, series) in back_sensors(&c3d) {
        names.push(format!("back_s{k}_n"));
        data.push(series);
    }

    let threshold = metadata.grf_threshold_n;
    // Per plate: GRF on the horse (y, z) and centre of pressure y, per frame.
    let per_plate: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> = loads
        .iter()
        .map(|l| {
            let gy = l.force_n.iter().map(|&f| sag_y(f)).collect();
            let gz: Vec<f64> = l.force_n.iter().map(|&f| up.of(f)).collect();
            let cy = l.cop_m.iter().map(|&c| sag_y(c)).collect();
            (gy, gz, cy)
        })
        .collect();
    let hoof = |names: [&str; 2]| names.iter().find_map(|n| markers.get(n).copied());
    let hooves = (
        hoof(["fore_toe", "fore_coffin"]),
        hoof(["hind_toe", "hind_coffin"]),
    );
    match hooves {
        (Some(fore), Some(hind)) => {
            // sum[0] fore, sum[1] hind: y, z, Σ gz·cop, Σ gz of plates with a cop.
            let mut sum = [
                [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
                [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            ];
            for (load, (gy, gz, cy)) in loads.iter().zip(&per_plate) {
                for (a, b) in contacts(gz, threshold) {
                    let d = |m: usize| {
                        mean_distance(
                            &c3d.points[m],
                            &load.cop_m[a..b],
                            gz,
                            a,
                            threshold,
                            length_m,
                            up,
                        )
                    };
                    let (df, dh) = (d(fore), d(hind));
                    if !df.is_finite() && !dh.is_finite() {
                        problems.field("file", format!(
                            "force plate {} is loaded in frames {}–{}, but neither hoof marker is recorded then: cannot tell whether the fore or the hind hoof stood on it",
                            load.number, a + c3d.first_frame, b - 1 + c3d.first_frame
                        ));
                        continue;
                    }
                    let k = if df <= dh || !dh.is_finite() { 0 } else { 1 };
                    for i in a..b {
                        sum[k][0][i] += gy[i];
                        sum[k][1][i] += gz[i];
                        if gz[i] >= threshold && cy[i].is_finite() {
                            sum[k][2][i] += gz[i] * cy[i];
                            sum[k][3][i] += gz[i];
                        }
                    }
                }
            }
            for (k, hoof) in ["fore", "hind"].into_iter().enumerate() {
                let [y, z, moment, weight] = std::mem::take(&mut sum[k]);
                let cop: Vec<f64> = (0..n)
                    .map(|i| {
                        if z[i] >= threshold && weight[i] > 0.0 {
                            moment[i] / weight[i]
                        } else {
                            f64::NAN
                        }
                    })
                    .collect();
                names.push(format!("{hoof}_grf_y_n"));
                data.push(y);
                names.push(format!("{hoof}_grf_z_n"));
                data.push(z);
                names.push(format!("{hoof}_cop_y_m"));
                data.push(cop);
            }
        }
        _ if loads.len() == 1 => {
            let (gy, gz, cy) = &per_plate[0];
            let mut y = vec![0.0; n];
            let mut z = vec![0.0; n];
            for (a, b) in contacts(gz, threshold) {
                y[a..b].copy_from_slice(&gy[a..b]);
                z[a..b].copy_from_slice(&gz[a..b]);
            }
            let cop = (0..n)
                .map(|i| if z[i] >= threshold { cy[i] } else { f64::NAN })
                .collect();
            names.extend(["grf_y_n".into(), "grf_z_n".into(), "cop_y_m".into()]);
            data.extend([y, z, cop]);
        }
        _ => {
            problems.field("marker_map", format!(
                "the C3D file has {} force plates, and which hoof stood on which is told by the hoof markers: map C3D points onto `fore_coffin` (or `fore_toe`) and `hind_coffin` (or `hind_toe`)",
                loads.len()
            ));
        }
    }
    if problems.len() > 0 {
        return Err(problems.into_error());
    }
    let layout = Layout::new(names.iter().map(String::as_str), None, &mut problems);
    if !layout.is_complete() {
        return Err(problems.into_error());
    }
    let trial = columns::assemble(
        &layout,
        data,
        &Rows::Json,
        metadata,
        &IngestOptions::default(),
        &mut problems,
    );
    match trial {
        Some(mut t) => {
            t.ignored_columns.extend(ignored);
            warnings.append(&mut t.warnings);
            t.warnings = warnings;
            problems.finish(t)
        }
        None => Err(problems.into_error()),
    }
}

/// Analog channels labelled `back_s1_n` … `back_s4_n` (or `back_s1` …; case and a
/// `subject:` prefix ignored), in N, averaged over each frame's samples.
fn back_sensors(c3d: &C3d) -> Vec<(usize, Vec<f64>)> {
    let spf = c3d.analog_per_frame.max(1);
    let mut out = Vec::new();
    for k in 1..=4 {
        let names = [format!("back_s{k}_n"), format!("back_s{k}")];
        let Some(c) = c3d
            .analog_labels
            .iter()
            .position(|l| names.contains(&base_label(l)))
        else {
            continue;
        };
        let s = &c3d.analog[c];
        out.push((
            k,
            s.chunks(spf)
                .map(|w| w.iter().sum::<f64>() / w.len() as f64)
                .collect(),
        ));
    }
    out
}

/// Mean horizontal distance, m, from a marker to a plate's centre of pressure over a
/// contact (`cop` = frames `a..`), where both are defined and `gz ≥ threshold`; infinite
/// when never.
fn mean_distance(
    marker: &[[f64; 3]],
    cop: &[[f64; 3]],
    gz: &[f64],
    a: usize,
    threshold: f64,
    length_m: f64,
    up: Axis,
) -> f64 {
    let (mut total, mut count) = (0.0, 0usize);
    for (k, c) in cop.iter().enumerate() {
        let i = a + k;
        let Some(m) = marker.get(i) else { break };
        if gz[i] < threshold || !c.iter().chain(m.iter()).all(|v| v.is_finite()) {
            continue;
        }
        let d: Vec<f64> = (0..3)
            .filter(|&j| j != up.index)
            .map(|j| m[j] * length_m - c[j])
            .collect();
        total += d.iter().map(|v| v * v).sum::<f64>().sqrt();
        count += 1;
    }
    if count == 0 {
        f64::INFINITY
    } else {
        total / count as f64
    }
}

/// The direction of travel from the mapped markers' mean displacement (see the module docs).
fn detect_travel(
    c3d: &C3d,
    mapped: &[(usize, String)],
    axes: &Axes,
    length_m: f64,
    warnings: &mut Vec<String>,
) -> f64 {
    let shifts: Vec<f64> = mapped
        .iter()
        .filter_map(|(i, _)| {
            let s: Vec<f64> = c3d.points[*i]
                .iter()
                .map(|p| axes.craniocaudal.of(*p) * length_m)
                .filter(|v| v.is_finite())
                .collect();
            Some(s.last()? - s.first()?)
        })
        .collect();
    let mean = if shifts.is_empty() {
        0.0
    } else {
        shifts.iter().sum::<f64>() / shifts.len() as f64
    };
    if mean.abs() < MIN_TRAVEL_M {
        warnings.push(format!(
            "the direction of travel could not be detected (the mapped markers move {:.3} m along the craniocaudal axis): `+` assumed; give travel=+ or travel=-",
            mean
        ));
        1.0
    } else {
        mean.signum()
    }
}

#[cfg(test)]
mod tests;
