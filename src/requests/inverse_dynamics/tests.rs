//! The unit tests of [`super`] (`inverse_dynamics.rs`).

use super::*;
use approx::assert_relative_eq;
use serde_json::json;

fn series(v: f64, n: usize) -> Vec<f64> {
    vec![v; n]
}

/// A vertical two-segment leg standing still, frames `n`; hand-worked loads as in
/// `model::invdyn` (shank 0→0.5 m, 2 kg; thigh 0.5→1 m, 5 kg; GRF (30, 800) N at
/// y = 0.1 m).
fn standing(n: usize) -> serde_json::Value {
    let pt = |y: f64, z: f64| json!({"y_m": series(y, n), "z_m": series(z, n)});
    json!({
        "segments": [
            {"name": "shank", "joint_name": "knee", "mass_kg": 2.0, "inertia_kgm2": 0.03,
             "distal": pt(0.0, 0.0), "proximal": pt(0.0, 0.5), "com": pt(0.0, 0.25)},
            {"name": "thigh", "mass_kg": 5.0, "inertia_kgm2": 0.1,
             "distal": pt(0.0, 0.5), "proximal": pt(0.0, 1.0), "com": pt(0.0, 0.75)}
        ],
        "grf": {"y_n": series(30.0, n), "z_n": series(800.0, n)},
        "cop": pt(0.1, 0.0),
        "fs_hz": 100.0
    })
}

fn request(v: serde_json::Value) -> InverseDynamicsRequest {
    serde_json::from_value(v).expect("test request parses")
}

#[test]
fn a_standing_leg_gives_the_hand_worked_loads() {
    let resp = inverse_dynamics(&request(standing(20))).unwrap();
    assert_eq!(resp.joints.len(), 2);
    assert_eq!(resp.joints[0].name, "knee");
    assert_eq!(resp.joints[0].segment, "shank");
    assert_eq!(resp.joints[1].name, "thigh");
    assert_eq!(resp.filter_cutoff_hz, 6.0);
    let g = 9.81;
    let (knee, thigh) = (&resp.joints[0], &resp.joints[1]);
    for k in 0..20 {
        for (what, got, want) in [
            ("knee force y", knee.force_y_n[k], -30.0),
            ("knee force z", knee.force_z_n[k], -(800.0 - 2.0 * g)),
            ("knee moment", knee.moment_nm[k], -(0.1 * 800.0 + 15.0)),
            ("thigh force z", thigh.force_z_n[k], -(800.0 - 7.0 * g)),
            ("thigh moment", thigh.moment_nm[k], -(0.1 * 800.0 + 30.0)),
        ] {
            assert!(
                (got - want).abs() <= 1e-9,
                "{what} at frame {k}: {got}, not {want}"
            );
        }
        assert_relative_eq!(
            thigh.force_n[k],
            thigh.force_y_n[k].hypot(thigh.force_z_n[k])
        );
    }
    assert!(resp
        .accelerations
        .iter()
        .all(|a| a.com_acc == Source::Derived && a.angular_acc == Source::Derived));
}

#[test]
fn supplied_accelerations_are_used_as_given_and_reported() {
    let mut v = standing(10);
    v["segments"][0]["com_acc"] = json!({"y_m_s2": series(1.0, 10), "z_m_s2": series(2.0, 10)});
    v["segments"][0]["angular_acc_rad_s2"] = json!(series(3.0, 10));
    let resp = inverse_dynamics(&request(v)).unwrap();
    // P_1 = m a − GRF + m g ẑ with a = (1, 2): y = 2 − 30, z = 2·2 − 800 + 2g.
    assert_relative_eq!(resp.joints[0].force_y_n[4], 2.0 - 30.0, epsilon = 1e-9);
    assert_relative_eq!(
        resp.joints[0].force_z_n[4],
        4.0 - 800.0 + 2.0 * 9.81,
        epsilon = 1e-9
    );
    // I α adds 0.03·3 to the moment; the force change (2, 4) at the knee has lever
    // r_p = (0, 0.25): r_p × P changes by −0.25·2 ⇒ M_p changes by +0.5.
    assert_relative_eq!(
        resp.joints[0].moment_nm[4],
        -(0.1 * 800.0 + 15.0) + 0.09 + 0.5,
        epsilon = 1e-9
    );
    assert_eq!(resp.accelerations[0].com_acc, Source::Supplied);
    assert_eq!(resp.accelerations[0].angular_acc, Source::Supplied);
    assert_eq!(resp.accelerations[1].com_acc, Source::Derived);
    assert!(resp.notes.iter().any(|n| n.contains("supplied")));
}

#[test]
fn without_cop_the_grf_acts_at_the_first_distal_point() {
    let mut v = standing(10);
    v.as_object_mut().unwrap().remove("cop");
    v["filter_cutoff_hz"] = json!(0.0);
    let resp = inverse_dynamics(&request(v)).unwrap();
    // GRF at (0, 0): lever about the knee (0, −0.5) ⇒ M_p = −15.
    assert_relative_eq!(resp.joints[0].moment_nm[0], -15.0, epsilon = 1e-9);
    assert!(resp.notes.iter().any(|n| n.contains("no cop")));
    assert_eq!(resp.filter_cutoff_hz, 0.0);
}

#[test]
fn a_falling_segment_has_no_loads() {
    // A free rod in free fall, spinning at constant rate: the derived accelerations
    // (-g, and 0 angular) balance gravity, so with no GRF the joint loads vanish.
    let n = 50;
    let fs = 100.0;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let fall: Vec<f64> = t.iter().map(|t| 2.0 - 0.5 * 9.81 * t * t).collect();
    let ang: Vec<f64> = t.iter().map(|t| 0.3 + 2.0 * t).collect();
    let end = |s: f64| {
        json!({"y_m": ang.iter().map(|a| s * 0.4 * a.cos()).collect::<Vec<_>>(),
               "z_m": ang.iter().zip(&fall).map(|(a, z)| z + s * 0.4 * a.sin()).collect::<Vec<_>>()})
    };
    let v = json!({
        "segments": [{"name": "rod", "mass_kg": 3.0, "inertia_kgm2": 0.2,
            "distal": end(-1.0), "proximal": end(1.0), "com": end(0.0)}],
        "grf": {"y_n": series(0.0, n), "z_n": series(0.0, n)},
        "fs_hz": fs, "filter_cutoff_hz": 0
    });
    let resp = inverse_dynamics(&request(v)).unwrap();
    for k in 0..n {
        assert!(
            resp.joints[0].force_n[k] < 1e-6,
            "frame {k}: {}",
            resp.joints[0].force_n[k]
        );
        assert!(resp.joints[0].moment_nm[k].abs() < 1e-6);
    }
}

#[test]
fn points_are_filtered_before_accelerations_are_derived() {
    // A still segment whose CoM marker jitters at 40 Hz (fs 100 Hz), 1 mm: unfiltered,
    // the derived acceleration is about (2π·40)²·0.001 ≈ 63 m/s²; at 6 Hz the
    // dual-pass gain at 40 Hz is 1/(1 + (tan(0.4π)/tan(0.06π))⁴) ≈ 2e-5, so the joint
    // force is the static one within a few newtons·1e-3.
    let n = 200;
    let mut v = standing(n);
    let jitter: Vec<f64> = (0..n)
        .map(|i| 0.25 + 0.001 * (2.0 * std::f64::consts::PI * 0.4 * i as f64).sin())
        .collect();
    v["segments"][0]["com"]["z_m"] = json!(jitter);
    let filtered = inverse_dynamics(&request(v.clone())).unwrap();
    v["filter_cutoff_hz"] = json!(0);
    let raw = inverse_dynamics(&request(v)).unwrap();
    let static_z = -(800.0 - 2.0 * 9.81);
    let worst = |r: &InverseDynamicsResponse| {
        (50..150)
            .map(|k| (r.joints[0].force_z_n[k] - static_z).abs())
            .fold(0.0, f64::max)
    };
    assert!(worst(&filtered) < 0.05, "filtered: {}", worst(&filtered));
    assert!(worst(&raw) > 50.0, "unfiltered: {}", worst(&raw));
}

#[test]
fn mismatched_lengths_name_the_field_and_the_reference() {
    let mut v = standing(10);
    v["segments"][1]["proximal"]["z_m"] = json!(series(1.0, 9));
    let e = inverse_dynamics(&request(v)).unwrap_err();
    assert_eq!(
        e.problems,
        [problem(
            "segments[1].proximal.z_m",
            "has 9 frames, expected 10 like grf.z_n"
        )]
    );
}

#[test]
fn bad_numbers_are_all_reported_at_once() {
    let mut req = request(standing(10));
    req.segments[0].mass_kg = 0.0;
    req.segments[1].inertia_kgm2 = -1.0;
    req.segments[0].com.y_m[4] = f64::NAN;
    req.fs_hz = 100.0;
    req.filter_cutoff_hz = Some(50.0);
    let e = inverse_dynamics(&req).unwrap_err();
    let fields: Vec<_> = e.problems.iter().filter_map(|p| p.field.clone()).collect();
    assert_eq!(
        fields,
        [
            "filter_cutoff_hz",
            "segments[0].mass_kg",
            "segments[0].com.y_m[4]",
            "segments[1].inertia_kgm2"
        ]
    );
}

#[test]
fn too_few_frames_and_an_empty_chain_are_rejected() {
    let mut v = standing(2);
    v["segments"] = json!([]);
    let e = inverse_dynamics(&request(v)).unwrap_err();
    let fields: Vec<_> = e.problems.iter().filter_map(|p| p.field.clone()).collect();
    assert_eq!(fields, ["grf.z_n", "segments"]);
}

#[test]
fn unknown_fields_are_refused() {
    let mut v = standing(5);
    v["segment"] = json!([]);
    assert!(serde_json::from_value::<InverseDynamicsRequest>(v).is_err());
    let mut v = standing(5);
    v["segments"][0]["mass"] = json!(1.0);
    assert!(serde_json::from_value::<InverseDynamicsRequest>(v).is_err());
}

#[test]
fn the_notes_name_each_assumption_in_order() {
    let mut v = standing(10);
    v.as_object_mut().unwrap().remove("cop");
    v["segments"][0]["angular_acc_rad_s2"] = json!(series(0.0, 10));
    let resp = inverse_dynamics(&request(v)).unwrap();
    assert_eq!(
        resp.notes,
        [
            "no cop given: the GRF acts at the first segment's (filtered) distal point",
            "points low-pass filtered: 2nd-order Butterworth forward and backward, 6 Hz single-pass cutoff; GRF and CoP unfiltered",
            "supplied accelerations used as given (see accelerations)",
            "accelerations not supplied were derived by central differences of the filtered points",
        ]
    );
}

#[test]
fn problems_come_in_field_order_rates_frames_grf_cop_then_segments() {
    let mut req = request(standing(10));
    req.fs_hz = f64::NAN;
    req.grf.y_n.pop();
    req.cop.as_mut().unwrap().z_m[2] = f64::INFINITY;
    req.segments[0].name = " ".to_string();
    req.segments[0].com_acc = Some(AccelerationSeries {
        y_m_s2: series(0.0, 10),
        z_m_s2: series(0.0, 9),
    });
    req.segments[1].angular_acc_rad_s2 = Some(series(0.0, 11));
    let e = inverse_dynamics(&req).unwrap_err();
    let fields: Vec<_> = e.problems.iter().filter_map(|p| p.field.clone()).collect();
    assert_eq!(
        fields,
        [
            "fs_hz",
            "grf.y_n",
            "cop.z_m[2]",
            "segments[0].name",
            "segments[0].com_acc.z_m_s2",
            "segments[1].angular_acc_rad_s2"
        ]
    );
    assert_eq!(
        e.problems[0].message,
        "must be a finite number above 0 Hz, got NaN"
    );
    assert_eq!(
        e.problems[2].message,
        "is inf, not a finite number; fill marker gaps before inverse dynamics"
    );
}
