//! The sign-in and sign-out pages: `GET /login` (a form where a token is pasted),
//! `POST /login` (starts a session: a cookie, `HttpOnly`, `SameSite=Lax`, `Path=/`,
//! `Secure` over https or with `--secure-cookies`), `GET /logout` (a button) and
//! `POST /logout` (ends the session; CSRF-checked by the layer).

use axum::extract::{Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::get;
use axum::{Extension, Form, Router};
use serde::Deserialize;

use super::middleware::session_cookie;
use super::{tokens, Principal, CSRF_FIELD, SESSION_COOKIE};
use crate::api::{ApiError, AppState};

/// The routes of this module (merged into `api::app`).
pub fn routes() -> Router<AppState> {
    Router::new()
        .route("/login", get(login_page).post(login))
        .route("/logout", get(logout_page).post(logout))
}

/// Escape text for HTML (element content and quoted attributes).
pub fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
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

/// A small self-contained page (sign-in, sign-out, refusals).
pub fn page(title: &str, body: &str) -> String {
    format!(
        r#"<!doctype html>
<html lang="en"><head><meta charset="utf-8"><meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title} · horseback</title>
<style>body{{font-family:system-ui,sans-serif;max-width:32rem;margin:3rem auto;padding:0 1rem;line-height:1.5}}
input[type=password]{{width:100%;padding:.4rem;font-family:monospace}}button{{padding:.4rem 1.2rem;margin-top:.8rem}}
.error{{color:#a00;font-weight:600}}.note{{color:#555}}</style></head>
<body><h1>horseback</h1>
{body}
</body></html>"#,
        title = esc(title),
    )
}

fn login_form(next: &str, error: Option<&str>, who: Option<&Principal>) -> String {
    let mut body = String::new();
    if let Some(p) = who {
        body.push_str(&format!(
            "<p>You are signed in as <b>{}</b> ({}). <a href=\"{}\">Continue</a> or sign in with another token below.</p>\n",
            esc(&p.name),
            p.role,
            esc(next)
        ));
    }
    if let Some(e) = error {
        body.push_str(&format!(
            "<p class=\"error\" role=\"alert\">{}</p>\n",
            esc(e)
        ));
    }
    body.push_str(&format!(
        r#"<form method="post" action="/login">
<label for="token">Access token</label>
<input type="password" id="token" name="token" autocomplete="off" required autofocus placeholder="hb_…">
<input type="hidden" name="next" value="{next}">
<button type="submit">Sign in</button>
</form>
<p class="note">A token comes from an admin (<code>horseback token create --role viewer --name "your name"</code>).
The first start of the server prints an admin token on its console.</p>"#,
        next = esc(next)
    ));
    page("Sign in", &body)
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
        return Html(page(
            "Authentication is off",
            "<p class=\"error\">Authentication is off (<code>--no-auth</code>): everyone is an admin. Use this for local experiments only.</p><p><a href=\"/\">Continue</a></p>",
        ))
        .into_response();
    }
    let next = safe_next(q.next.as_deref());
    Html(login_form(&next, None, who.as_ref().map(|e| &e.0))).into_response()
}

#[derive(Debug, Deserialize)]
struct LoginForm {
    #[serde(default)]
    token: String,
    next: Option<String>,
}

fn wants_secure(state: &AppState, headers: &HeaderMap) -> bool {
    state.auth.secure_cookies
        || headers
            .get("x-forwarded-proto")
            .and_then(|v| v.to_str().ok())
            .is_some_and(|v| v.trim().eq_ignore_ascii_case("https"))
}

/// The `Set-Cookie` value of a session (an empty value and `Max-Age=0` clears it).
pub fn session_cookie_header(value: &str, max_age_s: u64, secure: bool) -> String {
    format!(
        "{SESSION_COOKIE}={value}; Path=/; HttpOnly; SameSite=Lax; Max-Age={max_age_s}{}",
        if secure { "; Secure" } else { "" }
    )
}

async fn login(
    State(state): State<AppState>,
    headers: HeaderMap,
    Form(form): Form<LoginForm>,
) -> Result<Response, ApiError> {
    let next = safe_next(form.next.as_deref());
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
        None => Ok((
            StatusCode::UNAUTHORIZED,
            Html(login_form(
                &next,
                Some("That token does not sign anyone in: it is mistyped or revoked."),
                None,
            )),
        )
            .into_response()),
    }
}

async fn logout_page(who: Option<Extension<Principal>>) -> Response {
    match who.as_ref().and_then(|e| e.0.csrf.as_deref().map(|c| (&e.0, c))) {
        Some((p, csrf)) => Html(page(
            "Sign out",
            &format!(
                r#"<p>Signed in as <b>{}</b> ({}).</p>
<form method="post" action="/logout"><input type="hidden" name="{CSRF_FIELD}" value="{}"><button type="submit">Sign out</button></form>"#,
                esc(&p.name),
                p.role,
                esc(csrf)
            ),
        ))
        .into_response(),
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

    #[test]
    fn html_is_escaped() {
        assert_eq!(
            esc(r#"<a href="x">&'"#),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
    }
}
