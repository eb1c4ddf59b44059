//! Framing protection and the content security policy: every answer (pages, the API, the
//! documentation, errors) carries them, and no template is left with an inline script,
//! style or event handler that the policy would block (the Chromium test checks that no
//! page logs a violation).

use axum::body::Body;
use axum::http::{header, Request};
use horseback::auth::Role;

use super::api_helpers::TestApp;

fn assert_protected(a: &super::api_helpers::Answer, what: &str) {
    let csp = a
        .header("content-security-policy")
        .unwrap_or_else(|| panic!("{what}: no CSP"));
    let directives: Vec<&str> = csp.split(';').map(str::trim).collect();
    for d in [
        "default-src 'self'",
        "frame-ancestors 'none'",
        "object-src 'none'",
        "base-uri 'none'",
    ] {
        assert!(
            directives.contains(&d),
            "{what}: the CSP {csp:?} lacks {d:?}"
        );
    }
    assert!(
        !csp.contains("unsafe-inline") && !csp.contains("unsafe-eval"),
        "{what}: {csp}"
    );
    assert_eq!(a.header("x-frame-options"), Some("DENY"), "{what}");
    assert_eq!(
        a.header("referrer-policy"),
        Some("strict-origin-when-cross-origin"),
        "{what}"
    );
    let permissions = a
        .header("permissions-policy")
        .unwrap_or_else(|| panic!("{what}: no Permissions-Policy"));
    assert!(
        permissions.contains("camera=()") && permissions.contains("geolocation=()"),
        "{what}: {permissions}"
    );
}

#[tokio::test]
async fn every_page_and_answer_forbids_framing_and_inline_code() {
    let app = TestApp::new().await;
    let horse = app.horse("Framed", "Arabian", 450.0).await;
    let session = app.login_cookie(Role::Admin).await;
    for uri in [
        "/login".to_string(),
        "/horses".to_string(),
        format!("/horses/{horse}"),
        format!("/horses/{horse}/upload"),
        "/match".to_string(),
        "/help".to_string(),
        "/no/such/page".to_string(),
        "/docs/".to_string(),
        "/static/style.css".to_string(),
    ] {
        let req = Request::get(&uri)
            .header(header::COOKIE, &session.cookie)
            .header(header::ACCEPT, "text/html")
            .body(Body::empty())
            .expect("request");
        let a = app.send_raw(req).await;
        assert_protected(&a, &uri);
    }
    for uri in [
        "/api/v1/horses",
        "/healthz",
        "/openapi.json",
        "/api/v1/nothing",
    ] {
        assert_protected(&app.get(uri).await, uri);
    }
    let anonymous = app
        .send_raw(
            Request::get("/api/v1/horses")
                .body(Body::empty())
                .expect("request"),
        )
        .await;
    assert_protected(&anonymous, "a 401");
}

#[test]
fn no_template_has_an_inline_script_style_or_event_handler() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("templates");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).expect("templates/") {
        let path = entry.expect("an entry").path();
        let text = std::fs::read_to_string(&path).expect("a template");
        let lower = text.to_ascii_lowercase();
        let name = path.display();
        for (i, _) in lower.match_indices("<script") {
            let tag = &lower[i..lower[i..].find('>').map_or(lower.len(), |e| i + e)];
            assert!(tag.contains(" src="), "{name}: an inline script: {tag}");
        }
        assert!(!lower.contains("<style"), "{name}: an inline <style>");
        assert!(
            !lower.contains(" style="),
            "{name}: an inline style attribute"
        );
        assert!(!lower.contains("javascript:"), "{name}: a javascript: URL");
        for attr in [
            " onclick=",
            " onload=",
            " onsubmit=",
            " onchange=",
            " oninput=",
            " onerror=",
        ] {
            assert!(
                !lower.contains(attr),
                "{name}: an inline event handler {attr}"
            );
        }
        seen += 1;
    }
    assert!(seen > 10, "{seen} templates read");
}
