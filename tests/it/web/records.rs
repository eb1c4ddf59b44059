//! A centre's records on the pages: the horse page's history and how riders got on with
//! it (editors only), the comparison page, the horse list's compare checkboxes, spreadsheet
//! link and paging, the match results' link to compare, and the print header with the
//! centre's name.

use horseback::auth::Role;
use serde_json::{json, Value};

use super::{html, page};
use crate::api_helpers::TestApp;

async fn rider(app: &TestApp, body: Value) -> String {
    let a = app.post_json("/api/v1/riders", &body).await;
    assert_eq!(a.status, 201, "{}", a.text());
    a.json()["id"].as_str().expect("id").to_string()
}

async fn session(app: &TestApp, rider: &str, horse: &str, outcome: i64) {
    let a = app
        .post_json(
            &format!("/api/v1/riders/{rider}/sessions"),
            &json!({"horse_id": horse, "date": "2026-12-01", "minutes": 30, "outcome": outcome}),
        )
        .await;
    assert_eq!(a.status, 201, "{}", a.text());
}

#[tokio::test]
async fn the_horse_page_plots_its_history_and_shows_editors_how_riders_got_on() {
    let app = TestApp::demo().await;
    let horses = app.get("/api/v1/horses?limit=1").await.json();
    let h = horses["items"][0]["id"]
        .as_str()
        .expect("a demo horse")
        .to_string();
    let gentle = rider(
        &app,
        json!({"name": "G. G.", "mass_kg": 40, "needs": {"intensity": "gentle"}}),
    )
    .await;
    let plain = rider(&app, json!({"name": "P. P.", "mass_kg": 55})).await;
    session(&app, &gentle, &h, 4).await;
    session(&app, &gentle, &h, 5).await;
    session(&app, &plain, &h, 2).await;

    let editor = app.login_cookie(Role::Editor).await;
    let text = html(
        &page(&app, &editor, &format!("/horses/{h}")).await,
        200,
        &[
            &format!(r#"src="/api/v1/horses/{h}/history/plot.svg""#),
            r#"href="/help#history""#,
            "Ridden by 2 riders in 3 sessions.",
            "Riders who need gentle movement",
            "Riders with no movement set in their needs",
            r#"href="/help#outcome""#,
            &format!(r#"href="/compare?horses={h}""#),
        ],
    );
    // Gentle: outcomes 4 and 5 by one rider, mean (4 + 5) / 2 = 4.5; no preset: 2.
    assert!(
        text.contains("4.5 of 5 (went well)") || text.contains("4.5 of 5 (went very well)"),
        "{text}"
    );
    assert!(text.contains("2.0 of 5 (went rather badly)"), "{text}");
    let gentle_at = text
        .find("Riders who need gentle movement")
        .expect("gentle row");
    let none_at = text
        .find("Riders with no movement set")
        .expect("no-preset row");
    assert!(
        gentle_at < none_at,
        "the presets first, riders without one last"
    );
    // No rider's name on a horse's page, even for an editor.
    assert!(!text.contains("G. G.") && !text.contains("P. P."));

    // A viewer sees the history, but neither the count nor the means.
    let viewer = app.login_cookie(Role::Viewer).await;
    let text = html(
        &page(&app, &viewer, &format!("/horses/{h}")).await,
        200,
        &["/history/plot.svg", "only editors and admins see it"],
    );
    for secret in ["Ridden by", "of 5 (", "Riders who need"] {
        assert!(!text.contains(secret), "a viewer sees {secret:?}");
    }
    // A horse nobody rode says so.
    let other = app.horse("Unridden", "Arabian", 400.0).await;
    html(
        &page(&app, &editor, &format!("/horses/{other}")).await,
        200,
        &["No sessions have been recorded on this horse yet."],
    );
}

#[tokio::test]
async fn printed_pages_say_what_they_are_for_which_centre_when_and_by_which_model() {
    let app = TestApp::new()
        .config(|c| c.centre_name = Some("Riding for All, Leeds".into()))
        .await;
    let h = app.horse("Bella", "Arabian", 450.0).await;
    let r = rider(&app, json!({"name": "R. K.", "mass_kg": 45})).await;
    let s = app.login_cookie(Role::Editor).await;
    let d = time::OffsetDateTime::now_utc().date();
    let today = format!("{} {} {}", d.day(), d.month(), d.year());
    let model = horseback::model::MODEL_VERSION;
    for (uri, what) in [
        (format!("/horses/{h}"), "Horse profile: Bella".to_string()),
        (
            format!("/riders/{r}/match"),
            "Match report for R. K.".to_string(),
        ),
        (
            format!("/compare?horses={h}"),
            "Horses compared: Bella".to_string(),
        ),
    ] {
        let a = page(&app, &s, &uri).await;
        let text = html(
            &a,
            a.status.as_u16(),
            &[
                r#"<div class="print-header">"#,
                &what,
                "Riding for All, Leeds",
                &today,
                model,
            ],
        );
        assert!(a.status.as_u16() < 500, "{uri}: {text}");
    }
    // The stylesheet hides the chrome in print and keeps tables and plots whole.
    let css = app.get("/static/style.css").await.text();
    let print = &css[css.find("@media print").expect("a print stylesheet")..];
    for rule in [
        "header.site",
        "footer.site",
        "form",
        "button",
        ".print-header { display: block",
        "break-inside: avoid",
        "max-width: 13cm",
    ] {
        assert!(print.contains(rule), "the print stylesheet lacks {rule:?}");
    }
    assert!(css.contains("@page { size: auto;"), "A4 and Letter alike");
    // Without a centre's name, the header leaves it out.
    let plain = TestApp::new().await;
    let h = plain.horse("Max", "Arabian", 450.0).await;
    let s = plain.login_cookie(Role::Viewer).await;
    let text = html(
        &page(&plain, &s, &format!("/horses/{h}")).await,
        200,
        &["Horse profile: Max</strong></p>"],
    );
    assert!(!text.contains("Riding for All"));
}

#[tokio::test]
async fn the_comparison_page_shows_up_to_four_horses_in_words_and_refuses_more() {
    let app = TestApp::demo().await;
    let list = app.get("/api/v1/horses?limit=5").await.json();
    let items = list["items"].as_array().expect("items");
    let ids: Vec<&str> = items
        .iter()
        .map(|h| h["id"].as_str().expect("id"))
        .collect();
    let names: Vec<&str> = items
        .iter()
        .map(|h| h["name"].as_str().expect("name"))
        .collect();
    let viewer = app.login_cookie(Role::Viewer).await;
    let two = format!("/compare?horses={},{}", ids[0], ids[1]);
    let text = html(
        &page(&app, &viewer, &two).await,
        200,
        &[
            names[0],
            names[1],
            &format!(
                r#"src="/api/v1/compare/plot.svg?horses={},{}""#,
                ids[0], ids[1]
            ),
            "Where the prediction comes from",
            "Soundness",
            "other horses here",
            "fixed thresholds, the same for every herd",
            "under 12 kg",
            r#"href="/help#compare""#,
        ],
    );
    assert!(!text.contains(names[2]), "only the horses asked for");
    // The horse list's checkboxes send one `horses` per horse: the same page.
    let ticked = format!("/compare?horses={}&horses={}", ids[0], ids[1]);
    html(
        &page(&app, &viewer, &ticked).await,
        200,
        &[names[0], names[1]],
    );
    // For a rider of 45 kg, each horse's peak is its 12 kg peak scaled by 45 / 12.
    let scaled = format!("{two}&rider_mass_kg=45");
    let text = html(
        &page(&app, &viewer, &scaled).await,
        200,
        &[
            "for the rider",
            "rider_mass_kg=45",
            "in proportion to the load",
        ],
    );
    let p = app
        .get(&format!("/api/v1/horses/{}/prediction", ids[0]))
        .await
        .json();
    let peak12 = p["profile"]["back_force_n"]
        .as_array()
        .expect("profile")
        .iter()
        .map(|v| v.as_f64().expect("n"))
        .fold(f64::MIN, f64::max);
    let load = p["load_kg"].as_f64().expect("load");
    let want = format!("{:.0} N", peak12 * 45.0 / load);
    assert!(
        text.contains(&want),
        "the rider's peak {want} is on the page"
    );
    assert!(
        peak12 * 45.0 / load >= 45.0 * 9.80665,
        "no peak below the rider's weight"
    );
    // Refusals, each a page that says what to do.
    let five = format!("/compare?horses={}", ids.join(","));
    html(
        &page(&app, &viewer, &five).await,
        422,
        &["too many to compare", "at most 4"],
    );
    html(
        &page(&app, &viewer, "/compare").await,
        422,
        &["no horse to compare", "1 to 4"],
    );
    html(
        &page(&app, &viewer, "/compare?horses=bella").await,
        422,
        &["does not name horses to compare"],
    );
    let gone = "/compare?horses=0191d2a4-0000-7000-8000-000000000000";
    let text = html(
        &page(&app, &viewer, gone).await,
        422,
        &["does not exist any more"],
    );
    assert!(!text.contains("0191d2a4"), "no id on the page");
    html(
        &page(&app, &viewer, &format!("{two}&rider_mass_kg=400")).await,
        422,
        &["from 8 to 250"],
    );
    // A rider's record: editors only (personal data).
    let r = rider(&app, json!({"name": "R. K.", "mass_kg": 45})).await;
    let text = html(
        &page(&app, &viewer, &format!("{two}&rider={r}")).await,
        403,
        &["Only editors and admins"],
    );
    assert!(!text.contains("R. K."));
    let viewer_page = html(&page(&app, &viewer, &two).await, 200, &[]);
    assert!(
        !viewer_page.contains("R. K."),
        "a viewer is offered no riders"
    );
    let editor = app.login_cookie(Role::Editor).await;
    html(
        &page(&app, &editor, &format!("{two}&rider={r}")).await,
        200,
        &["for a rider of 45 kg (R. K.)", "rider_mass_kg=45"],
    );
    html(
        &page(&app, &editor, &two).await,
        200,
        &[&format!(r#"<option value="{r}">R. K. (45 kg)</option>"#)],
    );
    html(
        &page(&app, &editor, &format!("{two}&rider={r}&rider_mass_kg=50")).await,
        422,
        &["not both"],
    );
}

#[tokio::test]
async fn the_horse_list_ticks_horses_to_compare_links_its_spreadsheet_and_pages() {
    let app = TestApp::new().await;
    app.many_horses(201, |i| if i % 2 == 0 { "Arabian" } else { "Haflinger" })
        .await;
    let s = app.login_cookie(Role::Viewer).await;
    let first = html(
        &page(&app, &s, "/horses").await,
        200,
        &[
            r#"<form method="get" action="/compare""#,
            r#"type="checkbox" name="horses""#,
            "Compare selected",
            r#"href="/api/v1/horses.csv""#,
            "200 of 201 horses on this page.",
            "Next page",
        ],
    );
    assert_eq!(
        first.matches(r#"type="checkbox" name="horses""#).count(),
        200
    );
    assert!(first.contains("Horse 199") && !first.contains("Horse 200"));
    let next = first
        .split(r#"<a href=""#)
        .find_map(|s| {
            s.split_once(r#"" rel="next""#)
                .map(|(href, _)| href.replace("&#38;", "&").replace("&amp;", "&"))
        })
        .expect("a next page link");
    let second = html(
        &page(&app, &s, &next).await,
        200,
        &["Horse 200", "First page"],
    );
    assert!(
        !second.contains("Horse 199") && !second.contains("Next page"),
        "{second}"
    );
    // The filters travel with the next page, and the spreadsheet link takes the text search.
    let found = html(
        &page(&app, &s, "/horses?q=horse").await,
        200,
        &["q=horse&#38;after=", r#"href="/api/v1/horses.csv?q=horse""#],
    );
    assert!(
        found.contains("200 of 201 horses match on this page."),
        "{found}"
    );
    html(
        &page(&app, &s, "/horses?after=bella").await,
        422,
        &["does not exist"],
    );
}

#[tokio::test]
async fn match_results_link_to_a_comparison_of_the_top_horses() {
    let app = TestApp::demo().await;
    let viewer = app.login_cookie(Role::Viewer).await;
    let text = html(
        &page(&app, &viewer, "/match?form=match&rider_mass_kg=45").await,
        200,
        &["Compare the top horses side by side", "/compare?horses="],
    );
    let link = text
        .split(r#"href=""#)
        .find_map(|s| {
            s.strip_prefix("/compare?horses=")
                .map(|rest| rest.split('"').next().unwrap_or("").replace("&#38;", "&"))
        })
        .expect("a compare link");
    let (ids, mass) = link
        .split_once("&rider_mass_kg=")
        .expect("the rider's mass goes with it");
    assert_eq!(mass, "45");
    let n = ids.split(',').count();
    assert!((2..=4).contains(&n), "{ids}");
    // It opens, and shows the horses ranked first, in order.
    let compared = html(
        &page(&app, &viewer, &format!("/compare?horses={link}")).await,
        200,
        &["for the rider"],
    );
    let first_ranked = text
        .split("<ol class=\"matches\"")
        .nth(1)
        .and_then(|s| s.split("</a>").next())
        .and_then(|s| s.rsplit('>').next())
        .expect("the first ranked horse");
    assert!(compared.contains(first_ranked), "{first_ranked}");
}

/// How many peaks the page at `uri` sets beside the weight of `mass_kg` (`whose` weight,
/// shown with `decimals`), each checked against that mass.
async fn peaks_on(
    app: &TestApp,
    s: &crate::api_helpers::WebSession,
    uri: &str,
    (whose, mass_kg, decimals): (&str, f64, i32),
) -> usize {
    let text = html(&page(app, s, uri).await, 200, &[]);
    super::assert_peaks_beside_weight(&text, whose, mass_kg, decimals)
}

/// The comparison sets each peak beside the weight it lifts: the rider's for a rider's
/// mass or record, the 12 kg reference load's without one; the horse and trial pages the
/// load's too.
#[tokio::test]
async fn the_comparison_sets_each_peak_beside_the_riders_or_the_loads_weight() {
    let app = TestApp::demo().await;
    let editor = app.login_cookie(Role::Editor).await;
    let horses = app.get("/api/v1/horses?limit=2").await.json();
    let ids: Vec<&str> = horses["items"]
        .as_array()
        .expect("items")
        .iter()
        .map(|h| h["id"].as_str().expect("id"))
        .collect();
    let both = ids.join(",");
    let r = rider(&app, json!({"name": "A. B.", "mass_kg": 38.5})).await;
    let trials = app
        .get(&format!("/api/v1/horses/{}/trials", ids[0]))
        .await
        .json();
    let trial = trials["items"][0]["id"].as_str().expect("a demo trial");
    let load = ("the 12 kg load's weight", 12.0, 1);
    for (uri, weight, count) in [
        (format!("/compare?horses={both}"), load, 2),
        (format!("/horses/{}", ids[0]), load, 1),
        (format!("/trials/{trial}"), load, 1),
        (
            format!("/compare?horses={both}&rider_mass_kg=45"),
            ("the rider's weight", 45.0, 0),
            2,
        ),
        (
            format!("/compare?horses={both}&rider={r}"),
            ("the rider's weight", 38.5, 0),
            2,
        ),
    ] {
        assert_eq!(peaks_on(&app, &editor, &uri, weight).await, count, "{uri}");
    }
}
