//! SVG plots rendered on the server (so they also work in a report or an email).
//!
//! Owns the plots of a processed trial ([`trial_plot_svg`]) and of a back-force profile
//! with its uncertainty band ([`profile_plot_svg`]). Hand-written SVG: no dependency and no
//! font files, since text is plain `<text>` that the viewer renders. Every string that
//! reaches the document is XML-escaped ([`escape_xml`]); titles come from users.
//!
//! Every plot has force (N) against the stride (%, 0–100) with "nice" y ticks (steps of
//! 1, 2 or 5 times a power of ten, [`nice_ticks`]), a legend and notes. Colours are the
//! Okabe–Ito palette (safe for the common colour-vision deficiencies) and every series
//! also has its own dash pattern, so the plot reads in greyscale too. Empty or all-NaN
//! input gives a plot that says "No data", never a panic; NaN samples break a line.

use std::fmt::Write as _;

use crate::pipeline::{ModelKind, TrialResult};

/// Standard gravity, m/s²: the weight line is at `load_kg · g` (MODEL.md §5a's anchor).
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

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

/// A complete standalone SVG document for one trial's plot.
pub fn trial_plot_svg(result: &TrialResult, kind: TrialPlot, title: &str) -> String {
    let s = &result.series;
    let x = &s.phase_pct;
    let mut fig = Figure::new(title);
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

/// A back-force profile over one stride (101 points, 0..100 %), with an optional
/// uncertainty band (lower, upper), as a standalone SVG document.
pub fn profile_plot_svg(
    phase_pct: &[f64],
    force_n: &[f64],
    band: Option<(&[f64], &[f64])>,
    title: &str,
) -> String {
    let mut fig = Figure::new(title);
    if let Some((lower, upper)) = band {
        fig.band("Uncertainty band", phase_pct, lower, upper);
    }
    fig.line("Back force", phase_pct, force_n, 0);
    fig.render()
}

/// Escape text for XML character data and attribute values; characters that XML 1.0
/// cannot hold (control characters other than tab, newline and carriage return) become
/// U+FFFD.
pub fn escape_xml(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for ch in text.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(' '),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

/// Axis ticks covering `[lo, hi]`: multiples of a step of 1, 2 or 5 × 10ⁿ chosen so that
/// about five intervals span the range; only ticks inside the range (within rounding) are
/// returned. Empty when the range is not finite or not increasing.
pub fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let Some(step) = nice_step(lo, hi) else {
        return Vec::new();
    };
    let eps = step * 1e-9;
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last)
        .map(|k| k as f64 * step)
        .filter(|v| *v >= lo - eps && *v <= hi + eps)
        .map(|v| if v.abs() < eps { 0.0 } else { v })
        .collect()
}

fn nice_step(lo: f64, hi: f64) -> Option<f64> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return None;
    }
    let raw = (hi - lo) / 5.0;
    let magnitude = 10f64.powf(raw.log10().floor());
    let norm = raw / magnitude;
    let nice = if norm < 1.5 {
        1.0
    } else if norm < 3.0 {
        2.0
    } else if norm < 7.0 {
        5.0
    } else {
        10.0
    };
    Some(nice * magnitude)
}

/// Tick label with as many decimals as the step needs.
fn tick_label(v: f64, step: f64) -> String {
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// Okabe–Ito colours with a dash pattern each: (colour, `stroke-dasharray` or "").
const STYLES: [(&str, &str); 4] = [
    ("#0072B2", ""),
    ("#D55E00", "8 4"),
    ("#009E73", "2 3"),
    ("#E69F00", "9 3 2 3"),
];
/// Okabe–Ito sky blue, for the uncertainty band.
const BAND_COLOUR: &str = "#56B4E9";
const WIDTH: f64 = 720.0;
const PLOT_LEFT: f64 = 80.0;
const PLOT_RIGHT: f64 = 700.0;
const PLOT_TOP: f64 = 50.0;
const PLOT_BOTTOM: f64 = 330.0;
const ROW_H: f64 = 18.0;
const MAX_TITLE_CHARS: usize = 100;

struct Line {
    label: String,
    /// Finite points, in order; `None` breaks the line.
    points: Vec<Option<(f64, f64)>>,
    style: usize,
}

struct Band {
    label: String,
    /// Finite (x, lower, upper) triples.
    points: Vec<(f64, f64, f64)>,
}

struct Figure {
    title: String,
    lines: Vec<Line>,
    band: Option<Band>,
    notes: Vec<String>,
}

impl Figure {
    fn new(title: &str) -> Self {
        let title = if title.chars().count() > MAX_TITLE_CHARS {
            title
                .chars()
                .take(MAX_TITLE_CHARS - 1)
                .chain(['…'])
                .collect()
        } else {
            title.to_string()
        };
        Figure {
            title,
            lines: Vec::new(),
            band: None,
            notes: Vec::new(),
        }
    }

    fn line(&mut self, label: &str, x: &[f64], y: &[f64], style: usize) {
        let points = x
            .iter()
            .zip(y)
            .map(|(&x, &y)| (x.is_finite() && y.is_finite()).then_some((x, y)))
            .collect();
        self.lines.push(Line {
            label: label.to_string(),
            points,
            style,
        });
    }

    fn band(&mut self, label: &str, x: &[f64], lower: &[f64], upper: &[f64]) {
        let points = x
            .iter()
            .zip(lower.iter().zip(upper))
            .filter(|(x, (l, u))| x.is_finite() && l.is_finite() && u.is_finite())
            .map(|(&x, (&l, &u))| (x, l.min(u), l.max(u)))
            .collect();
        self.band = Some(Band {
            label: label.to_string(),
            points,
        });
    }

    fn note(&mut self, text: &str) {
        self.notes.push(text.to_string());
    }

    /// Every finite y value drawn.
    fn y_values(&self) -> Vec<f64> {
        let lines = self
            .lines
            .iter()
            .flat_map(|l| l.points.iter().flatten().map(|p| p.1));
        let band = self
            .band
            .iter()
            .flat_map(|b| b.points.iter().flat_map(|p| [p.1, p.2]));
        lines.chain(band).collect()
    }

    fn has_data(&self) -> bool {
        self.lines
            .iter()
            .any(|l| l.points.iter().flatten().next().is_some())
            || self.band.as_ref().is_some_and(|b| !b.points.is_empty())
    }

    fn render(&self) -> String {
        let legend_rows = self.band.iter().count() + self.lines.len();
        let height = PLOT_BOTTOM + 50.0 + ROW_H * (legend_rows + self.notes.len()) as f64 + 10.0;
        let mut svg = String::new();
        let title = escape_xml(&self.title);
        // `write!` into a String cannot fail.
        let _ = write!(
            svg,
            r##"<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{height}" viewBox="0 0 {WIDTH} {height}" font-family="sans-serif" font-size="12" role="img">
<title>{title}</title>
<rect x="0" y="0" width="{WIDTH}" height="{height}" fill="#ffffff"/>
<text x="{}" y="28" text-anchor="middle" font-size="16" font-weight="bold">{title}</text>
"##,
            WIDTH / 2.0
        );
        let (lo, hi) = self.y_range();
        let y_of = |v: f64| PLOT_BOTTOM - (v - lo) / (hi - lo) * (PLOT_BOTTOM - PLOT_TOP);
        let x_of = |p: f64| PLOT_LEFT + p.clamp(0.0, 100.0) / 100.0 * (PLOT_RIGHT - PLOT_LEFT);
        self.render_axes(&mut svg, lo, hi, &y_of, &x_of);
        if self.has_data() {
            self.render_data(&mut svg, &y_of, &x_of);
        } else {
            let _ = writeln!(
                svg,
                r##"<text x="{}" y="{}" text-anchor="middle" font-size="16" fill="#555555">No data</text>"##,
                (PLOT_LEFT + PLOT_RIGHT) / 2.0,
                (PLOT_TOP + PLOT_BOTTOM) / 2.0
            );
        }
        self.render_legend(&mut svg);
        svg.push_str("</svg>\n");
        svg
    }

    /// The y range: the data's, padded by 5% of its span, not below 0 for data that are
    /// not negative; a flat series gets ±1 N around it; no data gives 0–1.
    fn y_range(&self) -> (f64, f64) {
        let ys = self.y_values();
        let (min, max) = ys
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        if !(min.is_finite() && max.is_finite()) {
            return (0.0, 1.0);
        }
        if max - min < 1e-9 * (1.0 + max.abs()) {
            return (min - 1.0, max + 1.0);
        }
        let pad = 0.05 * (max - min);
        let lo = if min >= 0.0 {
            (min - pad).max(0.0)
        } else {
            min - pad
        };
        (lo, max + pad)
    }

    fn render_axes(
        &self,
        svg: &mut String,
        lo: f64,
        hi: f64,
        y_of: &dyn Fn(f64) -> f64,
        x_of: &dyn Fn(f64) -> f64,
    ) {
        let _ = writeln!(
            svg,
            r##"<rect x="{PLOT_LEFT}" y="{PLOT_TOP}" width="{}" height="{}" fill="none" stroke="#333333"/>"##,
            PLOT_RIGHT - PLOT_LEFT,
            PLOT_BOTTOM - PLOT_TOP
        );
        svg.push_str(r##"<g class="x-ticks" stroke="#333333">"##);
        svg.push('\n');
        for p in (0..=100).step_by(10) {
            let x = x_of(p as f64);
            let _ = writeln!(
                svg,
                r#"<line x1="{x:.2}" y1="{PLOT_BOTTOM}" x2="{x:.2}" y2="{}"/>"#,
                PLOT_BOTTOM + 5.0
            );
        }
        svg.push_str("</g>\n<g class=\"x-tick-labels\" text-anchor=\"middle\">\n");
        for p in (0..=100).step_by(10) {
            let _ = writeln!(
                svg,
                r#"<text x="{:.2}" y="{}">{p}</text>"#,
                x_of(p as f64),
                PLOT_BOTTOM + 19.0
            );
        }
        svg.push_str("</g>\n");
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="{}" text-anchor="middle">Stride (%)</text>"#,
            (PLOT_LEFT + PLOT_RIGHT) / 2.0,
            PLOT_BOTTOM + 38.0
        );
        let step = nice_step(lo, hi).unwrap_or(1.0);
        svg.push_str("<g class=\"y-ticks\">\n");
        for v in nice_ticks(lo, hi) {
            let y = y_of(v);
            let _ = writeln!(
                svg,
                r##"<line x1="{}" y1="{y:.2}" x2="{PLOT_RIGHT}" y2="{y:.2}" stroke="#dddddd"/><line x1="{}" y1="{y:.2}" x2="{PLOT_LEFT}" y2="{y:.2}" stroke="#333333"/><text x="{}" y="{:.2}" text-anchor="end">{}</text>"##,
                PLOT_LEFT,
                PLOT_LEFT - 5.0,
                PLOT_LEFT - 8.0,
                y + 4.0,
                tick_label(v, step)
            );
        }
        svg.push_str("</g>\n");
        let yc = (PLOT_TOP + PLOT_BOTTOM) / 2.0;
        let _ = writeln!(
            svg,
            r#"<text x="22" y="{yc}" text-anchor="middle" transform="rotate(-90 22 {yc})">Force (N)</text>"#
        );
    }

    fn render_data(&self, svg: &mut String, y_of: &dyn Fn(f64) -> f64, x_of: &dyn Fn(f64) -> f64) {
        if let Some(band) = self.band.as_ref().filter(|b| !b.points.is_empty()) {
            let upper = band.points.iter().map(|p| (p.0, p.2));
            let lower = band.points.iter().rev().map(|p| (p.0, p.1));
            let pts: Vec<String> = upper
                .chain(lower)
                .map(|(x, y)| format!("{:.2},{:.2}", x_of(x), y_of(y)))
                .collect();
            let _ = writeln!(
                svg,
                r#"<polygon class="band" points="{}" fill="{BAND_COLOUR}" fill-opacity="0.35" stroke="none"><title>{}</title></polygon>"#,
                pts.join(" "),
                escape_xml(&band.label)
            );
        }
        for line in &self.lines {
            let (colour, dash) = STYLES[line.style % STYLES.len()];
            for run in line.points.split(|p| p.is_none()).filter(|r| !r.is_empty()) {
                let pts: Vec<String> = run
                    .iter()
                    .flatten()
                    .map(|&(x, y)| format!("{:.2},{:.2}", x_of(x), y_of(y)))
                    .collect();
                let dash_attr = if dash.is_empty() {
                    String::new()
                } else {
                    format!(r#" stroke-dasharray="{dash}""#)
                };
                if pts.len() == 1 {
                    let (x, y) = run[0].expect("runs hold only finite points");
                    let _ = writeln!(
                        svg,
                        r#"<circle cx="{:.2}" cy="{:.2}" r="2" fill="{colour}"/>"#,
                        x_of(x),
                        y_of(y)
                    );
                } else {
                    let _ = writeln!(
                        svg,
                        r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="2"{dash_attr}><title>{}</title></polyline>"#,
                        pts.join(" "),
                        escape_xml(&line.label)
                    );
                }
            }
        }
    }

    fn render_legend(&self, svg: &mut String) {
        let mut y = PLOT_BOTTOM + 62.0;
        let x = PLOT_LEFT;
        svg.push_str("<g class=\"legend\">\n");
        if let Some(band) = &self.band {
            let _ = writeln!(
                svg,
                r#"<rect x="{x}" y="{}" width="30" height="10" fill="{BAND_COLOUR}" fill-opacity="0.35"/><text x="{}" y="{}">{}</text>"#,
                y - 9.0,
                x + 38.0,
                y,
                escape_xml(&band.label)
            );
            y += ROW_H;
        }
        for line in &self.lines {
            let (colour, dash) = STYLES[line.style % STYLES.len()];
            let dash_attr = if dash.is_empty() {
                String::new()
            } else {
                format!(r#" stroke-dasharray="{dash}""#)
            };
            let _ = writeln!(
                svg,
                r#"<line x1="{x}" y1="{}" x2="{}" y2="{}" stroke="{colour}" stroke-width="2"{dash_attr}/><text x="{}" y="{y}">{}</text>"#,
                y - 4.0,
                x + 30.0,
                y - 4.0,
                x + 38.0,
                escape_xml(&line.label)
            );
            y += ROW_H;
        }
        svg.push_str("</g>\n<g class=\"notes\" font-style=\"italic\">\n");
        for note in &self.notes {
            let _ = writeln!(svg, r#"<text x="{x}" y="{y}">{}</text>"#, escape_xml(note));
            y += ROW_H;
        }
        svg.push_str("</g>\n");
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::ingest::{parse_csv, IngestOptions};
    use crate::pipeline::{process, ProcessOptions};
    use crate::synth::{generate, SynthParams};

    fn processed(sensors: bool) -> TrialResult {
        let mut p = SynthParams::new(3, "Thoroughbred", 535.0);
        p.sensors = sensors;
        let t = generate(&p).expect("valid synth parameters");
        let trial = parse_csv(
            t.to_csv().as_bytes(),
            &BTreeMap::new(),
            &IngestOptions::default(),
        )
        .expect("the synthetic CSV parses");
        process(&trial, &ProcessOptions::new(535.0)).expect("the synthetic trial processes")
    }

    /// Parse as XML (a real parser) and check the document is a standalone SVG.
    fn parse(svg: &str) -> roxmltree::Document<'_> {
        let doc = roxmltree::Document::parse(svg)
            .unwrap_or_else(|e| panic!("not well-formed XML: {e}\n{svg}"));
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "svg");
        assert_eq!(
            root.tag_name().namespace(),
            Some("http://www.w3.org/2000/svg")
        );
        for attr in ["viewBox", "width", "height"] {
            assert!(root.attribute(attr).is_some(), "svg lacks {attr}");
        }
        doc
    }

    fn texts(doc: &roxmltree::Document<'_>) -> Vec<String> {
        doc.descendants()
            .filter(|n| n.has_tag_name("text"))
            .map(|n| n.text().unwrap_or("").to_string())
            .collect()
    }

    fn group_texts(doc: &roxmltree::Document<'_>, class: &str) -> Vec<String> {
        doc.descendants()
            .filter(|n| n.attribute("class") == Some(class))
            .flat_map(|g| {
                g.descendants()
                    .filter(|n| n.has_tag_name("text"))
                    .map(|n| n.text().unwrap_or("").to_string())
            })
            .collect()
    }

    #[test]
    fn ticks_are_one_two_five_steps_inside_the_range() {
        assert_eq!(nice_ticks(0.0, 153.5), vec![0.0, 50.0, 100.0, 150.0]);
        assert_eq!(
            nice_ticks(0.0, 1.0),
            vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
        assert_eq!(nice_ticks(-3.0, 7.0), vec![-2.0, 0.0, 2.0, 4.0, 6.0]);
        assert_eq!(
            nice_ticks(80.0, 150.0),
            vec![80.0, 90.0, 100.0, 110.0, 120.0, 130.0, 140.0, 150.0]
        );
        assert!(nice_ticks(1.0, 1.0).is_empty());
        assert!(nice_ticks(f64::NAN, 1.0).is_empty());
    }

    #[test]
    fn a_profile_from_0_to_153_5_n_has_ticks_0_50_100_150() {
        let x: Vec<f64> = (0..=100).map(f64::from).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|p| 153.5 * (std::f64::consts::PI * p / 100.0).sin())
            .collect();
        let svg = profile_plot_svg(&x, &y, None, "Profile");
        let doc = parse(&svg);
        assert_eq!(group_texts(&doc, "y-ticks"), ["0", "50", "100", "150"]);
        let x_ticks = group_texts(&doc, "x-tick-labels");
        assert_eq!(x_ticks.first().map(String::as_str), Some("0"));
        assert_eq!(x_ticks.last().map(String::as_str), Some("100"));
    }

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
            let svg = trial_plot_svg(&r, kind, "Demo TB H2");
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
        let doc_texts = |r: &TrialResult| texts(&parse(&trial_plot_svg(r, TrialPlot::Back, "t")));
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
        let doc_svg = trial_plot_svg(&r, TrialPlot::Jrf, "t");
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
    fn user_titles_are_escaped() {
        let title = r#"<script>alert("x")</script> Bella & 'Co'"#;
        let r = processed(false);
        let x = [0.0, 50.0, 100.0];
        for svg in [
            trial_plot_svg(&r, TrialPlot::Grf, title),
            profile_plot_svg(&x, &[1.0, 2.0, 1.0], None, title),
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
    fn the_band_is_a_translucent_polygon_only_when_given() {
        let x: Vec<f64> = (0..=100).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|p| 100.0 + 20.0 * (p / 10.0).sin()).collect();
        let lower: Vec<f64> = y.iter().map(|v| v - 5.0).collect();
        let upper: Vec<f64> = y.iter().map(|v| v + 5.0).collect();
        let with = profile_plot_svg(&x, &y, Some((&lower, &upper)), "band");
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
        let without = profile_plot_svg(&x, &y, None, "band");
        assert!(parse(&without)
            .descendants()
            .all(|n| !n.has_tag_name("polygon")));
    }

    #[test]
    fn empty_or_nan_input_says_no_data() {
        let nan = [f64::NAN; 3];
        let x = [0.0, 50.0, 100.0];
        for svg in [
            profile_plot_svg(&[], &[], None, "empty"),
            profile_plot_svg(&x, &nan, Some((&nan, &nan)), "nan"),
            profile_plot_svg(&x, &[1.0], None, "short"),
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
                texts(&parse(&trial_plot_svg(&r, kind, "t")))
                    .iter()
                    .any(|s| s == "No data"),
                "{kind:?}"
            );
        }
    }

    #[test]
    fn nan_samples_break_a_line_rather_than_join_it() {
        let x = [0.0, 25.0, 50.0, 75.0, 100.0];
        let y = [1.0, 2.0, f64::NAN, 2.0, 1.0];
        let doc_svg = profile_plot_svg(&x, &y, None, "gap");
        let doc = parse(&doc_svg);
        assert_eq!(
            doc.descendants()
                .filter(|n| n.has_tag_name("polyline"))
                .count(),
            2
        );
    }

    #[test]
    fn series_are_told_apart_by_colour_and_dash() {
        let r = processed(true);
        let svg = trial_plot_svg(&r, TrialPlot::Grf, "t");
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
