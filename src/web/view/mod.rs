//! What the templates see: one struct per page (askama checks each against its template at
//! compile time), the page chrome (signed-in user, CSRF token), form fields with their
//! errors, and number formatting. Values are plain text here; askama escapes them.

use crate::domain::Status;
use std::collections::BTreeMap;

mod pages;
pub use pages::*;

use axum::Extension;

use crate::auth::Principal;
use crate::problem::Problem;

/// What every page shows around its content.
#[derive(Debug, Clone, Default)]
pub struct Chrome {
    /// The signed-in user's name; the header shows "Sign out" only when there is one.
    pub user: Option<String>,
    /// The session's CSRF token for POST forms; empty without a session.
    pub csrf: String,
    /// The main navigation entry to mark as current: `horses`, `match` or `breeds`.
    pub nav: &'static str,
    /// The header of a printed page (`@media print`); `None` on pages not made to print.
    pub print: Option<PrintHeader>,
    /// What the page confirms at its top ("The horse is saved."), after a form sent there.
    pub notice: Option<&'static str>,
}

/// What a printed page says at its top: what it is, for which centre, when, and by which
/// model version (the screen does not show it).
#[derive(Debug, Clone, Default)]
pub struct PrintHeader {
    /// "Horse profile: Bella", "Match report for R. K.".
    pub what: String,
    /// The centre's name (`--centre-name`); `None` leaves it out.
    pub centre: Option<String>,
    /// Today, "16 December 2026".
    pub date: String,
    pub model_version: String,
}

impl Chrome {
    pub fn new(principal: &Option<Extension<Principal>>, nav: &'static str) -> Chrome {
        let p = principal.as_ref().map(|Extension(p)| p);
        Chrome {
            user: p.map(|p| p.name.clone()),
            csrf: p.and_then(|p| p.csrf.clone()).unwrap_or_default(),
            nav,
            print: None,
            notice: None,
        }
    }

    /// The chrome of a page made to print: its print header says `what` it is, the
    /// centre's name, today's date (UTC) and the model version.
    pub fn printable(mut self, state: &crate::app::AppState, what: impl Into<String>) -> Chrome {
        let today = time::OffsetDateTime::now_utc().date();
        self.print = Some(PrintHeader {
            what: what.into(),
            centre: state.config.centre_name.clone(),
            date: format!("{} {} {}", today.day(), today.month(), today.year()),
            model_version: crate::model::MODEL_VERSION.to_string(),
        });
        self
    }
}

/// How a form field is drawn.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    Text,
    /// A number (decimal keyboard on tablets); `unit` is shown after the label.
    Number,
    Textarea,
    /// A calendar day, `<input type="date">`: its value is `YYYY-MM-DD`, so a browser's
    /// date picker replaces it; without a picker the browser shows a text box, and what was
    /// typed there is sent (and shown again after an error) as it is.
    Date,
    /// `(value, label)` choices.
    Select(Vec<(String, String)>),
    Checkbox,
}

/// One labelled form input, its value as typed and the error beside it.
#[derive(Debug, Clone)]
pub struct Field {
    pub name: String,
    pub label: String,
    pub kind: Kind,
    pub value: String,
    pub help: String,
    pub required: bool,
    pub error: Option<String>,
}

impl Field {
    pub fn new(name: &str, label: &str, kind: Kind) -> Field {
        Field {
            name: name.to_string(),
            label: label.to_string(),
            kind,
            value: String::new(),
            help: String::new(),
            required: false,
            error: None,
        }
    }

    pub fn help(mut self, help: &str) -> Field {
        self.help = help.to_string();
        self
    }

    pub fn required(mut self) -> Field {
        self.required = true;
        self
    }

    pub fn value(mut self, v: impl Into<String>) -> Field {
        self.value = v.into();
        self
    }

    pub fn is_text(&self) -> bool {
        self.kind == Kind::Text
    }
    pub fn is_number(&self) -> bool {
        self.kind == Kind::Number
    }
    pub fn is_date(&self) -> bool {
        self.kind == Kind::Date
    }
    pub fn is_textarea(&self) -> bool {
        self.kind == Kind::Textarea
    }
    pub fn is_checkbox(&self) -> bool {
        self.kind == Kind::Checkbox
    }
    pub fn is_checked(&self) -> bool {
        !self.value.is_empty()
    }
    pub fn options(&self) -> &[(String, String)] {
        match &self.kind {
            Kind::Select(o) => o,
            _ => &[],
        }
    }
    pub fn is_selected(&self, v: &str) -> bool {
        self.value == v
    }
    /// The ids of the help and error texts that describe the input.
    pub fn described_by(&self) -> String {
        let mut ids = Vec::new();
        if !self.help.is_empty() {
            ids.push(format!("{}-help", self.name));
        }
        if self.error.is_some() {
            ids.push(format!("{}-error", self.name));
        }
        ids.join(" ")
    }
}

/// Fill each field's value from a submitted form.
pub fn fill(fields: &mut [Field], values: &BTreeMap<String, String>) {
    for f in fields.iter_mut() {
        f.value = values.get(&f.name).cloned().unwrap_or_default();
    }
}

/// Put each problem that names a field (and no line or column) beside that field; a
/// problem of the `file` field beside the file input (`file_error`); the rest are returned
/// in words, for a list above the form. `field_of` maps a problem's field to an input name.
pub fn place_problems<'a>(
    fields: impl IntoIterator<Item = &'a mut Field>,
    file_error: Option<&mut Option<String>>,
    problems: &[Problem],
    field_of: impl Fn(&str) -> String,
) -> Vec<String> {
    let mut fields: Vec<&mut Field> = fields.into_iter().collect();
    let mut file_error = file_error;
    let mut rest = Vec::new();
    for p in problems {
        if p.column.is_none() && p.line.is_none() {
            if let Some(name) = p.field.as_deref().map(&field_of) {
                let msg = sentence(&super::words::plain(&on_page(&p.message)));
                if let Some(f) = fields.iter_mut().find(|f| f.name == name) {
                    f.error = Some(match f.error.take() {
                        Some(prev) => format!("{prev} {msg}"),
                        None => msg,
                    });
                    continue;
                }
                if name == "file" {
                    if let Some(slot) = file_error.as_deref_mut() {
                        *slot = Some(match slot.take() {
                            Some(prev) => format!("{prev} {msg}"),
                            None => msg,
                        });
                        continue;
                    }
                }
            }
        }
        rest.push(problem_words(p));
    }
    rest
}

/// A problem's message as a page says it: an unusual value is confirmed with the form's
/// box, not the API's field (docs/plausible-input.md).
fn on_page(message: &str) -> String {
    message.replace(
        crate::domain::plausible::CONFIRM_HINT,
        "if it is right, tick “Yes, this value is right” below and save again",
    )
}

/// A problem in plain words: "Line 12, column “time_s”: …" (the API's message reworded by
/// [`super::words::plain`]).
pub fn problem_words(p: &Problem) -> String {
    let mut place = Vec::new();
    if let Some(l) = p.line {
        place.push(format!("Line {l}"));
    }
    if let Some(c) = &p.column {
        place.push(if place.is_empty() {
            format!("Column “{c}”")
        } else {
            format!("column “{c}”")
        });
    }
    if place.is_empty() {
        if let Some(f) = &p.field {
            place.push(
                sentence(&super::words::field_words(f))
                    .trim_end_matches('.')
                    .to_string(),
            );
        }
    }
    let message = sentence(&super::words::plain(&p.message));
    if place.is_empty() {
        message
    } else {
        format!("{}: {message}", place.join(", "))
    }
}

/// Capitalised, ending with a full stop.
pub fn sentence(s: &str) -> String {
    let s = s.trim();
    let mut out = String::with_capacity(s.len() + 1);
    let mut chars = s.chars();
    if let Some(c) = chars.next() {
        out.extend(c.to_uppercase());
        out.push_str(chars.as_str());
    }
    if !out.ends_with(['.', '!', '?']) {
        out.push('.');
    }
    out
}

/// A number with `digits` decimals; "–" for none or a non-finite value.
pub fn num(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.digits$}"),
        _ => "–".to_string(),
    }
}

/// A number as a form value: the shortest text that reads back the same; empty for none.
pub fn input_num(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite())
        .map(|x| x.to_string())
        .unwrap_or_default()
}

/// A prediction source in words.
pub fn source_words(s: crate::model::prediction::PredictionSource) -> &'static str {
    s.in_words()
}

/// The glossary anchor of a prediction source.
pub fn source_anchor(s: crate::model::prediction::PredictionSource) -> &'static str {
    use crate::model::prediction::PredictionSource::*;
    match s {
        Fitted => "source-fitted",
        MeasuredImu => "source-phone",
        BreedMass => "source-breed-mass",
        BreedTemplate => "source-template",
    }
}

/// The short key of a prediction source (as in the API).
pub fn source_key(s: crate::model::prediction::PredictionSource) -> &'static str {
    s.key()
}

/// A breed model's source in words.
pub fn breed_source_words(s: crate::model::prediction::BreedModelSource) -> &'static str {
    use crate::model::prediction::BreedModelSource::*;
    match s {
        Breed => "the breed's own fitted horses",
        AllHorses => "every fitted horse (this breed has none fitted yet)",
        Thesis => "the thesis's horses (no horse here is fitted yet)",
    }
}

/// A status in words, for people.
pub fn status_words(s: Status) -> &'static str {
    match s {
        Status::Queued => "Waiting",
        Status::Running => "Processing",
        Status::Done => "Done",
        Status::Failed => "Failed",
    }
}

/// A matching criterion in words.
pub fn criterion_words(c: crate::model::matching::Criterion) -> &'static str {
    use crate::model::matching::Criterion::*;
    match c {
        Prediction => "Prediction",
        LoadRatio => "Rider-to-horse mass",
        Breed => "Breed",
        Source => "Where the prediction comes from",
        Soundness => "Soundness",
        HorseHeightM => "Horse height",
        Demo => "Demo horse",
        PeakForceN => "Peak back force",
        RangeN => "Force range",
        DynamicLoadFactor => "Dynamic load factor",
        StrideFrequencyHz => "Stride frequency",
    }
}

// ---------------------------------------------------------------- pages

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_problem_with_line_and_column_reads_as_words() {
        let p = Problem {
            field: None,
            column: Some("time_s".into()),
            line: Some(12),
            message: "`x` is not a number".into(),
        };
        assert_eq!(
            problem_words(&p),
            "Line 12, column “time_s”: “x” is not a number."
        );
    }

    #[test]
    fn field_problems_go_beside_their_field_and_the_rest_to_the_list() {
        let mut fields = [Field::new("mass_kg", "Mass", Kind::Number)];
        let problems = vec![
            Problem {
                field: Some("mass_kg".into()),
                column: None,
                line: None,
                message: "out of range".into(),
            },
            Problem {
                field: Some("other".into()),
                column: None,
                line: None,
                message: "odd".into(),
            },
        ];
        let rest = place_problems(fields.iter_mut(), None, &problems, |f| f.to_string());
        assert_eq!(fields[0].error.as_deref(), Some("Out of range."));
        assert_eq!(rest, vec!["Other: Odd.".to_string()]);
    }

    #[test]
    fn numbers_without_a_value_show_a_dash() {
        assert_eq!(num(None, 1), "–");
        assert_eq!(num(Some(f64::NAN), 1), "–");
        assert_eq!(num(Some(1.26), 1), "1.3");
    }
}
