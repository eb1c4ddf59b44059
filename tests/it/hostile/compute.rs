//! Work that must not outlive its request, measured from outside the real binary
//! (`/proc/<pid>/stat`): the model endpoints' inputs are bounded, they share the workers'
//! compute pool (a full pool answers 503), and a fit given up stops at once.

use std::io::Write;
use std::net::TcpStream;
use std::time::{Duration, Instant};

use super::{healthz, read_answer};
use crate::service_helpers::Server;

/// The CPU time the process has used so far, all its threads, in seconds
/// (`/proc/<pid>/stat`: utime and stime, in clock ticks).
pub fn cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .expect("the server's /proc/<pid>/stat");
    // After the command's closing parenthesis: field 3 (state) onwards.
    let rest = &stat[stat.rfind(')').expect("the command") + 2..];
    let fields: Vec<&str> = rest.split(' ').collect();
    let ticks = |i: usize| fields[i].parse::<f64>().expect("a tick count");
    (ticks(11) + ticks(12)) / clock_ticks_per_second()
}

fn clock_ticks_per_second() -> f64 {
    std::process::Command::new("getconf")
        .arg("CLK_TCK")
        .output()
        .ok()
        .and_then(|o| String::from_utf8_lossy(&o.stdout).trim().parse().ok())
        .unwrap_or(100.0)
}

/// The cores the process kept busy over `window` from now.
fn cores_busy(pid: u32, window: Duration) -> f64 {
    let before = cpu_seconds(pid);
    std::thread::sleep(window);
    (cpu_seconds(pid) - before) / window.as_secs_f64()
}

/// A `/fit` body of `n` samples: joint forces with harmonics, and a noisy measured force
/// that keeps every start iterating (the thesis's model, so that any mean is accepted).
/// Numbers are whole newtons, so that a million samples fit within the body limit.
fn fit_body(n: usize) -> Vec<u8> {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut noise = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed % 200) as i64 - 100
    };
    let phase = |i: usize, k: f64| (k * i as f64 * std::f64::consts::TAU / n as f64).sin();
    let f1: Vec<i64> = (0..n)
        .map(|i| 1500 + (1400.0 * phase(i, 1.0)) as i64)
        .collect();
    let f2: Vec<i64> = (0..n)
        .map(|i| 900 + (800.0 * phase(i, 2.0)) as i64)
        .collect();
    let measured: Vec<i64> = (0..n).map(|_| 150 + noise()).collect();
    serde_json::json!({
        "fs_hz": 2000.0,
        "shoulder_jrf_n": f1,
        "hip_jrf_n": f2,
        "measured_back_force_n": measured,
        "back_model": "thesis",
    })
    .to_string()
    .into_bytes()
}

/// Send a `/fit` of `n` samples on a fresh connection and return the connection, its
/// answer unread.
fn send_fit(server: &Server, n: usize) -> TcpStream {
    let body = fit_body(n);
    let mut s = TcpStream::connect(&server.addr).expect("connect");
    let head = format!(
        "POST /api/v1/fit HTTP/1.1\r\nHost: {}\r\nAuthorization: Bearer {}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        server.addr, server.token, body.len()
    );
    s.write_all(head.as_bytes()).expect("head");
    // A server that refuses the body by its length answers and closes before all of it is
    // sent: the answer is still there to read.
    if let Err(e) = s.write_all(&body) {
        assert!(
            matches!(
                e.kind(),
                std::io::ErrorKind::BrokenPipe | std::io::ErrorKind::ConnectionReset
            ),
            "body: {e}"
        );
    }
    s
}

#[test]
fn four_fits_of_a_million_samples_are_refused_and_leave_the_cpu_idle_within_a_second() {
    let dir = tempfile::tempdir().expect("temp dir");
    let server = Server::start_with_env(
        &dir.path().join("fit.db"),
        1,
        &[("HORSEBACK_REQUEST_TIMEOUT_S", "5")],
    );
    let clients: Vec<_> = (0..4)
        .map(|_| send_fit(&server, 1_000_000))
        .collect::<Vec<_>>()
        .into_iter()
        .map(|s| std::thread::spawn(move || read_answer(s)))
        .collect();
    let statuses: Vec<u16> = clients
        .into_iter()
        .map(|c| c.join().expect("a client").0)
        .collect();
    std::thread::sleep(Duration::from_secs(1));
    let busy = cores_busy(server.pid(), Duration::from_secs(1));
    eprintln!("four fits of a million samples answered {statuses:?}; 1-2 s later the server kept {busy:.2} cores busy");
    assert!(
        busy < 0.15,
        "the fits went on computing after their answer: {busy:.2} cores busy"
    );
    assert_eq!(
        statuses, [413; 4],
        "more than a trial's stride is refused before a byte is parsed"
    );
    assert_eq!(healthz(&server.addr).0, 200);
}

#[test]
fn abandoned_fits_stop_computing_at_once() {
    let dir = tempfile::tempdir().expect("temp dir");
    let server = Server::start_with_env(
        &dir.path().join("abandon.db"),
        1,
        &[("HORSEBACK_COMPUTE_SLOTS", "2")],
    );
    // Two of the longest strides a request may send (most of a second of work each here),
    // whose clients give up a moment after sending them.
    let sent = Instant::now();
    let hogs: Vec<TcpStream> = (0..2).map(|_| send_fit(&server, 10_000)).collect();
    // Measured over a quarter of a second, so that a busy machine (the PostgreSQL suite
    // runs beside this one in CI) does not starve the sample into noise.
    std::thread::sleep(Duration::from_millis(120));
    let busy_before = cores_busy(server.pid(), Duration::from_millis(250));
    drop(hogs);
    let left = sent.elapsed();
    std::thread::sleep(Duration::from_millis(100));
    let busy_after = cores_busy(server.pid(), Duration::from_millis(500));
    eprintln!(
        "two fits kept {busy_before:.2} cores busy; their clients left {left:?} after sending them; \
         0.1-0.6 s after, the server kept {busy_after:.2} cores busy"
    );
    assert!(
        busy_before > 0.25,
        "the fits were computing: {busy_before:.2}"
    );
    assert!(
        busy_after < 0.15,
        "abandoned fits went on computing: {busy_after:.2} cores busy"
    );
    assert_eq!(healthz(&server.addr).0, 200);
}

#[tokio::test]
async fn a_full_compute_pool_answers_a_fit_503_with_retry_after() {
    let app = crate::api_helpers::TestApp::new()
        .queue(|q| q.compute_slots = 1)
        .await;
    // The one slot is taken (by a worker's computation, say) until released.
    let (release, held) = std::sync::mpsc::channel::<()>();
    let state = app.state.clone();
    let busy = tokio::spawn(async move { state.queue.compute.run(move || held.recv()).await });
    while app.state.queue.compute.free() > 0 {
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    let started = Instant::now();
    let body: serde_json::Value = serde_json::from_slice(&fit_body(64)).expect("JSON");
    let a = app.post_json("/api/v1/fit", &body).await;
    let waited = started.elapsed();
    assert_eq!(
        a.status,
        axum::http::StatusCode::SERVICE_UNAVAILABLE,
        "{}",
        a.text()
    );
    assert_eq!(a.header("retry-after"), Some("1"));
    assert!(
        waited >= Duration::from_millis(900),
        "it waited {waited:?} for a slot"
    );
    release.send(()).expect("release the slot");
    busy.await.expect("joined").expect("ran").expect("released");
    assert_eq!(
        app.post_json("/api/v1/fit", &body).await.status,
        axum::http::StatusCode::OK
    );
}
