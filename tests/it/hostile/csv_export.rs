//! A formula in free text: stored as text, and neutralised in the CSV export.

use super::cases::{base_csv, FORMULA};
use crate::api_helpers::TestApp;

#[tokio::test]
async fn a_formula_in_text_is_stored_as_text_and_neutralised_in_the_csv_export() {
    let app = TestApp::new().await;
    let horse = app.horse(FORMULA, "Quarter Horse", 500.0).await;
    let notes = "%3Dcmd%7C%27%20%2FC%20calc%27%21A0";
    let a = app
        .body(
            axum::http::Method::POST,
            &format!("/api/v1/horses/{horse}/trials?notes={notes}&file_name=%3DHYPERLINK.csv"),
            "text/csv",
            base_csv().into_bytes(),
        )
        .await;
    assert_eq!(a.status.as_u16(), 202, "{}", a.text());
    let trial = a.json()["trial_id"].as_str().expect("id").to_string();
    app.run_jobs().await;
    // JSON keeps the text as given: it is data, and JSON is no spreadsheet.
    let t = app.get(&format!("/api/v1/trials/{trial}")).await.json();
    assert_eq!(t["metadata"]["notes"], FORMULA, "{t}");
    assert_eq!(t["status"], "done", "{t}");
    let csv = app
        .get(&format!("/api/v1/trials/{trial}/series?format=csv"))
        .await
        .text();
    let mut cells = 0;
    for line in csv.lines() {
        for cell in line.split(',') {
            cells += 1;
            let numeric = cell.is_empty() || cell.parse::<f64>().is_ok();
            assert!(
                numeric || !cell.starts_with(['=', '+', '-', '@', '\t', '\r']),
                "a text cell a spreadsheet would run: {cell:?}"
            );
        }
    }
    assert!(cells > 1000, "the export has its cells");
    // Numbers stay numbers: a negative force is not prefixed.
    assert!(
        csv.lines().skip(1).any(|l| l
            .split(',')
            .any(|c| c.starts_with('-') && c.parse::<f64>().is_ok())),
        "negative numbers are written as numbers"
    );
    assert_eq!(
        horseback::api::trials::csv_text(FORMULA),
        format!("'{FORMULA}"),
        "the text-cell writer neutralises"
    );
    assert_eq!(horseback::api::trials::csv_text("-1.5 N"), "'-1.5 N");
}
