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
//! shown across a 390 px phone (about 360 px of image) its labels are still about 11 px;
//! titles and notes are wrapped to the width by an estimate of their length
//! ([`text_width`]), never cut at the edge.

use std::fmt::Write as _;

use crate::pipeline::{ModelKind, TrialResult};

/// Standard gravity, m/s²: the weight line is at `load_kg · g`, the stride mean of the
/// anchored back force (the weight anchor, docs/model.md#weight-anchor).
pub use crate::model::STANDARD_GRAVITY_M_S2;

/// The largest `y_max` a plot takes, N: far above any horse's ground reaction force (a few
/// kN), so a larger value is a typo.
pub const MAX_Y_MAX_N: f64 = 100_000.0;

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
}

impl Marks {
    /// The weight line of a load of `load_kg` ("Weight of the 12 kg load, 117.7 N").
    pub fn load_weight(load_kg: f64, what: &str) -> Option<(f64, String)> {
        (load_kg.is_finite() && load_kg > 0.0).then(|| {
            let n = load_kg * STANDARD_GRAVITY_M_S2;
            (n, format!("Weight of {what} ({} kg): {n:.1} N", trim_number(load_kg)))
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

/// The top of a common force axis over values up to `max_n`: the next multiple of a nice
/// step (as [`nice_ticks`] would use) at or above `max_n`, so the top is a labelled tick.
/// `None` when `max_n` is not a positive finite number.
pub fn nice_ceiling(max_n: f64) -> Option<f64> {
    let mut top = max_n;
    // Rounding up can change the step the axis would use (153 → 160 wants steps of 50):
    // round again until the top is a multiple of its own axis's step.
    for _ in 0..4 {
        let step = nice_step(0.0, top)?;
        let next = (top / step - 1e-9).ceil() * step;
        if nice_step(0.0, next) == Some(step) {
            return Some(next);
        }
        top = next;
    }
    Some(top)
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

/// A number without trailing zeros: 12 → "12", 12.5 → "12.5".
fn trim_number(v: f64) -> String {
    let s = format!("{v:.2}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The estimated width of `text` set in a sans-serif face at `font_px` (bold a little
/// wider): an average advance of 0.56 em (0.62 em bold), generous for the digits and
/// lower-case letters these labels are mostly made of, so an estimate that fits, fits.
pub fn text_width(text: &str, font_px: f64, bold: bool) -> f64 {
    let em = if bold { 0.62 } else { 0.56 };
    text.chars().count() as f64 * em * font_px
}

/// `text` broken at spaces into lines of at most `max_px` (by [`text_width`]), at most
/// `max_lines` of them; a word longer than a line is cut, and what does not fit ends in "…".
fn wrap(text: &str, font_px: f64, bold: bool, max_px: f64, max_lines: usize) -> Vec<String> {
    let per_line = ((max_px / text_width("x", font_px, bold)).floor() as usize).max(4);
    let mut lines: Vec<String> = Vec::new();
    let mut current = String::new();
    for word in text.split_whitespace() {
        let mut word: String = word.to_string();
        loop {
            let sep = usize::from(!current.is_empty());
            if current.chars().count() + sep + word.chars().count() <= per_line {
                if sep == 1 {
                    current.push(' ');
                }
                current.push_str(&word);
                break;
            }
            if !current.is_empty() {
                lines.push(std::mem::take(&mut current));
                continue;
            }
            // A word longer than a line: cut it.
            let head: String = word.chars().take(per_line).collect();
            word = word.chars().skip(per_line).collect();
            lines.push(head);
            if word.is_empty() {
                break;
            }
        }
    }
    if !current.is_empty() {
        lines.push(current);
    }
    if lines.len() > max_lines {
        lines.truncate(max_lines);
        let last = lines.last_mut().expect("max_lines is at least 1");
        let keep = per_line.saturating_sub(1);
        if last.chars().count() > keep {
            *last = last.chars().take(keep).collect();
        }
        last.push('…');
    }
    lines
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
/// The weight line and the strike marks: dark grey, a dash no series uses.
const MARK_COLOUR: &str = "#444444";
const WEIGHT_DASH: &str = "10 3 2 3 2 3";
/// The document's width, in its own units (the `viewBox`).
pub const WIDTH: f64 = 520.0;
/// Tick labels, legend and notes; the title is [`TITLE_PX`], the subtitle [`SUBTITLE_PX`].
pub const FONT_PX: f64 = 16.0;
pub const TITLE_PX: f64 = 18.0;
pub const SUBTITLE_PX: f64 = 16.0;
/// Left and right margins of text.
const MARGIN: f64 = 10.0;
const PLOT_LEFT: f64 = 70.0;
const PLOT_RIGHT: f64 = 504.0;
const PLOT_HEIGHT: f64 = 250.0;
const ROW_H: f64 = 22.0;
const MAX_TITLE_LINES: usize = 3;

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
    marks: Marks,
    lines: Vec<Line>,
    band: Option<Band>,
    notes: Vec<String>,
}

/// Where things go, from the top of the document down.
struct Layout {
    title: Vec<String>,
    subtitle: Vec<String>,
    plot_top: f64,
    plot_bottom: f64,
    legend_top: f64,
    notes: Vec<String>,
    height: f64,
}

impl Figure {
    fn new(title: &str, marks: Marks) -> Self {
        Figure {
            title: title.to_string(),
            marks,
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

    fn weight(&self) -> Option<(f64, &str)> {
        self.marks
            .weight
            .as_ref()
            .filter(|(n, _)| n.is_finite())
            .map(|(n, l)| (*n, l.as_str()))
    }

    fn layout(&self, notes: Vec<String>) -> Layout {
        let text_px = WIDTH - 2.0 * MARGIN;
        let title = wrap(&self.title, TITLE_PX, true, text_px, MAX_TITLE_LINES);
        let subtitle = self
            .marks
            .subtitle
            .as_deref()
            .map(|s| wrap(s, SUBTITLE_PX, false, text_px, 2))
            .unwrap_or_default();
        let mut y = 8.0 + TITLE_PX * 1.25 * title.len() as f64 + SUBTITLE_PX * 1.3 * subtitle.len() as f64;
        // A strip above the frame for the strike labels.
        y += 12.0 + FONT_PX * 1.3;
        let plot_top = y;
        let plot_bottom = plot_top + PLOT_HEIGHT;
        let legend_top = plot_bottom + 50.0;
        let rows = self.band.iter().count() + self.lines.len() + usize::from(self.weight().is_some());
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

    fn render(&self) -> String {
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
        let mut y = 8.0;
        for line in &l.title {
            y += TITLE_PX * 1.25;
            let _ = writeln!(svg, r#"<text x="{}" y="{y:.1}">{}</text>"#, WIDTH / 2.0, escape_xml(line));
        }
        svg.push_str("</g>\n");
        if !l.subtitle.is_empty() {
            let _ = writeln!(
                svg,
                r##"<g class="subtitle" text-anchor="middle" font-size="{SUBTITLE_PX}" fill="#333333">"##
            );
            for line in &l.subtitle {
                y += SUBTITLE_PX * 1.3;
                let _ = writeln!(svg, r#"<text x="{}" y="{y:.1}">{}</text>"#, WIDTH / 2.0, escape_xml(line));
            }
            svg.push_str("</g>\n");
        }
        let (top, bottom) = (l.plot_top, l.plot_bottom);
        let y_of = |v: f64| bottom - (v - lo) / (hi - lo) * (bottom - top);
        let x_of = |p: f64| PLOT_LEFT + p.clamp(0.0, 100.0) / 100.0 * (PLOT_RIGHT - PLOT_LEFT);
        self.render_axes(&mut svg, &l, lo, hi, &y_of, &x_of);
        let _ = writeln!(
            svg,
            r#"<clipPath id="plot-area"><rect x="{PLOT_LEFT}" y="{top:.1}" width="{}" height="{PLOT_HEIGHT}"/></clipPath>"#,
            PLOT_RIGHT - PLOT_LEFT
        );
        self.render_marks(&mut svg, &l, lo, hi, &y_of, &x_of);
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
    fn y_range(&self) -> (f64, f64) {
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

    fn render_axes(
        &self,
        svg: &mut String,
        l: &Layout,
        lo: f64,
        hi: f64,
        y_of: &dyn Fn(f64) -> f64,
        x_of: &dyn Fn(f64) -> f64,
    ) {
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
    fn render_marks(
        &self,
        svg: &mut String,
        l: &Layout,
        lo: f64,
        hi: f64,
        y_of: &dyn Fn(f64) -> f64,
        x_of: &dyn Fn(f64) -> f64,
    ) {
        let (top, bottom) = (l.plot_top, l.plot_bottom);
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
        if let Some((n, _)) = self.weight().filter(|(n, _)| self.has_data() && *n >= lo && *n <= hi) {
            let y = y_of(n);
            let _ = writeln!(
                svg,
                r#"<line class="weight-line" x1="{PLOT_LEFT}" y1="{y:.2}" x2="{PLOT_RIGHT}" y2="{y:.2}" stroke="{MARK_COLOUR}" stroke-width="2" stroke-dasharray="{WEIGHT_DASH}"><title>Weight of the load: {n:.1} N</title></line>"#
            );
        }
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
                        r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="2.5"{dash_attr}><title>{}</title></polyline>"#,
                        pts.join(" "),
                        escape_xml(&line.label)
                    );
                }
            }
        }
    }

    fn render_legend(&self, svg: &mut String, l: &Layout) {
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
            let dash_attr = if dash.is_empty() {
                String::new()
            } else {
                format!(r#" stroke-dasharray="{dash}""#)
            };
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
            let _ = writeln!(svg, r#"<text x="{x}" y="{y:.1}">{}</text>"#, escape_xml(note));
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
        let svg = profile_plot_svg(&x, &y, None, "Profile", &Marks::default());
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
        let doc_texts = |r: &TrialResult| texts(&parse(&trial_plot_svg(r, TrialPlot::Back, "t", &Marks::default())));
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

    fn profile() -> (Vec<f64>, Vec<f64>) {
        let x: Vec<f64> = (0..=100).map(f64::from).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|p| 117.7 + 25.0 * (4.0 * std::f64::consts::PI * p / 100.0).sin())
            .collect();
        (x, y)
    }

    /// Every `<text>` with its font size (its own, else its group's, else the document's).
    fn sized_texts(doc: &roxmltree::Document<'_>) -> Vec<(String, f64, bool)> {
        doc.descendants()
            .filter(|n| n.has_tag_name("text"))
            .map(|n| {
                let attr = |name: &str| n.ancestors().find_map(|a| a.attribute(name));
                let size = attr("font-size").and_then(|v| v.parse().ok()).expect("a font size");
                let bold = attr("font-weight") == Some("bold");
                (n.text().unwrap_or("").to_string(), size, bold)
            })
            .collect()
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
        let width: f64 = doc.root_element().attribute("viewBox").expect("viewBox").split(' ').nth(2).expect("w").parse().expect("n");
        let title_lines = group_texts(&doc, "title");
        assert!(title_lines.len() >= 2, "{title_lines:?}");
        assert_eq!(title_lines.join(" "), title, "the whole title, wrapped");
        for (text, size, bold) in sized_texts(&doc) {
            let w = text_width(&text, size, bold);
            assert!(w <= width - 2.0 * MARGIN + 0.5, "“{text}” is {w:.0} wide of {width}");
            // 390 px phone: about 360 px of image.
            assert!(size * 360.0 / width >= 11.0, "“{text}” is {size} units: {:.1} px on a phone", size * 360.0 / width);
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
        assert!(doc.descendants().any(|n| n.attribute("class") == Some("weight-line")));
        assert!(doc.descendants().any(|n| n.attribute("class") == Some("hind-strike-line")));
        // The ground reaction forces have no load's weight to show.
        let grf = trial_plot_svg(&r, TrialPlot::Grf, "t", &Marks::default());
        assert!(!grf.contains("weight-line"));
    }

    #[test]
    fn y_max_fixes_the_axis_from_zero_and_says_when_the_force_goes_above() {
        let (x, y) = profile();
        let at = |top: f64| {
            let marks = Marks { y_max_n: Some(top), ..Marks::default() };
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

    #[test]
    fn a_common_axis_top_is_a_labelled_tick() {
        for v in [1.0, 9.0, 135.0, 153.0, 160.0, 441.3, 999.0, 5400.0] {
            let top = nice_ceiling(v).expect("a top");
            assert!(top >= v, "{v} → {top}");
            assert!(top <= 2.0 * v, "{v} → {top}");
            let ticks = nice_ticks(0.0, top);
            assert_eq!(ticks.last().copied(), Some(top), "{v} → {top}: {ticks:?}");
        }
        assert_eq!(nice_ceiling(0.0), None);
        assert_eq!(nice_ceiling(f64::NAN), None);
    }

    #[test]
    fn wrapping_breaks_at_spaces_and_cuts_only_overlong_words() {
        assert_eq!(wrap("one two three", 10.0, false, 5.6 * 8.0, 3), ["one two", "three"]);
        assert_eq!(wrap("abcdefghij", 10.0, false, 5.6 * 4.0, 3), ["abcd", "efgh", "ij"]);
        assert_eq!(wrap("a b c d e f", 10.0, false, 5.6 * 4.0, 2), ["a b", "c d…"]);
    }
}
