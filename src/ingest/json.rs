//! JSON uploads `{"metadata": {...}, "columns": {"time_s": [...], ...}}`: the same columns
//! as CSV, each an array of numbers (`null` where CSV allows an empty cell). A sample is
//! named by its array index in the message (`"index 17: ..."`); problems carry no line.
//!
//! Columns are read by a streaming visitor straight into `Vec<f64>`, never into a
//! `serde_json::Value` tree (which would take ~4× the memory of the numbers). serde_json's
//! recursion limit (128) turns absurdly nested input into an error, not a stack overflow.

use std::collections::BTreeMap;
use std::fmt;

use serde::de::{self, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use serde_json::Value;

use super::columns::{self, normalise, Layout};
use super::metadata;
use super::problems::{quote, Problems, Rows};
use super::{IngestError, IngestOptions, Trial, MAX_COLUMNS, MAX_ROWS, MAX_UPLOAD_BYTES};

/// Bad elements listed per column before the rest are only counted.
const BAD_PER_COLUMN: usize = 5;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Upload {
    #[serde(default)]
    metadata: Option<serde_json::Map<String, Value>>,
    columns: Columns,
}

/// The `columns` object in document order, duplicates kept (so that they can be named).
struct Columns(Vec<(String, JsonColumn)>);

enum JsonColumn {
    Numbers {
        /// `NaN` for `null`, and for bad elements (which are also listed in `bad`).
        values: Vec<f64>,
        bad: Vec<(usize, String)>,
        bad_count: usize,
    },
    /// Not an array: what it was instead.
    NotArray(&'static str),
}

/// One array element.
enum Cell {
    Number(f64),
    Null,
    /// Not a number: a description for the message.
    Other(String),
}

impl<'de> Deserialize<'de> for Columns {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Columns;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an object of columns, name → array of numbers")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Columns, A::Error> {
                let mut out = Vec::new();
                while let Some(name) = map.next_key::<String>()? {
                    if out.len() == MAX_COLUMNS {
                        return Err(de::Error::custom(format!(
                            "more than {MAX_COLUMNS} columns: leave out the columns the trial does not need"
                        )));
                    }
                    let column = map.next_value::<JsonColumn>()?;
                    out.push((name, column));
                }
                Ok(Columns(out))
            }
        }
        d.deserialize_map(V)
    }
}

impl<'de> Deserialize<'de> for JsonColumn {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = JsonColumn;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an array of numbers")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<JsonColumn, A::Error> {
                let mut values = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(MAX_ROWS));
                let mut bad = Vec::new();
                let mut bad_count = 0;
                while let Some(cell) = seq.next_element::<Cell>()? {
                    if values.len() == MAX_ROWS {
                        return Err(de::Error::custom(format!(
                            "more than {MAX_ROWS} samples in a column: split the recording into trials"
                        )));
                    }
                    let v = match cell {
                        Cell::Number(v) => v,
                        Cell::Null => f64::NAN,
                        Cell::Other(what) => {
                            bad_count += 1;
                            if bad.len() < BAD_PER_COLUMN {
                                bad.push((values.len(), what));
                            }
                            f64::NAN
                        }
                    };
                    values.push(v);
                }
                Ok(JsonColumn::Numbers {
                    values,
                    bad,
                    bad_count,
                })
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<JsonColumn, A::Error> {
                while map.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
                Ok(JsonColumn::NotArray("an object"))
            }
            fn visit_str<E>(self, _: &str) -> Result<JsonColumn, E> {
                Ok(JsonColumn::NotArray("a string"))
            }
            fn visit_bool<E>(self, _: bool) -> Result<JsonColumn, E> {
                Ok(JsonColumn::NotArray("true/false"))
            }
            fn visit_f64<E>(self, _: f64) -> Result<JsonColumn, E> {
                Ok(JsonColumn::NotArray("a single number"))
            }
            fn visit_i64<E>(self, _: i64) -> Result<JsonColumn, E> {
                Ok(JsonColumn::NotArray("a single number"))
            }
            fn visit_u64<E>(self, _: u64) -> Result<JsonColumn, E> {
                Ok(JsonColumn::NotArray("a single number"))
            }
            fn visit_unit<E>(self) -> Result<JsonColumn, E> {
                Ok(JsonColumn::NotArray("null"))
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for Cell {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Cell;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or null")
            }
            fn visit_f64<E>(self, v: f64) -> Result<Cell, E> {
                Ok(if v.is_finite() {
                    Cell::Number(v)
                } else {
                    Cell::Other("not a finite number".into())
                })
            }
            fn visit_i64<E>(self, v: i64) -> Result<Cell, E> {
                Ok(Cell::Number(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Cell, E> {
                Ok(Cell::Number(v as f64))
            }
            fn visit_unit<E>(self) -> Result<Cell, E> {
                Ok(Cell::Null)
            }
            fn visit_none<E>(self) -> Result<Cell, E> {
                Ok(Cell::Null)
            }
            fn visit_bool<E>(self, v: bool) -> Result<Cell, E> {
                Ok(Cell::Other(format!("{v} is not a number")))
            }
            fn visit_str<E>(self, v: &str) -> Result<Cell, E> {
                let hint = if v.trim().parse::<f64>().is_ok() {
                    " (write numbers without quotes)"
                } else {
                    ""
                };
                Ok(Cell::Other(format!(
                    "the string {} is not a number{hint}",
                    quote(v)
                )))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Cell, A::Error> {
                while seq.next_element::<IgnoredAny>()?.is_some() {}
                Ok(Cell::Other("an array is not a number".into()))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Cell, A::Error> {
                while map.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
                Ok(Cell::Other("an object is not a number".into()))
            }
        }
        d.deserialize_any(V)
    }
}

pub(crate) fn parse(
    bytes: &[u8],
    extra_metadata: &BTreeMap<String, String>,
    options: &IngestOptions,
) -> Result<Trial, IngestError> {
    let mut problems = Problems::default();
    let Some(upload) = read_upload(bytes, &mut problems) else {
        return Err(problems.into_error());
    };
    let fields = merge_metadata(upload.metadata, extra_metadata, &mut problems);
    let metadata = metadata::parse(&fields, &mut problems);
    let before = problems.len();

    let columns = upload.columns.0;
    let layout = Layout::new(columns.iter().map(|(n, _)| n.as_str()), None, &mut problems);
    let n = columns.iter().find_map(|(name, c)| match c {
        JsonColumn::Numbers { values, .. } if normalise(name) == "time_s" => Some(values.len()),
        _ => None,
    });
    let data = columns
        .into_iter()
        .enumerate()
        .map(|(i, (name, column))| match layout.needs(i) {
            true => column_values(&name, column, n, &mut problems),
            false => Vec::new(),
        })
        .collect();
    if problems.len() > before || !layout.is_complete() {
        return Err(problems.into_error());
    }
    match columns::assemble(&layout, data, &Rows::Json, metadata, options, &mut problems) {
        Some(t) => problems.finish(t),
        None => Err(problems.into_error()),
    }
}

/// The upload read as JSON, or `None` with the problem noted: too large, empty, not an
/// object, or not valid JSON.
fn read_upload(bytes: &[u8], problems: &mut Problems) -> Option<Upload> {
    if bytes.len() > MAX_UPLOAD_BYTES {
        problems.general(format!(
            "file too large: {} bytes, at most {MAX_UPLOAD_BYTES} ({} MiB); split the recording into trials",
            bytes.len(),
            MAX_UPLOAD_BYTES >> 20
        ));
        return None;
    }
    match bytes.iter().find(|b| !b.is_ascii_whitespace()) {
        None => {
            problems.general(
                "empty file: expected {\"metadata\": {…}, \"columns\": {\"time_s\": […], …}}",
            );
            return None;
        }
        Some(b'{') => {}
        Some(_) => {
            problems.general(
                "not a JSON upload: expected an object {\"metadata\": {…}, \"columns\": {…}} (a CSV file goes as text/csv)",
            );
            return None;
        }
    }
    match serde_json::from_slice(bytes) {
        Ok(u) => Some(u),
        Err(e) => {
            problems.general(format!("not a valid JSON upload: {e}"));
            None
        }
    }
}

/// A needed column's numbers, with a problem noted for each value that is not a number
/// and for a length other than `time_s`'s (`n`).
fn column_values(
    name: &str,
    column: JsonColumn,
    n: Option<usize>,
    problems: &mut Problems,
) -> Vec<f64> {
    let (values, bad, bad_count) = match column {
        JsonColumn::NotArray(what) => {
            problems.column(
                name,
                None,
                format!("must be an array of numbers (null for an empty cell), not {what}"),
            );
            return Vec::new();
        }
        JsonColumn::Numbers {
            values,
            bad,
            bad_count,
        } => (values, bad, bad_count),
    };
    for (index, what) in &bad {
        problems.column(name, None, format!("index {index}: {what}"));
    }
    if bad_count > bad.len() {
        problems.column(
            name,
            None,
            format!(
                "… and {} more values that are not numbers",
                bad_count - bad.len()
            ),
        );
    }
    if let Some(n) = n.filter(|&n| n != values.len()) {
        problems.column(
            name,
            None,
            format!(
                "has {} values but `time_s` has {n}: all columns must have one value per sample",
                values.len()
            ),
        );
    }
    values
}

/// The body's `metadata` as text values, then the query parameters over them (names
/// compared case-insensitively).
fn merge_metadata(
    body: Option<serde_json::Map<String, Value>>,
    query: &BTreeMap<String, String>,
    problems: &mut Problems,
) -> BTreeMap<String, String> {
    let mut fields = BTreeMap::new();
    for (key, value) in body.unwrap_or_default() {
        let text = match value {
            Value::Null => continue,
            Value::String(s) => s,
            Value::Number(n) => n.to_string(),
            // The HTTP layer's options (e.g. `marker_map`) may be objects.
            _ if metadata::PASSTHROUGH_FIELDS.contains(&normalise(&key).as_str()) => continue,
            Value::Bool(_) | Value::Array(_) | Value::Object(_) => {
                problems.field(&key, "must be text or a number");
                continue;
            }
        };
        fields.insert(normalise(&key), text);
    }
    for (key, value) in query {
        fields.insert(normalise(key), value.clone());
    }
    fields
}
