//! The CSV and JSON parsers answer `Ok` or a named error, never a panic: on a cell of many
//! digits, on arbitrary bytes and on mutations of a valid trial (proptest).

use std::collections::BTreeMap;

use horseback::ingest::{parse_csv, parse_json, IngestOptions};
use proptest::prelude::*;
use serde_json::{json, Value};

#[test]
fn a_cell_of_many_digits_is_a_number_not_a_panic() {
    // Found by the hostile corpus: a cell of more than 19 digits overflowed the fast
    // decimal path's u64 (a panic with overflow checks, so a 500 in debug builds).
    let mut csv = String::from("time_s,fore_grf_y_n,fore_grf_z_n,hind_grf_y_n,hind_grf_z_n\n");
    for i in 0..40 {
        csv.push_str(&format!("{}.{i:02},0,0,0,0\n", "1".repeat(25)));
    }
    let r = parse_csv(csv.as_bytes(), &BTreeMap::new(), &IngestOptions::default());
    let e = r.expect_err("a time step lost to rounding is not uniform");
    assert!(
        e.problems
            .iter()
            .any(|p| p.column.as_deref() == Some("time_s")),
        "{e}"
    );
}

fn assert_named(r: Result<horseback::ingest::Trial, horseback::ingest::IngestError>) {
    if let Err(e) = r {
        assert!(!e.problems.is_empty(), "a rejection names its problem");
        assert!(
            e.problems.iter().all(|p| !p.message.trim().is_empty()),
            "every problem has a message: {e:?}"
        );
    }
}

/// A small valid trial (60 samples at 100 Hz) to mutate.
fn small_valid() -> String {
    let mut s = String::from("time_s,fore_grf_y_n,fore_grf_z_n,hind_grf_y_n,hind_grf_z_n,fore_coffin_y_mm,fore_coffin_z_mm\n");
    for i in 0..60 {
        let f = if i < 30 {
            900.0 * (std::f64::consts::PI * i as f64 / 30.0).sin()
        } else {
            0.0
        };
        let hz = if i >= 30 {
            800.0 * (std::f64::consts::PI * (i - 30) as f64 / 30.0).sin()
        } else {
            0.0
        };
        s.push_str(&format!(
            "{:.2},{:.2},{f:.2},{:.2},{hz:.2},{:.1},{:.1}\n",
            i as f64 / 100.0,
            0.1 * f,
            -0.1 * hz,
            100.0 + 3.0 * i as f64,
            20.0 + 10.0 * (i as f64 / 5.0).sin()
        ));
    }
    s
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn the_parsers_answer_ok_or_a_named_error_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        let none = BTreeMap::new();
        assert_named(parse_csv(&bytes, &none, &IngestOptions::default()));
        assert_named(parse_json(&bytes, &none, &IngestOptions::default()));
    }

    #[test]
    fn the_csv_parser_answers_ok_or_a_named_error_on_a_mutated_valid_trial(
        edits in proptest::collection::vec((any::<proptest::sample::Index>(), prop_oneof![
            Just(b','), Just(b'\n'), Just(b'\r'), Just(b'"'), Just(b'-'), Just(b'.'), Just(b'e'),
            Just(b'9'), Just(b'0'), Just(b';'), Just(b'\t'), Just(b'#'), Just(b' '), any::<u8>()
        ], 0..3u8), 1..12)
    ) {
        let mut bytes = small_valid().into_bytes();
        for (at, byte, op) in edits {
            if bytes.is_empty() { break; }
            let i = at.index(bytes.len());
            match op {
                0 => bytes[i] = byte,
                1 => bytes.insert(i, byte),
                _ => { bytes.remove(i); }
            }
        }
        let none = BTreeMap::new();
        assert_named(parse_csv(&bytes, &none, &IngestOptions::default()));
    }

    #[test]
    fn the_json_parser_answers_ok_or_a_named_error_on_a_mutated_valid_trial(
        edits in proptest::collection::vec((any::<proptest::sample::Index>(), prop_oneof![
            Just(b'{'), Just(b'}'), Just(b'['), Just(b']'), Just(b','), Just(b':'), Just(b'"'),
            Just(b'-'), Just(b'e'), Just(b'9'), Just(b'n'), any::<u8>()
        ], 0..3u8), 1..8)
    ) {
        let csv = small_valid();
        let mut lines = csv.lines();
        let names: Vec<&str> = lines.next().expect("header").split(',').collect();
        let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|c| c.parse().expect("number")).collect()).collect();
        let columns: serde_json::Map<String, Value> = names.iter().enumerate()
            .map(|(k, n)| (n.to_string(), json!(rows.iter().map(|r| r[k]).collect::<Vec<_>>())))
            .collect();
        let mut bytes = json!({"metadata": {"side": "left"}, "columns": columns}).to_string().into_bytes();
        for (at, byte, op) in edits {
            if bytes.is_empty() { break; }
            let i = at.index(bytes.len());
            match op {
                0 => bytes[i] = byte,
                1 => bytes.insert(i, byte),
                _ => { bytes.remove(i); }
            }
        }
        let none = BTreeMap::new();
        assert_named(parse_json(&bytes, &none, &IngestOptions::default()));
    }
}
