//! Who is asking, and what they may do: roles, bearer tokens, web sessions, CSRF. This is
//! access control's core, with no HTTP in it; the layer that applies it to requests is
//! [`crate::http::access`], the sign-in page [`crate::web::login`], and `/api/v1/tokens`
//! [`crate::api::tokens`].
//!
//! - [`Role`]s nest: viewer < editor < admin. [`rules::required`] is the one table that maps
//!   a request (method, matched route) to the role it needs, or to "public".
//! - API callers send `Authorization: Bearer hb_…`; a token is 32 random bytes, stored only
//!   as its SHA-256 ([`secret`], [`tokens`]). People sign in on `/login` by pasting a token
//!   and get a session cookie ([`crate::web::login`]); the session lives in the database (its id
//!   hashed) and ends at its expiry, on `/logout`, or when its token is revoked.
//! - [`crate::http::access::authenticate`] puts the caller's [`Principal`] in the request's
//!   extensions, or answers 401 (API: problem+json with `WWW-Authenticate: Bearer`; web
//!   pages: 303 to `/login?next=…`) or 403 (problem+json naming the role needed).
//! - Every POST form carries the session's CSRF token in the hidden field [`CSRF_FIELD`];
//!   form handlers call [`check_csrf`]. The middleware checks it too, for URL-encoded forms
//!   and for an `X-CSRF-Token` header, before any handler runs.
//! - Failed sign-ins are braked per client address ([`brake`]: 429 with `Retry-After`).
//! - Token management: `horseback token create|list|revoke` and, for admins,
//!   `GET|POST /api/v1/tokens`, `DELETE /api/v1/tokens/{id}` ([`crate::api::tokens`]).

pub mod brake;
pub mod rules;
pub mod secret;
pub mod tokens;

use std::time::Duration;

pub use crate::domain::{Role, UnknownRole};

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

/// The header that carries the session's CSRF token for a script (`fetch`) that changes
/// something through the API with the session cookie.
pub const CSRF_HEADER: &str = "x-csrf-token";

/// The session cookie's name.
pub const SESSION_COOKIE: &str = "horseback_session";

/// The `Set-Cookie` value of a session (an empty value and `Max-Age=0` clears it).
pub fn session_cookie_header(value: &str, max_age_s: u64, secure: bool) -> String {
    format!(
        "{SESSION_COOKIE}={value}; Path=/; HttpOnly; SameSite=Lax; Max-Age={max_age_s}{}",
        if secure { "; Secure" } else { "" }
    )
}

/// A form's CSRF token did not match its session's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("the form's security token is missing or out of date: reload the page and submit again")]
pub struct CsrfError;

/// Check a submitted form's CSRF token against the caller's session, in constant time.
/// Passes when there is no principal (authentication off) or the principal is a
/// bearer-token caller (a browser never adds a bearer header by itself, so a forged
/// cross-site form cannot carry one).
pub fn check_csrf(principal: Option<&Principal>, submitted: Option<&str>) -> Result<(), CsrfError> {
    match principal.and_then(|p| p.csrf.as_deref()) {
        None => Ok(()),
        Some(expected) => match submitted {
            Some(s) if secret::ct_eq(s.as_bytes(), expected.as_bytes()) => Ok(()),
            _ => Err(CsrfError),
        },
    }
}

/// Settings of access control (`horseback serve` flags).
#[derive(Debug, Clone, PartialEq)]
pub struct AuthConfig {
    /// False with `--no-auth`: every request is an admin called "auth off" (local
    /// experiments only; said loudly at start and in an `x-horseback-auth: off` header).
    pub enabled: bool,
    /// Always mark the session cookie `Secure`. Without it, the cookie is `Secure` when
    /// the request came over https (`X-Forwarded-Proto: https` from a TLS proxy).
    pub secure_cookies: bool,
    /// How long a session lasts after its last use (sliding; see
    /// [`tokens::LAST_USED_EVERY`] for how often the expiry is moved).
    pub session_ttl: Duration,
    /// `/metrics` without a token (for a Prometheus scraper on a private network);
    /// otherwise it needs a viewer.
    pub public_metrics: bool,
    /// The brake on failed sign-ins per client address.
    pub brake: brake::BrakeConfig,
}

/// The address a request counts against for the brake on failed sign-ins (a request
/// extension put there by the authentication layer; absent for requests made in-process).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClientAddr(pub std::net::IpAddr);

impl Default for AuthConfig {
    fn default() -> Self {
        AuthConfig {
            enabled: true,
            secure_cookies: false,
            session_ttl: Duration::from_secs(12 * 3600),
            public_metrics: false,
            brake: brake::BrakeConfig::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn session(csrf: &str) -> Principal {
        Principal {
            name: "desk".into(),
            role: Role::Editor,
            csrf: Some(csrf.into()),
        }
    }

    #[test]
    fn roles_nest_and_parse_from_their_names() {
        assert!(Role::Viewer < Role::Editor && Role::Editor < Role::Admin);
        for r in Role::ALL {
            assert_eq!(r.as_str().parse::<Role>(), Ok(*r));
        }
        assert!("root".parse::<Role>().is_err());
    }

    #[test]
    fn csrf_passes_only_with_the_sessions_token() {
        let p = session("abc123");
        assert_eq!(check_csrf(Some(&p), Some("abc123")), Ok(()));
        assert_eq!(check_csrf(Some(&p), Some("abc124")), Err(CsrfError));
        assert_eq!(check_csrf(Some(&p), Some("abc12")), Err(CsrfError));
        assert_eq!(check_csrf(Some(&p), Some("")), Err(CsrfError));
        assert_eq!(check_csrf(Some(&p), None), Err(CsrfError));
        let bearer = Principal { csrf: None, ..p };
        assert_eq!(check_csrf(Some(&bearer), None), Ok(()));
        assert_eq!(check_csrf(None, None), Ok(()));
    }
}
