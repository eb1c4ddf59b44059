//! The column set of an upload, shared by CSV and JSON: what each column name means
//! ([`classify`]), whether the set is complete ([`Layout::new`]), and turning the parsed
//! values into a checked [`Trial`] in SI units ([`assemble`]).
//!
//! Values arrive as one `Vec<f64>` per needed column, `NaN` marking an empty cell (CSV) or
//! `null` (JSON): the format parsers reject non-finite input before it gets here, so `NaN`
//! cannot mean anything else.

use std::collections::{BTreeMap, BTreeSet};

use super::problems::{Problems, Rows};
use super::{Grf, IngestOptions, Metadata, Trial};
use crate::model::Vec2;

/// Fewer samples than this cannot hold one stride at any plausible sample rate; the
/// pipeline checks the real stride later.
pub const MIN_SAMPLES: usize = 20;

/// The longest run of empty marker cells that is filled by linear interpolation.
pub const MAX_GAP_SAMPLES: usize = 10;

/// Time steps may differ from the median step by this fraction.
pub const TIME_STEP_TOLERANCE: f64 = 0.01;

/// Below this sample rate a trial cannot resolve a stride's forces (and a time column
/// in ms would give 1/1000 of the true rate).
pub const MIN_SAMPLE_RATE_HZ: f64 = 20.0;

/// A marker declared `_mm` whose values span less than this (in the file's numbers) on
/// both axes barely moves: it looks like metres.
pub const MM_MIN_SPAN: f64 = 5.0;

/// A marker declared `_m` whose values span more than this on either axis would have
/// travelled 100 m: it looks like millimetres.
pub const M_MAX_SPAN: f64 = 100.0;

/// Markers of the default segment model, required for the full model (docs/model.md#segments).
pub const SEGMENT_MARKERS: &[&str] = &[
    "fore_coffin",
    "fore_fetlock",
    "fore_carpus",
    "fore_elbow",
    "fore_shoulder",
    "fore_scapula",
    "hind_coffin",
    "hind_fetlock",
    "hind_tarsus",
    "hind_stifle",
    "hind_hip",
];

/// Optional markers: where the GRF acts when no centre of pressure is given.
pub const TOE_MARKERS: &[&str] = &["fore_toe", "hind_toe"];

/// Markers that are only displayed.
pub const DISPLAY_MARKERS: &[&str] = &["withers", "t12", "t18", "tuber_coxae"];

/// Whether `name` is a landmark this program knows (segment, toe or display marker).
pub fn is_landmark(name: &str) -> bool {
    SEGMENT_MARKERS.contains(&name)
        || TOE_MARKERS.contains(&name)
        || DISPLAY_MARKERS.contains(&name)
}

/// Length unit of a marker or centre-of-pressure column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Unit {
    Mm,
    M,
}

impl Unit {
    fn to_m(self) -> f64 {
        match self {
            Unit::Mm => 0.001,
            Unit::M => 1.0,
        }
    }

    fn suffix(self) -> &'static str {
        match self {
            Unit::Mm => "mm",
            Unit::M => "m",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Axis {
    Y,
    Z,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum GrfCol {
    ForeY,
    ForeZ,
    HindY,
    HindZ,
    Y,
    Z,
}

const TWO_HOOVES: [(GrfCol, &str); 4] = [
    (GrfCol::ForeY, "fore_grf_y_n"),
    (GrfCol::ForeZ, "fore_grf_z_n"),
    (GrfCol::HindY, "hind_grf_y_n"),
    (GrfCol::HindZ, "hind_grf_z_n"),
];
const SINGLE: [(GrfCol, &str); 2] = [(GrfCol::Y, "grf_y_n"), (GrfCol::Z, "grf_z_n")];
const BACK: [&str; 4] = ["back_s1_n", "back_s2_n", "back_s3_n", "back_s4_n"];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cop {
    Fore,
    Hind,
    Single,
}

/// What a (normalised) column name means.
#[derive(Debug, Clone, PartialEq)]
enum Role {
    Time,
    Grf(GrfCol),
    Cop(Cop, Unit),
    Back(usize),
    Marker {
        name: String,
        axis: Axis,
        unit: Unit,
    },
    /// A position column in a unit this format does not take (`_cm`, `_in`).
    WrongUnit {
        unit: String,
    },
    /// Kept in the raw upload, listed in [`Trial::ignored_columns`].
    Ignored,
}

/// Column names are case-insensitive and trimmed; a UTF-8 byte-order mark (which some
/// spreadsheets put before the first name) is dropped.
pub(crate) fn normalise(name: &str) -> String {
    name.trim_start_matches('\u{feff}')
        .trim()
        .to_ascii_lowercase()
}

fn classify(norm: &str) -> Role {
    if norm == "time_s" {
        return Role::Time;
    }
    if let Some(&(col, _)) = TWO_HOOVES
        .iter()
        .chain(SINGLE.iter())
        .find(|(_, n)| *n == norm)
    {
        return Role::Grf(col);
    }
    if let Some(i) = BACK.iter().position(|n| *n == norm) {
        return Role::Back(i);
    }
    let Some((stem, unit)) = norm.rsplit_once('_') else {
        return Role::Ignored;
    };
    let Some((name, axis)) = stem.rsplit_once('_') else {
        return Role::Ignored;
    };
    let unit = match unit {
        "mm" => Unit::Mm,
        "m" => Unit::M,
        "cm" | "in" | "inch" | "dm" if matches!(axis, "x" | "y" | "z") && !name.is_empty() => {
            return Role::WrongUnit {
                unit: unit.to_string(),
            }
        }
        _ => return Role::Ignored,
    };
    if name.is_empty() {
        return Role::Ignored;
    }
    let cop = match name {
        "fore_cop" => Some(Cop::Fore),
        "hind_cop" => Some(Cop::Hind),
        "cop" => Some(Cop::Single),
        _ => None,
    };
    match (axis, cop) {
        ("y", Some(c)) => Role::Cop(c, unit),
        (_, Some(_)) => Role::Ignored,
        ("y", None) => Role::Marker {
            name: name.to_string(),
            axis: Axis::Y,
            unit,
        },
        ("z", None) => Role::Marker {
            name: name.to_string(),
            axis: Axis::Z,
            unit,
        },
        // `_x_` (mediolateral) is accepted and unused.
        _ => Role::Ignored,
    }
}

/// One axis column of a marker as found in the header: (index, unit, name as given).
type AxisColumn = (usize, Unit, String);

/// The `y` and `z` columns of one marker: (column index, unit).
#[derive(Debug, Clone)]
struct MarkerCols {
    name: String,
    y: (usize, Unit),
    z: (usize, Unit),
}

#[derive(Debug, Clone)]
enum GrfLayout {
    Two {
        fore_y: usize,
        fore_z: usize,
        hind_y: usize,
        hind_z: usize,
    },
    Single {
        y: usize,
        z: usize,
    },
}

/// The meaning of every column of an upload, checked for completeness.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    /// Column names as given (trimmed), for messages.
    names: Vec<String>,
    needed: Vec<bool>,
    time: Option<usize>,
    grf: Option<GrfLayout>,
    /// Fore, hind, single: (column index, unit).
    cop: [Option<(usize, Unit)>; 3],
    back: Option<[usize; 4]>,
    markers: Vec<MarkerCols>,
    ignored: Vec<String>,
    /// False when a required column is missing: [`assemble`] must not run.
    complete: bool,
}

impl Layout {
    /// Read the column names; problems with the set go to `problems` at `header_line`.
    pub(crate) fn new<'a>(
        raw_names: impl IntoIterator<Item = &'a str>,
        header_line: Option<u64>,
        problems: &mut Problems,
    ) -> Layout {
        let before = problems.len();
        let mut names = Vec::new();
        let mut needed = Vec::new();
        let mut ignored = Vec::new();
        let mut seen: BTreeMap<String, usize> = BTreeMap::new();
        let mut time = None;
        let mut grf: BTreeMap<GrfCol, usize> = BTreeMap::new();
        let mut cop = [None; 3];
        let mut back = [None; 4];
        let mut marker_axes: BTreeMap<String, [Option<AxisColumn>; 2]> = BTreeMap::new();

        for (i, raw) in raw_names.into_iter().enumerate() {
            let shown = raw.trim_start_matches('\u{feff}').trim().to_string();
            let norm = normalise(raw);
            names.push(shown.clone());
            if norm.is_empty() {
                needed.push(false);
                ignored.push(format!("(column {}, no name)", i + 1));
                continue;
            }
            if let Some(&first) = seen.get(&norm) {
                problems.column(
                    &shown,
                    header_line,
                    format!(
                        "appears twice (columns {} and {}; names are case-insensitive): remove or rename one",
                        first + 1,
                        i + 1
                    ),
                );
                needed.push(false);
                continue;
            }
            seen.insert(norm.clone(), i);
            let role = classify(&norm);
            needed.push(!matches!(role, Role::Ignored | Role::WrongUnit { .. }));
            match role {
                Role::Time => time = Some(i),
                Role::Grf(c) => {
                    grf.insert(c, i);
                }
                Role::Cop(c, unit) => cop[c as usize] = Some((i, unit)),
                Role::Back(k) => back[k] = Some(i),
                Role::Marker { name, axis, unit } => {
                    let slot = &mut marker_axes.entry(name.clone()).or_default()[axis as usize];
                    if let Some((other, _, other_name)) = slot {
                        problems.column(
                            &shown,
                            header_line,
                            format!(
                                "marker `{name}` has this axis twice (`{other_name}` is column {}): keep one",
                                *other + 1
                            ),
                        );
                    } else {
                        *slot = Some((i, unit, shown.clone()));
                    }
                }
                Role::WrongUnit { unit } => problems.column(
                    &shown,
                    header_line,
                    format!(
                        "positions in `{unit}` are not accepted: convert to mm (`_mm`) or m (`_m`)"
                    ),
                ),
                Role::Ignored => ignored.push(shown.clone()),
            }
        }

        if time.is_none() {
            let hint = ignored
                .iter()
                .find(|n| n.to_ascii_lowercase().contains("time"))
                .map(|n| format!(" (found `{n}`: name the time column `time_s`, in seconds)"))
                .unwrap_or_default();
            problems.column(
                "time_s",
                header_line,
                format!("required column `time_s` is missing{hint}"),
            );
        }
        let grf_layout = grf_layout(&grf, header_line, problems);
        let back = back_layout(&back, header_line, problems);
        let markers = marker_layout(marker_axes, header_line, problems);
        let complete = problems.len() == before;
        Layout {
            names,
            needed,
            time,
            grf: grf_layout,
            cop,
            back,
            markers,
            ignored,
            complete,
        }
    }

    /// The number of columns the header declares.
    pub(crate) fn width(&self) -> usize {
        self.names.len()
    }

    /// Whether column `i`'s values must be parsed (ignored columns may hold anything).
    pub(crate) fn needs(&self, i: usize) -> bool {
        self.needed.get(i).copied().unwrap_or(false)
    }

    /// Column `i`'s name as given.
    pub(crate) fn name(&self, i: usize) -> &str {
        self.names.get(i).map(String::as_str).unwrap_or("")
    }

    /// False when a required column is missing or a group is incomplete.
    pub(crate) fn is_complete(&self) -> bool {
        self.complete
    }
}

fn grf_layout(
    found: &BTreeMap<GrfCol, usize>,
    header_line: Option<u64>,
    problems: &mut Problems,
) -> Option<GrfLayout> {
    let has_two = TWO_HOOVES.iter().any(|(c, _)| found.contains_key(c));
    let has_single = SINGLE.iter().any(|(c, _)| found.contains_key(c));
    let missing = |set: &[(GrfCol, &'static str)]| -> Vec<&'static str> {
        set.iter()
            .filter(|(c, _)| !found.contains_key(c))
            .map(|(_, n)| *n)
            .collect()
    };
    match (has_two, has_single) {
        (true, true) => {
            problems.column(
                "grf_y_n",
                header_line,
                "both GRF forms are present: give either the four `fore_grf_*`/`hind_grf_*` columns or the single-platform pair `grf_y_n`, `grf_z_n`, not both",
            );
            None
        }
        (false, false) => {
            problems.column(
                "fore_grf_z_n",
                header_line,
                "ground reaction forces are missing: give `fore_grf_y_n`, `fore_grf_z_n`, `hind_grf_y_n`, `hind_grf_z_n`, or, for a single platform, `grf_y_n`, `grf_z_n`",
            );
            None
        }
        (true, false) => {
            let miss = missing(&TWO_HOOVES);
            for m in &miss {
                problems.column(m, header_line, format!("required column `{m}` is missing: the four GRF columns of two hooves come together"));
            }
            miss.is_empty().then(|| GrfLayout::Two {
                fore_y: found[&GrfCol::ForeY],
                fore_z: found[&GrfCol::ForeZ],
                hind_y: found[&GrfCol::HindY],
                hind_z: found[&GrfCol::HindZ],
            })
        }
        (false, true) => {
            let miss = missing(&SINGLE);
            for m in &miss {
                problems.column(m, header_line, format!("required column `{m}` is missing: a single platform needs both `grf_y_n` and `grf_z_n`"));
            }
            miss.is_empty().then(|| GrfLayout::Single {
                y: found[&GrfCol::Y],
                z: found[&GrfCol::Z],
            })
        }
    }
}

fn back_layout(
    found: &[Option<usize>; 4],
    header_line: Option<u64>,
    problems: &mut Problems,
) -> Option<[usize; 4]> {
    let present = found.iter().filter(|f| f.is_some()).count();
    if present == 0 {
        return None;
    }
    if present < 4 {
        let missing: Vec<&str> = BACK
            .iter()
            .zip(found)
            .filter(|(_, f)| f.is_none())
            .map(|(n, _)| *n)
            .collect();
        for m in &missing {
            problems.column(
                m,
                header_line,
                format!(
                    "back sensors come as all four or none: `{}` missing",
                    missing.join("`, `")
                ),
            );
        }
        return None;
    }
    Some(found.map(|f| f.expect("all four present, counted above")))
}

fn marker_layout(
    axes: BTreeMap<String, [Option<AxisColumn>; 2]>,
    header_line: Option<u64>,
    problems: &mut Problems,
) -> Vec<MarkerCols> {
    let mut markers = Vec::new();
    for (name, [y, z]) in axes {
        match (y, z) {
            (Some((yi, yu, yn)), Some((zi, zu, zn))) => {
                if yu != zu {
                    problems.column(
                        &zn,
                        header_line,
                        format!(
                            "`{yn}` and `{zn}` use different units: give both in mm or both in m"
                        ),
                    );
                    continue;
                }
                markers.push(MarkerCols {
                    name,
                    y: (yi, yu),
                    z: (zi, zu),
                });
            }
            (Some((_, u, shown)), None) | (None, Some((_, u, shown))) => {
                let missing_axis = if y_missing(&shown) { "y" } else { "z" };
                let missing = format!("{name}_{missing_axis}_{}", u.suffix());
                problems.column(
                    &missing,
                    header_line,
                    format!("marker `{name}` has `{shown}` but no `{missing}`: marker columns come in y/z pairs"),
                );
            }
            (None, None) => {}
        }
    }
    markers
}

fn y_missing(present: &str) -> bool {
    let n = normalise(present);
    n.ends_with("_z_mm") || n.ends_with("_z_m")
}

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

/// Checks `time_s` (no empty cells, strictly increasing, uniform within ±1 % of the
/// median step) and returns the sample rate, 1 / median step, in Hz.
fn check_time(t: &[f64], name: &str, rows: &Rows, problems: &mut Problems) -> Option<f64> {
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
fn report_empty(v: &[f64], name: &str, rows: &Rows, problems: &mut Problems, why: &str) -> bool {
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
fn centre_of_pressure(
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

/// The mm/m heuristics (see the module constants). A landmark of this program declared mm
/// that barely moves is rejected (a walking horse's markers move by far more than 5 mm in
/// any trial of 20 samples or more); any other marker only warns, since it might be a
/// fixed reference marker. A span over 100 m is rejected for every marker.
#[allow(clippy::too_many_arguments)]
fn check_marker_units(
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
fn fill_gaps(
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
    fn column_names_map_to_their_roles() {
        assert_eq!(classify("time_s"), Role::Time);
        assert_eq!(classify("grf_z_n"), Role::Grf(GrfCol::Z));
        assert_eq!(classify("cop_y_mm"), Role::Cop(Cop::Single, Unit::Mm));
        assert_eq!(classify("hind_cop_y_m"), Role::Cop(Cop::Hind, Unit::M));
        assert_eq!(classify("back_s3_n"), Role::Back(2));
        assert_eq!(
            classify("lf_hoof_z_mm"),
            Role::Marker {
                name: "lf_hoof".into(),
                axis: Axis::Z,
                unit: Unit::Mm
            }
        );
        assert_eq!(classify("fore_coffin_x_mm"), Role::Ignored);
        assert_eq!(classify("_y_mm"), Role::Ignored);
        assert_eq!(classify("speed"), Role::Ignored);
        assert_eq!(
            classify("withers_y_cm"),
            Role::WrongUnit { unit: "cm".into() }
        );
    }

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
}
