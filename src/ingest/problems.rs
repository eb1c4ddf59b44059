//! Collecting the problems of one upload: at most [`MAX_PROBLEMS`] are kept, so a file that
//! is wrong everywhere yields a short, readable answer; and locating a sample (a CSV line, or
//! a JSON array index) in those problems.

use crate::problem::{InvalidInput, Problem};

/// How many problems one rejection lists before it says "… and N more".
pub const MAX_PROBLEMS: usize = 20;

/// Quoted bad text is cut to this many characters (an upload may put a whole paragraph, or
/// binary junk, in one cell).
const QUOTE_CHARS: usize = 40;

/// The problems found so far.
#[derive(Debug, Default)]
pub(crate) struct Problems {
    kept: Vec<Problem>,
    dropped: usize,
    /// A scan stopped early because the list was full: more problems may exist.
    stopped: bool,
}

impl Problems {
    pub(crate) fn push(&mut self, problem: Problem) {
        if self.kept.len() < MAX_PROBLEMS {
            self.kept.push(problem);
        } else {
            self.dropped += 1;
        }
    }

    pub(crate) fn field(&mut self, field: &str, message: impl Into<String>) {
        self.push(Problem {
            field: Some(field.to_string()),
            column: None,
            line: None,
            message: message.into(),
        });
    }

    pub(crate) fn column(&mut self, column: &str, line: Option<u64>, message: impl Into<String>) {
        self.push(Problem {
            field: None,
            column: Some(column.to_string()),
            line,
            message: message.into(),
        });
    }

    pub(crate) fn line(&mut self, line: Option<u64>, message: impl Into<String>) {
        self.push(Problem {
            field: None,
            column: None,
            line,
            message: message.into(),
        });
    }

    pub(crate) fn general(&mut self, message: impl Into<String>) {
        self.line(None, message);
    }

    /// True once the list is full, and then noted: a caller scanning cells stops early,
    /// and the rejection says that more problems may follow.
    pub(crate) fn stop_scanning(&mut self) -> bool {
        let full = self.kept.len() >= MAX_PROBLEMS;
        self.stopped |= full;
        full
    }

    /// Problems found so far, counting those past the limit.
    pub(crate) fn len(&self) -> usize {
        self.kept.len() + self.dropped
    }

    /// `Err` with every problem found (plus a closing "… and N more"), or `Ok(value)`.
    pub(crate) fn finish<T>(self, value: T) -> Result<T, InvalidInput> {
        if self.kept.is_empty() {
            return Ok(value);
        }
        Err(self.into_error())
    }

    pub(crate) fn into_error(mut self) -> InvalidInput {
        if self.dropped > 0 {
            self.kept.push(Problem {
                field: None,
                column: None,
                line: None,
                message: format!(
                    "… and {} more problems not listed (only the first {MAX_PROBLEMS} are)",
                    self.dropped
                ),
            });
        } else if self.stopped {
            self.kept.push(Problem {
                field: None,
                column: None,
                line: None,
                message: format!(
                    "… checking stopped after {MAX_PROBLEMS} problems: fix these and upload again"
                ),
            });
        }
        InvalidInput {
            problems: self.kept,
        }
    }
}

/// Where the samples of an upload came from, to name a sample in a message.
#[derive(Debug, Clone)]
pub(crate) enum Rows {
    /// CSV: the 1-based file line of each sample (header = line 1). Quoted fields may
    /// span lines, so this is a table, not `index + 2`.
    Csv { lines: Vec<u64> },
    /// JSON: samples are array indices (0-based); problems carry no line, the message
    /// names the index.
    Json,
}

impl Rows {
    /// The `line` of a [`Problem`] about sample `i`.
    pub(crate) fn line(&self, i: usize) -> Option<u64> {
        match self {
            Rows::Csv { lines } => lines.get(i).copied(),
            Rows::Json => None,
        }
    }

    /// A message prefix locating sample `i` where `line` cannot (JSON): `"index 17: "`.
    pub(crate) fn prefix(&self, i: usize) -> String {
        match self {
            Rows::Csv { .. } => String::new(),
            Rows::Json => format!("index {i}: "),
        }
    }

    /// "lines 12–14" / "indices 12–14" (or the singular) for samples `first..=last`.
    pub(crate) fn span(&self, first: usize, last: usize) -> String {
        match self {
            Rows::Csv { lines } => {
                let a = lines.get(first).copied().unwrap_or(0);
                let b = lines.get(last).copied().unwrap_or(a);
                if a == b {
                    format!("line {a}")
                } else {
                    format!("lines {a}–{b}")
                }
            }
            Rows::Json if first == last => format!("index {first}"),
            Rows::Json => format!("indices {first}–{last}"),
        }
    }

    /// The header's line, for problems with the column set (CSV: 1; JSON: none).
    pub(crate) fn header_line(&self) -> Option<u64> {
        match self {
            Rows::Csv { .. } => Some(1),
            Rows::Json => None,
        }
    }
}

/// `text` for quoting in a message: at most 40 characters, control characters escaped.
pub(crate) fn quote(text: &str) -> String {
    let mut out = String::with_capacity(QUOTE_CHARS + 8);
    out.push('"');
    for (n, c) in text.chars().enumerate() {
        if n == QUOTE_CHARS {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_quote_is_cut_to_forty_characters() {
        let q = quote(&"x".repeat(100));
        assert_eq!(q.chars().filter(|&c| c == 'x').count(), 40);
        assert!(q.ends_with("…\""));
    }

    #[test]
    fn problems_past_the_limit_are_counted_not_listed() {
        let mut p = Problems::default();
        for i in 0..25 {
            p.line(Some(i), "bad");
        }
        let err = p.into_error();
        assert_eq!(err.problems.len(), MAX_PROBLEMS + 1);
        assert!(err.problems[MAX_PROBLEMS].message.contains("5 more"));
    }
}
