//! Tokens record when they were last used, and web sessions slide their expiry on use,
//! each written at most once a minute (`horseback::auth::tokens::LAST_USED_EVERY`) so that
//! reads stay reads. Time is moved by rewriting the stored times, not by waiting.

use axum::body::Body;
use axum::http::{header, Request};
use horseback::auth::Role;
use horseback::db;
use serde_json::Value;
use time::{Duration, OffsetDateTime};

use crate::api_helpers::{Answer, TestApp};

/// `now + offset`, as stored.
fn at(offset: Duration) -> String {
    db::timestamp(OffsetDateTime::now_utc() + offset)
}

/// The token listed under this name by `GET /api/v1/tokens` (as the admin).
async fn listed(app: &TestApp, name: &str) -> Value {
    let page = app.get("/api/v1/tokens").await.json();
    page["items"]
        .as_array()
        .expect("items")
        .iter()
        .find(|t| t["name"] == name)
        .unwrap_or_else(|| panic!("no token {name} in {page}"))
        .clone()
}

async fn last_used(app: &TestApp, name: &str) -> Option<String> {
    listed(app, name).await["last_used_at"]
        .as_str()
        .map(String::from)
}

async fn read_as(app: &TestApp, token: &str) -> Answer {
    let req = Request::get("/api/v1/horses")
        .header(header::AUTHORIZATION, format!("Bearer {token}"))
        .body(Body::empty())
        .expect("request");
    let a = app.send_raw(req).await;
    assert_eq!(a.status, 200, "{}", a.text());
    a
}

async fn set_last_used(app: &TestApp, name: &str, value: &str) {
    sqlx::query("UPDATE tokens SET last_used_at = $1 WHERE name = $2")
        .bind(value)
        .bind(name)
        .execute(&app.state.db)
        .await
        .expect("update");
}

#[tokio::test]
async fn a_tokens_last_use_is_listed_and_written_at_most_once_a_minute() {
    let app = TestApp::new().await;
    let name = "front desk";
    let token = horseback::auth::tokens::create(&app.state.db, name, Role::Viewer)
        .await
        .expect("token")
        .token;
    assert_eq!(last_used(&app, name).await, None, "not used yet");

    let before = at(Duration::ZERO);
    read_as(&app, &token).await;
    let first = last_used(&app, name).await.expect("recorded on first use");
    assert!(
        first >= before && first <= at(Duration::ZERO),
        "{first} not now ({before})"
    );

    // Within the minute: twenty more reads write nothing.
    for _ in 0..20 {
        read_as(&app, &token).await;
    }
    assert_eq!(last_used(&app, name).await.as_deref(), Some(first.as_str()));

    // Used 30 s ago: still within the minute, not rewritten. (Each read below waits out
    // the second a verified token is kept in memory, so that it is looked up again and its
    // use can be recorded: auth::tokens::CACHE_TTL.)
    let recent = at(Duration::seconds(-30));
    set_last_used(&app, name, &recent).await;
    tokio::time::sleep(horseback::auth::tokens::CACHE_TTL + std::time::Duration::from_millis(50))
        .await;
    read_as(&app, &token).await;
    assert_eq!(last_used(&app, name).await, Some(recent));

    // Used two minutes ago: the next use records now.
    let old = at(Duration::minutes(-2));
    set_last_used(&app, name, &old).await;
    tokio::time::sleep(horseback::auth::tokens::CACHE_TTL + std::time::Duration::from_millis(50))
        .await;
    let before = at(Duration::ZERO);
    read_as(&app, &token).await;
    let again = last_used(&app, name).await.expect("recorded");
    assert!(
        again >= before,
        "{again} should be after {before} (was {old})"
    );

    // The CLI lists it too.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_horseback"))
        .args(["token", "list", "--database-url"])
        .arg(app.database_url())
        .output()
        .expect("run horseback token list");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let list: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let row = list["items"]
        .as_array()
        .expect("items")
        .iter()
        .find(|t| t["name"] == name)
        .expect("listed")
        .clone();
    assert_eq!(row["last_used_at"].as_str(), Some(again.as_str()), "{row}");
}

async fn expires_at(app: &TestApp) -> String {
    sqlx::query_scalar("SELECT expires_at FROM sessions")
        .fetch_one(&app.state.db)
        .await
        .expect("one session")
}

async fn set_expires_at(app: &TestApp, value: &str) {
    sqlx::query("UPDATE sessions SET expires_at = $1")
        .bind(value)
        .execute(&app.state.db)
        .await
        .expect("update");
}

async fn page_with_cookie(app: &TestApp, cookie: &str) -> Answer {
    let req = Request::get("/horses")
        .header(header::COOKIE, cookie)
        .body(Body::empty())
        .expect("request");
    app.send_raw(req).await
}

#[tokio::test]
async fn a_web_session_slides_its_expiry_on_use_and_renews_its_cookie_at_most_once_a_minute() {
    let app = TestApp::new().await;
    let ttl_s = app.state.auth.session_ttl.as_secs() as i64;
    let s = app.login_cookie(Role::Viewer).await;
    let signed_in = expires_at(&app).await;

    // Just signed in: no write, no new cookie.
    let a = page_with_cookie(&app, &s.cookie).await;
    assert_eq!(a.status, 200, "{}", a.text());
    assert_eq!(a.header("set-cookie"), None);
    assert_eq!(expires_at(&app).await, signed_in);

    // Ten minutes left (as if signed in 11 h 50 min ago): a use moves it to a full TTL.
    set_expires_at(&app, &at(Duration::minutes(10))).await;
    let before = at(Duration::seconds(ttl_s));
    let a = page_with_cookie(&app, &s.cookie).await;
    assert_eq!(a.status, 200, "{}", a.text());
    let cookie = a.header("set-cookie").expect("the cookie renewed");
    assert!(
        cookie.starts_with(&format!("{};", s.cookie)),
        "the same session: {cookie}"
    );
    assert!(cookie.contains(&format!("Max-Age={ttl_s}")), "{cookie}");
    assert!(cookie.contains("HttpOnly"), "{cookie}");
    let slid = expires_at(&app).await;
    assert!(
        slid >= before && slid <= at(Duration::seconds(ttl_s)),
        "{slid} vs {before}"
    );

    // Right after: nothing written, no cookie.
    let a = page_with_cookie(&app, &s.cookie).await;
    assert_eq!(a.header("set-cookie"), None);
    assert_eq!(expires_at(&app).await, slid);

    // The session's use counts as its token's.
    let n: i64 = sqlx::query_scalar("SELECT count(*) FROM tokens WHERE last_used_at IS NOT NULL AND id = (SELECT token_id FROM sessions)")
        .fetch_one(&app.state.db)
        .await
        .expect("count");
    assert_eq!(n, 1);

    // Signing out clears the cookie even when a slide was due: one Set-Cookie, Max-Age=0.
    set_expires_at(&app, &at(Duration::minutes(10))).await;
    let req = Request::post("/logout")
        .header(header::CONTENT_TYPE, "application/x-www-form-urlencoded")
        .header(header::COOKIE, &s.cookie)
        .body(Body::from(format!("csrf_token={}", s.csrf)))
        .expect("request");
    let a = app.send_raw(req).await;
    assert_eq!(a.status, 303);
    let cookies: Vec<_> = a.headers.get_all(header::SET_COOKIE).iter().collect();
    assert_eq!(cookies.len(), 1, "{cookies:?}");
    assert!(
        cookies[0].to_str().unwrap_or("").contains("Max-Age=0"),
        "{cookies:?}"
    );
}

#[tokio::test]
async fn an_expired_session_is_not_revived_by_its_use() {
    let app = TestApp::new().await;
    let s = app.login_cookie(Role::Viewer).await;
    let past = at(Duration::seconds(-1));
    set_expires_at(&app, &past).await;
    let a = page_with_cookie(&app, &s.cookie).await;
    assert_eq!(a.status, 303, "{}", a.text());
    assert!(a
        .header("location")
        .is_some_and(|l| l.starts_with("/login")));
    assert_eq!(expires_at(&app).await, past);
}
