//! Drawing a figure's parts into its document: the frame, ticks and axis labels; the
//! load's weight and the hoof strikes; the band and the lines (each series its own colour
//! and dash); the legend and the notes.

use std::fmt::Write as _;

use super::figure::{
    dash_attr, Figure, Frame, Layout, BAND_COLOUR, MARGIN, MARK_COLOUR, PLOT_HEIGHT, PLOT_LEFT,
    PLOT_RIGHT, ROW_H, STYLES, WEIGHT_DASH,
};
use super::scale::{nice_step, nice_ticks, tick_label};
use super::text::{escape_xml, text_width};
use super::FONT_PX;
use super::WIDTH;

impl Figure {
    pub(super) fn render_axes(&self, svg: &mut String, frame: &Frame<'_>) {
        let Frame {
            l,
            lo,
            hi,
            y_of,
            x_of,
        } = *frame;
        let (top, bottom) = (l.plot_top, l.plot_bottom);
        let _ = writeln!(
            svg,
            r##"<rect x="{PLOT_LEFT}" y="{top:.1}" width="{}" height="{PLOT_HEIGHT}" fill="none" stroke="#333333"/>"##,
            PLOT_RIGHT - PLOT_LEFT,
        );
        svg.push_str(r##"<g class="x-ticks" stroke="#333333">"##);
        svg.push('\n');
        for p in (0..=100).step_by(10) {
            let x = x_of(p as f64);
            let _ = writeln!(
                svg,
                r#"<line x1="{x:.2}" y1="{bottom:.1}" x2="{x:.2}" y2="{:.1}"/>"#,
                bottom + 5.0
            );
        }
        // Every 20 %: at 16 units, labels every 10 % would touch on a phone.
        svg.push_str("</g>\n<g class=\"x-tick-labels\" text-anchor=\"middle\">\n");
        for p in (0..=100).step_by(20) {
            let _ = writeln!(
                svg,
                r#"<text x="{:.2}" y="{:.1}">{p}</text>"#,
                x_of(p as f64),
                bottom + 6.0 + FONT_PX
            );
        }
        svg.push_str("</g>\n");
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="{:.1}" text-anchor="middle">Stride (%)</text>"#,
            (PLOT_LEFT + PLOT_RIGHT) / 2.0,
            bottom + 10.0 + 2.0 * FONT_PX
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
                y + FONT_PX * 0.35,
                tick_label(v, step)
            );
        }
        svg.push_str("</g>\n");
        let yc = (top + bottom) / 2.0;
        let _ = writeln!(
            svg,
            r#"<text x="16" y="{yc:.1}" text-anchor="middle" transform="rotate(-90 16 {yc:.1})">Force (N)</text>"#
        );
    }

    /// The load's weight (a dashed line across) and the hoof strikes (labels above the
    /// frame; the hind strike also a dotted line down through it).
    pub(super) fn render_marks(&self, svg: &mut String, frame: &Frame<'_>) {
        let Frame {
            l,
            lo,
            hi,
            y_of,
            x_of,
        } = *frame;
        let (top, bottom) = (l.plot_top, l.plot_bottom);
        if self.marks.no_hoof_events {
            return;
        }
        // Labels sit above the markers (a 7-unit triangle on the frame's top edge).
        let label_y = top - 11.0;
        svg.push_str("<g class=\"strikes\" fill=\"#444444\">\n");
        let _ = writeln!(
            svg,
            r#"<path d="M {x:.1} {top:.1} l -5 -7 h 10 z"/><text x="{lx:.1}" y="{label_y:.1}" text-anchor="start" class="fore-strike">Fore strike</text>"#,
            x = x_of(0.0),
            lx = x_of(0.0) - 5.0,
        );
        if let Some(h) = self.marks.hind_strike_pct.filter(|h| h.is_finite()) {
            let x = x_of(h.rem_euclid(100.0));
            let label = "Hind strike";
            let half = text_width(label, FONT_PX, false) / 2.0;
            let fore_end = x_of(0.0) + text_width("Fore strike", FONT_PX, false) + 6.0;
            let lx = x.clamp(fore_end + half, WIDTH - MARGIN - half);
            let _ = writeln!(
                svg,
                r#"<line class="hind-strike-line" x1="{x:.1}" y1="{top:.1}" x2="{x:.1}" y2="{bottom:.1}" stroke="{MARK_COLOUR}" stroke-width="1.5" stroke-dasharray="2 4"/><path d="M {x:.1} {top:.1} l -5 -7 h 10 z"/><text x="{lx:.1}" y="{label_y:.1}" text-anchor="middle" class="hind-strike">{label}</text>"#
            );
        }
        svg.push_str("</g>\n");
        if let Some((n, _)) = self
            .weight()
            .filter(|(n, _)| self.has_data() && *n >= lo && *n <= hi)
        {
            let y = y_of(n);
            let _ = writeln!(
                svg,
                r#"<line class="weight-line" x1="{PLOT_LEFT}" y1="{y:.2}" x2="{PLOT_RIGHT}" y2="{y:.2}" stroke="{MARK_COLOUR}" stroke-width="2" stroke-dasharray="{WEIGHT_DASH}"><title>Weight of the load: {n:.1} N</title></line>"#
            );
        }
    }

    pub(super) fn render_data(
        &self,
        svg: &mut String,
        y_of: &dyn Fn(f64) -> f64,
        x_of: &dyn Fn(f64) -> f64,
    ) {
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
                let dash_attr = dash_attr(dash);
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
                        r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="2.5"{dash_attr}><title>{}</title></polyline>"#,
                        pts.join(" "),
                        escape_xml(&line.label)
                    );
                }
            }
        }
    }

    pub(super) fn render_legend(&self, svg: &mut String, l: &Layout) {
        let mut y = l.legend_top;
        let x = MARGIN + 6.0;
        svg.push_str("<g class=\"legend\">\n");
        if let Some(band) = &self.band {
            let _ = writeln!(
                svg,
                r#"<rect x="{x}" y="{:.1}" width="30" height="12" fill="{BAND_COLOUR}" fill-opacity="0.35"/><text x="{}" y="{y:.1}">{}</text>"#,
                y - 11.0,
                x + 38.0,
                escape_xml(&band.label)
            );
            y += ROW_H;
        }
        for line in &self.lines {
            let (colour, dash) = STYLES[line.style % STYLES.len()];
            let dash_attr = dash_attr(dash);
            let _ = writeln!(
                svg,
                r#"<line x1="{x}" y1="{:.1}" x2="{}" y2="{:.1}" stroke="{colour}" stroke-width="2.5"{dash_attr}/><text x="{}" y="{y:.1}">{}</text>"#,
                y - 5.0,
                x + 30.0,
                y - 5.0,
                x + 38.0,
                escape_xml(&line.label)
            );
            y += ROW_H;
        }
        svg.push_str("</g>\n");
        if let Some((_, label)) = self.weight() {
            let _ = writeln!(
                svg,
                r#"<g class="weight-legend"><line x1="{x}" y1="{:.1}" x2="{}" y2="{:.1}" stroke="{MARK_COLOUR}" stroke-width="2" stroke-dasharray="{WEIGHT_DASH}"/><text x="{}" y="{y:.1}">{}</text></g>"#,
                y - 5.0,
                x + 30.0,
                y - 5.0,
                x + 38.0,
                escape_xml(label)
            );
            y += ROW_H;
        }
        svg.push_str("<g class=\"notes\" font-style=\"italic\">\n");
        for note in &l.notes {
            let _ = writeln!(
                svg,
                r#"<text x="{x}" y="{y:.1}">{}</text>"#,
                escape_xml(note)
            );
            y += ROW_H;
        }
        svg.push_str("</g>\n");
    }
}
