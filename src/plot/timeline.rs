//! The timeline of a phone recording (docs/model.md#segments): the saddle's up-and-down
//! acceleration over the whole recording, each stretch shaded by what it held (a walk, a
//! halt, another gait, the phone handled, …) and named in a legend, and the walks whose
//! strides made the profile marked under it. Readable across a phone: the document's text
//! is [`FONT_PX`] of its [`WIDTH`].

use std::fmt::Write as _;

use super::figure::{MARGIN, PLOT_LEFT, PLOT_RIGHT, TITLE_PX, WIDTH};
use super::scale::nice_ticks;
use super::text::{escape_xml, text_width, trim_number, wrap};
use crate::model::imu::timeline::{Segment, SegmentKind};
use crate::model::imu::{BoutUsed, VerticalTrace};

/// The plot's height, in document units.
const PLOT_H: f64 = 170.0;
/// Its text, a little larger than the other plots' (a timeline's ticks and key are read
/// across a phone, where the document is shown at about 360 px: 13 px there).
const FONT_PX: f64 = 19.0;
/// The bar under the plot that marks the walks used.
const BOUT_BAR_H: f64 = 10.0;

/// A kind's shade (Okabe–Ito where it can be, light enough for the trace to show through)
/// and its short name in the legend, for a person.
fn shade(kind: SegmentKind) -> (&'static str, &'static str) {
    match kind {
        SegmentKind::Walk => ("#009E73", "steady walk"),
        SegmentKind::Halt => ("#999999", "halt"),
        SegmentKind::OtherGait => ("#E69F00", "trot or canter"),
        SegmentKind::Handling => ("#CC79A7", "phone handled"),
        SegmentKind::Turn => ("#56B4E9", "sharp turn"),
        SegmentKind::Irregular => ("#F0E442", "no steady rhythm"),
        SegmentKind::Clipped => ("#D55E00", "sensor clipped"),
        SegmentKind::TooShort => ("#BBBBBB", "walk too short"),
        SegmentKind::Gap => ("#000000", "no readings"),
    }
}

/// The kinds in the order the legend lists them.
const LEGEND_ORDER: [SegmentKind; 9] = [
    SegmentKind::Walk,
    SegmentKind::TooShort,
    SegmentKind::Halt,
    SegmentKind::OtherGait,
    SegmentKind::Turn,
    SegmentKind::Handling,
    SegmentKind::Irregular,
    SegmentKind::Clipped,
    SegmentKind::Gap,
];

/// The timeline's SVG, titled `title`, for a recording of `duration_s`.
pub fn timeline_plot_svg(
    title: &str,
    duration_s: f64,
    trace: &VerticalTrace,
    segments: &[Segment],
    bouts: &[BoutUsed],
) -> String {
    let end_s = segments
        .iter()
        .map(|s| s.end_s)
        .fold(duration_s.max(1e-9), f64::max);
    let x = |t: f64| PLOT_LEFT + (PLOT_RIGHT - PLOT_LEFT) * (t / end_s).clamp(0.0, 1.0);
    let titles = wrap(title, TITLE_PX, true, WIDTH - 2.0 * MARGIN, 2);
    let top = 10.0 + TITLE_PX * 1.25 * titles.len() as f64 + 10.0;
    let bottom = top + PLOT_H;
    let (lo, hi) = y_range(trace);
    let ticks = nice_ticks(lo, hi);
    let (lo, hi) = (
        ticks.first().copied().unwrap_or(lo).min(lo),
        ticks.last().copied().unwrap_or(hi).max(hi),
    );
    let y = |v: f64| bottom - PLOT_H * ((v - lo) / (hi - lo).max(1e-9));
    let mut body = String::new();
    for (i, t) in titles.iter().enumerate() {
        let ty = 10.0 + TITLE_PX * (1.0 + 1.25 * i as f64);
        let _ = writeln!(
            body,
            r#"<text x="{MARGIN}" y="{ty:.1}" font-size="{TITLE_PX}" font-weight="bold">{}</text>"#,
            escape_xml(t)
        );
    }
    for s in segments {
        let (colour, _) = shade(s.kind);
        let opacity = if s.kind == SegmentKind::Gap {
            0.5
        } else {
            0.28
        };
        let _ = writeln!(
            body,
            r#"<rect x="{:.1}" y="{top:.1}" width="{:.1}" height="{PLOT_H}" fill="{colour}" fill-opacity="{opacity}"><title>{}</title></rect>"#,
            x(s.start_s),
            (x(s.end_s) - x(s.start_s)).max(0.5),
            escape_xml(&format!(
                "{}–{} s: {}",
                trim_number(s.start_s),
                trim_number(s.end_s),
                s.kind.words()
            ))
        );
    }
    draw_trace(&mut body, trace, &x, &y);
    draw_axes(&mut body, &ticks, end_s, top, bottom, &x, &y);
    let bar = bottom + 5.0 + 2.9 * FONT_PX;
    for b in bouts {
        let _ = writeln!(
            body,
            r##"<rect x="{:.1}" y="{bar:.1}" width="{:.1}" height="{BOUT_BAR_H}" fill="#009E73"><title>{}</title></rect>"##,
            x(b.start_s),
            (x(b.end_s) - x(b.start_s)).max(1.0),
            escape_xml(&format!(
                "walk used: {}–{} s, {} strides",
                trim_number(b.start_s),
                trim_number(b.end_s),
                b.strides
            ))
        );
    }
    let note = if bouts.is_empty() {
        "No walk was steady and long enough to use."
    } else {
        "Green bar: the walks used."
    };
    let _ = writeln!(
        body,
        r#"<text x="{MARGIN}" y="{:.1}" font-size="{FONT_PX}">{}</text>"#,
        bar + BOUT_BAR_H + FONT_PX * 1.3,
        escape_xml(note)
    );
    let legend_top = bar + BOUT_BAR_H + FONT_PX * 2.4;
    let height = draw_legend(&mut body, segments, legend_top);
    format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {WIDTH} {height:.0}" width="{WIDTH}" height="{height:.0}" font-family="sans-serif" role="img" aria-label="{}">
<rect width="{WIDTH}" height="{height:.0}" fill="white"/>
{body}</svg>
"#,
        escape_xml(title)
    )
}

/// The trace's range, m/s², with room either side (1 m/s² either way at least).
fn y_range(trace: &VerticalTrace) -> (f64, f64) {
    let lo = trace
        .low_m_s2
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(-1.0, f64::min);
    let hi = trace
        .high_m_s2
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(1.0, f64::max);
    (lo, hi)
}

/// The trace as a filled band from each step's lowest to its highest reading.
fn draw_trace(
    body: &mut String,
    trace: &VerticalTrace,
    x: &dyn Fn(f64) -> f64,
    y: &dyn Fn(f64) -> f64,
) {
    let n = trace.low_m_s2.len().min(trace.high_m_s2.len());
    if n == 0 || !(trace.step_s > 0.0) {
        return;
    }
    let mut points = String::new();
    for k in 0..n {
        let _ = write!(
            points,
            "{:.1},{:.1} ",
            x((k as f64 + 0.5) * trace.step_s),
            y(trace.high_m_s2[k])
        );
    }
    for k in (0..n).rev() {
        let _ = write!(
            points,
            "{:.1},{:.1} ",
            x((k as f64 + 0.5) * trace.step_s),
            y(trace.low_m_s2[k])
        );
    }
    let _ = writeln!(
        body,
        r##"<polygon points="{}" fill="#0072B2" stroke="#0072B2" stroke-width="0.6"/>"##,
        points.trim_end()
    );
}

/// The axes: the acceleration's ticks on the left, seconds along the bottom.
fn draw_axes(
    body: &mut String,
    ticks: &[f64],
    end_s: f64,
    top: f64,
    bottom: f64,
    x: &dyn Fn(f64) -> f64,
    y: &dyn Fn(f64) -> f64,
) {
    let _ = writeln!(
        body,
        r##"<rect x="{PLOT_LEFT}" y="{top:.1}" width="{:.1}" height="{PLOT_H}" fill="none" stroke="#444444"/>"##,
        PLOT_RIGHT - PLOT_LEFT
    );
    for &t in ticks {
        let ty = y(t);
        let _ = writeln!(
            body,
            r##"<line x1="{:.1}" y1="{ty:.1}" x2="{PLOT_LEFT}" y2="{ty:.1}" stroke="#444444"/>"##,
            PLOT_LEFT - 5.0
        );
        let _ = writeln!(
            body,
            r#"<text x="{:.1}" y="{:.1}" font-size="{FONT_PX}" text-anchor="end">{}</text>"#,
            PLOT_LEFT - 8.0,
            ty + FONT_PX * 0.35,
            trim_number(t)
        );
    }
    let label_y = (top + bottom) / 2.0;
    let _ = writeln!(
        body,
        r#"<text x="{}" y="{label_y:.1}" font-size="{FONT_PX}" text-anchor="middle" transform="rotate(-90 {} {label_y:.1})">up and down, m/s²</text>"#,
        MARGIN + FONT_PX * 0.8,
        MARGIN + FONT_PX * 0.8
    );
    for t in nice_ticks(0.0, end_s)
        .into_iter()
        .filter(|t| (0.0..=end_s).contains(t))
    {
        let tx = x(t);
        let _ = writeln!(
            body,
            r##"<line x1="{tx:.1}" y1="{bottom:.1}" x2="{tx:.1}" y2="{:.1}" stroke="#444444"/>"##,
            bottom + 5.0
        );
        let _ = writeln!(
            body,
            r#"<text x="{tx:.1}" y="{:.1}" font-size="{FONT_PX}" text-anchor="middle">{}</text>"#,
            bottom + 5.0 + FONT_PX,
            trim_number(t)
        );
    }
    let _ = writeln!(
        body,
        r#"<text x="{:.1}" y="{:.1}" font-size="{FONT_PX}" text-anchor="middle">seconds from the start</text>"#,
        (PLOT_LEFT + PLOT_RIGHT) / 2.0,
        bottom + 5.0 + 2.1 * FONT_PX
    );
}

/// The legend, a swatch and a name for each kind the timeline holds, as many to a row as
/// fit; the document's height below it.
fn draw_legend(body: &mut String, segments: &[Segment], top: f64) -> f64 {
    let kinds: Vec<SegmentKind> = LEGEND_ORDER
        .into_iter()
        .filter(|k| segments.iter().any(|s| s.kind == *k))
        .collect();
    let (mut x, mut row) = (MARGIN, 0.0);
    let row_h = FONT_PX * 1.6;
    for k in kinds {
        let (colour, name) = shade(k);
        let w = 22.0 + text_width(name, FONT_PX, false) + 16.0;
        if x + w > WIDTH - MARGIN && x > MARGIN {
            x = MARGIN;
            row += 1.0;
        }
        let y = top + row * row_h;
        let opacity = if k == SegmentKind::Gap { 0.5 } else { 0.45 };
        let _ = writeln!(
            body,
            r#"<rect x="{x:.1}" y="{:.1}" width="16" height="16" fill="{colour}" fill-opacity="{opacity}" stroke="{colour}"/>"#,
            y - 13.0
        );
        let _ = writeln!(
            body,
            r#"<text x="{:.1}" y="{y:.1}" font-size="{FONT_PX}">{}</text>"#,
            x + 22.0,
            escape_xml(name)
        );
        x += w;
    }
    top + row * row_h + FONT_PX
}

#[cfg(test)]
mod tests {
    use super::*;

    fn segment(start_s: f64, end_s: f64, kind: SegmentKind) -> Segment {
        Segment {
            start_s,
            end_s,
            kind,
        }
    }

    #[test]
    fn every_stretch_is_shaded_named_and_the_walks_used_marked() {
        let segments = [
            segment(0.0, 8.0, SegmentKind::Handling),
            segment(8.0, 60.0, SegmentKind::Walk),
            segment(60.0, 61.0, SegmentKind::Gap),
            segment(61.0, 90.0, SegmentKind::OtherGait),
        ];
        let trace = VerticalTrace {
            step_s: 0.5,
            low_m_s2: vec![-1.0; 180],
            high_m_s2: vec![1.5; 180],
        };
        let bouts = [BoutUsed {
            start_s: 8.4,
            end_s: 59.6,
            strides: 41,
            stride_frequency_hz: 0.8,
            peak_n: 140.0,
        }];
        let svg = timeline_plot_svg("Recording <one> & two", 90.0, &trace, &segments, &bouts);
        roxmltree::Document::parse(&svg).expect("well-formed SVG");
        assert!(
            svg.contains("Recording &lt;one&gt; &amp; two"),
            "the title is escaped"
        );
        for name in [
            "phone handled",
            "steady walk",
            "no readings",
            "trot or canter",
        ] {
            assert!(
                svg.contains(&format!(">{name}</text>")),
                "the legend names {name}"
            );
        }
        assert!(
            !svg.contains(">halt</text>"),
            "only the kinds the timeline holds"
        );
        assert!(svg.contains("walk used: 8.4–59.6 s, 41 strides"));
        // The walk's shading spans 8–60 s of the 90 s: from 70 + 434·8/90 to 70 + 434·60/90.
        let walk_x = PLOT_LEFT + (PLOT_RIGHT - PLOT_LEFT) * 8.0 / 90.0;
        assert!(svg.contains(&format!(r#"<rect x="{walk_x:.1}""#)), "{svg}");
        assert!(svg.contains("seconds from the start") && svg.contains("up and down, m/s²"));
    }

    #[test]
    fn no_walk_used_and_no_trace_still_make_a_plot_that_says_so() {
        let svg = timeline_plot_svg("Empty", 0.0, &VerticalTrace::default(), &[], &[]);
        roxmltree::Document::parse(&svg).expect("well-formed SVG");
        assert!(svg.contains("No walk was steady and long enough to use."));
    }
}
