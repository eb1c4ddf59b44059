//! Who is asking, and what they may do (issue 6: roles, bearer tokens, web sessions, CSRF).
//!
//! This is the contract the web pages and the HTTP middleware code against. Today it is
//! the seam only: [`Principal`] is what the authentication middleware puts in a request's
//! extensions once it knows who sent it, and [`check_csrf`] is what every web form handler
//! calls before it changes anything. Until authentication lands no principal is set and
//! every check passes.

use serde::{Deserialize, Serialize};

/// What a caller may do; each role includes the ones before it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Read everything, run matches and the stateless model endpoints.
    Viewer,
    /// Also create and change horses, upload and reprocess trials.
    Editor,
    /// Also delete, and manage tokens.
    Admin,
}

/// The authenticated caller of one request (a request extension).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Principal {
    /// The token's or session's name (never the secret).
    pub name: String,
    pub role: Role,
    /// The CSRF token of a web session: every POST form carries it in a hidden field
    /// named [`CSRF_FIELD`]. `None` for bearer-token callers.
    pub csrf: Option<String>,
}

/// The hidden form field that carries the session's CSRF token.
pub const CSRF_FIELD: &str = "csrf_token";

/// A form's CSRF token did not match its session's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("the form's security token is missing or out of date: reload the page and submit again")]
pub struct CsrfError;

/// Check a submitted form's CSRF token against the caller's session. Passes when there is
/// no principal (authentication off) or the principal is a bearer-token caller.
pub fn check_csrf(principal: Option<&Principal>, submitted: Option<&str>) -> Result<(), CsrfError> {
    match principal.and_then(|p| p.csrf.as_deref()) {
        None => Ok(()),
        Some(expected) if submitted == Some(expected) => Ok(()),
        Some(_) => Err(CsrfError),
    }
}
