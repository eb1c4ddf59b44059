//! The staff pages in a real browser: headless Chromium driven over WebDriver
//! (chromedriver, through `fantoccini`) against the real binary. A new user's path: add a
//! horse, upload a synthetic trial through the form, watch it finish, see its plot, run a
//! match and open the top horse. Screenshots of the main pages, at 1280 px and at 390 px
//! (a phone), go to `target/e2e-screenshots/`: among them the horse page and its plot, the
//! glossary (`/help`) and the HTML 404 page.
//!
//! Needs Debian's `chromium` and `chromium-driver` (`/usr/bin/chromium`,
//! `/usr/bin/chromedriver`). Without them the test says so and passes, unless
//! `HORSEBACK_REQUIRE_BROWSER=1` (set by `.ci/run`), when it fails.
//!
//! Here: chromedriver started on a free port, and the browser helpers the test uses.

mod new_user;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use fantoccini::{Client, Locator};
use serde_json::json;

const CHROMIUM: &str = "/usr/bin/chromium";

const CHROMEDRIVER: &str = "/usr/bin/chromedriver";

/// chromedriver on a free port, stopped when dropped.
struct Driver {
    child: Child,
    url: String,
}

impl Driver {
    fn start() -> Driver {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .expect("a free port")
            .port();
        let mut child = Command::new(CHROMEDRIVER)
            .arg(format!("--port={port}"))
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("start chromedriver");
        let stdout = child.stdout.take().expect("stdout");
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if line.contains("started successfully") {
                    let _ = tx.send(());
                }
            }
        });
        if rx.recv_timeout(Duration::from_secs(30)).is_err() {
            let _ = child.kill();
            panic!("chromedriver did not say it started within 30 s");
        }
        Driver {
            child,
            url: format!("http://127.0.0.1:{port}"),
        }
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn screenshots_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/e2e-screenshots");
    std::fs::create_dir_all(&dir).expect("create target/e2e-screenshots");
    dir
}

async fn shot(c: &Client, name: &str) {
    let png = c.screenshot().await.expect("a screenshot");
    std::fs::write(screenshots_dir().join(format!("{name}.png")), png).expect("write a screenshot");
}

/// Every `<img>` of the page has loaded and has a size (a broken plot has none).
async fn images_loaded(c: &Client) -> i64 {
    let v = c
        .execute(
            "const imgs = Array.from(document.images); \
             return imgs.every(i => i.complete && i.naturalWidth > 0) ? imgs.length : -1;",
            vec![],
        )
        .await
        .expect("run a script");
    v.as_i64().unwrap_or(-1)
}

/// Wait until the page's images are all loaded (at most 20 s); returns how many.
async fn wait_images(c: &Client) -> i64 {
    let start = Instant::now();
    loop {
        let n = images_loaded(c).await;
        if n >= 0 || start.elapsed() > Duration::from_secs(20) {
            return n;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// Print the page to PDF through WebDriver (`/session/{id}/print`) on `size` paper, into
/// `target/e2e-screenshots/{name}.pdf`.
async fn print_pdf(c: &Client, size: fantoccini::wd::PrintSize, name: &str) {
    let config = fantoccini::wd::PrintConfiguration::builder()
        .size(size)
        .build()
        .expect("a print configuration");
    let pdf = c.print(config).await.expect("print the page to PDF");
    assert!(pdf.starts_with(b"%PDF"), "{name}: a PDF");
    std::fs::write(screenshots_dir().join(format!("{name}.pdf")), &pdf).expect("write the PDF");
}

async fn fill(c: &Client, id: &str, text: &str) {
    let e = c
        .find(Locator::Id(id))
        .await
        .unwrap_or_else(|e| panic!("no input #{id}: {e}"));
    e.clear().await.expect("clear");
    e.send_keys(text).await.expect("type");
}

/// Scroll the first element matching `css` to the top of the window.
async fn scroll_to(c: &Client, css: &str) {
    c.execute(
        "const e = document.querySelector(arguments[0]); if (e) e.scrollIntoView(true);",
        vec![json!(css)],
    )
    .await
    .expect("scroll");
}

async fn path(c: &Client) -> String {
    c.current_url().await.expect("the url").path().to_string()
}

/// Click `e` and wait (up to 30 s) until the browser has left the page and loaded the next:
/// a click returns before the navigation it starts has finished, and on a loaded machine
/// the next page may take a while.
async fn click_through(c: &Client, e: fantoccini::elements::Element) {
    let before = c.current_url().await.expect("the url").to_string();
    e.click().await.expect("click");
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(30) {
        let now = c.current_url().await.expect("the url").to_string();
        let ready = c
            .execute("return document.readyState", vec![])
            .await
            .map(|v| v == "complete")
            .unwrap_or(false);
        if now != before && ready {
            return;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// The browser console's messages since the session began (chromedriver's log endpoint,
/// `goog:loggingPrefs` set) that report a violation of the content security policy.
async fn csp_violations(c: &Client, driver_url: &str) -> Vec<String> {
    use std::io::{Read, Write};
    let session = c
        .session_id()
        .await
        .expect("the session id")
        .expect("a session");
    let addr = driver_url.trim_start_matches("http://");
    let body = r#"{"type": "browser"}"#;
    let mut s = std::net::TcpStream::connect(addr).expect("connect to chromedriver");
    write!(
        s,
        "POST /session/{session}/se/log HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .expect("ask chromedriver for the console");
    // chromedriver keeps the connection open: read the head, then Content-Length bytes.
    s.set_read_timeout(Some(Duration::from_secs(30)))
        .expect("a timeout");
    let mut raw = Vec::new();
    let mut buf = [0u8; 65536];
    let body_at = loop {
        let n = s.read(&mut buf).expect("chromedriver's answer");
        assert!(n > 0, "chromedriver closed without an answer");
        raw.extend_from_slice(&buf[..n]);
        if let Some(i) = raw.windows(4).position(|w| w == b"\r\n\r\n") {
            break i + 4;
        }
    };
    let head = String::from_utf8_lossy(&raw[..body_at]).to_ascii_lowercase();
    let length: usize = head
        .lines()
        .find_map(|l| l.strip_prefix("content-length:"))
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("no Content-Length from chromedriver: {head}"));
    while raw.len() < body_at + length {
        let n = s.read(&mut buf).expect("chromedriver's answer");
        assert!(n > 0, "chromedriver closed mid-answer");
        raw.extend_from_slice(&buf[..n]);
    }
    let raw = String::from_utf8_lossy(&raw).into_owned();
    let json = &raw[body_at..];
    let v: serde_json::Value =
        serde_json::from_str(json).unwrap_or_else(|e| panic!("chromedriver's log ({e}): {raw}"));
    let entries = v["value"]
        .as_array()
        .unwrap_or_else(|| panic!("no log entries: {raw}"));
    eprintln!("the browser console held {} messages", entries.len());
    entries
        .iter()
        .filter_map(|e| e["message"].as_str())
        .filter(|m| m.contains("Content Security Policy") || m.contains("Content-Security-Policy"))
        .map(str::to_string)
        .collect()
}
