//! The shape of an upload's table ([`Layout`]): which column holds what, read from the
//! header, and whether the set is complete. Duplicated names, marker axes without their
//! pair, a partial set of GRF or back-sensor columns and a missing `time_s` are problems
//! at the header line.

use std::collections::BTreeMap;

use super::classify::{classify, normalise, GrfCol, Role, Unit, BACK, SINGLE, TWO_HOOVES};
use crate::ingest::problems::{quote, Problems};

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

/// The columns of a header as it is read, before the set is checked.
#[derive(Default)]
struct Found {
    names: Vec<String>,
    needed: Vec<bool>,
    ignored: Vec<String>,
    /// Normalised name → its first column.
    seen: BTreeMap<String, usize>,
    time: Option<usize>,
    grf: BTreeMap<GrfCol, usize>,
    cop: [Option<(usize, Unit)>; 3],
    back: [Option<usize>; 4],
    marker_axes: BTreeMap<String, [Option<AxisColumn>; 2]>,
    /// How many names are columns of the format (any role but [`Role::Ignored`]).
    known: usize,
}

impl Found {
    /// Column `i`, named `raw`: what it holds, or the problem with its name.
    fn column(&mut self, i: usize, raw: &str, header_line: Option<u64>, problems: &mut Problems) {
        let shown = raw.trim_start_matches('\u{feff}').trim().to_string();
        let norm = normalise(raw);
        self.names.push(shown.clone());
        if norm.is_empty() {
            self.needed.push(false);
            self.ignored.push(format!("(column {}, no name)", i + 1));
            return;
        }
        if let Some(&first) = self.seen.get(&norm) {
            problems.column(
                &shown,
                header_line,
                format!(
                    "appears twice (columns {} and {}; names are case-insensitive): remove or rename one",
                    first + 1,
                    i + 1
                ),
            );
            self.needed.push(false);
            return;
        }
        self.seen.insert(norm.clone(), i);
        let role = classify(&norm);
        if role != Role::Ignored {
            self.known += 1;
        }
        self.needed
            .push(!matches!(role, Role::Ignored | Role::WrongUnit { .. }));
        match role {
            Role::Time => self.time = Some(i),
            Role::Grf(c) => {
                self.grf.insert(c, i);
            }
            Role::Cop(c, unit) => self.cop[c as usize] = Some((i, unit)),
            Role::Back(k) => self.back[k] = Some(i),
            Role::Marker { name, axis, unit } => {
                let slot = &mut self.marker_axes.entry(name.clone()).or_default()[axis as usize];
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
            Role::Ignored => self.ignored.push(shown.clone()),
        }
    }
}

/// How many of the file's column names a message lists.
const NAMES_LISTED: usize = 6;

/// The file's column names for a message: the first few, quoted, and how many more.
fn names_found(names: &[String]) -> String {
    let mut shown: Vec<String> = names
        .iter()
        .take(NAMES_LISTED)
        .map(|n| match n.as_str() {
            "" => "(a column without a name)".to_string(),
            n => format!("“{}”", quote(n).trim_matches('"')),
        })
        .collect();
    if names.len() > NAMES_LISTED {
        shown.push(format!("and {} more", names.len() - NAMES_LISTED));
    }
    shown.join(", ")
}

/// The columns every lab trial needs, for a message.
fn columns_expected() -> String {
    let names = |set: &[(GrfCol, &str)]| {
        set.iter()
            .map(|(_, n)| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "`time_s`, then {} (one force platform) or {} (two)",
        names(&SINGLE),
        names(&TWO_HOOVES)
    )
}

/// The problem that no column name of the header is one of the format: the header was not
/// understood (or the first line is not a header), so no single column is named missing.
fn not_recognised(names: &[String], header_line: Option<u64>, problems: &mut Problems) {
    problems.line(
        header_line,
        format!(
            "the header was not recognised: none of the first line's names is a column of the trial format (found {}); the first line must name the columns: {} (docs/trial-format.md#columns)",
            names_found(names),
            columns_expected()
        ),
    );
}

/// The problem that `time_s` is missing, naming an ignored column that looks like a time.
fn missing_time(found: &Found, header_line: Option<u64>, problems: &mut Problems) {
    let hint = found
        .ignored
        .iter()
        .find(|n| n.to_ascii_lowercase().contains("time"))
        .map(|n| format!(" (found `{n}`: name the time column `time_s`, in seconds)"))
        .unwrap_or_default();
    problems.column(
        "time_s",
        header_line,
        format!(
            "required column `time_s` is missing{hint}: the sample time in seconds; the file's columns are {}",
            names_found(&found.names)
        ),
    );
}

impl Layout {
    /// Read the column names; problems with the set go to `problems` at `header_line`.
    pub(crate) fn new<'a>(
        raw_names: impl IntoIterator<Item = &'a str>,
        header_line: Option<u64>,
        problems: &mut Problems,
    ) -> Layout {
        let before = problems.len();
        let mut found = Found::default();
        for (i, raw) in raw_names.into_iter().enumerate() {
            found.column(i, raw, header_line, problems);
        }
        if found.known == 0 && !found.names.is_empty() {
            not_recognised(&found.names, header_line, problems);
            let names = found.names;
            return Layout {
                needed: vec![false; names.len()],
                names,
                time: None,
                grf: None,
                cop: [None; 3],
                back: None,
                markers: Vec::new(),
                ignored: found.ignored,
                complete: false,
            };
        }
        if found.time.is_none() {
            missing_time(&found, header_line, problems);
        }
        let Found {
            names,
            needed,
            ignored,
            time,
            grf,
            cop,
            back,
            marker_axes,
            ..
        } = found;
        let grf_layout = grf_layout(&grf, &names, header_line, problems);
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
    names: &[String],
    header_line: Option<u64>,
    problems: &mut Problems,
) -> Option<GrfLayout> {
    let has_two = TWO_HOOVES.iter().any(|(c, _)| found.contains_key(c));
    let has_single = SINGLE.iter().any(|(c, _)| found.contains_key(c));
    // Each column of `set` that is missing is a problem saying `why` it is needed; true
    // when none is.
    let complete = |set: &[(GrfCol, &'static str)], why: &str, problems: &mut Problems| {
        let mut none_missing = true;
        for (_, m) in set.iter().filter(|(c, _)| !found.contains_key(c)) {
            let message = format!("required column `{m}` is missing: {why}");
            problems.column(m, header_line, message);
            none_missing = false;
        }
        none_missing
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
                format!("ground reaction forces are missing: give `fore_grf_y_n`, `fore_grf_z_n`, `hind_grf_y_n`, `hind_grf_z_n`, or, for a single platform, `grf_y_n`, `grf_z_n`, in N; the file's columns are {}", names_found(names)),
            );
            None
        }
        (true, false) => {
            let why = "the four GRF columns of two hooves come together";
            complete(&TWO_HOOVES, why, problems).then(|| GrfLayout::Two {
                fore_y: found[&GrfCol::ForeY],
                fore_z: found[&GrfCol::ForeZ],
                hind_y: found[&GrfCol::HindY],
                hind_z: found[&GrfCol::HindZ],
            })
        }
        (false, true) => {
            let why = "a single platform needs both `grf_y_n` and `grf_z_n`";
            complete(&SINGLE, why, problems).then(|| GrfLayout::Single {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn problems_of(names: &[&str]) -> Vec<String> {
        let mut problems = Problems::default();
        let layout = Layout::new(names.iter().copied(), Some(1), &mut problems);
        assert!(!layout.is_complete());
        problems
            .into_error()
            .problems
            .into_iter()
            .map(|p| p.message)
            .collect()
    }

    #[test]
    fn a_header_of_no_known_column_is_not_recognised() {
        let messages = problems_of(&["Zeit", "Kraft", "a", "b", "c", "d", "e", "f"]);
        assert_eq!(messages.len(), 1, "{messages:?}");
        let m = &messages[0];
        assert!(m.starts_with("the header was not recognised"), "{m}");
        assert!(m.contains("“Zeit”, “Kraft”, “a”"), "{m}");
        assert!(m.contains("and 2 more"), "{m}");
        assert!(m.contains("`time_s`") && m.contains("`grf_z_n`"), "{m}");
        assert!(!m.contains("is missing"), "{m}");
        // A first line of numbers is no header either.
        let numbers = problems_of(&["0.0", "12.5", "300"]);
        assert!(numbers[0].contains("not recognised"), "{numbers:?}");
    }

    #[test]
    fn with_some_known_columns_the_missing_ones_are_named_with_those_found() {
        let messages = problems_of(&["grf_y_n", "grf_z_n", "Zeit"]);
        assert_eq!(messages.len(), 1, "{messages:?}");
        assert!(
            messages[0].starts_with("required column `time_s` is missing"),
            "{messages:?}"
        );
        assert!(
            messages[0].contains("“grf_y_n”, “grf_z_n”, “Zeit”"),
            "{messages:?}"
        );
    }
}
