//! Online backup and restore of the SQLite database.
//!
//! - [`backup`]: a consistent copy of a live database with `VACUUM INTO` (one read
//!   transaction: every row committed before it began, nothing half-written), written to a
//!   temporary file beside the target, checked with `PRAGMA integrity_check`, synced and
//!   renamed into place. An existing target is refused unless `force`.
//! - [`restore`]: a backup put back in place of a database. The backup is checked first
//!   (integrity, and that it is a horseback database); the target must not be open in a
//!   running server (leaving WAL mode needs the only connection, so a server's pool makes
//!   it fail with `SQLITE_BUSY`); the copy goes to a temporary file, is checked, synced and
//!   renamed over the target. The replaced database is kept beside it as
//!   `<name>.pre-restore-<unix seconds>`.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use super::Pool;
use sqlx::sqlite::SqliteConnectOptions;
use sqlx::{ConnectOptions, Connection, SqliteConnection};

/// Why a backup or a restore did not happen.
#[derive(Debug, thiserror::Error)]
pub enum BackupError {
    #[error("{0} exists already: choose another path, or pass --force to replace it")]
    Exists(PathBuf),
    #[error("{path} is not a usable backup: {reason}")]
    BadBackup { path: PathBuf, reason: String },
    #[error(
        "the database {0} is in use (a server is running on it?): stop the server, then restore"
    )]
    InUse(PathBuf),
    #[error("{0} is not a file database URL (sqlite://PATH): an in-memory database has nothing to back up or restore")]
    NotAFile(String),
    #[error("{what} {path}: {source}")]
    Io {
        what: &'static str,
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("database: {0}")]
    Db(#[from] sqlx::Error),
}

/// What a backup or a restore did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Report {
    pub path: PathBuf,
    pub bytes: u64,
    /// Rows per table in the written file.
    pub rows: Vec<(String, i64)>,
    /// The replaced database, kept (restore only).
    pub kept: Option<PathBuf>,
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ({} bytes, integrity ok",
            self.path.display(),
            self.bytes
        )?;
        for (t, n) in &self.rows {
            write!(f, ", {t} {n}")?;
        }
        write!(f, ")")?;
        if let Some(k) = &self.kept {
            write!(f, "; the replaced database is kept as {}", k.display())?;
        }
        Ok(())
    }
}

fn io(what: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> BackupError {
    let path = path.to_path_buf();
    move |source| BackupError::Io { what, path, source }
}

/// A temporary path beside `path` (same directory, so the rename is atomic).
fn temp_beside(path: &Path, tag: &str) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "horseback.db".to_string());
    path.with_file_name(format!(".{name}.{tag}-{}", uuid::Uuid::new_v4()))
}

/// The file of a `sqlite://` URL.
pub fn database_path(url: &str) -> Result<PathBuf, BackupError> {
    if url.contains(":memory:") || url.contains("mode=memory") {
        return Err(BackupError::NotAFile(url.to_string()));
    }
    let options = SqliteConnectOptions::from_str(url)?;
    Ok(options.get_filename().to_path_buf())
}

/// `PRAGMA integrity_check` of the file at `path` (opened read-only) and its row counts;
/// `Err` names what is wrong.
pub async fn check_file(path: &Path) -> Result<Vec<(String, i64)>, BackupError> {
    let bad = |reason: String| BackupError::BadBackup {
        path: path.to_path_buf(),
        reason,
    };
    if !path.is_file() {
        return Err(bad("no such file".to_string()));
    }
    let mut conn = SqliteConnectOptions::new()
        .filename(path)
        .read_only(true)
        .connect()
        .await
        .map_err(|e| bad(format!("cannot open it as SQLite: {e}")))?;
    let verdict: Vec<String> = sqlx::query_scalar("PRAGMA integrity_check")
        .fetch_all(&mut conn)
        .await
        .map_err(|e| bad(format!("integrity check failed to run: {e}")))?;
    if verdict != ["ok"] {
        return Err(bad(format!("integrity check: {}", verdict.join("; "))));
    }
    let rows = row_counts(&mut conn).await?;
    if !rows.iter().any(|(t, _)| t == "horses") || !rows.iter().any(|(t, _)| t == "trials") {
        return Err(bad(
            "it has no horses and trials tables: not a horseback database".to_string(),
        ));
    }
    conn.close().await?;
    Ok(rows)
}

async fn row_counts(conn: &mut SqliteConnection) -> Result<Vec<(String, i64)>, BackupError> {
    let tables: Vec<String> = sqlx::query_scalar(
        "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%' AND name NOT LIKE '_sqlx%' ORDER BY name",
    )
    .fetch_all(&mut *conn)
    .await?;
    let mut out = Vec::new();
    for t in tables {
        let n: i64 = sqlx::query_scalar(&format!(
            "SELECT count(*) FROM \"{}\"",
            t.replace('"', "\"\"")
        ))
        .fetch_one(&mut *conn)
        .await?;
        out.push((t, n));
    }
    Ok(out)
}

fn sync_file(path: &Path) -> Result<(), BackupError> {
    std::fs::File::open(path)
        .and_then(|f| f.sync_all())
        .map_err(io("syncing", path))
}

fn sync_dir(path: &Path) {
    // Best effort: makes the rename durable where the platform allows opening a directory.
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
}

/// A consistent copy of the database behind `pool` at `dest` (see the module doc).
pub async fn backup(pool: &Pool, dest: &Path, force: bool) -> Result<Report, BackupError> {
    if dest.exists() && !force {
        return Err(BackupError::Exists(dest.to_path_buf()));
    }
    let tmp = temp_beside(dest, "backup");
    let result = async {
        sqlx::query("VACUUM INTO ?")
            .bind(tmp.to_string_lossy().into_owned())
            .execute(pool)
            .await?;
        let rows = check_file(&tmp).await?;
        sync_file(&tmp)?;
        if dest.exists() && !force {
            return Err(BackupError::Exists(dest.to_path_buf()));
        }
        std::fs::rename(&tmp, dest).map_err(io("renaming the backup to", dest))?;
        sync_dir(dest);
        let bytes = std::fs::metadata(dest).map_err(io("reading", dest))?.len();
        Ok(Report {
            path: dest.to_path_buf(),
            bytes,
            rows,
            kept: None,
        })
    }
    .await;
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Fail with [`BackupError::InUse`] when another connection has the database at `path`
/// open: leaving WAL mode needs the only connection. Leaves the file in rollback-journal
/// mode (a server sets WAL again when it opens it), with its WAL checkpointed into it.
async fn ensure_unused(path: &Path) -> Result<(), BackupError> {
    let mut conn = SqliteConnectOptions::new()
        .filename(path)
        .busy_timeout(std::time::Duration::from_millis(200))
        .connect()
        .await?;
    let r = sqlx::query_scalar::<_, String>("PRAGMA journal_mode = DELETE")
        .fetch_one(&mut conn)
        .await;
    conn.close().await?;
    match r {
        Ok(mode) if mode.eq_ignore_ascii_case("delete") => Ok(()),
        Ok(_) => Err(BackupError::InUse(path.to_path_buf())),
        Err(sqlx::Error::Database(e))
            if e.code()
                .and_then(|c| c.parse::<i64>().ok())
                .map(|c| c & 0xff)
                == Some(5)
                || e.code()
                    .and_then(|c| c.parse::<i64>().ok())
                    .map(|c| c & 0xff)
                    == Some(6) =>
        {
            Err(BackupError::InUse(path.to_path_buf()))
        }
        Err(e) => Err(e.into()),
    }
}

/// Put the backup at `src` in place of the database at `database_url` (see the module doc).
pub async fn restore(src: &Path, database_url: &str) -> Result<Report, BackupError> {
    check_file(src).await?;
    let target = database_path(database_url)?;
    if target.exists() {
        ensure_unused(&target).await?;
    }
    let tmp = temp_beside(&target, "restore");
    let result = async {
        std::fs::copy(src, &tmp).map_err(io("copying the backup to", &tmp))?;
        let rows = check_file(&tmp).await?;
        sync_file(&tmp)?;
        let kept = if target.exists() {
            let secs = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0);
            let name = target
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let kept = target.with_file_name(format!("{name}.pre-restore-{secs}"));
            std::fs::copy(&target, &kept).map_err(io("keeping the replaced database as", &kept))?;
            Some(kept)
        } else {
            None
        };
        for suffix in ["-wal", "-shm", "-journal"] {
            let side = PathBuf::from(format!("{}{suffix}", target.display()));
            if side.exists() {
                std::fs::remove_file(&side).map_err(io("removing", &side))?;
            }
        }
        std::fs::rename(&tmp, &target).map_err(io("renaming the restored copy to", &target))?;
        sync_dir(&target);
        let bytes = std::fs::metadata(&target)
            .map_err(io("reading", &target))?
            .len();
        Ok(Report {
            path: target.clone(),
            bytes,
            rows,
            kept,
        })
    }
    .await;
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// `horseback backup PATH`: open the database at `database_url` (it may be in use by a
/// server) and back it up.
pub fn backup_blocking(
    database_url: &str,
    dest: &Path,
    force: bool,
) -> Result<Report, BackupError> {
    let path = database_path(database_url)?;
    if !path.is_file() {
        return Err(BackupError::Io {
            what: "opening the database",
            path,
            source: std::io::Error::from(std::io::ErrorKind::NotFound),
        });
    }
    runtime()?.block_on(async {
        let pool = super::connect(database_url, 1).await?;
        let r = backup(&pool, dest, force).await;
        pool.close().await;
        r
    })
}

/// `horseback restore PATH`.
pub fn restore_blocking(src: &Path, database_url: &str) -> Result<Report, BackupError> {
    runtime()?.block_on(restore(src, database_url))
}

fn runtime() -> Result<tokio::runtime::Runtime, BackupError> {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(io(
            "starting the async runtime for",
            Path::new("the backup"),
        ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_temporary_file_lies_beside_its_target() {
        let t = temp_beside(Path::new("/data/h.db"), "backup");
        assert_eq!(t.parent(), Some(Path::new("/data")));
        assert!(t
            .file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with(".h.db.backup-")));
    }

    #[test]
    fn an_in_memory_database_has_no_file() {
        assert!(matches!(
            database_path("sqlite::memory:"),
            Err(BackupError::NotAFile(_))
        ));
        assert_eq!(
            database_path("sqlite:///tmp/x.db").expect("a file URL"),
            PathBuf::from("/tmp/x.db")
        );
    }
}
