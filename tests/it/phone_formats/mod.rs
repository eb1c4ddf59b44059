//! The apps' newer export layouts (docs/trial-format.md#phone-recordings) through the API,
//! the CLI and the web form, a file each: phyphox's experiments built from sensors (loose
//! and zipped, with their gyroscope), Sensor Logger's uncalibrated accelerometer, Xsens MT
//! Manager's text export, the exports with gravity removed refused in words, and a zip whose
//! files together unpack past the bound of one upload. Generated recordings carry a known
//! truth (horseback::synth::imu); the fixtures under tests/fixtures/imu_formats/ are a real
//! MT Manager export and samples written by hand from the apps' export code, each with its
//! SOURCE.md. The fixture readers here serve the three files.

mod api;
mod cli;
mod web;

use std::path::{Path, PathBuf};

use horseback::synth::imu::{zip_of, ImuTruth};
use serde_json::Value;

fn fixture(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/imu_formats")
        .join(path)
}

fn read_fixture(path: &str) -> String {
    std::fs::read_to_string(fixture(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A zip of the fixture folder's files (`names`, paths inside the folder), as the app zips
/// them.
fn zip_fixture(folder: &str, names: &[&str]) -> Vec<u8> {
    let files: Vec<(String, String)> = names
        .iter()
        .map(|n| (n.to_string(), read_fixture(&format!("{folder}/{n}"))))
        .collect();
    zip_of(&files)
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn text((s, truth): (String, ImuTruth)) -> (Vec<u8>, ImuTruth) {
    (s.into_bytes(), truth)
}
