//! Trial uploads (docs/trial-format.md): every rule of `horseback::ingest` on small hand-built
//! CSV and JSON files, plus property tests that no input makes a parser panic and that
//! every problem says where it is.
//!
//! Expected numbers come from the files the tests write (e.g. 1234 mm is 1.234 m), never
//! from running the parser.

use std::collections::BTreeMap;
use std::path::PathBuf;

use horseback::ingest::{
    parse_csv, parse_json, Condition, Grf, IngestError, IngestOptions, Side, Trial, MAX_PROBLEMS,
    METADATA_FIELDS, SEGMENT_MARKERS,
};
use proptest::prelude::*;

const DT: f64 = 0.005;

/// A CSV under construction: a header and rows of cell text.
#[derive(Clone)]
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn new(n: usize) -> Table {
        let mut t = Table {
            header: Vec::new(),
            rows: vec![Vec::new(); n],
        };
        t.add("time_s", |i| format!("{}", i as f64 * DT));
        t
    }

    /// `n` samples at 200 Hz, two hooves' GRF (fore in stance on samples 5..15) and all
    /// eleven segment markers in mm, each moving 7 mm per sample along y.
    fn two_hooves(n: usize) -> Table {
        let mut t = Table::new(n);
        t.add("fore_grf_y_n", |i| {
            if (5..15).contains(&i) {
                "-20".into()
            } else {
                "0".into()
            }
        });
        t.add("fore_grf_z_n", |i| {
            if (5..15).contains(&i) {
                "500".into()
            } else {
                "0".into()
            }
        });
        t.add("hind_grf_y_n", |_| "0".into());
        t.add("hind_grf_z_n", |_| "0".into());
        for (k, m) in SEGMENT_MARKERS.iter().enumerate() {
            t.add(&format!("{m}_y_mm"), move |i| {
                format!("{}", 1000 + 100 * k + 7 * i)
            });
            t.add(&format!("{m}_z_mm"), move |i| format!("{}", 50 * k + i % 3));
        }
        t
    }

    fn single_platform(n: usize) -> Table {
        let mut t = Table::new(n);
        t.add("grf_y_n", |_| "1".into());
        t.add("grf_z_n", |i| format!("{}", 10 * i));
        t
    }

    fn add(&mut self, name: &str, f: impl Fn(usize) -> String) {
        self.header.push(name.to_string());
        for (i, row) in self.rows.iter_mut().enumerate() {
            row.push(f(i));
        }
    }

    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .expect("test names an existing column")
    }

    fn drop(&mut self, name: &str) {
        let c = self.col(name);
        self.header.remove(c);
        for row in &mut self.rows {
            row.remove(c);
        }
    }

    fn rename(&mut self, from: &str, to: &str) {
        let c = self.col(from);
        self.header[c] = to.to_string();
    }

    /// Set the cell of `column` at sample `i` (file line `i + 2`).
    fn set(&mut self, column: &str, i: usize, value: &str) {
        let c = self.col(column);
        self.rows[i][c] = value.to_string();
    }

    fn text_with(&self, sep: &str) -> String {
        let mut s = self.header.join(sep);
        s.push('\n');
        for row in &self.rows {
            s.push_str(&row.join(sep));
            s.push('\n');
        }
        s
    }

    fn text(&self) -> String {
        self.text_with(",")
    }

    /// The same trial as a JSON upload (empty cells become null).
    fn json(&self, metadata: &str) -> String {
        let cols: Vec<String> = self
            .header
            .iter()
            .enumerate()
            .map(|(c, h)| {
                let values: Vec<&str> = self
                    .rows
                    .iter()
                    .map(|r| {
                        if r[c].is_empty() {
                            "null"
                        } else {
                            r[c].as_str()
                        }
                    })
                    .collect();
                format!("\"{h}\": [{}]", values.join(","))
            })
            .collect();
        format!(
            "{{\"metadata\": {metadata}, \"columns\": {{{}}}}}",
            cols.join(",")
        )
    }
}

fn csv(text: &str) -> Result<Trial, IngestError> {
    parse_csv(text.as_bytes(), &BTreeMap::new(), &IngestOptions::default())
}

fn csv_with(text: &str, meta: &[(&str, &str)]) -> Result<Trial, IngestError> {
    let m = meta
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    parse_csv(text.as_bytes(), &m, &IngestOptions::default())
}

fn json(text: &str) -> Result<Trial, IngestError> {
    parse_json(text.as_bytes(), &BTreeMap::new(), &IngestOptions::default())
}

fn ok(r: Result<Trial, IngestError>) -> Trial {
    match r {
        Ok(t) => t,
        Err(e) => panic!("expected the upload to parse, got: {e}"),
    }
}

fn err(r: Result<Trial, IngestError>) -> IngestError {
    match r {
        Ok(_) => panic!("expected the upload to be rejected"),
        Err(e) => e,
    }
}

/// The problem about `column` (exactly one expected).
fn about<'a>(e: &'a IngestError, column: &str) -> &'a horseback::ingest::Problem {
    let found: Vec<_> = e
        .problems
        .iter()
        .filter(|p| p.column.as_deref() == Some(column))
        .collect();
    assert_eq!(
        found.len(),
        1,
        "one problem about `{column}` expected in: {e}"
    );
    found[0]
}

fn fixture(name: &str) -> Vec<u8> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/trials")
        .join(name);
    std::fs::read(&p).unwrap_or_else(|e| panic!("fixture {}: {e}", p.display()))
}

// ---- accepted uploads ----

#[test]
fn a_two_hoof_csv_gives_si_units_and_the_sample_rate() {
    let mut t = Table::two_hooves(40);
    t.add("fore_cop_y_mm", |i| format!("{}", 1500 + i));
    let trial = ok(csv(&t.text()));
    assert_eq!(trial.len(), 40);
    assert!((trial.sample_rate_hz - 200.0).abs() < 1e-9);
    // fore_coffin is k = 0: y = 1000 + 7 i mm, z = i % 3 mm.
    let coffin = &trial.markers["fore_coffin"];
    assert!((coffin[4].x - 1.028).abs() < 1e-12);
    assert!((coffin[4].y - 0.001).abs() < 1e-12);
    assert_eq!(trial.markers.len(), 11);
    match &trial.grf {
        Grf::TwoHooves {
            fore_z_n,
            fore_cop_y_m,
            ..
        } => {
            assert_eq!(fore_z_n[5], 500.0);
            assert!((fore_cop_y_m.as_ref().expect("given")[10] - 1.510).abs() < 1e-12);
        }
        other => panic!("expected two hooves, got {other:?}"),
    }
    assert!(trial.back_sensors_n.is_none());
    assert!(trial.warnings.is_empty(), "{:?}", trial.warnings);
}

#[test]
fn a_single_platform_csv_gives_a_single_platform_grf() {
    let trial = ok(csv(&Table::single_platform(30).text()));
    match trial.grf {
        Grf::SinglePlatform { z_n, cop_y_m, .. } => {
            assert_eq!(z_n[3], 30.0);
            assert!(cop_y_m.is_none());
        }
        other => panic!("expected a single platform, got {other:?}"),
    }
    assert!(trial.markers.is_empty());
}

#[test]
fn the_hand_made_semicolon_fixture_parses() {
    let trial = ok(parse_csv(
        &fixture("single_platform_semicolon.csv"),
        &BTreeMap::new(),
        &IngestOptions::default(),
    ));
    assert_eq!(trial.len(), 25);
    assert!((trial.sample_rate_hz - 100.0).abs() < 1e-9);
    // The file's first hoof marker row: 812.5 mm, 41 mm.
    assert!((trial.markers["fore_coffin"][0].x - 0.8125).abs() < 1e-12);
    assert!((trial.markers["fore_coffin"][0].y - 0.041).abs() < 1e-12);
    assert_eq!(trial.ignored_columns, vec!["event".to_string()]);
}

#[test]
fn column_names_are_case_insensitive_trimmed_and_may_follow_a_bom() {
    let mut t = Table::single_platform(30);
    t.rename("time_s", " Time_S ");
    t.rename("grf_z_n", "GRF_Z_N");
    let text = format!("\u{feff}{}", t.text());
    let trial = ok(csv(&text));
    assert_eq!(trial.len(), 30);
}

#[test]
fn semicolon_and_tab_separated_exports_are_read() {
    let t = Table::two_hooves(25);
    assert_eq!(ok(csv(&t.text_with(";"))).markers.len(), 11);
    assert_eq!(ok(csv(&t.text_with("\t"))).markers.len(), 11);
}

#[test]
fn unknown_columns_are_listed_as_ignored_and_may_hold_text() {
    let mut t = Table::single_platform(30);
    t.add("Event", |i| {
        if i == 3 {
            "hoof strike, fore".into()
        } else {
            String::new()
        }
    });
    t.add("fore_coffin_x_mm", |_| "abc".into());
    t.rows
        .iter_mut()
        .for_each(|r| r[3] = format!("\"{}\"", r[3]));
    let trial = ok(csv(&t.text()));
    assert_eq!(
        trial.ignored_columns,
        vec!["Event".to_string(), "fore_coffin_x_mm".to_string()]
    );
}

#[test]
fn markers_in_metres_are_accepted() {
    let mut t = Table::single_platform(30);
    t.add("fore_coffin_y_m", |i| format!("{}", 1.0 + 0.007 * i as f64));
    t.add("fore_coffin_z_m", |_| "0.04".into());
    let trial = ok(csv(&t.text()));
    assert!((trial.markers["fore_coffin"][10].x - 1.07).abs() < 1e-12);
}

#[test]
fn empty_grf_cells_mean_zero_force() {
    let mut t = Table::two_hooves(30);
    t.set("hind_grf_z_n", 7, "");
    t.set("hind_grf_y_n", 7, "  ");
    let trial = ok(csv(&t.text()));
    match trial.grf {
        Grf::TwoHooves {
            hind_z_n, hind_y_n, ..
        } => {
            assert_eq!(hind_z_n[7], 0.0);
            assert_eq!(hind_y_n[7], 0.0);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn other_markers_are_kept_under_their_name() {
    let mut t = Table::single_platform(30);
    t.add("LF_Hoof_y_mm", |i| format!("{}", 900 + 7 * i));
    t.add("LF_Hoof_z_mm", |_| "30".into());
    let trial = ok(csv(&t.text()));
    assert!(trial.markers.contains_key("lf_hoof"));
}

#[test]
fn a_marker_map_renames_an_upload_marker_onto_a_landmark() {
    let mut t = Table::single_platform(30);
    t.add("LF_Hoof_y_mm", |i| format!("{}", 900 + 7 * i));
    t.add("LF_Hoof_z_mm", |_| "30".into());
    let options = IngestOptions {
        marker_map: BTreeMap::from([("LF_hoof".to_string(), "fore_coffin".to_string())]),
    };
    let trial = ok(parse_csv(t.text().as_bytes(), &BTreeMap::new(), &options));
    assert!(!trial.markers.contains_key("lf_hoof"));
    assert!((trial.markers["fore_coffin"][0].x - 0.9).abs() < 1e-12);
}

#[test]
fn a_marker_map_onto_a_landmark_the_upload_already_has_is_rejected() {
    let mut t = Table::two_hooves(30);
    t.add("LF_Hoof_y_mm", |i| format!("{}", 900 + 7 * i));
    t.add("LF_Hoof_z_mm", |_| "30".into());
    let options = IngestOptions {
        marker_map: BTreeMap::from([("lf_hoof".to_string(), "fore_coffin".to_string())]),
    };
    let e = err(parse_csv(t.text().as_bytes(), &BTreeMap::new(), &options));
    assert_eq!(e.problems[0].field.as_deref(), Some("marker_map"));
}

#[test]
fn a_short_marker_gap_is_interpolated_with_a_warning_naming_marker_and_lines() {
    let mut t = Table::two_hooves(30);
    // Samples 10..=12 are lines 12-14; neighbours y = 1000 + 7·9 and 1000 + 7·13 mm.
    for i in 10..=12 {
        t.set("fore_fetlock_y_mm", i, "");
    }
    let trial = ok(csv(&t.text()));
    let y11 = trial.markers["fore_fetlock"][11].x;
    // k = 1: y = 1100 + 7 i mm, and the line between samples 9 and 13 passes 1177 at 11.
    assert!((y11 - 1.177).abs() < 1e-12, "{y11}");
    assert_eq!(trial.warnings.len(), 1);
    let w = &trial.warnings[0];
    assert!(
        w.contains("fore_fetlock") && w.contains("lines 12–14"),
        "{w}"
    );
}

#[test]
fn a_gap_of_eleven_samples_is_rejected_naming_column_and_lines() {
    let mut t = Table::two_hooves(40);
    for i in 10..=20 {
        t.set("hind_hip_z_mm", i, "");
    }
    let e = err(csv(&t.text()));
    let p = about(&e, "hind_hip_z_mm");
    assert_eq!(p.line, Some(12));
    assert!(p.message.contains("lines 12–22"), "{}", p.message);
}

#[test]
fn a_gap_at_the_start_or_end_is_rejected() {
    let mut t = Table::two_hooves(30);
    t.set("hind_hip_z_mm", 0, "");
    t.set("hind_tarsus_y_mm", 29, "");
    let e = err(csv(&t.text()));
    assert_eq!(about(&e, "hind_hip_z_mm").line, Some(2));
    assert_eq!(about(&e, "hind_tarsus_y_mm").line, Some(31));
}

#[test]
fn back_sensors_are_read_when_all_four_are_present() {
    let mut t = Table::two_hooves(30);
    for s in 1..=4 {
        t.add(&format!("back_s{s}_n"), move |i| format!("{}", s * 10 + i));
    }
    let trial = ok(csv(&t.text()));
    let back = trial.back_sensors_n.as_ref().expect("all four given");
    assert_eq!(back[2][5], 35.0);
    assert_eq!(trial.load_kg(), Some(12.0));
}

#[test]
fn metadata_fields_are_parsed_with_defaults_for_the_rest() {
    let t = Table::single_platform(30);
    let trial = ok(csv_with(
        &t.text(),
        &[
            ("side", "Right"),
            ("gait", "Trot"),
            ("condition", "loaded"),
            ("load_kg", "15"),
            ("notes", " calm "),
        ],
    ));
    let m = &trial.metadata;
    assert_eq!(m.side, Side::Right);
    assert_eq!(m.gait, "trot");
    assert_eq!(m.condition, Condition::Loaded);
    assert_eq!(m.load_kg, Some(15.0));
    assert_eq!(m.notes.as_deref(), Some("calm"));
    assert_eq!(m.filter_cutoff_hz, 6.0);
    assert_eq!(m.grf_threshold_n, 50.0);
}

#[test]
fn time_steps_within_one_percent_of_the_median_are_accepted() {
    let mut t = Table::single_platform(30);
    // Step 0.005 everywhere except 9→10 at 0.00504 (+0.8 %) and 10→11 at 0.00496.
    t.set("time_s", 10, "0.05004");
    let trial = ok(csv(&t.text()));
    assert!((trial.sample_rate_hz - 200.0).abs() < 1e-6);
}

// ---- rejected uploads: columns ----

#[test]
fn a_missing_time_column_is_named() {
    let mut t = Table::single_platform(30);
    t.rename("time_s", "time");
    let e = err(csv(&t.text()));
    let p = about(&e, "time_s");
    assert_eq!(p.line, Some(1));
    assert!(p.message.contains("found `time`"), "{}", p.message);
}

#[test]
fn time_that_does_not_increase_names_the_line() {
    let mut t = Table::single_platform(30);
    t.set("time_s", 8, "0.035"); // sample 7 is at 0.035 too
    let p = about(&err(csv(&t.text())), "time_s").clone();
    assert_eq!(p.line, Some(10));
    assert!(p.message.contains("does not increase"), "{}", p.message);
}

#[test]
fn an_irregular_time_step_names_the_first_offending_line() {
    let mut t = Table::single_platform(30);
    // Sample 12 dropped: times jump from 0.055 to 0.065 at sample 12 (line 14).
    for i in 12..30 {
        t.set("time_s", i, &format!("{}", (i + 1) as f64 * DT));
    }
    let p = about(&err(csv(&t.text())), "time_s").clone();
    assert_eq!(p.line, Some(14));
    assert!(p.message.contains("irregular"), "{}", p.message);
}

#[test]
fn time_in_milliseconds_is_rejected_with_a_hint() {
    let mut t = Table::single_platform(30);
    for i in 0..30 {
        t.set("time_s", i, &format!("{}", i * 5));
    }
    let p = about(&err(csv(&t.text())), "time_s").clone();
    assert!(p.message.contains("milliseconds"), "{}", p.message);
}

#[test]
fn both_grf_forms_at_once_are_rejected() {
    let mut t = Table::two_hooves(30);
    t.add("grf_y_n", |_| "0".into());
    t.add("grf_z_n", |_| "0".into());
    let e = err(csv(&t.text()));
    assert!(
        e.problems
            .iter()
            .any(|p| p.message.contains("both GRF forms")),
        "{e}"
    );
}

#[test]
fn an_incomplete_grf_form_names_the_missing_column() {
    let mut t = Table::two_hooves(30);
    t.drop("fore_grf_y_n");
    let e = err(csv(&t.text()));
    assert_eq!(about(&e, "fore_grf_y_n").line, Some(1));
    assert_eq!(e.problems.len(), 1, "{e}");

    let mut t = Table::single_platform(30);
    t.drop("grf_y_n");
    about(&err(csv(&t.text())), "grf_y_n");
}

#[test]
fn a_missing_grf_is_named() {
    let mut t = Table::single_platform(30);
    t.drop("grf_y_n");
    t.drop("grf_z_n");
    let e = err(csv(&t.text()));
    assert!(
        e.problems[0]
            .message
            .contains("ground reaction forces are missing"),
        "{e}"
    );
}

#[test]
fn a_marker_without_its_pair_names_the_missing_column() {
    let mut t = Table::two_hooves(30);
    t.drop("fore_carpus_z_mm");
    let e = err(csv(&t.text()));
    assert!(about(&e, "fore_carpus_z_mm").message.contains("y/z pairs"));
}

#[test]
fn a_duplicated_column_is_named() {
    let mut t = Table::single_platform(30);
    t.add("GRF_Z_N", |_| "0".into());
    let p = about(&err(csv(&t.text())), "GRF_Z_N").clone();
    assert!(p.message.contains("twice"), "{}", p.message);
}

#[test]
fn positions_in_centimetres_are_rejected_with_the_units_to_use() {
    let mut t = Table::single_platform(30);
    t.add("withers_y_cm", |_| "1".into());
    t.add("withers_z_cm", |_| "1".into());
    let e = err(csv(&t.text()));
    assert!(about(&e, "withers_y_cm").message.contains("`_mm`"));
}

#[test]
fn a_partial_set_of_back_sensors_names_the_missing_ones() {
    let mut t = Table::two_hooves(30);
    t.add("back_s1_n", |_| "1".into());
    t.add("back_s3_n", |_| "1".into());
    let e = err(csv(&t.text()));
    assert!(about(&e, "back_s2_n")
        .message
        .contains("`back_s2_n`, `back_s4_n`"));
    about(&e, "back_s4_n");
}

#[test]
fn an_empty_back_sensor_cell_is_rejected() {
    let mut t = Table::two_hooves(30);
    for s in 1..=4 {
        t.add(&format!("back_s{s}_n"), |_| "5".into());
    }
    t.set("back_s2_n", 6, "");
    assert_eq!(about(&err(csv(&t.text())), "back_s2_n").line, Some(8));
}

#[test]
fn an_empty_centre_of_pressure_in_stance_is_rejected_and_out_of_stance_held() {
    let mut t = Table::two_hooves(30);
    t.add("fore_cop_y_mm", |i| {
        if (5..15).contains(&i) {
            format!("{}", 1500 + i)
        } else {
            String::new()
        }
    });
    let trial = ok(csv(&t.text()));
    if let Grf::TwoHooves {
        fore_cop_y_m: Some(cop),
        ..
    } = &trial.grf
    {
        assert!((cop[0] - 1.505).abs() < 1e-12 && (cop[29] - 1.514).abs() < 1e-12);
    } else {
        panic!("centre of pressure expected");
    }
    t.set("fore_cop_y_mm", 9, "");
    assert_eq!(about(&err(csv(&t.text())), "fore_cop_y_mm").line, Some(11));
}

// ---- rejected uploads: values ----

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

// ---- rejected uploads: the file ----

#[test]
fn binary_input_is_not_a_csv_file_and_names_the_byte_offset() {
    let e = err(parse_csv(
        b"time_s,grf\x00\x01",
        &BTreeMap::new(),
        &IngestOptions::default(),
    ));
    assert!(e.problems[0].message.starts_with("not a CSV file"), "{e}");
    assert!(e.problems[0].message.contains("byte offset 10"), "{e}");
}

#[test]
fn non_utf8_input_names_the_byte_offset() {
    // Latin-1 "°" (0xB0) at offset 8.
    let e = err(parse_csv(
        b"time_s,t\xb0\n",
        &BTreeMap::new(),
        &IngestOptions::default(),
    ));
    assert!(e.problems[0].message.contains("byte offset 8"), "{e}");
    assert!(e.problems[0].message.contains("UTF-8"), "{e}");
}

#[test]
fn an_empty_file_and_a_headerless_file_are_rejected() {
    assert!(err(csv("")).problems[0].message.contains("empty file"));
    let e = err(csv("0,1,2\n0.005,1,2\n"));
    assert!(e.problems[0].message.contains("must be a header"), "{e}");
    assert_eq!(e.problems[0].line, Some(1));
}

#[test]
fn an_empty_row_inside_the_data_is_rejected_but_trailing_ones_are_skipped() {
    let t = Table::single_platform(30);
    let trailing = format!("{},,\n,,\n", t.text());
    assert_eq!(ok(csv(&trailing)).len(), 30);
    let mut inside = t.clone();
    inside.rows.insert(5, vec![String::new(); 3]);
    let e = err(csv(&inside.text()));
    assert!(
        e.problems
            .iter()
            .any(|p| p.line == Some(7) && p.message.contains("empty row")),
        "{e}"
    );
}

#[test]
fn too_many_columns_are_rejected() {
    let header: Vec<String> = (0..201).map(|i| format!("c{i}")).collect();
    let e = err(csv(&header.join(",")));
    assert!(e.problems[0].message.contains("at most 200"), "{e}");
}

// ---- metadata ----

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

// ---- JSON ----

#[test]
fn a_json_upload_gives_the_same_trial_as_its_csv() {
    let mut t = Table::two_hooves(30);
    t.set("hind_grf_z_n", 3, "");
    t.set("fore_elbow_y_mm", 9, "");
    let from_csv = ok(csv(&t.text()));
    let from_json = ok(json(&t.json("{}")));
    assert_eq!(from_csv.time_s, from_json.time_s);
    assert_eq!(from_csv.grf, from_json.grf);
    assert_eq!(from_csv.markers, from_json.markers);
    assert!(
        from_json.warnings[0].contains("index 9"),
        "{:?}",
        from_json.warnings
    );
}

#[test]
fn json_query_parameters_override_the_body_metadata() {
    let t = Table::single_platform(30);
    let body = t.json(r#"{"side": "right", "load_kg": 20, "speed_m_s": 1.5, "notes": null}"#);
    let query = BTreeMap::from([("side".to_string(), "left".to_string())]);
    let trial = ok(parse_json(
        body.as_bytes(),
        &query,
        &IngestOptions::default(),
    ));
    assert_eq!(trial.metadata.side, Side::Left);
    assert_eq!(trial.metadata.load_kg, Some(20.0));
    assert_eq!(trial.metadata.speed_m_s, Some(1.5));
}

#[test]
fn a_json_column_of_another_length_is_named_with_both_lengths() {
    let mut t = Table::single_platform(30);
    t.rows[29].pop();
    t.header.pop();
    let mut body = t.json("{}");
    // Add grf_z_n with 29 values by hand.
    let vals: Vec<String> = (0..29).map(|i| i.to_string()).collect();
    body = body.replacen(
        "\"columns\": {",
        &format!("\"columns\": {{\"grf_z_n\": [{}],", vals.join(",")),
        1,
    );
    let e = err(json(&body));
    assert!(
        about(&e, "grf_z_n")
            .message
            .contains("has 29 values but `time_s` has 30"),
        "{e}"
    );
}

#[test]
fn a_wrong_json_type_names_the_column_and_index() {
    let mut t = Table::single_platform(30);
    t.set("grf_z_n", 17, "\"12\"");
    t.set("grf_y_n", 3, "true");
    let e = err(json(&t.json("{}")));
    let p = about(&e, "grf_z_n");
    assert_eq!(p.line, None);
    assert!(
        p.message.contains("index 17") && p.message.contains("without quotes"),
        "{}",
        p.message
    );
    assert!(about(&e, "grf_y_n").message.contains("index 3"));
    let e = err(json(r#"{"columns": {"time_s": "0,1,2"}}"#));
    assert!(about(&e, "time_s").message.contains("not a string"), "{e}");
}

#[test]
fn json_that_is_not_an_upload_is_rejected_with_a_reason() {
    for (body, expect) in [
        ("", "empty file"),
        ("[1,2]", "not a JSON upload"),
        ("{\"columns\": ", "not a valid JSON upload"),
        ("{\"colums\": {}}", "unknown field"),
        ("{\"metadata\": {}}", "missing field `columns`"),
        (
            "{\"columns\": {\"time_s\": [1e999]}}",
            "not a valid JSON upload",
        ),
    ] {
        let e = err(json(body));
        assert!(e.problems[0].message.contains(expect), "{body}: {e}");
    }
}

#[test]
fn deeply_nested_json_is_rejected_without_crashing() {
    let depth = 100_000;
    // In a column, nested arrays are skipped without recursion and named as the bad value.
    let body = format!(
        "{{\"columns\": {{\"time_s\": [{}{}]}}}}",
        "[".repeat(depth),
        "]".repeat(depth)
    );
    let e = err(json(&body));
    assert!(
        about(&e, "time_s")
            .message
            .contains("index 0: an array is not a number"),
        "{e}"
    );
    // In the metadata, serde_json's recursion limit stops it.
    let body = format!(
        "{{\"metadata\": {}1{}}}",
        "{\"a\":".repeat(depth),
        "}".repeat(depth)
    );
    let e = err(json(&body));
    assert!(e.problems[0].message.contains("recursion limit"), "{e}");
}

#[test]
fn json_metadata_of_the_wrong_type_names_the_field() {
    let t = Table::single_platform(30);
    let e = err(json(&t.json(r#"{"side": ["left"]}"#)));
    assert_eq!(e.problems[0].field.as_deref(), Some("side"));
}

// ---- properties ----

/// File-level problems that have no column, field or line to name.
fn locates_itself(p: &horseback::ingest::Problem) -> bool {
    p.field.is_some()
        || p.column.is_some()
        || p.line.is_some()
        || [
            "not a CSV file",
            "not a JSON upload",
            "not a valid JSON upload",
            "empty file",
            "file too large",
            "fewer samples than one stride",
            "…",
        ]
        .iter()
        .any(|s| p.message.starts_with(s))
}

fn check_result(r: Result<Trial, IngestError>) -> Result<(), TestCaseError> {
    match r {
        Ok(t) => {
            prop_assert!(t.len() >= 20);
            prop_assert!(t.sample_rate_hz.is_finite() && t.sample_rate_hz > 0.0);
            for m in t.markers.values() {
                prop_assert_eq!(m.len(), t.len());
                prop_assert!(m.iter().all(|p| p.x.is_finite() && p.y.is_finite()));
            }
        }
        Err(e) => {
            prop_assert!(!e.problems.is_empty());
            prop_assert!(e.problems.len() <= MAX_PROBLEMS + 1);
            for p in &e.problems {
                prop_assert!(locates_itself(p), "problem without a locator: {:?}", p);
            }
        }
    }
    Ok(())
}

/// Byte edits of a valid upload: replace, insert or delete at positions.
fn mutate(mut bytes: Vec<u8>, edits: &[(usize, u8, u8)]) -> Vec<u8> {
    const ALPHABET: &[u8] = b",;\t\n\r\" .-+e0123456789abcnNI[]{}:\x00\xff";
    for &(pos, kind, b) in edits {
        if bytes.is_empty() {
            break;
        }
        let pos = pos % bytes.len();
        let byte = ALPHABET[b as usize % ALPHABET.len()];
        match kind % 3 {
            0 => bytes[pos] = byte,
            1 => bytes.insert(pos, byte),
            _ => {
                bytes.remove(pos);
            }
        }
    }
    bytes
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_bytes_never_panic_either_parser(bytes in proptest::collection::vec(any::<u8>(), 0..2000)) {
        check_result(parse_csv(&bytes, &BTreeMap::new(), &IngestOptions::default()))?;
        check_result(parse_json(&bytes, &BTreeMap::new(), &IngestOptions::default()))?;
    }

    #[test]
    fn mutated_valid_csv_never_panics_and_every_problem_is_located(
        edits in proptest::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 1..8),
        sep in prop_oneof![Just(","), Just(";"), Just("\t")],
    ) {
        let mut t = Table::two_hooves(24);
        t.add("fore_cop_y_mm", |i| if (5..15).contains(&i) { format!("{}", 1500 + i) } else { String::new() });
        for s in 1..=4 { t.add(&format!("back_s{s}_n"), |_| "5".into()); }
        let bytes = mutate(t.text_with(sep).into_bytes(), &edits);
        check_result(parse_csv(&bytes, &BTreeMap::new(), &IngestOptions::default()))?;
    }

    #[test]
    fn mutated_valid_json_never_panics_and_every_problem_is_located(
        edits in proptest::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 1..8),
    ) {
        let t = Table::two_hooves(24);
        let bytes = mutate(t.json(r#"{"side": "left", "load_kg": 12}"#).into_bytes(), &edits);
        check_result(parse_json(&bytes, &BTreeMap::new(), &IngestOptions::default()))?;
    }

    #[test]
    fn arbitrary_metadata_never_panics_and_problems_name_the_field(
        key in prop_oneof![proptest::sample::select(METADATA_FIELDS.to_vec()).prop_map(String::from), "[a-z_]{0,12}"],
        value in ".{0,20}",
    ) {
        let meta = BTreeMap::from([(key, value)]);
        let r = parse_csv(Table::single_platform(30).text().as_bytes(), &meta, &IngestOptions::default());
        if let Err(e) = &r {
            prop_assert!(e.problems.iter().all(|p| p.field.is_some()), "{}", e);
        }
        check_result(r)?;
    }
}

/// Timing, not a pass/fail check (run with
/// `cargo test --release --test it parse_speed -- --ignored --nocapture`).
#[test]
#[ignore]
fn parse_speed_of_2000_rows_by_40_columns() {
    let mut t = Table::two_hooves(2000);
    for k in 0..6 {
        t.add(&format!("extra{k}_y_mm"), move |i| {
            format!("{:.3}", 500.0 + k as f64 + 1.37 * i as f64)
        });
        t.add(&format!("extra{k}_z_mm"), move |i| {
            format!("{:.3}", 800.0 - k as f64 + 0.11 * i as f64)
        });
    }
    t.add("note", |_| "x".into());
    assert_eq!(t.header.len(), 5 + 22 + 12 + 1);
    let text = t.text();
    let mut j = t.clone();
    j.drop("note");
    let body = j.json("{}");
    let reps = 200;
    for (name, f) in [
        (
            "csv",
            Box::new(|| csv(&text).map(|_| ())) as Box<dyn Fn() -> Result<(), IngestError>>,
        ),
        ("json", Box::new(|| json(&body).map(|_| ()))),
    ] {
        f().expect("a valid upload");
        let start = std::time::Instant::now();
        for _ in 0..reps {
            let _ = f();
        }
        let per = start.elapsed() / reps;
        println!(
            "{name}: {per:?} per parse of {} bytes",
            if name == "csv" {
                text.len()
            } else {
                body.len()
            }
        );
    }
}

#[test]
fn a_time_step_one_and_a_half_percent_off_the_median_is_rejected() {
    let mut t = Table::single_platform(30);
    // Step 9→10 is 0.005075 s (+1.5 %), on line 12.
    t.set("time_s", 10, "0.050075");
    let p = about(&err(csv(&t.text())), "time_s").clone();
    assert_eq!(p.line, Some(12));
    assert!(p.message.contains("irregular"), "{}", p.message);
}

#[test]
fn comment_lines_before_the_header_are_skipped_and_lines_still_count_from_the_file() {
    // A valid trial behind two comment lines; then a bad value, whose line must be the
    // file's line (comments included).
    let t = horseback::synth::generate(&{
        let mut p = horseback::synth::SynthParams::new(1, "Thoroughbred", 500.0);
        p.sensors = false;
        p
    })
    .unwrap();
    let csv = t.to_csv();
    assert!(csv.starts_with("# SYNTHETIC"));
    let trial =
        horseback::ingest::parse_csv(csv.as_bytes(), &Default::default(), &Default::default())
            .unwrap();
    assert_eq!(trial.len(), t.columns[0].1.len());
    // Break the value on file line 10 (2 comments + header + 7 rows).
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    let mut fields: Vec<&str> = lines[9].split(',').collect();
    fields[1] = "oops";
    lines[9] = fields.join(",");
    let broken = lines.join("\n");
    let err =
        horseback::ingest::parse_csv(broken.as_bytes(), &Default::default(), &Default::default())
            .unwrap_err();
    assert!(err.problems.iter().any(|p| p.line == Some(10)), "{err}");
}
