//! The shape of an upload's table ([`Layout`]): which column holds what, read from the
//! header, and whether the set is complete. Duplicated names, marker axes without their
//! pair, a partial set of GRF or back-sensor columns and a missing `time_s` are problems
//! at the header line.

use std::collections::BTreeMap;

use super::classify::{classify, normalise, GrfCol, Role, Unit, BACK, SINGLE, TWO_HOOVES};
use crate::ingest::problems::Problems;

/// One axis column of a marker as found in the header: (index, unit, name as given).
type AxisColumn = (usize, Unit, String);

/// The `y` and `z` columns of one marker: (column index, unit).
#[derive(Debug, Clone)]
pub(super) struct MarkerCols {
    pub(super) name: String,
    pub(super) y: (usize, Unit),
    pub(super) z: (usize, Unit),
}

#[derive(Debug, Clone)]
pub(super) enum GrfLayout {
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
    pub(super) names: Vec<String>,
    pub(super) needed: Vec<bool>,
    pub(super) time: Option<usize>,
    pub(super) grf: Option<GrfLayout>,
    /// Fore, hind, single: (column index, unit).
    pub(super) cop: [Option<(usize, Unit)>; 3],
    pub(super) back: Option<[usize; 4]>,
    pub(super) markers: Vec<MarkerCols>,
    pub(super) ignored: Vec<String>,
    /// False when a required column is missing: [`assemble`](super::assemble) must not run.
    pub(super) complete: bool,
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
