//! The test databases: a SQLite file in the test's directory, or, when
//! `HORSEBACK_TEST_POSTGRES_URL` is set, a fresh schema of that PostgreSQL server per test.

/// The server the integration suite runs on: a SQLite file in `dir`, or, when
/// `HORSEBACK_TEST_POSTGRES_URL` names a PostgreSQL database (`.ci/run` starts one with
/// `scripts/pg_test_server.sh`), a new empty schema in it for this test alone. The same
/// tests then run on both backends (`cargo test --test it` twice).
pub async fn test_database_url(dir: &tempfile::TempDir) -> String {
    match postgres_base_url() {
        Some(base) => fresh_postgres_schema(&base).await,
        None => format!("sqlite://{}", dir.path().join("test.db").display()),
    }
}

/// In the PostgreSQL pass of the suite, say that this test is about SQLite alone (its
/// files, pragmas or error codes) and skip it: it ran in the SQLite pass. `true`: skip.
pub fn sqlite_only(what: &str) -> bool {
    if postgres_base_url().is_some() {
        eprintln!(
            "SKIP in the PostgreSQL pass: {what} is SQLite's alone (it runs in the SQLite pass)"
        );
        true
    } else {
        false
    }
}

/// `HORSEBACK_TEST_POSTGRES_URL`, when set and not empty.
pub fn postgres_base_url() -> Option<String> {
    std::env::var("HORSEBACK_TEST_POSTGRES_URL")
        .ok()
        .filter(|u| !u.trim().is_empty())
}

/// Make a schema with a fresh name in the database at `base`; the URL of a connection whose
/// `search_path` is that schema alone (so the migrations create their tables there).
pub async fn fresh_postgres_schema(base: &str) -> String {
    use sqlx::Connection;
    let schema = format!("t_{}", uuid::Uuid::new_v4().simple());
    let mut conn = sqlx::PgConnection::connect(base)
        .await
        .unwrap_or_else(|e| panic!("connect to HORSEBACK_TEST_POSTGRES_URL ({base}): {e}"));
    sqlx::query(&format!("CREATE SCHEMA {schema}"))
        .execute(&mut conn)
        .await
        .expect("create the test's schema");
    let _ = conn.close().await;
    let sep = if base.contains('?') { '&' } else { '?' };
    format!("{base}{sep}options=-c%20search_path%3D{schema}")
}
