//! The upload's metadata: values out of bounds name the field and range, unknown fields
//! are named with the known ones, a filter cutoff at or above Nyquist is refused, and
//! metadata and data problems are reported together.

use horseback::ingest::METADATA_FIELDS;

use super::{csv_with, err, ok, Table};

#[test]
fn metadata_out_of_bounds_names_the_field_and_range() {
    let t = Table::single_platform(30).text();
    let cases = [
        ("load_kg", "0", "(0, 200]"),
        ("load_kg", "250", "(0, 200]"),
        ("stride_time_s", "0.2", "[0.3, 5]"),
        ("speed_m_s", "-1", "[0, 10]"),
        ("filter_cutoff_hz", "101", "[0, 100]"),
        ("grf_threshold_n", "0", "(0,"),
        ("area_factor", "-3", "(0,"),
        ("side", "up", "`left` or `right`"),
        ("condition", "ridden", "`surcingle`"),
        ("speed_m_s", "fast", "not a number"),
        ("speed_m_s", "inf", "not a finite number"),
    ];
    for (field, value, expect) in cases {
        let e = err(csv_with(&t, &[(field, value)]));
        assert_eq!(e.problems.len(), 1, "{field}={value}: {e}");
        assert_eq!(e.problems[0].field.as_deref(), Some(field));
        assert!(
            e.problems[0].message.contains(expect),
            "{field}={value}: {e}"
        );
    }
}

#[test]
fn an_unknown_metadata_field_is_named_with_the_known_ones() {
    let e = err(csv_with(
        &Table::single_platform(30).text(),
        &[("stride_time", "1.1")],
    ));
    let p = &e.problems[0];
    assert_eq!(p.field.as_deref(), Some("stride_time"));
    for known in METADATA_FIELDS {
        assert!(p.message.contains(known), "{}", p.message);
    }
}

#[test]
fn a_filter_cutoff_at_or_above_nyquist_is_rejected() {
    // 200 Hz sampling: 100 Hz is Nyquist.
    let e = err(csv_with(
        &Table::single_platform(30).text(),
        &[("filter_cutoff_hz", "100")],
    ));
    assert_eq!(e.problems[0].field.as_deref(), Some("filter_cutoff_hz"));
    ok(csv_with(
        &Table::single_platform(30).text(),
        &[("filter_cutoff_hz", "0")],
    ));
}

#[test]
fn metadata_and_data_problems_are_reported_together() {
    let mut t = Table::single_platform(30);
    t.set("grf_z_n", 4, "x");
    let e = err(csv_with(&t.text(), &[("side", "top")]));
    assert_eq!(e.problems.len(), 2, "{e}");
}
