//! An export's text: its lines, its cells and its numbers.

use super::problem;
use crate::problem::InvalidInput;

/// One line split on `delimiter`, each cell trimmed of spaces and quotes.
pub(super) fn cells(line: &str, delimiter: char) -> Vec<String> {
    split(line, delimiter).map(str::to_string).collect()
}

/// The cells of a line, trimmed of spaces and quotes, without copying them.
pub(super) fn split(line: &str, delimiter: char) -> impl Iterator<Item = &str> {
    line.split(delimiter).map(trim_cell)
}

/// A cell without the spaces and quotes around it. Most cells have none, and are returned
/// after looking at their two ends.
pub(super) fn trim_cell(cell: &str) -> &str {
    let b = cell.as_bytes();
    let plain = |c: u8| c != b'"' && !c.is_ascii_whitespace();
    match (b.first(), b.last()) {
        (Some(&f), Some(&l)) if plain(f) && plain(l) => cell,
        _ => cell.trim().trim_matches('"').trim(),
    }
}

/// A number as the apps write it; `decimal_comma` when the values are separated by
/// semicolons or tabs, which phyphox offers with a comma for the decimal point.
pub(super) fn number(cell: &str, decimal_comma: bool) -> Option<f64> {
    let v = if decimal_comma && cell.contains(',') {
        cell.replace(',', ".").parse::<f64>()
    } else {
        cell.parse::<f64>()
    };
    v.ok().filter(|x| x.is_finite())
}

/// The offset just after the `lines`-th line end of `bytes`, or its length if it has fewer.
pub(super) fn line_end(bytes: &[u8], lines: usize) -> usize {
    bytes
        .iter()
        .enumerate()
        .filter(|(_, &b)| b == b'\n')
        .nth(lines.saturating_sub(1))
        .map_or(bytes.len(), |(i, _)| i + 1)
}

/// `bytes` as text, or the problem that they are not UTF-8, naming the offset in the file
/// (`bytes` start at offset `at`).
pub(super) fn utf8(bytes: &[u8], at: usize) -> Result<&str, InvalidInput> {
    std::str::from_utf8(bytes).map_err(|e| {
        problem(
            None,
            None,
            format!(
                "the file is not UTF-8 text (the bytes from offset {} are not UTF-8): upload the app's CSV or zip export",
                at + e.valid_up_to()
            ),
        )
    })
}
