//! Hostile clients against the real binary over TCP, measured from outside the process
//! (docs/RELIABILITY.md, "Hostile clients"): connections held by slow clients, and what
//! the server's process holds meanwhile (`/proc/<pid>`).
//!
//! The servers are configured by environment variables, so that a binary without a
//! setting starts all the same with its defaults (and fails the test on behaviour).

use std::io::{ErrorKind, Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

use super::healthz;
use crate::service_helpers::Server;

/// The number of file descriptors the process holds (sockets, the database, pipes).
pub fn open_fds(pid: u32) -> usize {
    std::fs::read_dir(format!("/proc/{pid}/fd"))
        .map(|d| d.count())
        .unwrap_or(0)
}

/// Whether the server closed this connection (EOF or a reset), without blocking.
fn closed_by_server(s: &mut TcpStream) -> bool {
    let mut buf = [0u8; 512];
    match s.read(&mut buf) {
        Ok(0) => true,
        Ok(_) => false,
        Err(e) if e.kind() == ErrorKind::WouldBlock => false,
        Err(_) => true,
    }
}

#[test]
fn slow_header_clients_are_cut_off_capped_and_do_not_lock_out_healthz() {
    let dir = tempfile::tempdir().expect("temp dir");
    let server = Server::start_with_env(
        &dir.path().join("slow.db"),
        1,
        &[
            ("HORSEBACK_HEADER_READ_TIMEOUT_S", "2"),
            ("HORSEBACK_MAX_CONNECTIONS", "100"),
        ],
    );
    let fds_before = open_fds(server.pid());
    // 500 clients, each sending its request head one header line per second, never ending it.
    let mut slow: Vec<Option<TcpStream>> = (0..500)
        .map(|_| {
            let mut s = TcpStream::connect(&server.addr).expect("connect");
            s.write_all(b"GET /healthz HTTP/1.1\r\n")
                .expect("first line");
            s.set_nonblocking(true).expect("non-blocking");
            Some(s)
        })
        .collect();
    let started = Instant::now();
    let mut closed_at = vec![None; slow.len()];
    let (mut most_fds, mut slowest_healthz) = (0, Duration::ZERO);
    let mut tick = 0;
    while started.elapsed() < Duration::from_secs(8) {
        for (i, conn) in slow.iter_mut().enumerate() {
            let Some(s) = conn else { continue };
            let gone = closed_by_server(s)
                || s.write_all(format!("X-Slow-{tick}: a\r\n").as_bytes())
                    .is_err_and(|e| e.kind() != ErrorKind::WouldBlock);
            if gone {
                closed_at[i] = Some(started.elapsed());
                *conn = None;
            }
        }
        most_fds = most_fds.max(open_fds(server.pid()));
        let (status, took) = healthz(&server.addr);
        assert_eq!(status, 200, "/healthz under 500 slow clients");
        slowest_healthz = slowest_healthz.max(took);
        tick += 1;
        std::thread::sleep(Duration::from_millis(500));
    }
    let still_open = closed_at.iter().filter(|c| c.is_none()).count();
    let latest = closed_at
        .iter()
        .flatten()
        .max()
        .copied()
        .unwrap_or_default();
    eprintln!(
        "500 slow-header clients: {still_open} still open after 8 s, the last closed at {latest:?}; \
         server fds at most {most_fds} (before: {fds_before}); slowest /healthz {slowest_healthz:?}"
    );
    assert_eq!(
        still_open, 0,
        "every slow client is cut off by the 2 s header timeout"
    );
    assert!(
        latest < Duration::from_secs(6),
        "the last slow client was closed at {latest:?}"
    );
    assert!(
        most_fds <= fds_before + 100 + 16,
        "the server held {most_fds} descriptors for at most 100 connections (before: {fds_before})"
    );
    assert!(
        slowest_healthz < Duration::from_secs(1),
        "/healthz took {slowest_healthz:?}"
    );
}

#[test]
fn an_idle_keep_alive_connection_is_closed_after_the_header_timeout() {
    let dir = tempfile::tempdir().expect("temp dir");
    let server = Server::start_with_env(
        &dir.path().join("idle.db"),
        1,
        &[("HORSEBACK_HEADER_READ_TIMEOUT_S", "2")],
    );
    let mut s = TcpStream::connect(&server.addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(15)))
        .expect("timeout");
    s.write_all(format!("GET /healthz HTTP/1.1\r\nHost: {}\r\n\r\n", server.addr).as_bytes())
        .expect("request");
    let mut buf = [0u8; 4096];
    let n = s.read(&mut buf).expect("answer");
    assert!(String::from_utf8_lossy(&buf[..n]).starts_with("HTTP/1.1 200"));
    let answered = Instant::now();
    // Nothing more is sent: the server should close the connection by itself.
    let closed = loop {
        match s.read(&mut buf) {
            Ok(0) | Err(_) => break answered.elapsed(),
            Ok(_) => continue,
        }
    };
    eprintln!("an idle keep-alive connection was closed {closed:?} after its answer");
    assert!(
        closed >= Duration::from_millis(1500) && closed < Duration::from_secs(5),
        "closed {closed:?} after the answer; the timeout is 2 s"
    );
}
