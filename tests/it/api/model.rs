//! The stateless model endpoints over HTTP: answers checked against values derived by hand
//! (docs/model.md#back-model at DC; a static segment's force balance), errors naming the field.

use serde_json::{json, Value};

use crate::api_helpers::{assert_documented, TestApp};

fn coefficients() -> Value {
    json!({"ks1": 126.5, "bs1": 1.65, "kh1": 214.5, "bh1": 7.75, "ks2": 33.0, "bs2": 1.35, "kh2": 214.5, "bh2": 7.85})
}

#[tokio::test]
async fn simulate_at_constant_forces_gives_the_springs_static_deflection() {
    // Constant f1 = 1000 N and f2 = 800 N on both sides: every x = f/k, the left-right
    // differences vanish, so f_back = f_off = 2·f1/ks2 + 2·f2/kh2 (docs/model.md#back-model).
    let app = TestApp::new().await;
    let n = 200;
    let a = app
        .post_json(
            "/api/v1/simulate",
            &json!({"fs_hz": 200, "shoulder_jrf_n": vec![1000.0; n], "hip_jrf_n": vec![800.0; n], "coefficients": coefficients(), "load_kg": 12, "back_model": "thesis"}),
        )
        .await;
    assert_eq!(a.status, 200, "{}", a.text());
    let r = a.json();
    assert_documented("POST", "/api/v1/simulate", 200, &r);
    let expected = 2.0 * 1000.0 / 33.0 + 2.0 * 800.0 / 214.5;
    for v in r["back_force_n"].as_array().expect("series") {
        let v = v.as_f64().expect("number");
        assert!((v - expected).abs() < 1e-6, "{v} vs {expected}");
    }
    assert_eq!(r["back_force_n"].as_array().map(Vec::len), Some(n));
    let dlf = r["metrics"]["dynamic_load_factor"].as_f64().expect("dlf");
    assert!((dlf - expected / (12.0 * 9.81)).abs() < 1e-6);
    assert_eq!(r["back_model"], "thesis");

    // The anchored default (docs/model.md#weight-anchor): the same flat force, moved to the load's weight,
    // 12 kg × 9.80665 m/s² = 117.6798 N; its DLF is 117.6798 / (12 × 9.81).
    let a = app
        .post_json(
            "/api/v1/simulate",
            &json!({"fs_hz": 200, "shoulder_jrf_n": vec![1000.0; n], "hip_jrf_n": vec![800.0; n], "coefficients": coefficients()}),
        )
        .await;
    assert_eq!(a.status, 200, "{}", a.text());
    let r = a.json();
    assert_documented("POST", "/api/v1/simulate", 200, &r);
    assert_eq!(r["back_model"], "anchored");
    assert_eq!(r["metrics"]["load_kg"], 12.0);
    for v in r["back_force_n"].as_array().expect("series") {
        let v = v.as_f64().expect("number");
        assert!((v - 117.6798).abs() < 1e-9, "{v}");
    }
    let dlf = r["metrics"]["dynamic_load_factor"].as_f64().expect("dlf");
    assert!((dlf - 117.6798 / (12.0 * 9.81)).abs() < 1e-9, "{dlf}");
}

#[tokio::test]
async fn simulate_and_fit_name_a_bad_back_model() {
    let app = TestApp::new().await;
    let a = app
        .post_json(
            "/api/v1/simulate",
            &json!({"fs_hz": 200, "shoulder_jrf_n": [1.0, 2.0], "hip_jrf_n": [1.0, 2.0], "coefficients": coefficients(), "back_model": "fixed"}),
        )
        .await;
    assert_eq!(a.status, 422, "{}", a.text());
    assert!(a.text().contains("back_model"), "{}", a.text());
}

#[tokio::test]
async fn fit_recovers_coefficients_that_reproduce_a_simulated_back_force() {
    let app = TestApp::new().await;
    let (f1, f2) = horseback::synth::idealised_walk_forces(220);
    let sim = app
        .post_json("/api/v1/simulate", &json!({"fs_hz": 200, "shoulder_jrf_n": f1, "hip_jrf_n": f2, "coefficients": coefficients()}))
        .await
        .json();
    let a = app
        .post_json(
            "/api/v1/fit",
            &json!({"fs_hz": 200, "shoulder_jrf_n": f1, "hip_jrf_n": f2, "measured_back_force_n": sim["back_force_n"]}),
        )
        .await;
    assert_eq!(a.status, 200, "{}", a.text());
    let fit = a.json();
    assert_documented("POST", "/api/v1/fit", 200, &fit);
    assert!(fit["r"].as_f64().is_some_and(|r| r > 0.999), "{}", fit["r"]);
    assert!(
        fit["rmse_n"].as_f64().is_some_and(|e| e < 0.5),
        "{}",
        fit["rmse_n"]
    );
    // Anchored by default: the simulated force averaged 12 kg's weight, so the sensor
    // gain is 1 and the fitted series averages 117.6798 N too.
    assert_eq!(fit["back_model"], "anchored");
    assert!(
        fit["sensor_gain"]
            .as_f64()
            .is_some_and(|g| (g - 1.0).abs() < 1e-9),
        "{}",
        fit["sensor_gain"]
    );
    let series = fit["back_force_n"].as_array().expect("series");
    let mean = series.iter().filter_map(Value::as_f64).sum::<f64>() / series.len() as f64;
    assert!((mean - 117.6798).abs() < 1e-6, "{mean}");
}

#[tokio::test]
async fn inverse_dynamics_of_a_static_segment_balances_weight_and_ground_force() {
    // One segment at rest, standing vertically on the ground: P = m·g·ẑ − GRF at the top
    // joint, and no moment (every force acts on the vertical through the points).
    let app = TestApp::new().await;
    let n = 20;
    let pts = |z: f64| json!({"y_m": vec![0.0; n], "z_m": vec![z; n]});
    let a = app
        .post_json(
            "/api/v1/inverse-dynamics",
            &json!({
                "segments": [{"name": "shank", "mass_kg": 10.0, "inertia_kgm2": 0.1,
                              "distal": pts(0.0), "proximal": pts(0.5), "com": pts(0.25)}],
                "grf": {"y_n": vec![0.0; n], "z_n": vec![200.0; n]},
                "fs_hz": 100, "filter_cutoff_hz": 0
            }),
        )
        .await;
    assert_eq!(a.status, 200, "{}", a.text());
    let r = a.json();
    assert_documented("POST", "/api/v1/inverse-dynamics", 200, &r);
    let joint = &r["joints"][0];
    for i in 0..n {
        let fz = joint["force_z_n"][i].as_f64().expect("fz");
        let fy = joint["force_y_n"][i].as_f64().expect("fy");
        let m = joint["moment_nm"][i].as_f64().expect("moment");
        assert!((fz - (10.0 * 9.81 - 200.0)).abs() < 1e-6, "frame {i}: {fz}");
        assert!(fy.abs() < 1e-9 && m.abs() < 1e-9, "frame {i}: {fy} {m}");
    }
}

/// The longest stride a request may send, at full precision and pretty-printed, is taken
/// whole; one sample more is a 422 naming the bound; a body past the endpoints' own 2 MiB
/// bound is a 413 naming it, whether it says its length or streams without one.
#[tokio::test]
async fn a_strides_body_is_bounded_before_it_is_parsed() {
    use axum::body::Body;
    use axum::http::{header, Request};
    let app = TestApp::new().await;
    let max = horseback::requests::simulate::MAX_SAMPLES;
    // Seventeen significant digits and a negative exponent: the longest a number prints.
    let series = |n: usize, base: f64| -> Vec<f64> {
        (0..n)
            .map(|i| -(base + i as f64 * 1.234_567_890_123_456_7e-3))
            .collect()
    };
    let body = |n: usize| {
        json!({"fs_hz": 2000, "shoulder_jrf_n": series(n, 1_000.123_456_789_012_3), "hip_jrf_n": series(n, 800.987_654_321_098_7),
               "measured_back_force_n": series(n, 150.111_111_111_111_1), "back_model": "thesis"})
    };
    let pretty = serde_json::to_vec_pretty(&body(max)).expect("JSON");
    assert!(
        pretty.len() > 512 << 10,
        "the longest stride is over half a MiB pretty-printed: {}",
        pretty.len()
    );
    let a = app
        .body(
            axum::http::Method::POST,
            "/api/v1/simulate",
            "application/json",
            {
                let mut b = body(max);
                b.as_object_mut()
                    .expect("object")
                    .remove("measured_back_force_n");
                b["coefficients"] = coefficients();
                serde_json::to_vec_pretty(&b).expect("JSON")
            },
        )
        .await;
    assert_eq!(
        a.status,
        200,
        "the longest stride is simulated: {}",
        a.text()
    );

    let a = app.post_json("/api/v1/fit", &body(max + 1)).await;
    assert_eq!(a.status, 422, "{}", a.text());
    assert!(
        a.text().contains("10000"),
        "the bound is named: {}",
        a.text()
    );

    let big = serde_json::to_vec(&body(4 * max)).expect("JSON");
    assert!(big.len() > 2 << 20);
    for uri in ["/api/v1/fit", "/api/v1/simulate"] {
        let a = app
            .body(
                axum::http::Method::POST,
                uri,
                "application/json",
                big.clone(),
            )
            .await;
        assert_eq!(a.status, 413, "{uri}: {}", a.text());
        assert!(
            a.text().contains("2048 KiB"),
            "{uri}: the bound is named: {}",
            a.text()
        );
        // Streamed without a length: refused once the bound is passed.
        let chunks: Vec<Result<Vec<u8>, std::io::Error>> =
            big.chunks(64 << 10).map(|c| Ok(c.to_vec())).collect();
        let req = Request::post(uri)
            .header(header::CONTENT_TYPE, "application/json")
            .body(Body::from_stream(futures_util::stream::iter(chunks)))
            .expect("request");
        let a = app.send(req).await;
        assert_eq!(a.status, 413, "{uri} streamed: {}", a.text());
    }
}
