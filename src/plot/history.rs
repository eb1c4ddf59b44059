//! A horse's history as one plot ([`history_plot_svg`]): three panels over one time axis,
//! its body mass (a step line: each value holds until the next change), each processed
//! trial's dynamic load factor (a mark per trial: filled when it counts, hollow when a
//! person left it out of predictions), and the GRF symmetry index of each day with trials
//! of both sides, with the 5 % line above which a horse may be unsound.
//!
//! Dates are read in days ([`crate::model::history::day_number`]); labels are written
//! "16 Dec 2026". Text is [`FONT_PX`] of [`WIDTH`] units, as in every plot here.

use std::fmt::Write as _;

use super::figure::{dash_attr, MARGIN, PLOT_LEFT, PLOT_RIGHT, ROW_H, STYLES, TITLE_PX};
use super::scale::{nice_step, nice_ticks, tick_label};
use super::text::{centred_lines, escape_xml, wrap};
use super::{FONT_PX, WIDTH};
use crate::model::history::{day_number, HorseHistory};
use crate::model::prediction::SOUND_SI_PCT;

const PANEL_H: f64 = 120.0;
/// The space above each panel for its heading.
const HEAD_H: f64 = 30.0;
const GAP: f64 = 14.0;

/// One panel's points: (day, value, filled).
struct Panel {
    heading: String,
    unit_hint: &'static str,
    points: Vec<(f64, f64, bool)>,
    /// Join the points: a step line (mass) or straight segments (symmetry).
    join: Join,
    /// A dashed reference line and its label.
    reference: Option<(f64, String)>,
    empty: &'static str,
    style: usize,
}

#[derive(Clone, Copy, PartialEq)]
enum Join {
    None,
    Steps,
    Straight,
}

fn date_label(day: f64) -> String {
    let jd = day.floor() as i32;
    match time::Date::from_julian_day(jd) {
        Ok(d) => {
            let month = &format!("{}", d.month())[..3];
            format!("{} {month} {}", d.day(), d.year())
        }
        Err(_) => String::new(),
    }
}

/// The plot of `history` for the horse `name`, as a standalone SVG document.
pub fn history_plot_svg(history: &HorseHistory, name: &str) -> String {
    let panels = panels(history);
    let axis = TimeAxis::of(&panels);
    let text_px = WIDTH - 2.0 * MARGIN;
    let title = wrap(&format!("History of {name}"), TITLE_PX, true, text_px, 2);
    let notes = notes(panels[1].points.iter().any(|p| !p.2), text_px);
    let panels_top = 8.0 + TITLE_PX * 1.25 * title.len() as f64 + 6.0;
    // The bottom of the last panel, where the dates go.
    let axis_bottom = panels_top + 3.0 * (HEAD_H + PANEL_H) + 2.0 * GAP;
    let height = axis_bottom + 3.2 * FONT_PX + ROW_H * notes.len() as f64 + 12.0;
    let mut svg = String::new();
    write_title(&mut svg, name, &title, height);
    let mut y = panels_top;
    for (p, class) in panels.iter().zip(["mass", "dlf", "symmetry"]) {
        y = write_panel(&mut svg, p, class, y, &axis) + GAP;
    }
    write_dates(&mut svg, &axis, axis_bottom);
    write_notes(&mut svg, &notes, axis_bottom);
    svg.push_str("</svg>\n");
    svg
}

/// The three panels of `history`: body mass, each trial's dynamic load factor, and the
/// symmetry index of each day with trials of both sides.
fn panels(history: &HorseHistory) -> [Panel; 3] {
    let mass: Vec<(f64, f64, bool)> = history
        .mass
        .iter()
        .filter_map(|m| Some((day_number(&m.at)?, m.mass_kg, true)))
        .filter(|p| p.1.is_finite())
        .collect();
    let dlf: Vec<(f64, f64, bool)> = history
        .trials
        .iter()
        .filter_map(|t| Some((day_number(&t.at)?, t.dynamic_load_factor?, !t.excluded)))
        .filter(|p| p.1.is_finite())
        .collect();
    let si: Vec<(f64, f64, bool)> = history
        .symmetry
        .iter()
        .filter_map(|s| Some((day_number(&s.day)?, s.si_max_pct?, true)))
        .filter(|p| p.1.is_finite())
        .collect();
    [
        Panel {
            heading: "Body mass (kg)".into(),
            unit_hint: "kg",
            points: mass,
            join: Join::Steps,
            reference: None,
            empty: "No mass recorded",
            style: 0,
        },
        Panel {
            heading: "Dynamic load factor of each trial".into(),
            unit_hint: "",
            points: dlf,
            join: Join::None,
            reference: Some((1.0, "1: a peak no higher than the weight carried".into())),
            empty: "No processed trial yet",
            style: 1,
        },
        Panel {
            heading: "Symmetry index, days with both sides (%)".into(),
            unit_hint: "%",
            points: si,
            join: Join::Straight,
            reference: Some((
                SOUND_SI_PCT,
                format!("{SOUND_SI_PCT} %: above it, possibly unsound"),
            )),
            empty: "No day with trials of both sides",
            style: 2,
        },
    ]
}

/// The notes under the plot, wrapped to `text_px`: where a trial is placed, and what a
/// hollow mark is when there is one.
fn notes(any_excluded: bool, text_px: f64) -> Vec<String> {
    let mut notes = vec![
        "Each trial is placed on the day it was recorded; a trial without a recording date on the day it was uploaded.".to_string(),
    ];
    if any_excluded {
        notes.push(
            "Hollow marks: trials left out of predictions (they count for nothing else either)."
                .into(),
        );
    }
    notes
        .iter()
        .flat_map(|n| wrap(n, FONT_PX, false, text_px, 3))
        .collect()
}

/// The time axis the panels share: its first and last day, and the days labelled.
struct TimeAxis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl TimeAxis {
    /// The days of every panel's points, padded (at least a day either side of one day).
    fn of(panels: &[Panel]) -> TimeAxis {
        let (mut lo, mut hi) = panels
            .iter()
            .flat_map(|p| &p.points)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.0), b.max(p.0))
            });
        if !(lo.is_finite() && hi.is_finite()) {
            (lo, hi) = (0.0, 1.0);
        }
        if hi - lo < 1.0 {
            (lo, hi) = ((lo - 1.0).floor(), (hi + 1.0).ceil());
        } else {
            let pad = 0.04 * (hi - lo);
            (lo, hi) = (lo - pad, hi + pad);
        }
        let mut axis = TimeAxis {
            lo,
            hi,
            ticks: Vec::new(),
        };
        axis.ticks = axis.day_ticks();
        axis
    }

    /// The x of day `d`.
    fn x(&self, d: f64) -> f64 {
        PLOT_LEFT + (d - self.lo) / (self.hi - self.lo) * (PLOT_RIGHT - PLOT_LEFT)
    }

    /// Whole days, a step of days wide enough that labels (about 100 units each) never
    /// touch, each label within the plot's width.
    fn day_ticks(&self) -> Vec<f64> {
        let span = self.hi - self.lo;
        let label_w = super::text::text_width("16 Dec 2026", FONT_PX, false) + 12.0;
        let step = (span * label_w / (PLOT_RIGHT - PLOT_LEFT)).ceil().max(1.0);
        let mut t = Vec::new();
        let mut d = (self.lo / step).ceil() * step;
        while d <= self.hi {
            let x = self.x(d);
            if x - label_w / 2.0 >= MARGIN && x + label_w / 2.0 <= WIDTH - MARGIN + 6.0 {
                t.push(d);
            }
            d += step;
        }
        t
    }
}

/// The document's head, its background and the title's lines.
fn write_title(svg: &mut String, name: &str, title: &[String], height: f64) {
    let _ = write!(
        svg,
        r##"<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{height:.0}" viewBox="0 0 {WIDTH} {height:.0}" font-family="sans-serif" font-size="{FONT_PX}" role="img">
<title>{}</title>
<rect x="0" y="0" width="{WIDTH}" height="{height:.0}" fill="#ffffff"/>
<g class="title" text-anchor="middle" font-size="{TITLE_PX}" font-weight="bold">
"##,
        escape_xml(&format!("History of {name}"))
    );
    centred_lines(svg, title, 8.0, TITLE_PX * 1.25);
    svg.push_str("</g>\n");
}

/// Panel `p` from `y` down: its heading, frame and day lines, and its points or the words
/// for none; returns the panel's bottom.
fn write_panel(svg: &mut String, p: &Panel, class: &str, y: f64, axis: &TimeAxis) -> f64 {
    let head_y = y + FONT_PX * 1.2;
    let top = y + HEAD_H;
    let bottom = top + PANEL_H;
    let _ = writeln!(svg, r#"<g class="panel panel-{class}">"#);
    let _ = writeln!(
        svg,
        r#"<text class="panel-heading" x="{MARGIN}" y="{head_y:.1}" font-weight="bold">{}</text>"#,
        escape_xml(&p.heading)
    );
    let _ = writeln!(
        svg,
        r##"<rect x="{PLOT_LEFT}" y="{top:.1}" width="{}" height="{PANEL_H}" fill="none" stroke="#333333"/>"##,
        PLOT_RIGHT - PLOT_LEFT
    );
    for d in &axis.ticks {
        let x = axis.x(*d);
        let _ = writeln!(
            svg,
            r##"<line x1="{x:.1}" y1="{top:.1}" x2="{x:.1}" y2="{bottom:.1}" stroke="#eeeeee"/>"##
        );
    }
    if p.points.is_empty() {
        let _ = writeln!(
            svg,
            r##"<text class="no-data" x="{}" y="{:.1}" text-anchor="middle" fill="#555555">{}</text>"##,
            (PLOT_LEFT + PLOT_RIGHT) / 2.0,
            (top + bottom) / 2.0 + FONT_PX * 0.35,
            p.empty
        );
    } else {
        let values = ValueScale::of(p, bottom);
        write_value_ticks(svg, &values);
        if let Some((r, label)) = &p.reference {
            write_reference(svg, values.y(*r), top, label);
        }
        write_line(svg, p, axis, &values);
        write_marks(svg, p, axis, &values);
    }
    svg.push_str("</g>\n");
    bottom
}

/// A panel's value axis: the values from `lo` to `hi` over the panel's height, up from
/// `bottom`.
struct ValueScale {
    lo: f64,
    hi: f64,
    bottom: f64,
}

impl ValueScale {
    /// The range of panel `p`'s values and reference line, padded (a mass or a percentage
    /// not below 0).
    fn of(p: &Panel, bottom: f64) -> ValueScale {
        let mut vlo = p.points.iter().map(|q| q.1).fold(f64::INFINITY, f64::min);
        let mut vhi = p
            .points
            .iter()
            .map(|q| q.1)
            .fold(f64::NEG_INFINITY, f64::max);
        if let Some((r, _)) = &p.reference {
            vlo = vlo.min(*r);
            vhi = vhi.max(*r);
        }
        if vhi - vlo < 1e-9 * (1.0 + vhi.abs()) {
            let half = (0.05 * vhi.abs()).max(0.5);
            (vlo, vhi) = (vlo - half, vhi + half);
        } else {
            let pad = 0.1 * (vhi - vlo);
            (vlo, vhi) = (vlo - pad, vhi + pad);
        }
        if p.unit_hint == "%" || p.unit_hint == "kg" {
            vlo = vlo.max(0.0);
        }
        ValueScale {
            lo: vlo,
            hi: vhi,
            bottom,
        }
    }

    /// The y of value `v`.
    fn y(&self, v: f64) -> f64 {
        self.bottom - (v - self.lo) / (self.hi - self.lo) * PANEL_H
    }
}

/// The value axis's lines and labels: three or four are enough in a panel this high.
fn write_value_ticks(svg: &mut String, values: &ValueScale) {
    let mut step = nice_step(values.lo, values.hi).unwrap_or(1.0);
    let mut vt = nice_ticks(values.lo, values.hi);
    if vt.len() > 4 {
        // Every other tick, keeping the multiples of the doubled step: 1.5, 2.5, 3.5 at a
        // step of 1 would all round to the labels of their neighbours.
        step *= 2.0;
        vt.retain(|v| ((v / step) - (v / step).round()).abs() < 1e-9);
    }
    svg.push_str("<g class=\"y-ticks\">\n");
    for v in vt {
        let yy = values.y(v);
        let _ = writeln!(
            svg,
            r##"<line x1="{PLOT_LEFT}" y1="{yy:.1}" x2="{PLOT_RIGHT}" y2="{yy:.1}" stroke="#dddddd"/><text x="{}" y="{:.1}" text-anchor="end">{}</text>"##,
            PLOT_LEFT - 8.0,
            yy + FONT_PX * 0.35,
            tick_label(v, step)
        );
    }
    svg.push_str("</g>\n");
}

/// The dashed reference line at `yy` and its label: above the line, or below it when the
/// line runs so near the panel's top (`top`) that a label above would reach the heading.
fn write_reference(svg: &mut String, yy: f64, top: f64, label: &str) {
    let label_y = if yy - 4.0 - FONT_PX < top {
        yy + FONT_PX + 2.0
    } else {
        yy - 4.0
    };
    let _ = writeln!(
        svg,
        r##"<line class="reference" x1="{PLOT_LEFT}" y1="{yy:.1}" x2="{PLOT_RIGHT}" y2="{yy:.1}" stroke="#444444" stroke-width="1.5" stroke-dasharray="6 4"/><text class="reference-label" x="{PLOT_RIGHT}" y="{:.1}" text-anchor="end" fill="#444444">{}</text>"##,
        label_y,
        escape_xml(label)
    );
}

/// The line joining panel `p`'s points: steps, whose last value holds to the end of the
/// axis (a single one too), or straight segments.
fn write_line(svg: &mut String, p: &Panel, axis: &TimeAxis, values: &ValueScale) {
    let (colour, dash) = STYLES[p.style % STYLES.len()];
    let (x_of, y_of) = (|d| axis.x(d), |v| values.y(v));
    if p.join != Join::None && p.points.len() > 1 {
        let mut pts: Vec<String> = Vec::new();
        for (k, q) in p.points.iter().enumerate() {
            if p.join == Join::Steps && k > 0 {
                pts.push(format!("{:.1},{:.1}", x_of(q.0), y_of(p.points[k - 1].1)));
            }
            pts.push(format!("{:.1},{:.1}", x_of(q.0), y_of(q.1)));
        }
        if p.join == Join::Steps {
            let last = p.points[p.points.len() - 1];
            pts.push(format!("{:.1},{:.1}", x_of(axis.hi), y_of(last.1)));
        }
        let dash_attr = dash_attr(dash);
        let _ = writeln!(
            svg,
            r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="2.5"{dash_attr}/>"#,
            pts.join(" ")
        );
    } else if p.join == Join::Steps {
        let q = p.points[0];
        let _ = writeln!(
            svg,
            r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{colour}" stroke-width="2.5"/>"#,
            x_of(q.0),
            y_of(q.1),
            x_of(axis.hi),
            y_of(q.1)
        );
    }
}

/// A mark per point of panel `p`: filled when it counts, hollow when it was left out.
fn write_marks(svg: &mut String, p: &Panel, axis: &TimeAxis, values: &ValueScale) {
    let (colour, _) = STYLES[p.style % STYLES.len()];
    svg.push_str("<g class=\"marks\">\n");
    for q in &p.points {
        let (fill, class) = if q.2 {
            (colour, "counts")
        } else {
            ("#ffffff", "left-out")
        };
        let _ = writeln!(
            svg,
            r#"<circle class="{class}" cx="{:.1}" cy="{:.1}" r="5" fill="{fill}" stroke="{colour}" stroke-width="2"/>"#,
            axis.x(q.0),
            values.y(q.1)
        );
    }
    svg.push_str("</g>\n");
}

/// The day labels under the last panel.
fn write_dates(svg: &mut String, axis: &TimeAxis, axis_bottom: f64) {
    svg.push_str("<g class=\"x-tick-labels\" text-anchor=\"middle\">\n");
    for d in &axis.ticks {
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="{:.1}">{}</text>"#,
            axis.x(*d),
            axis_bottom + FONT_PX * 1.3,
            date_label(*d)
        );
    }
    svg.push_str("</g>\n");
}

/// The notes' lines under the day labels.
fn write_notes(svg: &mut String, notes: &[String], axis_bottom: f64) {
    svg.push_str("<g class=\"notes\" font-style=\"italic\">\n");
    let mut ny = axis_bottom + 3.2 * FONT_PX;
    for n in notes {
        let _ = writeln!(
            svg,
            r#"<text x="{MARGIN}" y="{ny:.1}">{}</text>"#,
            escape_xml(n)
        );
        ny += ROW_H;
    }
    svg.push_str("</g>\n");
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{group_texts, parse, sized_texts};
    use super::super::text_width;
    use super::*;
    use crate::model::history::{DatedBy, MassPoint, TrialPoint};
    use crate::model::Side;

    fn history() -> HorseHistory {
        let trial = |id: &str, at: &str, side, dlf, excluded| TrialPoint {
            trial_id: id.into(),
            at: at.into(),
            dated_by: DatedBy::Recorded,
            side,
            excluded,
            load_kg: 12.0,
            dynamic_load_factor: Some(dlf),
            fore_grf_z_peak_n: 1000.0,
            hind_grf_z_peak_n: 800.0,
        };
        HorseHistory::new(
            "h",
            vec![
                MassPoint {
                    at: "2026-01-02T03:04:05.006Z".into(),
                    mass_kg: 510.0,
                    height_m: None,
                },
                MassPoint {
                    at: "2026-06-01T00:00:00.000Z".into(),
                    mass_kg: 498.0,
                    height_m: None,
                },
            ],
            vec![
                trial("a", "2026-02-01", Side::Left, 1.21, false),
                trial("b", "2026-02-01", Side::Right, 1.19, false),
                trial("c", "2026-07-01", Side::Left, 1.4, true),
            ],
        )
    }

    #[test]
    fn three_panels_share_one_time_axis_and_left_out_trials_are_hollow() {
        let svg = history_plot_svg(&history(), "Bella <&>");
        let doc = parse(&svg);
        let headings = group_texts(&doc, "panel-heading");
        assert_eq!(headings.len(), 3);
        let count = |class: &str| {
            doc.descendants()
                .filter(|n| n.attribute("class") == Some(class))
                .count()
        };
        assert_eq!(
            count("counts"),
            2 + 2 + 1,
            "two mass changes, two trials that count, one day of symmetry"
        );
        assert_eq!(count("left-out"), 1, "the excluded trial");
        assert!(svg.contains("Bella &lt;&amp;&gt;"));
        let dates = group_texts(&doc, "x-tick-labels");
        assert!(dates.len() >= 2 && dates.len() <= 4, "{dates:?}");
        assert!(dates.iter().all(|d| d.ends_with("2026")), "{dates:?}");
        // The dates never touch, whatever the span (one day, or months).
        for h in [
            history(),
            HorseHistory::new("h", history().mass[..1].to_vec(), vec![]),
        ] {
            let svg = history_plot_svg(&h, "x");
            let doc = parse(&svg);
            let xs: Vec<f64> = doc
                .descendants()
                .filter(|n| n.attribute("class") == Some("x-tick-labels"))
                .flat_map(|g| g.children().filter_map(|t| t.attribute("x")?.parse().ok()))
                .collect();
            assert!(!xs.is_empty());
            let w = text_width("16 Dec 2026", FONT_PX, false);
            assert!(xs.windows(2).all(|p| p[1] - p[0] >= w), "{xs:?}");
        }
        assert!(group_texts(&doc, "notes")
            .iter()
            .any(|n| n.contains("Hollow")));
        for (text, size, bold) in sized_texts(&doc) {
            assert!(
                text_width(&text, size, bold) <= WIDTH - 2.0 * MARGIN + 0.5,
                "{text}"
            );
        }
    }

    /// A day whose left and right fore peaks differ by about 2 %: the symmetry panel's value
    /// axis spans a few percent under the 5 % line near its top.
    fn nearly_even_day() -> HorseHistory {
        let trial = |id: &str, side, fore| TrialPoint {
            trial_id: id.into(),
            at: "2026-12-24".into(),
            dated_by: DatedBy::Recorded,
            side,
            excluded: false,
            load_kg: 12.0,
            dynamic_load_factor: Some(1.14),
            fore_grf_z_peak_n: fore,
            hind_grf_z_peak_n: 800.0,
        };
        HorseHistory::new(
            "h",
            history().mass,
            vec![
                trial("a", Side::Left, 1000.0),
                trial("b", Side::Right, 980.0),
            ],
        )
    }

    #[test]
    fn value_labels_differ_and_a_reference_label_keeps_clear_of_its_heading() {
        for h in [history(), nearly_even_day()] {
            let svg = history_plot_svg(&h, "x");
            let doc = parse(&svg);
            for g in doc
                .descendants()
                .filter(|n| n.attribute("class") == Some("y-ticks"))
            {
                let labels: Vec<&str> = g.children().filter_map(|t| t.text()).collect();
                let mut distinct = labels.clone();
                distinct.dedup();
                assert_eq!(distinct, labels, "a label twice on one axis");
            }
            let ys = |class: &str| -> Vec<f64> {
                doc.descendants()
                    .filter(|n| n.attribute("class") == Some(class))
                    .filter_map(|t| t.attribute("y")?.parse().ok())
                    .collect()
            };
            let headings = ys("panel-heading");
            for label in ys("reference-label") {
                let above = headings
                    .iter()
                    .copied()
                    .filter(|h| *h < label)
                    .fold(f64::MIN, f64::max);
                // The label's top (about 0.8 of its size above its baseline) lies below the
                // heading's baseline.
                assert!(
                    label - 0.8 * FONT_PX > above,
                    "label at {label} reaches the heading at {above}"
                );
            }
        }
    }

    #[test]
    fn an_empty_history_says_so_in_each_panel() {
        let svg = history_plot_svg(&HorseHistory::new("h", vec![], vec![]), "Max");
        let doc = parse(&svg);
        assert_eq!(
            doc.descendants()
                .filter(|n| n.attribute("class") == Some("no-data"))
                .count(),
            3
        );
        assert_eq!(
            date_label(day_number("2026-12-16").expect("a day")),
            "16 Dec 2026"
        );
    }
}
