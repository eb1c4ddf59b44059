//! Issuing, finding and revoking tokens and sessions, over [`crate::db::tokens`]. The CLI
//! (`horseback token …`), the admin API and the first start share these.

use sqlx::SqlitePool;

use super::secret::{self, digest};
use super::{Principal, Role};
use crate::db;
use crate::db::tokens::TokenRow;

/// The name of the admin token made on first start.
pub const FIRST_ADMIN_NAME: &str = "first-start admin";

/// The longest token name, characters.
pub const NAME_CHARS: usize = 100;

/// What can go wrong managing tokens.
#[derive(Debug, thiserror::Error)]
pub enum TokenError {
    #[error("token name: {0}")]
    InvalidName(String),
    #[error("a token named `{0}` exists and is not revoked: choose another name, or revoke that one first")]
    NameTaken(String),
    #[error("there is no token with id or name `{0}` (see `horseback token list`)")]
    NotFound(String),
    #[error("the database: {0}")]
    Db(#[from] sqlx::Error),
}

/// A token just made: the stored row and its text, shown once and never again.
#[derive(Debug, Clone)]
pub struct Issued {
    pub row: TokenRow,
    pub token: String,
}

/// A token name: 1 to [`NAME_CHARS`] characters, no control characters, trimmed.
pub fn validate_name(name: &str) -> Result<String, TokenError> {
    let n = name.trim();
    if n.is_empty() {
        return Err(TokenError::InvalidName(
            "give a name that says who or what uses the token (`front desk`, `ci`)".into(),
        ));
    }
    if n.chars().count() > NAME_CHARS {
        return Err(TokenError::InvalidName(format!(
            "longer than {NAME_CHARS} characters"
        )));
    }
    if n.chars().any(char::is_control) {
        return Err(TokenError::InvalidName(
            "control characters (line breaks, tabs) are not allowed".into(),
        ));
    }
    Ok(n.to_string())
}

/// Make a token with this name and role.
pub async fn create(pool: &SqlitePool, name: &str, role: Role) -> Result<Issued, TokenError> {
    let name = validate_name(name)?;
    let token = secret::new_token();
    match db::tokens::insert(pool, &name, role.as_str(), &digest(&token)).await {
        Ok(row) => Ok(Issued { row, token }),
        Err(sqlx::Error::Database(e)) if e.is_unique_violation() => {
            Err(TokenError::NameTaken(name))
        }
        Err(e) => Err(e.into()),
    }
}

/// Revoke the token with this id, or else the token not revoked with this name.
pub async fn revoke(pool: &SqlitePool, id_or_name: &str) -> Result<TokenRow, TokenError> {
    let by_id = match uuid::Uuid::parse_str(id_or_name.trim()) {
        Ok(u) => db::tokens::find(pool, &u.hyphenated().to_string()).await?,
        Err(_) => None,
    };
    let row = match by_id {
        Some(r) => r,
        None => db::tokens::find_active_by_name(pool, id_or_name.trim())
            .await?
            .ok_or_else(|| TokenError::NotFound(id_or_name.to_string()))?,
    };
    db::tokens::revoke(pool, &row.id)
        .await?
        .ok_or_else(|| TokenError::NotFound(id_or_name.to_string()))
}

/// On a database with no token that is not revoked, make an admin token and return its
/// text (for the one-time print); otherwise `None`.
pub async fn ensure_first_admin(pool: &SqlitePool) -> Result<Option<String>, TokenError> {
    if db::tokens::count_active(pool).await? > 0 {
        return Ok(None);
    }
    match create(pool, FIRST_ADMIN_NAME, Role::Admin).await {
        Ok(issued) => Ok(Some(issued.token)),
        // Another process starting on the same database made it first.
        Err(TokenError::NameTaken(_)) => Ok(None),
        Err(e) => Err(e),
    }
}

/// The role a stored row grants (`None` for a value the CHECK constraint should have
/// kept out: such a row grants nothing).
pub fn role_of(row: &TokenRow) -> Option<Role> {
    row.role.parse().ok()
}

/// The caller presenting this bearer token, if it is a token not revoked.
pub async fn principal_for_token(
    pool: &SqlitePool,
    token: &str,
) -> Result<Option<Principal>, sqlx::Error> {
    if !secret::looks_like_token(token) {
        return Ok(None);
    }
    let row = db::tokens::find_active_by_hash(pool, &digest(token)).await?;
    Ok(row.and_then(|r| {
        role_of(&r).map(|role| Principal {
            name: r.name,
            role,
            csrf: None,
        })
    }))
}

/// The caller behind this session id, if the session is live and its token not revoked.
pub async fn principal_for_session(
    pool: &SqlitePool,
    session_id: &str,
) -> Result<Option<Principal>, sqlx::Error> {
    if !secret::looks_like_session_id(session_id) {
        return Ok(None);
    }
    let row = db::tokens::find_session(pool, &digest(session_id)).await?;
    Ok(row.and_then(|r| {
        role_of(&r).map(|role| Principal {
            name: r.name,
            role,
            csrf: Some(secret::csrf_for(session_id)),
        })
    }))
}

/// Sign in with a token: a new session for it, lasting `ttl`. Returns the session id (the
/// cookie's value), or `None` when the token is not one that signs anyone in.
pub async fn start_session(
    pool: &SqlitePool,
    token: &str,
    ttl: std::time::Duration,
) -> Result<Option<String>, sqlx::Error> {
    if !secret::looks_like_token(token) {
        return Ok(None);
    }
    let Some(row) = db::tokens::find_active_by_hash(pool, &digest(token)).await? else {
        return Ok(None);
    };
    let session_id = secret::new_session_id();
    let ttl = time::Duration::try_from(ttl).unwrap_or(time::Duration::hours(12));
    let expires = db::timestamp(time::OffsetDateTime::now_utc() + ttl);
    db::tokens::insert_session(pool, &digest(&session_id), &row.id, &expires).await?;
    Ok(Some(session_id))
}

/// Sign out: end the session with this id.
pub async fn end_session(pool: &SqlitePool, session_id: &str) -> Result<(), sqlx::Error> {
    db::tokens::delete_session(pool, &digest(session_id))
        .await
        .map(|_| ())
}
