//! The phone-recording pages: the upload form at `/horses/{id}/upload-phone`,
//! a refused recording drawn again with its reason, and the trial page of a processed
//! recording in plain words, through `oneshot`.

use axum::http::{Method, StatusCode};
use horseback::ingest::imu::ImuFormat;
use horseback::synth::imu::{recording, ImuParams};

use crate::api_helpers::{multipart, Answer, TestApp};

async fn post_multipart(app: &TestApp, uri: &str, body: (String, Vec<u8>)) -> Answer {
    app.body(Method::POST, uri, &body.0, body.1).await
}

fn assert_html(a: &Answer, status: u16, needles: &[&str]) -> String {
    assert_eq!(a.status.as_u16(), status, "{}", a.text());
    assert!(a
        .header("content-type")
        .is_some_and(|c| c.starts_with("text/html")));
    let text = a.text();
    for n in needles {
        assert!(text.contains(n), "the page lacks {n:?}:\n{text}");
    }
    text
}

#[tokio::test]
async fn a_phone_recording_is_uploaded_through_its_form_and_shown_in_plain_words() {
    let app = TestApp::new().await;
    let id = app.horse("Nutmeg", "Haflinger", 450.0).await;
    let horse = assert_html(
        &app.get(&format!("/horses/{id}")).await,
        200,
        &["Upload a phone recording"],
    );
    assert!(horse.contains(&format!("/horses/{id}/upload-phone")));
    assert_html(
        &app.get(&format!("/horses/{id}/upload-phone")).await,
        200,
        &[
            "Upload a phone recording for Nutmeg",
            "Where the phone was strapped",
            "Acceleration with g",
            "App the file came from",
        ],
    );

    // Too short a walk: the form again, with the reason beside the file.
    let (short, _) = recording(&ImuParams {
        seconds: 8.0,
        ..ImuParams::default()
    });
    let body = multipart(
        "short.csv",
        "text/csv",
        short.as_bytes(),
        &[("csrf_token", ""), ("placement", "saddle")],
    );
    let a = post_multipart(&app, &format!("/horses/{id}/upload-phone"), body).await;
    assert_html(&a, 422, &["strides", "Upload a phone recording for Nutmeg"]);
    assert_eq!(app.count("trials").await, 0);

    let (csv, _) = recording(&ImuParams {
        seed: 21,
        format: ImuFormat::Phyphox,
        ..ImuParams::default()
    });
    let body = multipart(
        "nutmeg-walk.csv",
        "text/csv",
        csv.as_bytes(),
        &[
            ("csrf_token", ""),
            ("placement", "surcingle"),
            ("imu_format", ""),
            ("recorded_at", "2026-12-16 10:30"),
            ("notes", "arena, left rein"),
        ],
    );
    let a = post_multipart(&app, &format!("/horses/{id}/upload-phone"), body).await;
    assert_eq!(a.status, StatusCode::SEE_OTHER, "{}", a.text());
    assert!(a
        .header("location")
        .expect("location")
        .starts_with("/jobs/"));
    app.run_jobs().await;
    let trial = app.get(&format!("/api/v1/horses/{id}/trials")).await.json()["items"][0]["id"]
        .as_str()
        .expect("the trial")
        .to_string();
    let page = assert_html(
        &app.get(&format!("/trials/{trial}")).await,
        200,
        &[
            "Phone recording nutmeg-walk.csv",
            "Back force measured with a phone",
            "Peak back force",
            "Dynamic load factor",
            "strides a minute",
            "On a surcingle (no saddle)",
            "phyphox",
            "arena, left rein",
            &format!("/api/v1/trials/{trial}/plot.svg?kind=back"),
            "What the recording holds",
            "The profile is made from one walk: ",
            &format!("/api/v1/trials/{trial}/plot.svg?kind=timeline"),
            "s: steady walk</li>",
        ],
    );
    // No field names or code words in what a person reads, and no lab sections.
    let mut visible = String::new();
    let mut in_tag = false;
    for ch in page.chars() {
        match ch {
            '<' => in_tag = true,
            '>' => in_tag = false,
            c if !in_tag => visible.push(c),
            _ => {}
        }
    }
    let page = visible;
    for word in [
        "imu_format",
        "placement",
        "measured_imu",
        "kind",
        "Ground reaction forces",
        "Side seen",
        "series over one stride",
    ] {
        if let Some(at) = page.find(word) {
            panic!(
                "the page shows {word:?}: …{}…",
                &page[at.saturating_sub(120)..(at + 60).min(page.len())]
            );
        }
    }
    let plot = app
        .get(&format!("/api/v1/trials/{trial}/plot.svg?kind=back"))
        .await;
    assert_eq!(plot.status, 200);
    assert!(plot.text().contains("Measured with a phone on the saddle"));
    assert_eq!(
        app.get(&format!("/api/v1/trials/{trial}/plot.svg?kind=grf"))
            .await
            .status,
        422
    );
    assert_eq!(
        app.get(&format!("/api/v1/trials/{trial}/series"))
            .await
            .status,
        409
    );

    // The horse's page says where its prediction comes from, in words.
    assert_html(
        &app.get(&format!("/horses/{id}")).await,
        200,
        &["phone strapped to its saddle"],
    );
}

/// Sensor Logger's zip through the web form, from an iPhone with its gyroscope: the page
/// says which files were read, that the readings were turned round, how up was found,
/// and the fore-and-back and side-to-side travel, in words.
#[tokio::test]
async fn a_zip_export_is_uploaded_through_the_form_and_its_page_says_how_it_was_read() {
    use horseback::ingest::imu::Platform;
    use horseback::synth::imu::{zip_export, ZipLayout};
    let app = TestApp::new().await;
    let id = app.horse("Pepper", "Haflinger", 450.0).await;
    let params = ImuParams {
        seed: 23,
        platform: Platform::Ios,
        gyro: true,
        pitch_deg: 2.0,
        ..ImuParams::default()
    };
    let (zip, _) = zip_export(&params, ZipLayout::SensorLoggerPair);
    let body = multipart(
        "pepper.zip",
        "application/zip",
        &zip,
        &[("csrf_token", ""), ("placement", "saddle")],
    );
    let a = post_multipart(&app, &format!("/horses/{id}/upload-phone"), body).await;
    assert_eq!(a.status, StatusCode::SEE_OTHER, "{}", a.text());
    app.run_jobs().await;
    let trial = app.get(&format!("/api/v1/horses/{id}/trials")).await.json()["items"][0]["id"]
        .as_str()
        .expect("the trial")
        .to_string();
    assert_html(
        &app.get(&format!("/trials/{trial}")).await,
        200,
        &[
            "Files read from the zip",
            "Accelerometer.csv, Gravity.csv, Gyroscope.csv",
            "An iPhone",
            "turned to the signs an Android phone gives",
            "gravity sensor",
            "mm fore and back",
            "mm side to side",
        ],
    );
}

/// A recording with a halt and the phone handled, uploaded by the form: its page draws the
/// timeline and lists each stretch in words, and says which walks made the profile.
#[tokio::test]
async fn a_mixed_recording_s_page_says_what_each_stretch_held() {
    use horseback::synth::imu::Part;
    let app = TestApp::new().await;
    let id = app.horse("Juniper", "Haflinger", 450.0).await;
    let parts = vec![
        Part::Handling { seconds: 5.0 },
        Part::Walk { seconds: 35.0 },
        Part::Halt { seconds: 15.0 },
        Part::Walk { seconds: 35.0 },
    ];
    let (csv, _) = recording(&ImuParams {
        seed: 93,
        parts,
        ..ImuParams::default()
    });
    let body = multipart(
        "juniper.csv",
        "text/csv",
        csv.as_bytes(),
        &[("csrf_token", ""), ("placement", "saddle")],
    );
    let a = post_multipart(&app, &format!("/horses/{id}/upload-phone"), body).await;
    assert_eq!(a.status, StatusCode::SEE_OTHER, "{}", a.text());
    app.run_jobs().await;
    let trial = app.get(&format!("/api/v1/horses/{id}/trials")).await.json()["items"][0]["id"]
        .as_str()
        .expect("the trial")
        .to_string();
    assert_html(
        &app.get(&format!("/trials/{trial}")).await,
        200,
        &[
            "What the recording holds",
            "The profile is made from 2 walks",
            "s: the phone handled</li>",
            "s: halt</li>",
            "Only steady walking is used",
        ],
    );
    // A recording with no walk left is refused on the form, saying what it held.
    let parts = vec![Part::Halt { seconds: 30.0 }, Part::Walk { seconds: 4.0 }];
    let (csv, _) = recording(&ImuParams {
        seed: 94,
        parts,
        ..ImuParams::default()
    });
    let body = multipart(
        "still.csv",
        "text/csv",
        csv.as_bytes(),
        &[("csrf_token", ""), ("placement", "saddle")],
    );
    let a = post_multipart(&app, &format!("/horses/{id}/upload-phone"), body).await;
    assert_html(&a, 422, &["The recording holds: 0–30 s: halt"]);
}
