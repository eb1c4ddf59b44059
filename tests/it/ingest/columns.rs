//! Uploads refused for their columns: time (missing, not increasing, irregular, in
//! milliseconds), the GRF's forms, markers without their pair, duplicated columns, units,
//! back sensors and centres of pressure; each problem names the column.

use horseback::ingest::Grf;

use super::{about, csv, err, ok, Table, DT};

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

#[test]
fn a_time_step_one_and_a_half_percent_off_the_median_is_rejected() {
    let mut t = Table::single_platform(30);
    // Step 9→10 is 0.005075 s (+1.5 %), on line 12.
    t.set("time_s", 10, "0.050075");
    let p = about(&err(csv(&t.text())), "time_s").clone();
    assert_eq!(p.line, Some(12));
    assert!(p.message.contains("irregular"), "{}", p.message);
}
