//! The sign-in and sign-out pages: `GET /login` (a form where a token is pasted),
//! `POST /login` (starts a session: a cookie, `HttpOnly`, `SameSite=Lax`, `Path=/`,
//! `Secure` over https or with `--secure-cookies`), `GET /logout` (a button) and
//! `POST /logout` (ends the session; CSRF-checked by the layer).

use askama::Template;
use axum::extract::{Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, MethodRouter};
use axum::{Extension, Form};
use serde::Deserialize;

use super::render;
use super::view::Chrome;
use crate::app::AppState;
use crate::auth::{tokens, ClientAddr, Principal, CSRF_FIELD};
use crate::http::access::session_cookie;
use crate::http::ApiError;

/// The routes of this module (composed by [`super::routes`]).
pub fn page_routes() -> Vec<(&'static str, MethodRouter<AppState>)> {
    vec![
        ("/login", get(login_page).post(login)),
        ("/logout", get(logout_page).post(logout)),
    ]
}

/// Where to go after signing in: a path on this site only (no `//host`, no scheme), so
/// the login page cannot be used to send people elsewhere.
pub fn safe_next(next: Option<&str>) -> String {
    match next.map(str::trim) {
        Some(n)
            if n.starts_with('/')
                && !n.starts_with("//")
                && !n.contains('\\')
                && !n.chars().any(char::is_control)
                && !n.starts_with("/login")
                && !n.starts_with("/logout") =>
        {
            n.to_string()
        }
        _ => "/".to_string(),
    }
}

/// `templates/login.html`: the sign-in form, the sign-out button, or the notice that
/// access control is off.
#[derive(Template)]
#[template(path = "login.html")]
struct LoginPage {
    chrome: Chrome,
    title: &'static str,
    auth_off: bool,
    /// The sign-out form's CSRF token (the sign-out page only).
    sign_out_csrf: Option<String>,
    /// Who is signed in: name and what their role may do, in words.
    who: Option<(String, &'static str)>,
    next: String,
    error: Option<&'static str>,
    csrf_field: &'static str,
}

impl LoginPage {
    fn new(title: &'static str, who: Option<&Principal>) -> Self {
        LoginPage {
            chrome: Chrome {
                user: who.map(|p| p.name.clone()),
                csrf: String::new(),
                nav: "",
                print: None,
                notice: None,
            },
            title,
            auth_off: false,
            sign_out_csrf: None,
            who: who.map(|p| (p.name.clone(), p.role.in_words())),
            next: "/".to_string(),
            error: None,
            csrf_field: CSRF_FIELD,
        }
    }

    fn sign_in(next: &str, error: Option<&'static str>, who: Option<&Principal>) -> Self {
        LoginPage {
            next: next.to_string(),
            error,
            ..LoginPage::new("Sign in", who)
        }
    }
}

#[derive(Debug, Deserialize)]
struct NextQuery {
    next: Option<String>,
}

async fn login_page(
    State(state): State<AppState>,
    Query(q): Query<NextQuery>,
    who: Option<Extension<Principal>>,
) -> Response {
    if !state.auth.enabled {
        return render(&LoginPage {
            auth_off: true,
            ..LoginPage::new("Authentication is off", None)
        });
    }
    let next = safe_next(q.next.as_deref());
    render(&LoginPage::sign_in(&next, None, who.as_ref().map(|e| &e.0)))
}

#[derive(Debug, Deserialize)]
struct LoginForm {
    #[serde(default)]
    token: String,
    next: Option<String>,
}

fn wants_secure(state: &AppState, headers: &HeaderMap) -> bool {
    crate::http::access::wants_secure(&state.auth, headers)
}

pub use crate::auth::session_cookie_header;

async fn login(
    State(state): State<AppState>,
    client: Option<Extension<ClientAddr>>,
    headers: HeaderMap,
    Form(form): Form<LoginForm>,
) -> Result<Response, ApiError> {
    let next = safe_next(form.next.as_deref());
    let client = client.map(|Extension(c)| c);
    // Braked before the token is looked up: a guess costs the database nothing.
    if let Some(Err(wait)) = client.map(|c| state.brake.check(c.0)) {
        state
            .metrics
            .auth
            .braked
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let secs = wait.as_secs_f64().ceil().max(1.0) as u64;
        let page = LoginPage::sign_in(&next, Some("Too many access keys that sign no one in were tried from here. Wait a minute, then paste the key again."), None);
        let mut answer = render(&page);
        *answer.status_mut() = StatusCode::TOO_MANY_REQUESTS;
        answer
            .headers_mut()
            .insert(header::RETRY_AFTER, secs.into());
        return Ok(answer);
    }
    // A session's own writes are CSRF-checked by the layer; signing in makes the session,
    // so it checks instead that a browser did not post the form from another site.
    if headers
        .get(header::ORIGIN)
        .zip(headers.get(header::HOST))
        .and_then(|(o, h)| Some((o.to_str().ok()?, h.to_str().ok()?)))
        .is_some_and(|(o, h)| o.split_once("://").map(|x| x.1) != Some(h))
    {
        return Err(ApiError::new(
            StatusCode::FORBIDDEN,
            "csrf",
            "the sign-in form was posted from another site",
        ));
    }
    match tokens::start_session(&state.db, form.token.trim(), state.auth.session_ttl).await? {
        Some(session_id) => {
            let cookie = session_cookie_header(
                &session_id,
                state.auth.session_ttl.as_secs(),
                wants_secure(&state, &headers),
            );
            tracing::info!("signed in: session started");
            Ok((
                StatusCode::SEE_OTHER,
                [(header::SET_COOKIE, cookie), (header::LOCATION, next)],
            )
                .into_response())
        }
        None => {
            crate::http::access::note_failure(&state, client);
            let page = LoginPage::sign_in(
                &next,
                Some("That access key does not sign anyone in: it is mistyped, or it has been withdrawn. Paste it again, or ask whoever runs horseback for a new one."),
                None,
            );
            let mut answer = render(&page);
            *answer.status_mut() = StatusCode::UNAUTHORIZED;
            Ok(answer)
        }
    }
}

async fn logout_page(who: Option<Extension<Principal>>) -> Response {
    match who
        .as_ref()
        .and_then(|e| e.0.csrf.clone().map(|c| (&e.0, c)))
    {
        Some((p, csrf)) => render(&LoginPage {
            sign_out_csrf: Some(csrf),
            ..LoginPage::new("Sign out", Some(p))
        }),
        None => (StatusCode::SEE_OTHER, [(header::LOCATION, "/login")]).into_response(),
    }
}

async fn logout(State(state): State<AppState>, headers: HeaderMap) -> Result<Response, ApiError> {
    if let Some(id) = session_cookie(&headers) {
        tokens::end_session(&state.db, &id).await?;
    }
    let clear = session_cookie_header("", 0, wants_secure(&state, &headers));
    Ok((
        StatusCode::SEE_OTHER,
        [
            (header::SET_COOKIE, clear),
            (header::LOCATION, "/login".to_string()),
        ],
    )
        .into_response())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_stays_on_this_site() {
        assert_eq!(safe_next(Some("/horses?q=a")), "/horses?q=a");
        assert_eq!(safe_next(Some("//evil.example/x")), "/");
        assert_eq!(safe_next(Some("https://evil.example")), "/");
        assert_eq!(safe_next(Some("/\\evil.example")), "/");
        assert_eq!(safe_next(Some("/login?next=/x")), "/");
        assert_eq!(safe_next(None), "/");
    }

    #[test]
    fn the_cookie_is_http_only_same_site_and_secure_when_asked() {
        let c = session_cookie_header("abc", 60, true);
        for part in [
            "horseback_session=abc",
            "Path=/",
            "HttpOnly",
            "SameSite=Lax",
            "Max-Age=60",
            "Secure",
        ] {
            assert!(c.contains(part), "{c} lacks {part}");
        }
        assert!(!session_cookie_header("abc", 60, false).contains("Secure"));
    }
}
