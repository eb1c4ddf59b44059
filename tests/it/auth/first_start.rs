//! The real binary's first start: the admin token it writes to a private file beside the
//! database, and logs (at debug level, through sign-in, tokens, uploads, matches and
//! riders) that carry no secret and no rider detail; spawned services get a token.

use std::time::Duration;

use serde_json::{json, Value};

use super::first_start_token;
use crate::api_helpers::synth_csv;
use crate::service_helpers::{spawn_logged, stop, Server, ServerAt};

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
