//! Phone recordings through the API (docs/model.md#field-measurement): generated
//! recordings with a known truth (horseback::synth::imu) uploaded with `kind=imu` to
//! `/api/v1/horses/{id}/trials`, as a raw body, as a form and as the apps' zips, processed by
//! the worker, read back with their profile; each kind of bad recording refused with its
//! reason and nothing stored; a horse predicted, compared and matched from its recording.
//! The upload helpers here serve the three files.

mod predictions;
mod recordings;
mod refusals;

use horseback::synth::imu::{recording, ImuParams};
use serde_json::Value;

use crate::api_helpers::TestApp;

async fn upload(
    app: &TestApp,
    horse: &str,
    query: &str,
    ct: &str,
    body: Vec<u8>,
) -> crate::api_helpers::Answer {
    app.upload_trial(horse, query, ct, body).await
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// Upload a generated phone recording for `horse` and return its trial id (jobs not run).
async fn upload_recording(app: &TestApp, horse: &str, seed: u64) -> String {
    let (csv, _) = recording(&ImuParams {
        seed,
        ..ImuParams::default()
    });
    let a = upload(app, horse, "?kind=imu", "text/csv", csv.into_bytes()).await;
    assert_eq!(a.status, 202, "{}", a.text());
    a.json()["trial_id"].as_str().expect("id").to_string()
}
