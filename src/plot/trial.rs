//! A processed trial's plots ([`trial_plot_svg`]): the back force (model against
//! measured), the joint reaction forces, or the ground reaction forces, over the stride.

use super::figure::Figure;
use super::Marks;
use crate::pipeline::{ModelKind, TrialResult};

/// Which of a trial's plots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrialPlot {
    /// Back force: model against measured (with r and RMSE when fitted), N vs % stride.
    Back,
    /// Joint reaction forces: fore top (the thesis's shoulder) and hip, N vs % stride.
    Jrf,
    /// Ground reaction forces: fore and hind, vertical and craniocaudal, N vs % stride.
    Grf,
}

/// A complete standalone SVG document for one trial's plot. The back-force plot draws the
/// load's weight; every plot marks the hind strike (from the trial's stride) unless
/// `marks` gives its own.
pub fn trial_plot_svg(result: &TrialResult, kind: TrialPlot, title: &str, marks: &Marks) -> String {
    let s = &result.series;
    let x = &s.phase_pct;
    let mut marks = marks.clone();
    if marks.hind_strike_pct.is_none() && result.stride.hind_phase.is_finite() {
        marks.hind_strike_pct = Some(100.0 * result.stride.hind_phase);
    }
    if kind == TrialPlot::Back && marks.weight.is_none() {
        marks.weight = Marks::load_weight(result.load_kg, "the load");
    }
    if kind != TrialPlot::Back {
        marks.weight = None;
    }
    let mut fig = Figure::new(title, marks);
    match kind {
        TrialPlot::Back => {
            fig.line("Back force, model", x, &s.back_force_model_n, 0);
            match &s.back_force_measured_n {
                Some(m) => fig.line("Back force, measured", x, m, 1),
                None => fig.note("No back sensors: no measured back force."),
            }
            if let Some(fit) = &result.fit {
                fig.note(&format!("r = {:.3}, RMSE = {:.1} N", fit.r, fit.rmse_n));
            }
        }
        TrialPlot::Jrf => {
            match &s.fore_top_force_n {
                Some(f) => fig.line("Fore top (thoracic sling) force", x, f, 0),
                None => fig.note(
                    "Fore top (thoracic sling) force not available (needs fore-limb markers).",
                ),
            }
            match &s.hip_force_n {
                Some(h) => fig.line("Hip force", x, h, 1),
                None => fig.note("Hip force not available (needs hind-limb markers)."),
            }
        }
        TrialPlot::Grf => {
            fig.line("Fore vertical GRF", x, &s.fore_grf_z_n, 0);
            fig.line("Hind vertical GRF", x, &s.hind_grf_z_n, 1);
            fig.line("Fore craniocaudal GRF", x, &s.fore_grf_y_n, 2);
            fig.line("Hind craniocaudal GRF", x, &s.hind_grf_y_n, 3);
        }
    }
    if result.model == ModelKind::Approximate && kind != TrialPlot::Grf {
        fig.note("approximate model (vertical GRFs)");
    }
    fig.render()
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{group_texts, parse, processed, texts};
    use super::*;

    #[test]
    fn every_trial_plot_is_a_standalone_svg_with_axes_title_and_legend() {
        let r = processed(true);
        for (kind, legend) in [
            (
                TrialPlot::Back,
                vec!["Back force, model", "Back force, measured"],
            ),
            (
                TrialPlot::Jrf,
                vec!["Fore top (thoracic sling) force", "Hip force"],
            ),
            (
                TrialPlot::Grf,
                vec![
                    "Fore vertical GRF",
                    "Hind vertical GRF",
                    "Fore craniocaudal GRF",
                    "Hind craniocaudal GRF",
                ],
            ),
        ] {
            let svg = trial_plot_svg(&r, kind, "Demo TB H2", &Marks::default());
            let doc = parse(&svg);
            let t = texts(&doc);
            for want in ["Stride (%)", "Force (N)", "Demo TB H2"] {
                assert!(t.iter().any(|s| s == want), "{kind:?} lacks {want:?}");
            }
            assert_eq!(group_texts(&doc, "legend"), legend, "{kind:?}");
            let lines = doc
                .descendants()
                .filter(|n| n.has_tag_name("polyline"))
                .count();
            assert!(
                lines >= legend.len(),
                "{kind:?}: {lines} lines for {} series",
                legend.len()
            );
            assert!(!t.iter().any(|s| s == "No data"));
        }
    }

    #[test]
    fn the_back_plot_states_the_fit_and_the_approximate_model() {
        let mut r = processed(true);
        let fit = r.fit.as_mut().expect("a trial with sensors is fitted");
        fit.r = 0.993;
        fit.rmse_n = 2.1;
        let doc_texts = |r: &TrialResult| {
            texts(&parse(&trial_plot_svg(
                r,
                TrialPlot::Back,
                "t",
                &Marks::default(),
            )))
        };
        assert!(doc_texts(&r).iter().any(|s| s == "r = 0.993, RMSE = 2.1 N"));
        assert!(!doc_texts(&r).iter().any(|s| s.contains("approximate")));
        r.model = ModelKind::Approximate;
        assert!(doc_texts(&r)
            .iter()
            .any(|s| s == "approximate model (vertical GRFs)"));
        let unfitted = processed(false);
        let t = doc_texts(&unfitted);
        assert!(!t.iter().any(|s| s.starts_with("r = ")));
        assert!(!t.iter().any(|s| s == "Back force, measured"));
    }

    #[test]
    fn a_missing_hip_force_is_skipped_with_a_note() {
        let mut r = processed(false);
        r.series.hip_force_n = None;
        let doc_svg = trial_plot_svg(&r, TrialPlot::Jrf, "t", &Marks::default());
        let doc = parse(&doc_svg);
        assert_eq!(
            group_texts(&doc, "legend"),
            ["Fore top (thoracic sling) force"]
        );
        assert!(group_texts(&doc, "notes")
            .iter()
            .any(|s| s.starts_with("Hip force not available")));
    }

    #[test]
    fn series_are_told_apart_by_colour_and_dash() {
        let r = processed(true);
        let svg = trial_plot_svg(&r, TrialPlot::Grf, "t", &Marks::default());
        let doc = parse(&svg);
        let styles: Vec<(String, String)> = doc
            .descendants()
            .filter(|n| n.attribute("class") == Some("legend"))
            .flat_map(|g| g.descendants().filter(|n| n.has_tag_name("line")))
            .map(|n| {
                (
                    n.attribute("stroke").unwrap_or("").to_string(),
                    n.attribute("stroke-dasharray").unwrap_or("").to_string(),
                )
            })
            .collect();
        assert_eq!(styles.len(), 4);
        for i in 0..styles.len() {
            for j in i + 1..styles.len() {
                assert_ne!(styles[i].0, styles[j].0, "colours repeat");
                assert_ne!(styles[i].1, styles[j].1, "dash patterns repeat");
            }
        }
    }
}
