//! The job queue in the database: claiming, re-queueing what a dead process left running,
//! giving up when attempts are used up.

use axum::http::Method;
use horseback::db;

use crate::api_helpers::{synth_csv, TestApp};

async fn queued_trial(app: &TestApp, seed: u64) -> (String, String) {
    let horse = app.horse(&format!("H{seed}"), "Quarter Horse", 500.0).await;
    // These tests are about the trial queue: the horse's queued prediction recompute is
    // taken out, so that trial jobs are the only ones to claim.
    sqlx::query("DELETE FROM jobs WHERE kind = 'recompute_predictions' AND status = 'queued'")
        .execute(&app.state.db)
        .await
        .expect("drop the recompute job");
    let a = app
        .body(
            Method::POST,
            &format!("/api/v1/horses/{horse}/trials"),
            "text/csv",
            synth_csv(seed, "Quarter Horse", 500.0).into_bytes(),
        )
        .await;
    assert_eq!(a.status, 202, "{}", a.text());
    let b = a.json();
    (
        b["trial_id"].as_str().expect("trial").to_string(),
        b["job_id"].as_str().expect("job").to_string(),
    )
}

#[tokio::test]
async fn a_job_left_running_by_a_dead_process_runs_again_at_start() {
    let app = TestApp::new().await;
    let (trial, job) = queued_trial(&app, 31).await;
    // A process claims the job and dies.
    let claimed = db::jobs::claim(&app.state.db, "dead-process")
        .await
        .expect("claim")
        .expect("a job");
    assert_eq!(claimed.id.to_string(), job);
    assert_eq!(
        app.get(&format!("/api/v1/trials/{trial}")).await.json()["status"],
        "running"
    );
    // Nothing else claims a running job.
    assert!(db::jobs::claim(&app.state.db, "other")
        .await
        .expect("claim")
        .is_none());

    // The process died: its lease runs out (here at once: a zero lease, a moment later).
    tokio::time::sleep(std::time::Duration::from_millis(5)).await;
    let (requeued, failed) = horseback::jobs::recover(&app.state.db, std::time::Duration::ZERO)
        .await
        .expect("recover");
    assert_eq!((requeued, failed), (1, 0));
    let j = app.get(&format!("/api/v1/jobs/{job}")).await.json();
    assert_eq!(j["status"], "queued");
    assert_eq!(j["attempts"], 1, "attempts are kept");
    assert_eq!(
        app.get(&format!("/api/v1/trials/{trial}")).await.json()["status"],
        "queued"
    );

    // The dead process's late result is not stored: it no longer holds the job.
    app.run_jobs().await;
    let j = app.get(&format!("/api/v1/jobs/{job}")).await.json();
    assert_eq!(j["status"], "done");
    assert_eq!(j["attempts"], 2);
    assert_eq!(
        app.get(&format!("/api/v1/trials/{trial}")).await.json()["status"],
        "done"
    );
    assert_eq!(app.count("trial_results").await, 1);
}

#[tokio::test]
async fn a_job_that_keeps_dying_with_its_process_fails_with_a_reason() {
    let app = TestApp::new().await;
    let (trial, job) = queued_trial(&app, 32).await;
    sqlx::query("UPDATE jobs SET max_attempts = 2")
        .execute(&app.state.db)
        .await
        .expect("update");
    for _ in 0..2 {
        db::jobs::claim(&app.state.db, "doomed")
            .await
            .expect("claim")
            .expect("a job");
        tokio::time::sleep(std::time::Duration::from_millis(5)).await;
        horseback::jobs::recover(&app.state.db, std::time::Duration::ZERO)
            .await
            .expect("recover");
    }
    let j = app.get(&format!("/api/v1/jobs/{job}")).await.json();
    assert_eq!(j["status"], "failed");
    assert!(
        j["error"].as_str().is_some_and(|e| e.contains("attempts")),
        "{j}"
    );
    let t = app.get(&format!("/api/v1/trials/{trial}")).await.json();
    assert_eq!(t["status"], "failed");
    assert!(
        t["error"].as_str().is_some_and(|e| e.contains("attempts")),
        "{t}"
    );
    assert_eq!(app.run_jobs().await, 0);
}

#[tokio::test]
async fn shutdown_releases_only_this_instances_running_jobs() {
    let app = TestApp::new().await;
    let (_, mine) = queued_trial(&app, 33).await;
    let (_, theirs) = queued_trial(&app, 34).await;
    let me = app.state.queue.instance.clone();
    assert_eq!(
        db::jobs::claim(&app.state.db, &me)
            .await
            .expect("claim")
            .expect("job")
            .id
            .to_string(),
        mine
    );
    assert_eq!(
        db::jobs::claim(&app.state.db, "another")
            .await
            .expect("claim")
            .expect("job")
            .id
            .to_string(),
        theirs
    );
    let (requeued, _) = db::jobs::release_running(&app.state.db, db::jobs::Release::Instance(&me))
        .await
        .expect("release");
    assert_eq!(requeued, 1);
    assert_eq!(
        app.get(&format!("/api/v1/jobs/{mine}")).await.json()["status"],
        "queued"
    );
    assert_eq!(
        app.get(&format!("/api/v1/jobs/{theirs}")).await.json()["status"],
        "running"
    );
}

#[tokio::test]
async fn two_claims_never_take_the_same_job() {
    let app = TestApp::new().await;
    for seed in 40..46 {
        queued_trial(&app, seed).await;
    }
    let mut handles = Vec::new();
    for w in 0..6 {
        let pool = app.state.db.clone();
        handles.push(tokio::spawn(async move {
            let mut got = Vec::new();
            while let Some(j) = db::jobs::claim(&pool, &format!("w{w}"))
                .await
                .expect("claim")
            {
                // The horse's prediction recompute is claimed too (last); only trials count.
                if j.trial_id.is_some() {
                    got.push(j.id);
                }
            }
            got
        }));
    }
    let mut all = Vec::new();
    for h in handles {
        all.extend(h.await.expect("task"));
    }
    let n = all.len();
    all.sort();
    all.dedup();
    assert_eq!((n, all.len()), (6, 6));
}

#[tokio::test]
async fn a_job_put_back_after_a_transient_failure_waits_for_its_backoff() {
    let app = TestApp::new().await;
    let (trial, job) = queued_trial(&app, 35).await;
    let me = app.state.queue.instance.clone();
    let claimed = db::jobs::claim(&app.state.db, &me)
        .await
        .expect("claim")
        .expect("job");
    let later = db::timestamp(time::OffsetDateTime::now_utc() + time::Duration::hours(1));
    assert!(db::jobs::retry_later(
        &app.state.db,
        &claimed,
        &me,
        "attempt 1 of 5 failed: database is locked; retrying",
        &later
    )
    .await
    .expect("retry"));
    let j = app.get(&format!("/api/v1/jobs/{job}")).await.json();
    assert_eq!(j["status"], "queued");
    assert_eq!(j["attempts"], 1);
    assert!(j["error"].as_str().is_some_and(|e| e.contains("locked")));
    assert_eq!(
        app.get(&format!("/api/v1/trials/{trial}")).await.json()["status"],
        "queued"
    );
    assert!(
        db::jobs::claim(&app.state.db, &me)
            .await
            .expect("claim")
            .is_none(),
        "not before run_after"
    );
    sqlx::query("UPDATE jobs SET run_after = '2000-01-01T00:00:00.000Z'")
        .execute(&app.state.db)
        .await
        .expect("update");
    app.run_jobs().await;
    let j = app.get(&format!("/api/v1/jobs/{job}")).await.json();
    assert_eq!(j["status"], "done");
    assert!(
        j["error"].is_null(),
        "a success clears the last transient error"
    );
}

#[tokio::test]
async fn a_write_blocked_by_another_writer_is_a_transient_error() {
    if crate::api_helpers::sqlite_only("SQLITE_BUSY from a second pool on the file") {
        return;
    }
    let app = TestApp::new().await;
    let url = format!("sqlite://{}", app.dir.path().join("test.db").display());
    let options: sqlx::sqlite::SqliteConnectOptions = url.parse().expect("url");
    let impatient = sqlx::sqlite::SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(options.busy_timeout(std::time::Duration::ZERO))
        .await
        .expect("second pool");
    let holder = db::begin_write(&app.state.db)
        .await
        .expect("hold the write lock");
    let e = sqlx::query("DELETE FROM horses")
        .execute(&impatient)
        .await
        .expect_err("the lock is held");
    assert!(db::is_transient(&e), "{e:?}");
    drop(holder);
    let e = sqlx::query("SELECT * FROM no_such_table")
        .execute(&impatient)
        .await
        .expect_err("no table");
    assert!(!db::is_transient(&e), "{e:?}");
}

#[tokio::test]
async fn a_processed_trial_queues_its_breeds_recompute_with_its_result_once_per_burst() {
    let app = TestApp::new().await;
    let (first, _) = queued_trial(&app, 41).await;
    let (second, _) = queued_trial(&app, 42).await;
    let (db, queue) = (&app.state.db, &app.state.queue);
    let recomputes = |status: &'static str| {
        let app = &app;
        async move {
            app.count(&format!(
                "jobs WHERE kind = 'recompute_predictions' AND subject = 'quarter_horse' AND status = '{status}'"
            ))
            .await
        }
    };
    assert_eq!(recomputes("queued").await, 0);
    // The first trial's result, its job's `done` and its breed's recompute land together.
    assert!(horseback::jobs::run_one(db, queue).await.expect("runs"));
    let done = |id: &str| format!("trials WHERE id = '{id}' AND status = 'done'");
    assert_eq!(app.count(&done(&first)).await, 1);
    assert_eq!(
        app.count(&format!("trial_results WHERE trial_id = '{first}'"))
            .await,
        1
    );
    assert_eq!(recomputes("queued").await, 1);
    // The second trial of the same breed runs before the recompute (trial jobs first), and
    // finds that recompute waiting: it queues no other.
    assert!(horseback::jobs::run_one(db, queue).await.expect("runs"));
    assert_eq!(app.count(&done(&second)).await, 1);
    assert_eq!(recomputes("queued").await, 1);
    // The one recompute covers both.
    assert!(horseback::jobs::run_one(db, queue).await.expect("runs"));
    assert_eq!(recomputes("queued").await, 0);
    assert_eq!(recomputes("done").await, 1);
    assert!(
        !horseback::jobs::run_one(db, queue).await.expect("runs"),
        "nothing left"
    );
}

/// A result, computed as a worker computes it, for the synthetic trial of `seed`.
fn computed(seed: u64, trial_id: &str) -> (horseback::pipeline::TrialResult, db::results::Encoded) {
    let csv = synth_csv(seed, "Quarter Horse", 500.0);
    let trial = horseback::ingest::parse_csv(
        csv.as_bytes(),
        &Default::default(),
        &horseback::ingest::IngestOptions::default(),
    )
    .expect("the synthetic CSV parses");
    let mut result =
        horseback::pipeline::process(&trial, &horseback::pipeline::ProcessOptions::new(500.0))
            .expect("the synthetic trial processes");
    let encoded =
        db::results::encode(&trial_id.parse().expect("a trial id"), &mut result).expect("encodes");
    (result, encoded)
}

#[tokio::test]
async fn a_store_by_a_worker_that_lost_its_job_writes_nothing_and_queues_no_recompute() {
    use db::results::Stored;
    let app = TestApp::new().await;
    let db = &app.state.db;
    let recomputes =
        || app.count("jobs WHERE kind = 'recompute_predictions' AND status = 'queued'");
    let (first, _) = queued_trial(&app, 51).await;
    let (second, _) = queued_trial(&app, 52).await;
    let job = db::jobs::claim(db, "worker-a")
        .await
        .expect("claim")
        .expect("a job");
    assert_eq!(job.trial_id.map(|t| t.to_string()), Some(first.clone()));
    let (result, encoded) = computed(51, &first);
    let held_by = |worker: &'static str| {
        let id = job.id;
        async move {
            sqlx::query("UPDATE jobs SET claimed_by = $1 WHERE id = $2")
                .bind(worker)
                .bind(id)
                .execute(db)
                .await
                .expect("hand the job over");
        }
    };
    // Another worker holds the job now (its lease ran out and it was claimed again).
    held_by("worker-b").await;
    let stored = db::results::store(
        db,
        &job,
        "worker-a",
        &first.parse().expect("a trial id"),
        500.0,
        &result,
        &encoded,
        "quarter_horse",
    )
    .await
    .expect("the store runs");
    assert_eq!(stored, Stored::NotHeld);
    assert_eq!(
        app.count(&format!("trial_results WHERE trial_id = '{first}'"))
            .await,
        0
    );
    assert_eq!(
        recomputes().await,
        0,
        "no recompute for a result that was not stored"
    );
    // Held again: the result and its breed's recompute are stored together.
    held_by("worker-a").await;
    let stored = db::results::store(
        db,
        &job,
        "worker-a",
        &first.parse().expect("a trial id"),
        500.0,
        &result,
        &encoded,
        "quarter_horse",
    )
    .await
    .expect("the store runs");
    assert_eq!(
        stored,
        Stored::Done {
            recompute_queued: true
        }
    );
    assert_eq!(
        app.count(&format!("trial_results WHERE trial_id = '{first}'"))
            .await,
        1
    );
    assert_eq!(recomputes().await, 1);
    // The next result of that breed finds the recompute waiting and queues none.
    let job = db::jobs::claim(db, "worker-a")
        .await
        .expect("claim")
        .expect("a job");
    assert_eq!(job.trial_id.map(|t| t.to_string()), Some(second.clone()));
    let (result, encoded) = computed(52, &second);
    let stored = db::results::store(
        db,
        &job,
        "worker-a",
        &second.parse().expect("a trial id"),
        500.0,
        &result,
        &encoded,
        "quarter_horse",
    )
    .await
    .expect("the store runs");
    assert_eq!(
        stored,
        Stored::Done {
            recompute_queued: false
        }
    );
    assert_eq!(recomputes().await, 1);
}
