//! Reading what a form submitted: numbers typed in words-friendly ways, optional text,
//! the CSRF check of a POST, and the API's bounds said in words.

use std::collections::BTreeMap;

use axum::extract::{FromRequest, Request};
use axum::{Extension, Form};

use super::page::{nav_of, principal_of};
use super::view::Chrome;
use super::{MaybePrincipal, WebError};
use crate::auth::{check_csrf, CSRF_FIELD};
use crate::problem::Problem;

/// A page's POSTed form, read and checked: the signed-in caller, the page's chrome (its
/// navigation entry from the path) and the fields, once the session's CSRF token is
/// among them. A missing or wrong token is the 403 page; a body that is no form, a 400
/// page.
pub struct PageForm {
    pub principal: MaybePrincipal,
    pub chrome: Chrome,
    pub values: BTreeMap<String, String>,
}

impl<S: Send + Sync> FromRequest<S> for PageForm {
    type Rejection = WebError;

    async fn from_request(req: Request, state: &S) -> Result<Self, WebError> {
        let principal = principal_of(req.extensions());
        let chrome = Chrome::new(&principal, nav_of(req.uri().path()));
        let Form(values) = Form::<BTreeMap<String, String>>::from_request(req, state)
            .await
            .map_err(|e| {
                WebError::new(
                    e.status(),
                    "The form could not be read. Go back, and send it again.",
                    &chrome,
                )
            })?;
        csrf(
            &principal,
            values.get(CSRF_FIELD).map(String::as_str),
            &chrome,
        )?;
        Ok(PageForm {
            principal,
            chrome,
            values,
        })
    }
}

pub(super) fn csrf(
    principal: &MaybePrincipal,
    submitted: Option<&str>,
    chrome: &Chrome,
) -> Result<(), WebError> {
    check_csrf(principal.as_ref().map(|Extension(p)| p), submitted)
        .map_err(|e| WebError::csrf(e, chrome))
}

/// A typed number's ranges in words, for its help: "From 25 to 1,500 kg, usually 150 to
/// 1,100 kg" (docs/plausible-input.md).
pub(super) fn range_words(row: &crate::domain::Plausible) -> String {
    format!("From {}, {}", row.hard_words(), row.usual_words())
}

/// Whether the form's box "Yes, this value is right" was ticked (docs/plausible-input.md).
pub(super) fn confirmed(values: &BTreeMap<String, String>) -> bool {
    values.contains_key("confirm_unusual")
}

/// The box that confirms an unusual value, unticked, when one of `problems` asks for it
/// (docs/plausible-input.md); it is added to the form shown again.
pub(super) fn confirm_box(problems: &[Problem]) -> Option<super::view::Field> {
    use super::view::{Field, Kind};
    problems
        .iter()
        .any(crate::domain::plausible::asks_confirmation)
        .then(|| {
            Field::new(
                "confirm_unusual",
                "Yes, this value is right",
                Kind::Checkbox,
            )
            .help("Tick it when the unusual value above is what you meant, and save again.")
        })
}

/// A number typed into a form: empty is none; anything else must read as a number.
pub(super) fn form_number(
    values: &BTreeMap<String, String>,
    name: &str,
    problems: &mut Vec<Problem>,
) -> Option<f64> {
    let v = values.get(name).map(|s| s.trim()).unwrap_or("");
    if v.is_empty() {
        return None;
    }
    match v.replace(',', ".").parse::<f64>() {
        Ok(x) if x.is_finite() => Some(x),
        _ => {
            problems.push(Problem {
                field: Some(name.to_string()),
                column: None,
                line: None,
                message: format!("“{v}” is not a number; type digits, e.g. 512 or 1.55"),
            });
            None
        }
    }
}

pub(super) fn text(values: &BTreeMap<String, String>, name: &str) -> Option<String> {
    values
        .get(name)
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
}

/// The form's own problems, with those the API's checks find on the other fields, so
/// that every problem shows at once.
pub(super) fn with_checks(
    mut problems: Vec<Problem>,
    checks: Result<(), crate::problem::InvalidInput>,
) -> Vec<Problem> {
    if let Err(e) = checks {
        for p in e.problems {
            if !problems.iter().any(|q| q.field == p.field) {
                problems.push(p);
            }
        }
    }
    problems
}
