//! Trial metadata from query parameters, form fields or a JSON `metadata` object
//! (docs/trial-format.md#metadata): names, defaults and the bounds each value must lie in.
//!
//! Policy for names that are not metadata: a key in [`PASSTHROUGH_FIELDS`] belongs to the
//! HTTP layer and is skipped here; any other unknown key is a problem naming it, suggesting
//! the nearest known field, and listing them all, because a typo such as `stride_time`
//! would otherwise be silently ignored. Empty values mean "not given" (a web form sends
//! every field, filled or not).

use std::collections::BTreeMap;

use super::problems::{quote, Problems};
use super::{Condition, Metadata, Side};

/// Every metadata field this version understands.
pub const METADATA_FIELDS: &[&str] = &[
    "side",
    "gait",
    "speed_m_s",
    "condition",
    "load_kg",
    "stride_time_s",
    "filter_cutoff_hz",
    "grf_threshold_n",
    "area_factor",
    "recorded_at",
    "notes",
];

/// Keys that travel with the metadata but are options of the request, read by the HTTP
/// layer (e.g. `marker_map`, which arrives as [`super::IngestOptions`]); skipped here.
pub const PASSTHROUGH_FIELDS: &[&str] = &["marker_map"];

/// Longest accepted free text: `notes`, and the short fields (`gait`, `recorded_at`).
const MAX_NOTES_CHARS: usize = 10_000;
const MAX_SHORT_TEXT_CHARS: usize = 100;

/// The inclusive-or-exclusive range a number must lie in, for checking and for the message.
struct Bound {
    low: f64,
    low_open: bool,
    high: f64,
}

impl Bound {
    fn contains(&self, v: f64) -> bool {
        (if self.low_open {
            v > self.low
        } else {
            v >= self.low
        }) && v <= self.high
    }

    fn describe(&self) -> String {
        let open = if self.low_open { "(" } else { "[" };
        format!("{open}{}, {}]", self.low, self.high)
    }
}

const SPEED_M_S: Bound = Bound {
    low: 0.0,
    low_open: false,
    high: 10.0,
};
const LOAD_KG: Bound = Bound {
    low: 0.0,
    low_open: true,
    high: 200.0,
};
const STRIDE_TIME_S: Bound = Bound {
    low: 0.3,
    low_open: false,
    high: 5.0,
};
const FILTER_CUTOFF_HZ: Bound = Bound {
    low: 0.0,
    low_open: false,
    high: 100.0,
};
/// A walking horse's hoof loads a few kN; a threshold above 10 kN would never see a stance.
const GRF_THRESHOLD_N: Bound = Bound {
    low: 0.0,
    low_open: true,
    high: 10_000.0,
};
/// The default is 32/π ≈ 10.2; three orders of magnitude either way is a mistake.
const AREA_FACTOR: Bound = Bound {
    low: 0.0,
    low_open: true,
    high: 1_000.0,
};

/// Metadata from `fields` (raw text values, names case-insensitive), defaults applied;
/// problems go to `problems`, each naming its field.
pub(crate) fn parse(fields: &BTreeMap<String, String>, problems: &mut Problems) -> Metadata {
    let mut m = Metadata::default();
    for (raw_key, raw_value) in fields {
        let key = raw_key.trim().to_ascii_lowercase();
        let value = raw_value.trim();
        if PASSTHROUGH_FIELDS.contains(&key.as_str()) {
            continue;
        }
        if !METADATA_FIELDS.contains(&key.as_str()) {
            problems.field(raw_key, unknown_field_message(&key));
            continue;
        }
        if value.is_empty() {
            continue;
        }
        match key.as_str() {
            "side" => match value.to_ascii_lowercase().as_str() {
                "left" => m.side = Side::Left,
                "right" => m.side = Side::Right,
                _ => problems.field(
                    "side",
                    format!("{} is not a side: use `left` or `right`", quote(value)),
                ),
            },
            "condition" => match value.to_ascii_lowercase().as_str() {
                "unloaded" => m.condition = Condition::Unloaded,
                "surcingle" => m.condition = Condition::Surcingle,
                "loaded" => m.condition = Condition::Loaded,
                _ => problems.field(
                    "condition",
                    format!(
                        "{} is not a condition: use `unloaded`, `surcingle` or `loaded`",
                        quote(value)
                    ),
                ),
            },
            "gait" => {
                if let Some(text) = text_field("gait", value, MAX_SHORT_TEXT_CHARS, problems) {
                    m.gait = text.to_lowercase();
                }
            }
            "recorded_at" => {
                m.recorded_at = text_field("recorded_at", value, MAX_SHORT_TEXT_CHARS, problems)
            }
            "notes" => m.notes = text_field("notes", value, MAX_NOTES_CHARS, problems),
            "speed_m_s" => m.speed_m_s = number("speed_m_s", value, &SPEED_M_S, "m/s", problems),
            "load_kg" => m.load_kg = number("load_kg", value, &LOAD_KG, "kg", problems),
            "stride_time_s" => {
                m.stride_time_s = number("stride_time_s", value, &STRIDE_TIME_S, "s", problems)
            }
            "filter_cutoff_hz" => {
                if let Some(v) = number(
                    "filter_cutoff_hz",
                    value,
                    &FILTER_CUTOFF_HZ,
                    "Hz (0 = no filtering)",
                    problems,
                ) {
                    m.filter_cutoff_hz = v;
                }
            }
            "grf_threshold_n" => {
                if let Some(v) = number("grf_threshold_n", value, &GRF_THRESHOLD_N, "N", problems) {
                    m.grf_threshold_n = v;
                }
            }
            "area_factor" => {
                if let Some(v) = number(
                    "area_factor",
                    value,
                    &AREA_FACTOR,
                    "(dimensionless)",
                    problems,
                ) {
                    m.area_factor = v;
                }
            }
            _ => unreachable!("every name in METADATA_FIELDS has an arm above"),
        }
    }
    m
}

fn number(
    field: &str,
    value: &str,
    bound: &Bound,
    unit: &str,
    problems: &mut Problems,
) -> Option<f64> {
    let Ok(v) = value.parse::<f64>() else {
        problems.field(
            field,
            format!(
                "{} is not a number (use a decimal point, e.g. `1.5`)",
                quote(value)
            ),
        );
        return None;
    };
    if !v.is_finite() {
        problems.field(field, format!("{} is not a finite number", quote(value)));
        return None;
    }
    if !bound.contains(v) {
        problems.field(
            field,
            format!(
                "{v} is out of range: must lie in {} {unit}",
                bound.describe()
            ),
        );
        return None;
    }
    Some(v)
}

fn text_field(
    field: &str,
    value: &str,
    max_chars: usize,
    problems: &mut Problems,
) -> Option<String> {
    if value.chars().count() > max_chars {
        problems.field(field, format!("too long: at most {max_chars} characters"));
        return None;
    }
    Some(value.to_string())
}

fn unknown_field_message(key: &str) -> String {
    let known = METADATA_FIELDS.join(", ");
    match nearest(key, METADATA_FIELDS) {
        Some(near) => {
            format!("unknown metadata field; did you mean `{near}`? Known fields: {known}")
        }
        None => format!("unknown metadata field; known fields: {known}"),
    }
}

/// The known name closest to `key`: one that `key` is a prefix or extension of, or within
/// edit distance 2.
pub(crate) fn nearest<'a>(key: &str, known: &[&'a str]) -> Option<&'a str> {
    known
        .iter()
        .copied()
        .filter(|k| k.len() > 2 && key.len() > 2)
        .map(|k| {
            let d = if k.starts_with(key) || key.starts_with(k) {
                0
            } else {
                edit_distance(key, k)
            };
            (d, k)
        })
        .filter(|&(d, _)| d <= 2)
        .min_by_key(|&(d, _)| d)
        .map(|(_, k)| k)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let here = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != cb)).min(row[j] + 1).min(here + 1);
            prev = here;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_one(key: &str, value: &str) -> (Metadata, Vec<crate::problem::Problem>) {
        let mut p = Problems::default();
        let map = BTreeMap::from([(key.to_string(), value.to_string())]);
        let m = parse(&map, &mut p);
        let problems = p.finish(()).err().map(|e| e.problems).unwrap_or_default();
        (m, problems)
    }

    #[test]
    fn a_typo_in_a_field_name_suggests_the_known_field() {
        let (_, problems) = parse_one("stride_time", "1.2");
        assert_eq!(problems.len(), 1);
        assert_eq!(problems[0].field.as_deref(), Some("stride_time"));
        assert!(
            problems[0].message.contains("did you mean `stride_time_s`"),
            "{}",
            problems[0].message
        );
    }

    #[test]
    fn edit_distance_counts_single_edits() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("side", "side"), 0);
    }

    #[test]
    fn the_load_bound_excludes_zero_and_includes_two_hundred() {
        assert!(parse_one("load_kg", "0").1[0].message.contains("(0, 200]"));
        assert_eq!(parse_one("load_kg", "200").0.load_kg, Some(200.0));
    }

    #[test]
    fn an_empty_value_keeps_the_default() {
        let (m, problems) = parse_one("filter_cutoff_hz", "  ");
        assert!(problems.is_empty());
        assert_eq!(m.filter_cutoff_hz, 6.0);
    }

    #[test]
    fn marker_map_is_left_to_the_http_layer() {
        assert!(parse_one("marker_map", "{}").1.is_empty());
    }
}
