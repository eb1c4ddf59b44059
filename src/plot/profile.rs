//! A back-force profile's plot ([`profile_plot_svg`]): one stride of a prediction or a
//! rider's profile, with its uncertainty band when it has one; and several horses'
//! profiles overlaid on one axis ([`compare_plot_svg`], the compare page).

use super::figure::Figure;
use super::Marks;

/// A back-force profile over one stride (101 points, 0..100 %), with an optional
/// uncertainty band (lower, upper), as a standalone SVG document.
pub fn profile_plot_svg(
    phase_pct: &[f64],
    force_n: &[f64],
    band: Option<(&[f64], &[f64])>,
    title: &str,
    marks: &Marks,
) -> String {
    let mut fig = Figure::new(title, marks.clone());
    if let Some((lower, upper)) = band {
        fig.band("Uncertainty band", phase_pct, lower, upper);
    }
    fig.line("Back force", phase_pct, force_n, 0);
    fig.render()
}

/// A phone recording's measured profile (docs/model.md#field-measurement): one stride from
/// its lowest force, with the strides' spread (± one SD) as the band, and no hoof events
/// (a phone sees none).
pub fn measured_profile_plot_svg(
    force_n: &[f64],
    spread_n: &[f64],
    title: &str,
    marks: &Marks,
) -> String {
    let phase: Vec<f64> = (0..force_n.len()).map(|i| i as f64).collect();
    let lower: Vec<f64> = force_n.iter().zip(spread_n).map(|(f, s)| f - s).collect();
    let upper: Vec<f64> = force_n.iter().zip(spread_n).map(|(f, s)| f + s).collect();
    let marks = Marks {
        no_hoof_events: true,
        ..marks.clone()
    };
    let mut fig = Figure::new(title, marks);
    fig.band("Spread of the strides", &phase, &lower, &upper);
    fig.line("Measured back force", &phase, force_n, 0);
    fig.render()
}

/// At most this many profiles on one plot: each has its own colour and dash
/// ([`super::figure::STYLES`]), so a fifth would repeat the first's.
pub const MAX_COMPARED: usize = 4;

/// Up to [`MAX_COMPARED`] profiles (label, phase %, force N) on one axis, each in its own
/// colour and dash, with the marks (the load's or the rider's weight) they share.
pub fn compare_plot_svg(profiles: &[(&str, &[f64], &[f64])], title: &str, marks: &Marks) -> String {
    let mut fig = Figure::new(title, marks.clone());
    for (i, (label, x, y)) in profiles.iter().take(MAX_COMPARED).enumerate() {
        fig.line(label, x, y, i);
    }
    fig.render()
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{group_texts, parse};
    use super::*;

    #[test]
    fn a_profile_from_0_to_153_5_n_has_ticks_0_50_100_150() {
        let x: Vec<f64> = (0..=100).map(f64::from).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|p| 153.5 * (std::f64::consts::PI * p / 100.0).sin())
            .collect();
        let svg = profile_plot_svg(&x, &y, None, "Profile", &Marks::default());
        let doc = parse(&svg);
        assert_eq!(group_texts(&doc, "y-ticks"), ["0", "50", "100", "150"]);
        let x_ticks = group_texts(&doc, "x-tick-labels");
        assert_eq!(x_ticks.first().map(String::as_str), Some("0"));
        assert_eq!(x_ticks.last().map(String::as_str), Some("100"));
    }

    #[test]
    fn the_band_is_a_translucent_polygon_only_when_given() {
        let x: Vec<f64> = (0..=100).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|p| 100.0 + 20.0 * (p / 10.0).sin()).collect();
        let lower: Vec<f64> = y.iter().map(|v| v - 5.0).collect();
        let upper: Vec<f64> = y.iter().map(|v| v + 5.0).collect();
        let with = profile_plot_svg(&x, &y, Some((&lower, &upper)), "band", &Marks::default());
        let doc = parse(&with);
        let polygons: Vec<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name("polygon"))
            .collect();
        assert_eq!(polygons.len(), 1);
        let opacity: f64 = polygons[0]
            .attribute("fill-opacity")
            .expect("translucent")
            .parse()
            .expect("a number");
        assert!(opacity > 0.0 && opacity < 1.0);
        let vertices = polygons[0]
            .attribute("points")
            .expect("points")
            .split_whitespace()
            .count();
        assert_eq!(vertices, 2 * x.len());
        assert_eq!(
            group_texts(&doc, "legend"),
            ["Uncertainty band", "Back force"]
        );
        let without = profile_plot_svg(&x, &y, None, "band", &Marks::default());
        assert!(parse(&without)
            .descendants()
            .all(|n| !n.has_tag_name("polygon")));
    }

    #[test]
    fn nan_samples_break_a_line_rather_than_join_it() {
        let x = [0.0, 25.0, 50.0, 75.0, 100.0];
        let y = [1.0, 2.0, f64::NAN, 2.0, 1.0];
        let doc_svg = profile_plot_svg(&x, &y, None, "gap", &Marks::default());
        let doc = parse(&doc_svg);
        assert_eq!(
            doc.descendants()
                .filter(|n| n.has_tag_name("polyline"))
                .count(),
            2
        );
    }

    #[test]
    fn compared_profiles_share_one_axis_each_in_its_own_style() {
        let x: Vec<f64> = (0..=100).map(f64::from).collect();
        let ys: Vec<Vec<f64>> = (0..5)
            .map(|k| {
                x.iter()
                    .map(|p| 117.7 + (10.0 + 5.0 * k as f64) * (p / 8.0).sin())
                    .collect()
            })
            .collect();
        let labels = ["A", "B", "C", "D", "E"];
        let profiles: Vec<(&str, &[f64], &[f64])> = labels
            .iter()
            .zip(&ys)
            .map(|(l, y)| (*l, x.as_slice(), y.as_slice()))
            .collect();
        let marks = Marks {
            weight: Marks::load_weight(12.0, "the load"),
            ..Marks::default()
        };
        let doc_svg = compare_plot_svg(&profiles, "Compared", &marks);
        let doc = parse(&doc_svg);
        // Four at most: the fifth is not drawn.
        assert_eq!(group_texts(&doc, "legend"), ["A", "B", "C", "D"]);
        let strokes: std::collections::BTreeSet<(String, String)> = doc
            .descendants()
            .filter(|n| n.has_tag_name("polyline"))
            .map(|n| {
                let a = |k: &str| n.attribute(k).unwrap_or("").to_string();
                (a("stroke"), a("stroke-dasharray"))
            })
            .collect();
        assert_eq!(
            strokes.len(),
            4,
            "each its own colour and dash: {strokes:?}"
        );
        assert!(doc
            .descendants()
            .any(|n| n.attribute("class") == Some("weight-line")));
    }
}
