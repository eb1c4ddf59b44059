//! Hostile input: malformed and malicious uploads (a manifest of cases through the router
//! and the real binary), oversized headers, formulas in text, parsers that must not panic;
//! and hostile clients against the real binary over TCP, measured from outside the process
//! (docs/RELIABILITY.md, "Hostile clients"): slow connections, work that must not outlive
//! its request, uploads within a memory budget. The TCP helpers here serve the files of
//! this folder.

mod cases;
mod compute;
mod connections;
mod csv_export;
mod headers;
mod manifest;
mod parsers;
mod upload_memory;

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

/// One `GET /healthz` on a fresh connection; its status and how long the answer took.
pub fn healthz(addr: &str) -> (u16, Duration) {
    let started = Instant::now();
    let mut s = TcpStream::connect(addr).expect("connect for /healthz");
    s.set_read_timeout(Some(Duration::from_secs(10)))
        .expect("timeout");
    s.write_all(
        format!("GET /healthz HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n").as_bytes(),
    )
    .expect("send /healthz");
    let mut raw = Vec::new();
    let _ = s.read_to_end(&mut raw);
    let text = String::from_utf8_lossy(&raw);
    let status = text
        .split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    (status, started.elapsed())
}

/// The status and `Retry-After` of the answer on `s` (read to its end).
pub fn read_answer(mut s: TcpStream) -> (u16, Option<String>) {
    s.set_read_timeout(Some(Duration::from_secs(120)))
        .expect("timeout");
    let mut raw = Vec::new();
    let _ = s.read_to_end(&mut raw);
    let text = String::from_utf8_lossy(&raw);
    let status = text
        .split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    let retry = text.lines().find_map(|l| {
        l.to_ascii_lowercase()
            .strip_prefix("retry-after:")
            .map(|v| v.trim().to_string())
    });
    (status, retry)
}
