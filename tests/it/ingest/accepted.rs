//! Uploads that are accepted: the two GRF forms in SI units, separators, column names,
//! unknown and other markers, marker maps and short gaps, back sensors, metadata with
//! defaults, steady time steps, comment lines before the header; and the timing of a
//! large parse (ignored: run it by name).

use std::collections::BTreeMap;

use horseback::ingest::{parse_csv, Condition, Grf, IngestError, IngestOptions, Side};

use super::{about, csv, csv_with, err, fixture, json, ok, Table};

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
