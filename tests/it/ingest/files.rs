//! Files that are not a CSV upload: binary or non-UTF-8 input (with the byte offset), an
//! empty or headerless file, an empty row inside the data, too many columns.

use std::collections::BTreeMap;

use horseback::ingest::{parse_csv, IngestOptions};

use super::{csv, err, ok, Table};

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
