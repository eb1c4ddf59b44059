//! The figure a plot fills: its series (lines that NaN samples break), its uncertainty
//! band and notes, the sizes and colours, where everything goes on the page, the y range,
//! and the standalone SVG document it renders to.

use std::fmt::Write as _;

use super::text::{centred_lines, escape_xml, trim_number, wrap};
use super::Marks;

/// Okabe–Ito colours with a dash pattern each: (colour, `stroke-dasharray` or "").
pub(super) const STYLES: [(&str, &str); 4] = [
    ("#0072B2", ""),
    ("#D55E00", "8 4"),
    ("#009E73", "2 3"),
    ("#E69F00", "9 3 2 3"),
];
/// Okabe–Ito sky blue, for the uncertainty band.
pub(super) const BAND_COLOUR: &str = "#56B4E9";
/// The weight line and the strike marks: dark grey, a dash no series uses.
pub(super) const MARK_COLOUR: &str = "#444444";
pub(super) const WEIGHT_DASH: &str = "10 3 2 3 2 3";

/// A line's `stroke-dasharray` attribute with its leading space, or nothing for a solid
/// line (`dash` empty).
pub(super) fn dash_attr(dash: &str) -> String {
    if dash.is_empty() {
        String::new()
    } else {
        format!(r#" stroke-dasharray="{dash}""#)
    }
}
/// The document's width, in its own units (the `viewBox`).
pub const WIDTH: f64 = 520.0;
/// The narrowest a plot is shown, in CSS px: a 390 px phone's width less the page's padding.
pub const PHONE_IMAGE_PX: f64 = 354.0;
/// The smallest text a plot may show there, in CSS px.
pub const MIN_PHONE_TEXT_PX: f64 = 12.0;
/// Tick labels, legend and notes; the title is [`TITLE_PX`], the subtitle [`SUBTITLE_PX`].
/// 18 of [`WIDTH`] units is 12.25 px at [`PHONE_IMAGE_PX`] (16 was 10.9).
pub const FONT_PX: f64 = 18.0;
pub const TITLE_PX: f64 = 20.0;
pub const SUBTITLE_PX: f64 = FONT_PX;
/// Left and right margins of text.
pub(super) const MARGIN: f64 = 10.0;
/// Room on the left for a five-digit tick label ("10000") beside the rotated "Force (N)".
pub(super) const PLOT_LEFT: f64 = 80.0;
pub(super) const PLOT_RIGHT: f64 = 504.0;
pub(super) const PLOT_HEIGHT: f64 = 250.0;
/// A legend row or note line: 1.35 lines of [`FONT_PX`], so that rows never touch.
pub(super) const ROW_H: f64 = 1.35 * FONT_PX;
pub(super) const MAX_TITLE_LINES: usize = 3;

pub(super) struct Line {
    pub(super) label: String,
    /// Finite points, in order; `None` breaks the line.
    pub(super) points: Vec<Option<(f64, f64)>>,
    pub(super) style: usize,
}

pub(super) struct Band {
    pub(super) label: String,
    /// Finite (x, lower, upper) triples.
    pub(super) points: Vec<(f64, f64, f64)>,
}

pub(super) struct Figure {
    pub(super) title: String,
    pub(super) marks: Marks,
    pub(super) lines: Vec<Line>,
    pub(super) band: Option<Band>,
    pub(super) notes: Vec<String>,
}

/// The plot area as the axes and the marks draw it: the layout, the y range `lo..hi`, and
/// the maps from force (N) and stride (%) to document units.
#[derive(Clone, Copy)]
pub(super) struct Frame<'a> {
    pub(super) l: &'a Layout,
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) y_of: &'a dyn Fn(f64) -> f64,
    pub(super) x_of: &'a dyn Fn(f64) -> f64,
}

/// Where things go, from the top of the document down.
pub(super) struct Layout {
    pub(super) title: Vec<String>,
    pub(super) subtitle: Vec<String>,
    pub(super) plot_top: f64,
    pub(super) plot_bottom: f64,
    pub(super) legend_top: f64,
    pub(super) notes: Vec<String>,
    pub(super) height: f64,
}

impl Figure {
    pub(super) fn new(title: &str, marks: Marks) -> Self {
        Figure {
            title: title.to_string(),
            marks,
            lines: Vec::new(),
            band: None,
            notes: Vec::new(),
        }
    }

    pub(super) fn line(&mut self, label: &str, x: &[f64], y: &[f64], style: usize) {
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

    pub(super) fn band(&mut self, label: &str, x: &[f64], lower: &[f64], upper: &[f64]) {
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

    pub(super) fn note(&mut self, text: &str) {
        self.notes.push(text.to_string());
    }

    /// Every finite y value drawn.
    pub(super) fn y_values(&self) -> Vec<f64> {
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

    pub(super) fn has_data(&self) -> bool {
        self.lines
            .iter()
            .any(|l| l.points.iter().flatten().next().is_some())
            || self.band.as_ref().is_some_and(|b| !b.points.is_empty())
    }

    pub(super) fn weight(&self) -> Option<(f64, &str)> {
        self.marks
            .weight
            .as_ref()
            .filter(|(n, _)| n.is_finite())
            .map(|(n, l)| (*n, l.as_str()))
    }

    pub(super) fn layout(&self, notes: Vec<String>) -> Layout {
        let text_px = WIDTH - 2.0 * MARGIN;
        let title = wrap(&self.title, TITLE_PX, true, text_px, MAX_TITLE_LINES);
        let subtitle = self
            .marks
            .subtitle
            .as_deref()
            .map(|s| wrap(s, SUBTITLE_PX, false, text_px, 2))
            .unwrap_or_default();
        let mut y =
            8.0 + TITLE_PX * 1.25 * title.len() as f64 + SUBTITLE_PX * 1.3 * subtitle.len() as f64;
        // A strip above the frame for the strike labels.
        y += 12.0 + FONT_PX * 1.3;
        let plot_top = y;
        let plot_bottom = plot_top + PLOT_HEIGHT;
        // Below the x axis's tick labels and its "Stride (%)" (baselines 6 + 1 and
        // 10 + 2 font sizes under the frame), a gap of more than a line: the legend's first
        // row never runs into the axis label, however long its text.
        let legend_top = plot_bottom + 14.0 + 3.25 * FONT_PX;
        let rows =
            self.band.iter().count() + self.lines.len() + usize::from(self.weight().is_some());
        let notes: Vec<String> = notes
            .iter()
            .flat_map(|n| wrap(n, FONT_PX, false, text_px, 4))
            .collect();
        let height = legend_top + ROW_H * (rows + notes.len()) as f64 + 8.0;
        Layout {
            title,
            subtitle,
            plot_top,
            plot_bottom,
            legend_top,
            notes,
            height,
        }
    }

    pub(super) fn render(&self) -> String {
        let (lo, hi) = self.y_range();
        let mut notes = self.notes.clone();
        if self.marks.y_max_n.is_some() && self.y_values().iter().any(|v| *v > hi) {
            notes.push(format!(
                "Some of the force is above the top of this axis ({} N), shared with other plots.",
                trim_number(hi)
            ));
        }
        let l = self.layout(notes);
        let (width, height) = (WIDTH, l.height);
        let mut svg = String::new();
        let full_title = escape_xml(&self.title);
        // `write!` into a String cannot fail.
        let _ = write!(
            svg,
            r##"<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="{FONT_PX}" role="img">
<title>{full_title}</title>
<rect x="0" y="0" width="{width}" height="{height}" fill="#ffffff"/>
<g class="title" text-anchor="middle" font-size="{TITLE_PX}" font-weight="bold">
"##
        );
        let y = centred_lines(&mut svg, &l.title, 8.0, TITLE_PX * 1.25);
        svg.push_str("</g>\n");
        if !l.subtitle.is_empty() {
            let _ = writeln!(
                svg,
                r##"<g class="subtitle" text-anchor="middle" font-size="{SUBTITLE_PX}" fill="#333333">"##
            );
            centred_lines(&mut svg, &l.subtitle, y, SUBTITLE_PX * 1.3);
            svg.push_str("</g>\n");
        }
        let (top, bottom) = (l.plot_top, l.plot_bottom);
        let y_of = |v: f64| bottom - (v - lo) / (hi - lo) * (bottom - top);
        let x_of = |p: f64| PLOT_LEFT + p.clamp(0.0, 100.0) / 100.0 * (PLOT_RIGHT - PLOT_LEFT);
        let frame = Frame {
            l: &l,
            lo,
            hi,
            y_of: &y_of,
            x_of: &x_of,
        };
        self.render_axes(&mut svg, &frame);
        let _ = writeln!(
            svg,
            r#"<clipPath id="plot-area"><rect x="{PLOT_LEFT}" y="{top:.1}" width="{}" height="{PLOT_HEIGHT}"/></clipPath>"#,
            PLOT_RIGHT - PLOT_LEFT
        );
        self.render_marks(&mut svg, &frame);
        if self.has_data() {
            svg.push_str("<g clip-path=\"url(#plot-area)\">\n");
            self.render_data(&mut svg, &y_of, &x_of);
            svg.push_str("</g>\n");
        } else {
            let _ = writeln!(
                svg,
                r##"<text x="{}" y="{}" text-anchor="middle" font-size="18" fill="#555555">No data</text>"##,
                (PLOT_LEFT + PLOT_RIGHT) / 2.0,
                (top + bottom) / 2.0
            );
        }
        self.render_legend(&mut svg, &l);
        svg.push_str("</svg>\n");
        svg
    }

    /// The y range: `0..y_max` when given; else the data's (and the weight line's), padded
    /// by 5% of its span, not below 0 for data that are not negative; a flat series gets
    /// ±1 N around it; no data gives 0–1.
    pub(super) fn y_range(&self) -> (f64, f64) {
        if let Some(top) = self.marks.y_max_n.filter(|t| t.is_finite() && *t > 0.0) {
            return (0.0, top);
        }
        let mut ys = self.y_values();
        if self.has_data() {
            ys.extend(self.weight().map(|w| w.0));
        }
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
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{group_texts, parse, profile, sized_texts};
    use super::super::{profile_plot_svg, text_width};
    use super::*;

    #[test]
    fn the_legend_starts_a_line_below_the_x_axis_label() {
        let (x, y) = profile();
        let mut f = Figure::new("Horses compared", Marks::default());
        for (i, name) in ["A horse with a rather long name, predicted", "Another"]
            .iter()
            .enumerate()
        {
            f.line(name, &x, &y, i);
        }
        let svg = f.render();
        let doc = parse(&svg);
        let baseline = |n: roxmltree::Node| n.attribute("y").and_then(|v| v.parse::<f64>().ok());
        let texts: Vec<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name("text"))
            .collect();
        let axis = texts
            .iter()
            .find(|n| n.text() == Some("Stride (%)"))
            .and_then(|n| baseline(*n))
            .expect("the x axis label");
        let legend = doc
            .descendants()
            .find(|n| n.attribute("class") == Some("legend"))
            .and_then(|g| g.descendants().find(|n| n.has_tag_name("text")))
            .and_then(baseline)
            .expect("the legend's first row");
        // A line of text reaches about 1 em above its baseline and 0.25 em below: two
        // lines do not touch when their baselines are more than 1.25 em apart.
        assert!(
            legend - axis > 1.25 * FONT_PX,
            "the legend's first baseline is {:.1} below the axis label's",
            legend - axis
        );
    }

    #[test]
    fn a_long_title_is_wrapped_within_the_width_and_kept_whole() {
        let (x, y) = profile();
        let title = "Predicted back force of Demo TB H1 (thesis thoroughbred H1) for a 45 kg rider";
        let marks = Marks {
            subtitle: Some("Breed template, no trial of its own (lower confidence). Assumes the back responds linearly to the load.".into()),
            ..Marks::default()
        };
        let svg = profile_plot_svg(&x, &y, None, title, &marks);
        let doc = parse(&svg);
        let width: f64 = doc
            .root_element()
            .attribute("viewBox")
            .expect("viewBox")
            .split(' ')
            .nth(2)
            .expect("w")
            .parse()
            .expect("n");
        let title_lines = group_texts(&doc, "title");
        assert!(title_lines.len() >= 2, "{title_lines:?}");
        assert_eq!(title_lines.join(" "), title, "the whole title, wrapped");
        for (text, size, bold) in sized_texts(&doc) {
            let w = text_width(&text, size, bold);
            assert!(
                w <= width - 2.0 * MARGIN + 0.5,
                "“{text}” is {w:.0} wide of {width}"
            );
            // 390 px phone: about 360 px of image.
            assert!(
                size * 360.0 / width >= 11.0,
                "“{text}” is {size} units: {:.1} px on a phone",
                size * 360.0 / width
            );
        }
        // A title too long for three lines ends in "…"; the full one stays in <title>.
        let long = "A".repeat(20) + &" horse".repeat(40);
        let svg = profile_plot_svg(&x, &y, None, &long, &Marks::default());
        let doc = parse(&svg);
        let lines = group_texts(&doc, "title");
        assert_eq!(lines.len(), MAX_TITLE_LINES);
        assert!(lines.last().is_some_and(|l| l.ends_with('…')));
        assert!(svg.contains(&format!("<title>{long}</title>")));
    }
}
