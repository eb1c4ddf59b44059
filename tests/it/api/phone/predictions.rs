//! A horse measured by phone: predicted from its recording, compared with its lab fit, and
//! matched.

use horseback::model::STANDARD_GRAVITY_M_S2 as G;

use super::{f, upload_recording};
use crate::api_helpers::TestApp;

#[tokio::test]
async fn a_horse_measured_by_phone_is_predicted_from_it_compared_with_its_lab_fit_and_matched() {
    let app = TestApp::new().await;
    // A horse with no lab trial, measured twice with a phone; a horse with a lab fit and
    // a phone recording; a horse with lab trials without sensors.
    let phone_only = app.horse("Phone Only", "Haflinger", 450.0).await;
    let both = app.horse("Both", "Haflinger", 470.0).await;
    let lab = app.horse("Lab", "Haflinger", 460.0).await;
    upload_recording(&app, &phone_only, 51).await;
    upload_recording(&app, &phone_only, 52).await;
    upload_recording(&app, &both, 53).await;
    app.upload_synth(&both, 7, "Haflinger", 470.0, true).await;
    app.upload_synth(&lab, 8, "Haflinger", 460.0, false).await;
    app.run_jobs().await;

    let p = app
        .get(&format!("/api/v1/horses/{phone_only}/prediction"))
        .await;
    assert_eq!(p.status, 200, "{}", p.text());
    let p = p.json();
    crate::api_helpers::assert_documented("get", "/api/v1/horses/{id}/prediction", 200, &p);
    assert_eq!(p["source"], "measured_imu", "{p}");
    assert!(p["coefficients"].is_null());
    assert_eq!(p["from_trials"].as_array().expect("trials").len(), 2);
    assert_eq!(p["uncertainty"]["basis"], "recordings");
    let weight = 12.0 * G;
    assert!(
        (f(&p["metrics"]["mean_n"]) - weight).abs() < 1e-6,
        "anchored: {}",
        p["metrics"]
    );
    assert!(f(&p["metrics"]["peak_n"]) > weight);
    assert!(
        p["assumptions"].to_string().contains("F = m·(g + a_v)"),
        "{}",
        p["assumptions"]
    );
    // No back model between: its sentences do not apply.
    assert!(
        !p["assumptions"].to_string().contains("back-force model"),
        "{}",
        p["assumptions"]
    );

    let b = app
        .get(&format!("/api/v1/horses/{both}/prediction"))
        .await
        .json();
    assert_eq!(
        b["source"], "fitted",
        "a lab fit ranks before the phone: {b}"
    );
    let a = &b["field_agreement"];
    assert_eq!(a["recordings"], 1, "{b}");
    assert!(f(&a["r"]) > -1.0 && f(&a["rmse_n"]) >= 0.0, "{a}");
    let l = app
        .get(&format!("/api/v1/horses/{lab}/prediction"))
        .await
        .json();
    assert_eq!(l["source"], "breed_mass");
    assert!(l["field_agreement"].is_null());

    // Matching: the phone horse is ranked with its source and confidence in words, and the
    // answer says what a phone profile assumes of the rider.
    let m = app
        .post_json(
            "/api/v1/matches",
            &serde_json::json!({"rider": {"mass_kg": 40}, "needs": {"require_sound": false}}),
        )
        .await;
    assert_eq!(m.status, 200, "{}", m.text());
    let m = m.json();
    let item = m["items"]
        .as_array()
        .expect("items")
        .iter()
        .find(|i| i["horse"]["id"] == phone_only.as_str())
        .unwrap_or_else(|| panic!("the phone horse is ranked: {m}"))
        .clone();
    assert_eq!(item["source"], "measured_imu");
    assert_eq!(item["confidence"], "moderate");
    assert!(item.to_string().contains("phone"), "{item}");
    assert!(
        m["assumption"]
            .as_str()
            .expect("text")
            .contains("rider moves with the saddle"),
        "{}",
        m["assumption"]
    );

    // Left out of the predictions, the recordings no longer count.
    for t in app
        .get(&format!("/api/v1/horses/{phone_only}/trials"))
        .await
        .json()["items"]
        .as_array()
        .expect("items")
    {
        let id = t["id"].as_str().expect("id");
        let a = app
            .patch_json(
                &format!("/api/v1/trials/{id}"),
                &serde_json::json!({"excluded": true}),
            )
            .await;
        assert_eq!(a.status, 200, "{}", a.text());
    }
    app.run_jobs().await;
    let p = app
        .get(&format!("/api/v1/horses/{phone_only}/prediction"))
        .await
        .json();
    assert_eq!(p["source"], "breed_template", "{p}");
}
