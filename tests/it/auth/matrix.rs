//! Who may call what: every operation of the OpenAPI document × every kind of caller
//! (nobody, a wrong or revoked token, another scheme, each role), the rule table checked
//! against the roles written out here, what the OpenAPI document says of each operation's
//! token, the public and unknown routes, and the reading routes that give a viewer no
//! rider data.

use axum::body::Body;
use axum::http::{header, Method, Request, StatusCode};
use horseback::auth::rules::{required, Access};
use horseback::auth::{AuthConfig, Role};
use serde_json::json;

use crate::api_helpers::{openapi_json, synth_csv, Answer, TestApp};

/// The role each documented operation needs, written out here (as docs/api.md, "Access",
/// states it) independently of `auth::rules` (which must agree): viewer reads, matches and runs the
/// stateless model endpoints; editor also creates and changes horses and uploads and
/// reprocesses trials; admin also deletes and manages tokens. `None`: public. Riders, their
/// matches and sessions are personal data: editor for everything, reading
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
        spare_token_id: spare.row.id.to_string(),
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

/// The reading routes of a centre's records (history, comparison, the horse list's spreadsheet):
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
