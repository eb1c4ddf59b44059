//! The C3D points mapped onto landmarks (the upload's `marker_map`, else a label that is a
//! landmark's name), and the direction of travel told from their displacement.

use std::collections::{BTreeMap, BTreeSet};

use super::{Axes, C3d, MIN_TRAVEL_M};
use crate::ingest::columns::normalise;
use crate::ingest::problems::Problems;
use crate::ingest::{is_landmark, IngestOptions};

/// A label without its `subject:` prefix, normalised.
pub(super) fn base_label(label: &str) -> String {
    normalise(label.rsplit(':').next().unwrap_or(label))
}

/// Point index → landmark name, from the user's map and the identity on landmark names.
pub(super) fn map_markers(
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

/// The direction of travel from the mapped markers' mean displacement (see the module docs).
pub(super) fn detect_travel(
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
