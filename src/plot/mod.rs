//! SVG plots rendered on the server (so they also work in a report or an email).
//!
//! Owns the plots of a processed trial ([`trial_plot_svg`]) and of a back-force profile
//! with its uncertainty band ([`profile_plot_svg`]). Hand-written SVG: no dependency and no
//! font files, since text is plain `<text>` that the viewer renders. Every string that
//! reaches the document is XML-escaped ([`escape_xml`]); titles come from users.
//!
//! Every plot has force (N) against the stride (%, 0–100, from the fore hoof's strike) with
//! "nice" y ticks (steps of 1, 2 or 5 times a power of ten, [`nice_ticks`]), a legend and
//! notes, and [`Marks`]: a subtitle, a dashed line at the load's weight, the hind hoof's
//! strike, and a fixed top of the y axis (`?y_max=`, [`parse_y_max`]) so that several
//! horses' plots share one axis. Colours are the Okabe–Ito palette (safe for the common
//! colour-vision deficiencies) and every series also has its own dash pattern, so the plot
//! reads in greyscale too. Empty or all-NaN input gives a plot that says "No data", never a
//! panic; NaN samples break a line.
//!
//! Sizes: the document is [`WIDTH`] units wide and its text [`FONT_PX`] units high, so that
//! shown across a 390 px phone ([`PHONE_IMAGE_PX`] of image) its labels are at least
//! [`MIN_PHONE_TEXT_PX`] (12 px; the browser test measures every `<text>` of the horse and
//! compare pages' plots there);
//! titles and notes are wrapped to the width by an estimate of their length
//! ([`text_width`]), never cut at the edge.
//!
//! The files: `trial.rs` draws a trial's plots, `profile.rs` a profile's (and several
//! horses' profiles on one axis), `history.rs` a horse's mass, load factor and symmetry
//! over time, `timeline.rs` a phone recording's timeline (acceleration over seconds, not
//! force over the stride); `figure.rs` is
//! the figure they fill (series, band, notes), its layout and its document; `draw.rs`
//! draws its axes, marks, data and legend; `scale.rs` chooses the ticks; `text.rs`
//! escapes, measures and wraps text.

mod draw;
mod figure;
mod history;
mod profile;
mod scale;
#[cfg(test)]
mod test_support;
mod text;
mod timeline;
mod trial;

pub use figure::{FONT_PX, MIN_PHONE_TEXT_PX, PHONE_IMAGE_PX, SUBTITLE_PX, TITLE_PX, WIDTH};
pub use history::history_plot_svg;
pub use profile::{compare_plot_svg, measured_profile_plot_svg, profile_plot_svg, MAX_COMPARED};
pub use scale::{nice_ceiling, nice_ticks};
pub use text::{escape_xml, text_width};
pub use timeline::timeline_plot_svg;
pub use trial::{trial_plot_svg, TrialPlot};

use text::trim_number;

/// Standard gravity, m/s²: the weight line is at `load_kg · g`, the stride mean of the
/// anchored back force (the weight anchor, docs/model.md#weight-anchor).
pub use crate::model::STANDARD_GRAVITY_M_S2;

/// The largest `y_max` a plot takes, N: far above any horse's ground reaction force (a few
/// kN), so a larger value is a typo.
pub const MAX_Y_MAX_N: f64 = 100_000.0;

/// What a plot shows besides its series.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Marks {
    /// A line under the title in smaller type (the load, where the prediction comes from).
    pub subtitle: Option<String>,
    /// The load's weight, N, drawn as a dashed line, and its legend label.
    pub weight: Option<(f64, String)>,
    /// When the hind hoof strikes, % of the stride (the fore hoof strikes at 0 %).
    pub hind_strike_pct: Option<f64>,
    /// The top of the y axis, N, whose bottom is then 0 (one axis for several horses).
    pub y_max_n: Option<f64>,
    /// No hoof events to mark: a phone recording's stride starts at its lowest force.
    pub no_hoof_events: bool,
}

impl Marks {
    /// The weight line of a load of `load_kg` ("Weight of the 12 kg load, 117.7 N").
    pub fn load_weight(load_kg: f64, what: &str) -> Option<(f64, String)> {
        (load_kg.is_finite() && load_kg > 0.0).then(|| {
            let n = load_kg * STANDARD_GRAVITY_M_S2;
            (
                n,
                format!("Weight of {what} ({} kg): {n:.1} N", trim_number(load_kg)),
            )
        })
    }
}

/// `?y_max=`: a positive, finite number of newtons, at most [`MAX_Y_MAX_N`]; the error
/// says what it must be (the API answers it as a 422 naming `y_max`).
pub fn parse_y_max(raw: &str) -> Result<f64, String> {
    match raw.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= MAX_Y_MAX_N => Ok(v),
        _ => Err(format!(
            "`y_max` is the top of the force axis in newtons: a number above 0 and at most {MAX_Y_MAX_N} (e.g. y_max=400), not `{raw}`"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::figure::{PLOT_LEFT, PLOT_RIGHT};
    use super::test_support::{group_texts, parse, processed, profile, texts};
    use super::*;

    /// Every text of every force plot, shown [`PHONE_IMAGE_PX`] wide, is at least
    /// [`MIN_PHONE_TEXT_PX`] (the browser test measures the same on the pages).
    #[test]
    fn every_text_is_at_least_12_px_across_a_phone() {
        use super::test_support::sized_texts;
        let r = processed(true);
        let (x, y) = profile();
        let marks = Marks {
            subtitle: Some("A subtitle".into()),
            weight: Marks::load_weight(12.0, "the load"),
            ..Marks::default()
        };
        let history = crate::model::history::HorseHistory::new("h", vec![], vec![]);
        let mut svgs: Vec<String> = [TrialPlot::Back, TrialPlot::Grf, TrialPlot::Jrf]
            .into_iter()
            .map(|k| trial_plot_svg(&r, k, "A trial", &marks))
            .collect();
        svgs.push(profile_plot_svg(
            &x,
            &y,
            Some((&y, &y)),
            "A profile",
            &marks,
        ));
        svgs.push(compare_plot_svg(
            &[("A", &x, &y), ("B", &x, &y)],
            "Two",
            &marks,
        ));
        svgs.push(history_plot_svg(&history, "Max"));
        let smallest = MIN_PHONE_TEXT_PX * WIDTH / PHONE_IMAGE_PX;
        for svg in &svgs {
            for (text, size, _) in sized_texts(&parse(svg)) {
                assert!(
                    size >= smallest,
                    "`{text}` is {size} units: {:.1} px across a phone",
                    size * PHONE_IMAGE_PX / WIDTH
                );
            }
        }
        // A five-digit tick label ends left of the frame and clears the rotated "Force (N)"
        // (its baseline at x = 16; its descenders reach about 0.3 em to the right).
        assert!(PLOT_LEFT - 8.0 - text_width("10000", FONT_PX, false) >= 16.0 + 0.3 * FONT_PX);
    }

    #[test]
    fn user_titles_are_escaped() {
        let title = r#"<script>alert("x")</script> Bella & 'Co'"#;
        let r = processed(false);
        let x = [0.0, 50.0, 100.0];
        for svg in [
            trial_plot_svg(&r, TrialPlot::Grf, title, &Marks::default()),
            profile_plot_svg(&x, &[1.0, 2.0, 1.0], None, title, &Marks::default()),
        ] {
            assert!(!svg.contains("<script"), "raw markup in the document");
            assert!(svg.contains("&lt;script&gt;") && svg.contains("&amp;"));
            let doc = parse(&svg);
            assert!(
                texts(&doc).iter().any(|s| s == title),
                "the title reads back as given"
            );
            assert!(doc.descendants().all(|n| !n.has_tag_name("script")));
        }
        assert_eq!(escape_xml("a\u{1}b\tc"), "a\u{FFFD}b c");
    }

    #[test]
    fn empty_or_nan_input_says_no_data() {
        let nan = [f64::NAN; 3];
        let x = [0.0, 50.0, 100.0];
        for svg in [
            profile_plot_svg(&[], &[], None, "empty", &Marks::default()),
            profile_plot_svg(&x, &nan, Some((&nan, &nan)), "nan", &Marks::default()),
            profile_plot_svg(&x, &[1.0], None, "short", &Marks::default()),
        ] {
            let doc = parse(&svg);
            let no_data = texts(&doc).iter().any(|s| s == "No data");
            assert_eq!(no_data, !svg.contains("short"), "{svg}");
        }
        let mut r = processed(false);
        let s = &mut r.series;
        for v in [
            &mut s.phase_pct,
            &mut s.back_force_model_n,
            &mut s.fore_grf_z_n,
            &mut s.hind_grf_z_n,
        ] {
            v.clear();
        }
        s.fore_grf_y_n = vec![f64::NAN; 5];
        s.hind_grf_y_n = vec![f64::INFINITY; 5];
        for kind in [TrialPlot::Back, TrialPlot::Grf] {
            assert!(
                texts(&parse(&trial_plot_svg(&r, kind, "t", &Marks::default())))
                    .iter()
                    .any(|s| s == "No data"),
                "{kind:?}"
            );
        }
    }

    #[test]
    fn the_load_weight_is_a_labelled_dashed_line_and_the_strikes_are_marked() {
        let (x, y) = profile();
        let marks = Marks {
            weight: Marks::load_weight(12.0, "the load"),
            hind_strike_pct: Some(75.0),
            ..Marks::default()
        };
        let svg = profile_plot_svg(&x, &y, None, "w", &marks);
        let doc = parse(&svg);
        let line = doc
            .descendants()
            .find(|n| n.attribute("class") == Some("weight-line"))
            .expect("a weight line");
        assert!(line.attribute("stroke-dasharray").is_some(), "dashed");
        assert_eq!(line.attribute("y1"), line.attribute("y2"), "horizontal");
        assert_eq!(
            group_texts(&doc, "weight-legend"),
            ["Weight of the load (12 kg): 117.7 N"]
        );
        let strikes = group_texts(&doc, "strikes");
        assert_eq!(strikes, ["Fore strike", "Hind strike"]);
        let hind = doc
            .descendants()
            .find(|n| n.attribute("class") == Some("hind-strike-line"))
            .expect("a hind strike line");
        let x75: f64 = hind.attribute("x1").expect("x").parse().expect("n");
        assert!((x75 - (PLOT_LEFT + 0.75 * (PLOT_RIGHT - PLOT_LEFT))).abs() < 0.1);
        // A trial's back plot takes both from the result.
        let r = processed(true);
        let doc_svg = trial_plot_svg(&r, TrialPlot::Back, "t", &Marks::default());
        let doc = parse(&doc_svg);
        assert!(doc
            .descendants()
            .any(|n| n.attribute("class") == Some("weight-line")));
        assert!(doc
            .descendants()
            .any(|n| n.attribute("class") == Some("hind-strike-line")));
        // The ground reaction forces have no load's weight to show.
        let grf = trial_plot_svg(&r, TrialPlot::Grf, "t", &Marks::default());
        assert!(!grf.contains("weight-line"));
    }

    #[test]
    fn y_max_fixes_the_axis_from_zero_and_says_when_the_force_goes_above() {
        let (x, y) = profile();
        let at = |top: f64| {
            let marks = Marks {
                y_max_n: Some(top),
                ..Marks::default()
            };
            profile_plot_svg(&x, &y, None, "y", &marks)
        };
        let svg = at(400.0);
        let doc = parse(&svg);
        let ticks = group_texts(&doc, "y-ticks");
        assert_eq!(ticks.first().map(String::as_str), Some("0"));
        assert_eq!(ticks.last().map(String::as_str), Some("400"));
        assert!(group_texts(&doc, "notes").is_empty());
        let low = at(100.0);
        assert!(group_texts(&parse(&low), "notes")
            .iter()
            .any(|n| n.contains("above the top of this axis")));
        assert!(low.contains("clip-path=\"url(#plot-area)\""));
        assert_eq!(parse_y_max("400"), Ok(400.0));
        for bad in ["0", "-5", "NaN", "inf", "1e9", "lots", ""] {
            let e = parse_y_max(bad).expect_err(bad);
            assert!(e.contains("`y_max`") && e.contains("100000"), "{e}");
        }
    }
}
