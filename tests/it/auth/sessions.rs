//! Signing in on `/login` and out on `/logout`: the session cookie's attributes, what is
//! stored of it (hashes only), the CSRF header a session's API write needs, the pages that
//! send a browser without a session to sign in, and a session that ends with its token's
//! expiry or revocation.

use axum::body::Body;
use axum::http::{header, Request, StatusCode};
use horseback::auth::Role;
use serde_json::json;

use super::with_cookie;
use crate::api_helpers::{Answer, TestApp};

#[tokio::test]
async fn web_pages_without_a_session_send_the_browser_to_sign_in() {
    let app = TestApp::new().await;
    for (uri, next) in [
        ("/", "/"),
        (
            "/horses?q=bella&breed=arabian",
            "/horses%3Fq%3Dbella%26breed%3Darabian",
        ),
        ("/logout", ""),
    ] {
        let a = app
            .send_raw(
                Request::get(uri)
                    .header(header::ACCEPT, "text/html")
                    .body(Body::empty())
                    .expect("r"),
            )
            .await;
        assert_eq!(a.status, StatusCode::SEE_OTHER, "{uri}");
        let want = if next.is_empty() {
            "/login".to_string()
        } else {
            format!("/login?next={next}")
        };
        assert_eq!(a.header("location"), Some(want.as_str()), "{uri}");
    }
    // A form posted without a session goes to sign in too, and changes nothing.
    let before = app.fingerprint().await;
    let a = app
        .send_raw(
            Request::post("/horses/new")
                .header(header::CONTENT_TYPE, "application/x-www-form-urlencoded")
                .body(Body::from("name=X&breed=Arabian&mass_kg=400"))
                .expect("r"),
        )
        .await;
    assert_eq!(a.status, StatusCode::SEE_OTHER);
    assert_eq!(app.fingerprint().await, before);
}

/// `GET /api/v1/horses` with only a session cookie.
async fn horses_with_cookie(app: &TestApp, cookie: &str) -> Answer {
    with_cookie(app, Request::get("/api/v1/horses"), cookie, Body::empty()).await
}

#[tokio::test]
async fn signing_in_sets_a_secure_session_cookie_and_signing_out_ends_it() {
    let app = TestApp::new().await;
    let page = app
        .send_raw(
            Request::get("/login?next=/horses")
                .body(Body::empty())
                .expect("r"),
        )
        .await;
    assert_eq!(page.status, 200);
    let html = page.text();
    assert!(
        html.contains(r#"name="token""#) && html.contains(r#"value="/horses""#),
        "{html}"
    );

    // A wrong token: the form again, 401, no session.
    let a = app
        .send_raw(
            Request::post("/login")
                .header(header::CONTENT_TYPE, "application/x-www-form-urlencoded")
                .body(Body::from(format!("token=hb_{}&next=%2F", "1".repeat(64))))
                .expect("r"),
        )
        .await;
    assert_eq!(a.status, 401);
    assert!(a.header("set-cookie").is_none());
    assert_eq!(app.count("sessions").await, 0);

    let s = app.login_cookie(Role::Editor).await;
    assert_eq!(app.count("sessions").await, 1);
    // The cookie's attributes (made again to read them).
    let token = app.token(Role::Viewer).await;
    for (proto, secure) in [(None, false), (Some("https"), true)] {
        let mut req = Request::post("/login")
            .header(header::CONTENT_TYPE, "application/x-www-form-urlencoded");
        if let Some(p) = proto {
            req = req.header("x-forwarded-proto", p);
        }
        let a = app
            .send_raw(
                req.body(Body::from(format!("token={token}&next=%2Fhorses")))
                    .expect("r"),
            )
            .await;
        assert_eq!(a.status, 303);
        assert_eq!(a.header("location"), Some("/horses"));
        let c = a.header("set-cookie").expect("cookie");
        for part in [
            "horseback_session=",
            "HttpOnly",
            "SameSite=Lax",
            "Path=/",
            "Max-Age=43200",
        ] {
            assert!(c.contains(part), "{c} lacks {part}");
        }
        assert_eq!(c.contains("Secure"), secure, "{c}");
    }
    // Neither the token's text nor the session id is stored.
    let id = s.cookie.trim_start_matches("horseback_session=");
    let dump: Vec<String> = sqlx::query_scalar(
        "SELECT id_hash AS x FROM sessions UNION ALL SELECT token_hash FROM tokens UNION ALL SELECT name FROM tokens",
    )
    .fetch_all(&app.state.db)
    .await
    .expect("dump");
    let dump = dump.join(" ");
    assert!(!dump.contains(id) && !dump.contains(&s.token) && !dump.contains(&token));
    assert!(
        dump.contains(&horseback::auth::secret::digest(id)),
        "the session id's hash is stored"
    );

    // The session reads the API and the pages.
    let a = horses_with_cookie(&app, &s.cookie).await;
    assert_eq!(a.status, 200, "{}", a.text());
    // A write through the API with the cookie needs the CSRF header.
    let new = json!({"name": "Cookie", "breed": "Arabian", "mass_kg": 400}).to_string();
    let before = app.fingerprint().await;
    let post = || Request::post("/api/v1/horses").header(header::CONTENT_TYPE, "application/json");
    let a = with_cookie(&app, post(), &s.cookie, Body::from(new.clone())).await;
    a.problem(403);
    let a = with_cookie(
        &app,
        post().header("x-csrf-token", "0".repeat(64)),
        &s.cookie,
        Body::from(new.clone()),
    )
    .await;
    a.problem(403);
    assert_eq!(app.fingerprint().await, before);
    let a = with_cookie(
        &app,
        post().header("x-csrf-token", &s.csrf),
        &s.cookie,
        Body::from(new.clone()),
    )
    .await;
    assert_eq!(a.status, 201, "{}", a.text());
    // A write posted from another site is refused even with the right token.
    let before = app.fingerprint().await;
    let a = with_cookie(
        &app,
        post()
            .header("x-csrf-token", &s.csrf)
            .header("origin", "https://evil.example")
            .header("host", "127.0.0.1:8080"),
        &s.cookie,
        Body::from(new.clone()),
    )
    .await;
    a.problem(403);
    assert_eq!(app.fingerprint().await, before);

    // The sign-out page has a button carrying the CSRF token; posting it without is 403.
    let a = with_cookie(&app, Request::get("/logout"), &s.cookie, Body::empty()).await;
    assert_eq!(a.status, 200);
    assert!(a.text().contains(&s.csrf));
    let form = || {
        Request::post("/logout").header(header::CONTENT_TYPE, "application/x-www-form-urlencoded")
    };
    // (A web page's refusal is a page for people, naming what is wrong.)
    let a = with_cookie(&app, form(), &s.cookie, Body::from("")).await;
    assert_eq!(a.status, 403);
    assert!(a.text().contains("csrf_token"), "{}", a.text());
    let a = with_cookie(&app, form(), &s.cookie, Body::from("csrf_token=abc")).await;
    assert_eq!(a.status, 403);
    assert_eq!(app.count("sessions").await, 3);
    let a = with_cookie(
        &app,
        form(),
        &s.cookie,
        Body::from(format!("csrf_token={}", s.csrf)),
    )
    .await;
    assert_eq!(a.status, 303);
    assert!(a
        .header("set-cookie")
        .is_some_and(|c| c.contains("Max-Age=0")));
    assert_eq!(app.count("sessions").await, 2);
    let a = horses_with_cookie(&app, &s.cookie).await;
    a.problem(401);
}

#[tokio::test]
async fn a_session_has_its_tokens_role_and_ends_with_expiry_or_revocation() {
    let app = TestApp::new().await;
    let v = app.login_cookie(Role::Viewer).await;
    // A viewer's session may not post an editor's form, whatever its CSRF token.
    let before = app.fingerprint().await;
    let a = with_cookie(
        &app,
        Request::post("/api/v1/horses")
            .header(header::CONTENT_TYPE, "application/json")
            .header("x-csrf-token", &v.csrf),
        &v.cookie,
        Body::from(json!({"name": "X", "breed": "Arabian", "mass_kg": 400}).to_string()),
    )
    .await;
    let p = a.problem(403);
    assert!(
        p["detail"]
            .as_str()
            .is_some_and(|d| d.contains("needs the editor role")),
        "{p}"
    );
    assert_eq!(app.fingerprint().await, before);
    // Expired: as if signed out.
    sqlx::query("UPDATE sessions SET expires_at = '2000-01-01T00:00:00.000Z'")
        .execute(&app.state.db)
        .await
        .expect("expire");
    let a = horses_with_cookie(&app, &v.cookie).await;
    a.problem(401);
    // Revoking the token ends its live sessions.
    let e = app.login_cookie(Role::Editor).await;
    let a = horses_with_cookie(&app, &e.cookie).await;
    assert_eq!(a.status, 200);
    horseback::auth::tokens::revoke(&app.state.db, "test editor")
        .await
        .expect_err("names carry a unique suffix");
    let id: String = sqlx::query_scalar("SELECT token_id FROM sessions")
        .fetch_one(&app.state.db)
        .await
        .expect("session's token");
    horseback::auth::tokens::revoke(&app.state.db, &id)
        .await
        .expect("revoke");
    let a = horses_with_cookie(&app, &e.cookie).await;
    a.problem(401);
}
