//! Each kind of bad recording refused with its reason, and nothing stored.

use horseback::synth::imu::{recording, ImuParams};

use super::upload;
use crate::api_helpers::TestApp;

#[tokio::test]
async fn each_bad_recording_is_refused_with_its_reason_and_nothing_is_stored() {
    let app = TestApp::new().await;
    let horse = app.horse("Refused", "Haflinger", 450.0).await;
    let before = app.fingerprint().await;
    let good = |p: ImuParams| recording(&p).0;
    let short = good(ImuParams {
        seconds: 8.0,
        ..ImuParams::default()
    });
    let slow = good(ImuParams {
        fs_hz: 20.0,
        ..ImuParams::default()
    });
    let trot = good(ImuParams {
        stride_hz: 1.6,
        ..ImuParams::default()
    });
    // Time going backwards on line 50.
    let mut lines: Vec<String> = good(ImuParams::default())
        .lines()
        .map(str::to_string)
        .collect();
    lines.swap(48, 49);
    let backwards = lines.join("\n");
    // Flat tops: the axis that reads most of gravity clipped below its highest readings,
    // as a sensor set to too small a range is.
    let clipped = {
        let text = good(ImuParams {
            seed: 9,
            ..ImuParams::default()
        });
        let mut rows: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
            .collect();
        let (axis, top) = (1..4)
            .map(|k| (k, rows.iter().map(|r| r[k].abs()).fold(0.0, f64::max)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .expect("three axes");
        let sign = if rows.iter().any(|r| r[axis] == top) {
            1.0
        } else {
            -1.0
        };
        for r in &mut rows {
            r[axis] = if sign > 0.0 {
                r[axis].min(0.97 * top)
            } else {
                r[axis].max(-0.97 * top)
            };
        }
        let mut out = text.lines().next().expect("header").to_string() + "\n";
        for r in rows {
            out.push_str(
                &r.iter()
                    .map(|v| v.to_string())
                    .collect::<Vec<_>>()
                    .join(","),
            );
            out.push('\n');
        }
        out
    };
    let cases: Vec<(&str, String, &str, &str)> = vec![
        ("too short", short, "", "strides"),
        ("20 Hz", slow, "", "25 Hz"),
        ("a trot", trot, "", "walk"),
        ("time backwards", backwards, "", "backwards"),
        ("empty", "   \n".to_string(), "", "empty"),
        (
            "a lab CSV",
            crate::api_helpers::synth_csv(1, "Haflinger", 450.0),
            "",
            "no header of a phone",
        ),
        (
            "a lab field",
            good(ImuParams::default()),
            "&side=left",
            "not a field of a phone recording",
        ),
        (
            "a gait",
            good(ImuParams::default()),
            "&gait=trot",
            "only the walk",
        ),
        (
            "a placement",
            good(ImuParams::default()),
            "&placement=tail",
            "not a placement",
        ),
        (
            "a lab option",
            good(ImuParams::default()),
            "&model=full",
            "lab trials only",
        ),
    ];
    let mut clipped_case = vec![("clipped", clipped, "", "clipped")];
    for (what, body, extra, says) in cases.into_iter().chain(clipped_case.drain(..)) {
        let a = upload(
            &app,
            &horse,
            &format!("?kind=imu{extra}"),
            "text/csv",
            body.into_bytes(),
        )
        .await;
        assert_eq!(a.status, 422, "{what}: {}", a.text());
        let p = a.problem(422);
        assert!(p.to_string().contains(says), "{what}: {p}");
    }
    let a = upload(&app, &horse, "?kind=watch", "text/csv", b"x".to_vec()).await;
    assert!(a.problem(422).to_string().contains("`watch` is not a kind"));
    assert_eq!(
        app.fingerprint().await,
        before,
        "a refused recording stored something"
    );
}
