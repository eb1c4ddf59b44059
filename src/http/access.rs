//! The authentication layer: find the caller (bearer token, else session cookie), apply
//! [`crate::auth::rules::required`], check the CSRF token of every session's write (any
//! body type; multipart only on the upload pages, whose handlers check it), and put the
//! [`Principal`] in the request's extensions for the handlers.
//!
//! Nothing secret is logged here or anywhere: the `Authorization` and `Cookie` headers are
//! marked sensitive in the layer stack, and only a principal's *name* is ever recorded.

use std::sync::atomic::Ordering;

use axum::body::Body;
use axum::extract::{ConnectInfo, FromRequest, MatchedPath, Request, State};
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::error::ApiError;
use crate::app::AppState;
use crate::auth::rules::{required, Access};
use crate::auth::{
    check_csrf, tokens, ClientAddr, Principal, Role, CSRF_FIELD, CSRF_HEADER, SESSION_COOKIE,
};

/// The largest URL-encoded form body the layer reads to find its CSRF field. Forms are a
/// few fields; file uploads are multipart, which the handler checks (`check_csrf`).
pub const FORM_LIMIT_BYTES: usize = 1 << 20;

/// The header every answer carries when authentication is off.
pub const AUTH_OFF_HEADER: &str = "x-horseback-auth";

/// The principal of every request under `--no-auth`.
pub fn auth_off_principal() -> Principal {
    Principal {
        name: "auth off".to_string(),
        role: Role::Admin,
        csrf: None,
    }
}

/// How the caller presented itself.
enum Caller {
    Anonymous,
    /// A bearer token (or an `Authorization` header) that signs no one in.
    BadToken,
    /// A token not looked up: its address failed too often ([`crate::auth::brake`]).
    Braked(std::time::Duration),
    Known(Principal),
}

/// The bearer token of an `Authorization` header: `Some(Ok(token))`, `Some(Err(()))` for
/// a header that is not `Bearer <token>`, `None` for no header.
fn bearer(headers: &HeaderMap) -> Option<Result<&str, ()>> {
    let v = headers.get(header::AUTHORIZATION)?;
    let text = v.to_str().map_err(|_| ());
    Some(text.and_then(|t| {
        let (scheme, rest) = t.trim().split_once(' ').ok_or(())?;
        if scheme.eq_ignore_ascii_case("bearer") {
            Ok(rest.trim())
        } else {
            Err(())
        }
    }))
}

/// The session id in the request's cookies, if any.
pub fn session_cookie(headers: &HeaderMap) -> Option<String> {
    headers
        .get_all(header::COOKIE)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(';'))
        .filter_map(|pair| pair.trim().split_once('='))
        .find(|(k, _)| *k == SESSION_COOKIE)
        .map(|(_, v)| v.trim().to_string())
}

/// The caller of a bearer token: from the verified tokens in memory whatever the address,
/// else (unless the address is braked) from the database; a failure counts against the
/// address.
async fn bearer_caller(
    state: &AppState,
    token: &str,
    client: Option<ClientAddr>,
) -> Result<Caller, ApiError> {
    let counters = &state.metrics.auth;
    let hash = crate::auth::secret::digest(token);
    if let Some(p) = state.token_cache.get(&hash) {
        counters.cache_hits.fetch_add(1, Ordering::Relaxed);
        return Ok(Caller::Known(p));
    }
    // A token that signed someone in lately is looked up again even from a braked address.
    if let Some(Err(wait)) = client.map(|c| state.brake.check(c.0)) {
        if !state.token_cache.known(&hash) {
            counters.braked.fetch_add(1, Ordering::Relaxed);
            return Ok(Caller::Braked(wait));
        }
    }
    counters.cache_misses.fetch_add(1, Ordering::Relaxed);
    match tokens::principal_for_token_cached(&state.token_cache, &state.db, token)
        .await?
        .0
    {
        Some(p) => Ok(Caller::Known(p)),
        None => {
            note_failure(state, client);
            Ok(Caller::BadToken)
        }
    }
}

/// Count a failed sign-in (a bearer token or `/login`) against its address.
pub fn note_failure(state: &AppState, client: Option<ClientAddr>) {
    state.metrics.auth.failures.fetch_add(1, Ordering::Relaxed);
    if let Some(c) = client {
        state.brake.failed(c.0);
    }
}

/// A 429 for an address braked for failed sign-ins.
pub fn braked(wait: std::time::Duration) -> Response {
    let secs = wait.as_secs_f64().ceil().max(1.0) as u64;
    ApiError::too_many(
        format!("too many failed sign-ins from this address: wait {secs} s, then send a valid token (`horseback token create`, or ask an admin)"),
        secs,
    )
    .into_response()
}

/// The address the request counts against ([`crate::auth::brake::client_address`]), when
/// it came over a connection (requests made in-process have none).
fn client_of(state: &AppState, req: &Request) -> Option<ClientAddr> {
    let peer = req
        .extensions()
        .get::<ConnectInfo<std::net::SocketAddr>>()?
        .0
        .ip();
    let trusted = &state.auth.brake.trusted_proxies;
    Some(ClientAddr(crate::auth::brake::client_address(
        peer,
        req.headers(),
        trusted,
    )))
}

/// Who is calling, and the session id whose expiry this request slid (the answer then
/// renews the cookie, so that the browser keeps it as long as the session lives).
async fn identify(
    state: &AppState,
    headers: &HeaderMap,
    client: Option<ClientAddr>,
) -> Result<(Caller, Option<String>), ApiError> {
    match bearer(headers) {
        Some(Ok(token)) => Ok((bearer_caller(state, token, client).await?, None)),
        Some(Err(())) => {
            note_failure(state, client);
            Ok((Caller::BadToken, None))
        }
        None => match session_cookie(headers) {
            Some(id) => Ok(
                match tokens::principal_for_session(&state.db, &id, state.auth.session_ttl).await? {
                    Some(s) => (Caller::Known(s.principal), s.renewed.then_some(id)),
                    // An expired or ended session: as if there were none (the browser is
                    // sent to sign in again).
                    None => (Caller::Anonymous, None),
                },
            ),
            None => Ok((Caller::Anonymous, None)),
        },
    }
}

/// Whether a path is the API's (answered with problem+json) rather than a web page's
/// (answered with a redirect to the login page).
fn is_api_path(path: &str) -> bool {
    path.starts_with("/api/") || path == "/api" || path == "/metrics"
}

/// Percent-encode everything but unreserved characters and `/` (for `?next=`).
pub fn encode_component(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

fn unauthenticated(bad_token: bool) -> Response {
    let (detail, challenge) = if bad_token {
        (
            "the bearer token is not valid: it is mistyped, revoked, or not a horseback token (`Authorization: Bearer hb_…`)",
            r#"Bearer realm="horseback", error="invalid_token""#,
        )
    } else {
        (
            "sign in: send `Authorization: Bearer hb_…` with a token from `horseback token create` (or an admin's POST /api/v1/tokens)",
            r#"Bearer realm="horseback""#,
        )
    };
    let mut r = ApiError::new(StatusCode::UNAUTHORIZED, "unauthorized", detail).into_response();
    r.headers_mut().insert(
        header::WWW_AUTHENTICATE,
        HeaderValue::from_static(challenge),
    );
    r
}

fn to_login(req: &Request) -> Response {
    let next = req
        .uri()
        .path_and_query()
        .map(|p| p.as_str())
        .unwrap_or("/");
    let location = format!("/login?next={}", encode_component(next));
    (
        StatusCode::SEE_OTHER,
        [(header::LOCATION, location)],
        "sign in first",
    )
        .into_response()
}

/// `templates/refused.html`: a 403 for people on the web pages.
#[derive(askama::Template)]
#[template(path = "refused.html")]
struct RefusedPage {
    chrome: PageFrame,
    message: String,
}

/// What `templates/base.html` reads of a page's frame (no user, no current entry, and no
/// print header: a refusal is not a page to print).
struct PageFrame {
    user: Option<String>,
    nav: &'static str,
    print: Option<NoPrintHeader>,
    notice: Option<&'static str>,
}

/// The shape of `web::view::PrintHeader` that the base template reads, never filled here
/// (this layer comes before `web`).
struct NoPrintHeader {
    what: String,
    centre: Option<String>,
    date: String,
    model_version: String,
}

/// A 403: problem+json for the API, a short page for people on the web pages.
fn refusal(path: &str, slug: &'static str, detail: String) -> Response {
    if is_api_path(path) {
        return ApiError::new(StatusCode::FORBIDDEN, slug, detail).into_response();
    }
    let page = RefusedPage {
        chrome: PageFrame {
            user: None,
            nav: "",
            print: None,
            notice: None,
        },
        message: detail,
    };
    match askama::Template::render(&page) {
        Ok(html) => (StatusCode::FORBIDDEN, axum::response::Html(html)).into_response(),
        Err(e) => ApiError::internal(format!("template: {e}")).into_response(),
    }
}

fn forbidden(method: &Method, path: &str, need: Role, p: &Principal) -> Response {
    refusal(
        path,
        "forbidden",
        format!(
            "`{method} {path}` needs the {need} role; `{}` is a {}. Ask an admin for a token with the {need} role",
            p.name, p.role
        ),
    )
}

fn csrf_refused(path: &str) -> Response {
    refusal(
        path,
        "csrf",
        format!(
            "{} (a form must carry the hidden `{CSRF_FIELD}` field of its page; a script using the session cookie sends it in `{CSRF_HEADER}`)",
            crate::auth::CsrfError
        ),
    )
}

fn is_safe(method: &Method) -> bool {
    matches!(*method, Method::GET | Method::HEAD | Method::OPTIONS)
}

fn media_type(headers: &HeaderMap) -> String {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase()
}

/// When a request carries an `Origin` (browsers add it to cross-site writes), it must be
/// this server's own (`Host`).
fn origin_is_foreign(headers: &HeaderMap) -> bool {
    let (Some(origin), Some(host)) = (
        headers.get(header::ORIGIN).and_then(|v| v.to_str().ok()),
        headers.get(header::HOST).and_then(|v| v.to_str().ok()),
    ) else {
        return false;
    };
    let origin_host = origin
        .split_once("://")
        .map(|(_, h)| h)
        .unwrap_or(origin)
        .trim_end_matches('/');
    origin == "null" || !origin_host.eq_ignore_ascii_case(host)
}

/// The page routes whose handlers read a multipart form and check its CSRF field
/// themselves before they change anything (the layer does not parse uploads): the trial
/// and phone upload forms, by POST. A session's multipart write to any other route (or by
/// another method) without the `X-CSRF-Token` header is refused here, so a route added
/// later is refused until its handler checks (sign-out, posted as multipart from another
/// site, was not).
pub const MULTIPART_PAGES: &[&str] = &["/horses/{id}/upload", "/horses/{id}/upload-phone"];

/// A session's write: check its CSRF token (header, or the field of a URL-encoded form)
/// and hand the request on, its body put back. Multipart forms to [`MULTIPART_PAGES`] are
/// left to the handler's `check_csrf`.
async fn check_session_write(
    req: Request,
    route: Option<&str>,
    p: &Principal,
) -> Result<Request, Response> {
    let path = req.uri().path().to_string();
    let csrf_refused = || csrf_refused(&path);
    if origin_is_foreign(req.headers()) {
        return Err(csrf_refused());
    }
    if let Some(h) = req.headers().get(CSRF_HEADER) {
        let ok = h
            .to_str()
            .ok()
            .is_some_and(|v| check_csrf(Some(p), Some(v)).is_ok());
        return if ok { Ok(req) } else { Err(csrf_refused()) };
    }
    let media = media_type(req.headers());
    if media == "application/x-www-form-urlencoded" {
        let (parts, body) = req.into_parts();
        let bytes = axum::body::to_bytes(body, FORM_LIMIT_BYTES)
            .await
            .map_err(|_| {
                ApiError::too_large(format!(
                    "a form may be at most {} KiB; upload files as multipart/form-data",
                    FORM_LIMIT_BYTES >> 10
                ))
                .into_response()
            })?;
        let probe = Request::builder()
            .method(Method::POST)
            .header(header::CONTENT_TYPE, "application/x-www-form-urlencoded")
            .body(Body::from(bytes.clone()))
            .expect("a request from constant parts is valid");
        let fields = axum::Form::<Vec<(String, String)>>::from_request(probe, &())
            .await
            .map(|axum::Form(f)| f)
            .unwrap_or_default();
        let submitted = fields
            .iter()
            .find(|(k, _)| k == CSRF_FIELD)
            .map(|(_, v)| v.as_str());
        check_csrf(Some(p), submitted).map_err(|_| csrf_refused())?;
        return Ok(Request::from_parts(parts, Body::from(bytes)));
    }
    let upload_form =
        req.method() == Method::POST && route.is_some_and(|r| MULTIPART_PAGES.contains(&r));
    if media == "multipart/form-data" && upload_form {
        return Ok(req);
    }
    Err(csrf_refused())
}

/// The layer (see the module doc).
pub async fn authenticate(State(state): State<AppState>, mut req: Request, next: Next) -> Response {
    if !state.auth.enabled {
        req.extensions_mut().insert(auth_off_principal());
        let mut r = next.run(req).await;
        r.headers_mut()
            .insert(AUTH_OFF_HEADER, HeaderValue::from_static("off"));
        return r;
    }
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map(|m| m.as_str().to_string());
    let access = required(req.method(), route.as_deref(), &state.auth);
    let client = client_of(&state, &req);
    if let Some(c) = client {
        req.extensions_mut().insert(c);
    }
    let (caller, renewed) = match identify(&state, req.headers(), client).await {
        Ok(c) => c,
        Err(e) => return e.into_response(),
    };
    if let Caller::Braked(wait) = caller {
        return braked(wait);
    }
    let renew = renewed.map(|id| {
        let secure = wants_secure(&state.auth, req.headers());
        crate::auth::session_cookie_header(&id, state.auth.session_ttl.as_secs(), secure)
    });
    let principal = match (access, caller) {
        (Access::Public, Caller::Known(p)) => Some(p),
        (Access::Public, _) => None,
        (Access::Role(_), Caller::BadToken) => return unauthenticated(true),
        (Access::Role(_), Caller::Anonymous) => {
            return if is_api_path(req.uri().path()) {
                unauthenticated(false)
            } else {
                to_login(&req)
            };
        }
        (Access::Role(need), Caller::Known(p)) if p.role < need => {
            return forbidden(req.method(), req.uri().path(), need, &p)
        }
        (Access::Role(_), Caller::Known(p)) => Some(p),
        (_, Caller::Braked(wait)) => return braked(wait),
    };
    if let Some(p) = principal {
        if p.csrf.is_some() && !is_safe(req.method()) && access != Access::Public {
            req = match check_session_write(req, route.as_deref(), &p).await {
                Ok(r) => r,
                Err(refused) => return refused,
            };
        }
        tracing::debug!(principal = %p.name, role = %p.role, "authenticated");
        req.extensions_mut().insert(p);
    }
    let mut response = next.run(req).await;
    // Unless the answer sets the cookie itself (signing out clears it).
    if let Some(cookie) = renew {
        if !response.headers().contains_key(header::SET_COOKIE) {
            if let Ok(v) = HeaderValue::from_str(&cookie) {
                response.headers_mut().insert(header::SET_COOKIE, v);
            }
        }
    }
    response
}

/// Whether the session cookie must be `Secure`: always with `--secure-cookies`, else
/// when the request came over https (a TLS proxy's `X-Forwarded-Proto: https`).
pub fn wants_secure(auth: &crate::auth::AuthConfig, headers: &HeaderMap) -> bool {
    auth.secure_cookies
        || headers
            .get("x-forwarded-proto")
            .and_then(|v| v.to_str().ok())
            .is_some_and(|v| v.trim().eq_ignore_ascii_case("https"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_is_encoded_so_it_stays_one_parameter() {
        assert_eq!(
            encode_component("/horses?q=a b&x=1"),
            "/horses%3Fq%3Da%20b%26x%3D1"
        );
    }

    #[test]
    fn a_bearer_header_is_read_whatever_the_schemes_case() {
        let mut h = HeaderMap::new();
        assert!(bearer(&h).is_none());
        h.insert(
            header::AUTHORIZATION,
            HeaderValue::from_static("bearer hb_x"),
        );
        assert_eq!(bearer(&h), Some(Ok("hb_x")));
        h.insert(header::AUTHORIZATION, HeaderValue::from_static("Basic abc"));
        assert_eq!(bearer(&h), Some(Err(())));
    }

    #[test]
    fn the_session_cookie_is_found_among_others() {
        let mut h = HeaderMap::new();
        h.insert(
            header::COOKIE,
            HeaderValue::from_static("a=1; horseback_session=abc; b=2"),
        );
        assert_eq!(session_cookie(&h).as_deref(), Some("abc"));
    }

    #[test]
    fn a_foreign_origin_is_refused_and_the_own_is_not() {
        let mut h = HeaderMap::new();
        h.insert(header::HOST, HeaderValue::from_static("127.0.0.1:8080"));
        assert!(!origin_is_foreign(&h));
        h.insert(
            header::ORIGIN,
            HeaderValue::from_static("http://127.0.0.1:8080"),
        );
        assert!(!origin_is_foreign(&h));
        h.insert(
            header::ORIGIN,
            HeaderValue::from_static("https://evil.example"),
        );
        assert!(origin_is_foreign(&h));
    }
}
