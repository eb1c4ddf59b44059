//! Several `horseback serve` processes on one PostgreSQL database: two nodes
//! taking uploads (one of them HTTP-only, `--workers 0`), one node that only works (no
//! upload is sent to it), 300 uploads spread over the two, and one node killed with
//! `kill -9` twice while it runs jobs. Every accepted trial ends exactly once with one
//! result, and all nodes give the same match answer. Needs `HORSEBACK_TEST_POSTGRES_URL`
//! (`.ci/run` starts a server); skips, saying so, without it.

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use serde_json::{json, Value};

use super::api_helpers::{fresh_postgres_schema, postgres_base_url, synth_csv};
use super::service_helpers::{create_token_at, Server};

const BREEDS: [(&str, f64); 3] = [
    ("Quarter Horse", 500.0),
    ("Arabian", 420.0),
    ("Thoroughbred", 520.0),
];

/// Upload `seeds` spread over `nodes` (round robin, four at a time); the accepted ids.
fn upload(nodes: &[&Server], horses: &[String], seeds: std::ops::Range<u64>) -> Vec<String> {
    let seeds: Vec<u64> = seeds.collect();
    let mut accepted = Vec::new();
    std::thread::scope(|scope| {
        let handles: Vec<_> = seeds
            .chunks(seeds.len().div_ceil(4))
            .map(|chunk| {
                scope.spawn(move || {
                    chunk
                        .iter()
                        .map(|&seed| {
                            let i = seed as usize;
                            let (breed, mass) = BREEDS[i % BREEDS.len()];
                            let node = nodes[i % nodes.len()];
                            let a = node.request(
                                "POST",
                                &format!("/api/v1/horses/{}/trials", horses[i % horses.len()]),
                                Some("text/csv"),
                                synth_csv(5000 + seed, breed, mass).as_bytes(),
                            );
                            assert_eq!(
                                a.status,
                                202,
                                "upload {seed} to {}: {}",
                                node.addr,
                                a.text()
                            );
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
    accepted
}

/// Wait until some job is running on `node`'s database claimed by a process (so that a kill
/// finds work in flight); at most 20 s.
fn wait_for_running(node: &Server) {
    let deadline = Instant::now() + Duration::from_secs(20);
    while Instant::now() < deadline {
        let m = node.get("/metrics").text();
        if m.lines()
            .any(|l| l.starts_with("horseback_jobs{status=\"running\"}") && !l.ends_with(" 0"))
        {
            return;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn two_nodes_and_a_worker_node_on_postgres_share_300_uploads_through_two_kill_9s() {
    let Some(base) = postgres_base_url() else {
        eprintln!("SKIP: the multi-node test needs PostgreSQL (set HORSEBACK_TEST_POSTGRES_URL; .ci/run starts a server with scripts/pg_test_server.sh)");
        return;
    };
    let rt = tokio::runtime::Runtime::new().expect("runtime");
    let url = rt.block_on(fresh_postgres_schema(&base));
    let token = create_token_at(&url, "admin", "multi-node admin");
    let mut a = Server::start_at(&url, &token, 1);
    let b = Server::start_at(&url, &token, 0);
    let c = Server::start_at(&url, &token, 2);
    let horses: Vec<String> = (0..6)
        .map(|i| {
            let (breed, mass) = BREEDS[i % BREEDS.len()];
            b.create_horse(&format!("Herd {i}"), breed, mass)
        })
        .collect();

    let mut accepted: BTreeSet<String> = BTreeSet::new();
    for round in 0..3u64 {
        accepted.extend(upload(&[&a, &b], &horses, round * 100..round * 100 + 100));
        if round < 2 {
            wait_for_running(&a);
            a.kill9();
            a = Server::start_at(&url, &token, 1);
        }
    }
    assert_eq!(accepted.len(), 300);

    // Every accepted trial ends done, each with exactly one result and one finished job.
    let deadline = Instant::now() + Duration::from_secs(300);
    let trials: Vec<Value> = loop {
        let mut all = Vec::new();
        for h in &horses {
            all.extend(
                b.get(&format!("/api/v1/horses/{h}/trials?limit=500"))
                    .json()["items"]
                    .as_array()
                    .expect("items")
                    .clone(),
            );
        }
        let open = all
            .iter()
            .filter(|t| t["status"] == "queued" || t["status"] == "running")
            .count();
        if open == 0 {
            break all;
        }
        assert!(
            Instant::now() < deadline,
            "{open} trials still open after 300 s"
        );
        std::thread::sleep(Duration::from_millis(250));
    };
    let ids: BTreeSet<String> = trials
        .iter()
        .map(|t| t["id"].as_str().expect("id").to_string())
        .collect();
    assert_eq!(
        ids, accepted,
        "every accepted trial is listed, and nothing else"
    );
    for t in &trials {
        assert_eq!(t["status"], "done", "{t}");
    }
    let (results, done_jobs, rerun): (i64, i64, i64) = rt.block_on(async {
        let pool = horseback::db::connect(&url, 1).await.expect("connect");
        let counts = sqlx::query_as(
            "SELECT (SELECT count(*) FROM trial_results),
                    (SELECT count(*) FROM jobs WHERE trial_id IS NOT NULL AND status = 'done'),
                    (SELECT count(*) FROM jobs WHERE trial_id IS NOT NULL AND attempts > 1)",
        )
        .fetch_one(&pool)
        .await
        .expect("counts");
        let twice: Vec<String> = sqlx::query_scalar(
            "SELECT trial_id FROM jobs WHERE trial_id IS NOT NULL AND status = 'done'
             GROUP BY trial_id HAVING count(*) > 1",
        )
        .fetch_all(&pool)
        .await
        .expect("jobs done twice");
        assert!(twice.is_empty(), "trials processed twice: {twice:?}");
        counts
    });
    assert_eq!(results, 300, "one result per trial");
    assert_eq!(done_jobs, 300, "one finished job per trial");

    // Predictions settle (recomputes deduplicated across nodes), then every node answers a
    // match alike: each reloaded its candidates when another changed them.
    let deadline = Instant::now() + Duration::from_secs(120);
    eprintln!("multi-node: {rerun} trial jobs ran again after a kill (their lease ran out)");
    loop {
        let m = b.get("/metrics").text();
        let busy = m.lines().any(|l| {
            l.starts_with("horseback_recompute_jobs{status=\"queued\"}") && !l.ends_with(" 0")
        }) || m.lines().any(|l| {
            l.starts_with("horseback_recompute_jobs{status=\"running\"}") && !l.ends_with(" 0")
        });
        if !busy {
            break;
        }
        assert!(Instant::now() < deadline, "recomputes still pending: {m}");
        std::thread::sleep(Duration::from_millis(250));
    }
    let body = json!({"rider": {"mass_kg": 60}, "needs": {"require_sound": false}}).to_string();
    let answers: Vec<Value> = [&a, &b, &c]
        .iter()
        .map(|n| {
            let r = n.request(
                "POST",
                "/api/v1/matches",
                Some("application/json"),
                body.as_bytes(),
            );
            assert_eq!(r.status, 200, "{}: {}", n.addr, r.text());
            r.json()
        })
        .collect();
    assert!(
        answers[0]["items"]
            .as_array()
            .is_some_and(|m| !m.is_empty()),
        "{}",
        answers[0]
    );
    assert_eq!(answers[0], answers[1], "node A and node B answer alike");
    assert_eq!(answers[0], answers[2], "node A and node C answer alike");
    for n in [a, b, c] {
        n.terminate();
    }
}
