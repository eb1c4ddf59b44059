//! Persistence: the database behind the service, SQLite or PostgreSQL, through sqlx only.
//!
//! One module per table group ([`horses`], [`trials`] with their uploads, [`results`] with
//! the fits, [`jobs`], …); each turns rows into the types the rest of the crate uses, so no
//! SQL lives outside this module. One SQL text serves both backends through sqlx's `Any`
//! driver; why, what it costs, and the portable forms used: docs/database.md. The schema is
//! `migrations/sqlite/` and `migrations/postgres/`, applied by [`migrate`] at start.
//!
//! SQLite habits: WAL journal, `foreign_keys = ON`, an explicit busy timeout, and
//! `synchronous = FULL` so that an upload answered 202 survives a power cut or `kill -9`.
//! Transactions that write begin with [`begin_write`]: `BEGIN IMMEDIATE` on SQLite (a
//! deferred transaction that reads first and writes later can fail with `SQLITE_BUSY`
//! whatever the busy timeout, when another connection wrote in between), and an advisory
//! lock on PostgreSQL, so write transactions run one at a time on both. No write
//! transaction is held across computation.
//!
//! Every write of data a user gave (an upload, a horse, a rider, a token, a deletion) runs
//! in [`begin_write`], which commits durably. Work the service redoes by itself when it is
//! lost (a job's claim or end, a stored result, the predictions) may run in
//! [`begin_write_derived`] or as a single statement, whose commit a power cut may undo
//! ([`Durability`]; docs/database.md, "Durability").

/// `sqlx::FromRow` for a row struct, each field read from the column of its name: what
/// sqlx's derive writes, without sqlx's `macros` feature (its proc macro
/// builds the drivers a second time; docs/PERFORMANCE.md, "CI"). A field is read as its
/// own type, or marked `: json` (a JSON TEXT column, [`json_column`]), `: flag` (an
/// INTEGER 0/1, [`flag_column`]), `: side` (a trial's side or none, [`side_column`]) or `: flatten` (a row struct of its own, from the same
/// row). The struct literal names every field, so a field left out does not compile.
macro_rules! from_row {
    ($t:ident { $($field:ident $(: $how:ident)?),* $(,)? }) => {
        impl<'r> sqlx::FromRow<'r, sqlx::any::AnyRow> for $t {
            fn from_row(row: &'r sqlx::any::AnyRow) -> Result<Self, sqlx::Error> {
                Ok(Self { $($field: from_row!(@read row, $field $(, $how)?)),* })
            }
        }
    };
    (@read $row:ident, $field:ident) => { sqlx::Row::try_get($row, stringify!($field))? };
    (@read $row:ident, $field:ident, json) => { $crate::db::json_column($row, stringify!($field))? };
    (@read $row:ident, $field:ident, flag) => { $crate::db::flag_column($row, stringify!($field))? };
    (@read $row:ident, $field:ident, side) => { $crate::db::side_column($row, stringify!($field))? };
    (@read $row:ident, $field:ident, flatten) => { sqlx::FromRow::from_row($row)? };
}

pub mod backup;
mod columns;
pub mod horse_changes;
pub mod horses;
pub mod imu_results;
pub mod jobs;
mod migrations;
pub mod predictions;
pub mod results;
pub mod rider_sessions;
pub mod riders;
mod rows;
pub mod saved_matches;
pub mod tokens;
pub mod trials;

pub(crate) use columns::{flag_column, json_column, json_text, side_column};
pub use columns::{real, side_text, Flag, JsonText, Real, NO_SIDE};
pub(crate) use rows::{optional_row, write_one};
pub use rows::{Page, StatusCounts};

use std::collections::HashMap;
use std::sync::{Arc, LazyLock, Mutex as StdMutex};
use std::time::Duration;

use sqlx::any::AnyPoolOptions;
use sqlx::{Any, AnyConnection, Transaction};
use time::format_description::BorrowedFormatItem;
use time::macros::format_description;
use time::OffsetDateTime;
use tokio::sync::OwnedMutexGuard;

/// The connection pool of either backend (sqlx's `Any` driver: one code path, the SQL text
/// written so that both SQLite and PostgreSQL take it; see docs/database.md).
pub type Pool = sqlx::AnyPool;

/// A write transaction ([`begin_write`]): sqlx's transaction, used as its connection
/// (`&mut **tx` in a function given `&mut Tx`), with this process's turn at the SQLite
/// file's write gate held until it ends ([`SqliteWriteGate`]).
pub struct Tx {
    tx: Transaction<'static, Any>,
    _turn: Option<OwnedMutexGuard<()>>,
}

impl Tx {
    /// A PostgreSQL transaction of derived work without the write lock (the job claim, which
    /// takes row locks instead: `jobs::claim`).
    pub(crate) async fn begin_unlocked_derived(pool: &Pool) -> Result<Tx, sqlx::Error> {
        Ok(Tx {
            tx: pool.begin_with(PG_DERIVED).await?,
            _turn: None,
        })
    }

    /// Commit, then give up the write gate's turn.
    pub async fn commit(self) -> Result<(), sqlx::Error> {
        self.tx.commit().await
    }

    /// Roll back, then give up the write gate's turn. (Dropping a `Tx` rolls back too.)
    pub async fn rollback(self) -> Result<(), sqlx::Error> {
        self.tx.rollback().await
    }
}

impl std::ops::Deref for Tx {
    type Target = AnyConnection;
    fn deref(&self) -> &AnyConnection {
        &self.tx
    }
}

impl std::ops::DerefMut for Tx {
    fn deref_mut(&mut self) -> &mut AnyConnection {
        &mut self.tx
    }
}

/// SQLite's writers in this process take turns at one gate per database file before
/// `BEGIN IMMEDIATE`, in the order they came (a fair async mutex), instead of meeting
/// SQLite's busy handler. That handler polls: a connection that finds the file locked sleeps
/// 1, 2, 5, 10, 15, 20, 25, 25, 25, 50, 50, then 100 ms between tries, so under load the
/// writers slept while the lock stood free. 1,000 uploads with fits made about 8,000 such
/// sleeps, and the server kept 1.2 of the 2 cores busy (docs/PERFORMANCE.md, "The SQLite
/// write gate").
///
/// The gate is for speed only; SQLite's lock still makes the writes safe. So a turn not
/// given within [`BUSY_TIMEOUT`] is not waited for further: the writer begins anyway and
/// meets the busy handler as before (a transaction held by mistake while its holder
/// writes again fails with `SQLITE_BUSY`, as it did, instead of hanging). Another process
/// on the same file (a CLI command, a backup) meets the busy handler too. An in-memory
/// database has one connection and no gate; PostgreSQL needs none: its advisory lock
/// queues the waiters in the server.
#[derive(Debug)]
struct SqliteWriteGate;

impl SqliteWriteGate {
    /// The gate of `pool`'s database file, or `None` when it needs none.
    fn of(pool: &Pool) -> Option<Arc<tokio::sync::Mutex<()>>> {
        static GATES: LazyLock<StdMutex<HashMap<String, Arc<tokio::sync::Mutex<()>>>>> =
            LazyLock::new(Default::default);
        let url = pool.connect_options().database_url.as_str().to_string();
        if Backend::of(pool) != Backend::Sqlite
            || url.contains(":memory:")
            || url.contains("mode=memory")
        {
            return None;
        }
        let mut gates = GATES
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        Some(gates.entry(url).or_default().clone())
    }

    /// This writer's turn at `gate`, or `None` when none came within [`BUSY_TIMEOUT`].
    async fn turn(gate: Option<Arc<tokio::sync::Mutex<()>>>) -> Option<OwnedMutexGuard<()>> {
        tokio::time::timeout(BUSY_TIMEOUT, gate?.lock_owned())
            .await
            .ok()
    }
}

/// Which database server is behind a pool.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    Sqlite,
    Postgres,
}

impl Backend {
    /// The backend a database URL names, or why it names none.
    pub fn of_url(url: &str) -> Result<Backend, String> {
        let scheme = url.split(':').next().unwrap_or("");
        match scheme {
            "sqlite" => Ok(Backend::Sqlite),
            "postgres" | "postgresql" => Ok(Backend::Postgres),
            _ => Err(format!(
                "the database URL `{}` names neither SQLite nor PostgreSQL: give `sqlite://FILE` \
                 (or `sqlite::memory:`) or `postgres://USER@HOST:PORT/DATABASE`",
                redact(url)
            )),
        }
    }

    /// The backend of a pool (its URL was checked by [`Backend::of_url`] in [`connect`]).
    pub fn of(pool: &Pool) -> Backend {
        Backend::of_url(pool.connect_options().database_url.as_str()).unwrap_or(Backend::Sqlite)
    }

    pub fn name(self) -> &'static str {
        match self {
            Backend::Sqlite => "SQLite",
            Backend::Postgres => "PostgreSQL",
        }
    }
}

/// A database URL without its password, for messages and logs.
pub fn redact(url: &str) -> String {
    let Some((scheme, rest)) = url.split_once("://") else {
        return url.to_string();
    };
    let authority_end = rest.find('/').unwrap_or(rest.len());
    match rest[..authority_end].rfind('@') {
        Some(at) => match rest[..at].split_once(':') {
            Some((user, _password)) => format!("{scheme}://{user}:***{}", &rest[at..]),
            None => url.to_string(),
        },
        None => url.to_string(),
    }
}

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

/// The SQLite settings of every connection (see the module doc): run by the pool on each new
/// connection, since the `Any` driver takes its options from the URL alone.
fn sqlite_pragmas(checkpoints: Checkpoints) -> String {
    let autocheckpoint = match checkpoints {
        Checkpoints::OnCommit => "",
        Checkpoints::InBackground => " PRAGMA wal_autocheckpoint = 0;",
    };
    format!(
        "PRAGMA journal_mode = WAL; PRAGMA foreign_keys = ON; \
         PRAGMA busy_timeout = {}; PRAGMA synchronous = FULL;{autocheckpoint}",
        BUSY_TIMEOUT.as_millis()
    )
}

/// Who copies a SQLite file's write-ahead log back into the database (a checkpoint).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Checkpoints {
    /// SQLite's default: the connection whose commit takes the log past 1,000 pages, within
    /// that commit. For short-lived processes (the CLI), whose last connection to close
    /// checkpoints what is left.
    OnCommit,
    /// A task of the pool's own, every [`CHECKPOINT_EVERY`], beside the writers
    /// (`horseback serve`). Within a commit the checkpoint delayed that writer and, through
    /// the write gate, every writer behind it: about 90 checkpoints, 2 s of page writes and
    /// fsyncs of the database file, in 1,000 uploads (docs/PERFORMANCE.md, "Checkpoints
    /// beside the writers"). A passive checkpoint takes no write lock, so the writers go on
    /// meanwhile.
    InBackground,
}

/// How often the background checkpoint of [`Checkpoints::InBackground`] runs. The log then
/// holds at most what the writers add in this time (about 5,000 pages a second at the most
/// measured, 20 MB), and a derived commit ([`Durability::Derived`]) waits at most this long
/// for the sync of the log that comes first in every checkpoint.
pub const CHECKPOINT_EVERY: Duration = Duration::from_millis(250);

/// Run a passive checkpoint of `pool`'s SQLite file every [`CHECKPOINT_EVERY`] until the
/// pool is closed. A failure (a full disk) is logged once, until a checkpoint succeeds
/// again; the log is kept meanwhile, and nothing committed is lost.
fn checkpoint_in_background(pool: Pool) {
    tokio::spawn(async move {
        let mut every = tokio::time::interval(CHECKPOINT_EVERY);
        every.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let mut failing = false;
        loop {
            every.tick().await;
            if pool.is_closed() {
                return;
            }
            match sqlx::query("PRAGMA wal_checkpoint(PASSIVE)")
                .execute(&pool)
                .await
            {
                Ok(_) => failing = false,
                Err(_) if pool.is_closed() => return,
                Err(e) if !failing => {
                    failing = true;
                    tracing::warn!(error = %e, "the database's write-ahead log could not be copied into the database file; it is kept, and the copy is tried again every {} ms", CHECKPOINT_EVERY.as_millis());
                }
                Err(_) => {}
            }
        }
    });
}

/// Open the database at `url`: SQLite (`sqlite://horseback.db`, `sqlite:///abs/path.db`,
/// `sqlite::memory:`; the file is created when missing) with the pragmas above, or
/// PostgreSQL (`postgres://user:password@host:port/database`; the database must exist).
///
/// An in-memory SQLite database exists per connection, so it gets a pool of exactly one
/// connection that is never recycled (else the data would vanish with it).
pub async fn connect(url: &str, max_connections: u32) -> Result<Pool, sqlx::Error> {
    connect_with(url, max_connections, Checkpoints::OnCommit).await
}

/// [`connect`], with SQLite's checkpoints made as `checkpoints` says (a server's pool:
/// [`Checkpoints::InBackground`]). PostgreSQL and in-memory databases have none to make.
pub async fn connect_with(
    url: &str,
    max_connections: u32,
    checkpoints: Checkpoints,
) -> Result<Pool, sqlx::Error> {
    sqlx::any::install_default_drivers();
    let backend = Backend::of_url(url).map_err(|e| sqlx::Error::Configuration(e.into()))?;
    let pool = match backend {
        Backend::Sqlite => {
            let in_memory = url.contains(":memory:") || url.contains("mode=memory");
            let url = sqlite_url_creating(url);
            let options = if in_memory {
                AnyPoolOptions::new()
                    .max_connections(1)
                    .min_connections(1)
                    .idle_timeout(None)
                    .max_lifetime(None)
            } else {
                AnyPoolOptions::new().max_connections(max_connections.max(1))
            };
            options
                .after_connect(move |conn, _| {
                    Box::pin(async move {
                        sqlx::Executor::execute(&mut *conn, sqlite_pragmas(checkpoints).as_str())
                            .await?;
                        Ok(())
                    })
                })
                .acquire_timeout(Duration::from_secs(30))
                .connect_lazy(&url)?
        }
        Backend::Postgres => AnyPoolOptions::new()
            .max_connections(max_connections.max(1))
            .acquire_timeout(Duration::from_secs(10))
            // A safety net for [`begin_write`]'s lock: no transaction of ours waits on
            // anything but the database, so a session idle inside one for a minute was
            // abandoned; the server ends it and its locks go.
            .after_connect(|conn, _| {
                Box::pin(async move {
                    sqlx::Executor::execute(
                        &mut *conn,
                        "SET idle_in_transaction_session_timeout = '60s'",
                    )
                    .await?;
                    Ok(())
                })
            })
            .connect_lazy(url)?,
    };
    // Connect once now, so that a wrong path, password or host fails the start.
    pool.acquire().await?;
    if checkpoints == Checkpoints::InBackground && SqliteWriteGate::of(&pool).is_some() {
        checkpoint_in_background(pool.clone());
    }
    Ok(pool)
}

/// A SQLite URL that creates its file when missing (`mode=rwc`) unless it names a mode.
fn sqlite_url_creating(url: &str) -> String {
    if url.contains(":memory:") || url.contains("mode=") {
        url.to_string()
    } else if url.contains('?') {
        format!("{url}&mode=rwc")
    } else {
        format!("{url}?mode=rwc")
    }
}

/// Apply the migrations this database has not seen: `migrations/sqlite/` or
/// `migrations/postgres/` (the same schema, each in its own dialect).
pub async fn migrate(pool: &Pool) -> Result<(), sqlx::migrate::MigrateError> {
    migrations::Embedded::of(Backend::of(pool))
        .migrator()
        .await?
        .run(pool)
        .await
}

/// The key of the one PostgreSQL advisory lock that write transactions take
/// ([`begin_write`]); any fixed number, "hb" in ASCII.
const WRITE_LOCK: i64 = 0x6862;

/// What a write transaction's commit must survive.
///
/// A process killed at any moment loses no commit of either kind. They differ at a power cut
/// or an operating system crash, which may undo the last [`Derived`](Durability::Derived)
/// commits, never a [`Full`](Durability::Full) one. Either backend keeps its commits in
/// order (SQLite's write-ahead log, PostgreSQL's), so a durable commit makes every earlier
/// one durable too, and what a power cut undoes is a few of the latest derived commits: the
/// database is as it was a moment before, consistent. The service then redoes that work by
/// itself: a job whose claim or end was undone is queued or running again and runs again
/// after its lease (`jobs::release_running`), with the same result; a recompute reruns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Durability {
    /// Data a user gave, answered as stored: on disk before the commit returns. SQLite
    /// `synchronous = FULL` (the WAL is synced at each commit); PostgreSQL's own setting
    /// (durable by default).
    Full,
    /// Work derived from stored data: SQLite `synchronous = NORMAL` (the WAL is synced at
    /// the next durable commit or checkpoint, not at this one); PostgreSQL
    /// `synchronous_commit = off` for this transaction. It saves the commit's fsync, about
    /// 2.5 ms on the machine of docs/PERFORMANCE.md, taken while holding the write lock.
    Derived,
}

/// How a derived PostgreSQL transaction begins (see [`Durability::Derived`]).
const PG_DERIVED: &str = "BEGIN; SET LOCAL synchronous_commit = off";

/// The statement that begins a write transaction on `backend` ([`begin_write`]; also
/// measured by benches/db_backends.rs). On SQLite it sets the connection's `synchronous`
/// first, since SQLite refuses to change it inside a transaction; every write transaction
/// sets it, so a connection's level is always the one its current writer asked for.
pub fn begin_write_statement(backend: Backend, durability: Durability) -> String {
    match (backend, durability) {
        (Backend::Sqlite, Durability::Full) => {
            "PRAGMA synchronous = FULL; BEGIN IMMEDIATE".to_string()
        }
        (Backend::Sqlite, Durability::Derived) => {
            "PRAGMA synchronous = NORMAL; BEGIN IMMEDIATE".to_string()
        }
        (Backend::Postgres, Durability::Full) => {
            format!("BEGIN; SELECT pg_advisory_xact_lock({WRITE_LOCK})")
        }
        (Backend::Postgres, Durability::Derived) => {
            format!("{PG_DERIVED}; SELECT pg_advisory_xact_lock({WRITE_LOCK})")
        }
    }
}

/// A write transaction that holds the write lock from its first statement (see the module
/// doc). On SQLite, `BEGIN IMMEDIATE`. On PostgreSQL, a transaction that first takes one
/// advisory lock, held to its end: write transactions then run one at a time, as on SQLite,
/// so the read-then-write steps inside them (is this upload a duplicate? is a recompute of
/// this breed already queued?) mean the same on both backends, across any number of nodes.
/// Single statements outside such a transaction (a heartbeat, a job's end) do not wait
/// for it. Its commit is durable ([`Durability::Full`]).
pub async fn begin_write(pool: &Pool) -> Result<Tx, sqlx::Error> {
    begin_write_as(pool, Durability::Full).await
}

/// [`begin_write`] for work the service redoes by itself when a power cut undoes it (a job
/// claimed or ended, a result stored): its commit does not wait for the disk
/// ([`Durability::Derived`]).
pub async fn begin_write_derived(pool: &Pool) -> Result<Tx, sqlx::Error> {
    begin_write_as(pool, Durability::Derived).await
}

async fn begin_write_as(pool: &Pool, durability: Durability) -> Result<Tx, sqlx::Error> {
    let statement = begin_write_statement(Backend::of(pool), durability);
    let mut attempts = 0;
    loop {
        // Begun in a task of its own, so that a caller dropped while the lock is awaited (a
        // client gone, a request timeout) cannot leave a transaction open on the server:
        // the task always ends with a `Tx`, and when nobody takes it, dropping it rolls the
        // transaction back before the connection is pooled again. Without this, PostgreSQL
        // granted the lock to a session whose caller had gone, and the connection went back
        // to the pool idle in that transaction, holding the lock: every later writer waited
        // for ever (found by scripts/soak.sh on PostgreSQL; tests/it/backends/).
        // The turn at the SQLite write gate is taken in the same task, so that it ends
        // with the transaction whoever is left to drop it.
        let begun = {
            let (pool, statement) = (pool.clone(), statement.clone());
            tokio::spawn(async move {
                let turn = SqliteWriteGate::turn(SqliteWriteGate::of(&pool)).await;
                let tx = pool.begin_with(statement).await?;
                Ok(Tx { tx, _turn: turn })
            })
        };
        let begun = begun
            .await
            .map_err(|e| sqlx::Error::Protocol(format!("beginning a write transaction: {e}")))?;
        match begun {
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
async fn discard_stuck_connections(pool: &Pool) {
    let mut held = Vec::new();
    while let Some(conn) = pool.try_acquire() {
        held.push(conn);
    }
    for mut conn in held {
        let stuck = matches!(
            sqlx::Connection::begin_with(&mut *conn, "BEGIN").await,
            Err(sqlx::Error::InvalidSavePointStatement)
        );
        if stuck {
            tracing::warn!("closing a database connection left in a failed transaction");
            let _ = sqlx::Connection::close(conn.detach()).await;
        }
    }
}

/// Is the database reachable? (`SELECT 1`.)
pub async fn ping(pool: &Pool) -> Result<(), sqlx::Error> {
    sqlx::query("SELECT 1").execute(pool).await.map(|_| ())
}

/// Whether an error may go away by itself (another writer held the lock too long, the disk
/// hiccuped, the pool was momentarily exhausted): worth retrying the work later.
pub fn is_transient(e: &sqlx::Error) -> bool {
    match e {
        sqlx::Error::Io(_) | sqlx::Error::PoolTimedOut | sqlx::Error::WorkerCrashed => true,
        sqlx::Error::Database(db)
            if db
                .try_downcast_ref::<sqlx::postgres::PgDatabaseError>()
                .is_some() =>
        {
            // serialization failure, deadlock, too many connections, the server shutting
            // down or starting, connection failures (class 08), out of disk or memory (53xxx)
            let code = db.code().unwrap_or_default();
            matches!(&*code, "40001" | "40P01" | "57P01" | "57P02" | "57P03")
                || code.starts_with("08")
                || code.starts_with("53")
        }
        sqlx::Error::Database(db) => {
            // SQLITE_BUSY (5), SQLITE_LOCKED (6), SQLITE_IOERR (10), SQLITE_FULL (13),
            // SQLITE_PROTOCOL (15); extended codes carry the primary code in the low byte.
            let code = db.code().and_then(|c| c.parse::<i64>().ok()).unwrap_or(0);
            matches!(code & 0xff, 5 | 6 | 10 | 13 | 15)
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests;
