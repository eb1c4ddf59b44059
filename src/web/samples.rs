//! `/samples/lab-trial.csv` and `/samples/phone-recording.csv`: a small synthetic file of
//! each kind the upload forms take, made by [`crate::synth`] when first asked for (the same
//! bytes every time), so that a newcomer sees the layout and can upload it as it is.

use std::sync::OnceLock;

use axum::http::{header, HeaderValue};
use axum::response::{IntoResponse, Response};

use crate::synth::imu::{recording, ImuParams};
use crate::synth::{generate, SynthParams};

/// The lab trial sample's file name, as the route and the download give it.
pub const LAB_TRIAL: &str = "lab-trial.csv";
/// The phone recording sample's file name.
pub const PHONE_RECORDING: &str = "phone-recording.csv";

/// A synthetic walk over one force platform, with markers and back sensors (one stride of
/// each limb with a lead-in and lead-out, at 200 Hz).
pub fn lab_trial_csv() -> &'static str {
    static CSV: OnceLock<String> = OnceLock::new();
    CSV.get_or_init(|| {
        generate(&SynthParams::new(1, "Quarter Horse", 500.0))
            .expect("the sample's parameters make a trial")
            .to_csv()
    })
}

/// A synthetic phone recording on the saddle: the plain CSV (time and three axes, gravity
/// included), 90 s at 100 Hz.
pub fn phone_recording_csv() -> &'static str {
    static CSV: OnceLock<String> = OnceLock::new();
    CSV.get_or_init(|| recording(&ImuParams::default()).0)
}

fn download(body: &'static str, file_name: &'static str) -> Response {
    let disposition = format!("attachment; filename=\"{file_name}\"");
    (
        [
            (
                header::CONTENT_TYPE,
                HeaderValue::from_static("text/csv; charset=utf-8"),
            ),
            (
                header::CONTENT_DISPOSITION,
                HeaderValue::from_str(&disposition).expect("a plain file name"),
            ),
        ],
        body,
    )
        .into_response()
}

/// `GET /samples/lab-trial.csv`.
pub async fn lab_trial() -> Response {
    download(lab_trial_csv(), LAB_TRIAL)
}

/// `GET /samples/phone-recording.csv`.
pub async fn phone_recording() -> Response {
    download(phone_recording_csv(), PHONE_RECORDING)
}
