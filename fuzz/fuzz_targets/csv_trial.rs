//! Fuzz target: `horseback::ingest::parse_csv` on arbitrary bytes, with and without
//! metadata fields. It must answer `Ok` or a named `IngestError`, never panic.
#![no_main]

use std::collections::BTreeMap;

use horseback::ingest::{parse_csv, IngestOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let none = BTreeMap::new();
    check(parse_csv(data, &none, &IngestOptions::default()));
    // The first line, when it looks like `k=v&k=v`, becomes metadata fields (so the
    // fuzzer reaches the metadata validation too).
    if let Some(nl) = data.iter().position(|&b| b == b'\n') {
        let (head, rest) = data.split_at(nl);
        if let Ok(head) = std::str::from_utf8(head) {
            let fields: BTreeMap<String, String> = head
                .split('&')
                .filter_map(|kv| kv.split_once('='))
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect();
            if !fields.is_empty() {
                check(parse_csv(&rest[1..], &fields, &IngestOptions::default()));
            }
        }
    }
});

fn check(r: Result<horseback::ingest::Trial, horseback::ingest::IngestError>) {
    if let Err(e) = r {
        assert!(!e.problems.is_empty(), "a rejection names at least one problem");
    }
}
