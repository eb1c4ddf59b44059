//! The JSON API through `oneshot`, a file per route (or family of routes) of
//! `src/router.rs`; `errors.rs` sends every endpoint bad input, `ops.rs` covers the
//! operations endpoints and the layers every answer passes through.

mod demo;
mod errors;
mod horses;
mod jobs;
mod matches;
mod model;
mod ops;
mod phone;
mod plausible;
mod plots;
mod predictions;
mod records;
mod riders;
mod trials;

use crate::api_helpers::TestApp;

/// The id of the demo horse of `breed_key` and `mass_kg` (Table 1 of the thesis).
async fn demo_id(app: &TestApp, breed_key: &str, mass_kg: f64) -> String {
    let horses = app.get("/api/v1/horses?limit=500").await.json();
    horses["items"]
        .as_array()
        .expect("items")
        .iter()
        .find(|h| h["breed_key"] == breed_key && h["mass_kg"].as_f64() == Some(mass_kg))
        .and_then(|h| h["id"].as_str())
        .unwrap_or_else(|| panic!("no demo horse {breed_key} {mass_kg} kg"))
        .to_string()
}
