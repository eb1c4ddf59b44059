//! API tokens: `/api/v1/tokens` (admins make, list and revoke them) and `horseback token`
//! on the command line, which prints a token's text once and stores only its hash.

use std::path::Path;
use std::process::Command;

use serde_json::{json, Value};

use crate::api_helpers::TestApp;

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
    crate::api_helpers::assert_documented("POST", "/api/v1/tokens", 201, &t);
    assert_eq!(t["role"], "editor");
    let text = t["token"].as_str().expect("text");
    assert!(text.starts_with("hb_") && text.len() == 67, "{text}");
    // Listed without its text or hash.
    let list = app.get("/api/v1/tokens").await;
    assert_eq!(list.status, 200);
    crate::api_helpers::assert_documented("GET", "/api/v1/tokens", 200, &list.json());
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
