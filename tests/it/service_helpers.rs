//! The real binary over real TCP: start `horseback serve` on port 0 (the bound address is
//! read from its stdout, so there is no waiting for a port), a minimal HTTP/1.1 client,
//! SIGTERM and SIGKILL.
//!
//! Access: `Server::start` makes an admin token with `horseback token create` before it
//! starts the server ([`Server::token`]), and every request sends it; use
//! [`Server::request_as`] for another token or none.

#![allow(dead_code)]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde_json::Value;

/// A running `horseback serve`.
pub struct Server {
    child: Child,
    pub addr: String,
    /// An admin token of the server's database (sent by `request`).
    pub token: String,
}

/// Make a token on the database file `db` with the real binary; returns its text.
pub fn create_token(db: &Path, role: &str, name: &str) -> String {
    create_token_at(&format!("sqlite://{}", db.display()), role, name)
}

/// Make a token on the database at `url` with the real binary; returns its text.
pub fn create_token_at(url: &str, role: &str, name: &str) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_horseback"))
        .args([
            "token",
            "create",
            "--role",
            role,
            "--name",
            name,
            "--database-url",
            url,
        ])
        .output()
        .expect("run horseback token create");
    assert!(
        out.status.success(),
        "horseback token create failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .expect("the token is text")
        .trim()
        .to_string()
}

/// An HTTP answer.
#[derive(Debug)]
pub struct Reply {
    pub status: u16,
    pub headers: Vec<(String, String)>,
    pub body: Vec<u8>,
}

impl Reply {
    pub fn json(&self) -> Value {
        serde_json::from_slice(&self.body)
            .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(&self.body)))
    }

    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }

    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }
}

impl Server {
    /// Start the binary on `db` (a file path), without the demo set, and wait for the
    /// line that names the bound address (at most 60 s).
    pub fn start(db: &Path, workers: usize) -> Server {
        Server::launch(db, workers, None, &[])
    }

    /// [`Server::start`] with these environment variables set for the server (its
    /// settings, such as `HORSEBACK_CENTRE_NAME`).
    pub fn start_with_env(db: &Path, workers: usize, env: &[(&str, &str)]) -> Server {
        Server::launch(db, workers, None, env)
    }

    /// [`Server::start`], with every file the server writes limited to `max_file_bytes`
    /// (`RLIMIT_FSIZE`, through util-linux's `prlimit`) and `SIGXFSZ` ignored, so that a
    /// write past the limit fails with `EFBIG`, which SQLite reports as `SQLITE_IOERR`:
    /// a disk that fails to write. Its stderr is dropped (a log file past the limit would
    /// fail the same way).
    pub fn start_with_file_limit(db: &Path, workers: usize, max_file_bytes: u64) -> Server {
        Server::launch(db, workers, Some(max_file_bytes), &[])
    }

    /// Start the binary on the database at `url` (any backend) with this admin token.
    pub fn start_at(url: &str, token: &str, workers: usize) -> Server {
        Server::launch_at(url, token.to_string(), workers, None, &[])
    }

    fn launch(
        db: &Path,
        workers: usize,
        max_file_bytes: Option<u64>,
        env: &[(&str, &str)],
    ) -> Server {
        let token = create_token(db, "admin", &format!("test admin {}", uuid::Uuid::new_v4()));
        let url = format!("sqlite://{}", db.display());
        Server::launch_at(&url, token, workers, max_file_bytes, env)
    }

    fn launch_at(
        url: &str,
        token: String,
        workers: usize,
        max_file_bytes: Option<u64>,
        env: &[(&str, &str)],
    ) -> Server {
        let bin = env!("CARGO_BIN_EXE_horseback");
        let mut command = match max_file_bytes {
            None => Command::new(bin),
            Some(limit) => {
                // An ignored signal stays ignored across exec.
                let mut c = Command::new("sh");
                c.args(["-c", r#"trap '' XFSZ; exec prlimit --fsize="$0" "$@""#])
                    .arg(limit.to_string())
                    .arg(bin);
                c
            }
        };
        command
            .args([
                "serve",
                "--database-url",
                url,
                "--bind",
                "127.0.0.1:0",
                "--no-demo",
                "--workers",
            ])
            .arg(workers.to_string())
            // A short lease: a killed server's jobs run again 3 s after it stopped reporting.
            .args([
                "--shutdown-grace-s",
                "10",
                "--log",
                "warn",
                "--job-lease-s",
                "3",
            ])
            .envs(env.iter().copied())
            .stdout(Stdio::piped())
            .stderr(if max_file_bytes.is_some() {
                Stdio::null()
            } else {
                Stdio::inherit()
            });
        let mut child = command.spawn().expect("start horseback serve");
        let stdout = child.stdout.take().expect("stdout");
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if let Some(addr) = line.strip_prefix("horseback listening on http://") {
                    let _ = tx.send(addr.trim().to_string());
                }
            }
        });
        let addr = match rx.recv_timeout(Duration::from_secs(60)) {
            Ok(a) => a,
            Err(_) => {
                let _ = child.kill();
                panic!(
                    "horseback serve did not print its address within 60 s: {:?}",
                    child.wait()
                );
            }
        };
        Server { child, addr, token }
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// One request on a fresh connection (`Connection: close`).
    pub fn request(
        &self,
        method: &str,
        path: &str,
        content_type: Option<&str>,
        body: &[u8],
    ) -> Reply {
        let auth = format!("Bearer {}", self.token);
        self.request_as(
            method,
            path,
            content_type,
            body,
            &[("Authorization", &auth)],
        )
    }

    /// One request with these extra headers only (no token unless they carry one).
    pub fn request_as(
        &self,
        method: &str,
        path: &str,
        content_type: Option<&str>,
        body: &[u8],
        headers: &[(&str, &str)],
    ) -> Reply {
        let mut s = TcpStream::connect(&self.addr).expect("connect");
        s.set_read_timeout(Some(Duration::from_secs(60)))
            .expect("timeout");
        let mut head = format!(
            "{method} {path} HTTP/1.1\r\nHost: {}\r\nConnection: close\r\nContent-Length: {}\r\n",
            self.addr,
            body.len()
        );
        if let Some(ct) = content_type {
            head.push_str(&format!("Content-Type: {ct}\r\n"));
        }
        for (k, v) in headers {
            head.push_str(&format!("{k}: {v}\r\n"));
        }
        head.push_str("\r\n");
        s.write_all(head.as_bytes()).expect("write head");
        s.write_all(body).expect("write body");
        let mut raw = Vec::new();
        s.read_to_end(&mut raw).expect("read reply");
        parse_reply(&raw)
    }

    pub fn get(&self, path: &str) -> Reply {
        self.request("GET", path, None, b"")
    }

    /// POST a horse (the answer must be 201); its id.
    pub fn create_horse(&self, name: &str, breed: &str, mass_kg: f64) -> String {
        let body = serde_json::json!({"name": name, "breed": breed, "mass_kg": mass_kg});
        let h = self.request(
            "POST",
            "/api/v1/horses",
            Some("application/json"),
            body.to_string().as_bytes(),
        );
        assert_eq!(h.status, 201, "{}", h.text());
        h.json()["id"].as_str().expect("id").to_string()
    }

    /// GET a trial list (`path`, at most 500) until every trial in it is done or failed
    /// (at most `timeout`); its items.
    pub fn wait_trials_finished(&self, path: &str, timeout: Duration) -> Vec<Value> {
        let start = Instant::now();
        loop {
            let page = self.get(&format!("{path}?limit=500")).json();
            let items = page["items"].as_array().expect("items").clone();
            if items
                .iter()
                .all(|t| t["status"] == "done" || t["status"] == "failed")
            {
                return items;
            }
            assert!(
                start.elapsed() < timeout,
                "trials of {path} unfinished after {timeout:?}"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// GET a job until it is done or failed (at most `timeout`).
    pub fn wait_job(&self, job_id: &str, timeout: Duration) -> Value {
        let start = Instant::now();
        loop {
            let j = self.get(&format!("/api/v1/jobs/{job_id}")).json();
            if j["status"] == "done" || j["status"] == "failed" {
                return j;
            }
            assert!(
                start.elapsed() < timeout,
                "job {job_id} still {} after {timeout:?}",
                j["status"]
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// SIGKILL: no chance to clean up.
    pub fn kill9(mut self) {
        self.child.kill().expect("SIGKILL");
        self.child.wait().expect("reap");
    }

    /// SIGTERM, then wait for the exit (at most 60 s).
    pub fn terminate(mut self) -> ExitStatus {
        let status = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status()
            .expect("run kill");
        assert!(status.success(), "kill -TERM failed");
        let start = Instant::now();
        loop {
            if let Some(s) = self.child.try_wait().expect("wait") {
                return s;
            }
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "the server did not stop within 60 s of SIGTERM"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

fn parse_reply(raw: &[u8]) -> Reply {
    let split = raw
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("end of the head");
    let head = String::from_utf8_lossy(&raw[..split]).into_owned();
    let mut lines = head.split("\r\n");
    let status_line = lines.next().expect("status line");
    let status: u16 = status_line
        .split(' ')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .expect("status code");
    let headers: Vec<(String, String)> = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect();
    let rest = &raw[split + 4..];
    let chunked = headers.iter().any(|(k, v)| {
        k.eq_ignore_ascii_case("transfer-encoding") && v.eq_ignore_ascii_case("chunked")
    });
    let body = if chunked {
        dechunk(rest)
    } else {
        rest.to_vec()
    };
    Reply {
        status,
        headers,
        body,
    }
}

fn dechunk(mut rest: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    loop {
        let eol = rest
            .windows(2)
            .position(|w| w == b"\r\n")
            .expect("chunk size line");
        let size = usize::from_str_radix(String::from_utf8_lossy(&rest[..eol]).trim(), 16)
            .expect("chunk size");
        rest = &rest[eol + 2..];
        if size == 0 {
            return out;
        }
        out.extend_from_slice(&rest[..size]);
        rest = &rest[size + 2..];
    }
}

/// Start the binary on `db` with stderr to a file; returns the child, its address and
/// the stderr file's path.
pub(crate) fn spawn_logged(
    db: &Path,
    extra: &[&str],
) -> (std::process::Child, String, std::path::PathBuf) {
    let err_path = db.with_extension(format!("stderr{}", uuid::Uuid::new_v4().simple()));
    let err = std::fs::File::create(&err_path).expect("stderr file");
    let mut child = Command::new(env!("CARGO_BIN_EXE_horseback"))
        .args([
            "serve",
            "--database-url",
            &format!("sqlite://{}", db.display()),
            "--bind",
            "127.0.0.1:0",
            "--no-demo",
            "--workers",
            "1",
        ])
        .args(extra)
        .env_remove("RUST_LOG")
        .env_remove("HORSEBACK_LOG")
        .stdout(Stdio::piped())
        .stderr(Stdio::from(err))
        .spawn()
        .expect("start");
    let mut lines = BufReader::new(child.stdout.take().expect("stdout")).lines();
    let first = lines.next().expect("a first line").expect("text");
    let addr = first
        .strip_prefix("horseback listening on http://")
        .unwrap_or_else(|| panic!("the first stdout line is the address: {first}"))
        .to_string();
    std::thread::spawn(move || for _ in lines {});
    (child, addr, err_path)
}
pub(crate) fn stop(mut child: std::process::Child) {
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    for _ in 0..600 {
        if child.try_wait().expect("wait").is_some() {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
}

/// A bare HTTP/1.1 client (status, headers, body text).
pub(crate) struct ServerAt {
    pub(crate) addr: String,
}

impl ServerAt {
    pub(crate) fn call(
        &self,
        method: &str,
        path: &str,
        headers: &[(&str, &str)],
        body: &[u8],
    ) -> (u16, Vec<(String, String)>, String) {
        use std::io::Write;
        let mut s = std::net::TcpStream::connect(&self.addr).expect("connect");
        s.set_read_timeout(Some(Duration::from_secs(60)))
            .expect("timeout");
        let mut head = format!(
            "{method} {path} HTTP/1.1\r\nHost: {}\r\nConnection: close\r\nContent-Length: {}\r\n",
            self.addr,
            body.len()
        );
        for (k, v) in headers {
            head.push_str(&format!("{k}: {v}\r\n"));
        }
        head.push_str("\r\n");
        s.write_all(head.as_bytes()).expect("write");
        s.write_all(body).expect("write");
        let mut raw = Vec::new();
        s.read_to_end(&mut raw).expect("read");
        let text = String::from_utf8_lossy(&raw).into_owned();
        let (head, body) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
        let mut lines = head.lines();
        let status = lines
            .next()
            .and_then(|l| l.split(' ').nth(1))
            .and_then(|c| c.parse().ok())
            .expect("status");
        let headers = lines
            .filter_map(|l| l.split_once(':'))
            .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
            .collect();
        (status, headers, body.to_string())
    }
}
