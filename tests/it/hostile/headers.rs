//! Request headers over 32 KiB in total, against the real binary over TCP.

use crate::service_helpers::Server;

/// Request headers over 32 KiB in total (`horseback::http::HEADER_LIMIT_BYTES`, counted
/// as sent: name, ": ", value, CRLF) answer 431 problem+json from the real server, whether
/// in one header or spread over many, before authentication; just under the limit passes.
#[test]
fn request_headers_over_32_kib_in_total_answer_431_over_tcp() {
    let dir = tempfile::tempdir().expect("temp dir");
    let server = Server::start(&dir.path().join("headers.db"), 1);
    let limit = 32 * 1024;
    // What the helper sends besides: Host, Connection, Content-Length and Authorization.
    let auth = format!("Bearer {}", server.token);
    let base = format!("host: {}\r\n", server.addr).len()
        + "connection: close\r\n".len()
        + "content-length: 0\r\n".len()
        + format!("authorization: {auth}\r\n").len();
    // One x-pad header making the total exactly `total` bytes.
    let pad = |total: usize| "a".repeat(total - base - "x-pad: \r\n".len());
    let many: Vec<(String, String)> = (0..40)
        .map(|i| (format!("x-pad-{i:02}"), "b".repeat(1000)))
        .collect();
    type Case<'a> = (&'a str, Vec<(String, String)>, u16);
    let cases: Vec<Case> = vec![
        ("exactly 32 KiB", vec![("x-pad".into(), pad(limit))], 200),
        ("one byte over", vec![("x-pad".into(), pad(limit + 1))], 431),
        (
            "one 200 KB header",
            vec![("x-pad".into(), "c".repeat(200_000))],
            431,
        ),
        ("40 headers of 1 KB", many, 431),
    ];
    for (what, extra, want) in cases {
        let mut headers: Vec<(&str, &str)> = vec![("Authorization", &auth)];
        headers.extend(extra.iter().map(|(k, v)| (k.as_str(), v.as_str())));
        let a = server.request_as("GET", "/api/v1/horses", None, b"", &headers);
        assert_eq!(a.status, want, "{what}: {}", a.text());
        if want == 431 {
            assert_eq!(
                a.header("content-type"),
                Some("application/problem+json"),
                "{what}"
            );
            let p = a.json();
            assert_eq!(
                p["type"], "urn:horseback:problem:headers-too-large",
                "{what}: {p}"
            );
            assert!(
                p["detail"].as_str().is_some_and(|d| d.contains("32768")),
                "{what}: {p}"
            );
        }
    }
    assert_eq!(
        server.get("/readyz").status,
        200,
        "the server is up after the large headers"
    );
}
