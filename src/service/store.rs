//! The database as a whole, for the command line: open and migrate it, name it without
//! its password, and copy a SQLite file out and back in (`horseback backup`, `restore`).
//! These are the storage layer's own operations, passed through so that the command line,
//! like the other front ends, reaches the database only through [`crate::service`].

pub use crate::db::backup::{backup_blocking, restore_blocking, BackupError};
pub use crate::db::{connect, migrate, redact, Backend};
