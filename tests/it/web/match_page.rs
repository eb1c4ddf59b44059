//! The match page (`/match`): horses ranked with the reasons and linked, a wrong form
//! shown again with its problems; herd bands, intensity presets, safe defaults and the
//! nearest horses, all in plain words a therapist reads without a glossary of field names.

use super::assert_page;
use crate::api_helpers::{horse_with_trial, Answer, TestApp};

fn page(a: &Answer, status: u16) -> String {
    assert_eq!(a.status.as_u16(), status, "{}", a.text());
    assert!(
        a.header("content-type")
            .is_some_and(|c| c.starts_with("text/html")),
        "not HTML"
    );
    a.text()
}

/// What a therapist must never read on the page: request paths, enum names, interval
/// notation, snake_case field names.
fn assert_plain(html: &str) {
    let text = visible_text(html);
    for bad in [
        "needs.",
        "rider.",
        "BreedTemplate",
        "BreedMass",
        "breed_template",
        "breed_mass",
        "dynamic_load_factor",
        "peak_force_n",
        "require_sound",
        "excluded_limit",
        "(0,",
        "0.2]",
        "null",
    ] {
        assert!(!text.contains(bad), "the page shows {bad:?}:\n{text}");
    }
}

/// The text between tags, outside `<script>` and `<style>` and attribute values: what a
/// reader sees.
fn visible_text(html: &str) -> String {
    let mut rest = html.to_string();
    for tag in ["script", "style"] {
        while let Some(a) = rest.find(&format!("<{tag}")) {
            let close = format!("</{tag}>");
            let b = rest[a..]
                .find(&close)
                .map_or(rest.len(), |b| a + b + close.len());
            rest.replace_range(a..b, " ");
        }
    }
    let mut out = String::new();
    let mut in_tag = false;
    for c in rest.chars() {
        match c {
            '<' => in_tag = true,
            '>' => {
                in_tag = false;
                out.push(' ');
            }
            _ if !in_tag => out.push(c),
            _ => {}
        }
    }
    out
}

#[tokio::test]
async fn the_match_page_shows_verdicts_movement_confidence_and_demo_horses_in_words() {
    let app = TestApp::demo().await;
    let html = page(&app.get("/match?rider_mass_kg=45").await, 200);
    for needle in [
        "fixed thresholds, the same for every herd",
        "Gentler than",
        "other horses here",
        "demo horse",
        "High confidence",
        "href=\"/help#bands\"",
        "href=\"/help#verdict\"",
        // The adult with no targets is told that every safe horse fits, and why this order.
        "Fits (6)",
        "every horse that passes them fits",
        "most trusted predictions first, then the heavier horse first",
        "Left out by the rules (1)",
        "1 horse is not known to be sound",
    ] {
        assert!(html.contains(needle), "lacks {needle:?}:\n{html}");
    }
    // The plots are for this rider and share one axis.
    let axes: std::collections::BTreeSet<&str> = html
        .split("plot.svg?rider_mass_kg=45&#38;y_max=")
        .skip(1)
        .map(|s| s.split('"').next().unwrap_or(""))
        .collect();
    assert_eq!(axes.len(), 1, "{axes:?}");
    assert_eq!(html.matches("plot.svg?rider_mass_kg=45").count(), 6);
    // And the plots are there to be shown.
    let src = html
        .split("src=\"")
        .find(|s| s.starts_with("/api/v1/horses/") && s.contains("plot.svg"))
        .and_then(|s| s.split('"').next())
        .expect("a plot")
        .replace("&#38;", "&");
    let svg = app.get(&src).await;
    assert_eq!(svg.status, 200, "{src}: {}", svg.text());
    assert!(svg.text().contains("<svg"), "{src}");
    assert_plain(&html);
}

#[tokio::test]
async fn an_intensity_preset_on_the_form_ranks_the_band_first_and_says_how() {
    let app = TestApp::demo().await;
    let html = page(
        &app.get("/match?form=match&rider_mass_kg=45&intensity=gentle")
            .await,
        200,
    );
    assert!(
        html.contains("Asked for gentle movement: targets for both the peak"),
        "{html}"
    );
    // The page groups the horses by verdict, with what each verdict means: the demo's
    // horses all lie below the gentle load-factor cut, and some swing more than the gentle
    // range allows.
    for group in ["Fits (", "Fits partly ("] {
        assert!(html.contains(group), "lacks {group:?}: {html}");
    }
    assert!(html.contains("misses each by no more than 5 %"), "{html}");
    // None of them reaches the strong cuts: for a strong rider every horse misses both,
    // the load factor by more than 5 %.
    let strong = page(
        &app.get("/match?form=match&rider_mass_kg=45&intensity=strong")
            .await,
        200,
    );
    assert!(strong.contains("Does not fit ("), "{strong}");
    assert!(!strong.contains("Fits ("), "{strong}");
    assert!(strong.contains("well outside it"), "{strong}");
    assert!(
        html.contains("<option value=\"gentle\" selected"),
        "the choice is kept: {html}"
    );
    // Horses outside the gentle band say that they miss it, never with a full match.
    assert!(html.contains("Misses the force range target"), "{html}");
    for chunk in html
        .split("<li>")
        .filter(|c| c.contains("class=\"headline misses\""))
    {
        assert!(
            !chunk.contains("Match <strong>100%</strong>"),
            "a miss shown as a full match: {chunk}"
        );
    }
    assert_plain(&html);
    let bad = page(
        &app.get("/match?form=match&rider_mass_kg=45&intensity=wild")
            .await,
        422,
    );
    assert!(
        bad.contains("choose gentle, moderate, strong or any")
            || bad.contains("Choose gentle, moderate, strong or any"),
        "{bad}"
    );
}

#[tokio::test]
async fn when_no_horse_passes_the_page_names_the_nearest_and_the_rule_that_keeps_each_out() {
    let app = TestApp::demo().await;
    let html = page(
        &app.get("/match?rider_mass_kg=45&horse_height_m_max=1.0")
            .await,
        200,
    );
    assert!(html.contains("No horse passes every rule"), "{html}");
    assert!(html.contains("These come nearest"), "{html}");
    let nearest = html
        .split("These come nearest")
        .nth(1)
        .and_then(|s| s.split("</div>").next())
        .expect("the nearest block");
    assert_eq!(
        nearest.matches("<li><a href=\"/horses/").count(),
        3,
        "{nearest}"
    );
    assert!(nearest.contains("Horse height"), "{nearest}");
    assert_plain(&html);
}

#[tokio::test]
async fn leaving_out_the_demo_horses_and_bad_masses_are_said_in_words() {
    let app = TestApp::demo().await;
    let html = page(
        &app.get("/match?form=match&rider_mass_kg=45&exclude_demo=on")
            .await,
        200,
    );
    assert!(
        html.contains("7 horses are made-up demo horses, left out as asked"),
        "{html}"
    );
    assert!(
        html.contains("fixed thresholds, the same for every herd"),
        "{html}"
    );
    let bad = page(&app.get("/match?rider_mass_kg=400").await, 422);
    assert!(
        bad.contains("above the heaviest rider this service accepts, 250 kg"),
        "{bad}"
    );
    assert_plain(&bad);
}

/// The answer is bounded: the page lists the API's default 50 excluded horses,
/// counts all of them per rule in words, and says that the list is the first part.
#[tokio::test]
async fn a_herd_with_many_excluded_horses_lists_the_first_fifty_and_counts_them_all() {
    let app = TestApp::demo().await;
    // A breed nobody has recorded: no prediction, so each is excluded for that.
    for i in 0..55 {
        app.horse(&format!("Shire {i:02}"), "Shire", 800.0).await;
    }
    let html = page(&app.get("/match?rider_mass_kg=45").await, 200);
    for needle in [
        "Left out by the rules (56)",
        "55 horses have nothing predicted yet",
        "The first 50 of 56 are listed.",
    ] {
        assert!(html.contains(needle), "lacks {needle:?}:\n{html}");
    }
    let excluded = html
        .split("id=\"excluded-h\"")
        .nth(1)
        .expect("the excluded section");
    assert_eq!(
        excluded.matches("<li><a href=\"/horses/").count(),
        50,
        "{excluded}"
    );
    assert_plain(&html);
}

#[tokio::test]
async fn the_horse_list_and_the_horse_page_show_one_movement_word_and_the_herd_position() {
    let app = TestApp::demo().await;
    let html = page(&app.get("/horses").await, 200);
    assert!(
        html.contains("fixed thresholds, the same for every herd"),
        "{html}"
    );
    // One word per horse (never "… by load factor, … by range"), from the thresholds: the
    // API's intensity for each horse, which api::matches checks against the thresholds.
    assert!(!html.contains("by load factor"), "{html}");
    let answer = app
        .post_json(
            "/api/v1/matches",
            &serde_json::json!({"rider": {"mass_kg": 50}, "needs": {"require_sound": false}}),
        )
        .await
        .json();
    let words: Vec<String> = answer["items"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["intensity"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(words.len(), 7);
    let cells: Vec<&str> = html
        .split("data-label=\"Movement\" class=\"key\">")
        .skip(1)
        .map(|c| c.split([' ', '<']).next().unwrap_or(""))
        .collect();
    // "Gentle." on the page is `gentle` in the API.
    let mut cells_sorted: Vec<String> = cells
        .iter()
        .map(|c| c.trim_end_matches('.').to_lowercase())
        .collect();
    let mut words_sorted = words.clone();
    cells_sorted.sort();
    words_sorted.sort();
    assert_eq!(cells_sorted, words_sorted, "{html}");
    assert!(html.contains("Gentler than"), "{html}");
    assert_plain(&html);
    let list = app.get("/api/v1/horses?limit=1").await.json();
    let id = list["items"][0]["id"].as_str().expect("an id").to_string();
    let html = page(&app.get(&format!("/horses/{id}")).await, 200);
    assert!(html.contains("Movement"), "{html}");
    assert!(html.contains("other horses here"), "{html}");
    assert!(html.contains("How far to trust it"), "{html}");
    assert_plain(&html);
}

#[tokio::test]
async fn a_trial_whose_sensors_read_30_percent_low_shows_the_sensor_check_and_what_to_look_at() {
    let app = TestApp::new().await;
    let id = app.horse("Low sensors", "Quarter Horse", 480.0).await;
    let mut p = horseback::synth::SynthParams::new(21, "Quarter Horse", 480.0);
    p.noise_n = 1.0;
    p.sensor_gain = 0.7;
    let trial = app.upload_generated(&id, &p).await;
    let html = page(&app.get(&format!("/trials/{trial}")).await, 200);
    for needle in [
        "Sensor check (measured mean ÷ the load&#39;s weight)",
        "0.70, outside 0.90 to 1.10",
        "averages the load&#39;s weight over a stride",
        "area factor",
    ] {
        assert!(
            html.contains(needle) || html.contains(&needle.replace("&#39;", "'")),
            "lacks {needle:?}:\n{html}"
        );
    }
}

#[tokio::test]
async fn a_match_ranks_horses_with_reasons_and_links_to_them() {
    let app = TestApp::new().await;
    let (id, _, _) = horse_with_trial(&app, "Bella").await;
    let small = app.horse("Tiny", "Quarter Horse", 150.0).await;
    app.run_jobs().await;
    let a = app
        // Soundness not required: Bella has one side recorded, so her soundness is unknown.
        .get("/match?form=match&rider_mass_kg=60&peak_force_n_min=100&peak_force_n_max=&source_fitted=on&source_breed_mass=on&source_breed_template=on")
        .await;
    assert_page(
        &a,
        200,
        &[
            "Ranked horses (1)",
            "Fits (1)",
            &format!("<a href=\"/horses/{id}\">Bella</a>"),
            "Why this score",
            "Peak back force",
            "Left out by the rules (1)",
            &format!("<a href=\"/horses/{small}\">Tiny</a>"),
            "Rider-to-horse mass",
            "value=\"100\"",
        ],
    );
    let a = app.get("/match?rider_mass_kg=sixty&max_load_ratio=3").await;
    assert_page(
        &a,
        422,
        &[
            "id=\"rider_mass_kg-error\"",
            "“sixty” is not a number",
            "value=\"sixty\"",
        ],
    );
    // The limit is a percentage on the form; a link of the earlier share still reads, and
    // its error stands beside the same field.
    let a = app.get("/match?rider_mass_kg=60&max_load_pct=300").await;
    assert_page(
        &a,
        422,
        &[
            "id=\"max_load_pct-error\"",
            "at most 100 % of the horse",
            "value=\"300\"",
        ],
    );
    let a = app.get("/match?rider_mass_kg=60&max_load_ratio=3").await;
    assert_page(&a, 422, &["id=\"max_load_pct-error\""]);
    let a = app
        .get("/match?form=match&rider_mass_kg=60&max_load_pct=15")
        .await;
    assert_page(&a, 200, &["value=\"15\"", "15 %"]);
}

#[tokio::test]
async fn the_match_form_offers_every_prediction_source_the_help_explains() {
    let app = TestApp::new().await;
    let help = page(&app.get("/help").await, 200);
    let explained = help.matches("<div id=\"source-").count();
    let form = page(&app.get("/match").await, 200);
    let offered = form.matches("name=\"source_").count();
    assert_eq!((explained, offered), (4, 4), "{form}");
    assert!(
        form.contains("name=\"source_measured_imu\"") && form.contains("phone on its saddle"),
        "{form}"
    );
}

/// A rider's peak force stands beside the rider's own weight, and the limit on the rider's
/// mass reads as a percentage of the horse's: in each ranked horse's checks and in the
/// reasons a horse is left out.
#[tokio::test]
async fn a_riders_peak_stands_beside_their_weight_and_the_load_limit_reads_in_percent() {
    let app = TestApp::demo().await;
    let html = page(&app.get("/match?rider_mass_kg=45").await, 200);
    let ranked = html.matches("plot.svg?rider_mass_kg=45").count();
    assert!(ranked >= 2, "{html}");
    assert_eq!(
        super::assert_peaks_beside_weight(&html, "the rider's weight", 45.0, 0),
        ranked,
        "one per ranked horse: {html}"
    );
    assert!(html.contains("href=\"/help#above-weight\""), "{html}");
    let text = html.replace("&#39;", "'");
    assert!(text.contains("at most 20 % of the horse's mass"), "{text}");
    assert_eq!(super::fraction_of_the_horse(&html), None);
    // 200 kg is above a fifth of every demo horse's mass: each is left out for it.
    let heavy = page(&app.get("/match?rider_mass_kg=200").await, 200).replace("&#39;", "'");
    assert!(heavy.contains("No horse passes every rule"), "{heavy}");
    assert!(
        heavy.contains("rider (200 kg) is ") && heavy.contains("above the allowed 20 %"),
        "{heavy}"
    );
    assert!(
        heavy.contains("more than the allowed percentage of the horse's mass"),
        "{heavy}"
    );
    assert_eq!(super::fraction_of_the_horse(&heavy), None, "{heavy}");
    assert_plain(&heavy);
}
