//! Access (issue 6): every operation of the OpenAPI document × every kind of caller, the
//! web sign-in with its cookie and CSRF checks, token management (API and CLI), the first
//! start's admin token, `--no-auth`, and logs that carry no secret and no rider detail.

use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use axum::body::Body;
use axum::http::{header, Method, Request, StatusCode};
use horseback::auth::rules::{required, Access};
use horseback::auth::{AuthConfig, Role};
use serde_json::{json, Value};

use super::api_helpers::{openapi_json, synth_csv, Answer, TestApp};
use super::service_helpers::Server;

/// The role each documented operation needs, written out from the issue's words
/// independently of `auth::rules` (which must agree): viewer reads, matches and runs the
/// stateless model endpoints; editor also creates and changes horses and uploads and
/// reprocesses trials; admin also deletes and manages tokens. `None`: public. Riders, their
/// matches and sessions are personal data (issue 13): editor for everything, reading
/// included, and admin to delete.
fn issue_says(method: &str, path: &str) -> Option<Role> {
    if ["/healthz", "/readyz"].contains(&path) {
        return None;
    }
    if path.starts_with("/api/v1/tokens") {
        return Some(Role::Admin);
    }
    if path.starts_with("/api/v1/riders") {
        return Some(if method == "delete" {
            Role::Admin
        } else {
            Role::Editor
        });
    }
    match method {
        "get" | "head" => Some(Role::Viewer),
        "delete" => Some(Role::Admin),
        "post"
            if [
                "/api/v1/matches",
                "/api/v1/simulate",
                "/api/v1/fit",
                "/api/v1/inverse-dynamics",
            ]
            .contains(&path) =>
        {
            Some(Role::Viewer)
        }
        _ => Some(Role::Editor),
    }
}

/// The kinds of caller of the matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Caller {
    Nobody,
    /// A token of the right shape that was never issued.
    WrongToken,
    /// An `Authorization` header that is not a bearer token.
    NotBearer,
    Revoked,
    Viewer,
    Editor,
    Admin,
}

const CALLERS: [Caller; 7] = [
    Caller::Nobody,
    Caller::WrongToken,
    Caller::NotBearer,
    Caller::Revoked,
    Caller::Viewer,
    Caller::Editor,
    Caller::Admin,
];

/// A service with one horse, one trial (queued, with its job), a rider with a saved match,
/// and a spare token, and the tokens of each caller.
struct World {
    app: TestApp,
    horse: String,
    rider: String,
    saved_match: String,
    trial: String,
    job: String,
    spare_token_id: String,
    viewer: String,
    editor: String,
    admin: String,
    revoked: String,
}

async fn world() -> World {
    let app = TestApp::new().await;
    let horse = app.horse("Matrix", "Arabian", 420.0).await;
    let a = app
        .body(
            Method::POST,
            &format!("/api/v1/horses/{horse}/trials?side=left"),
            "text/csv",
            synth_csv(11, "Arabian", 420.0).into_bytes(),
        )
        .await;
    assert_eq!(a.status, 202, "{}", a.text());
    let trial = a.json()["trial_id"].as_str().expect("trial id").to_string();
    let job = a.json()["job_id"].as_str().expect("job id").to_string();
    let spare = horseback::auth::tokens::create(&app.state.db, "spare", Role::Viewer)
        .await
        .expect("spare token");
    let revoked = app.token(Role::Admin).await;
    let revoked_id: String = sqlx::query_scalar("SELECT id FROM tokens ORDER BY id DESC LIMIT 1")
        .fetch_one(&app.state.db)
        .await
        .expect("the newest token");
    horseback::auth::tokens::revoke(&app.state.db, &revoked_id)
        .await
        .expect("revoke");
    let r = app
        .post_json("/api/v1/riders", &json!({"mass_kg": 45}))
        .await;
    assert_eq!(r.status, 201, "{}", r.text());
    let rider = r.json()["id"].as_str().expect("rider id").to_string();
    let m = app
        .post_json(
            &format!("/api/v1/riders/{rider}/matches?save=true"),
            &json!({}),
        )
        .await;
    assert_eq!(m.status, 201, "{}", m.text());
    let saved_match = m.json()["id"].as_str().expect("match id").to_string();
    World {
        rider,
        saved_match,
        viewer: app.token(Role::Viewer).await,
        editor: app.token(Role::Editor).await,
        admin: app.token(Role::Admin).await,
        revoked,
        spare_token_id: spare.row.id,
        horse,
        trial,
        job,
        app,
    }
}

impl World {
    fn concrete(&self, template: &str) -> String {
        let id = if template.starts_with("/api/v1/horses/") {
            &self.horse
        } else if template.starts_with("/api/v1/trials/") {
            &self.trial
        } else if template.starts_with("/api/v1/jobs/") {
            &self.job
        } else if template.starts_with("/api/v1/tokens/") {
            &self.spare_token_id
        } else if template.starts_with("/api/v1/riders/") {
            &self.rider
        } else {
            ""
        };
        let uri = template
            .replace("{id}", id)
            .replace("{match_id}", &self.saved_match);
        if template == "/api/v1/compare/plot.svg" {
            format!("{uri}?horses={}", self.horse)
        } else {
            uri
        }
    }

    fn authorization(&self, c: Caller) -> Option<String> {
        let bearer = |t: &str| Some(format!("Bearer {t}"));
        match c {
            Caller::Nobody => None,
            Caller::WrongToken => bearer(&format!("hb_{}", "0".repeat(64))),
            Caller::NotBearer => Some("Basic YWRtaW46YWRtaW4=".to_string()),
            Caller::Revoked => bearer(&self.revoked),
            Caller::Viewer => bearer(&self.viewer),
            Caller::Editor => bearer(&self.editor),
            Caller::Admin => bearer(&self.admin),
        }
    }

    fn role(c: Caller) -> Option<Role> {
        match c {
            Caller::Viewer => Some(Role::Viewer),
            Caller::Editor => Some(Role::Editor),
            Caller::Admin => Some(Role::Admin),
            _ => None,
        }
    }

    async fn call(&self, method: &str, template: &str, c: Caller) -> Answer {
        let uri = self.concrete(template);
        let m: Method = method.to_ascii_uppercase().parse().expect("a method");
        let body = match (method, template) {
            ("post", "/api/v1/horses") => {
                json!({"name": "New", "breed": "Arabian", "mass_kg": 400})
            }
            ("post", "/api/v1/tokens") => json!({"name": format!("made {c:?}"), "role": "viewer"}),
            ("post", "/api/v1/riders") => json!({"mass_kg": 45}),
            ("post", "/api/v1/riders/{id}/sessions") => json!({
                "horse_id": self.horse, "date": "2026-01-05", "minutes": 30, "outcome": 4
            }),
            ("patch", "/api/v1/riders/{id}") => json!({"name": format!("changed by {c:?}")}),
            ("patch", _) => json!({"notes": format!("changed by {c:?}")}),
            _ => json!({}),
        };
        let mut req = Request::builder().method(m.clone()).uri(&uri);
        if m != Method::GET && m != Method::DELETE {
            req = req.header(header::CONTENT_TYPE, "application/json");
        }
        if let Some(a) = self.authorization(c) {
            req = req.header(header::AUTHORIZATION, a);
        }
        let body = if m == Method::GET || m == Method::DELETE {
            Body::empty()
        } else {
            Body::from(body.to_string())
        };
        self.app.send_raw(req.body(body).expect("request")).await
    }
}

#[tokio::test]
async fn every_documented_operation_answers_every_kind_of_caller_as_the_issue_says() {
    let doc = openapi_json();
    let mut cells = 0;
    let mut operations = 0;
    for (template, item) in doc["paths"].as_object().expect("paths") {
        for method in item.as_object().expect("path item").keys() {
            operations += 1;
            let need = issue_says(method, template);
            let m: Method = method.to_ascii_uppercase().parse().expect("method");
            let table = required(&m, Some(template), &AuthConfig::default());
            assert_eq!(
                table,
                need.map_or(Access::Public, Access::Role),
                "the rule table disagrees with the issue for {method} {template}"
            );
            // A fresh service per operation, so that an allowed change (a delete) cannot
            // hide a refused one.
            let w = world().await;
            // Refused callers first, allowed ones after (they may change things).
            let mut callers = CALLERS.to_vec();
            callers.sort_by_key(|c| match (need, World::role(*c)) {
                (Some(n), Some(r)) if r >= n => 1,
                (None, _) => 1,
                _ => 0,
            });
            for c in callers {
                cells += 1;
                let before = w.app.fingerprint().await;
                let a = w.call(method, template, c).await;
                let what = format!("{method} {template} as {c:?}: {} {}", a.status, a.text());
                match (need, World::role(c)) {
                    (None, _) => {
                        assert!(a.status != 401 && a.status != 403, "public: {what}");
                    }
                    (Some(_), None) => {
                        a.problem(401);
                        let challenge = a.header("www-authenticate").unwrap_or_default();
                        assert!(
                            challenge.starts_with("Bearer"),
                            "{what}: challenge {challenge}"
                        );
                        if c != Caller::Nobody {
                            assert!(challenge.contains("invalid_token"), "{what}");
                        }
                        assert_eq!(
                            w.app.fingerprint().await,
                            before,
                            "refused but changed: {what}"
                        );
                    }
                    (Some(n), Some(r)) if r < n => {
                        let p = a.problem(403);
                        let detail = p["detail"].as_str().unwrap_or_default();
                        assert!(detail.contains(&format!("needs the {n} role")), "{what}");
                        assert_eq!(
                            w.app.fingerprint().await,
                            before,
                            "refused but changed: {what}"
                        );
                    }
                    (Some(_), Some(_)) => {
                        assert!(a.status != 401 && a.status != 403, "allowed: {what}");
                        assert!(a.status.as_u16() < 500, "{what}");
                    }
                }
            }
        }
    }
    assert!(operations >= 24, "only {operations} operations documented");
    assert_eq!(cells, operations * CALLERS.len());
    eprintln!(
        "access matrix: {operations} operations x {} callers = {cells} cells",
        CALLERS.len()
    );
}

#[tokio::test]
async fn allowed_changes_happen_and_a_revoked_token_stops_at_once() {
    let w = world().await;
    let a = w.call("delete", "/api/v1/horses/{id}", Caller::Admin).await;
    assert_eq!(a.status, 204, "{}", a.text());
    assert_eq!(w.app.count("horses").await, 0);
    // A token revoked through the API no longer works, on the very next request.
    let made = w.call("post", "/api/v1/tokens", Caller::Admin).await;
    assert_eq!(made.status, 201, "{}", made.text());
    let t = made.json();
    let text = t["token"].as_str().expect("the token's text");
    let req = |tok: &str| {
        Request::get("/api/v1/horses")
            .header(header::AUTHORIZATION, format!("Bearer {tok}"))
            .body(Body::empty())
            .expect("request")
    };
    assert_eq!(w.app.send_raw(req(text)).await.status, 200);
    let id = t["id"].as_str().expect("id");
    assert_eq!(
        w.app.delete(&format!("/api/v1/tokens/{id}")).await.status,
        204
    );
    w.app.send_raw(req(text)).await.problem(401);
}

#[tokio::test]
async fn the_openapi_document_says_which_operations_need_a_token() {
    let doc = openapi_json();
    assert_eq!(
        doc["components"]["securitySchemes"]["bearer"]["scheme"],
        "bearer"
    );
    for (template, item) in doc["paths"].as_object().expect("paths") {
        for (method, op) in item.as_object().expect("item") {
            let security = op["security"]
                .as_array()
                .expect("security on every operation");
            match issue_says(method, template) {
                None => assert_eq!(security, &vec![json!({})], "{method} {template}"),
                Some(role) => {
                    assert_eq!(
                        security,
                        &vec![json!({"bearer": []})],
                        "{method} {template}"
                    );
                    assert!(
                        op["responses"]["401"].is_object() && op["responses"]["403"].is_object()
                    );
                    let d = op["description"].as_str().unwrap_or_default();
                    assert!(d.contains(&format!("`{role}`")), "{method} {template}: {d}");
                }
            }
        }
    }
}

#[tokio::test]
async fn anonymous_and_unknown_routes() {
    let app = TestApp::new().await;
    // Public without a token.
    for uri in ["/healthz", "/readyz", "/openapi.json", "/docs/", "/login"] {
        let a = app
            .send_raw(Request::get(uri).body(Body::empty()).expect("r"))
            .await;
        // /readyz is 503 here: a TestApp runs no worker pool.
        assert!(
            a.status == 200 || uri == "/readyz",
            "{uri}: {} {}",
            a.status,
            a.text()
        );
        assert!(a.status != 401 && a.status != 403, "{uri}");
    }
    // /metrics needs a viewer unless configured public.
    let a = app
        .send_raw(Request::get("/metrics").body(Body::empty()).expect("r"))
        .await;
    a.problem(401);
    let open = TestApp::new().auth(|a| a.public_metrics = true).await;
    let a = open
        .send_raw(Request::get("/metrics").body(Body::empty()).expect("r"))
        .await;
    assert_eq!(a.status, 200);
    // An unknown API path: 401 for nobody, 404 for a viewer.
    let a = app
        .send_raw(
            Request::get("/api/v1/nothing")
                .body(Body::empty())
                .expect("r"),
        )
        .await;
    a.problem(401);
    let viewer = app.token(Role::Viewer).await;
    let a = app
        .send_raw(
            Request::get("/api/v1/nothing")
                .header(header::AUTHORIZATION, format!("Bearer {viewer}"))
                .body(Body::empty())
                .expect("r"),
        )
        .await;
    a.problem(404);
}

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

/// The new reading routes of issue 13 (history, comparison, the horse list's spreadsheet):
/// a viewer may read them, and none of them, nor the horse page, gives a viewer rider data;
/// a rider's record in a comparison needs an editor. Without a session, the pages send the
/// browser to sign in and the API answers 401.
#[tokio::test]
async fn viewers_read_histories_comparisons_and_the_spreadsheet_but_no_rider_data() {
    let w = world().await;
    let a = w
        .app
        .post_json(
            &format!("/api/v1/riders/{}/sessions", w.rider),
            &json!({"horse_id": w.horse, "date": "2026-01-05", "minutes": 30, "outcome": 2, "note": "too much movement"}),
        )
        .await;
    assert_eq!(a.status, 201, "{}", a.text());
    let get = |uri: String, auth: Option<String>| {
        let app = &w.app;
        async move {
            let mut req = Request::get(&uri).header(header::ACCEPT, "text/html");
            if let Some(a) = auth {
                req = req.header(header::AUTHORIZATION, a);
            }
            app.send_raw(req.body(Body::empty()).expect("r")).await
        }
    };
    let viewer = w.authorization(Caller::Viewer);
    for uri in [
        format!("/api/v1/horses/{}/history", w.horse),
        format!("/api/v1/horses/{}/history/plot.svg", w.horse),
        "/api/v1/horses.csv".to_string(),
        format!("/api/v1/compare/plot.svg?horses={}", w.horse),
        format!("/compare?horses={}", w.horse),
        format!("/horses/{}", w.horse),
    ] {
        let a = get(uri.clone(), viewer.clone()).await;
        assert_eq!(a.status, 200, "{uri}: {}", a.text());
        let text = a.text();
        for rider_data in [w.rider.as_str(), "too much movement", "Ridden by", "of 5 ("] {
            assert!(
                !text.contains(rider_data),
                "{uri} shows a viewer {rider_data:?}"
            );
        }
        let anonymous = get(uri.clone(), None).await;
        if uri.starts_with("/api/") {
            anonymous.problem(401);
        } else {
            assert_eq!(anonymous.status, StatusCode::SEE_OTHER, "{uri}");
        }
    }
    let with_rider = format!("/compare?horses={}&rider={}", w.horse, w.rider);
    assert_eq!(get(with_rider.clone(), viewer).await.status, 403);
    let editor = w.authorization(Caller::Editor);
    assert_eq!(get(with_rider, editor.clone()).await.status, 200);
    let page = get(format!("/horses/{}", w.horse), editor).await.text();
    assert!(page.contains("Ridden by 1 rider in 1 session."), "{page}");
}

async fn with_cookie(
    app: &TestApp,
    req: axum::http::request::Builder,
    cookie: &str,
    body: Body,
) -> Answer {
    app.send_raw(req.header(header::COOKIE, cookie).body(body).expect("r"))
        .await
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

#[tokio::test]
async fn tokens_are_managed_through_the_api_by_admins() {
    let app = TestApp::new().await;
    let a = app
        .post_json(
            "/api/v1/tokens",
            &json!({"name": "front desk", "role": "editor"}),
        )
        .await;
    assert_eq!(a.status, 201, "{}", a.text());
    assert_eq!(a.header("cache-control"), Some("no-store"));
    let t = a.json();
    super::api_helpers::assert_documented("POST", "/api/v1/tokens", 201, &t);
    assert_eq!(t["role"], "editor");
    let text = t["token"].as_str().expect("text");
    assert!(text.starts_with("hb_") && text.len() == 67, "{text}");
    // Listed without its text or hash.
    let list = app.get("/api/v1/tokens").await;
    assert_eq!(list.status, 200);
    super::api_helpers::assert_documented("GET", "/api/v1/tokens", 200, &list.json());
    assert!(!list.text().contains(text));
    assert!(!list.text().contains(&horseback::auth::secret::digest(text)));
    assert!(list.json()["items"]
        .as_array()
        .is_some_and(|i| i.iter().any(|x| x["name"] == "front desk")));
    // Same name again: 409; no name or a bad role: 422.
    app.post_json(
        "/api/v1/tokens",
        &json!({"name": "front desk", "role": "viewer"}),
    )
    .await
    .problem(409);
    app.post_json("/api/v1/tokens", &json!({"name": "  ", "role": "viewer"}))
        .await
        .problem(422);
    app.post_json("/api/v1/tokens", &json!({"name": "x", "role": "root"}))
        .await
        .problem(422);
    // Revoked: listed with revoked_at, and the name is free again.
    let id = t["id"].as_str().expect("id");
    assert_eq!(
        app.delete(&format!("/api/v1/tokens/{id}")).await.status,
        204
    );
    assert_eq!(
        app.delete(&format!("/api/v1/tokens/{id}")).await.status,
        204
    );
    app.delete(&format!("/api/v1/tokens/{}", uuid::Uuid::now_v7()))
        .await
        .problem(404);
    let list = app.get("/api/v1/tokens").await.json();
    let row = list["items"]
        .as_array()
        .expect("items")
        .iter()
        .find(|x| x["id"] == id)
        .cloned()
        .expect("listed");
    assert!(row["revoked_at"].is_string(), "{row}");
    let a = app
        .post_json(
            "/api/v1/tokens",
            &json!({"name": "front desk", "role": "viewer"}),
        )
        .await;
    assert_eq!(a.status, 201);
}

#[tokio::test]
async fn without_auth_everyone_is_an_admin_and_every_answer_says_so() {
    let app = TestApp::new().without_auth().await;
    let horse = app.horse("Open", "Arabian", 400.0).await;
    let a = app
        .send_raw(
            Request::delete(format!("/api/v1/horses/{horse}"))
                .body(Body::empty())
                .expect("r"),
        )
        .await;
    assert_eq!(a.status, 204);
    assert_eq!(a.header("x-horseback-auth"), Some("off"));
    let a = app
        .send_raw(Request::get("/healthz").body(Body::empty()).expect("r"))
        .await;
    assert_eq!(a.header("x-horseback-auth"), Some("off"));
    let a = app
        .send_raw(Request::get("/login").body(Body::empty()).expect("r"))
        .await;
    assert!(a.text().contains("Authentication is off"));
}

fn horseback(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_horseback"))
        .args(args)
        .output()
        .expect("run horseback")
}

/// Every byte of a database (main file and WAL) as lossy text.
fn db_text(db: &Path) -> String {
    let mut all = Vec::new();
    for suffix in ["", "-wal"] {
        let p = format!("{}{suffix}", db.display());
        if let Ok(b) = std::fs::read(&p) {
            all.extend(b);
        }
    }
    String::from_utf8_lossy(&all).into_owned()
}

#[test]
fn the_token_commands_print_the_text_once_and_store_only_its_hash() {
    let dir = tempfile::tempdir().expect("dir");
    let db = dir.path().join("t.db");
    let url = format!("sqlite://{}", db.display());
    let out = horseback(&[
        "token",
        "create",
        "--role",
        "editor",
        "--name",
        "ci",
        "--database-url",
        &url,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).expect("text");
    let token = stdout.trim();
    assert_eq!(stdout.lines().count(), 1);
    assert!(horseback::auth::secret::looks_like_token(token), "{stdout}");
    assert!(
        !String::from_utf8_lossy(&out.stderr).contains(token),
        "the text goes to stdout only"
    );
    assert!(
        !db_text(&db).contains(token),
        "the token's text is in the database file"
    );
    assert!(db_text(&db).contains(&horseback::auth::secret::digest(token)));

    let out = horseback(&[
        "token",
        "create",
        "--role",
        "viewer",
        "--name",
        "ci",
        "--database-url",
        &url,
    ]);
    assert_eq!(out.status.code(), Some(2), "a taken name is refused");
    assert!(out.stdout.is_empty());
    let out = horseback(&[
        "token",
        "create",
        "--role",
        "root",
        "--name",
        "x",
        "--database-url",
        &url,
    ]);
    assert_eq!(out.status.code(), Some(2));

    let out = horseback(&["token", "list", "--database-url", &url]);
    assert!(out.status.success());
    let list: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(list["items"][0]["name"], "ci");
    assert_eq!(list["items"][0]["role"], "editor");
    assert!(list["items"][0]["revoked_at"].is_null());
    assert!(!String::from_utf8_lossy(&out.stdout).contains(token));

    let out = horseback(&["token", "revoke", "ci", "--database-url", &url]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = horseback(&["token", "revoke", "ci", "--database-url", &url]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "no token not revoked is named ci any more"
    );
    let out = horseback(&["token", "list", "--database-url", &url]);
    let list: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert!(list["items"][0]["revoked_at"].is_string());
}

/// Start the binary on `db` with stderr to a file; returns the child, its address and
/// the stderr file's path.
pub(crate) fn spawn_logged(
    db: &Path,
    extra: &[&str],
) -> (std::process::Child, String, std::path::PathBuf) {
    let err_path = db.with_extension(format!("stderr{}", uuid::Uuid::new_v4().simple()));
    let err = std::fs::File::create(&err_path).expect("stderr file");
    let mut child = Command::new(env!("CARGO_BIN_EXE_horseback"))
        .args([
            "serve",
            "--database-url",
            &format!("sqlite://{}", db.display()),
            "--bind",
            "127.0.0.1:0",
            "--no-demo",
            "--workers",
            "1",
        ])
        .args(extra)
        .env_remove("RUST_LOG")
        .env_remove("HORSEBACK_LOG")
        .stdout(Stdio::piped())
        .stderr(Stdio::from(err))
        .spawn()
        .expect("start");
    let mut lines = BufReader::new(child.stdout.take().expect("stdout")).lines();
    let first = lines.next().expect("a first line").expect("text");
    let addr = first
        .strip_prefix("horseback listening on http://")
        .unwrap_or_else(|| panic!("the first stdout line is the address: {first}"))
        .to_string();
    std::thread::spawn(move || for _ in lines {});
    (child, addr, err_path)
}

pub(crate) fn stop(mut child: std::process::Child) {
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    for _ in 0..600 {
        if child.try_wait().expect("wait").is_some() {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
}

/// The first start's admin token, read from the private file it is written to when
/// stderr is not a terminal (here: a file), beside the database.
fn first_start_token(db: &Path) -> Option<String> {
    let path = db.with_file_name(format!("{}.admin-token", db.file_name()?.to_string_lossy()));
    let text = std::fs::read_to_string(path).ok()?;
    Some(text.trim().to_string()).filter(|t| !t.is_empty())
}

#[test]
fn the_first_start_writes_an_admin_token_to_a_private_file_and_no_secret_or_rider_detail_reaches_the_logs(
) {
    let dir = tempfile::tempdir().expect("dir");
    let db = dir.path().join("first.db");
    let (child, addr, err_path) = spawn_logged(&db, &["--log", "debug"]);
    // Wait for the token's file (written before serving). Up to 30 s: on a loaded 2-core
    // machine a first start (migrations, demo) took over 5 s.
    let mut admin = None;
    for _ in 0..3000 {
        admin = first_start_token(&db);
        if admin.is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let admin = admin.expect("the first start writes an admin token beside the database");
    let token_file = dir.path().join("first.db.admin-token");
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&token_file)
            .expect("the token file")
            .permissions()
            .mode();
        assert_eq!(
            mode & 0o777,
            0o600,
            "the token file is readable by its user only"
        );
    }
    let console = std::fs::read_to_string(&err_path).unwrap_or_default();
    assert!(
        console.contains(&token_file.display().to_string()),
        "stderr names the token's file:\n{console}"
    );
    let server = ServerAt { addr };
    let bearer = format!("Bearer {admin}");
    // 1. Sign in on the web page.
    let body = format!("token={admin}&next=%2F");
    let r = server.call(
        "POST",
        "/login",
        &[("Content-Type", "application/x-www-form-urlencoded")],
        body.as_bytes(),
    );
    assert_eq!(r.0, 303, "{}", r.2);
    let cookie =
        r.1.iter()
            .find(|(k, _)| k.eq_ignore_ascii_case("set-cookie"))
            .map(|(_, v)| v.clone())
            .expect("cookie");
    let session = cookie
        .split(';')
        .next()
        .expect("pair")
        .trim_start_matches("horseback_session=")
        .to_string();
    let csrf = horseback::auth::secret::csrf_for(&session);
    let r = server.call(
        "GET",
        "/api/v1/horses",
        &[("Cookie", &format!("horseback_session={session}"))],
        b"",
    );
    assert_eq!(r.0, 200);
    // 2. A token made through the API.
    let r = server.call(
        "POST",
        "/api/v1/tokens",
        &[
            ("Authorization", &bearer),
            ("Content-Type", "application/json"),
        ],
        br#"{"name": "log test", "role": "editor"}"#,
    );
    assert_eq!(r.0, 201, "{}", r.2);
    let made: Value = serde_json::from_str(&r.2).expect("JSON");
    let editor = made["token"].as_str().expect("text").to_string();
    // 3. A horse and an upload with the new token; a wrong token too.
    let r = server.call(
        "POST",
        "/api/v1/horses",
        &[
            ("Authorization", &format!("Bearer {editor}")),
            ("Content-Type", "application/json"),
        ],
        br#"{"name": "Logged", "breed": "Arabian", "mass_kg": 431.5}"#,
    );
    assert_eq!(r.0, 201, "{}", r.2);
    let horse: Value = serde_json::from_str(&r.2).expect("JSON");
    let csv = synth_csv(5, "Arabian", 431.5);
    let r = server.call(
        "POST",
        &format!(
            "/api/v1/horses/{}/trials?side=left",
            horse["id"].as_str().expect("id")
        ),
        &[
            ("Authorization", &format!("Bearer {editor}")),
            ("Content-Type", "text/csv"),
        ],
        csv.as_bytes(),
    );
    assert_eq!(r.0, 202, "{}", r.2);
    let wrong = format!("hb_{}", "7".repeat(64));
    let r = server.call(
        "GET",
        "/api/v1/horses",
        &[("Authorization", &format!("Bearer {wrong}"))],
        b"",
    );
    assert_eq!(r.0, 401);
    // 4. A match with a rider's details, through the session (CSRF header).
    let rider =
        br#"{"rider": {"mass_kg": 73.219, "height_m": 1.737}, "needs": {"max_load_ratio": 0.2}}"#;
    let r = server.call(
        "POST",
        "/api/v1/matches",
        &[
            ("Cookie", &format!("horseback_session={session}")),
            ("x-csrf-token", &csrf),
            ("Content-Type", "application/json"),
        ],
        rider,
    );
    assert_eq!(r.0, 200, "{}", r.2);
    // 5. A rider with a name, a mass and a session note; their match run and saved.
    let editor_auth = format!("Bearer {editor}");
    let json_as_editor = [
        ("Authorization", editor_auth.as_str()),
        ("Content-Type", "application/json"),
    ];
    let r = server.call(
        "POST",
        "/api/v1/riders",
        &json_as_editor,
        br#"{"name": "Zq. Xv.", "mass_kg": 47.318, "height_m": 1.389, "needs": {"max_load_ratio": 0.2}}"#,
    );
    assert_eq!(r.0, 201, "{}", r.2);
    let rider_id = serde_json::from_str::<Value>(&r.2).expect("JSON")["id"]
        .as_str()
        .expect("id")
        .to_string();
    let note = "trotted sideways at the gate";
    let body = json!({"horse_id": horse["id"], "date": "2026-01-05", "minutes": 35, "outcome": 2, "note": note});
    let r = server.call(
        "POST",
        &format!("/api/v1/riders/{rider_id}/sessions"),
        &json_as_editor,
        body.to_string().as_bytes(),
    );
    assert_eq!(r.0, 201, "{}", r.2);
    for uri in [
        format!("/api/v1/riders/{rider_id}/matches?save=true"),
        format!("/api/v1/riders/{rider_id}/matches"),
    ] {
        let r = server.call("POST", &uri, &json_as_editor, b"");
        assert!(r.0 == 200 || r.0 == 201, "{uri}: {} {}", r.0, r.2);
    }
    let r = server.call(
        "PATCH",
        &format!("/api/v1/riders/{rider_id}"),
        &json_as_editor,
        br#"{"name": "Zq. Xw."}"#,
    );
    assert_eq!(r.0, 200, "{}", r.2);
    for uri in [
        format!("/riders/{rider_id}"),
        format!("/api/v1/riders/{rider_id}/sessions.csv"),
    ] {
        let r = server.call("GET", &uri, &[("Authorization", editor_auth.as_str())], b"");
        assert_eq!(r.0, 200, "{uri}: {}", r.2);
    }
    // 6. Sign out.
    let r = server.call(
        "POST",
        "/logout",
        &[
            ("Cookie", &format!("horseback_session={session}")),
            ("Content-Type", "application/x-www-form-urlencoded"),
        ],
        format!("csrf_token={csrf}").as_bytes(),
    );
    assert_eq!(r.0, 303);
    stop(child);

    let stderr = std::fs::read_to_string(&err_path).expect("stderr");
    assert!(
        stderr.contains("DEBUG") || stderr.contains("debug"),
        "debug logs were on:\n{stderr}"
    );
    // stderr is not a terminal here: the admin token is on no line of it.
    assert!(
        !stderr.contains(&admin),
        "the admin token reached stderr:\n{stderr}"
    );
    // Without each line's own clock readings (its timestamp, `elapsed=`, `latency=`): a
    // time such as `09:53:51.737959Z` holds `1.737`, the rider's height, by chance.
    let timing = |w: &&str| {
        let clock =
            w.starts_with(|c: char| c.is_ascii_digit()) && w.contains('T') && w.ends_with('Z');
        clock
            || ["elapsed", "latency", "time.busy", "time.idle"]
                .iter()
                .any(|k| w.starts_with(k))
    };
    let logs: String = stderr
        .lines()
        .filter(|l| !l.contains(&admin))
        .map(|l| {
            l.split(' ')
                .filter(|w| !timing(w))
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect::<Vec<_>>()
        .join("\n");
    for (what, secret) in [
        ("the API-made token", editor.as_str()),
        ("a wrong token", wrong.as_str()),
        ("the session id", session.as_str()),
        ("the CSRF token", csrf.as_str()),
        ("the admin token", admin.as_str()),
        (
            "the admin token's hash",
            &horseback::auth::secret::digest(&admin),
        ),
        ("the rider's mass", "73.219"),
        ("the rider's height", "1.737"),
        ("a stored rider's name", "Zq. Xv."),
        ("a stored rider's new name", "Zq. Xw."),
        ("a stored rider's mass", "47.318"),
        ("a stored rider's height", "1.389"),
        ("a session's note", note),
    ] {
        assert!(
            !logs.contains(secret),
            "{what} appears in the logs:\n{logs}"
        );
    }
    assert!(
        logs.contains("token made"),
        "the logs do say what happened:\n{logs}"
    );
    assert!(
        logs.contains("rider added") && logs.contains("match saved") && logs.contains(&rider_id),
        "the rider's doings are logged by id:\n{logs}"
    );

    // A second start makes no token (the operator deleted the file, as told).
    std::fs::remove_file(&token_file).expect("delete the token's file");
    let (child, _, err2) = spawn_logged(&db, &["--log", "info"]);
    std::thread::sleep(Duration::from_millis(300));
    stop(child);
    let second = std::fs::read_to_string(&err2).expect("stderr");
    assert!(first_start_token(&db).is_none(), "{second}");
    assert!(!second.contains("admin-token"), "{second}");
}

#[test]
fn no_auth_says_loudly_that_it_is_on() {
    let dir = tempfile::tempdir().expect("dir");
    let db = dir.path().join("open.db");
    let (child, addr, err_path) = spawn_logged(&db, &["--no-auth", "--log", "warn"]);
    let server = ServerAt { addr };
    let r = server.call("GET", "/api/v1/horses", &[], b"");
    assert_eq!(r.0, 200);
    assert!(r
        .1
        .iter()
        .any(|(k, v)| k.eq_ignore_ascii_case("x-horseback-auth") && v == "off"));
    stop(child);
    let stderr = std::fs::read_to_string(&err_path).expect("stderr");
    assert!(stderr.contains("AUTHENTICATION IS OFF"), "{stderr}");
    assert!(
        first_start_token(&db).is_none() && !stderr.contains("admin-token"),
        "no token is made with auth off"
    );
}

#[test]
fn spawned_service_tests_get_a_token_and_anonymous_calls_are_refused() {
    let dir = tempfile::tempdir().expect("dir");
    let server = Server::start(&dir.path().join("s.db"), 1);
    assert_eq!(server.get("/api/v1/horses").status, 200);
    assert_eq!(
        server
            .request_as("GET", "/api/v1/horses", None, b"", &[])
            .status,
        401
    );
    server.terminate();
}

/// A bare HTTP/1.1 client (status, headers, body text).
pub(crate) struct ServerAt {
    pub(crate) addr: String,
}

impl ServerAt {
    pub(crate) fn call(
        &self,
        method: &str,
        path: &str,
        headers: &[(&str, &str)],
        body: &[u8],
    ) -> (u16, Vec<(String, String)>, String) {
        use std::io::Write;
        let mut s = std::net::TcpStream::connect(&self.addr).expect("connect");
        s.set_read_timeout(Some(Duration::from_secs(60)))
            .expect("timeout");
        let mut head = format!(
            "{method} {path} HTTP/1.1\r\nHost: {}\r\nConnection: close\r\nContent-Length: {}\r\n",
            self.addr,
            body.len()
        );
        for (k, v) in headers {
            head.push_str(&format!("{k}: {v}\r\n"));
        }
        head.push_str("\r\n");
        s.write_all(head.as_bytes()).expect("write");
        s.write_all(body).expect("write");
        let mut raw = Vec::new();
        s.read_to_end(&mut raw).expect("read");
        let text = String::from_utf8_lossy(&raw).into_owned();
        let (head, body) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
        let mut lines = head.lines();
        let status = lines
            .next()
            .and_then(|l| l.split(' ').nth(1))
            .and_then(|c| c.parse().ok())
            .expect("status");
        let headers = lines
            .filter_map(|l| l.split_once(':'))
            .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
            .collect();
        (status, headers, body.to_string())
    }
}

#[tokio::test]
async fn a_web_form_without_its_csrf_token_is_refused_and_changes_nothing() {
    let app = TestApp::new().await;
    let s = app.login_cookie(Role::Editor).await;
    let post = |uri: &str, content_type: &str, body: Vec<u8>| {
        let req = Request::post(uri).header(header::CONTENT_TYPE, content_type);
        with_cookie(&app, req, &s.cookie, Body::from(body))
    };
    let form = "application/x-www-form-urlencoded";
    let fields = "name=Web&breed=Arabian&mass_kg=400";
    let before = app.fingerprint().await;
    for body in [
        fields.to_string(),
        format!("{fields}&csrf_token="),
        format!("{fields}&csrf_token={}", "0".repeat(64)),
    ] {
        let a = post("/horses", form, body.clone().into_bytes()).await;
        assert_eq!(a.status, 403, "{body}: {}", a.text());
        assert_eq!(app.fingerprint().await, before, "{body}");
    }
    let a = post(
        "/horses",
        form,
        format!("{fields}&csrf_token={}", s.csrf).into_bytes(),
    )
    .await;
    assert!(a.status.as_u16() < 400, "{} {}", a.status, a.text());
    assert_eq!(app.count("horses").await, 1);
    // An upload form (multipart, checked by the page's handler) without the token.
    let horse: String = sqlx::query_scalar("SELECT id FROM horses")
        .fetch_one(&app.state.db)
        .await
        .expect("the horse");
    let before = app.fingerprint().await;
    let csv = synth_csv(3, "Arabian", 400.0);
    let (ct, body) =
        super::api_helpers::multipart("t.csv", "text/csv", csv.as_bytes(), &[("side", "left")]);
    let a = post(&format!("/horses/{horse}/upload"), &ct, body).await;
    assert_eq!(a.status, 403, "{}", a.text());
    assert_eq!(app.fingerprint().await, before);
    // A viewer's session may not post the editor's form at all.
    let v = app.login_cookie(Role::Viewer).await;
    let a = with_cookie(
        &app,
        Request::post("/horses").header(header::CONTENT_TYPE, form),
        &v.cookie,
        Body::from(format!("{fields}&csrf_token={}", v.csrf)),
    )
    .await;
    assert_eq!(a.status, 403);
    assert!(a.text().contains("needs the editor role"), "{}", a.text());
}
