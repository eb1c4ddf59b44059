//! The trial's columns in the model's sagittal plane (docs/trial-format.md#columns): the
//! lab frame turned so that `y` points in the direction of travel and `z` up, and the time,
//! marker and back-sensor columns of a C3D file.

use super::markers::base_label;
use super::{Axes, Axis, C3d, Upload};

/// The lab frame onto the sagittal plane: `y` craniocaudal in the direction of travel, `z`
/// up.
#[derive(Debug, Clone, Copy)]
pub(super) struct Sagittal {
    /// `+1.0` or `-1.0`: the direction of travel along the craniocaudal axis.
    pub(super) travel: f64,
    pub(super) craniocaudal: Axis,
    pub(super) up: Axis,
}

impl Sagittal {
    pub(super) fn new(axes: &Axes, travel: f64) -> Sagittal {
        Sagittal {
            travel,
            craniocaudal: axes.craniocaudal,
            up: axes.vertical,
        }
    }

    /// The craniocaudal component of the lab vector `v`, positive in the direction of travel.
    pub(super) fn y(&self, v: [f64; 3]) -> f64 {
        self.travel * self.craniocaudal.of(v)
    }

    /// The vertical component of the lab vector `v`.
    pub(super) fn z(&self, v: [f64; 3]) -> f64 {
        self.up.of(v)
    }
}

/// Columns by name, in the order they are made.
#[derive(Debug, Default)]
pub(super) struct Columns {
    pub(super) names: Vec<String>,
    pub(super) data: Vec<Vec<f64>>,
}

impl Columns {
    pub(super) fn push(&mut self, name: impl Into<String>, series: Vec<f64>) {
        self.names.push(name.into());
        self.data.push(series);
    }
}

/// The time column, the mapped markers' `_y_m` and `_z_m` columns (in metres), and the
/// back sensors' columns.
pub(super) fn point_and_sensor_columns(upload: &Upload, frame: &Sagittal) -> Columns {
    let c3d = &upload.c3d;
    let mut columns = Columns::default();
    let first = c3d.first_frame.saturating_sub(1) as f64;
    columns.push(
        "time_s",
        (0..c3d.frames())
            .map(|i| (first + i as f64) / c3d.point_rate_hz)
            .collect(),
    );
    let lab = |p: [f64; 3]| p.map(|v| v * upload.length_m);
    for (i, target) in &upload.mapped {
        let pts = &c3d.points[*i];
        columns.push(
            format!("{target}_y_m"),
            pts.iter().map(|&p| frame.y(lab(p))).collect(),
        );
        columns.push(
            format!("{target}_z_m"),
            pts.iter().map(|&p| frame.z(lab(p))).collect(),
        );
    }
    for (k, series) in back_sensors(c3d) {
        columns.push(format!("back_s{k}_n"), series);
    }
    columns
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
