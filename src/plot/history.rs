//! A horse's history as one plot ([`history_plot_svg`]): three panels over one time axis,
//! its body mass (a step line: each value holds until the next change), each processed
//! trial's dynamic load factor (a mark per trial: filled when it counts, hollow when a
//! person left it out of predictions), and the GRF symmetry index of each day with trials
//! of both sides, with the 5 % line above which a horse may be unsound.
//!
//! Dates are read in days ([`crate::model::history::day_number`]); labels are written
//! "16 Dec 2026". Text is [`FONT_PX`] of [`WIDTH`] units, as in every plot here.

use std::fmt::Write as _;

use super::figure::{MARGIN, PLOT_LEFT, PLOT_RIGHT, STYLES, TITLE_PX};
use super::scale::{nice_step, nice_ticks, tick_label};
use super::text::{escape_xml, wrap};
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
    let all_days: Vec<f64> = mass.iter().chain(&dlf).chain(&si).map(|p| p.0).collect();
    let (mut lo, mut hi) = all_days
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &d| {
            (a.min(d), b.max(d))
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
    let any_excluded = dlf.iter().any(|p| !p.2);
    let panels = [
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
            heading: "Symmetry index of each day with both sides (%)".into(),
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
    ];
    let text_px = WIDTH - 2.0 * MARGIN;
    let title = wrap(&format!("History of {name}"), TITLE_PX, true, text_px, 2);
    let mut notes = vec![
        "Each trial is placed on the day it was recorded; a trial without a recording date on the day it was uploaded.".to_string(),
    ];
    if any_excluded {
        notes.push(
            "Hollow marks: trials left out of predictions (they count for nothing else either)."
                .into(),
        );
    }
    let notes: Vec<String> = notes
        .iter()
        .flat_map(|n| wrap(n, FONT_PX, false, text_px, 3))
        .collect();
    let mut y = 8.0 + TITLE_PX * 1.25 * title.len() as f64 + 6.0;
    let panels_top = y;
    // The bottom of the last panel, where the dates go.
    let axis_bottom = panels_top + 3.0 * (HEAD_H + PANEL_H) + 2.0 * GAP;
    let height = axis_bottom + 3.2 * FONT_PX + 22.0 * notes.len() as f64 + 12.0;
    let x_of = |d: f64| PLOT_LEFT + (d - lo) / (hi - lo) * (PLOT_RIGHT - PLOT_LEFT);
    let mut svg = String::new();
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
    let mut ty = 8.0;
    for line in &title {
        ty += TITLE_PX * 1.25;
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="{ty:.1}">{}</text>"#,
            WIDTH / 2.0,
            escape_xml(line)
        );
    }
    svg.push_str("</g>\n");
    // Day ticks: whole days, a step of days wide enough that labels (about 100 units each)
    // never touch.
    let span = hi - lo;
    let label_w = super::text::text_width("16 Dec 2026", FONT_PX, false) + 12.0;
    let step = (span * label_w / (PLOT_RIGHT - PLOT_LEFT)).ceil().max(1.0);
    let ticks: Vec<f64> = {
        let mut t = Vec::new();
        let mut d = (lo / step).ceil() * step;
        while d <= hi {
            let x = x_of(d);
            if x - label_w / 2.0 >= MARGIN && x + label_w / 2.0 <= WIDTH - MARGIN + 6.0 {
                t.push(d);
            }
            d += step;
        }
        t
    };
    for (i, p) in panels.iter().enumerate() {
        let head_y = y + FONT_PX * 1.2;
        let top = y + HEAD_H;
        let bottom = top + PANEL_H;
        let class = ["mass", "dlf", "symmetry"][i];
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
        for d in &ticks {
            let x = x_of(*d);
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
            let y_of = |v: f64| bottom - (v - vlo) / (vhi - vlo) * PANEL_H;
            let mut step = nice_step(vlo, vhi).unwrap_or(1.0);
            // Three or four labels are enough in a panel this high.
            let mut vt = nice_ticks(vlo, vhi);
            if vt.len() > 4 {
                vt = vt.into_iter().step_by(2).collect();
                step *= 2.0;
            }
            svg.push_str("<g class=\"y-ticks\">\n");
            for v in vt {
                let yy = y_of(v);
                let _ = writeln!(
                    svg,
                    r##"<line x1="{PLOT_LEFT}" y1="{yy:.1}" x2="{PLOT_RIGHT}" y2="{yy:.1}" stroke="#dddddd"/><text x="{}" y="{:.1}" text-anchor="end">{}</text>"##,
                    PLOT_LEFT - 8.0,
                    yy + FONT_PX * 0.35,
                    tick_label(v, step)
                );
            }
            svg.push_str("</g>\n");
            if let Some((r, label)) = &p.reference {
                let yy = y_of(*r);
                let _ = writeln!(
                    svg,
                    r##"<line class="reference" x1="{PLOT_LEFT}" y1="{yy:.1}" x2="{PLOT_RIGHT}" y2="{yy:.1}" stroke="#444444" stroke-width="1.5" stroke-dasharray="6 4"/><text class="reference-label" x="{PLOT_RIGHT}" y="{:.1}" text-anchor="end" fill="#444444">{}</text>"##,
                    yy - 4.0,
                    escape_xml(label)
                );
            }
            let (colour, dash) = STYLES[p.style % STYLES.len()];
            if p.join != Join::None && p.points.len() > 1 {
                let mut pts: Vec<String> = Vec::new();
                for (k, q) in p.points.iter().enumerate() {
                    if p.join == Join::Steps && k > 0 {
                        pts.push(format!("{:.1},{:.1}", x_of(q.0), y_of(p.points[k - 1].1)));
                    }
                    pts.push(format!("{:.1},{:.1}", x_of(q.0), y_of(q.1)));
                }
                if p.join == Join::Steps {
                    // The last value holds to the end of the axis.
                    let last = p.points[p.points.len() - 1];
                    pts.push(format!("{:.1},{:.1}", x_of(hi), y_of(last.1)));
                }
                let dash_attr = if dash.is_empty() {
                    String::new()
                } else {
                    format!(r#" stroke-dasharray="{dash}""#)
                };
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
                    x_of(hi),
                    y_of(q.1)
                );
            }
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
                    x_of(q.0),
                    y_of(q.1)
                );
            }
            svg.push_str("</g>\n");
        }
        svg.push_str("</g>\n");
        y = bottom + GAP;
    }
    svg.push_str("<g class=\"x-tick-labels\" text-anchor=\"middle\">\n");
    for d in &ticks {
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="{:.1}">{}</text>"#,
            x_of(*d),
            axis_bottom + FONT_PX * 1.3,
            date_label(*d)
        );
    }
    svg.push_str("</g>\n<g class=\"notes\" font-style=\"italic\">\n");
    let mut ny = axis_bottom + 3.2 * FONT_PX;
    for n in &notes {
        let _ = writeln!(
            svg,
            r#"<text x="{MARGIN}" y="{ny:.1}">{}</text>"#,
            escape_xml(n)
        );
        ny += 22.0;
    }
    svg.push_str("</g>\n</svg>\n");
    svg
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
