//! The staff web pages through `oneshot` (src/web), a file per page or family of pages:
//! every page answers HTML with what it should show, values are escaped, forms show their
//! problems beside the fields or with the file's line and column and keep what was typed,
//! and every POST checks the CSRF token before it changes anything. The helpers here
//! serve the files of this folder.

mod all_pages;
mod breeds;
mod help;
mod horses;
mod match_page;
mod phone_upload;
mod plain_words;
mod records;
mod riders;
mod upload;
mod upload_bring;

use axum::body::Body;
use axum::http::{header, Method, Request};

use crate::api_helpers::{Answer, TestApp, WebSession};

fn is_html(a: &Answer) -> bool {
    a.header("content-type")
        .is_some_and(|c| c.starts_with("text/html"))
}

fn assert_page(a: &Answer, status: u16, needles: &[&str]) {
    assert_eq!(a.status.as_u16(), status, "status; body: {}", a.text());
    assert!(is_html(a), "not HTML: {:?}", a.header("content-type"));
    let text = a.text();
    for n in needles {
        assert!(text.contains(n), "the page lacks {n:?}:\n{text}");
    }
}

fn form(pairs: &[(&str, &str)]) -> Vec<u8> {
    let enc = |s: &str| {
        s.bytes()
            .map(|b| match b {
                b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' | b'~' => {
                    (b as char).to_string()
                }
                b' ' => "+".to_string(),
                b => format!("%{b:02X}"),
            })
            .collect::<String>()
    };
    pairs
        .iter()
        .map(|(k, v)| format!("{}={}", enc(k), enc(v)))
        .collect::<Vec<_>>()
        .join("&")
        .into_bytes()
}

async fn post_form(app: &TestApp, uri: &str, pairs: &[(&str, &str)]) -> Answer {
    let req = Request::builder()
        .method(Method::POST)
        .uri(uri)
        .header(header::CONTENT_TYPE, "application/x-www-form-urlencoded")
        .body(Body::from(form(pairs)))
        .expect("request");
    app.send(req).await
}

async fn post_multipart(app: &TestApp, uri: &str, body: (String, Vec<u8>)) -> Answer {
    let req = Request::builder()
        .method(Method::POST)
        .uri(uri)
        .header(header::CONTENT_TYPE, body.0)
        .body(Body::from(body.1))
        .expect("request");
    app.send(req).await
}

/// A page in a signed-in session.
async fn page(app: &TestApp, s: &WebSession, uri: &str) -> Answer {
    let req = Request::get(uri)
        .header(header::COOKIE, &s.cookie)
        .header(header::ACCEPT, "text/html")
        .body(Body::empty())
        .expect("request");
    app.send(req).await
}

/// An HTML answer with this status holding every needle.
fn html(a: &Answer, status: u16, needles: &[&str]) -> String {
    assert_eq!(a.status.as_u16(), status, "{}", a.text());
    assert!(
        a.header("content-type")
            .is_some_and(|c| c.starts_with("text/html")),
        "not HTML"
    );
    let text = a.text();
    for n in needles {
        assert!(text.contains(n), "the page lacks {n:?}:\n{text}");
    }
    text
}
