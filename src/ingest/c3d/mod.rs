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

//!
//! The import is in parts: [`markers`] maps the points onto landmarks and tells the
//! direction of travel, [`sagittal`] makes the time, marker and back-sensor columns, and
//! [`hooves`] the force columns from the plates.

use std::collections::BTreeMap;

use super::columns::{self, normalise, Layout};
use super::metadata;
use super::problems::{Problems, Rows};
use super::{IngestError, IngestOptions, Metadata, Trial, MAX_UPLOAD_BYTES};

mod hooves;
mod markers;
pub mod plates;
pub mod reader;
mod sagittal;

use sagittal::{Columns, Sagittal};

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

/// A C3D upload read and checked, before its columns are made.
struct Upload {
    c3d: C3d,
    axes: Axes,
    metadata: Metadata,
    /// Metres per unit of the points' positions (`POINT:UNITS`).
    length_m: f64,
    loads: Vec<PlateLoad>,
    /// Point index → landmark name.
    mapped: Vec<(usize, String)>,
    /// The points not read, for the trial's `ignored_columns`.
    ignored: Vec<String>,
    warnings: Vec<String>,
}

/// Parse a C3D upload (motion-capture/force-plate export; see the module docs). `fields`
/// are the metadata fields plus the C3D options `axes` and `travel` ([`C3D_OPTIONS`]).
pub fn parse(
    bytes: &[u8],
    fields: &BTreeMap<String, String>,
    options: &IngestOptions,
) -> Result<Trial, IngestError> {
    let mut problems = Problems::default();
    let Some(mut upload) = read_upload(bytes, fields, options, &mut problems) else {
        return Err(problems.into_error());
    };
    let travel = upload.axes.travel.unwrap_or_else(|| {
        markers::detect_travel(
            &upload.c3d,
            &upload.mapped,
            &upload.axes,
            upload.length_m,
            &mut upload.warnings,
        )
    });
    let frame = Sagittal::new(&upload.axes, travel);
    let mut columns = sagittal::point_and_sensor_columns(&upload, &frame);
    hooves::plate_columns(&upload, &frame, &mut columns, &mut problems);
    if problems.len() > 0 {
        return Err(problems.into_error());
    }
    into_trial(upload, columns, problems)
}

/// The file read, its options and metadata checked, its plates' loads computed and its
/// points mapped; `None` when `problems` say why not.
fn read_upload(
    bytes: &[u8],
    fields: &BTreeMap<String, String>,
    options: &IngestOptions,
    problems: &mut Problems,
) -> Option<Upload> {
    if bytes.len() > MAX_UPLOAD_BYTES {
        problems.general(format!(
            "file too large: {} bytes, at most {MAX_UPLOAD_BYTES} ({} MiB); split the recording into trials",
            bytes.len(),
            MAX_UPLOAD_BYTES >> 20
        ));
        return None;
    }
    let mut fields = fields.clone();
    let axes = take_axes(&mut fields, problems);
    let metadata = metadata::parse(&fields, problems);
    let c3d = reader::read(bytes)
        .map_err(|e| problems.field("file", e.0))
        .ok()?;
    let mut warnings = c3d.warnings.clone();
    let Some(length_m) = plates::metres_per(&c3d.point_units) else {
        problems.field(
            "file",
            format!(
                "C3D parameter POINT:UNITS is malformed: `{}`; positions in mm, cm or m are read",
                c3d.point_units
            ),
        );
        return None;
    };
    let loads = plates::loads(&c3d, length_m, &mut warnings)
        .map_err(|e| problems.field("file", e.0))
        .ok()?;
    let mut ignored = Vec::new();
    let mapped = markers::map_markers(
        &c3d.point_labels,
        options,
        problems,
        &mut warnings,
        &mut ignored,
    );
    if problems.len() > 0 {
        return None;
    }
    if loads.is_empty() {
        problems.field("file", "the C3D file has no force plates (C3D parameter FORCE_PLATFORM:USED is 0 or missing): the model needs ground reaction forces");
        return None;
    }
    Some(Upload {
        c3d,
        axes,
        metadata,
        length_m,
        loads,
        mapped,
        ignored,
        warnings,
    })
}

/// The columns through the checks of a CSV upload (`columns::assemble`), with the import's
/// warnings and ignored points.
fn into_trial(
    upload: Upload,
    columns: Columns,
    mut problems: Problems,
) -> Result<Trial, IngestError> {
    let Upload {
        metadata,
        ignored,
        mut warnings,
        ..
    } = upload;
    let layout = Layout::new(
        columns.names.iter().map(String::as_str),
        None,
        &mut problems,
    );
    if !layout.is_complete() {
        return Err(problems.into_error());
    }
    let trial = columns::assemble(
        &layout,
        columns.data,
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

#[cfg(test)]
mod tests;
