//! A back-force profile's plot ([`profile_plot_svg`]): one stride of a prediction or a
//! rider's profile, with its uncertainty band when it has one.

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
}
