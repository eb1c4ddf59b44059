//! A centre's records through the API: a horse's history and its plot, up to four horses'
//! profiles on one axis, the horse list as CSV, and `/horses` paged past 500. Each refusal
//! names its field and its bound and stores nothing.

use axum::http::{Method, StatusCode};
use serde_json::{json, Value};

use crate::api_helpers::TestApp;
use horseback::synth::SynthParams;

/// Upload a synthetic trial of `side` recorded at `recorded_at` (if any) and process it.
async fn trial(
    app: &TestApp,
    horse: &str,
    seed: u64,
    side: &str,
    recorded_at: Option<&str>,
) -> String {
    let mut p = SynthParams::new(seed, "Arabian", 450.0);
    p.noise_n = 1.0;
    if side == "right" {
        p.side = horseback::ingest::Side::Right;
    }
    let csv = horseback::synth::generate(&p)
        .expect("a synthetic trial")
        .to_csv();
    let mut uri = format!("/api/v1/horses/{horse}/trials?side={side}");
    if let Some(at) = recorded_at {
        uri.push_str(&format!("&recorded_at={at}"));
    }
    let a = app
        .body(Method::POST, &uri, "text/csv", csv.into_bytes())
        .await;
    assert_eq!(a.status, StatusCode::ACCEPTED, "{}", a.text());
    let id = a.json()["trial_id"].as_str().expect("an id").to_string();
    app.run_jobs().await;
    id
}

fn field_of(p: &Value) -> String {
    p["errors"][0]["field"]
        .as_str()
        .unwrap_or_default()
        .to_string()
}

/// The peak vertical fore and hind GRF of a processed trial, N, as its own result says.
async fn peaks(app: &TestApp, trial: &str) -> (f64, f64) {
    let t = app.get(&format!("/api/v1/trials/{trial}")).await.json();
    let p = &t["results"]["peaks"];
    (
        p["fore_grf_z_n"].as_f64().expect("fore peak"),
        p["hind_grf_z_n"].as_f64().expect("hind peak"),
    )
}

#[tokio::test]
async fn a_horses_history_holds_its_mass_changes_its_trials_by_day_and_each_days_symmetry() {
    let app = TestApp::new().await;
    let h = app.horse("Bella", "Arabian", 450.0).await;
    let a = trial(&app, &h, 7, "left", Some("2026-03-01")).await;
    let b = trial(&app, &h, 8, "right", Some("01.03.2026%2014:30")).await;
    let c = trial(&app, &h, 9, "left", None).await;
    let r = app
        .patch_json(&format!("/api/v1/horses/{h}"), &json!({"mass_kg": 462}))
        .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text());
    let r = app
        .patch_json(&format!("/api/v1/trials/{c}"), &json!({"excluded": true}))
        .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text());
    app.run_jobs().await;

    let got = app.get(&format!("/api/v1/horses/{h}/history")).await;
    assert_eq!(got.status, StatusCode::OK, "{}", got.text());
    let v = got.json();
    assert_eq!(v["horse_id"], h.as_str());
    let masses: Vec<f64> = v["mass"]
        .as_array()
        .expect("mass")
        .iter()
        .map(|m| m["mass_kg"].as_f64().expect("kg"))
        .collect();
    assert_eq!(
        masses,
        [450.0, 462.0],
        "created at 450 kg, then changed to 462 kg"
    );
    let trials = v["trials"].as_array().expect("trials");
    let by_id = |id: &str| {
        trials
            .iter()
            .find(|t| t["trial_id"] == id)
            .unwrap_or_else(|| panic!("{id} missing"))
    };
    assert_eq!(by_id(&a)["at"], "2026-03-01");
    assert_eq!(by_id(&a)["dated_by"], "recorded");
    assert_eq!(
        by_id(&b)["at"],
        "2026-03-01T14:30:00",
        "day first, local time kept"
    );
    assert_eq!(
        by_id(&c)["dated_by"],
        "uploaded",
        "no recording time: its upload"
    );
    assert_eq!(
        by_id(&c)["excluded"],
        true,
        "excluded trials are kept, marked"
    );
    assert_eq!(trials.len(), 3);
    // The day's symmetry from the two trials' own peaks: SI = |L − R| / (0.5 (L + R)) · 100.
    let (lf, lh) = peaks(&app, &a).await;
    let (rf, rh) = peaks(&app, &b).await;
    let si = |l: f64, r: f64| (l - r).abs() / (0.5 * (l + r)) * 100.0;
    let days = v["symmetry"].as_array().expect("symmetry");
    assert_eq!(
        days.len(),
        1,
        "one day with both sides (the excluded trial's day has one side): {days:?}"
    );
    assert_eq!(days[0]["day"], "2026-03-01");
    let fore = days[0]["si_fore_pct"].as_f64().expect("fore");
    let hind = days[0]["si_hind_pct"].as_f64().expect("hind");
    assert!((fore - si(lf, rf)).abs() < 1e-9, "{fore} vs {}", si(lf, rf));
    assert!((hind - si(lh, rh)).abs() < 1e-9);
    assert_eq!(days[0]["si_max_pct"].as_f64(), Some(fore.max(hind)));
    // Each trial's dynamic load factor is its result's.
    let dlf = app.get(&format!("/api/v1/trials/{a}")).await.json()["results"]["metrics"]
        ["dynamic_load_factor"]
        .clone();
    assert_eq!(by_id(&a)["dynamic_load_factor"], dlf);

    // The plot: three panels, two trials that count and one hollow.
    let plot = app
        .get(&format!("/api/v1/horses/{h}/history/plot.svg"))
        .await;
    assert_eq!(plot.status, StatusCode::OK);
    assert_eq!(plot.header("content-type"), Some("image/svg+xml"));
    let svg = plot.text();
    let doc = roxmltree::Document::parse(&svg).expect("an SVG document");
    let class = |c: &str| {
        doc.descendants()
            .filter(|n| n.attribute("class") == Some(c))
            .count()
    };
    assert_eq!(class("left-out"), 1, "the excluded trial is hollow");
    assert_eq!(
        class("counts"),
        2 + 2 + 1,
        "two masses, two trials that count, one day of symmetry"
    );
    assert!(svg.contains("History of Bella"));
}

#[tokio::test]
async fn a_history_of_no_horse_or_with_a_wrong_query_is_refused_clearly() {
    let app = TestApp::new().await;
    let h = app.horse("Bella", "Arabian", 450.0).await;
    let before = app.fingerprint().await;
    for path in ["history", "history/plot.svg"] {
        app.get(&format!(
            "/api/v1/horses/0191d2a4-0000-7000-8000-000000000000/{path}"
        ))
        .await
        .problem(404);
        app.get(&format!("/api/v1/horses/bella/{path}"))
            .await
            .problem(404);
        let p = app
            .get(&format!("/api/v1/horses/{h}/{path}?since=2026"))
            .await
            .problem(422);
        assert_eq!(field_of(&p), "since");
    }
    // A horse with no trial: its creation only, and no day of symmetry.
    let v = app.get(&format!("/api/v1/horses/{h}/history")).await.json();
    assert_eq!(v["mass"].as_array().map(Vec::len), Some(1));
    assert_eq!(v["trials"], json!([]));
    assert_eq!(v["symmetry"], json!([]));
    assert_eq!(app.fingerprint().await, before);
}

/// The polylines of a plot and its weight line, as document y coordinates (down is less force).
fn lines_and_weight(svg: &str) -> (Vec<Vec<f64>>, f64) {
    let doc = roxmltree::Document::parse(svg).expect("an SVG document");
    let lines = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .map(|n| {
            n.attribute("points")
                .expect("points")
                .split_whitespace()
                .map(|p| {
                    p.split(',')
                        .nth(1)
                        .expect("x,y")
                        .parse::<f64>()
                        .expect("a number")
                })
                .collect()
        })
        .collect();
    let weight = doc
        .descendants()
        .find(|n| n.attribute("class") == Some("weight-line"))
        .and_then(|n| n.attribute("y1"))
        .expect("a weight line")
        .parse()
        .expect("a number");
    (lines, weight)
}

#[tokio::test]
async fn compared_horses_share_one_axis_and_no_line_peaks_below_the_weight_it_carries() {
    let app = TestApp::demo().await;
    let horses = app.get("/api/v1/horses?limit=4").await.json();
    let ids: Vec<&str> = horses["items"]
        .as_array()
        .expect("items")
        .iter()
        .map(|h| h["id"].as_str().expect("id"))
        .collect();
    assert_eq!(ids.len(), 4);
    for query in [String::new(), "&rider_mass_kg=45".to_string()] {
        let a = app
            .get(&format!(
                "/api/v1/compare/plot.svg?horses={}{query}",
                ids.join(",")
            ))
            .await;
        assert_eq!(a.status, StatusCode::OK, "{}", a.text());
        assert_eq!(a.header("content-type"), Some("image/svg+xml"));
        let svg = a.text();
        let (lines, weight_y) = lines_and_weight(&svg);
        assert_eq!(lines.len(), 4, "one line per horse");
        for l in &lines {
            let top = l.iter().copied().fold(f64::INFINITY, f64::min);
            assert!(
                top < weight_y,
                "a line peaks below the weight it carries ({top} vs {weight_y})"
            );
        }
        // The weight: 12 kg × 9.80665 = 117.7 N, or 45 kg × 9.80665 = 441.3 N.
        let label = if query.is_empty() {
            "117.7 N"
        } else {
            "441.3 N"
        };
        assert!(svg.contains(label), "the weight line says {label}");
        for h in horses["items"].as_array().expect("items") {
            let name = horseback::plot::escape_xml(h["name"].as_str().expect("name"));
            assert!(svg.contains(&name), "{name} is in the legend");
        }
    }
}

#[tokio::test]
async fn a_wrong_comparison_names_the_field_and_the_bound() {
    let app = TestApp::new().await;
    let ids: Vec<String> = {
        let mut v = Vec::new();
        for i in 0..5 {
            v.push(app.horse(&format!("H{i}"), "Arabian", 400.0).await);
        }
        v
    };
    let before = app.fingerprint().await;
    let cases = [
        ("horses=".to_string(), "horses", "1 to 4"),
        ("".to_string(), "horses", "1 to 4"),
        (format!("horses={}", ids.join(",")), "horses", "at most 4"),
        ("horses=bella".to_string(), "horses", "`bella`"),
        (
            "horses=0191d2a4-0000-7000-8000-000000000000".to_string(),
            "horses",
            "no horse",
        ),
        (
            format!("horses={}&rider_mass_kg=0", ids[0]),
            "rider_mass_kg",
            "from 8 to 250",
        ),
        (
            // Below a rider's hard range (docs/plausible-input.md), as on a rider's record.
            format!("horses={}&rider_mass_kg=7.9", ids[0]),
            "rider_mass_kg",
            "from 8 to 250",
        ),
        (
            format!("horses={}&rider_mass_kg=251", ids[0]),
            "rider_mass_kg",
            "from 8 to 250",
        ),
        (
            format!("horses={}&rider=x", ids[0]),
            "rider",
            "unknown query parameter",
        ),
    ];
    for (query, field, says) in cases {
        let p = app
            .get(&format!("/api/v1/compare/plot.svg?{query}"))
            .await
            .problem(422);
        assert_eq!(field_of(&p), field, "{query}: {p}");
        assert!(p.to_string().contains(says), "{query}: {p}");
    }
    // A horse with no prediction yet is a plot that says there is nothing to draw.
    let a = app
        .get(&format!("/api/v1/compare/plot.svg?horses={}", ids[0]))
        .await;
    assert_eq!(a.status, StatusCode::OK);
    assert!(a.text().contains("No data"));
    assert_eq!(app.fingerprint().await, before);
}

/// A CSV answer's rows as cells: fields split at commas outside double quotes, `""` inside
/// quotes a quote.
fn csv_rows(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .map(|line| {
            let (mut cells, mut cell, mut quoted) = (Vec::new(), String::new(), false);
            let mut chars = line.chars().peekable();
            while let Some(ch) = chars.next() {
                match ch {
                    '"' if quoted && chars.peek() == Some(&'"') => {
                        cell.push('"');
                        chars.next();
                    }
                    '"' => quoted = !quoted,
                    ',' if !quoted => cells.push(std::mem::take(&mut cell)),
                    c => cell.push(c),
                }
            }
            cells.push(cell);
            cells
        })
        .collect()
}

#[tokio::test]
async fn the_horse_list_downloads_as_a_spreadsheet_with_each_horses_figures() {
    let app = TestApp::demo().await;
    let odd = app.horse("=HYPERLINK(1)", "Quarter Horse", 505.5).await;
    app.run_jobs().await;
    let a = app.get("/api/v1/horses.csv").await;
    assert_eq!(a.status, StatusCode::OK, "{}", a.text());
    assert_eq!(a.header("content-type"), Some("text/csv; charset=utf-8"));
    assert!(a
        .header("content-disposition")
        .is_some_and(|d| d.contains("attachment") && d.contains("horses.csv")));
    let rows = csv_rows(&a.text());
    let head = &rows[0];
    assert_eq!(head[0], "horse_id");
    let col = |name: &str| {
        head.iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let list = app.get("/api/v1/horses?limit=500").await.json();
    let items = list["items"].as_array().expect("items");
    assert_eq!(rows.len() - 1, items.len(), "one row per horse");
    for (row, h) in rows[1..].iter().zip(items) {
        assert_eq!(row.len(), head.len(), "{row:?}");
        assert_eq!(row[col("horse_id")], h["id"].as_str().expect("id"));
        assert_eq!(
            row[col("mass_kg")].parse::<f64>().ok(),
            h["mass_kg"].as_f64()
        );
        match h["summary"]["prediction"].as_object() {
            Some(p) => {
                assert_eq!(
                    row[col("prediction_source")],
                    p["source"].as_str().expect("source")
                );
                let peak: f64 = row[col("peak_force_n")].parse().expect("a peak");
                let want = p["metrics"]["peak_n"].as_f64().expect("peak");
                assert!((peak - want).abs() < 1e-6 * want, "{peak} vs {want}");
                // Physics: a peak is never below the weight of the load it carries.
                let load: f64 = row[col("load_kg")].parse().expect("a load");
                assert!(peak >= load * 9.80665, "{peak} N under {load} kg");
                let dlf: f64 = row[col("dynamic_load_factor")].parse().expect("a DLF");
                assert!(dlf >= 1.0, "{dlf}");
            }
            None => assert_eq!(row[col("prediction_source")], ""),
        }
        let sound = &row[col("soundness")];
        assert!(
            ["sound", "possibly_unsound", "unknown"].contains(&sound.as_str()),
            "{sound}"
        );
    }
    // The lame demo thoroughbred (H3, about 10 % asymmetric) reads possibly unsound.
    let h3 = rows
        .iter()
        .find(|r| r[col("name")].contains("H3"))
        .expect("the demo H3");
    assert_eq!(h3[col("soundness")], "possibly_unsound");
    assert!(
        h3[col("symmetry_index_pct")]
            .parse::<f64>()
            .expect("an index")
            > 5.0
    );
    // A name a spreadsheet would run as a formula is defused.
    let odd_row = rows
        .iter()
        .find(|r| r[col("horse_id")] == odd)
        .expect("the odd horse");
    assert_eq!(odd_row[col("name")], "'=HYPERLINK(1)");
    // The breed filter, and a wrong query.
    let qh = csv_rows(
        &app.get("/api/v1/horses.csv?breed=quarter%20horse")
            .await
            .text(),
    );
    assert!(
        qh.len() >= 2 && qh[1..].iter().all(|r| r[col("breed")] == "Quarter Horse"),
        "{qh:?}"
    );
    let p = app.get("/api/v1/horses.csv?limit=5").await.problem(422);
    assert_eq!(field_of(&p), "limit");
}

#[tokio::test]
async fn the_horse_list_pages_past_500_by_its_cursor() {
    let app = TestApp::new().await;
    app.many_horses(501, |_| "Arabian").await;
    let first = app.get("/api/v1/horses?limit=500").await;
    assert_eq!(first.status, StatusCode::OK, "{}", first.text());
    let first = first.json();
    let items = first["items"].as_array().expect("items");
    assert_eq!(items.len(), 500);
    let next = first["next"].as_str().expect("a next cursor past 500");
    assert_eq!(
        next,
        items[499]["id"].as_str().expect("id"),
        "the cursor is the last id of the page"
    );
    let second = app
        .get(&format!("/api/v1/horses?limit=500&after={next}"))
        .await
        .json();
    let rest = second["items"].as_array().expect("items");
    assert_eq!(rest.len(), 1);
    assert_eq!(
        rest[0]["name"], "Horse 500",
        "oldest first: the 501st horse"
    );
    assert_eq!(second["next"], Value::Null, "the last page");
    let mut ids: Vec<&str> = items
        .iter()
        .chain(rest)
        .map(|h| h["id"].as_str().expect("id"))
        .collect();
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), 501, "every horse once");
    for (query, field) in [
        ("limit=0", "limit"),
        ("limit=501", "limit"),
        ("after=bella", "after"),
    ] {
        let p = app
            .get(&format!("/api/v1/horses?{query}"))
            .await
            .problem(422);
        assert_eq!(field_of(&p), field);
        assert!(
            p.to_string()
                .contains(if field == "limit" { "1 to 500" } else { "next" }),
            "{p}"
        );
    }
}
