//! The metadata fields read: a misspelt name, the bounds, empty values and the recording's
//! date and time.

use super::*;

fn parse_one(key: &str, value: &str) -> (Metadata, Vec<crate::problem::Problem>) {
    let mut p = Problems::default();
    let map = BTreeMap::from([(key.to_string(), value.to_string())]);
    let m = parse(&map, &mut p);
    let problems = p.finish(()).err().map(|e| e.problems).unwrap_or_default();
    (m, problems)
}

/// `problems` is one problem, of `field`, whose message says `part`.
fn assert_one_problem(problems: &[crate::problem::Problem], field: &str, part: &str) {
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert_eq!(problems[0].field.as_deref(), Some(field));
    assert!(
        problems[0].message.contains(part),
        "{}",
        problems[0].message
    );
}

#[test]
fn a_typo_in_a_field_name_suggests_the_known_field() {
    let (_, problems) = parse_one("stride_time", "1.2");
    assert_one_problem(&problems, "stride_time", "did you mean `stride_time_s`");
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
fn recorded_at_accepts_each_documented_form_and_normalises_it() {
    for (given, stored) in [
        ("2026-12-16", "2026-12-16"),
        ("2026-12-16T09:30", "2026-12-16T09:30:00"),
        ("2026-12-16 09:30:00", "2026-12-16T09:30:00"),
        ("2026-12-16T09:30:00Z", "2026-12-16T09:30:00Z"),
        ("2026-12-16t09:30:00z", "2026-12-16T09:30:00Z"),
        // An offset is taken off: 09:30 at +01:00 is 08:30 UTC.
        ("2026-12-16T09:30:00+01:00", "2026-12-16T08:30:00Z"),
        // ... and may move the date: 00:30 at +01:00 is 23:30 UTC the day before.
        ("2026-12-16T00:30:00+01:00", "2026-12-15T23:30:00Z"),
        // 20:15:30 at -05:00 is 01:15:30 UTC the next day; the fraction is dropped.
        ("2026-12-16T20:15:30.250-05:00", "2026-12-17T01:15:30Z"),
        ("2026-12-16T09:30+05:30", "2026-12-16T04:00:00Z"),
        ("16.12.2026", "2026-12-16"),
        ("6.1.2026", "2026-01-06"),
        ("16/12/2026", "2026-12-16"),
        // Day first: 3 April, not 4 March.
        ("03/04/2026", "2026-04-03"),
        ("2026/12/16", "2026-12-16"),
        ("16.12.2026 09:30", "2026-12-16T09:30:00"),
        ("2028-02-29", "2028-02-29"),
        ("  2026-12-16  ", "2026-12-16"),
    ] {
        assert_eq!(
            normalise_recorded_at(given).as_deref(),
            Ok(stored),
            "{given:?}"
        );
    }
}

#[test]
fn recorded_at_refuses_what_is_not_a_calendar_date_or_time() {
    for (given, why) in [
        ("31/02/2026", "February 2026 has no day 31 (it has 28 days)"),
        ("2026-02-29", "February 2026 has no day 29"),
        ("2026-13-01", "there is no month 13"),
        // US month-first order: the message says the form is day first.
        ("12/16/2026", "day first"),
        ("1850-01-01", "the year 1850 is outside 1900–2999"),
        ("yesterday", "not a date or date-time"),
        ("2026-12-16 morning", "not a date or date-time"),
        ("2026-1-5", "not a date or date-time"),
        ("16-12-2026", "not a date or date-time"),
        ("2026-12-16T24:00", "not a date or date-time"),
        ("2026-12-16T09:60", "not a date or date-time"),
        ("2026-12-16T09:30:00+25:00", "not a date or date-time"),
        ("2026-12-16T09:30.5", "not a date or date-time"),
        ("2026-12-16T", "not a date or date-time"),
        ("20261216", "not a date or date-time"),
    ] {
        let message = normalise_recorded_at(given).expect_err(given);
        assert!(message.contains(why), "{given:?}: {message}");
        assert!(
            message.contains(given.trim()),
            "{given:?} quoted: {message}"
        );
        assert!(
            message.contains(RECORDED_AT_FORMS),
            "{given:?} lists the forms"
        );
    }
}

#[test]
fn recorded_at_is_stored_normalised_and_a_bad_one_names_the_field() {
    let (m, problems) = parse_one("recorded_at", "16.12.2026 09:30");
    assert!(problems.is_empty(), "{problems:?}");
    assert_eq!(m.recorded_at.as_deref(), Some("2026-12-16T09:30:00"));
    let (m, problems) = parse_one("Recorded_At", "yesterday");
    assert_eq!(m.recorded_at, None);
    assert_one_problem(&problems, "recorded_at", "\"yesterday\"");
    assert!(problems[0].message.contains("16/12/2026 (day first)"));
}

#[test]
fn marker_map_is_left_to_the_http_layer() {
    assert!(parse_one("marker_map", "{}").1.is_empty());
}
