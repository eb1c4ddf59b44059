//! The plates' loads as the trial's force columns: each contact of a plate given to the
//! hoof whose marker stood nearer to its centre of pressure, the hooves' forces summed over
//! the plates; or, without both hoof markers, a single plate's as the single-platform
//! columns.

use std::collections::BTreeMap;

use super::sagittal::{Columns, Sagittal};
use super::{Axis, PlateLoad, Upload};
use crate::ingest::problems::Problems;

/// One plate's load on the horse in the sagittal plane, per frame: the force's `y` and `z`
/// (N) and the centre of pressure's `y` (m).
struct PlateSeries {
    gy: Vec<f64>,
    gz: Vec<f64>,
    cy: Vec<f64>,
}

impl PlateSeries {
    fn of(load: &PlateLoad, frame: &Sagittal) -> PlateSeries {
        PlateSeries {
            gy: load.force_n.iter().map(|&f| frame.y(f)).collect(),
            gz: load.force_n.iter().map(|&f| frame.z(f)).collect(),
            cy: load.cop_m.iter().map(|&c| frame.y(c)).collect(),
        }
    }
}

/// The force columns of `upload`'s plates onto `columns`; problems when the plates cannot
/// be given to hooves.
pub(super) fn plate_columns(
    upload: &Upload,
    frame: &Sagittal,
    columns: &mut Columns,
    problems: &mut Problems,
) {
    let loads = &upload.loads;
    let per_plate: Vec<PlateSeries> = loads.iter().map(|l| PlateSeries::of(l, frame)).collect();
    let markers: BTreeMap<&str, usize> = upload
        .mapped
        .iter()
        .map(|(i, t)| (t.as_str(), *i))
        .collect();
    let hoof = |names: [&str; 2]| names.iter().find_map(|n| markers.get(n).copied());
    let hooves = (
        hoof(["fore_toe", "fore_coffin"]),
        hoof(["hind_toe", "hind_coffin"]),
    );
    match hooves {
        (Some(fore), Some(hind)) => {
            let sums = hoof_sums(upload, frame, &per_plate, [fore, hind], problems);
            hoof_columns(sums, upload.metadata.grf_threshold_n, columns);
        }
        _ if loads.len() == 1 => {
            let (n, threshold) = (upload.c3d.frames(), upload.metadata.grf_threshold_n);
            single_plate_columns(&per_plate[0], n, threshold, columns)
        }
        _ => {
            problems.field("marker_map", format!(
                "the C3D file has {} force plates, and which hoof stood on which is told by the hoof markers: map C3D points onto `fore_coffin` (or `fore_toe`) and `hind_coffin` (or `hind_toe`)",
                loads.len()
            ));
        }
    }
}

/// One hoof's forces summed over the plates, per frame: `y`, `z`, and for the centre of
/// pressure `Σ gz·cop` and `Σ gz` of the plates with one.
struct HoofSums {
    y: Vec<f64>,
    z: Vec<f64>,
    moment: Vec<f64>,
    weight: Vec<f64>,
}

impl HoofSums {
    fn new(n: usize) -> HoofSums {
        HoofSums {
            y: vec![0.0; n],
            z: vec![0.0; n],
            moment: vec![0.0; n],
            weight: vec![0.0; n],
        }
    }

    /// The plate's load over the frames `a..b` added.
    fn add(&mut self, plate: &PlateSeries, a: usize, b: usize, threshold: f64) {
        let PlateSeries { gy, gz, cy } = plate;
        for i in a..b {
            self.y[i] += gy[i];
            self.z[i] += gz[i];
            if gz[i] >= threshold && cy[i].is_finite() {
                self.moment[i] += gz[i] * cy[i];
                self.weight[i] += gz[i];
            }
        }
    }
}

/// The fore (0) and hind (1) hooves' sums: each contact of each plate given to the hoof
/// whose marker (point index in `hooves`) stood nearer to it; a problem for a contact when
/// neither marker was recorded.
fn hoof_sums(
    upload: &Upload,
    frame: &Sagittal,
    per_plate: &[PlateSeries],
    hooves: [usize; 2],
    problems: &mut Problems,
) -> [HoofSums; 2] {
    let c3d = &upload.c3d;
    let n = c3d.frames();
    let threshold = upload.metadata.grf_threshold_n;
    let mut sums = [HoofSums::new(n), HoofSums::new(n)];
    for (load, plate) in upload.loads.iter().zip(per_plate) {
        for (a, b) in contacts(&plate.gz, threshold) {
            let d = |m: usize| {
                mean_distance(
                    &c3d.points[m],
                    &load.cop_m[a..b],
                    &plate.gz,
                    a,
                    threshold,
                    upload.length_m,
                    frame.up,
                )
            };
            let (df, dh) = (d(hooves[0]), d(hooves[1]));
            if !df.is_finite() && !dh.is_finite() {
                problems.field("file", format!(
                    "force plate {} is loaded in frames {}–{}, but neither hoof marker is recorded then: cannot tell whether the fore or the hind hoof stood on it",
                    load.number, a + c3d.first_frame, b - 1 + c3d.first_frame
                ));
                continue;
            }
            let k = if df <= dh || !dh.is_finite() { 0 } else { 1 };
            sums[k].add(plate, a, b, threshold);
        }
    }
    sums
}

/// The hooves' `fore_grf_y_n`, `fore_grf_z_n`, `fore_cop_y_m` and the hind's columns; the
/// centre of pressure left empty below `threshold`.
fn hoof_columns(sums: [HoofSums; 2], threshold: f64, columns: &mut Columns) {
    for (hoof, sum) in ["fore", "hind"].into_iter().zip(sums) {
        let HoofSums {
            y,
            z,
            moment,
            weight,
        } = sum;
        let cop: Vec<f64> = (0..z.len())
            .map(|i| {
                if z[i] >= threshold && weight[i] > 0.0 {
                    moment[i] / weight[i]
                } else {
                    f64::NAN
                }
            })
            .collect();
        columns.push(format!("{hoof}_grf_y_n"), y);
        columns.push(format!("{hoof}_grf_z_n"), z);
        columns.push(format!("{hoof}_cop_y_m"), cop);
    }
}

/// A single plate's contacts as `grf_y_n`, `grf_z_n` and `cop_y_m` over `n` frames (no
/// load outside them, the centre of pressure left empty below `threshold`).
fn single_plate_columns(plate: &PlateSeries, n: usize, threshold: f64, columns: &mut Columns) {
    let PlateSeries { gy, gz, cy } = plate;
    let mut y = vec![0.0; n];
    let mut z = vec![0.0; n];
    for (a, b) in contacts(gz, threshold) {
        y[a..b].copy_from_slice(&gy[a..b]);
        z[a..b].copy_from_slice(&gz[a..b]);
    }
    let cop = (0..n)
        .map(|i| if z[i] >= threshold { cy[i] } else { f64::NAN })
        .collect();
    columns.push("grf_y_n", y);
    columns.push("grf_z_n", z);
    columns.push("cop_y_m", cop);
}

/// The run of frames `[a, b)` where `fz > 0` around each frame reaching `threshold`.
pub(super) fn contacts(fz: &[f64], threshold: f64) -> Vec<(usize, usize)> {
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
