//! CSV uploads: byte-level checks (size, text encoding, binary data), separator detection,
//! and reading the cells of the recognised columns into numbers, every problem named by
//! column and 1-based file line (header = line 1).
//!
//! Only the columns [`Layout`] needs are parsed: an ignored column (a comment, an event
//! label) may hold any text. Cells are parsed straight from the reused `ByteRecord`
//! without allocating.

use std::collections::BTreeMap;

use csv::{ByteRecord, ReaderBuilder};

use super::columns::{self, Layout};
use super::metadata;
use super::problems::{quote, Problems, Rows};
use super::{
    IngestError, IngestOptions, Trial, MAX_COLUMNS, MAX_LINE_BYTES, MAX_ROWS, MAX_UPLOAD_BYTES,
};

/// Parse a CSV upload. `fields` holds the query parameters or form fields
/// (name → raw string value), validated here too.
pub fn parse(
    bytes: &[u8],
    fields: &BTreeMap<String, String>,
    options: &IngestOptions,
) -> Result<Trial, IngestError> {
    let mut problems = Problems::default();
    let metadata = metadata::parse(fields, &mut problems);
    let text = match check_bytes(bytes) {
        Ok(text) => text,
        Err(message) => {
            problems.general(message);
            return Err(problems.into_error());
        }
    };
    let before = problems.len();
    let Some((layout, data, rows)) = read_table(text, &mut problems) else {
        return Err(problems.into_error());
    };
    if problems.len() > before || !layout.is_complete() {
        return Err(problems.into_error());
    }
    let trial = columns::assemble(&layout, data, &rows, metadata, options, &mut problems);
    match trial {
        Some(t) => problems.finish(t),
        None => Err(problems.into_error()),
    }
}

/// The upload as text without a byte-order mark, or the reason it is not a CSV file.
fn check_bytes(bytes: &[u8]) -> Result<&[u8], String> {
    if bytes.len() > MAX_UPLOAD_BYTES {
        return Err(format!(
            "file too large: {} bytes, at most {MAX_UPLOAD_BYTES} ({} MiB); split the recording into trials",
            bytes.len(),
            MAX_UPLOAD_BYTES >> 20
        ));
    }
    if bytes.starts_with(&[0xFF, 0xFE]) || bytes.starts_with(&[0xFE, 0xFF]) {
        return Err("not a CSV file: UTF-16 text (byte-order mark at byte offset 0); export the spreadsheet as \"CSV UTF-8\"".into());
    }
    let text = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let bom = bytes.len() - text.len();
    if let Err(e) = std::str::from_utf8(text) {
        return Err(format!(
            "not a CSV file: the bytes at byte offset {} are not UTF-8 text; export the spreadsheet as \"CSV UTF-8\"",
            e.valid_up_to() + bom
        ));
    }
    let control = |b: u8| (b < 0x20 && !matches!(b, b'\t' | b'\n' | b'\r')) || b == 0x7F;
    // Chunked so the scan vectorises; the position is looked for only when needed.
    let any_control = text
        .chunks(64)
        .any(|c| c.iter().fold(false, |acc, &b| acc | control(b)));
    if let Some(at) = any_control
        .then(|| text.iter().position(|&b| control(b)))
        .flatten()
    {
        return Err(format!(
            "not a CSV file: control byte 0x{:02X} at byte offset {} (binary data?)",
            text[at],
            at + bom
        ));
    }
    match text.iter().find(|b| !b.is_ascii_whitespace()) {
        None => Err(
            "empty file: expected a header row naming the columns, then one row per sample".into(),
        ),
        Some(b'{') | Some(b'[') => Err(
            "not a CSV file: this looks like JSON; send it as a JSON upload (application/json)"
                .into(),
        ),
        Some(_) => Ok(text),
    }
}

/// Lines starting with `#` before the header are comments (e.g. the note that a trial is
/// synthetic, or an export's provenance): the number skipped and the text after them.
fn strip_leading_comments(text: &[u8]) -> (u64, &[u8]) {
    let mut rest = text;
    let mut skipped = 0;
    while rest.first() == Some(&b'#') {
        match rest.iter().position(|&b| b == b'\n') {
            Some(end) => rest = &rest[end + 1..],
            None => rest = &rest[rest.len()..],
        }
        skipped += 1;
    }
    (skipped, rest)
}

/// The separator the header uses: the most frequent of `,` `;` tab outside quotes (comma
/// on a tie, and when there is none: a one-column file).
fn detect_separator(text: &[u8]) -> u8 {
    let header = text.split(|&b| b == b'\n').next().unwrap_or(text);
    let mut counts = [0usize; 3];
    let mut quoted = false;
    for &b in header {
        match b {
            b'"' => quoted = !quoted,
            b',' if !quoted => counts[0] += 1,
            b';' if !quoted => counts[1] += 1,
            b'\t' if !quoted => counts[2] += 1,
            _ => {}
        }
    }
    let seps = [b',', b';', b'\t'];
    let mut best = 0;
    for k in 1..3 {
        if counts[k] > counts[best] {
            best = k;
        }
    }
    seps[best]
}

/// One parsed cell.
enum Cell {
    Empty,
    Value(f64),
    NotNumber,
    NotFinite,
}

fn parse_cell(field: &[u8]) -> Cell {
    let field = field.trim_ascii();
    if field.is_empty() {
        return Cell::Empty;
    }
    if let Some(v) = simple_decimal(field) {
        return Cell::Value(v);
    }
    let Ok(s) = std::str::from_utf8(field) else {
        return Cell::NotNumber;
    };
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Cell::Value(v),
        Ok(_) => Cell::NotFinite,
        Err(_) => Cell::NotNumber,
    }
}

/// Exact powers of ten (all representable in f64).
const POW10: [f64; 16] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
];

/// The fast path for the common cell, `[+-]digits[.digits]` with at most 15 digits:
/// the digits as an integer m < 10^15 < 2^53 and 10^k are both exact in f64, so m / 10^k
/// is one correctly rounded division, the same value `str::parse` gives (Clinger's fast
/// path). Anything else (exponents, more digits) returns `None` for the full parser.
fn simple_decimal(s: &[u8]) -> Option<f64> {
    let (negative, digits) = match s.first()? {
        b'-' => (true, &s[1..]),
        b'+' => (false, &s[1..]),
        _ => (false, s),
    };
    let mut mantissa: u64 = 0;
    let mut count = 0usize;
    let mut fraction = 0usize;
    let mut dot = false;
    for &b in digits {
        match b {
            // More than 15 digits leave the fast path before the mantissa can overflow.
            b'0'..=b'9' if count == 15 => return None,
            b'0'..=b'9' => {
                mantissa = mantissa * 10 + u64::from(b - b'0');
                count += 1;
                fraction += usize::from(dot);
            }
            b'.' if !dot => dot = true,
            _ => return None,
        }
    }
    if count == 0 || count > 15 {
        return None;
    }
    let v = mantissa as f64 / POW10[fraction];
    Some(if negative { -v } else { v })
}

fn text_of(field: &[u8]) -> &str {
    std::str::from_utf8(field).unwrap_or("(not UTF-8)")
}

/// Header and rows: the layout, one value vector per column (empty for unneeded ones) and
/// the file line of each sample. `None` when the header itself is unusable.
fn read_table(text: &[u8], problems: &mut Problems) -> Option<(Layout, Vec<Vec<f64>>, Rows)> {
    let (skipped, text) = strip_leading_comments(text);
    let header_line = Some(skipped + 1);
    let sep = detect_separator(text);
    let mut reader = ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .delimiter(sep)
        .from_reader(text);
    let mut record = ByteRecord::new();
    read_header(&mut reader, &mut record, header_line, problems)?;
    let layout = Layout::new(record.iter().map(text_of), header_line, problems);
    let expected_rows = text.iter().filter(|&&b| b == b'\n').count().min(MAX_ROWS);
    let mut table = Table {
        layout: &layout,
        sep,
        needed: (0..layout.width()).map(|i| layout.needs(i)).collect(),
        data: (0..layout.width())
            .map(|i| {
                if layout.needs(i) {
                    Vec::with_capacity(expected_rows)
                } else {
                    Vec::new()
                }
            })
            .collect(),
        lines: Vec::with_capacity(expected_rows),
    };
    table.read_rows(&mut reader, &mut record, skipped, problems);
    let Table { data, lines, .. } = table;
    Some((layout, data, Rows::Csv { lines }))
}

/// The header row into `record`, refused (`None`, the reason in `problems`) when the file
/// is empty or not CSV, or the row is too long, too wide, or all numbers.
fn read_header(
    reader: &mut csv::Reader<&[u8]>,
    record: &mut ByteRecord,
    header_line: Option<u64>,
    problems: &mut Problems,
) -> Option<()> {
    match reader.read_byte_record(record) {
        Ok(true) => {}
        Ok(false) => {
            problems.general(
                "empty file: expected a header row naming the columns, then one row per sample",
            );
            return None;
        }
        Err(e) => {
            problems.line(header_line, format!("not a CSV file: {e}"));
            return None;
        }
    }
    if record.as_slice().len() > MAX_LINE_BYTES {
        problems.line(
            header_line,
            format!("the header is longer than {MAX_LINE_BYTES} bytes: not a CSV of trial columns"),
        );
        return None;
    }
    if record.len() > MAX_COLUMNS {
        problems.line(
            header_line,
            format!(
                "{} columns, at most {MAX_COLUMNS}: leave out the columns the trial does not need",
                record.len()
            ),
        );
        return None;
    }
    if record
        .iter()
        .all(|f| matches!(parse_cell(f), Cell::Value(_)))
    {
        problems.line(
            header_line,
            "the first line holds numbers: it must be a header naming the columns (e.g. `time_s,fore_grf_z_n,…`)",
        );
        return None;
    }
    Some(())
}

/// The rows read so far: a value vector per column of `layout` (empty for unneeded ones)
/// and the file line of each row.
struct Table<'l> {
    layout: &'l Layout,
    sep: u8,
    needed: Vec<bool>,
    data: Vec<Vec<f64>>,
    lines: Vec<u64>,
}

impl Table<'_> {
    /// The data rows after the header (`skipped` comment lines before it), until the end,
    /// a row that ends the scan, or enough problems.
    fn read_rows(
        &mut self,
        reader: &mut csv::Reader<&[u8]>,
        record: &mut ByteRecord,
        skipped: u64,
        problems: &mut Problems,
    ) {
        let mut blank_line: Option<u64> = None;
        let mut reported_blank = false;
        loop {
            match reader.read_byte_record(record) {
                Ok(true) => {}
                Ok(false) => break,
                Err(e) => {
                    problems.general(format!("not a CSV file: {e}"));
                    break;
                }
            }
            let line = record.position().map(|p| p.line()).unwrap_or(0) + skipped;
            if record.as_slice().len() > MAX_LINE_BYTES {
                problems.line(
                    Some(line),
                    format!("line longer than {MAX_LINE_BYTES} bytes: not a row of trial samples"),
                );
                break;
            }
            // The fields' bytes without separators: all blank means an empty row.
            if record.as_slice().iter().all(u8::is_ascii_whitespace) {
                blank_line.get_or_insert(line);
                continue;
            }
            if let (Some(blank), false) = (blank_line, reported_blank) {
                problems.line(
                    Some(blank),
                    "empty row inside the data: remove it (only trailing empty rows are skipped)",
                );
                reported_blank = true;
            }
            if self.lines.len() == MAX_ROWS {
                problems.line(
                    Some(line),
                    format!("more than {MAX_ROWS} samples: split the recording into trials"),
                );
                break;
            }
            self.push_row(record, line, problems);
            if problems.stop_scanning() {
                break;
            }
        }
    }

    /// One row's needed cells (`NaN` where empty or wrong, the problem said), or the problem
    /// that it has another number of fields than the header.
    fn push_row(&mut self, record: &ByteRecord, line: u64, problems: &mut Problems) {
        let (layout, sep) = (self.layout, self.sep);
        if record.len() != layout.width() {
            problems.line(Some(line), field_count_message(record, layout.width(), sep));
        } else {
            for (i, field) in record.iter().enumerate() {
                if !self.needed[i] {
                    continue;
                }
                let value = match parse_cell(field) {
                    Cell::Empty => f64::NAN,
                    Cell::Value(v) => v,
                    Cell::NotNumber => {
                        problems.column(
                            layout.name(i),
                            Some(line),
                            not_a_number(text_of(field), sep),
                        );
                        f64::NAN
                    }
                    Cell::NotFinite => {
                        problems.column(
                            layout.name(i),
                            Some(line),
                            format!("{} is not a finite number", quote(text_of(field).trim())),
                        );
                        f64::NAN
                    }
                };
                self.data[i].push(value);
            }
        }
        self.lines.push(line);
    }
}

fn not_a_number(text: &str, sep: u8) -> String {
    let t = text.trim();
    let hint = if sep != b',' && t.contains(',') && t.replacen(',', ".", 1).parse::<f64>().is_ok() {
        ": a decimal comma? use a decimal point (`1.5`, not `1,5`)"
    } else {
        ""
    };
    format!("{} is not a number{hint}", quote(t))
}

fn field_count_message(record: &ByteRecord, width: usize, sep: u8) -> String {
    let n = record.len();
    let mut message = format!("{n} fields, but the header has {width}");
    if n > width && sep == b',' {
        message.push_str(
            ": a decimal comma (`1,5`) splits a number in two in a comma-separated file; use a decimal point, or export with `;` as the separator",
        );
    } else if n < width {
        message.push_str(": fill every field (an empty field between separators is fine)");
    }
    message
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_semicolon_header_selects_the_semicolon_separator() {
        assert_eq!(detect_separator(b"time_s;grf_y_n;grf_z_n\n0,1;2;3"), b';');
        assert_eq!(detect_separator(b"time_s\tgrf_y_n\n"), b'\t');
        assert_eq!(detect_separator(b"time_s,grf_y_n;x\n"), b',');
        assert_eq!(detect_separator(b"time_s\n"), b',');
    }

    #[test]
    fn cells_parse_with_surrounding_spaces_and_reject_infinity() {
        assert!(matches!(parse_cell(b" 1.5 "), Cell::Value(v) if v == 1.5));
        assert!(matches!(parse_cell(b""), Cell::Empty));
        assert!(matches!(parse_cell(b"inf"), Cell::NotFinite));
        assert!(matches!(parse_cell(b"1e999"), Cell::NotFinite));
        assert!(matches!(parse_cell(b"1,5"), Cell::NotNumber));
    }

    #[test]
    fn the_fast_decimal_path_declines_what_it_cannot_do_exactly() {
        assert_eq!(simple_decimal(b"-12.5"), Some(-12.5));
        assert_eq!(simple_decimal(b"1.5e3"), None);
        assert_eq!(simple_decimal(b"1234567890123456"), None);
        assert_eq!(simple_decimal(b"."), None);
        assert_eq!(simple_decimal(b"1.2.3"), None);
        assert_eq!(simple_decimal(b"-"), None);
    }

    proptest::proptest! {
        #[test]
        fn the_fast_decimal_path_agrees_with_the_standard_parser(
            s in "[+-]?[0-9]{0,9}(\\.[0-9]{0,8})?"
        ) {
            if let Some(v) = simple_decimal(s.as_bytes()) {
                let std: f64 = s.parse().expect("the fast path accepted it, so it is a decimal");
                proptest::prop_assert_eq!(v.to_bits(), std.to_bits(), "{}", s);
            }
        }
    }
}
