//! Trial metadata from query parameters, form fields or a JSON `metadata` object
//! (docs/trial-format.md#metadata): names, defaults and the bounds each value must lie in.
//!
//! Policy for names that are not metadata: a key in [`PASSTHROUGH_FIELDS`] belongs to the
//! HTTP layer and is skipped here; any other unknown key is a problem naming it, suggesting
//! the nearest known field, and listing them all, because a typo such as `stride_time`
//! would otherwise be silently ignored. Empty values mean "not given" (a web form sends
//! every field, filled or not).

use std::collections::BTreeMap;

use crate::domain::dates;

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

/// Longest accepted free text: `notes`, and the short field `gait`.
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

    /// `[low, high]`.
    const fn closed(low: f64, high: f64) -> Bound {
        Bound {
            low,
            low_open: false,
            high,
        }
    }

    /// `(low, high]`.
    const fn open_below(low: f64, high: f64) -> Bound {
        Bound {
            low_open: true,
            ..Bound::closed(low, high)
        }
    }

    fn describe(&self) -> String {
        let open = if self.low_open { "(" } else { "[" };
        format!("{open}{}, {}]", self.low, self.high)
    }
}

const SPEED_M_S: Bound = Bound::closed(0.0, 10.0);
const LOAD_KG: Bound = Bound::open_below(0.0, 200.0);
const STRIDE_TIME_S: Bound = Bound::closed(0.3, 5.0);
const FILTER_CUTOFF_HZ: Bound = Bound::closed(0.0, 100.0);
/// A walking horse's hoof loads a few kN; a threshold above 10 kN would never see a stance.
const GRF_THRESHOLD_N: Bound = Bound::open_below(0.0, 10_000.0);
/// The default is 32/π ≈ 10.2; three orders of magnitude either way is a mistake.
const AREA_FACTOR: Bound = Bound::open_below(0.0, 1_000.0);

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
            "side" => match value.to_ascii_lowercase().parse::<Side>() {
                Ok(side) => m.side = side,
                Err(_) => problems.field(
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
            "recorded_at" => match normalise_recorded_at(value) {
                Ok(at) => m.recorded_at = Some(at),
                Err(message) => problems.field("recorded_at", message),
            },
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

/// The forms `recorded_at` accepts, as every rejection lists them.
pub const RECORDED_AT_FORMS: &str = "2026-12-16, 2026-12-16T09:30, 2026-12-16 09:30:00, \
    2026-12-16T09:30:00Z or with an offset (2026-12-16T09:30:00+01:00), \
    16.12.2026, 16/12/2026 (day first) or 2026/12/16, the last three optionally followed by a time (16.12.2026 09:30)";

/// The years a recording date may lie in: motion capture of horses is younger than 1900,
/// and a year past 2999 is a typing mistake.
const RECORDED_AT_YEARS: std::ops::RangeInclusive<i32> = 1900..=2999;

/// When a trial was recorded, normalised to one ISO 8601 form; `Err` is the message of
/// the `recorded_at` problem (the value quoted and the accepted forms listed).
///
/// Accepted, surrounding spaces ignored:
/// - a date: `2026-12-16`, `16.12.2026`, `16/12/2026` or `2026/12/16`. With slashes and
///   the year last, the **day comes first** (`03/04/2026` is 3 April); the US month-first
///   order is not accepted (`12/16/2026` is refused: there is no month 16). Day and month
///   may have one digit in the dotted and slashed forms, never in `2026-12-16`.
/// - a date and a time, separated by `T` or a space: `HH:MM`, `HH:MM:SS` or
///   `HH:MM:SS.fraction` (the fraction is dropped: a recording time to the second is
///   enough), optionally followed by `Z` or an offset `+01:00` / `-05:00`.
///
/// The result is a date `2026-12-16`, or a date-time to the second:
/// - **with `Z` or an offset**: converted to UTC and written with `Z`
///   (`2026-12-16T09:30+01:00` → `2026-12-16T08:30:00Z`);
/// - **without an offset**: the local time of the recording (the lab's clock) taken as
///   given and stored without an offset (`2026-12-16 09:30` → `2026-12-16T09:30:00`).
///   The server does not know the lab's time zone, so it does not guess one.
///
/// Refused: anything else (`yesterday`, `2026-12-16 morning`), dates that are not in the
/// calendar (`31/02/2026`, `2026-13-01`), times such as `24:00` or `09:60`, and years
/// outside 1900–2999.
pub fn normalise_recorded_at(value: &str) -> Result<String, String> {
    let value = value.trim();
    let unreadable = || {
        format!(
            "{} is not a date or date-time in a form this field understands; write it as one of: {RECORDED_AT_FORMS}",
            quote(value)
        )
    };
    let (date_part, time_part) = match value.find(['T', 't', ' ']) {
        Some(i) => (&value[..i], Some(value[i + 1..].trim_start())),
        None => (value, None),
    };
    let (year, month, day, day_first) = split_date(date_part).ok_or_else(unreadable)?;
    let date = calendar_date(year, month, day).map_err(|why| {
        let order = if day_first {
            " (this form is day first: day.month.year or day/month/year)"
        } else {
            ""
        };
        format!(
            "{} is not a date in the calendar: {why}{order}; write it as one of: {RECORDED_AT_FORMS}",
            quote(value)
        )
    })?;
    let Some(time_part) = time_part else {
        return Ok(format!("{year:04}-{month:02}-{day:02}"));
    };
    let (time, offset) = split_time(time_part).ok_or_else(unreadable)?;
    let at = time::PrimitiveDateTime::new(date, time);
    Ok(match offset {
        None => format!(
            "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}",
            time.hour(),
            time.minute(),
            time.second()
        ),
        Some(offset) => {
            // Years are bounded above, so the shift of at most a day stays representable.
            let utc = at.assume_offset(offset).to_offset(time::UtcOffset::UTC);
            format!(
                "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}Z",
                utc.year(),
                u8::from(utc.month()),
                utc.day(),
                utc.hour(),
                utc.minute(),
                utc.second()
            )
        }
    })
}

/// `(year, month, day, day_first)` of the accepted date forms, unchecked against the
/// calendar; `None` when the text has none of their shapes. `2026-12-16` and `16.12.2026`
/// are read as every bare day is ([`dates::day_parts`]); the slashed forms only here.
fn split_date(text: &str) -> Option<(i32, u8, u8, bool)> {
    if let Some((y, m, d, form)) = dates::day_parts(text) {
        return Some((y, m, d, form == dates::DayForm::Dotted));
    }
    let mut it = text.split('/');
    let [a, b, c] = [it.next()?, it.next()?, it.next()?];
    if it.next().is_some() {
        return None;
    }
    let (y, m, d, day_first) = if a.len() == 4 {
        (
            dates::digits(a, 4..=4)?,
            dates::digits(b, 1..=2)?,
            dates::digits(c, 1..=2)?,
            false,
        )
    } else {
        (
            dates::digits(c, 4..=4)?,
            dates::digits(b, 1..=2)?,
            dates::digits(a, 1..=2)?,
            true,
        )
    };
    // Month and day have at most two digits, so they fit in a u8.
    Some((i32::from(y), m as u8, d as u8, day_first))
}

/// The date, or why it is not one (in words): the years of [`RECORDED_AT_YEARS`], then
/// the calendar ([`dates::calendar_day`]).
fn calendar_date(year: i32, month: u8, day: u8) -> Result<time::Date, String> {
    if !RECORDED_AT_YEARS.contains(&year) {
        return Err(format!(
            "the year {year} is outside {}–{}",
            RECORDED_AT_YEARS.start(),
            RECORDED_AT_YEARS.end()
        ));
    }
    dates::calendar_day(year, month, day)
}

/// `HH:MM[:SS[.fraction]]` with an optional `Z` or `±HH:MM`; `None` when it is not that.
fn split_time(text: &str) -> Option<(time::Time, Option<time::UtcOffset>)> {
    let two = |s: &str| {
        (s.len() == 2 && s.bytes().all(|b| b.is_ascii_digit()))
            .then(|| s.parse::<u8>().ok())
            .flatten()
    };
    let (clock, offset) = if let Some(clock) = text.strip_suffix(['Z', 'z']) {
        (clock, Some(time::UtcOffset::UTC))
    } else if let Some(i) = text.find(['+', '-']) {
        let (sign, rest) = (&text[i..i + 1], &text[i + 1..]);
        let (h, m) = rest.split_once(':')?;
        let (h, m) = (two(h)?, two(m)?);
        if h > 23 || m > 59 {
            return None;
        }
        let sign = if sign == "-" { -1 } else { 1 };
        let offset = time::UtcOffset::from_hms(sign * h as i8, sign * m as i8, 0).ok()?;
        (&text[..i], Some(offset))
    } else {
        (text, None)
    };
    let (hms, fraction) = match clock.split_once('.') {
        Some((hms, f)) => (hms, Some(f)),
        None => (clock, None),
    };
    if let Some(f) = fraction {
        if f.is_empty() || !f.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
    }
    let mut fields = hms.split(':');
    let hour = two(fields.next()?)?;
    let minute = two(fields.next()?)?;
    let second = match fields.next() {
        Some(s) => two(s)?,
        None if fraction.is_none() => 0,
        None => return None,
    };
    if fields.next().is_some() {
        return None;
    }
    let time = time::Time::from_hms(hour, minute, second).ok()?;
    Some((time, offset))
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
mod tests;
