//! The schema's migrations, compiled into the binary: `migrations/sqlite/` and
//! `migrations/postgres/`, read by [`crate::db::migrate`] through sqlx's runtime
//! [`Migrator`].
//!
//! sqlx's `migrate!` macro would embed them too, but it lives behind the `macros` feature,
//! whose proc macro builds sqlx's drivers (and tokio, serde, regex, …) a second time for
//! the compiler; without it a cold build is shorter (docs/PERFORMANCE.md, "CI"). A
//! migration here is read exactly as `migrate!` and `Migrator::new(path)` read a file
//! (version and description from the name, `-- no-transaction` at the top, the checksum of
//! the text), so a database migrated by an earlier build sees the same checksums. The test
//! below fails when a file in the folders is not listed here.

use std::borrow::Cow;

use sqlx::error::BoxDynError;
use sqlx::migrate::{MigrateError, Migration, MigrationSource, MigrationType, Migrator};

use super::Backend;

/// A folder's migrations: file name and text, in version order.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Embedded(pub(crate) &'static [(&'static str, &'static str)]);

macro_rules! embed {
    ($dir:literal: $($file:literal),* $(,)?) => {
        Embedded(&[$(($file, include_str!(concat!("../../migrations/", $dir, "/", $file)))),*])
    };
}

/// `migrations/sqlite/`.
pub(crate) const SQLITE: Embedded = embed!("sqlite":
    "20250101000000_initial.sql",
    "20261214000002_auth.sql",
    "20261214000003_prediction_jobs.sql",
    "20261214000004_c3d_format.sql",
    "20261215000001_trial_prediction_input.sql",
    "20261216000001_centre_records.sql",
    "20261216090001_token_last_used.sql",
    "20261216170001_phone_recordings.sql",
    "20261217090001_recompute_touches.sql",
);

/// `migrations/postgres/`.
pub(crate) const POSTGRES: Embedded = embed!("postgres":
    "20261216120000_initial.sql",
    "20261216170001_phone_recordings.sql",
    "20261217090001_recompute_touches.sql",
    "20261222090001_lz4_toast.sql",
);

impl Embedded {
    /// The migrations of `backend`.
    pub(crate) fn of(backend: Backend) -> Embedded {
        match backend {
            Backend::Sqlite => SQLITE,
            Backend::Postgres => POSTGRES,
        }
    }

    /// The migrations as sqlx reads them from files.
    pub(crate) fn migrations(self) -> Result<Vec<Migration>, String> {
        self.0
            .iter()
            .map(|&(name, sql)| migration(name, sql))
            .collect()
    }

    /// The runtime migrator of these migrations.
    pub(crate) async fn migrator(self) -> Result<Migrator, MigrateError> {
        Migrator::new(self).await
    }
}

/// What [`MigrationSource::resolve`] answers (futures' `BoxFuture`, written out).
type Resolving = std::pin::Pin<
    Box<dyn std::future::Future<Output = Result<Vec<Migration>, BoxDynError>> + Send>,
>;

impl MigrationSource<'static> for Embedded {
    fn resolve(self) -> Resolving {
        Box::pin(async move { self.migrations().map_err(BoxDynError::from) })
    }
}

/// One migration from its file name (`<version>_<description>.sql`) and text, read as sqlx
/// reads a migration file.
fn migration(name: &str, sql: &'static str) -> Result<Migration, String> {
    let (version, rest) = name
        .split_once('_')
        .filter(|(_, rest)| rest.ends_with(".sql"))
        .ok_or_else(|| {
            format!("migration file `{name}`: expected `<version>_<description>.sql`")
        })?;
    let version: i64 = version.parse().map_err(|_| {
        format!("migration file `{name}`: the version `{version}` is not an integer")
    })?;
    let migration_type = MigrationType::from_filename(rest);
    let description = rest
        .trim_end_matches(migration_type.suffix())
        .replace('_', " ");
    Ok(Migration::new(
        version,
        Cow::Owned(description),
        migration_type,
        Cow::Borrowed(sql),
        sql.starts_with("-- no-transaction"),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn files_in(dir: &str) -> Vec<String> {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("migrations")
            .join(dir);
        let mut names: Vec<String> = std::fs::read_dir(&path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".sql"))
            .collect();
        names.sort();
        names
    }

    #[test]
    fn every_migration_file_is_embedded_in_version_order() {
        for (dir, embedded) in [("sqlite", SQLITE), ("postgres", POSTGRES)] {
            let listed: Vec<String> = embedded.0.iter().map(|(n, _)| n.to_string()).collect();
            assert_eq!(
                listed,
                files_in(dir),
                "src/db/migrations.rs must list every file of migrations/{dir}/, in order"
            );
        }
    }

    #[tokio::test]
    async fn the_embedded_migrations_read_as_sqlx_reads_the_folders() {
        for (dir, embedded) in [("sqlite", SQLITE), ("postgres", POSTGRES)] {
            let path = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("migrations")
                .join(dir);
            let from_files = Migrator::new(path).await.expect("the folder reads");
            let embedded = embedded.migrator().await.expect("the embedded set reads");
            let key = |m: &Migration| {
                (
                    m.version,
                    m.description.to_string(),
                    m.checksum.to_vec(),
                    m.no_tx,
                    m.migration_type,
                )
            };
            let a: Vec<_> = from_files.iter().map(key).collect();
            let b: Vec<_> = embedded.iter().map(key).collect();
            assert_eq!(a, b, "migrations/{dir}/");
        }
    }

    #[test]
    fn a_misnamed_migration_is_named_in_the_error() {
        let e = migration("initial.sql", "").unwrap_err();
        assert!(e.contains("`initial.sql`"), "{e}");
        let e = migration("v1_initial.sql", "").unwrap_err();
        assert!(e.contains("`v1`"), "{e}");
    }
}
