//! Persistence: the SQLite database behind the service, through sqlx only.
//!
//! One module per table group ([`horses`], [`trials`] with their uploads, [`results`] with
//! the fits, [`jobs`]); each turns rows into the types the rest of the crate uses, so no SQL
//! lives outside this module. The schema is `migrations/`, applied by [`migrate`] at start.
//!
//! SQLite habits (STYLE.md): WAL journal, `foreign_keys = ON`, an explicit busy timeout, and
//! `synchronous = FULL` so that an upload answered 202 survives a power cut or `kill -9`.
//! Transactions that write begin with `BEGIN IMMEDIATE` ([`begin_write`]): a deferred
//! transaction that reads first and writes later can fail with `SQLITE_BUSY` whatever the
//! busy timeout, when another connection wrote in between. No write transaction is held
//! across computation.

pub mod backup;
pub mod horse_changes;
pub mod horses;
pub mod jobs;
pub mod predictions;
pub mod results;
pub mod rider_sessions;
pub mod riders;
pub mod saved_matches;
pub mod trials;
pub mod tokens;

use std::str::FromStr;
use std::time::Duration;

use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};
use sqlx::{Sqlite, SqlitePool, Transaction};
use time::format_description::BorrowedFormatItem;
use time::macros::format_description;
use time::OffsetDateTime;

/// How long a statement waits for another connection's write lock before failing with
/// `SQLITE_BUSY`. Writes here are short (one upload, one result), so 5 s is generous; a
/// job whose write still fails is retried ([`is_transient`]).
pub const BUSY_TIMEOUT: Duration = Duration::from_secs(5);

/// The timestamp format of every `*_at` column: RFC 3339, UTC, milliseconds, so that text
/// comparison is time comparison.
const TIMESTAMP: &[BorrowedFormatItem<'static>] =
    format_description!("[year]-[month]-[day]T[hour]:[minute]:[second].[subsecond digits:3]Z");

/// Now, as stored.
pub fn now() -> String {
    timestamp(OffsetDateTime::now_utc())
}

/// A time, as stored.
pub fn timestamp(t: OffsetDateTime) -> String {
    t.to_offset(time::UtcOffset::UTC)
        .format(TIMESTAMP)
        .expect("a UTC time always formats with a fixed description")
}

/// Open (creating it if missing) the database at `url` (`sqlite://horseback.db`,
/// `sqlite:///abs/path.db`, `sqlite::memory:`) with the pragmas above.
///
/// An in-memory database exists per connection, so it gets a pool of exactly one
/// connection that is never recycled (else the data would vanish with it).
pub async fn connect(url: &str, max_connections: u32) -> Result<SqlitePool, sqlx::Error> {
    let options = SqliteConnectOptions::from_str(url)?
        .create_if_missing(true)
        .journal_mode(SqliteJournalMode::Wal)
        .foreign_keys(true)
        .busy_timeout(BUSY_TIMEOUT)
        .synchronous(SqliteSynchronous::Full);
    let in_memory = url.contains(":memory:") || url.contains("mode=memory");
    let pool = if in_memory {
        SqlitePoolOptions::new()
            .max_connections(1)
            .min_connections(1)
            .idle_timeout(None)
            .max_lifetime(None)
    } else {
        SqlitePoolOptions::new().max_connections(max_connections.max(1))
    };
    pool.acquire_timeout(Duration::from_secs(30))
        .connect_with(options)
        .await
}

/// Apply the migrations in `migrations/` that this database has not seen.
pub async fn migrate(pool: &SqlitePool) -> Result<(), sqlx::migrate::MigrateError> {
    sqlx::migrate!("./migrations").run(pool).await
}

/// A write transaction that holds the write lock from its first statement (see the module
/// doc).
pub async fn begin_write(pool: &SqlitePool) -> Result<Transaction<'static, Sqlite>, sqlx::Error> {
    let mut attempts = 0;
    loop {
        match pool.begin_with("BEGIN IMMEDIATE").await {
            Err(sqlx::Error::InvalidSavePointStatement) if attempts < 3 => {
                attempts += 1;
                // The refused connection goes back to the pool in the background.
                tokio::time::sleep(Duration::from_millis(20)).await;
                discard_stuck_connections(pool).await;
            }
            r => return r,
        }
    }
}

/// Close the pooled connections that sqlx believes to be inside a transaction when none is
/// open. SQLite rolls a transaction back by itself after some errors (`SQLITE_FULL`,
/// `SQLITE_IOERR`); sqlx 0.8's ROLLBACK on drop then fails, its transaction depth stays
/// raised, and every later `BEGIN IMMEDIATE` on that connection fails with
/// `InvalidSavePointStatement` (found by the full-disk test, `tests/it/crash.rs`).
async fn discard_stuck_connections(pool: &SqlitePool) {
    let mut held = Vec::new();
    while let Some(conn) = pool.try_acquire() {
        held.push(conn);
    }
    for mut conn in held {
        let stuck = matches!(
            sqlx::Connection::begin_with(&mut *conn, "BEGIN DEFERRED").await,
            Err(sqlx::Error::InvalidSavePointStatement)
        );
        if stuck {
            tracing::warn!("closing a database connection left in a failed transaction");
            let _ = sqlx::Connection::close(conn.detach()).await;
        }
    }
}

/// Is the database reachable? (`SELECT 1`.)
pub async fn ping(pool: &SqlitePool) -> Result<(), sqlx::Error> {
    sqlx::query("SELECT 1").execute(pool).await.map(|_| ())
}

/// Whether an error may go away by itself (another writer held the lock too long, the disk
/// hiccuped, the pool was momentarily exhausted): worth retrying the work later.
pub fn is_transient(e: &sqlx::Error) -> bool {
    match e {
        sqlx::Error::Io(_) | sqlx::Error::PoolTimedOut | sqlx::Error::WorkerCrashed => true,
        sqlx::Error::Database(db) => {
            // SQLITE_BUSY (5), SQLITE_LOCKED (6), SQLITE_IOERR (10), SQLITE_FULL (13),
            // SQLITE_PROTOCOL (15); extended codes carry the primary code in the low byte.
            let code = db.code().and_then(|c| c.parse::<i64>().ok()).unwrap_or(0);
            matches!(code & 0xff, 5 | 6 | 10 | 13 | 15)
        }
        _ => false,
    }
}

/// One page of a list: `next` is the last id of this page when more may follow.
#[derive(Debug, Clone, PartialEq)]
pub struct Page<T> {
    pub items: Vec<T>,
    pub next: Option<String>,
}

impl<T> Page<T> {
    /// Cut `rows` (fetched with `limit + 1`) to `limit`, the extra row saying whether there
    /// is a next page.
    pub(crate) fn from_rows(mut rows: Vec<T>, limit: u32, id: impl Fn(&T) -> String) -> Self {
        let more = rows.len() > limit as usize;
        rows.truncate(limit as usize);
        let next = if more { rows.last().map(id) } else { None };
        Page { items: rows, next }
    }

    pub fn map<U>(self, f: impl FnMut(T) -> U) -> Page<U> {
        Page {
            items: self.items.into_iter().map(f).collect(),
            next: self.next,
        }
    }
}

/// Counts of trials (or jobs) by status.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, sqlx::FromRow)]
pub struct StatusCounts {
    pub queued: i64,
    pub running: i64,
    pub done: i64,
    pub failed: i64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_sort_as_text_in_time_order() {
        let a = OffsetDateTime::from_unix_timestamp(1_700_000_000).expect("valid");
        let b = a + time::Duration::milliseconds(1);
        let c = a + time::Duration::seconds(10);
        assert!(timestamp(a) < timestamp(b));
        assert!(timestamp(b) < timestamp(c));
        assert_eq!(timestamp(a), "2023-11-14T22:13:20.000Z");
    }

    #[test]
    fn page_keeps_limit_and_points_next_at_its_last_item() {
        let p = Page::from_rows(vec![1, 2, 3], 2, |x| x.to_string());
        assert_eq!(p.items, vec![1, 2]);
        assert_eq!(p.next.as_deref(), Some("2"));
        let p = Page::from_rows(vec![1, 2], 2, |x| x.to_string());
        assert_eq!(p.next, None);
    }
}
