//! `kill -9` while jobs run, then a restart: every accepted trial ends `done` or `failed`
//! with a reason, none is lost and none is processed into two results.

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use serde_json::Value;

use super::api_helpers::synth_csv;
use super::service_helpers::Server;

#[test]
fn after_kill_9_and_a_restart_every_accepted_trial_ends_done_or_failed_exactly_once() {
    let dir = tempfile::tempdir().expect("temp dir");
    let db = dir.path().join("kill.db");
    let server = Server::start(&db, 1);
    let horse = server.create_horse("Crash", "Quarter Horse", 500.0);
    // Four clients upload at once, faster than the one worker processes, so that the kill
    // finds a job running and others queued.
    let files: Vec<String> = (0..24)
        .map(|seed| synth_csv(100 + seed, "Quarter Horse", 500.0))
        .collect();
    let mut accepted = BTreeSet::new();
    std::thread::scope(|scope| {
        let handles: Vec<_> = files
            .chunks(6)
            .map(|chunk| {
                let (server, horse) = (&server, &horse);
                scope.spawn(move || {
                    chunk
                        .iter()
                        .map(|csv| {
                            let a = server.request(
                                "POST",
                                &format!("/api/v1/horses/{horse}/trials"),
                                Some("text/csv"),
                                csv.as_bytes(),
                            );
                            assert_eq!(a.status, 202, "{}", a.text());
                            a.json()["trial_id"].as_str().expect("id").to_string()
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            accepted.extend(h.join().expect("uploader"));
        }
    });
    // One trial the model refuses: it must end failed with its reason, also across the crash.
    let a = server.request(
        "POST",
        &format!("/api/v1/horses/{horse}/trials?gait=trot"),
        Some("text/csv"),
        synth_csv(999, "Quarter Horse", 500.0).as_bytes(),
    );
    assert_eq!(a.status, 202);
    let refused = a.json()["trial_id"].as_str().expect("id").to_string();
    accepted.insert(refused.clone());
    let h = server.get(&format!("/api/v1/horses/{horse}")).json();
    let pending = h["summary"]["trials"]["queued"].as_i64().unwrap_or(0)
        + h["summary"]["trials"]["running"].as_i64().unwrap_or(0);
    assert!(
        pending > 0,
        "the kill must hit unfinished work: {}",
        h["summary"]
    );
    eprintln!(
        "kill -9 with {pending} of {} trials unfinished: {}",
        accepted.len(),
        h["summary"]["trials"]
    );
    server.kill9();

    let server = Server::start(&db, 2);
    let items: Vec<Value> = server.wait_trials_finished(
        &format!("/api/v1/horses/{horse}/trials"),
        Duration::from_secs(120),
    );
    let ids: Vec<String> = items
        .iter()
        .map(|t| t["id"].as_str().expect("id").to_string())
        .collect();
    let unique: BTreeSet<String> = ids.iter().cloned().collect();
    assert_eq!(ids.len(), unique.len(), "a trial is listed twice");
    assert_eq!(
        unique, accepted,
        "an accepted trial was lost (or an unknown one appeared)"
    );
    for t in &items {
        let id = t["id"].as_str().expect("id");
        if id == refused {
            assert_eq!(t["status"], "failed");
            assert!(
                t["error"].as_str().is_some_and(|e| e.contains("gait")),
                "{t}"
            );
        } else {
            assert_eq!(t["status"], "done", "{t}");
        }
    }
    let status = server.terminate();
    assert!(status.success());

    // In the database: one job per trial, each finished; one result per done trial.
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    rt.block_on(async {
        let pool = horseback::db::connect(&format!("sqlite://{}", db.display()), 1)
            .await
            .expect("open");
        let q = |sql: &'static str| {
            let pool = pool.clone();
            async move {
                sqlx::query_scalar::<_, i64>(sql)
                    .fetch_one(&pool)
                    .await
                    .expect(sql)
            }
        };
        assert_eq!(q("SELECT count(*) FROM trials").await, 25);
        assert_eq!(q("SELECT count(*) FROM trial_uploads").await, 25);
        assert_eq!(q("SELECT count(*) FROM jobs WHERE trial_id IS NOT NULL").await, 25);
        assert_eq!(
            q("SELECT count(*) FROM jobs WHERE trial_id IS NOT NULL AND status IN ('queued', 'running')").await,
            0
        );
        assert_eq!(q("SELECT count(*) FROM trial_results").await, 24);
        assert_eq!(q("SELECT count(*) FROM fits").await, 24);
        assert_eq!(q("SELECT count(DISTINCT trial_id) FROM jobs").await, 25);
    });
}

#[test]
fn sigterm_with_a_full_queue_stops_cleanly_and_a_restart_finishes_every_trial() {
    let dir = tempfile::tempdir().expect("temp dir");
    let db = dir.path().join("term.db");
    let server = Server::start(&db, 1);
    let horse = server.create_horse("Term", "Thoroughbred", 530.0);
    for seed in 0..10 {
        let a = server.request(
            "POST",
            &format!("/api/v1/horses/{horse}/trials"),
            Some("text/csv"),
            synth_csv(300 + seed, "Thoroughbred", 530.0).as_bytes(),
        );
        assert_eq!(a.status, 202);
    }
    let status = server.terminate();
    assert!(status.success(), "{status:?}");
    let server = Server::start(&db, 2);
    let start = Instant::now();
    loop {
        let h = server.get(&format!("/api/v1/horses/{horse}")).json();
        if h["summary"]["trials"]["done"] == 10 {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "{}",
            h["summary"]
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(server.terminate().success());
}
