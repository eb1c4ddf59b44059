//! `/breeds`: the breed models, their horses' plots on one force axis.

use super::assert_page;
use crate::api_helpers::{class_texts, svg_doc, TestApp};

#[tokio::test]
async fn the_breeds_page_plots_its_horses_on_one_force_axis() {
    let app = TestApp::new().await;
    horseback::server::load_demo(&app.state)
        .await
        .expect("load the demo");
    app.run_jobs().await;
    let a = app.get("/breeds").await;
    assert_page(&a, 200, &["the same force axis, from 0 to"]);
    let text = a.text();
    let tops: std::collections::BTreeSet<&str> = text
        .split("/prediction/plot.svg?y_max=")
        .skip(1)
        .filter_map(|s| s.split('"').next())
        .collect();
    assert_eq!(tops.len(), 1, "one common axis: {tops:?}");
    let plots = text.matches("/prediction/plot.svg?y_max=").count();
    assert!(plots >= 3, "{plots} plots");
    let top: f64 = tops
        .iter()
        .next()
        .expect("a top")
        .parse()
        .expect("a number");
    let svg = app
        .get(
            &text
                .split("<img src=\"")
                .nth(1)
                .and_then(|s| s.split('"').next())
                .expect("a plot")
                .replace("&#38;", "&"),
        )
        .await;
    let doc = svg_doc(&svg);
    let ticks = class_texts(&doc, "y-ticks");
    assert_eq!(
        ticks.last().map(|t| t.parse::<f64>().expect("n")),
        Some(top)
    );
}
