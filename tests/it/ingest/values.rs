//! Uploads refused for their values: text, NaN and infinity where a number belongs, rows
//! of the wrong length, decimal commas, too few samples, landmarks in the wrong unit; the
//! problems collected and capped, each naming column and line.

use horseback::ingest::MAX_PROBLEMS;

use super::{about, csv, err, ok, Table};

#[test]
fn a_non_numeric_value_names_column_and_line_and_quotes_the_text() {
    let mut t = Table::two_hooves(30);
    let long = "x".repeat(100);
    t.set("fore_grf_z_n", 3, "12a");
    t.set("hind_stifle_y_mm", 9, &long);
    let e = err(csv(&t.text()));
    let p = about(&e, "fore_grf_z_n");
    assert_eq!(p.line, Some(5));
    assert!(p.message.contains("\"12a\""), "{}", p.message);
    let p = about(&e, "hind_stifle_y_mm");
    assert_eq!(p.line, Some(11));
    assert!(
        p.message.len() < 100 && p.message.contains("…"),
        "{}",
        p.message
    );
}

#[test]
fn nan_and_infinity_are_not_finite_numbers() {
    let mut t = Table::two_hooves(30);
    t.set("fore_grf_z_n", 3, "NaN");
    t.set("fore_grf_y_n", 4, "-inf");
    t.set("hind_grf_y_n", 5, "1e400");
    let e = err(csv(&t.text()));
    for (c, line) in [
        ("fore_grf_z_n", 5),
        ("fore_grf_y_n", 6),
        ("hind_grf_y_n", 7),
    ] {
        let p = about(&e, c);
        assert_eq!(p.line, Some(line));
        assert!(p.message.contains("not a finite number"), "{}", p.message);
    }
}

#[test]
fn a_row_with_the_wrong_number_of_fields_names_the_line_and_counts() {
    let mut t = Table::single_platform(30);
    t.rows[4].push("7".into());
    t.rows[6].pop();
    let e = err(csv(&t.text()));
    let at6: Vec<_> = e.problems.iter().filter(|p| p.line == Some(6)).collect();
    assert!(
        at6[0].message.contains("4 fields, but the header has 3"),
        "{e}"
    );
    assert!(at6[0].message.contains("decimal comma"), "{e}");
    let at8: Vec<_> = e.problems.iter().filter(|p| p.line == Some(8)).collect();
    assert!(
        at8[0].message.contains("2 fields, but the header has 3"),
        "{e}"
    );
}

#[test]
fn a_decimal_comma_in_a_semicolon_file_gets_a_hint() {
    let mut t = Table::single_platform(30);
    t.set("grf_z_n", 2, "1,5");
    let e = err(csv(&t.text_with(";")));
    let p = about(&e, "grf_z_n");
    assert_eq!(p.line, Some(4));
    assert!(p.message.contains("decimal point"), "{}", p.message);
}

#[test]
fn many_problems_are_collected_and_capped() {
    let mut t = Table::single_platform(60);
    for i in 0..3 {
        t.set("grf_y_n", i * 5 + 1, "bad");
    }
    let e = err(csv(&t.text()));
    assert_eq!(e.problems.len(), 3, "{e}");
    for i in 0..60 {
        t.set("grf_z_n", i, "bad");
    }
    let e = err(csv(&t.text()));
    assert_eq!(e.problems.len(), MAX_PROBLEMS + 1, "{e}");
    assert!(e.problems[MAX_PROBLEMS].message.starts_with("…"), "{e}");
}

#[test]
fn fewer_than_twenty_samples_are_rejected() {
    let e = err(csv(&Table::single_platform(19).text()));
    assert!(
        e.problems[0]
            .message
            .contains("fewer samples than one stride"),
        "{e}"
    );
    ok(csv(&Table::single_platform(20).text()));
    let e = err(csv("time_s,grf_y_n,grf_z_n\n"));
    assert!(e.problems[0].message.contains("0 samples"), "{e}");
}

#[test]
fn a_landmark_declared_mm_that_looks_like_metres_is_rejected_with_the_suffix_to_use() {
    let mut t = Table::single_platform(30);
    t.add("fore_coffin_y_mm", |i| {
        format!("{}", 1.0 + 0.007 * i as f64)
    });
    t.add("fore_coffin_z_mm", |_| "0.04".into());
    let p = about(&err(csv(&t.text())), "fore_coffin_y_mm").clone();
    assert!(p.message.contains("`fore_coffin_y_m`"), "{}", p.message);
}

#[test]
fn another_marker_declared_mm_that_looks_like_metres_only_warns() {
    let mut t = Table::single_platform(30);
    t.add("ref_y_mm", |_| "1.0".into());
    t.add("ref_z_mm", |_| "0.5".into());
    let trial = ok(csv(&t.text()));
    assert!(
        trial.warnings.iter().any(|w| w.contains("`ref_y_m`")),
        "{:?}",
        trial.warnings
    );
}

#[test]
fn a_marker_declared_m_that_looks_like_millimetres_is_rejected_with_the_suffix_to_use() {
    let mut t = Table::single_platform(30);
    t.add("ref_y_m", |i| format!("{}", 1000 + 7 * i));
    t.add("ref_z_m", |_| "40".into());
    let p = about(&err(csv(&t.text())), "ref_y_m").clone();
    assert!(p.message.contains("`ref_y_mm`"), "{}", p.message);
}
