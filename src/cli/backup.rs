//! `horseback backup` and `restore`: a consistent copy of a SQLite database, and putting
//! one back.

use std::path::Path;

use super::CliError;
use crate::service::store::{self, Backend, BackupError};

/// `backup`: the database at `database_url` copied to `path`.
pub(super) fn backup(
    path: &Path,
    database_url: &str,
    force: bool,
    out: &mut Vec<u8>,
) -> Result<(), CliError> {
    sqlite_only_command("backup", database_url)?;
    let report = store::backup_blocking(database_url, path, force).map_err(backup_error)?;
    out.extend_from_slice(format!("backup written: {report}\n").as_bytes());
    Ok(())
}

/// `restore`: the backup at `path` put in place of the database at `database_url`.
pub(super) fn restore(path: &Path, database_url: &str, out: &mut Vec<u8>) -> Result<(), CliError> {
    sqlite_only_command("restore", database_url)?;
    let report = store::restore_blocking(path, database_url).map_err(backup_error)?;
    out.extend_from_slice(format!("restored: {report}\n").as_bytes());
    Ok(())
}

/// `backup` and `restore` copy a SQLite file; a PostgreSQL registry is backed up with the
/// server's own tools (README "Running a registry on PostgreSQL").
fn sqlite_only_command(what: &str, database_url: &str) -> Result<(), CliError> {
    match Backend::of_url(database_url) {
        Ok(Backend::Sqlite) => Ok(()),
        Ok(Backend::Postgres) => Err(CliError::Input(format!(
            "`horseback {what}` copies a SQLite database file; {} is PostgreSQL: use \
             `pg_dump --format=custom` to back it up and `pg_restore` to restore it \
             (README: Running a registry on PostgreSQL)",
            store::redact(database_url)
        ))),
        Err(e) => Err(CliError::Input(e)),
    }
}

/// A refused backup or restore is the user's to fix (status 2); a failure is status 1.
fn backup_error(e: BackupError) -> CliError {
    match e {
        BackupError::Exists(_)
        | BackupError::BadBackup { .. }
        | BackupError::InUse(_)
        | BackupError::NotAFile(_) => CliError::Input(e.to_string()),
        _ => CliError::Other(e.to_string()),
    }
}
