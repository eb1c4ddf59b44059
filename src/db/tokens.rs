//! The `tokens` and `sessions` tables (migration `20261214000002_auth.sql`): API tokens by
//! the hash of their text, and the web sessions signed in with them. Secrets never reach
//! this module; callers pass their SHA-256 (`crate::auth::secret::digest`).
//!
//! Revocations are counted ([`revocations`]), so that the tokens verified and kept in
//! memory (`crate::auth::tokens::TokenCache`) are dropped as soon as any token is revoked
//! in this process; on PostgreSQL a revocation is also announced to every node
//! ([`REVOKED_CHANNEL`], [`listen_for_revocations`]).

use crate::domain::TokenId;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::db::Pool;

use super::{begin_write, now, Backend};

/// The PostgreSQL channel on which a revocation is announced (its payload: the token id).
pub const REVOKED_CHANNEL: &str = "horseback_token_revoked";

/// Revocations seen by this process: made here, or announced by another node.
static REVOCATIONS: AtomicU64 = AtomicU64::new(0);

/// The count of revocations this process has seen so far: a token verified before it
/// changed may have been revoked since.
pub fn revocations() -> u64 {
    REVOCATIONS.load(Ordering::SeqCst)
}

/// Count a revocation (made here, or announced by another node).
pub fn note_revocation() {
    REVOCATIONS.fetch_add(1, Ordering::SeqCst);
}

/// Listen on PostgreSQL for revocations made by any node, counting each ([`note_revocation`]);
/// runs until the process ends. A lost connection may have lost announcements, so it is
/// counted as one too; the listener reconnects by itself.
pub async fn listen_for_revocations(database_url: String) {
    use sqlx::postgres::PgListener;
    loop {
        let mut listener = match PgListener::connect(&database_url).await {
            Ok(l) => l,
            Err(e) => {
                tracing::warn!(error = %e, "cannot listen for token revocations on PostgreSQL; verified tokens are kept at most a second meanwhile");
                tokio::time::sleep(std::time::Duration::from_secs(5)).await;
                continue;
            }
        };
        if let Err(e) = listener.listen(REVOKED_CHANNEL).await {
            tracing::warn!(error = %e, "cannot listen for token revocations on PostgreSQL; retrying");
            tokio::time::sleep(std::time::Duration::from_secs(5)).await;
            continue;
        }
        note_revocation();
        loop {
            match listener.try_recv().await {
                Ok(Some(_)) => note_revocation(),
                // The connection was lost (and is made again by the next call).
                Ok(None) => note_revocation(),
                Err(e) => {
                    tracing::warn!(error = %e, "listening for token revocations failed; listening again");
                    note_revocation();
                    break;
                }
            }
        }
    }
}

/// A token as stored (never its text).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TokenRow {
    pub id: TokenId,
    pub name: String,
    /// `viewer`, `editor` or `admin` (a CHECK constraint).
    pub role: String,
    pub created_at: String,
    pub revoked_at: Option<String>,
    /// When it last signed a request in, to the minute (migration
    /// `20261216090001_token_last_used.sql`); `None` if not used since.
    pub last_used_at: Option<String>,
}

from_row!(TokenRow {
    id,
    name,
    role,
    created_at,
    revoked_at,
    last_used_at
});

const COLUMNS: &str = "id, name, role, created_at, revoked_at, last_used_at";

/// Store a new token. A name already used by a token not revoked is a unique violation
/// (`sqlx::Error::Database` whose `is_unique_violation()` is true).
pub async fn insert(
    pool: &Pool,
    name: &str,
    role: &str,
    token_hash: &str,
) -> Result<TokenRow, sqlx::Error> {
    let mut tx = begin_write(pool).await?;
    let id = TokenId::fresh();
    let r: TokenRow = sqlx::query_as(&format!(
        "INSERT INTO tokens (id, name, role, token_hash, created_at) VALUES ($1, $2, $3, $4, $5) RETURNING {COLUMNS}"
    ))
    .bind(id)
    .bind(name)
    .bind(role)
    .bind(token_hash)
    .bind(now())
    .fetch_one(&mut *tx)
    .await?;
    tx.commit().await?;
    Ok(r)
}

/// Every token, revoked ones too, oldest first.
pub async fn list(pool: &Pool) -> Result<Vec<TokenRow>, sqlx::Error> {
    sqlx::query_as(&format!("SELECT {COLUMNS} FROM tokens ORDER BY id"))
        .fetch_all(pool)
        .await
}

/// One token by id, revoked or not.
pub async fn find(pool: &Pool, id: &TokenId) -> Result<Option<TokenRow>, sqlx::Error> {
    super::optional_row(
        pool,
        &format!("SELECT {COLUMNS} FROM tokens WHERE id = $1"),
        id,
    )
    .await
}

/// The token not revoked that has this name.
pub async fn find_active_by_name(pool: &Pool, name: &str) -> Result<Option<TokenRow>, sqlx::Error> {
    let sql = format!("SELECT {COLUMNS} FROM tokens WHERE name = $1 AND revoked_at IS NULL");
    super::optional_row(pool, &sql, name).await
}

/// The token not revoked whose text hashes to `token_hash`. The lookup is by an index on
/// the digest: its timing tells an attacker nothing about a token's text.
pub async fn find_active_by_hash(
    pool: &Pool,
    token_hash: &str,
) -> Result<Option<TokenRow>, sqlx::Error> {
    let sql = format!("SELECT {COLUMNS} FROM tokens WHERE token_hash = $1 AND revoked_at IS NULL");
    super::optional_row(pool, &sql, token_hash).await
}

/// How many tokens are not revoked.
pub async fn count_active(pool: &Pool) -> Result<i64, sqlx::Error> {
    sqlx::query_scalar("SELECT count(*) FROM tokens WHERE revoked_at IS NULL")
        .fetch_one(pool)
        .await
}

/// Revoke a token and end its sessions. Returns the token as it now is (`None`: no such
/// token); revoking a revoked token changes nothing.
pub async fn revoke(pool: &Pool, id: &TokenId) -> Result<Option<TokenRow>, sqlx::Error> {
    let mut tx = begin_write(pool).await?;
    sqlx::query("UPDATE tokens SET revoked_at = $1 WHERE id = $2 AND revoked_at IS NULL")
        .bind(now())
        .bind(id)
        .execute(&mut *tx)
        .await?;
    sqlx::query("DELETE FROM sessions WHERE token_id = $1")
        .bind(id)
        .execute(&mut *tx)
        .await?;
    let row = sqlx::query_as(&format!("SELECT {COLUMNS} FROM tokens WHERE id = $1"))
        .bind(id)
        .fetch_optional(&mut *tx)
        .await?;
    if Backend::of(pool) == Backend::Postgres {
        // Delivered to every listening node when the transaction commits.
        // (pg_notify answers `void`, which the Any driver cannot read: counted instead)
        sqlx::query("SELECT count(*) FROM (SELECT pg_notify($1, $2)) AS sent")
            .bind(REVOKED_CHANNEL)
            .bind(id)
            .execute(&mut *tx)
            .await?;
    }
    tx.commit().await?;
    note_revocation();
    Ok(row)
}

/// Store a session for `token_id`, valid until `expires_at` (a stored timestamp); also
/// drop the sessions that have expired, so the table does not grow.
pub async fn insert_session(
    pool: &Pool,
    id_hash: &str,
    token_id: &TokenId,
    expires_at: &str,
) -> Result<(), sqlx::Error> {
    let mut tx = begin_write(pool).await?;
    let at = now();
    sqlx::query("DELETE FROM sessions WHERE expires_at <= $1")
        .bind(&at)
        .execute(&mut *tx)
        .await?;
    sqlx::query(
        "INSERT INTO sessions (id_hash, token_id, created_at, expires_at) VALUES ($1, $2, $3, $4)",
    )
    .bind(id_hash)
    .bind(token_id)
    .bind(&at)
    .bind(expires_at)
    .execute(&mut *tx)
    .await?;
    tx.commit().await
}

/// A live session as stored: the token it was signed in with and when it expires.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SessionRow {
    pub token: TokenRow,
    pub expires_at: String,
}

from_row!(SessionRow {
    token: flatten,
    expires_at
});

/// The session that has not expired and whose token is not revoked.
pub async fn find_session(pool: &Pool, id_hash: &str) -> Result<Option<SessionRow>, sqlx::Error> {
    sqlx::query_as(
        "SELECT t.id, t.name, t.role, t.created_at, t.revoked_at, t.last_used_at, s.expires_at \
         FROM sessions s JOIN tokens t ON t.id = s.token_id \
         WHERE s.id_hash = $1 AND s.expires_at > $2 AND t.revoked_at IS NULL",
    )
    .bind(id_hash)
    .bind(now())
    .fetch_optional(pool)
    .await
}

/// Record that token `id` was used at `at`, unless its stored time is at or after
/// `unless_since` (the throttle: the caller passes `at` minus a minute). The condition
/// is in the statement so that concurrent requests of one token write once. Returns
/// whether the row was written.
pub async fn touch_token(
    pool: &Pool,
    id: &TokenId,
    at: &str,
    unless_since: &str,
) -> Result<bool, sqlx::Error> {
    update_one(
        pool,
        "UPDATE tokens SET last_used_at = $1 WHERE id = $2 AND (last_used_at IS NULL OR last_used_at < $3)",
        [at, &id.to_string(), unless_since],
    )
    .await
}

/// Move a session's expiry to `expires_at` (sliding expiry), unless it is already at or
/// after `unless_after` (the throttle, as in [`touch_token`]). Returns whether it moved.
pub async fn extend_session(
    pool: &Pool,
    id_hash: &str,
    expires_at: &str,
    unless_after: &str,
) -> Result<bool, sqlx::Error> {
    update_one(
        pool,
        "UPDATE sessions SET expires_at = $1 WHERE id_hash = $2 AND expires_at < $3",
        [expires_at, id_hash, unless_after],
    )
    .await
}

/// Run an `UPDATE` with three text parameters; whether it changed a row.
async fn update_one(pool: &Pool, sql: &str, params: [&str; 3]) -> Result<bool, sqlx::Error> {
    let [a, b, c] = params;
    let r = sqlx::query(sql)
        .bind(a)
        .bind(b)
        .bind(c)
        .execute(pool)
        .await?;
    Ok(r.rows_affected() > 0)
}

/// End a session (signing out). Returns whether there was one.
pub async fn delete_session(pool: &Pool, id_hash: &str) -> Result<bool, sqlx::Error> {
    super::write_one(pool, "DELETE FROM sessions WHERE id_hash = $1", id_hash).await
}
