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

/// Standard gravity, m/s², as the help gives it: a mass of m kg weighs m × g newtons.
const G: f64 = 9.80665;

/// Every peak force a page sets beside a weight, "474 N, up to 7 % above `whose` (441 N) at
/// each step", as (peak, percent, weight) read from the page.
fn peaks_beside(html: &str, whose: &str) -> Vec<(f64, f64, f64)> {
    let text = html.replace("&#39;", "'").replace("&#x27;", "'");
    let marker = format!(" % above {whose} (");
    let number = |s: &str| -> f64 {
        s.replace(',', "")
            .parse()
            .unwrap_or_else(|_| panic!("not a number: {s:?}"))
    };
    text.match_indices(&marker)
        .map(|(at, _)| {
            let (head, percent) = text[..at].rsplit_once(" N, up to ").expect("a peak");
            let peak = head.rsplit([' ', '>']).next().expect("the peak's number");
            let weight = text[at + marker.len()..]
                .split_once(" N) at each step")
                .expect("the weight")
                .0;
            (number(peak), number(percent), number(weight))
        })
        .collect()
}

/// Checks each peak set beside the weight of `mass_kg` (shown with `decimals`): the weight
/// is m × g, the percentage (peak ÷ weight − 1) × 100 in whole percent. How many there are.
fn assert_peaks_beside_weight(html: &str, whose: &str, mass_kg: f64, decimals: i32) -> usize {
    let found = peaks_beside(html, whose);
    let w = mass_kg * G;
    let scale = 10f64.powi(decimals);
    for (peak, percent, weight) in &found {
        assert_eq!(
            *weight,
            (w * scale).round() / scale,
            "the weight of {mass_kg} kg"
        );
        assert_eq!(
            *percent,
            ((peak / w - 1.0) * 100.0).round(),
            "{peak} N above {w} N"
        );
        assert!(*percent > 0.0, "a peak above the weight");
    }
    found.len()
}

/// A share of the horse's mass written as a fraction ("0.231 of the horse's mass", "the
/// allowed 0.2") anywhere in `text`: the pages write it as a percentage.
fn fraction_of_the_horse(text: &str) -> Option<String> {
    let text = text.replace("&#39;", "'").replace("&#x27;", "'");
    for (at, _) in text.match_indices(" of the horse's mass") {
        let word = text[..at].rsplit([' ', '>', '(']).next().unwrap_or("");
        if word.contains('.') && word.parse::<f64>().is_ok() {
            return Some(format!("{word} of the horse's mass"));
        }
    }
    for (at, _) in text.match_indices("the allowed ") {
        let word = text[at + 12..].split([' ', '<', ')']).next().unwrap_or("");
        if word.parse::<f64>().is_ok() && !text[at + 12 + word.len()..].starts_with(" %") {
            return Some(format!("the allowed {word}"));
        }
    }
    None
}
