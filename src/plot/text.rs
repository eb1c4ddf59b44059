//! Text in the document: XML escaping of everything that reaches it ([`escape_xml`]), an
//! estimate of a text's width ([`text_width`]), wrapping to the width, lines centred on
//! the page, and numbers without trailing zeros.

use std::fmt::Write as _;

use super::WIDTH;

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

/// `lines` centred on the page, a `<text>` each, each `step` below the one before (the
/// first `step` below `y`); the last one's `y`.
pub(super) fn centred_lines(svg: &mut String, lines: &[String], mut y: f64, step: f64) -> f64 {
    for line in lines {
        y += step;
        // `write!` into a String cannot fail.
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="{y:.1}">{}</text>"#,
            WIDTH / 2.0,
            escape_xml(line)
        );
    }
    y
}

/// A number without trailing zeros: 12 → "12", 12.5 → "12.5".
pub(super) fn trim_number(v: f64) -> String {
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
pub(super) fn wrap(
    text: &str,
    font_px: f64,
    bold: bool,
    max_px: f64,
    max_lines: usize,
) -> Vec<String> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_breaks_at_spaces_and_cuts_only_overlong_words() {
        assert_eq!(
            wrap("one two three", 10.0, false, 5.6 * 8.0, 3),
            ["one two", "three"]
        );
        assert_eq!(
            wrap("abcdefghij", 10.0, false, 5.6 * 4.0, 3),
            ["abcd", "efgh", "ij"]
        );
        assert_eq!(
            wrap("a b c d e f", 10.0, false, 5.6 * 4.0, 2),
            ["a b", "c d…"]
        );
    }
}
