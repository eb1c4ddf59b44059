//! Helpers for the HTTP tests: a fresh service over a temporary SQLite file per test
//! (`TestApp`), requests through `oneshot`, synthetic trials in the three upload forms, the
//! database's row counts, and a check of JSON answers against the OpenAPI document.
//!
//! Access: every `TestApp` has an admin token made at set-up ([`TestApp::admin_token`]),
//! and [`TestApp::send`] (so `get`, `post_json`, …) adds it as `Authorization: Bearer …`
//! to a request that carries neither an `Authorization` nor a `Cookie` header.
//! [`TestApp::send_raw`] sends a request as it is (anonymous unless it says otherwise),
//! [`TestApp::token`] makes a token of a role, and [`TestApp::login_cookie`] signs in on
//! `/login` and returns the session's `Cookie` header and CSRF token for web-page tests.
//!
//! The check against the OpenAPI document is in `openapi.rs`, the test databases (a SQLite
//! file, or a fresh PostgreSQL schema when `HORSEBACK_TEST_POSTGRES_URL` is set) in
//! `databases.rs`; both are re-exported here.

#![allow(dead_code)]

mod databases;
mod openapi;

pub use databases::{fresh_postgres_schema, postgres_base_url, sqlite_only, test_database_url};
pub use openapi::{assert_documented, conforms, openapi_json};

use axum::body::Body;
use axum::http::{header, Method, Request, StatusCode};
use axum::Router;
use horseback::app::{ApiConfig, AppState};
use horseback::auth::{tokens, AuthConfig, Role, SESSION_COOKIE};
use horseback::jobs::{self, Queue, QueueConfig};
use horseback::router;
use horseback::synth::{generate, Platforms, SynthParams};
use serde_json::{json, Value};
use tower::ServiceExt;

/// A service over its own database file, removed with the value.
pub struct TestApp {
    pub state: AppState,
    pub router: Router,
    pub dir: tempfile::TempDir,
    /// The text of an admin token made at set-up (what `send` adds).
    pub admin_token: String,
}

/// A signed-in web session (see [`TestApp::login_cookie`]).
#[derive(Debug, Clone)]
pub struct WebSession {
    /// The value for a `Cookie` request header: `horseback_session=…`.
    pub cookie: String,
    /// The session's CSRF token: put it in every POST form's `csrf_token` field.
    pub csrf: String,
    /// The text of the token signed in with.
    pub token: String,
}

/// An answer, body read.
#[derive(Debug)]
pub struct Answer {
    pub status: StatusCode,
    pub headers: axum::http::HeaderMap,
    pub body: Vec<u8>,
}

impl Answer {
    pub fn json(&self) -> Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|e| {
            panic!(
                "body is not JSON ({e}): {}",
                String::from_utf8_lossy(&self.body)
            )
        })
    }

    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }

    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers.get(name).and_then(|v| v.to_str().ok())
    }

    /// Assert a problem+json answer with this status; returns the body.
    pub fn problem(&self, status: u16) -> Value {
        assert_eq!(
            self.status.as_u16(),
            status,
            "status; body: {}",
            self.text()
        );
        assert_eq!(
            self.header("content-type"),
            Some("application/problem+json"),
            "content type of a {status}; body: {}",
            self.text()
        );
        let p = self.json();
        assert_eq!(p["status"], status, "{p}");
        assert!(p["type"].as_str().is_some_and(|t| !t.is_empty()), "{p}");
        assert!(p["title"].as_str().is_some_and(|t| !t.is_empty()), "{p}");
        assert!(p["detail"].as_str().is_some_and(|t| !t.is_empty()), "{p}");
        p
    }
}

/// How a [`TestApp`] is made: `TestApp::new().await` for the defaults, or with closures that
/// change the queue's, the API's or access control's settings before it is built, in any
/// order: `TestApp::new().queue(|q| q.compute_slots = 1).without_auth().await`.
#[must_use = "a TestApp is made when the builder is awaited"]
pub struct TestAppBuilder {
    queue: QueueConfig,
    config: ApiConfig,
    auth: AuthConfig,
}

impl TestAppBuilder {
    pub fn queue(mut self, change: impl FnOnce(&mut QueueConfig)) -> Self {
        change(&mut self.queue);
        self
    }

    pub fn config(mut self, change: impl FnOnce(&mut ApiConfig)) -> Self {
        change(&mut self.config);
        self
    }

    pub fn auth(mut self, change: impl FnOnce(&mut AuthConfig)) -> Self {
        change(&mut self.auth);
        self
    }

    /// Authentication off (`--no-auth`).
    pub fn without_auth(self) -> Self {
        self.auth(|a| a.enabled = false)
    }

    pub async fn build(self) -> TestApp {
        TestApp::with_auth(self.queue, self.config, self.auth).await
    }
}

impl std::future::IntoFuture for TestAppBuilder {
    type Output = TestApp;
    type IntoFuture = std::pin::Pin<Box<dyn std::future::Future<Output = TestApp> + Send>>;

    fn into_future(self) -> Self::IntoFuture {
        Box::pin(self.build())
    }
}

impl TestApp {
    /// A service on a fresh database with the default settings, as built by awaiting this;
    /// [`TestAppBuilder`] changes them first.
    #[allow(clippy::new_ret_no_self)] // the builder is awaited into the app
    pub fn new() -> TestAppBuilder {
        TestAppBuilder {
            queue: QueueConfig::default(),
            config: ApiConfig::default(),
            auth: AuthConfig::default(),
        }
    }

    async fn with_auth(queue: QueueConfig, config: ApiConfig, auth: AuthConfig) -> TestApp {
        let dir = tempfile::tempdir().expect("a temporary directory");
        let url = test_database_url(&dir).await;
        let pool = horseback::db::connect(&url, 4)
            .await
            .expect("open the test database");
        horseback::db::migrate(&pool)
            .await
            .expect("migrate the test database");
        let admin_token = tokens::create(&pool, "test admin", Role::Admin)
            .await
            .expect("make the test's admin token")
            .token;
        let state = AppState::with_auth(pool, Queue::new(queue), config, auth);
        let router = router::app(state.clone());
        TestApp {
            state,
            router,
            dir,
            admin_token,
        }
    }

    /// The URL of this test's database (for the CLI).
    pub fn database_url(&self) -> String {
        self.state.db.connect_options().database_url.to_string()
    }

    /// Whether this test runs on PostgreSQL (`HORSEBACK_TEST_POSTGRES_URL` set).
    pub fn on_postgres(&self) -> bool {
        horseback::db::Backend::of(&self.state.db) == horseback::db::Backend::Postgres
    }

    /// Make a token with this role; returns its text.
    pub async fn token(&self, role: Role) -> String {
        let name = format!("test {role} {}", uuid::Uuid::new_v4());
        tokens::create(&self.state.db, &name, role)
            .await
            .expect("make a test token")
            .token
    }

    /// Sign in on `/login` with a new token of this role: the session's cookie and CSRF
    /// token, for tests of the web pages (`Cookie: {cookie}`, form field `csrf_token`).
    pub async fn login_cookie(&self, role: Role) -> WebSession {
        let token = self.token(role).await;
        let req = Request::post("/login")
            .header(header::CONTENT_TYPE, "application/x-www-form-urlencoded")
            .body(Body::from(format!("token={token}&next=%2F")))
            .expect("request");
        let a = self.send_raw(req).await;
        assert_eq!(a.status, StatusCode::SEE_OTHER, "sign in: {}", a.text());
        let set_cookie = a.header("set-cookie").expect("a session cookie");
        let cookie = set_cookie
            .split(';')
            .next()
            .expect("name=value first")
            .trim()
            .to_string();
        let id = cookie
            .strip_prefix(&format!("{SESSION_COOKIE}="))
            .expect("the session cookie's name");
        WebSession {
            csrf: horseback::auth::secret::csrf_for(id),
            cookie,
            token,
        }
    }

    /// Send `req` as the test's admin, unless it carries its own `Authorization` or
    /// `Cookie` header.
    pub async fn send(&self, mut req: Request<Body>) -> Answer {
        let h = req.headers();
        if !h.contains_key(header::AUTHORIZATION) && !h.contains_key(header::COOKIE) {
            let v = format!("Bearer {}", self.admin_token);
            req.headers_mut().insert(
                header::AUTHORIZATION,
                v.parse().expect("a token is a valid header value"),
            );
        }
        self.send_raw(req).await
    }

    /// Send `req` exactly as it is.
    pub async fn send_raw(&self, req: Request<Body>) -> Answer {
        let response = self
            .router
            .clone()
            .oneshot(req)
            .await
            .expect("the router is infallible");
        let status = response.status();
        let headers = response.headers().clone();
        let body = axum::body::to_bytes(response.into_body(), usize::MAX)
            .await
            .expect("read the body")
            .to_vec();
        Answer {
            status,
            headers,
            body,
        }
    }

    pub async fn get(&self, uri: &str) -> Answer {
        self.send(Request::get(uri).body(Body::empty()).expect("request"))
            .await
    }

    pub async fn delete(&self, uri: &str) -> Answer {
        self.send(Request::delete(uri).body(Body::empty()).expect("request"))
            .await
    }

    pub async fn post_json(&self, uri: &str, body: &Value) -> Answer {
        self.body(
            Method::POST,
            uri,
            "application/json",
            body.to_string().into_bytes(),
        )
        .await
    }

    pub async fn patch_json(&self, uri: &str, body: &Value) -> Answer {
        self.body(
            Method::PATCH,
            uri,
            "application/json",
            body.to_string().into_bytes(),
        )
        .await
    }

    pub async fn body(
        &self,
        method: Method,
        uri: &str,
        content_type: &str,
        body: Vec<u8>,
    ) -> Answer {
        let mut req = Request::builder().method(method).uri(uri);
        if !content_type.is_empty() {
            req = req.header(header::CONTENT_TYPE, content_type);
        }
        self.send(req.body(Body::from(body)).expect("request"))
            .await
    }

    /// `POST /api/v1/horses/{horse}/trials{query}` with `body` of type `ct`.
    pub async fn upload_trial(&self, horse: &str, query: &str, ct: &str, body: Vec<u8>) -> Answer {
        self.body(
            Method::POST,
            &format!("/api/v1/horses/{horse}/trials{query}"),
            ct,
            body,
        )
        .await
    }

    /// Create a horse; returns its id.
    pub async fn horse(&self, name: &str, breed: &str, mass_kg: f64) -> String {
        let a = self
            .post_json(
                "/api/v1/horses",
                &json!({"name": name, "breed": breed, "mass_kg": mass_kg}),
            )
            .await;
        assert_eq!(a.status, StatusCode::CREATED, "{}", a.text());
        a.json()["id"].as_str().expect("an id").to_string()
    }

    /// Store `n` horses straight into the database (no recompute queued), named
    /// "Horse 000", "Horse 001", …, of the breed `breed(i)`: lists long enough to page.
    pub async fn many_horses(&self, n: usize, breed: impl Fn(usize) -> &'static str) {
        for i in 0..n {
            horseback::db::horses::insert(
                &self.state.db,
                &horseback::db::horses::NewHorse {
                    name: format!("Horse {i:03}"),
                    breed: breed(i).into(),
                    mass_kg: 400.0 + i as f64 / 10.0,
                    height_m: None,
                    age_years: None,
                    sex: None,
                    notes: None,
                    demo: false,
                },
            )
            .await
            .expect("insert a horse");
        }
    }

    /// A fresh service with the demo set loaded and processed.
    pub async fn demo() -> TestApp {
        let app = TestApp::new().await;
        horseback::server::load_demo(&app.state)
            .await
            .expect("load the demo");
        app.run_jobs().await;
        app
    }

    /// Upload one synthetic trial of one side for `horse` (back sensors when `sensors`,
    /// light noise) and run the jobs it queues.
    pub async fn upload_synth(
        &self,
        horse: &str,
        seed: u64,
        breed: &str,
        mass_kg: f64,
        sensors: bool,
    ) {
        let mut p = SynthParams::new(seed, breed, mass_kg);
        p.noise_n = 1.0;
        p.sensors = sensors;
        self.upload_generated(horse, &p).await;
    }

    /// Upload the synthetic trial `p` describes for `horse` as CSV, run the jobs it queues,
    /// and return the trial's id.
    pub async fn upload_generated(&self, horse: &str, p: &SynthParams) -> String {
        let csv = generate(p).expect("synthetic trial").to_csv();
        let a = self
            .body(
                Method::POST,
                &format!("/api/v1/horses/{horse}/trials"),
                "text/csv",
                csv.into_bytes(),
            )
            .await;
        assert_eq!(a.status, StatusCode::ACCEPTED, "{}", a.text());
        let id = a.json()["trial_id"]
            .as_str()
            .expect("the trial's id")
            .to_string();
        self.run_jobs().await;
        id
    }

    /// Run every runnable job (trials, then the prediction recomputes they queue); returns
    /// how many trial jobs finished (done or failed) meanwhile.
    pub async fn run_jobs(&self) -> usize {
        let finished = || async {
            sqlx::query_scalar::<_, i64>(
                "SELECT count(*) FROM jobs WHERE trial_id IS NOT NULL AND status IN ('done', 'failed')",
            )
            .fetch_one(&self.state.db)
            .await
            .expect("count finished trial jobs")
        };
        let before = finished().await;
        jobs::run_until_idle(&self.state.db, &self.state.queue)
            .await
            .expect("run the jobs");
        (finished().await - before) as usize
    }

    /// Rows per table and a digest of the rows that handlers change, to show that a
    /// rejected request left the database as it was.
    pub async fn fingerprint(&self) -> Vec<(String, String)> {
        let db = &self.state.db;
        let mut out: Vec<(String, String)> = horseback::db::trials::table_counts(db)
            .await
            .expect("count rows")
            .into_iter()
            .map(|(t, n)| (t.to_string(), n.to_string()))
            .collect();
        // Each row as text, in id order, joined with commas (on both backends).
        for (name, sql) in [
            (
                "horses.rows",
                "SELECT id || name || CAST(mass_kg AS TEXT) || updated_at FROM horses ORDER BY id",
            ),
            (
                "trials.rows",
                "SELECT id || status || updated_at FROM trials ORDER BY id",
            ),
            ("jobs.rows", "SELECT id || status FROM jobs ORDER BY id"),
            (
                "tokens.rows",
                "SELECT id || name || role || coalesce(revoked_at, '-') FROM tokens ORDER BY id",
            ),
            // Not expires_at: any use of a session may slide it (at most once a minute).
            (
                "sessions.rows",
                "SELECT id_hash FROM sessions ORDER BY id_hash",
            ),
        ] {
            let rows: Vec<String> = sqlx::query_scalar(sql)
                .fetch_all(db)
                .await
                .expect("digest rows");
            out.push((name.to_string(), rows.join(",")));
        }
        out
    }

    pub async fn count(&self, table: &str) -> i64 {
        sqlx::query_scalar(&format!("SELECT count(*) FROM {table}"))
            .fetch_one(&self.state.db)
            .await
            .expect("count")
    }
}

/// A synthetic trial's CSV (single platform, back sensors, light noise).
pub fn synth_csv(seed: u64, breed: &str, mass_kg: f64) -> String {
    let mut p = SynthParams::new(seed, breed, mass_kg);
    p.noise_n = 1.0;
    generate(&p).expect("synthetic trial").to_csv()
}

/// A synthetic trial as the JSON upload form, `{"metadata": {...}, "columns": {...}}`.
pub fn synth_json(seed: u64, breed: &str, mass_kg: f64) -> Value {
    let mut p = SynthParams::new(seed, breed, mass_kg);
    p.platforms = Platforms::Two;
    let t = generate(&p).expect("synthetic trial");
    let columns: serde_json::Map<String, Value> = t
        .columns
        .iter()
        .map(|(n, v)| (n.clone(), json!(v)))
        .collect();
    json!({"metadata": {"side": "left", "condition": "loaded", "load_kg": 12}, "columns": columns})
}

/// A multipart form with a `file` part and text fields; returns (content type, body).
pub fn multipart(
    file_name: &str,
    file_type: &str,
    file: &[u8],
    fields: &[(&str, &str)],
) -> (String, Vec<u8>) {
    let boundary = "horseback-test-boundary-7f3a";
    let mut body = Vec::new();
    for (name, value) in fields {
        body.extend_from_slice(format!("--{boundary}\r\nContent-Disposition: form-data; name=\"{name}\"\r\n\r\n{value}\r\n").as_bytes());
    }
    body.extend_from_slice(
        format!("--{boundary}\r\nContent-Disposition: form-data; name=\"file\"; filename=\"{file_name}\"\r\nContent-Type: {file_type}\r\n\r\n")
            .as_bytes(),
    );
    body.extend_from_slice(file);
    body.extend_from_slice(format!("\r\n--{boundary}--\r\n").as_bytes());
    (format!("multipart/form-data; boundary={boundary}"), body)
}

/// A horse with one processed synthetic trial; returns (horse id, trial id, job id).
pub async fn horse_with_trial(app: &TestApp, name: &str) -> (String, String, String) {
    let id = app.horse(name, "Quarter Horse", 500.0).await;
    let (ct, body) = multipart(
        "walk.csv",
        "text/csv",
        synth_csv(21, "Quarter Horse", 500.0).as_bytes(),
        &[("side", "left"), ("condition", "loaded")],
    );
    let a = app
        .body(
            Method::POST,
            &format!("/api/v1/horses/{id}/trials"),
            &ct,
            body,
        )
        .await;
    assert_eq!(a.status, StatusCode::ACCEPTED, "{}", a.text());
    let j = a.json();
    app.run_jobs().await;
    (
        id,
        j["trial_id"].as_str().expect("trial id").to_string(),
        j["job_id"].as_str().expect("job id").to_string(),
    )
}

pub fn svg_doc(a: &Answer) -> roxmltree::Document<'_> {
    assert_eq!(a.status, StatusCode::OK, "{}", a.text());
    assert_eq!(a.header("content-type"), Some("image/svg+xml"));
    let text = std::str::from_utf8(&a.body).expect("UTF-8");
    roxmltree::Document::parse(text).expect("well-formed SVG")
}

pub fn class_texts(doc: &roxmltree::Document<'_>, class: &str) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.attribute("class") == Some(class))
        .flat_map(|g| g.descendants().filter(|n| n.has_tag_name("text")))
        .map(|n| n.text().unwrap_or("").to_string())
        .collect()
}
