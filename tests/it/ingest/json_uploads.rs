//! JSON uploads: the same trial as its CSV, query parameters over the body's metadata,
//! columns of another length or type, JSON that is not an upload or too deeply nested.

use std::collections::BTreeMap;

use horseback::ingest::{parse_json, IngestOptions, Side};

use super::{about, csv, err, json, ok, Table};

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
