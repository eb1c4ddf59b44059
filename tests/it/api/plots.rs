//! The plots (`/api/v1/horses/{id}/prediction/plot.svg`, `/api/v1/trials/{id}/plot.svg`)
//! as the pages show them: titles that fit their width, text legible on a phone, the load's
//! weight and the strikes drawn, and `y_max` for a common axis.

use crate::api_helpers::{class_texts, horse_with_trial, svg_doc, TestApp};

#[tokio::test]
async fn the_plots_titles_fit_their_width_and_the_load_weight_and_strikes_are_drawn() {
    let app = TestApp::new().await;
    let long = "Demo TB H1 (thesis thoroughbred H1), the quiet grey one in the far paddock";
    let (id, trial, _) = horse_with_trial(&app, long).await;
    for uri in [
        format!("/api/v1/horses/{id}/prediction/plot.svg"),
        format!("/api/v1/horses/{id}/prediction/plot.svg?rider_mass_kg=45"),
        format!("/api/v1/trials/{trial}/plot.svg?kind=back"),
        format!("/api/v1/trials/{trial}/plot.svg?kind=grf"),
    ] {
        let a = app.get(&uri).await;
        let doc = svg_doc(&a);
        let root = doc.root_element();
        let width: f64 = root
            .attribute("viewBox")
            .and_then(|v| v.split(' ').nth(2))
            .and_then(|w| w.parse().ok())
            .expect("a viewBox width");
        let title = class_texts(&doc, "title");
        assert!(
            title.join(" ").contains(long),
            "{uri}: the whole name, wrapped: {title:?}"
        );
        for n in doc.descendants().filter(|n| n.has_tag_name("text")) {
            let size: f64 = n
                .ancestors()
                .find_map(|a| a.attribute("font-size"))
                .and_then(|s| s.parse().ok())
                .expect("a font size");
            let bold = n
                .ancestors()
                .any(|a| a.attribute("font-weight") == Some("bold"));
            let text = n.text().unwrap_or("");
            let w = horseback::plot::text_width(text, size, bold);
            assert!(
                w <= width,
                "{uri}: “{text}” is about {w:.0} wide in {width}"
            );
            assert!(
                size / width * 360.0 >= 11.0,
                "{uri}: “{text}” under 11 px on a phone"
            );
        }
        let strikes = class_texts(&doc, "strikes");
        assert!(
            strikes.iter().any(|s| s == "Fore strike"),
            "{uri}: {strikes:?}"
        );
        assert!(
            strikes.iter().any(|s| s == "Hind strike"),
            "{uri}: {strikes:?}"
        );
        let weight = doc
            .descendants()
            .find(|n| n.attribute("class") == Some("weight-line"));
        assert_eq!(
            weight.is_some(),
            !uri.ends_with("grf"),
            "{uri}: the weight line"
        );
        let legend = class_texts(&doc, "weight-legend");
        if uri.ends_with("prediction/plot.svg") {
            assert_eq!(legend, ["Weight of the load (12 kg): 117.7 N"], "{uri}");
        } else if uri.contains("rider_mass_kg=45") {
            assert_eq!(legend, ["Weight of the rider (45 kg): 441.3 N"], "{uri}");
        }
    }
    // No enum names or Debug output in a plot either.
    let svg = app
        .get(&format!("/api/v1/horses/{id}/prediction/plot.svg"))
        .await
        .text();
    for bad in ["(Fitted)", "(BreedMass)", "(BreedTemplate)", "Some("] {
        assert!(!svg.contains(bad), "{bad} in the plot");
    }
}

#[tokio::test]
async fn y_max_sets_a_common_axis_and_anything_but_a_positive_number_of_newtons_is_a_422() {
    let app = TestApp::new().await;
    let (id, trial, _) = horse_with_trial(&app, "Bella").await;
    for base in [
        format!("/api/v1/horses/{id}/prediction/plot.svg?"),
        format!("/api/v1/horses/{id}/prediction/plot.svg?rider_mass_kg=60&"),
        format!("/api/v1/trials/{trial}/plot.svg?kind=back&"),
    ] {
        let a = app.get(&format!("{base}y_max=1000")).await;
        let doc = svg_doc(&a);
        let ticks = class_texts(&doc, "y-ticks");
        assert_eq!(
            ticks.first().map(String::as_str),
            Some("0"),
            "{base}: {ticks:?}"
        );
        assert_eq!(
            ticks.last().map(String::as_str),
            Some("1000"),
            "{base}: {ticks:?}"
        );
        for bad in ["0", "-10", "NaN", "inf", "1e9", "heavy"] {
            let p = app.get(&format!("{base}y_max={bad}")).await.problem(422);
            assert_eq!(p["errors"][0]["field"], "y_max", "{base}{bad}: {p}");
            let message = p["errors"][0]["message"].as_str().expect("a message");
            assert!(
                message.contains("above 0") && message.contains("100000"),
                "{message}"
            );
        }
    }
    // Documented.
    let doc = crate::api_helpers::openapi_json();
    for path in [
        "/api/v1/horses/{id}/prediction/plot.svg",
        "/api/v1/trials/{id}/plot.svg",
    ] {
        let params = doc["paths"][path]["get"]["parameters"]
            .as_array()
            .expect("parameters");
        assert!(
            params.iter().any(|p| p["name"] == "y_max"),
            "{path} does not document y_max"
        );
    }
}
