//! Plain words on every page: no code words, field names, ids, Debug output or interval
//! notation reaches a reader, on the pages of a demo herd, a rider's pages, the comparison,
//! and the forms shown again with their problems.

use axum::http::StatusCode;

use super::{is_html, post_form, post_multipart};
use crate::api_helpers::{horse_with_trial, multipart, synth_csv, TestApp};

/// The text a reader sees: tags, scripts, styles and `<code>` (literal things to type, such
/// as a CSV's column names) removed, the entities askama writes decoded.
fn visible_text(html: &str) -> String {
    let mut s = html.to_string();
    for (open, close) in [
        ("<script", "</script>"),
        ("<style", "</style>"),
        ("<code", "</code>"),
    ] {
        while let Some(a) = s.find(open) {
            let b = s[a..]
                .find(close)
                .map(|b| a + b + close.len())
                .unwrap_or(s.len());
            s.replace_range(a..b, " ");
        }
    }
    let mut out = String::with_capacity(s.len());
    let mut in_tag = false;
    for c in s.chars() {
        match c {
            '<' => in_tag = true,
            '>' if in_tag => {
                in_tag = false;
                out.push(' ');
            }
            c if !in_tag => out.push(c),
            _ => {}
        }
    }
    out.replace("&#60;", "<")
        .replace("&#62;", ">")
        .replace("&#38;", "&")
        .replace("&#34;", "\"")
        .replace("&#39;", "'")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&")
        .replace("&quot;", "\"")
}

/// What must never reach a reader: code words, field names and paths, Debug output,
/// interval notation and ids. Each is (what it is, does `text` show one: the offending bit).
fn forbidden_in(text: &str) -> Vec<(&'static str, String)> {
    let mut found = Vec::new();
    for (what, needle) in [
        ("a request path", "needs."),
        ("an enum name", "BreedTemplate"),
        ("an enum name", "BreedMass"),
        ("an enum name", "AllHorses"),
        ("an enum name", "HorseTrials"),
        ("an enum name", "BreedHorses"),
        ("an enum name", "ThesisMean"),
        ("an enum name", "PredictionSource"),
        ("Debug output", "Some("),
        ("Debug output", "None)"),
        ("Debug output", "::"),
        ("a field name", "_kg"),
        ("a field name", "_m_s"),
        ("a field name", "_hz"),
        ("a field name", "_pct"),
        ("a field name", "_years"),
        ("a field name", "_n "),
        ("a field name", "_n."),
        ("a field name", "_n,"),
        ("a field name", "_s "),
        ("an interval", "(0,"),
        ("an interval", "[0,"),
        ("a code span", "`"),
    ] {
        if let Some(at) = text.find(needle) {
            let from = text[..at]
                .char_indices()
                .rev()
                .nth(30)
                .map(|(i, _)| i)
                .unwrap_or(0);
            let to = text[at..]
                .char_indices()
                .nth(40)
                .map(|(i, _)| at + i)
                .unwrap_or(text.len());
            found.push((what, text[from..to].to_string()));
        }
    }
    // Interval notation with any numbers: "(12, 200]", "[0.3, 5)".
    let b = text.as_bytes();
    for (i, &c) in b.iter().enumerate() {
        if c == b'(' || c == b'[' {
            let rest = &text[i + 1..];
            let end = rest.find([')', ']']).unwrap_or(0);
            let inner = &rest[..end];
            if let Some((x, y)) = inner.split_once(',') {
                if x.trim().parse::<f64>().is_ok() && y.trim().parse::<f64>().is_ok() {
                    found.push(("an interval", text[i..i + end + 2].to_string()));
                }
            }
        }
    }
    // A share of the horse's mass as a fraction: the pages write it in percent.
    if let Some(bit) = super::fraction_of_the_horse(text) {
        found.push(("a share of the horse's mass as a fraction", bit));
    }
    // A UUID (a horse's, trial's or job's id).
    let hex = |s: &str| s.bytes().all(|b| b.is_ascii_hexdigit());
    for word in text.split(|c: char| !(c.is_ascii_hexdigit() || c == '-')) {
        let parts: Vec<&str> = word.split('-').collect();
        if parts.len() == 5
            && parts.iter().map(|p| p.len()).eq([8, 4, 4, 4, 12])
            && parts.iter().all(|p| hex(p))
        {
            found.push(("an id", word.to_string()));
        }
    }
    found
}

#[test]
fn the_forbidden_pattern_scan_finds_what_it_is_for() {
    for bad in [
        "<p>Source: (BreedTemplate)</p>",
        "<p>Give needs.dynamic_load_factor.max</p>",
        "<dd>give a value in (0, 1500] kg</dd>",
        "<dd>mass_kg is wrong</dd>",
        "<dd>Some(1.2)</dd>",
        "<dd>Trial 0191d2a4-0000-7000-8000-000000000000</dd>",
        "<dd>[0.3, 5] s</dd>",
        "<li>the rider (70 kg) is 0.231 of the horse's mass (303 kg)</li>",
        "<li>above the allowed 0.2</li>",
    ] {
        assert!(!forbidden_in(&visible_text(bad)).is_empty(), "{bad} passed");
    }
    for good in [
        "<p>From 0 to 10 m/s</p><code>time_s</code>",
        "<a href=\"/horses/0191d2a4-0000-7000-8000-000000000000\" data-x=\"mass_kg\">Bella</a>",
        "<p>The peak (the highest force) is 1.2 times the weight.</p>",
        "<li>the rider (70 kg) is 23 % of the horse's mass (303 kg), above the allowed 20 %</li>",
    ] {
        assert!(
            forbidden_in(&visible_text(good)).is_empty(),
            "{good}: {:?}",
            forbidden_in(&visible_text(good))
        );
    }
}

/// Every page that must be in plain words: the demo horses, a horse of one trial, a
/// horse with none, a template-only breed, both forms with their problems, and the 404.
#[tokio::test]
async fn no_page_shows_code_words_field_names_ids_or_interval_notation() {
    let app = TestApp::new().await;
    horseback::server::load_demo(&app.state)
        .await
        .expect("load the demo");
    let (id, trial, job) = horse_with_trial(&app, "Bella").await;
    let pony = app.horse("Pip", "Welsh Pony", 250.0).await;
    app.run_jobs().await;
    let horses = app.get("/api/v1/horses?limit=100").await.json();
    let mut pages: Vec<(String, u16)> = vec![
        ("/horses".into(), 200),
        ("/horses?source=breed_template".into(), 200),
        ("/horses?height_min=tall".into(), 200),
        ("/horses/new".into(), 200),
        (format!("/horses/{id}"), 200),
        (format!("/horses/{id}/edit"), 200),
        (format!("/horses/{id}/upload"), 200),
        (format!("/horses/{id}/upload-phone"), 200),
        (format!("/horses/{pony}"), 200),
        (format!("/trials/{trial}"), 200),
        (format!("/jobs/{job}"), 200),
        ("/breeds".into(), 200),
        ("/help".into(), 200),
        ("/match".into(), 200),
        ("/match?rider_mass_kg=45".into(), 200),
        (
            "/match?form=match&rider_mass_kg=45&intensity=gentle".into(),
            200,
        ),
        (
            "/match?form=match&rider_mass_kg=45&exclude_demo=on".into(),
            200,
        ),
        ("/match?rider_mass_kg=45&horse_height_m_max=1.0".into(), 200),
        ("/match?rider_mass_kg=200".into(), 200),
        ("/match?rider_mass_kg=400&max_load_pct=300".into(), 422),
        ("/match?rider_mass_kg=45&max_load_ratio=3".into(), 422),
        ("/horses/0191d2a4-0000-7000-8000-000000000000".into(), 404),
    ];
    // The rider pages: a rider with a session and a saved match.
    let rider = app.post_json("/api/v1/riders", &serde_json::json!({"name": "R. K.", "mass_kg": 45, "needs": {"intensity": "gentle", "peak_force_n": {"max": 600}, "max_load_ratio": 0.15}})).await.json()["id"].as_str().expect("a rider").to_string();
    app.post_json(&format!("/api/v1/riders/{rider}/sessions"), &serde_json::json!({"horse_id": id, "date": "2026-01-05", "minutes": 30, "outcome": 4, "note": "settled"})).await;
    let saved = app
        .post_json(
            &format!("/api/v1/riders/{rider}/matches?save=true"),
            &serde_json::json!({}),
        )
        .await
        .json()["id"]
        .as_str()
        .expect("a saved match")
        .to_string();
    for uri in [
        "/riders".to_string(),
        "/riders/new".to_string(),
        format!("/riders/{rider}"),
        format!("/riders/{rider}/edit"),
        format!("/riders/{rider}/match"),
        format!("/riders/{rider}/matches/{saved}"),
        format!("/riders/{rider}/delete"),
    ] {
        pages.push((uri, 200));
    }
    // The comparison: horses with and without a prediction, for a rider's mass
    // and for the rider's record, and its refusals.
    for (uri, status) in [
        (format!("/compare?horses={id},{pony}"), 200),
        (format!("/compare?horses={id},{pony}&rider_mass_kg=45"), 200),
        (format!("/compare?horses={id}&rider={rider}"), 200),
        ("/compare?horses=".to_string(), 422),
        (format!("/compare?horses={id},{pony},{id}x"), 422),
        (format!("/compare?horses={id}&rider_mass_kg=heavy"), 422),
        ("/horses?after=nonsense".to_string(), 422),
    ] {
        pages.push((uri, status));
    }
    for h in horses["items"].as_array().expect("items") {
        let hid = h["id"].as_str().expect("id");
        pages.push((format!("/horses/{hid}"), 200));
        let trials = app
            .get(&format!("/api/v1/horses/{hid}/trials"))
            .await
            .json();
        if let Some(t) = trials["items"][0]["id"].as_str() {
            pages.push((format!("/trials/{t}"), 200));
        }
    }
    let mut answers = Vec::new();
    for (uri, status) in &pages {
        let a = app.get(uri).await;
        assert_eq!(a.status.as_u16(), *status, "{uri}: {}", a.text());
        answers.push((uri.clone(), a));
    }
    // The forms with their problems: the API's interval messages must come out in words.
    let a = post_form(
        &app,
        "/horses",
        &[
            ("csrf_token", ""),
            ("name", ""),
            ("breed", "Arabian"),
            ("mass_kg", "600000"),
            ("height_m", "9"),
            ("age_years", "-1"),
        ],
    )
    .await;
    assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", a.text());
    assert!(
        a.text()
            .contains("above the heaviest horse this service accepts, 1,500 kg"),
        "{}",
        a.text()
    );
    answers.push(("POST /horses with problems".into(), a));
    let (ct, body) = multipart(
        "walk.csv",
        "text/csv",
        synth_csv(22, "Quarter Horse", 500.0).as_bytes(),
        &[
            ("csrf_token", ""),
            ("side", "left"),
            ("load_kg", "0"),
            ("stride_time_s", "99"),
            ("speed_m_s", "-3"),
        ],
    );
    let a = post_multipart(&app, &format!("/horses/{id}/upload"), (ct, body)).await;
    assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", a.text());
    answers.push(("POST upload with problems".into(), a));
    let mut failures = Vec::new();
    for (uri, a) in &answers {
        assert!(is_html(a), "{uri} is not HTML");
        for (what, bit) in forbidden_in(&visible_text(&a.text())) {
            failures.push(format!("{uri}: {what}: …{bit}…"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
