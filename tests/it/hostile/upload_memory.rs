//! Uploads within a memory budget: sixteen zip bombs sent at once to the real binary, its
//! peak resident memory read from `/proc/<pid>/status`.

use std::io::Write;
use std::net::TcpStream;

use super::{healthz, read_answer};
use crate::service_helpers::Server;

/// The process's peak resident memory so far (`VmHWM`), bytes.
pub fn peak_rss_bytes(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status"))
        .expect("the server's /proc/<pid>/status");
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        .expect("VmHWM in kB")
        * 1024
}

/// A phone app's zip export whose one sensor file unpacks to 300 MiB of zeros (a few
/// hundred KB packed).
fn zip_bomb() -> Vec<u8> {
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .large_file(true);
    w.start_file("TotalAcceleration.csv", options)
        .expect("a zip in memory");
    let zeros = vec![0u8; 1 << 20];
    for _ in 0..300 {
        w.write_all(&zeros).expect("a zip in memory");
    }
    w.finish().expect("a zip in memory").into_inner()
}

/// The most the server may hold at its peak here, bytes: 600 MB. A bomb is
/// refused within the first MiB it unpacks (`ingest::imu::archive` reads each file as it
/// is unpacked, and looks for its header in its first MiB), and the budget lets no more
/// uploads hold memory at once than it has room for.
const PEAK_BOUND_BYTES: u64 = 600 << 20;

#[test]
fn sixteen_zip_bombs_at_once_cost_the_server_about_one_bomb() {
    let dir = tempfile::tempdir().expect("temp dir");
    let server = Server::start(&dir.path().join("bombs.db"), 1);
    let horse = server.create_horse("Bombed", "Arabian", 450.0);
    let bomb = std::sync::Arc::new(zip_bomb());
    let path = format!("/api/v1/horses/{horse}/trials?kind=imu");
    let before = peak_rss_bytes(server.pid());
    let clients: Vec<_> = (0..16)
        .map(|_| {
            let (bomb, path, addr, token) = (bomb.clone(), path.clone(), server.addr.clone(), server.token.clone());
            std::thread::spawn(move || {
                let mut s = TcpStream::connect(&addr).expect("connect");
                let head = format!(
                    "POST {path} HTTP/1.1\r\nHost: {addr}\r\nAuthorization: Bearer {token}\r\nContent-Type: application/zip\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
                    bomb.len()
                );
                s.write_all(head.as_bytes()).expect("head");
                s.write_all(&bomb).expect("body");
                read_answer(s)
            })
        })
        .collect();
    let answers: Vec<(u16, Option<String>)> = clients
        .into_iter()
        .map(|c| c.join().expect("a client"))
        .collect();
    let peak = peak_rss_bytes(server.pid());
    let refused = answers.iter().filter(|(s, _)| *s == 422).count();
    let busy = answers.iter().filter(|(s, _)| *s == 503).count();
    eprintln!(
        "16 zip bombs of {} KB (300 MiB unpacked): {refused} refused as too large (422), {busy} asked to retry (503); \
         server peak RSS {} MB (before: {} MB)",
        bomb.len() >> 10,
        peak >> 20,
        before >> 20
    );
    for (status, retry) in &answers {
        assert!(
            *status == 422 || *status == 503,
            "a bomb was answered {status}"
        );
        if *status == 503 {
            assert!(retry.is_some(), "a 503 without Retry-After");
        }
    }
    assert!(refused >= 1, "at least one bomb was read and refused");
    assert!(
        peak < PEAK_BOUND_BYTES,
        "the server's peak RSS was {} MB",
        peak >> 20
    );
    assert_eq!(healthz(&server.addr).0, 200);
}
