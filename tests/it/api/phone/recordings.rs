//! Recordings accepted: raw or by form, the 12 kg profile of the truth; the apps' zip
//! exports read as they write them and stored as received; a mixed recording measured from
//! its walks, saying what it held.

use horseback::ingest::imu::ImuFormat;
use horseback::model::STANDARD_GRAVITY_M_S2 as G;
use horseback::synth::imu::{recording, ImuParams};

use super::{f, upload};
use crate::api_helpers::{multipart, TestApp};

#[tokio::test]
async fn a_phone_recording_uploaded_raw_or_by_form_gives_the_12_kg_profile_of_its_truth() {
    let app = TestApp::new().await;
    let horse = app.horse("Phone", "Haflinger", 450.0).await;
    let mut ids = Vec::new();
    let mut truths = Vec::new();
    for (i, format) in ImuFormat::ALL.into_iter().enumerate() {
        let (csv, truth) = recording(&ImuParams {
            seed: 40 + i as u64,
            format,
            ..ImuParams::default()
        });
        let a = if i % 2 == 0 {
            upload(
                &app,
                &horse,
                "?kind=imu&placement=saddle&recorded_at=2026-12-16",
                "text/csv",
                csv.into_bytes(),
            )
            .await
        } else {
            let (ct, body) = multipart(
                "walk.csv",
                "text/csv",
                csv.as_bytes(),
                &[("kind", "imu"), ("placement", "surcingle")],
            );
            upload(&app, &horse, "", &ct, body).await
        };
        assert_eq!(a.status, 202, "{format:?}: {}", a.text());
        ids.push(a.json()["trial_id"].as_str().expect("id").to_string());
        truths.push(truth);
    }
    app.run_jobs().await;
    for (i, (id, truth)) in ids.iter().zip(&truths).enumerate() {
        let a = app.get(&format!("/api/v1/trials/{id}")).await;
        assert_eq!(a.status, 200, "{}", a.text());
        let t = a.json();
        crate::api_helpers::assert_documented("get", "/api/v1/trials/{id}", 200, &t);
        assert_eq!(t["status"], "done", "{t}");
        assert_eq!(t["format"], "imu");
        assert!(
            t["side"].is_null() && t["metadata"].is_null() && t["results"].is_null(),
            "{t}"
        );
        let phone = &t["phone"];
        assert_eq!(
            phone["metadata"]["placement"],
            if i % 2 == 0 { "saddle" } else { "surcingle" }
        );
        let r = &phone["result"];
        assert_eq!(
            r["format"],
            serde_json::to_value(ImuFormat::ALL[i]).expect("name")
        );
        let p = &r["profile"];
        let force: Vec<f64> = p["force_n"]
            .as_array()
            .expect("force")
            .iter()
            .map(f)
            .collect();
        assert_eq!(force.len(), 101);
        // The tolerances of docs/model.md#field-measurement, from the generator's truth: the mean 12·g within 0.5 %,
        // the peak within 2 %, the stride frequency within 0.5 %.
        let weight = 12.0 * G;
        let mean = force[..100].iter().sum::<f64>() / 100.0;
        assert!((mean - weight).abs() < 0.005 * weight, "mean {mean}");
        let peak = truth.force_n.iter().copied().fold(f64::MIN, f64::max);
        assert!(
            (f(&p["metrics"]["peak_n"]) - peak).abs() < 0.02 * peak,
            "peak {} vs {peak}",
            p["metrics"]["peak_n"]
        );
        assert!(
            f(&p["metrics"]["peak_n"]) >= weight,
            "a peak below the load's weight"
        );
        let hz = f(&p["metrics"]["stride_frequency_hz"]);
        assert!(
            (hz - truth.stride_hz).abs() < 0.005 * truth.stride_hz,
            "{hz} Hz"
        );
        assert!(p["strides"].as_u64().expect("strides") >= 10);
    }
    // In the horse's list, with the figures a lab trial shows.
    let list = app
        .get(&format!("/api/v1/horses/{horse}/trials"))
        .await
        .json();
    crate::api_helpers::assert_documented("get", "/api/v1/horses/{id}/trials", 200, &list);
    let items = list["items"].as_array().expect("items");
    assert_eq!(items.len(), ImuFormat::ALL.len());
    for item in items {
        assert_eq!(item["format"], "imu");
        assert!(item["side"].is_null());
        assert!(f(&item["back_force_peak_n"]) > 12.0 * G, "{item}");
        assert!((f(&item["stride_time_s"]) - 1.25).abs() < 0.01, "{item}");
    }
}

/// The apps' zip exports through the API: a raw `application/zip` body without `kind`, an
/// `application/octet-stream` body, and a form file named `.zip`; each read as the app's
/// folder (the files used, an iPhone's signs turned) and stored as received. A zip sent as
/// a lab trial and a zip of neither app are refused, and nothing is stored.
#[tokio::test]
async fn zip_exports_are_read_as_their_apps_write_them_and_stored_as_received() {
    use horseback::ingest::imu::Platform;
    use horseback::synth::imu::{zip_export, ZipLayout};
    let app = TestApp::new().await;
    let horse = app.horse("Zipped", "Haflinger", 450.0).await;
    let before = app.fingerprint().await;
    let other = horseback::synth::imu::zip_of(&[("notes.txt".into(), "hello".into())]);
    let (phyphox, _) = zip_export(
        &ImuParams {
            seed: 61,
            ..ImuParams::default()
        },
        ZipLayout::Phyphox,
    );
    for (what, query, ct, body, says) in [
        (
            "a zip as a lab trial",
            "?kind=lab",
            "application/zip",
            phyphox.clone(),
            "only as a phone app's export",
        ),
        (
            "a zip of neither app",
            "",
            "application/zip",
            other,
            "neither phyphox",
        ),
    ] {
        let a = upload(&app, &horse, query, ct, body).await;
        assert!(
            a.problem(422).to_string().contains(says),
            "{what}: {}",
            a.text()
        );
    }
    assert_eq!(
        app.fingerprint().await,
        before,
        "a refused zip stored something"
    );

    let iphone = ImuParams {
        seed: 62,
        platform: Platform::Ios,
        gyro: true,
        pitch_deg: 2.0,
        ..ImuParams::default()
    };
    let (logger, truth) = zip_export(&iphone, ZipLayout::SensorLoggerPair);
    let mut ids = Vec::new();
    let a = upload(
        &app,
        &horse,
        "?placement=saddle",
        "application/zip",
        phyphox.clone(),
    )
    .await;
    assert_eq!(a.status, 202, "raw zip: {}", a.text());
    ids.push(a.json()["trial_id"].as_str().expect("id").to_string());
    let (ct, body) = multipart(
        "Sensor Logger 2026-12-16.zip",
        "application/octet-stream",
        &logger,
        &[("kind", "imu")],
    );
    let a = upload(&app, &horse, "", &ct, body).await;
    assert_eq!(a.status, 202, "form zip: {}", a.text());
    ids.push(a.json()["trial_id"].as_str().expect("id").to_string());
    app.run_jobs().await;

    let t = app.get(&format!("/api/v1/trials/{}", ids[0])).await.json();
    crate::api_helpers::assert_documented("get", "/api/v1/trials/{id}", 200, &t);
    assert_eq!(t["status"], "done", "{t}");
    assert_eq!(t["phone"]["result"]["format"], "phyphox");
    assert_eq!(
        t["phone"]["result"]["export"]["files"],
        serde_json::json!(["Raw Data.csv"])
    );
    let raw = app.get(&format!("/api/v1/trials/{}/raw", ids[0])).await;
    assert_eq!(raw.status, 200);
    assert_eq!(raw.header("content-type"), Some("application/zip"));
    assert_eq!(raw.body, phyphox, "the zip is stored as received");

    let t = app.get(&format!("/api/v1/trials/{}", ids[1])).await.json();
    let r = &t["phone"]["result"];
    assert_eq!(r["format"], "sensor_logger", "{t}");
    assert_eq!(r["export"]["platform"], "ios");
    assert_eq!(
        r["export"]["files"],
        serde_json::json!(["Accelerometer.csv", "Gravity.csv", "Gyroscope.csv"])
    );
    assert!(r["export"]["notes"].to_string().contains("iPhone"), "{r}");
    // The gravity channel gives the up direction; the same tolerances hold.
    let p = &r["profile"];
    assert_eq!(p["gravity_source"], "channel");
    let peak = truth.force_n.iter().copied().fold(f64::MIN, f64::max);
    assert!(
        (f(&p["metrics"]["peak_n"]) - peak).abs() < 0.02 * peak,
        "{}",
        p["metrics"]
    );
    let hz = f(&p["metrics"]["stride_frequency_hz"]);
    assert!(
        (hz - truth.stride_hz).abs() < 0.005 * truth.stride_hz,
        "{hz} Hz"
    );
    for (key, want) in [
        ("fore_aft_range_mm", truth.ap_range_mm),
        ("side_to_side_range_mm", truth.ml_range_mm),
    ] {
        let got = f(&p[key]);
        assert!(
            (got - want).abs() < 0.03 * want,
            "{key}: {got} mm, truth {want} mm"
        );
    }
}

/// A recording of what a centre records (the phone put in place, a walk, a halt, a gap in
/// the readings, a trot, a walk, the phone taken off) is measured from its walks: the answer
/// names the walks used and the whole timeline, and the timeline's picture draws it. One
/// with no walk left is refused listing what it holds, and nothing is stored.
#[tokio::test]
async fn a_mixed_recording_is_measured_from_its_walks_and_says_what_it_held() {
    use horseback::synth::imu::Part;
    let app = TestApp::new().await;
    let horse = app.horse("Mixed", "Haflinger", 450.0).await;
    let parts = vec![
        Part::Handling { seconds: 5.0 },
        Part::Walk { seconds: 40.0 },
        Part::Halt { seconds: 20.0 },
        Part::Gap { seconds: 1.5 },
        Part::Trot {
            seconds: 15.0,
            stride_hz: 1.45,
        },
        Part::Walk { seconds: 40.0 },
        Part::Handling { seconds: 5.0 },
    ];
    let (csv, truth) = recording(&ImuParams {
        seed: 91,
        parts,
        gyro: true,
        twist_deg: 3.0,
        ..ImuParams::default()
    });
    let a = upload(&app, &horse, "?kind=imu", "text/csv", csv.into_bytes()).await;
    assert_eq!(a.status, 202, "{}", a.text());
    let id = a.json()["trial_id"].as_str().expect("id").to_string();
    app.run_jobs().await;
    let trial = app.get(&format!("/api/v1/trials/{id}")).await.json();
    let result = &trial["phone"]["result"];
    let bouts = result["bouts"].as_array().expect("bouts");
    assert_eq!(bouts.len(), 2, "{result}");
    let stride_s = 1.0 / truth.stride_hz;
    for (b, w) in bouts.iter().zip(&truth.walks) {
        assert!(
            (f(&b["start_s"]) - w.0).abs() <= 1.5 * stride_s
                && (f(&b["end_s"]) - w.1).abs() <= 1.5 * stride_s,
            "{b} for {w:?}"
        );
        assert!(
            (f(&b["stride_frequency_hz"]) - truth.stride_hz).abs() < 0.005 * truth.stride_hz,
            "{b}"
        );
    }
    let kinds: Vec<&str> = result["segments"]
        .as_array()
        .expect("segments")
        .iter()
        .map(|s| s["kind"].as_str().expect("kind"))
        .collect();
    for kind in ["handling", "walk", "halt", "gap", "other_gait"] {
        assert!(kinds.contains(&kind), "{kind} in {kinds:?}");
    }
    let hz = f(&result["profile"]["metrics"]["stride_frequency_hz"]);
    assert!(
        (hz - truth.stride_hz).abs() < 0.005 * truth.stride_hz,
        "{hz}"
    );
    let plot = app
        .get(&format!("/api/v1/trials/{id}/plot.svg?kind=timeline"))
        .await;
    assert_eq!(plot.status, 200, "{}", plot.text());
    let svg = plot.text();
    for name in [
        "phone handled",
        "steady walk",
        "halt",
        "no readings",
        "trot or canter",
    ] {
        assert!(
            svg.contains(&format!(">{name}</text>")),
            "the timeline names {name}"
        );
    }
    assert_eq!(svg.matches("walk used:").count(), 2);

    // No walk long enough: refused, saying what the recording held.
    let before = app.fingerprint().await;
    let parts = vec![
        Part::Halt { seconds: 20.0 },
        Part::Walk { seconds: 4.0 },
        Part::Trot {
            seconds: 30.0,
            stride_hz: 1.45,
        },
    ];
    let (csv, _) = recording(&ImuParams {
        seed: 92,
        parts,
        ..ImuParams::default()
    });
    let a = upload(&app, &horse, "?kind=imu", "text/csv", csv.into_bytes()).await;
    let message = a.problem(422).to_string();
    assert!(
        message.contains("The recording holds: 0–20 s: halt")
            && message.contains("another gait (trot or canter)"),
        "{message}"
    );
    assert_eq!(
        app.fingerprint().await,
        before,
        "a refused recording stored something"
    );
}
