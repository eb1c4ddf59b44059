//! Trial uploads (docs/trial-format.md): every rule of `horseback::ingest` on small hand-built
//! CSV and JSON files, plus property tests that no input makes a parser panic and that
//! every problem says where it is. The CSV builder and the parse helpers here serve the
//! files of this folder.
//!
//! Expected numbers come from the files the tests write (e.g. 1234 mm is 1.234 m), never
//! from running the parser.

mod accepted;
mod columns;
mod files;
mod json_uploads;
mod metadata;
mod properties;
mod values;

use std::collections::BTreeMap;
use std::path::PathBuf;

use horseback::ingest::{
    parse_csv, parse_json, IngestError, IngestOptions, Trial, SEGMENT_MARKERS,
};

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
