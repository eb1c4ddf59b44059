//! What sqlx's `Any` driver costs (docs/database.md, "Measured"): the same SQL on the same
//! database through the crate's pool (`db::Pool`, an `AnyPool`) and through sqlx's native
//! pool of that backend.
//!
//! - **SQLite**, always: a temporary file with the crate's migrations and pragmas, 500 horses
//!   with 4 trials each (60 in criterion's test mode, as under `cargo test`). `AnyPool` against `SqlitePool`.
//! - **PostgreSQL**, when `HORSEBACK_BENCH_POSTGRES_URL` names a database (a fresh schema:
//!   `postgres://u:p@127.0.0.1:PORT/db?options=-c%20search_path%3Dbench`, emptied first).
//!   `AnyPool` against `PgPool`.
//!
//! Each backend runs three operations: one horse with its trial counts (the `GET
//! /horses/{id}` query); a page of 50; and a write transaction as the crate begins it
//! (`BEGIN IMMEDIATE`, or `BEGIN` with the advisory lock) that updates one row and commits.
//! The crate's own `db::horses::find` and `list` (the typed rows of `FromRow`) run beside
//! them. `cargo test --bench '*'` (.ci/run) runs each once.
//!
//! Run: `cargo bench --bench db_backends` (add the PostgreSQL URL for both backends).

use std::time::Duration;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use horseback::db::{self, horses, Backend};
use sqlx::postgres::PgPoolOptions;
use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};
use sqlx::{Database, Executor, Pool, Row};
use tokio::runtime::Runtime;

/// Horses in the measured database (60 in criterion's test mode, a single pass under
/// `cargo test`: enough for a page of 50).
fn horses_to_make() -> usize {
    if std::env::args().any(|a| a == "--bench") {
        500
    } else {
        60
    }
}
const TRIALS_PER_HORSE: usize = 4;

/// The query of one horse and its trial counts (as `db::horses::find`).
fn find_sql() -> String {
    format!("{} WHERE h.id = $1 GROUP BY h.id", horses::SELECT)
}

/// A page of 50 horses after a given id with their trial counts (as `db::horses::list`:
/// the page's ids first, then the counts).
fn page_sql() -> String {
    format!(
        "{} WHERE h.id IN (SELECT id FROM horses WHERE id > $1 ORDER BY id LIMIT 50) GROUP BY h.id ORDER BY h.id",
        horses::SELECT
    )
}

const UPDATE: &str = "UPDATE horses SET notes = $1 WHERE id = $2";

/// Read every column of a row as the crate's `Horse` holds it; the sum keeps the decode
/// from being optimised away.
fn decode<R: Row>(row: &R) -> f64
where
    for<'r> String: sqlx::Decode<'r, R::Database> + sqlx::Type<R::Database>,
    for<'r> f64: sqlx::Decode<'r, R::Database> + sqlx::Type<R::Database>,
    for<'r> i64: sqlx::Decode<'r, R::Database> + sqlx::Type<R::Database>,
    usize: sqlx::ColumnIndex<R>,
{
    let mut n = 0.0;
    for i in [0usize, 1, 2, 3, 10, 11] {
        n += row.get::<String, _>(i).len() as f64;
    }
    for i in [7usize, 8] {
        n += row.get::<Option<String>, _>(i).map_or(0, |s| s.len()) as f64;
    }
    n += row.get::<f64, _>(4);
    for i in [5usize, 6] {
        n += row.get::<Option<f64>, _>(i).unwrap_or(0.0);
    }
    for i in [9usize, 12, 13, 14, 15] {
        n += row.get::<i64, _>(i) as f64;
    }
    n
}

/// The three operations over one pool of either driver.
struct Ops<DB: Database> {
    pool: Pool<DB>,
    begin: String,
    find: String,
    page: String,
}

impl<DB: Database> Ops<DB>
where
    for<'q> <DB as Database>::Arguments<'q>: sqlx::IntoArguments<'q, DB>,
    for<'c> &'c mut <DB as Database>::Connection: Executor<'c, Database = DB>,
    for<'c> &'c Pool<DB>: Executor<'c, Database = DB>,
    for<'r> String: sqlx::Decode<'r, DB> + sqlx::Type<DB> + sqlx::Encode<'r, DB>,
    for<'r> &'r str: sqlx::Encode<'r, DB> + sqlx::Type<DB>,
    for<'r> f64: sqlx::Decode<'r, DB> + sqlx::Type<DB>,
    for<'r> i64: sqlx::Decode<'r, DB> + sqlx::Type<DB>,
    usize: sqlx::ColumnIndex<DB::Row>,
{
    /// The operations on `pool`, a pool of `backend`, beginning writes as the crate does.
    fn new(pool: Pool<DB>, backend: Backend) -> Self {
        Ops {
            pool,
            begin: db::begin_write_statement(backend, db::Durability::Full),
            find: find_sql(),
            page: page_sql(),
        }
    }

    async fn find(&self, id: &str) -> f64 {
        let row = sqlx::query(&self.find)
            .bind(id)
            .fetch_one(&self.pool)
            .await
            .expect("find");
        decode(&row)
    }

    async fn page(&self, after: &str) -> f64 {
        let rows = sqlx::query(&self.page)
            .bind(after)
            .fetch_all(&self.pool)
            .await
            .expect("page");
        assert_eq!(rows.len(), 50);
        rows.iter().map(decode).sum()
    }

    async fn write(&self, id: &str, notes: &str) {
        let mut conn = self.pool.acquire().await.expect("connection");
        conn.execute(self.begin.as_str()).await.expect("begin");
        sqlx::query(UPDATE)
            .bind(notes)
            .bind(id)
            .execute(&mut *conn)
            .await
            .expect("update");
        conn.execute("COMMIT").await.expect("commit");
    }

    /// Each operation through the crate's `AnyPool` on the same database, then through
    /// this native pool, and the crate's typed functions.
    fn bench(
        self,
        c: &mut Criterion,
        rt: &Runtime,
        label: &str,
        crate_pool: &db::Pool,
        ids: &[String],
    ) {
        let any = Ops::<sqlx::Any>::new(crate_pool.clone(), Backend::of(crate_pool));
        let mut group = c.benchmark_group(format!("db_{label}"));
        group
            .measurement_time(Duration::from_secs(3))
            .warm_up_time(Duration::from_millis(500));
        let mut i = 0usize;
        let mut next = || {
            i = (i + 7919) % ids.len();
            ids[i].as_str()
        };
        group.bench_function("find/any", |b| {
            b.iter(|| rt.block_on(any.find(black_box(next()))))
        });
        group.bench_function("find/native", |b| {
            b.iter(|| rt.block_on(self.find(black_box(next()))))
        });
        group.bench_function("find/crate_typed", |b| {
            b.iter(|| {
                rt.block_on(horses::find(
                    crate_pool,
                    &black_box(next()).parse().expect("a horse id"),
                ))
                .expect("find")
            })
        });
        let first = &ids[0];
        group.bench_function("page50/any", |b| {
            b.iter(|| rt.block_on(any.page(black_box(first))))
        });
        group.bench_function("page50/native", |b| {
            b.iter(|| rt.block_on(self.page(black_box(first))))
        });
        let after = uuid::Uuid::parse_str(first).ok();
        group.bench_function("page50/crate_typed", |b| {
            b.iter(|| {
                let filter = horses::HorseFilter {
                    after,
                    limit: 50,
                    ..Default::default()
                };
                rt.block_on(horses::list(crate_pool, black_box(&filter)))
                    .expect("list")
            })
        });
        group.bench_function("write_tx/any", |b| {
            b.iter(|| rt.block_on(any.write(next(), "any")))
        });
        group.bench_function("write_tx/native", |b| {
            b.iter(|| rt.block_on(self.write(next(), "native")))
        });
        group.finish();
    }
}

/// The crate's pool on `url`, migrated and filled; the ids of its horses, sorted.
async fn populate(url: &str) -> (db::Pool, Vec<String>) {
    let pool = db::connect(url, 4).await.expect("connect");
    if Backend::of(&pool) == Backend::Postgres {
        // The schema the URL names is made anew, so that each run starts empty; `public`
        // is left alone (give an empty database then).
        let path: String = sqlx::query_scalar("SELECT current_setting('search_path')")
            .fetch_one(&pool)
            .await
            .expect("search_path");
        let schema = path
            .split(',')
            .next()
            .unwrap_or("")
            .trim()
            .trim_matches('"')
            .to_string();
        if !schema.is_empty() && schema != "public" && !schema.starts_with('$') {
            let q =
                format!("DROP SCHEMA IF EXISTS \"{schema}\" CASCADE; CREATE SCHEMA \"{schema}\"");
            pool.execute(q.as_str()).await.expect("a fresh schema");
        }
    }
    db::migrate(&pool).await.expect("migrate");
    let count = horses_to_make();
    let mut ids = Vec::with_capacity(count);
    for i in 0..count {
        let horse = horses::insert(
            &pool,
            &horses::NewHorse {
                name: format!("Horse {i}"),
                breed: ["Haflinger", "Arab", "Paso Fino"][i % 3].to_string(),
                mass_kg: 400.0 + (i % 200) as f64,
                height_m: (i % 5 != 0).then_some(1.45 + (i % 30) as f64 * 0.01),
                age_years: Some((4 + i % 20) as f64),
                sex: Some("mare".into()),
                notes: (i % 2 == 0).then(|| "quiet, good with children".into()),
                demo: false,
            },
        )
        .await
        .expect("insert horse");
        ids.push(horse.id.to_string());
    }
    // Trials straight into the table (the upload path is benched elsewhere): statuses only.
    for (i, id) in ids.iter().enumerate() {
        for k in 0..TRIALS_PER_HORSE {
            let status = ["queued", "running", "done", "failed"][(i + k) % 4];
            insert_trial(&pool, id, i * TRIALS_PER_HORSE + k, status).await;
        }
    }
    ids.sort();
    (pool, ids)
}

/// One trial row with its upload (the columns the schema requires; see migrations/).
async fn insert_trial(pool: &db::Pool, horse: &str, n: usize, status: &str) {
    let id = uuid::Uuid::now_v7().to_string();
    let at = "2026-12-16T12:00:00.000000Z";
    let sha = format!("{n:064x}");
    let mut tx = db::begin_write(pool).await.expect("begin");
    sqlx::query(
        "INSERT INTO trials (id, horse_id, status, content_type, format, sha256, size_bytes, metadata_fields,
                             metadata, options, side, sample_rate_hz, row_count, warnings, created_at, updated_at)
         VALUES ($1, $2, $3, 'text/csv', 'csv', $4, 1000, '{}', '{}', '{}', 'left', 200.0, 1000, '[]', $5, $5)",
    )
    .bind(&id)
    .bind(horse)
    .bind(status)
    .bind(&sha)
    .bind(at)
    .execute(&mut *tx)
    .await
    .expect("insert trial");
    tx.commit().await.expect("commit");
}

fn backends(c: &mut Criterion) {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("bench.db");
    let (sqlite_any, ids) = rt.block_on(populate(&format!("sqlite://{}", file.display())));
    // The native pool on the same file with the crate's pragmas (db::connect).
    let native = rt.block_on(async {
        SqlitePoolOptions::new()
            .max_connections(4)
            .connect_with(
                SqliteConnectOptions::new()
                    .filename(&file)
                    .journal_mode(SqliteJournalMode::Wal)
                    .foreign_keys(true)
                    .busy_timeout(Duration::from_secs(5))
                    .synchronous(SqliteSynchronous::Full),
            )
            .await
            .expect("native sqlite pool")
    });
    Ops::new(native, Backend::Sqlite).bench(c, &rt, "sqlite", &sqlite_any, &ids);

    match std::env::var("HORSEBACK_BENCH_POSTGRES_URL") {
        Ok(url) if !url.is_empty() => {
            let (pg_any, ids) = rt.block_on(populate(&url));
            let native = rt
                .block_on(PgPoolOptions::new().max_connections(4).connect(&url))
                .expect("native postgres pool");
            Ops::new(native, Backend::Postgres).bench(c, &rt, "postgres", &pg_any, &ids);
        }
        _ => eprintln!(
            "db_backends: HORSEBACK_BENCH_POSTGRES_URL is not set: PostgreSQL is not measured"
        ),
    }
}

criterion_group!(benches, backends);
criterion_main!(benches);
