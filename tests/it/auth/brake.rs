//! The brake on failed sign-ins, against the real binary over TCP: guesses from one
//! address are answered 429 after its burst, a valid token (from another address, or one
//! just verified) is never slowed, and `X-Forwarded-For` counts only from a trusted proxy.

use std::time::{Duration, Instant};

use crate::service_helpers::Server;

/// A token of the right shape that signs no one in.
fn guessed_token() -> String {
    format!(
        "hb_{}{}",
        uuid::Uuid::new_v4().simple(),
        uuid::Uuid::new_v4().simple()
    )
}

#[test]
fn failed_sign_ins_are_braked_per_address_and_a_valid_token_is_not() {
    let dir = tempfile::tempdir().expect("temp dir");
    let server = Server::start_with_env(
        &dir.path().join("brake.db"),
        1,
        &[
            ("HORSEBACK_AUTH_BRAKE_BURST", "5"),
            ("HORSEBACK_AUTH_BRAKE_PER_MINUTE", "60"),
            // The test client stands for a TLS proxy in front of the node.
            ("HORSEBACK_TRUSTED_PROXY", "127.0.0.1"),
        ],
    );
    let valid = format!("Bearer {}", server.token);
    let (mut statuses, mut retry_after, mut slowest_valid) = (Vec::new(), None, Duration::ZERO);
    for _ in 0..40 {
        let guess = format!("Bearer {}", guessed_token());
        let r = server.request_as(
            "GET",
            "/api/v1/horses",
            None,
            b"",
            &[
                ("Authorization", &guess),
                ("X-Forwarded-For", "203.0.113.7"),
            ],
        );
        if r.status == 429 {
            retry_after = r.header("retry-after").map(str::to_string);
        }
        statuses.push(r.status);
        let started = Instant::now();
        let ok = server.request_as(
            "GET",
            "/api/v1/horses",
            None,
            b"",
            &[
                ("Authorization", &valid),
                ("X-Forwarded-For", "198.51.100.9"),
            ],
        );
        slowest_valid = slowest_valid.max(started.elapsed());
        assert_eq!(ok.status, 200, "a valid token from another address");
    }
    let refused = statuses.iter().filter(|s| **s == 401).count();
    let braked = statuses.iter().filter(|s| **s == 429).count();
    eprintln!("40 guesses from one address: {refused} × 401, {braked} × 429 (Retry-After {retry_after:?}); slowest valid request from another address {slowest_valid:?}");
    assert_eq!(refused, 5, "{statuses:?}");
    assert_eq!(braked, 35, "{statuses:?}");
    assert!(
        retry_after
            .as_deref()
            .and_then(|v| v.parse::<u64>().ok())
            .is_some_and(|s| (1..=60).contains(&s)),
        "{retry_after:?}"
    );
    assert!(slowest_valid < Duration::from_secs(1));
    // A valid token is not slowed from the braked address either: answered from memory,
    // and once that second is over (auth::tokens::CACHE_TTL), looked up again as a token
    // known to sign someone in.
    let same = server.request_as(
        "GET",
        "/api/v1/horses",
        None,
        b"",
        &[
            ("Authorization", &valid),
            ("X-Forwarded-For", "203.0.113.7"),
        ],
    );
    assert_eq!(same.status, 200);
    std::thread::sleep(horseback::auth::tokens::CACHE_TTL + Duration::from_millis(100));
    let later = server.request_as(
        "GET",
        "/api/v1/horses",
        None,
        b"",
        &[
            ("Authorization", &valid),
            ("X-Forwarded-For", "203.0.113.7"),
        ],
    );
    assert_eq!(
        later.status, 200,
        "a known token from the braked address after its second in memory"
    );

    // Sign-ins on the web page count the same way, from their own address.
    let login = |token: &str| {
        let body = format!("token={token}&next=%2F");
        server.request_as(
            "POST",
            "/login",
            Some("application/x-www-form-urlencoded"),
            body.as_bytes(),
            &[("X-Forwarded-For", "203.0.113.8")],
        )
    };
    let statuses: Vec<u16> = (0..8).map(|_| login(&guessed_token()).status).collect();
    assert_eq!(statuses, [401, 401, 401, 401, 401, 429, 429, 429]);

    let metrics = server.get("/metrics").text();
    let value = |name: &str| -> u64 {
        metrics
            .lines()
            .find_map(|l| l.strip_prefix(name).and_then(|v| v.trim().parse().ok()))
            .unwrap_or(0)
    };
    assert_eq!(value("horseback_auth_failures_total "), 10, "{metrics}");
    assert_eq!(value("horseback_auth_braked_total "), 38, "{metrics}");
}

#[test]
fn forwarded_for_is_ignored_unless_the_peer_is_a_trusted_proxy() {
    let dir = tempfile::tempdir().expect("temp dir");
    let server = Server::start_with_env(
        &dir.path().join("xff.db"),
        1,
        &[("HORSEBACK_AUTH_BRAKE_BURST", "3")],
    );
    let statuses: Vec<u16> = (0..6)
        .map(|i| {
            let guess = format!("Bearer {}", guessed_token());
            let xff = format!("192.0.2.{i}");
            server
                .request_as(
                    "GET",
                    "/api/v1/horses",
                    None,
                    b"",
                    &[("Authorization", &guess), ("X-Forwarded-For", &xff)],
                )
                .status
        })
        .collect();
    assert_eq!(
        statuses,
        [401, 401, 401, 429, 429, 429],
        "a client cannot choose its bucket"
    );
}
