//! Properties (proptest): no bytes, mutation of a valid CSV or JSON upload, or metadata
//! makes a parser panic, and every problem says where it is.

use std::collections::BTreeMap;

use horseback::ingest::{
    parse_csv, parse_json, IngestError, IngestOptions, Trial, MAX_PROBLEMS, METADATA_FIELDS,
};
use proptest::prelude::*;

use super::Table;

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
