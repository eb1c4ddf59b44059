//! Fuzz target: `horseback::ingest::parse_json` on arbitrary bytes. It must answer `Ok`
//! or a named `IngestError`, never panic (deep nesting, huge numbers, odd shapes).
#![no_main]

use std::collections::BTreeMap;

use horseback::ingest::{parse_json, IngestOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let none = BTreeMap::new();
    if let Err(e) = parse_json(data, &none, &IngestOptions::default()) {
        assert!(!e.problems.is_empty(), "a rejection names at least one problem");
    }
});
