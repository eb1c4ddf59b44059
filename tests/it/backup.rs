//! `horseback backup` while a server writes, and `horseback restore`: the copy passes
//! `PRAGMA integrity_check` and holds every row committed before the backup began; a
//! restore refuses a damaged file and a database in use, and a server started on the
//! restored database serves the rows. On a PostgreSQL URL both say to use pg_dump.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use super::api_helpers::synth_csv;
use super::service_helpers::Server;

fn horseback(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_horseback"))
        .args(args)
        .env_remove("HORSEBACK_DATABASE_URL")
        .output()
        .expect("run horseback")
}

fn url(path: &Path) -> String {
    format!("sqlite://{}", path.display())
}

/// Trial ids in the database file (read-only), and its integrity verdict.
fn trial_ids(db: &Path) -> (BTreeSet<String>, String) {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    rt.block_on(async {
        let pool = horseback::db::connect(&url(db), 1).await.expect("open");
        let ids: Vec<String> = sqlx::query_scalar("SELECT id FROM trials")
            .fetch_all(&pool)
            .await
            .expect("trials");
        let ok: String = sqlx::query_scalar("PRAGMA integrity_check")
            .fetch_one(&pool)
            .await
            .expect("integrity");
        pool.close().await;
        (ids.into_iter().collect(), ok)
    })
}

fn upload(server: &Server, horse: &str, seed: u64) -> String {
    let a = server.request(
        "POST",
        &format!("/api/v1/horses/{horse}/trials"),
        Some("text/csv"),
        synth_csv(seed, "Quarter Horse", 500.0).as_bytes(),
    );
    assert_eq!(a.status, 202, "{}", a.text());
    a.json()["trial_id"].as_str().expect("id").to_string()
}

#[test]
fn a_backup_taken_while_the_server_writes_holds_every_committed_row_and_restores() {
    let dir = tempfile::tempdir().expect("temp dir");
    let db = dir.path().join("live.db");
    let server = Server::start(&db, 1);
    let horse = server.create_horse("Backup", "Quarter Horse", 500.0);
    let mut committed = BTreeSet::new();
    for seed in 0..4 {
        committed.insert(upload(&server, &horse, 700 + seed));
    }
    // Uploads keep arriving (and the worker keeps writing results) while the backup runs.
    let backup = dir.path().join("copy.db");
    let later = std::thread::scope(|scope| {
        let writer = scope.spawn(|| {
            (0..4)
                .map(|seed| upload(&server, &horse, 800 + seed))
                .collect::<Vec<_>>()
        });
        std::thread::sleep(Duration::from_millis(50));
        let out = horseback(&[
            "backup",
            backup.to_str().expect("path"),
            "--database-url",
            &url(&db),
        ]);
        assert!(
            out.status.success(),
            "backup failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            String::from_utf8_lossy(&out.stdout).contains("integrity ok"),
            "{}",
            String::from_utf8_lossy(&out.stdout)
        );
        writer.join().expect("writer")
    });
    let (in_copy, verdict) = trial_ids(&backup);
    assert_eq!(verdict, "ok");
    let first = dir.path().join("first.db");
    std::fs::copy(&backup, &first).expect("keep the first backup");
    assert!(
        committed.is_subset(&in_copy),
        "the backup lacks trials committed before it began: {:?}",
        committed.difference(&in_copy).collect::<Vec<_>>()
    );
    assert!(
        in_copy.len() <= committed.len() + later.len(),
        "the backup has trials nobody uploaded"
    );

    // An existing file is refused without --force, replaced with it.
    let again = horseback(&[
        "backup",
        backup.to_str().expect("path"),
        "--database-url",
        &url(&db),
    ]);
    assert_eq!(
        again.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    let forced = horseback(&[
        "backup",
        backup.to_str().expect("path"),
        "--database-url",
        &url(&db),
        "--force",
    ]);
    assert!(
        forced.status.success(),
        "{}",
        String::from_utf8_lossy(&forced.stderr)
    );
    let (after_force, _) = trial_ids(&backup);
    assert_eq!(
        after_force.len(),
        committed.len() + later.len(),
        "a forced backup is a fresh copy"
    );

    // A restore onto the database the server has open is refused, and changes nothing.
    let refused = horseback(&[
        "restore",
        backup.to_str().expect("path"),
        "--database-url",
        &url(&db),
    ]);
    assert_eq!(
        refused.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&refused.stderr)
    );
    assert!(String::from_utf8_lossy(&refused.stderr).contains("in use"));
    assert!(server.terminate().success());

    // A damaged backup is refused before anything is touched.
    let damaged = dir.path().join("damaged.db");
    let mut bytes = std::fs::read(&backup).expect("read backup");
    for b in bytes.iter_mut().skip(4096).take(4096) {
        *b = 0xA5;
    }
    std::fs::write(&damaged, &bytes).expect("write damaged");
    let target = dir.path().join("restored.db");
    let bad = horseback(&[
        "restore",
        damaged.to_str().expect("path"),
        "--database-url",
        &url(&target),
    ]);
    assert_eq!(
        bad.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
    assert!(!target.exists(), "a refused restore wrote the target");
    let not_db = dir.path().join("notes.txt");
    std::fs::write(&not_db, "not a database").expect("write");
    let bad = horseback(&[
        "restore",
        not_db.to_str().expect("path"),
        "--database-url",
        &url(&target),
    ]);
    assert_eq!(bad.status.code(), Some(2));

    // The first backup (4 + what the writer committed before it) restored over the live
    // database, which by now has all 8: the server started on it serves the backup's rows.
    let ok = horseback(&[
        "restore",
        first.to_str().expect("path"),
        "--database-url",
        &url(&db),
    ]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    assert!(String::from_utf8_lossy(&ok.stdout).contains("pre-restore"));
    let server = Server::start(&db, 1);
    let page = server
        .get(&format!("/api/v1/horses/{horse}/trials?limit=500"))
        .json();
    let served: BTreeSet<String> = page["items"]
        .as_array()
        .expect("items")
        .iter()
        .map(|t| t["id"].as_str().expect("id").to_string())
        .collect();
    assert_eq!(
        served, in_copy,
        "the restored database serves the backup's trials"
    );
    // Its unfinished jobs run on.
    let start = Instant::now();
    loop {
        let h = server.get(&format!("/api/v1/horses/{horse}")).json();
        if h["summary"]["trials"]["done"].as_u64() == Some(served.len() as u64) {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "{}",
            h["summary"]
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(server.terminate().success());
    let (_, verdict) = trial_ids(&db);
    assert_eq!(verdict, "ok");
}

/// `horseback backup` and `restore` copy a SQLite file; on a PostgreSQL URL they say to use
/// pg_dump and pg_restore, and touch nothing.
#[test]
fn backup_and_restore_of_a_postgres_registry_point_to_pg_dump() {
    let dir = tempfile::tempdir().expect("temp dir");
    let dest = dir.path().join("copy.db");
    for args in [
        vec!["backup".to_string(), dest.display().to_string()],
        vec!["restore".to_string(), dest.display().to_string()],
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_horseback"))
            .args(&args)
            .args([
                "--database-url",
                "postgres://horseback:secret@127.0.0.1:1/horseback",
            ])
            .output()
            .expect("run horseback");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?}: {err}");
        assert!(
            err.contains("pg_dump") && err.contains("PostgreSQL"),
            "{err}"
        );
        assert!(!err.contains("secret"), "the password is not echoed: {err}");
        assert!(!dest.exists());
    }
}
