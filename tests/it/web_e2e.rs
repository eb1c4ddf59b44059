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

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use fantoccini::{Client, ClientBuilder, Locator};
use serde_json::json;

use super::service_helpers::Server;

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

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_new_user_adds_a_horse_uploads_a_trial_and_matches_a_rider_in_chromium() {
    let required = std::env::var("HORSEBACK_REQUIRE_BROWSER").is_ok_and(|v| v == "1");
    if !Path::new(CHROMIUM).exists() || !Path::new(CHROMEDRIVER).exists() {
        assert!(
            !required,
            "HORSEBACK_REQUIRE_BROWSER=1 but {CHROMIUM} or {CHROMEDRIVER} is missing: apt-get install chromium chromium-driver"
        );
        eprintln!(
            "SKIPPED web_e2e: {CHROMIUM} or {CHROMEDRIVER} is missing (apt-get install chromium chromium-driver); set HORSEBACK_REQUIRE_BROWSER=1 to make this a failure"
        );
        return;
    }
    let dir = tempfile::tempdir().expect("a temporary directory");
    let server = Server::start(&dir.path().join("e2e.db"), 2);
    let base = format!("http://{}", server.addr);
    let trial_file = dir.path().join("walk.csv");
    let mut p = horseback::synth::SynthParams::new(31, "Thoroughbred", 535.0);
    p.noise_n = 1.0;
    std::fs::write(
        &trial_file,
        horseback::synth::generate(&p)
            .expect("a synthetic trial")
            .to_csv(),
    )
    .expect("write the trial file");
    let profile = dir.path().join("chromium-profile");

    let driver = Driver::start();
    let caps = json!({
        "goog:chromeOptions": {
            "binary": CHROMIUM,
            "args": [
                "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--disable-dev-shm-usage", "--window-size=1280,1000",
                format!("--user-data-dir={}", profile.display()),
            ]
        }
    });
    let caps = match caps {
        serde_json::Value::Object(m) => m,
        _ => unreachable!("a JSON object"),
    };
    let c = ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
        .capabilities(caps)
        .connect(&driver.url)
        .await
        .expect("a WebDriver session with chromium");

    // 0. Sign in with the admin token the test server was started with, as staff would.
    c.goto(&format!("{base}/")).await.expect("open /");
    if path(&c).await == "/login" {
        shot(&c, "login").await;
        fill(&c, "token", &server.token).await;
        click_through(
            &c,
            c.find(Locator::Css("form button[type=submit]"))
                .await
                .expect("the sign-in button"),
        )
        .await;
    }

    // 1. Add a horse through the form.
    assert_eq!(path(&c).await, "/horses");
    let user = c
        .find(Locator::Css("header .user"))
        .await
        .expect("the user slot")
        .text()
        .await
        .expect("text");
    assert!(
        user.contains("Sign out"),
        "the header names the signed-in user: {user:?}"
    );
    click_through(
        &c,
        c.find(Locator::LinkText("Add a horse"))
            .await
            .expect("the add link"),
    )
    .await;
    assert_eq!(path(&c).await, "/horses/new");
    fill(&c, "name", "Stella").await;
    fill(&c, "breed", "Thoroughbred").await;
    fill(&c, "mass_kg", "535").await;
    fill(&c, "height_m", "1.63").await;
    click_through(
        &c,
        c.find(Locator::Css("form.form button[type=submit]"))
            .await
            .expect("save"),
    )
    .await;
    let horse_path = path(&c).await;
    assert!(
        horse_path.starts_with("/horses/") && horse_path.len() > 20,
        "{horse_path}"
    );
    let h1 = c
        .find(Locator::Css("h1"))
        .await
        .expect("h1")
        .text()
        .await
        .expect("text");
    assert_eq!(h1, "Stella");

    // 2. Upload a synthetic trial through the form.
    click_through(
        &c,
        c.find(Locator::LinkText("Upload a trial"))
            .await
            .expect("the upload link"),
    )
    .await;
    shot(&c, "upload").await;
    c.find(Locator::Id("file"))
        .await
        .expect("the file input")
        .send_keys(&trial_file.display().to_string())
        .await
        .expect("choose the file");
    c.find(Locator::Id("condition"))
        .await
        .expect("condition")
        .select_by_value("loaded")
        .await
        .expect("select");
    fill(&c, "speed_m_s", "1.5").await;
    click_through(
        &c,
        c.find(Locator::Css("form.form button[type=submit]"))
            .await
            .expect("upload"),
    )
    .await;
    let job_path = path(&c).await;
    assert!(
        job_path.starts_with("/jobs/"),
        "after the upload: {job_path}"
    );
    shot(&c, "progress").await;

    // 3. The progress view follows the job until the result (progress.js reloads it).
    c.wait()
        .at_most(Duration::from_secs(120))
        .for_element(Locator::LinkText("Open the trial"))
        .await
        .expect("the job finished and the page shows the result");
    let status = c
        .find(Locator::Css("[data-status]"))
        .await
        .expect("status")
        .text()
        .await
        .expect("text");
    assert_eq!(status, "Done");
    assert!(wait_images(&c).await >= 1, "the result's plot loaded");
    shot(&c, "result").await;

    // 4. The trial page: its plots load; the downloads are links.
    click_through(
        &c,
        c.find(Locator::LinkText("Open the trial"))
            .await
            .expect("link"),
    )
    .await;
    assert!(path(&c).await.starts_with("/trials/"));
    assert_eq!(
        wait_images(&c).await,
        3,
        "the back, GRF and joint force plots loaded"
    );
    let body = c
        .find(Locator::Css("main"))
        .await
        .expect("main")
        .text()
        .await
        .expect("text");
    assert!(
        body.contains("Correlation r") && body.contains("RMSE"),
        "{body}"
    );
    c.find(Locator::Css("a[href*='/series?format=csv']"))
        .await
        .expect("the series download");
    shot(&c, "trial").await;

    // 5. The horse page shows its predicted profile (the recompute may take a moment).
    let start = Instant::now();
    loop {
        c.goto(&format!("{base}{horse_path}"))
            .await
            .expect("open the horse");
        if c.find(Locator::Css("figure.plot img")).await.is_ok() {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no prediction plot after 60 s"
        );
        tokio::time::sleep(Duration::from_millis(500)).await;
    }
    assert!(wait_images(&c).await >= 1, "the prediction plot loaded");
    shot(&c, "horse").await;
    scroll_to(&c, "figure.plot").await;
    shot(&c, "horse-plot").await;

    // 6. Match a rider and open the top horse.
    click_through(
        &c,
        c.find(Locator::LinkText("Match a rider"))
            .await
            .expect("nav"),
    )
    .await;
    fill(&c, "rider_mass_kg", "60").await;
    fill(&c, "peak_force_n_min", "100").await;
    // Stella has trials of one side only, so her soundness is not known: allow that.
    let sound = c.find(Locator::Id("require_sound")).await.expect("the soundness rule");
    if sound.is_selected().await.expect("checked?") {
        sound.click().await.expect("untick");
    }
    click_through(
        &c,
        c.find(Locator::Css("form.form button[type=submit]"))
            .await
            .expect("find horses"),
    )
    .await;
    let top = c
        .find(Locator::Css("ol.matches > li h3 a"))
        .await
        .expect("a ranked horse");
    assert_eq!(top.text().await.expect("text"), "Stella");
    shot(&c, "match").await;
    scroll_to(&c, "#ranked-h").await;
    shot(&c, "match-results").await;
    click_through(&c, top).await;
    assert_eq!(path(&c).await, horse_path);

    // 7. The lists, and the 360 px layout.
    c.goto(&format!("{base}/horses")).await.expect("horses");
    shot(&c, "horses").await;
    c.goto(&format!("{base}/breeds")).await.expect("breeds");
    shot(&c, "breeds").await;
    c.goto(&format!("{base}/help")).await.expect("help");
    assert_eq!(
        c.find(Locator::Css("h1")).await.expect("h1").text().await.expect("text"),
        "What the words mean"
    );
    shot(&c, "help").await;
    c.goto(&format!("{base}/help#dlf")).await.expect("help#dlf");
    shot(&c, "help-dlf").await;
    c.goto(&format!("{base}/no/such/page")).await.expect("a missing page");
    assert_eq!(
        c.find(Locator::Css("h1")).await.expect("h1").text().await.expect("text"),
        "Page not found",
        "a browser gets the HTML 404"
    );
    shot(&c, "not-found").await;

    // 8. A phone, 390 px wide: nothing overflows, and the plots' text is about 11 px.
    c.set_window_size(390, 900).await.expect("a 390 px window");
    let inner = c
        .execute("return window.innerWidth;", vec![])
        .await
        .expect("measure")
        .as_i64()
        .unwrap_or(0);
    for (page, name) in [
        ("/horses", "horses-390"),
        (horse_path.as_str(), "horse-390"),
        ("/match?rider_mass_kg=60", "match-390"),
        ("/help", "help-390"),
        ("/no/such/page", "not-found-390"),
        ("/breeds", "breeds-390"),
    ] {
        c.goto(&format!("{base}{page}")).await.expect("open");
        wait_images(&c).await;
        let overflow = c
            .execute(
                "return document.documentElement.scrollWidth - window.innerWidth;",
                vec![],
            )
            .await
            .expect("measure");
        assert!(
            overflow.as_i64().unwrap_or(0) <= 1,
            "{page} is wider than {inner} px by {overflow}"
        );
        // A plot's text is 16 of its 520 units: shown this wide, how many pixels.
        let text_px = c
            .execute(
                "const i = document.querySelector('figure.plot img'); \
                 return i ? i.getBoundingClientRect().width * 16 / 520 : null;",
                vec![],
            )
            .await
            .expect("measure");
        if let Some(px) = text_px.as_f64() {
            assert!(px >= 10.9, "{page}: the plot's text is {px:.1} px at {inner} px");
        }
        shot(&c, name).await;
        if page == horse_path.as_str() {
            scroll_to(&c, "figure.plot").await;
            shot(&c, "horse-plot-390").await;
        }
        if page.starts_with("/match") {
            // Stella's soundness is unknown (one side), so by default none passes: the
            // page names the nearest horse and the rule that keeps it out.
            scroll_to(&c, "#ranked-h").await;
            shot(&c, "match-results-390").await;
        }
    }
    c.close().await.expect("end the session");
    drop(driver);
    drop(server);
}
