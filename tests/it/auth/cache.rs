//! Verified tokens kept in memory: a token in steady use is looked up at most once a
//! second, and a revoked one stops within that second on every node: at once when it is
//! revoked through the node itself or (on PostgreSQL) through any node, within a second
//! when another process revokes it on SQLite (the CLI). Against the real binary over TCP.

use std::time::{Duration, Instant};

use crate::api_helpers::{fresh_postgres_schema, postgres_base_url};
use crate::service_helpers::{create_token_at, Server};

/// A counter of `/metrics`.
fn counter(server: &Server, name: &str) -> u64 {
    let text = server.get("/metrics").text();
    text.lines()
        .find_map(|l| l.strip_prefix(name).and_then(|v| v.trim().parse().ok()))
        .unwrap_or_else(|| panic!("{name} is not in /metrics:\n{text}"))
}

/// A new token of `role` made through the API; its id and text.
fn api_token(server: &Server, name: &str) -> (String, String) {
    let body = serde_json::json!({"name": name, "role": "editor"}).to_string();
    let r = server.request(
        "POST",
        "/api/v1/tokens",
        Some("application/json"),
        body.as_bytes(),
    );
    assert_eq!(r.status, 201, "{}", r.text());
    let v = r.json();
    (
        v["id"].as_str().expect("id").to_string(),
        v["token"].as_str().expect("token").to_string(),
    )
}

fn status_with(server: &Server, token: &str) -> u16 {
    let auth = format!("Bearer {token}");
    server
        .request_as(
            "GET",
            "/api/v1/horses",
            None,
            b"",
            &[("Authorization", &auth)],
        )
        .status
}

/// Ask `server` with `token` until it is refused (at most 5 s); how long that took.
fn refused_after(server: &Server, token: &str, since: Instant) -> Duration {
    loop {
        let status = status_with(server, token);
        if status == 401 {
            return since.elapsed();
        }
        assert_eq!(status, 200);
        assert!(
            since.elapsed() < Duration::from_secs(5),
            "a revoked token still signs in after 5 s"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn a_token_in_use_is_looked_up_once_a_second_and_stops_within_a_second_of_its_revocation() {
    let dir = tempfile::tempdir().expect("dir");
    let db = dir.path().join("cache.db");
    let url = format!("sqlite://{}", db.display());
    let server = Server::start(&db, 1);
    let (_, used) = api_token(&server, "in use");
    let (misses, hits) = (
        counter(&server, "horseback_token_cache_misses_total"),
        counter(&server, "horseback_token_cache_hits_total"),
    );
    let started = Instant::now();
    for _ in 0..100 {
        assert_eq!(status_with(&server, &used), 200);
    }
    let took = started.elapsed();
    // The /metrics reads above and below are the admin token's: one miss each at most.
    let misses = counter(&server, "horseback_token_cache_misses_total") - misses;
    let hits = counter(&server, "horseback_token_cache_hits_total") - hits;
    let most = 2 + took.as_secs() + 1;
    eprintln!("100 requests in {took:?}: {misses} lookups, {hits} answered from memory");
    assert!(
        misses <= most,
        "{misses} database lookups for 100 requests in {took:?}"
    );
    assert!(hits >= 100 - misses, "{hits} hits");

    // Revoked by another process (the CLI): refused within the second the token is kept.
    let revoked = Instant::now();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_horseback"))
        .args(["token", "revoke", "in use", "--database-url", &url])
        .output()
        .expect("run horseback token revoke");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let after = refused_after(&server, &used, revoked);
    eprintln!("revoked by the CLI: refused {after:?} after the revocation began");
    assert!(
        after < Duration::from_millis(1500),
        "refused only {after:?} after its revocation"
    );

    // Revoked through the node itself: refused by the next request.
    let (id, other) = api_token(&server, "revoked here");
    assert_eq!(status_with(&server, &other), 200);
    let r = server.request("DELETE", &format!("/api/v1/tokens/{id}"), None, b"");
    assert_eq!(r.status, 204);
    assert_eq!(
        status_with(&server, &other),
        401,
        "at once on the node that revoked it"
    );
}

#[test]
fn on_postgresql_a_token_revoked_through_one_node_stops_on_the_other_at_once() {
    let Some(base) = postgres_base_url() else {
        eprintln!("SKIPPED: HORSEBACK_TEST_POSTGRES_URL is not set (.ci/run starts a server)");
        return;
    };
    let url = tokio::runtime::Runtime::new()
        .expect("a runtime")
        .block_on(fresh_postgres_schema(&base));
    let admin = create_token_at(&url, "admin", "cache admin");
    let (a, b) = (
        Server::start_at(&url, &admin, 0),
        Server::start_at(&url, &admin, 0),
    );
    let (id, token) = api_token(&a, "two nodes");
    for _ in 0..5 {
        assert_eq!(status_with(&b, &token), 200);
    }
    let revoked = Instant::now();
    let r = a.request("DELETE", &format!("/api/v1/tokens/{id}"), None, b"");
    assert_eq!(r.status, 204);
    let after = refused_after(&b, &token, revoked);
    eprintln!("revoked through node A: node B refused it {after:?} later");
    assert!(
        after < Duration::from_millis(500),
        "node B refused it only {after:?} later"
    );
}
