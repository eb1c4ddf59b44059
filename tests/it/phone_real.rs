//! Real recordings (tests/fixtures/imu_real/, their sources and licences in each SOURCE.md)
//! through the upload and its analysis: people with a phone or IMU on the trunk or thigh,
//! sitting, standing, turning, handling the phone, walking on a treadmill and in laps, with
//! gaps and repeated readings. Each truth.json was worked out by hand from the source,
//! independently of horseback. Every walking bout the analysis measures must lie in a walk
//! of the truth, at its stride frequency within 5 %; a recording whose truth has fewer than
//! 10 strides of walk in stretches of 5 or more must be refused, listing what it holds.

use std::io::Read;
use std::path::{Path, PathBuf};

use serde_json::Value;

use super::api_helpers::TestApp;

fn folder() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/imu_real")
}

/// The truths, each with its folder's name.
fn truths() -> Vec<(String, Value)> {
    let mut all: Vec<(String, Value)> = std::fs::read_dir(folder())
        .expect("tests/fixtures/imu_real")
        .filter_map(|e| {
            let path = e.ok()?.path().join("truth.json");
            let text = std::fs::read_to_string(&path).ok()?;
            let name = path.parent()?.file_name()?.to_string_lossy().to_string();
            Some((
                name,
                serde_json::from_str(&text).expect("truth.json is JSON"),
            ))
        })
        .collect();
    all.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(all.len() >= 8, "the eight real recordings");
    all
}

/// A fixture's file, gunzipped.
fn gunzipped(name: &str, file: &str) -> Vec<u8> {
    let bytes = std::fs::read(folder().join(name).join(file))
        .unwrap_or_else(|e| panic!("{name}/{file}: {e}"));
    let mut out = Vec::new();
    flate2::read::GzDecoder::new(&bytes[..])
        .read_to_end(&mut out)
        .expect("gzip");
    out
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The truth's walks that qualify (5 whole strides or more), as (start, end, strides, Hz).
fn qualifying(truth: &Value) -> Vec<(f64, f64, f64, f64)> {
    walks_of(truth)
        .iter()
        .map(|w| {
            (
                num(&w["start_s"]),
                num(&w["end_s"]),
                num(&w["strides"]),
                num(&w["stride_hz"]),
            )
        })
        .collect()
}

fn walks_of(truth: &Value) -> Vec<&Value> {
    truth["walks"]
        .as_array()
        .expect("walks")
        .iter()
        .filter(|w| w["qualifies"].as_bool() == Some(true))
        .collect()
}

/// The truth's stride frequency over `start..end` of a walk: its own, or where the truth
/// counted its pace in windows (a pace that drifts), theirs weighted by their overlap.
fn truth_hz(walk: &Value, start: f64, end: f64) -> f64 {
    let Some(windows) = walk["windows"].as_array() else {
        return num(&walk["stride_hz"]);
    };
    let (mut sum, mut weight) = (0.0, 0.0);
    for w in windows {
        let overlap = (end.min(num(&w["end_s"])) - start.max(num(&w["start_s"]))).max(0.0);
        sum += overlap * num(&w["stride_hz"]);
        weight += overlap;
    }
    if weight > 0.0 {
        sum / weight
    } else {
        num(&walk["stride_hz"])
    }
}

/// Whether the truth has 10 strides or more of walk in qualifying walks that do not overlap
/// (a truth may list a whole walk and its parts).
fn measurable(walks: &[(f64, f64, f64, f64)]) -> bool {
    let mut by_start = walks.to_vec();
    by_start.sort_by(|a, b| b.2.total_cmp(&a.2));
    let mut kept: Vec<(f64, f64, f64, f64)> = Vec::new();
    for w in by_start {
        if kept.iter().all(|k| w.1 <= k.0 || w.0 >= k.1) {
            kept.push(w);
        }
    }
    kept.iter().map(|w| w.2).sum::<f64>() >= 10.0
}

/// Each real recording uploaded as a phone recording: measured from its walk, every bout at
/// the stride frequency of the truth's walk it lies in (within 5 %), or refused listing its
/// segments, as its truth says.
#[tokio::test]
async fn real_recordings_are_measured_from_their_walks_or_refused_saying_what_they_hold() {
    let app = TestApp::new().await;
    let horse = app.horse("Real", "Haflinger", 450.0).await;
    for (name, truth) in truths() {
        let file = truth["file"].as_str().expect("file");
        let body = gunzipped(&name, file);
        let walks = qualifying(&truth);
        let a = app
            .upload_trial(&horse, "?kind=imu", "text/csv", body)
            .await;
        if !measurable(&walks) {
            assert_eq!(
                a.status,
                422,
                "{name}: the truth has too little walk, so it is refused: {}",
                a.text()
            );
            let message = a.problem(422).to_string();
            assert!(
                message.contains("The recording holds:"),
                "{name}: {message}"
            );
            continue;
        }
        assert_eq!(a.status, 202, "{name}: {}", a.text());
        app.run_jobs().await;
        let id = a.json()["trial_id"].as_str().expect("id").to_string();
        let trial = app.get(&format!("/api/v1/trials/{id}")).await.json();
        let result = &trial["phone"]["result"];
        let bouts = result["bouts"].as_array().expect("bouts");
        assert!(!bouts.is_empty(), "{name}");
        for b in bouts {
            let (start, end) = (num(&b["start_s"]), num(&b["end_s"]));
            // The truth's walk the bout lies in most.
            let overlap =
                |w: &Value| (end.min(num(&w["end_s"])) - start.max(num(&w["start_s"]))).max(0.0);
            // Into what is not a walk by no more than the truth's edge tolerance, but for the
            // short stretches its `expected` allows a bout to bridge (a slow-down at a turn,
            // a gap of a fifth of a second).
            let edge = num(&truth["tolerance"]["segment_edges_s"]);
            let bridges = truth["expected"].as_str().unwrap_or("").contains("bridg");
            for seg in truth["segments"].as_array().expect("segments") {
                let kind = seg["kind"].as_str().expect("kind");
                let short = num(&seg["end_s"]) - num(&seg["start_s"]) <= 5.0;
                if kind == "walk" || (bridges && short && matches!(kind, "turn" | "gap")) {
                    continue;
                }
                assert!(
                    overlap(seg) <= edge,
                    "{name}: bout {start}–{end} s reaches {:.1} s into {seg}",
                    overlap(seg)
                );
            }
            // At the stride frequency of the truth's walks it spans, weighted by how much of
            // each it spans.
            let (mut sum, mut weight) = (0.0, 0.0);
            // (Every walk of the truth: one it judged a stride short of qualifying may be
            // found a little longer, its edges being judgement.)
            for w in truth["walks"].as_array().expect("walks") {
                let o = overlap(w);
                if o > 0.0 {
                    sum +=
                        o * truth_hz(w, start.max(num(&w["start_s"])), end.min(num(&w["end_s"])));
                    weight += o;
                }
            }
            assert!(
                weight > 0.0,
                "{name}: bout {start}–{end} s in no walk of the truth"
            );
            let (hz, want) = (num(&b["stride_frequency_hz"]), sum / weight);
            assert!(
                (hz - want).abs() <= 0.05 * want,
                "{name}: bout {start}–{end} s at {hz:.3} Hz, its walks at {want:.3} Hz"
            );
        }
        let segments = result["segments"].as_array().expect("segments");
        assert!(!segments.is_empty(), "{name}");
    }
}

/// The real Xsens MT Manager exports as found (no times, no rate line: the rate from the
/// velocity increments) give the same walk as their plain copies.
#[test]
fn real_mt_manager_exports_are_read_as_found() {
    for name in ["movingreality_pp01_2reg", "movingreality_pp11_2reg"] {
        let truth = &truths()
            .into_iter()
            .find(|t| t.0 == name)
            .expect("a truth")
            .1;
        let source = truth["source_file"].as_str().expect("source_file");
        let file = std::fs::read_dir(folder().join(name))
            .expect("folder")
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().to_string())
            .find(|f| f == &format!("{source}.gz"))
            .unwrap_or_else(|| panic!("{name}: {source}"));
        let read = horseback::ingest::imu::parse(&gunzipped(name, &file), None)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(
            read.format,
            horseback::ingest::imu::ImuFormat::XsensMt,
            "{name}"
        );
        assert!(
            (read.recording.fs_hz - num(&truth["sample_rate_hz"])).abs() < 0.01,
            "{name}: {}",
            read.recording.fs_hz
        );
        let found = horseback::model::imu::analyse(&read.recording)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let want = qualifying(truth)[0].3;
        let hz = found.profile.metrics.stride_frequency_hz;
        assert!(
            (hz - want).abs() <= 0.05 * want,
            "{name}: {hz} Hz, truth {want}"
        );
    }
}
