//! Helpers of this module's unit tests: a processed synthetic trial, a sine profile, and
//! reading an SVG back with a real XML parser.

use std::collections::BTreeMap;

use crate::ingest::{parse_csv, IngestOptions};
use crate::pipeline::{process, ProcessOptions, TrialResult};
use crate::synth::{generate, SynthParams};

/// A synthetic thoroughbred trial (with back sensors when `sensors`), processed.
pub(super) fn processed(sensors: bool) -> TrialResult {
    let mut p = SynthParams::new(3, "Thoroughbred", 535.0);
    p.sensors = sensors;
    let t = generate(&p).expect("valid synth parameters");
    let trial = parse_csv(
        t.to_csv().as_bytes(),
        &BTreeMap::new(),
        &IngestOptions::default(),
    )
    .expect("the synthetic CSV parses");
    process(&trial, &ProcessOptions::new(535.0)).expect("the synthetic trial processes")
}

/// Parse as XML (a real parser) and check the document is a standalone SVG.
pub(super) fn parse(svg: &str) -> roxmltree::Document<'_> {
    let doc = roxmltree::Document::parse(svg)
        .unwrap_or_else(|e| panic!("not well-formed XML: {e}\n{svg}"));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(
        root.tag_name().namespace(),
        Some("http://www.w3.org/2000/svg")
    );
    for attr in ["viewBox", "width", "height"] {
        assert!(root.attribute(attr).is_some(), "svg lacks {attr}");
    }
    doc
}

pub(super) fn texts(doc: &roxmltree::Document<'_>) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").to_string())
        .collect()
}

pub(super) fn group_texts(doc: &roxmltree::Document<'_>, class: &str) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.attribute("class") == Some(class))
        .flat_map(|g| {
            g.descendants()
                .filter(|n| n.has_tag_name("text"))
                .map(|n| n.text().unwrap_or("").to_string())
        })
        .collect()
}

/// A 101-point profile: 117.7 N with two cycles of ±25 N.
pub(super) fn profile() -> (Vec<f64>, Vec<f64>) {
    let x: Vec<f64> = (0..=100).map(f64::from).collect();
    let y: Vec<f64> = x
        .iter()
        .map(|p| 117.7 + 25.0 * (4.0 * std::f64::consts::PI * p / 100.0).sin())
        .collect();
    (x, y)
}

/// Every `<text>` with its font size (its own, else its group's, else the document's).
pub(super) fn sized_texts(doc: &roxmltree::Document<'_>) -> Vec<(String, f64, bool)> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| {
            let attr = |name: &str| n.ancestors().find_map(|a| a.attribute(name));
            let size = attr("font-size")
                .and_then(|v| v.parse().ok())
                .expect("a font size");
            let bold = attr("font-weight") == Some("bold");
            (n.text().unwrap_or("").to_string(), size, bold)
        })
        .collect()
}
