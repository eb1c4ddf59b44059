//! Access: who may call what, signing in and out, tokens through the API and the command
//! line, the first start's admin token, `--no-auth`, CSRF on every session write, the
//! brake on failed sign-ins, the cache of verified tokens, and when tokens and sessions
//! were last used.

mod brake;
mod cache;
mod csrf;
mod first_start;
mod matrix;
mod no_auth;
mod sessions;
mod tokens;
mod usage;

use std::path::Path;

use axum::body::Body;
use axum::http::header;

use crate::api_helpers::{Answer, TestApp};

async fn with_cookie(
    app: &TestApp,
    req: axum::http::request::Builder,
    cookie: &str,
    body: Body,
) -> Answer {
    app.send_raw(req.header(header::COOKIE, cookie).body(body).expect("r"))
        .await
}

/// The first start's admin token, read from the private file it is written to when
/// stderr is not a terminal (here: a file), beside the database.
fn first_start_token(db: &Path) -> Option<String> {
    let path = db.with_file_name(format!("{}.admin-token", db.file_name()?.to_string_lossy()));
    let text = std::fs::read_to_string(path).ok()?;
    Some(text.trim().to_string()).filter(|t| !t.is_empty())
}
