//! A new user's path through the staff pages in headless Chromium, against the real
//! binary: sign in, add a horse, upload a trial and a phone recording, follow the job, the
//! trial and horse pages, a match, a rider with a saved match and a session, a comparison,
//! the printed pages, the lists at 1280 px and 390 px, and the API documentation; no page
//! violates the content security policy.

use std::path::Path;
use std::time::{Duration, Instant};

use fantoccini::{Client, ClientBuilder, Locator};
use serde_json::json;

use super::{
    click_through, csp_violations, fill, path, print_pdf, scroll_to, shot, wait_images, Driver,
    CHROMEDRIVER, CHROMIUM,
};
use crate::service_helpers::Server;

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
    let server = Server::start_with_env(
        &dir.path().join("e2e.db"),
        2,
        &[("HORSEBACK_CENTRE_NAME", "Riding for All, Leeds")],
    );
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
    // Sensor Logger's zip export of an iPhone with its gyroscope, the saddle rocking.
    let phone_file = dir.path().join("sensor-logger-walk.zip");
    let (phone_zip, _) = horseback::synth::imu::zip_export(
        &horseback::synth::imu::ImuParams {
            seed: 31,
            gyro: true,
            pitch_deg: 2.0,
            platform: horseback::ingest::imu::Platform::Ios,
            ..horseback::synth::imu::ImuParams::default()
        },
        horseback::synth::imu::ZipLayout::SensorLoggerPair,
    );
    std::fs::write(&phone_file, phone_zip).expect("write the phone recording");
    let profile = dir.path().join("chromium-profile");

    let driver = Driver::start();
    let caps = json!({
        // The console's messages, to find any the content security policy wrote.
        "goog:loggingPrefs": {"browser": "ALL"},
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
    let wide = c
        .execute(
            "return [getComputedStyle(document.querySelector('#horse-filters')).display, \
             getComputedStyle(document.querySelector('label.fold-button')).display];",
            vec![],
        )
        .await
        .expect("measure the filters");
    assert_eq!(
        wide,
        json!(["grid", "none"]),
        "at 1280 px the filters show, unfolded"
    );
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
    let upload_path = format!("{horse_path}/upload");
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

    // 4b. A phone recording through its own form, and its trial page.
    c.goto(&format!("{base}{horse_path}/upload-phone"))
        .await
        .expect("open the phone form");
    shot(&c, "phone-upload").await;
    c.find(Locator::Id("file"))
        .await
        .expect("the file input")
        .send_keys(&phone_file.display().to_string())
        .await
        .expect("choose the recording");
    click_through(
        &c,
        c.find(Locator::Css("form.form button[type=submit]"))
            .await
            .expect("upload"),
    )
    .await;
    assert!(
        path(&c).await.starts_with("/jobs/"),
        "after the phone upload: {}",
        path(&c).await
    );
    c.wait()
        .at_most(Duration::from_secs(120))
        .for_element(Locator::LinkText("Open the trial"))
        .await
        .expect("the recording was processed");
    click_through(
        &c,
        c.find(Locator::LinkText("Open the trial"))
            .await
            .expect("link"),
    )
    .await;
    let phone_trial_path = path(&c).await;
    assert_eq!(
        wait_images(&c).await,
        2,
        "the phone profile's plot and the recording's timeline loaded"
    );
    let body = c
        .find(Locator::Css("main"))
        .await
        .expect("main")
        .text()
        .await
        .expect("text");
    assert!(
        body.contains("Back force measured with a phone")
            && body.contains("strides a minute")
            && body.contains("mm side to side")
            && body.contains("Files read from the zip")
            && body.contains("What the recording holds"),
        "{body}"
    );
    shot(&c, "phone-trial").await;
    scroll_to(&c, "#metrics-h").await;
    shot(&c, "phone-trial-figures").await;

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
    // Stella has a lab fit and a phone recording: the page compares them, in words.
    let body = c
        .find(Locator::Css("main"))
        .await
        .expect("main")
        .text()
        .await
        .expect("text");
    assert!(body.contains("Phone against the lab"), "{body}");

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
    let sound = c
        .find(Locator::Id("require_sound"))
        .await
        .expect("the soundness rule");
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
        .find(Locator::Css("ol.matches > li h4 a"))
        .await
        .expect("a ranked horse");
    assert_eq!(top.text().await.expect("text"), "Stella");
    shot(&c, "match").await;
    scroll_to(&c, "#ranked-h").await;
    shot(&c, "match-results").await;
    click_through(&c, top).await;
    assert_eq!(path(&c).await, horse_path);

    // 6b. A second horse, so that there is something to compare (a breed template from
    // Stella's trial once the recompute ran).
    c.goto(&format!("{base}/horses/new"))
        .await
        .expect("the horse form");
    fill(&c, "name", "Luna").await;
    fill(&c, "breed", "Thoroughbred").await;
    fill(&c, "mass_kg", "498").await;
    click_through(
        &c,
        c.find(Locator::Css("form.form button[type=submit]"))
            .await
            .expect("save"),
    )
    .await;
    let luna_path = path(&c).await;
    assert!(
        luna_path.starts_with("/horses/") && luna_path != horse_path,
        "{luna_path}"
    );

    // 6c. A rider, the match for them, saved, and a session on the best horse.
    c.goto(&format!("{base}/riders/new"))
        .await
        .expect("the rider form");
    fill(&c, "name", "R. K.").await;
    fill(&c, "mass_kg", "45").await;
    let sound = c
        .find(Locator::Id("require_sound"))
        .await
        .expect("the soundness rule");
    if sound.is_selected().await.expect("checked?") {
        sound.click().await.expect("untick");
    }
    click_through(
        &c,
        c.find(Locator::Css("form.form button[type=submit]"))
            .await
            .expect("save the rider"),
    )
    .await;
    let rider_path = path(&c).await;
    assert!(
        rider_path.starts_with("/riders/") && rider_path.len() > 20,
        "{rider_path}"
    );
    shot(&c, "rider").await;
    click_through(
        &c,
        c.find(Locator::LinkText("Find horses for this rider"))
            .await
            .expect("the match link"),
    )
    .await;
    assert!(path(&c).await.ends_with("/match"));
    c.find(Locator::Css("ol.matches > li h4 a"))
        .await
        .expect("a ranked horse for the rider");
    click_through(
        &c,
        c.find(Locator::Css("form[action$='/matches'] button[type=submit]"))
            .await
            .expect("Save this match"),
    )
    .await;
    let saved_path = path(&c).await;
    assert!(
        saved_path.contains("/matches/"),
        "after saving: {saved_path}"
    );
    let notice = c
        .find(Locator::Css(".notice"))
        .await
        .expect("the saved notice")
        .text()
        .await
        .expect("text");
    assert!(
        notice.contains("Saved on") && notice.contains("model version"),
        "{notice}"
    );
    wait_images(&c).await;
    shot(&c, "saved-match").await;
    print_pdf(
        &c,
        fantoccini::wd::PrintSize::US_LETTER,
        "saved-match-letter",
    )
    .await;
    c.goto(&format!("{base}{rider_path}"))
        .await
        .expect("the rider");
    c.execute(
        "const s = document.getElementById('horse_id'); \
         for (const o of s.options) { if (o.text.includes('Stella')) { s.value = o.value; } }",
        vec![],
    )
    .await
    .expect("choose Stella");
    fill(&c, "minutes", "30").await;
    c.find(Locator::Id("outcome"))
        .await
        .expect("outcome")
        .select_by_value("4")
        .await
        .expect("went well");
    fill(&c, "note", "settled").await;
    click_through(
        &c,
        c.find(Locator::Css(
            "form[action$='/sessions'] button[type=submit]",
        ))
        .await
        .expect("record"),
    )
    .await;
    let rider_page = c
        .find(Locator::Css("main"))
        .await
        .expect("main")
        .text()
        .await
        .expect("text");
    assert!(
        rider_page.contains("settled") && rider_page.contains("went well"),
        "{rider_page}"
    );
    shot(&c, "rider-session").await;

    // 6d. Compare: tick both horses on the list, then "Compare selected".
    let start = Instant::now();
    loop {
        c.goto(&format!("{base}{luna_path}")).await.expect("Luna");
        if c.find(Locator::Css("figure.plot img[src*='/prediction/']"))
            .await
            .is_ok()
        {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no prediction for Luna after 60 s"
        );
        tokio::time::sleep(Duration::from_millis(500)).await;
    }
    c.goto(&format!("{base}/horses")).await.expect("horses");
    for b in c
        .find_all(Locator::Css("input[type=checkbox][name=horses]"))
        .await
        .expect("checkboxes")
    {
        b.click().await.expect("tick");
    }
    click_through(
        &c,
        c.find(Locator::Css("form[action='/compare'] button[type=submit]"))
            .await
            .expect("Compare selected"),
    )
    .await;
    assert_eq!(path(&c).await, "/compare");
    let compared = c
        .find(Locator::Css("table.compare"))
        .await
        .expect("the table")
        .text()
        .await
        .expect("text");
    assert!(
        compared.contains("Stella") && compared.contains("Luna"),
        "{compared}"
    );
    assert_eq!(wait_images(&c).await, 1, "the compared plot loaded");
    shot(&c, "compare").await;
    scroll_to(&c, "#figures-h").await;
    shot(&c, "compare-table").await;
    fill(&c, "rider_mass_kg", "45").await;
    click_through(
        &c,
        c.find(Locator::Css("form.filters button[type=submit]"))
            .await
            .expect("Show"),
    )
    .await;
    assert!(c
        .current_url()
        .await
        .expect("url")
        .as_str()
        .contains("rider_mass_kg=45"));
    wait_images(&c).await;
    shot(&c, "compare-rider").await;
    let compare_url = c.current_url().await.expect("url").to_string();

    // 6e. The horse page as a printed document (A4), with its history and the riders' outcome.
    c.goto(&format!("{base}{horse_path}"))
        .await
        .expect("the horse");
    let main = c
        .find(Locator::Css("main"))
        .await
        .expect("main")
        .text()
        .await
        .expect("text");
    assert!(main.contains("Ridden by 1 rider in 1 session."), "{main}");
    assert!(
        wait_images(&c).await >= 2,
        "the prediction and the history plots loaded"
    );
    scroll_to(&c, "#history-h").await;
    shot(&c, "horse-history").await;
    print_pdf(&c, fantoccini::wd::PrintSize::A4, "horse-a4").await;
    // What print hides and shows, as the print stylesheet says.
    let printed = c
        .execute(
            "const q = s => document.querySelector(s); \
             const shown = e => e && getComputedStyle(e).display !== 'none'; \
             return [shown(q('header.site')), shown(q('.print-header')), q('.print-header').innerText];",
            vec![],
        )
        .await
        .expect("read the screen styles");
    assert_eq!(printed[0], true, "on screen the navigation shows");
    assert_eq!(printed[1], false, "on screen the print header does not");
    let header_text = printed[2].as_str().unwrap_or_default();
    assert!(
        header_text.contains("Horse profile: Stella")
            && header_text.contains("Riding for All, Leeds"),
        "{header_text}"
    );

    // 7. The lists, and the 360 px layout.
    c.goto(&format!("{base}/horses")).await.expect("horses");
    shot(&c, "horses").await;
    c.goto(&format!("{base}/breeds")).await.expect("breeds");
    shot(&c, "breeds").await;
    c.goto(&format!("{base}/help")).await.expect("help");
    assert_eq!(
        c.find(Locator::Css("h1"))
            .await
            .expect("h1")
            .text()
            .await
            .expect("text"),
        "What the words mean"
    );
    shot(&c, "help").await;
    c.goto(&format!("{base}/help#dlf")).await.expect("help#dlf");
    shot(&c, "help-dlf").await;
    c.goto(&format!("{base}/help#model-version"))
        .await
        .expect("help#model-version");
    shot(&c, "help-model-version").await;
    c.goto(&format!("{base}/no/such/page"))
        .await
        .expect("a missing page");
    assert_eq!(
        c.find(Locator::Css("h1"))
            .await
            .expect("h1")
            .text()
            .await
            .expect("text"),
        "Page not found",
        "a browser gets the HTML 404"
    );
    shot(&c, "not-found").await;

    // 8. A phone, 390 px wide: nothing overflows, tap targets are 44 px, and the plots'
    // text is at least 12 px.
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
        ("/help#model-version", "help-model-version-390"),
        ("/no/such/page", "not-found-390"),
        ("/breeds", "breeds-390"),
        (rider_path.as_str(), "rider-390"),
        (saved_path.as_str(), "saved-match-390"),
        (compare_url.trim_start_matches(&base), "compare-390"),
        (phone_trial_path.as_str(), "phone-trial-390"),
        (upload_path.as_str(), "upload-390"),
        (
            "/match?form=match&rider_mass_kg=60&peak_force_n_min=100",
            "match-results-phone-390",
        ),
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
        let small = c
            .execute(SMALL_TARGETS_JS, vec![])
            .await
            .expect("measure the tap targets");
        let small: Vec<String> = serde_json::from_value(small).expect("a list of targets");
        assert!(
            small.is_empty(),
            "{page}: tap targets under 44 × 44 px at {inner} px:\n{}",
            small.join("\n")
        );
        if page == "/horses" {
            phone_horse_list(&c).await;
        }
        // Tables stack on a phone: no table is wider than the page, its folds opened.
        let wide = c
            .execute(WIDE_TABLES_JS, vec![])
            .await
            .expect("measure the tables");
        let wide: Vec<String> = serde_json::from_value(wide).expect("a list of tables");
        assert!(
            wide.is_empty(),
            "{page}: tables wider than the screen at {inner} px:\n{}",
            wide.join("\n")
        );
        // Every text of the page's plots, as shown: at least 12 px.
        let measured = c
            .execute_async(CHART_TEXT_JS, vec![])
            .await
            .expect("measure the plots' text");
        assert!(measured.get("error").is_none(), "{page}: {measured}");
        let plots = measured["plots"].as_i64().unwrap_or(0);
        let sizes: Vec<(f64, String)> =
            serde_json::from_value(measured["sizes"].clone()).expect("the text sizes");
        if page == horse_path.as_str() || page.starts_with("/compare") {
            assert!(
                plots >= 1 && !sizes.is_empty(),
                "{page}: no plot text measured"
            );
        }
        let small: Vec<String> = sizes
            .iter()
            .filter(|(px, _)| *px < 12.0)
            .map(|(px, t)| format!("{px:.2} px \"{t}\""))
            .collect();
        assert!(
            small.is_empty(),
            "{page}: plot text under 12 px at {inner} px:\n{}",
            small.join("\n")
        );
        if let Some(least) = sizes.iter().map(|s| s.0).reduce(f64::min) {
            eprintln!(
                "{page}: {plots} plots, {} texts, the smallest {least:.2} px",
                sizes.len()
            );
        }
        shot(&c, name).await;
        if page == "/horses" {
            // The list itself, one card a horse (the README shows it).
            scroll_to(&c, "table.horses").await;
            shot(&c, "horses-cards-390").await;
        }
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
    // 9. The API documentation draws under the same policy.
    c.set_window_size(1280, 1000)
        .await
        .expect("a 1280 px window");
    c.goto(&format!("{base}/docs/"))
        .await
        .expect("the API documentation");
    let started = Instant::now();
    loop {
        let n = c
            .execute(
                "return document.querySelectorAll('.opblock').length;",
                vec![],
            )
            .await
            .expect("count the operations");
        if n.as_i64().unwrap_or(0) > 10 {
            break;
        }
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "the API documentation drew no operations"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    shot(&c, "docs").await;
    let violations = csp_violations(&c, &driver.url).await;
    assert!(
        violations.is_empty(),
        "the content security policy was violated:\n{}",
        violations.join("\n")
    );
    c.close().await.expect("end the session");
    drop(driver);
    drop(server);
}

/// The tap targets of the page in view under 44 × 44 px, measured from the DOM.
const SMALL_TARGETS_JS: &str = include_str!("small_targets.js");

/// Opens every fold of the page, then names each table region whose table is wider than
/// the region (a table that would need sideways scrolling).
const WIDE_TABLES_JS: &str = "document.querySelectorAll('details').forEach(d => d.open = true); \
    return [...document.querySelectorAll('.table-wrap')] \
      .filter(w => w.offsetParent !== null && w.scrollWidth > w.clientWidth + 1) \
      .map(w => (w.getAttribute('aria-label') || 'a table') + ': ' + w.scrollWidth + ' px in ' + w.clientWidth);";

/// The text of the page's plots (SVG images) as shown, in CSS px, measured in the browser.
const CHART_TEXT_JS: &str = include_str!("chart_text.js");

/// The horse list on a phone: its filters folded behind a button that opens them, and one
/// card a horse, with its name first and the compare box a labelled target.
async fn phone_horse_list(c: &Client) {
    let shown = |css: &'static str| async move {
        c.execute(
            "const e = document.querySelector(arguments[0]); \
             return !!e && getComputedStyle(e).display !== 'none';",
            vec![json!(css)],
        )
        .await
        .expect("measure")
        .as_bool()
        .unwrap_or(false)
    };
    assert!(
        !shown("#horse-filters").await,
        "the filters are folded on a phone"
    );
    c.find(Locator::Css("label.fold-button"))
        .await
        .expect("the filter button")
        .click()
        .await
        .expect("open the filters");
    assert!(
        shown("#horse-filters").await,
        "the button opens the filters"
    );
    let card = c
        .execute(
            "const r = document.querySelector('table.horses tbody tr'); \
             const first = [...r.children].sort((a, b) => \
               getComputedStyle(a).order - getComputedStyle(b).order)[0]; \
             return [getComputedStyle(r).display, first.className];",
            vec![],
        )
        .await
        .expect("measure a row");
    assert_eq!(
        card,
        json!(["flex", "name"]),
        "a horse is a card, its name first"
    );
}
