//! The job queue on both backends: leases that run out, the demo loaded once by nodes that
//! start together, a node without workers, waiting recomputes that a store counts on, and
//! a recompute over hundreds of horses.

use std::time::Duration;

use horseback::db::{self, jobs::Release};
use horseback::jobs::WorkerPool;

use crate::api_helpers::{synth_csv, TestApp};

/// A running job whose worker renews its lease is left alone by any node's sweep; one whose
/// lease ran out goes back to the queue (and its trial with it), attempts kept.
#[tokio::test]
async fn only_jobs_whose_lease_ran_out_go_back_to_the_queue() {
    let app = TestApp::new().await;
    let horse = app.horse("Lease", "Quarter Horse", 500.0).await;
    for seed in [1, 2] {
        let a = app
            .send(
                axum::http::Request::post(format!("/api/v1/horses/{horse}/trials"))
                    .header("content-type", "text/csv")
                    .body(axum::body::Body::from(synth_csv(
                        seed,
                        "Quarter Horse",
                        500.0,
                    )))
                    .expect("request"),
            )
            .await;
        assert_eq!(a.status.as_u16(), 202, "{}", a.text());
    }
    let alive = db::jobs::claim(&app.state.db, "alive node")
        .await
        .expect("claim")
        .expect("a job");
    let dead = db::jobs::claim(&app.state.db, "dead node")
        .await
        .expect("claim")
        .expect("a job");
    // The dead node last reported a minute ago; the live one just now.
    sqlx::query("UPDATE jobs SET heartbeat_at = $1 WHERE id = $2")
        .bind(db::timestamp(
            time::OffsetDateTime::now_utc() - time::Duration::minutes(1),
        ))
        .bind(dead.id)
        .execute(&app.state.db)
        .await
        .expect("age the dead node's lease");
    assert!(db::jobs::heartbeat(&app.state.db, &alive.id, "alive node")
        .await
        .expect("renew"));
    assert!(
        !db::jobs::heartbeat(&app.state.db, &alive.id, "dead node")
            .await
            .expect("renew"),
        "a node cannot renew another's job"
    );
    let (requeued, failed) = horseback::jobs::recover(&app.state.db, Duration::from_secs(30))
        .await
        .expect("sweep");
    assert_eq!((requeued, failed), (1, 0));
    let job = |id: String| {
        let app = &app;
        async move { app.get(&format!("/api/v1/jobs/{id}")).await.json() }
    };
    assert_eq!(job(alive.id.to_string()).await["status"], "running");
    let d = job(dead.id.to_string()).await;
    assert_eq!(d["status"], "queued", "{d}");
    assert_eq!(d["attempts"], 1, "attempts are kept: {d}");
    let trial = dead.trial_id.expect("a trial job");
    assert_eq!(
        app.get(&format!("/api/v1/trials/{trial}")).await.json()["status"],
        "queued"
    );
    // The dead node's late result is not stored: the job is not its any more.
    assert!(!db::jobs::finish(&app.state.db, &dead, "dead node")
        .await
        .expect("finish"));
    // Its own instance's release takes only its own.
    let (requeued, _) = db::jobs::release_running(&app.state.db, Release::Instance("alive node"))
        .await
        .expect("release");
    assert_eq!(requeued, 1);
}

/// Several nodes starting at once on one empty database: exactly one loads the demo set.
#[tokio::test]
async fn nodes_starting_together_on_an_empty_database_load_the_demo_once() {
    let app = TestApp::new().await;
    let (a, b, c) = tokio::join!(
        horseback::server::load_demo(&app.state),
        horseback::server::load_demo(&app.state),
        horseback::server::load_demo(&app.state),
    );
    let loaded: Vec<usize> = [a, b, c].into_iter().map(|r| r.expect("load")).collect();
    assert_eq!(loaded.iter().filter(|n| **n > 0).count(), 1, "{loaded:?}");
    assert_eq!(
        app.count("horses").await as usize,
        loaded.iter().sum::<usize>()
    );
}

/// `--workers 0`: the node is ready (it serves HTTP) and runs no job.
#[tokio::test]
async fn a_node_without_workers_is_ready_and_leaves_the_jobs_to_others() {
    let app = TestApp::new().await;
    let pool = WorkerPool::start(app.state.db.clone(), app.state.queue.clone(), 0);
    let horse = app.horse("Http only", "Arabian", 420.0).await;
    let a = app
        .send(
            axum::http::Request::post(format!("/api/v1/horses/{horse}/trials"))
                .header("content-type", "text/csv")
                .body(axum::body::Body::from(synth_csv(7, "Arabian", 420.0)))
                .expect("request"),
        )
        .await;
    assert_eq!(a.status.as_u16(), 202, "{}", a.text());
    let r = app.get("/readyz").await;
    assert_eq!(r.status.as_u16(), 200, "{}", r.text());
    tokio::time::sleep(Duration::from_millis(300)).await;
    let trial = a.json()["trial_id"].as_str().expect("id").to_string();
    assert_eq!(
        app.get(&format!("/api/v1/trials/{trial}")).await.json()["status"],
        "queued"
    );
    pool.shutdown(Duration::from_secs(1)).await;
}

/// PostgreSQL: a claim takes no write lock, so a recompute that a storing transaction found
/// waiting (and so queued none) must not start before that store commits, or it would read
/// a population without the stored result (`db::jobs::enqueue_recompute_in` locks its row).
#[tokio::test]
async fn a_waiting_recompute_that_a_store_counts_on_is_not_claimed_before_the_store_commits() {
    let dir = tempfile::tempdir().expect("temp dir");
    let url = crate::api_helpers::test_database_url(&dir).await;
    let pool = db::connect(&url, 4).await.expect("connect");
    db::migrate(&pool).await.expect("migrate");
    if db::Backend::of(&pool) != db::Backend::Postgres {
        eprintln!(
            "skipped: PostgreSQL only (on SQLite the write lock orders any claim after the store)"
        );
        return;
    }
    let arab = ["arab".to_string()];
    assert_eq!(
        db::jobs::enqueue_recompute(&pool, &arab)
            .await
            .expect("queue"),
        1
    );
    let mut store = db::begin_write(&pool).await.expect("a store's transaction");
    let queued = db::jobs::enqueue_recompute_in(&mut store, &arab, &db::now())
        .await
        .expect("queue in");
    assert_eq!(
        queued, 0,
        "the waiting recompute is found, and none is added"
    );
    // Another node's claim passes it over while the store is open, without waiting...
    let claimed =
        tokio::time::timeout(Duration::from_secs(5), db::jobs::claim(&pool, "other-node"))
            .await
            .expect("the claim does not wait for the store")
            .expect("claim");
    assert_eq!(
        claimed, None,
        "the recompute started before the result it must cover was visible"
    );
    store.commit().await.expect("commit");
    // ...and takes it once the store is committed.
    let claimed = db::jobs::claim(&pool, "other-node")
        .await
        .expect("claim")
        .expect("the recompute");
    assert_eq!(claimed.subject.as_deref(), Some("arab"));
}

/// A running recompute reads the waiting recomputes, then the population, and at its end
/// marks the ones it read done (`finish_covered`). A store that commits between that read of
/// the population and that mark, and counts on one of them, is in no recompute, so that one
/// must stay queued and run; one that no store touched is covered. Both backends.
#[tokio::test]
async fn a_waiting_recompute_that_a_store_counts_on_after_a_recompute_read_it_stays_queued() {
    let dir = tempfile::tempdir().expect("temp dir");
    let url = crate::api_helpers::test_database_url(&dir).await;
    let pool = db::connect(&url, 4).await.expect("connect");
    db::migrate(&pool).await.expect("migrate");
    let arab = ["arab".to_string()];
    let queued = db::jobs::enqueue_recompute(&pool, &["arab".to_string(), "haflinger".to_string()])
        .await
        .expect("queue");
    assert_eq!(queued, 2);
    // The running recompute's read of what waits (its read of the population follows).
    let read = db::jobs::queued_recomputes(&pool)
        .await
        .expect("read the waiting");
    assert_eq!(read.len(), 2);
    // A store after that read counts on the arab recompute instead of queueing its own.
    let mut store = db::begin_write(&pool).await.expect("a store's transaction");
    let added = db::jobs::enqueue_recompute_in(&mut store, &arab, &db::now())
        .await
        .expect("queue in");
    assert_eq!(
        added, 0,
        "the waiting recompute is found, and none is added"
    );
    store.commit().await.expect("commit");
    // The recompute ends: the untouched haflinger job is covered, the arab one is not.
    let marked = db::jobs::finish_covered(&pool, &read, "node-a")
        .await
        .expect("finish covered");
    assert_eq!(
        marked, 1,
        "only the recompute no store touched after the read is covered"
    );
    let left = db::jobs::queued_recomputes(&pool)
        .await
        .expect("read again");
    assert_eq!(left.len(), 1, "the arab recompute still waits: {left:?}");
    assert_eq!(left[0].subject.as_deref(), Some("arab"));
    // A recompute that reads it now covers it (nothing touched it since).
    assert_eq!(
        db::jobs::finish_covered(&pool, &left, "node-a")
            .await
            .expect("finish"),
        1
    );
    assert!(db::jobs::queued_recomputes(&pool)
        .await
        .expect("read")
        .is_empty());
}

/// A breed's recompute writes its predictions many rows per statement
/// (`db::predictions::replace_for`): 451 horses of one breed, more than one statement's rows
/// in each of its transactions, get one prediction each, on both backends, the first time
/// (inserts) and again (the rows replaced), with a horse deleted in between left out.
#[tokio::test]
async fn a_recompute_over_hundreds_of_horses_gives_each_one_prediction() {
    let app = TestApp::new().await;
    // One measured horse gives the breed a template for the others' predictions.
    let measured = app.horse("Measured", "Thoroughbred", 500.0).await;
    app.upload_generated(
        &measured,
        &horseback::synth::SynthParams::new(1, "Thoroughbred", 500.0),
    )
    .await;
    app.run_jobs().await;
    app.many_horses(450, |_| "Thoroughbred").await;
    let key = horseback::model::reference::breed_key("Thoroughbred");
    let per_horse = "SELECT count(*) FROM horses h WHERE (SELECT count(*) FROM predictions p WHERE p.horse_id = h.id) = 1";
    for round in 0..2 {
        if round == 1 {
            let gone: String = sqlx::query_scalar("SELECT id FROM horses WHERE name = 'Horse 000'")
                .fetch_one(&app.state.db)
                .await
                .expect("a horse");
            assert!(
                db::horses::delete(&app.state.db, &gone.parse().expect("a horse id"))
                    .await
                    .expect("delete")
            );
        }
        db::jobs::enqueue_recompute(&app.state.db, std::slice::from_ref(&key))
            .await
            .expect("enqueue");
        horseback::jobs::run_until_idle(&app.state.db, &app.state.queue)
            .await
            .expect("run the recompute");
        let horses = 451 - round;
        let with_one: i64 = sqlx::query_scalar(per_horse)
            .fetch_one(&app.state.db)
            .await
            .expect("count");
        assert_eq!(
            with_one, horses,
            "round {round}: horses with exactly one prediction"
        );
        assert_eq!(
            app.count("predictions").await,
            horses,
            "round {round}: no prediction without its horse"
        );
    }
}
