//! The checks of a column's values: a uniform, increasing time base at a usable rate, the
//! empty cells each column allows, a centre of pressure in stance, the mm/m heuristics of
//! a marker, and the marker gaps that are filled by linear interpolation. Each problem
//! names the column and the line.

use super::classify::Unit;
use super::layout::{Layout, MarkerCols};
use super::{
    is_landmark, MAX_GAP_SAMPLES, MIN_SAMPLE_RATE_HZ, MM_MIN_SPAN, M_MAX_SPAN, TIME_STEP_TOLERANCE,
};
use crate::ingest::problems::{Problems, Rows};

/// Checks `time_s` (no empty cells, strictly increasing, uniform within ±1 % of the
/// median step) and returns the sample rate, 1 / median step, in Hz.
pub(super) fn check_time(
    t: &[f64],
    name: &str,
    rows: &Rows,
    problems: &mut Problems,
) -> Option<f64> {
    if report_empty(
        t,
        name,
        rows,
        problems,
        "time must be given for every sample",
    ) {
        return None;
    }
    for i in 1..t.len() {
        if t[i] <= t[i - 1] {
            problems.column(
                name,
                rows.line(i),
                format!(
                    "{}time does not increase: {} s follows {} s (at {}); samples must be in time order without repeats",
                    rows.prefix(i),
                    t[i],
                    t[i - 1],
                    rows.span(i - 1, i - 1)
                ),
            );
            return None;
        }
    }
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let h = median(&mut steps);
    for i in 1..t.len() {
        let dt = t[i] - t[i - 1];
        if (dt - h).abs() > TIME_STEP_TOLERANCE * h {
            problems.column(
                name,
                rows.line(i),
                format!(
                    "{}irregular sample rate: the step here is {dt:.6} s, the median step {h:.6} s (at most ±1 % apart); resample to a uniform rate or remove duplicated/dropped samples",
                    rows.prefix(i)
                ),
            );
            return None;
        }
    }
    let fs = 1.0 / h;
    if fs < MIN_SAMPLE_RATE_HZ {
        problems.column(
            name,
            rows.header_line(),
            format!("the sample rate is {fs:.4} Hz, below the {MIN_SAMPLE_RATE_HZ} Hz a stride needs; if the times are in milliseconds, divide them by 1000"),
        );
        return None;
    }
    Some(fs)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// One problem per empty cell (up to the problem limit); true when any.
pub(super) fn report_empty(
    v: &[f64],
    name: &str,
    rows: &Rows,
    problems: &mut Problems,
    why: &str,
) -> bool {
    let mut any = false;
    for (i, x) in v.iter().enumerate() {
        if x.is_nan() {
            any = true;
            problems.column(
                name,
                rows.line(i),
                format!("{}empty cell: {why}", rows.prefix(i)),
            );
            if problems.stop_scanning() {
                break;
            }
        }
    }
    any
}

/// The span (max − min) of the non-empty values, `None` when all are empty.
fn span(v: &[f64]) -> Option<f64> {
    // Comparisons with NaN are false, so empty cells drop out without a branch of their own.
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &x in v {
        if x < lo {
            lo = x;
        }
        if x > hi {
            hi = x;
        }
    }
    (lo <= hi).then_some(hi - lo)
}

/// A centre-of-pressure column in m. Out of contact (|F_z| below the stance threshold) the
/// centre of pressure is undefined, and platforms export it empty: such cells hold the
/// nearest defined value (the pipeline uses the centre of pressure only in stance). An
/// empty cell in stance is a problem.
#[allow(clippy::too_many_arguments)]
pub(super) fn centre_of_pressure(
    mut v: Vec<f64>,
    unit: Unit,
    fz: &[f64],
    threshold_n: f64,
    name: &str,
    rows: &Rows,
    problems: &mut Problems,
    warnings: &mut Vec<String>,
) -> Option<Vec<f64>> {
    let Some(s) = span(&v) else {
        warnings.push(format!("column `{name}` is empty throughout: ignored, the GRF acts at the toe marker (or the pastern's distal point)"));
        return None;
    };
    if unit == Unit::Mm && s < MM_MIN_SPAN && v.iter().all(|x| x.is_nan() || x.abs() < MM_MIN_SPAN)
    {
        warnings.push(format!(
            "column `{name}`: the centre of pressure moves less than {MM_MIN_SPAN} mm and stays within {MM_MIN_SPAN} mm of the origin; if these are metres, name the column `{}`",
            name.to_ascii_lowercase().trim_end_matches("_mm").to_string() + "_m"
        ));
    }
    if unit == Unit::M && s > M_MAX_SPAN {
        problems.column(
            name,
            rows.header_line(),
            format!("the values span {s} although the name says metres (no platform is {M_MAX_SPAN} m long): these look like millimetres, name the column `{}`", name.to_ascii_lowercase().trim_end_matches("_m").to_string() + "_mm"),
        );
        return None;
    }
    for (i, x) in v.iter().enumerate() {
        if x.is_nan() && fz[i].abs() >= threshold_n {
            problems.column(
                name,
                rows.line(i),
                format!(
                    "{}empty centre of pressure during stance (vertical GRF {} N ≥ the {threshold_n} N threshold): give a value",
                    rows.prefix(i),
                    fz[i]
                ),
            );
            if problems.stop_scanning() {
                return None;
            }
        }
    }
    hold_nearest(&mut v);
    let k = unit.to_m();
    v.iter_mut().for_each(|x| *x *= k);
    Some(v)
}

/// Fill each `NaN` with the previous defined value (the next one before the first).
fn hold_nearest(v: &mut [f64]) {
    let Some(first) = v.iter().copied().find(|x| !x.is_nan()) else {
        return;
    };
    let mut last = first;
    for x in v.iter_mut() {
        if x.is_nan() {
            *x = last;
        } else {
            last = *x;
        }
    }
}

/// The mm/m heuristics (see the module constants). A landmark of this program declared mm
/// that barely moves is rejected (a walking horse's markers move by far more than 5 mm in
/// any trial of 20 samples or more); any other marker only warns, since it might be a
/// fixed reference marker. A span over 100 m is rejected for every marker.
#[allow(clippy::too_many_arguments)]
pub(super) fn check_marker_units(
    m: &MarkerCols,
    target: &str,
    y: &[f64],
    z: &[f64],
    layout: &Layout,
    rows: &Rows,
    problems: &mut Problems,
    warnings: &mut Vec<String>,
) -> bool {
    let (Some(sy), Some(sz)) = (span(y), span(z)) else {
        // Entirely empty: reported by fill_gaps.
        return true;
    };
    let name = &m.name;
    let y_name = layout.name(m.y.0);
    match m.y.1 {
        Unit::Mm if sy.max(sz) < MM_MIN_SPAN => {
            let message = format!(
                "marker `{name}`: the values span only {:.4} (y) and {:.4} (z) although the names say mm; a walking horse's markers move more than {MM_MIN_SPAN} mm, so these look like metres: name the columns `{name}_y_m` and `{name}_z_m`",
                sy, sz
            );
            if is_landmark(target) {
                problems.column(y_name, rows.header_line(), message);
                false
            } else {
                warnings
                    .push(message + " (kept as mm because this marker is not one the model uses)");
                true
            }
        }
        Unit::M if sy.max(sz) > M_MAX_SPAN => {
            problems.column(
                y_name,
                rows.header_line(),
                format!(
                    "marker `{name}`: the values span {:.1} (y) and {:.1} (z) although the names say m; no lab is {M_MAX_SPAN} m long, so these look like millimetres: name the columns `{name}_y_mm` and `{name}_z_mm`",
                    sy, sz
                ),
            );
            false
        }
        _ => true,
    }
}

/// Linearly interpolate runs of at most [`MAX_GAP_SAMPLES`] empty cells between two
/// recorded samples (with a warning); longer runs, and runs at either end, are problems.
/// Returns false when any problem was found.
pub(super) fn fill_gaps(
    v: &mut [f64],
    marker: &str,
    column: &str,
    rows: &Rows,
    problems: &mut Problems,
    warnings: &mut Vec<String>,
) -> bool {
    let n = v.len();
    let mut ok = true;
    let mut i = 0;
    while i < n {
        if !v[i].is_nan() {
            i += 1;
            continue;
        }
        let start = i;
        while i < n && v[i].is_nan() {
            i += 1;
        }
        let end = i - 1; // inclusive
        let len = end - start + 1;
        let at = rows.span(start, end);
        if len == n {
            problems.column(column, rows.header_line(), format!("marker `{marker}`: the column is empty; give the positions or leave the marker out"));
            return false;
        }
        if start == 0 || end == n - 1 {
            let which = if start == 0 { "start" } else { "end" };
            problems.column(
                column,
                rows.line(start),
                format!("marker `{marker}`: {len} empty cells at the {which} of the trial ({at}); only gaps between two recorded samples can be filled: trim the trial to where the marker is seen"),
            );
            ok = false;
        } else if len > MAX_GAP_SAMPLES {
            problems.column(
                column,
                rows.line(start),
                format!("marker `{marker}`: a gap of {len} empty cells ({at}), longer than the {MAX_GAP_SAMPLES} that are interpolated: fill it in the capture software or trim the trial"),
            );
            ok = false;
        } else {
            let (a, b) = (v[start - 1], v[end + 1]);
            let steps = (len + 1) as f64;
            for (k, x) in v[start..=end].iter_mut().enumerate() {
                *x = a + (b - a) * (k + 1) as f64 / steps;
            }
            warnings.push(format!("marker `{marker}` (column `{column}`): {len} empty cells at {at} filled by linear interpolation"));
        }
        if problems.stop_scanning() {
            return false;
        }
    }
    ok
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gap_is_filled_on_the_straight_line_between_its_neighbours() {
        let mut v = vec![0.0, f64::NAN, f64::NAN, f64::NAN, 4.0];
        let rows = Rows::Json;
        let mut p = Problems::default();
        let mut w = Vec::new();
        assert!(fill_gaps(&mut v, "m", "m_y_mm", &rows, &mut p, &mut w));
        assert_eq!(v, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
        assert_eq!(w.len(), 1);
    }

    #[test]
    fn the_median_of_an_even_count_is_the_mean_of_the_middle_two() {
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
    }

    #[test]
    fn empty_cells_hold_the_nearest_earlier_value_and_drop_out_of_the_span() {
        let n = f64::NAN;
        let mut v = vec![n, 3.0, n, n, 7.0, n];
        // Before the first value: the next one; after: the previous one.
        hold_nearest(&mut v);
        assert_eq!(v, vec![3.0, 3.0, 3.0, 3.0, 7.0, 7.0]);
        assert_eq!(span(&[n, 2.0, n, -1.5, 4.0]), Some(5.5));
        assert_eq!(span(&[n, n]), None);
    }
}
