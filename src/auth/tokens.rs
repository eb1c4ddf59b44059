//! Issuing, finding and revoking tokens and sessions, over [`crate::db::tokens`]. The CLI
//! (`horseback token …`), the admin API and the first start share these.
//!
//! Bearer tokens once verified are kept in memory ([`TokenCache`]): bounded, keyed by the
//! token's SHA-256, each for at most [`CACHE_TTL`], and all dropped as soon as any token is
//! revoked in this process or announced revoked by another node
//! ([`crate::db::tokens::revocations`]). So a token revoked by another process (the CLI on
//! SQLite) stops within a second, and one revoked through this node or any PostgreSQL node
//! at once; meanwhile a request with a known token costs no database round trip.

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::db::Pool;
use crate::domain::TokenId;

use super::secret::{self, digest};
use super::{Principal, Role};
use crate::db;
use crate::db::tokens::TokenRow;

/// The name of the admin token made on first start.
pub const FIRST_ADMIN_NAME: &str = "first-start admin";

/// The longest token name, characters.
pub const NAME_CHARS: usize = 100;

/// How often a token's `last_used_at` and a session's sliding expiry are written at most.
/// Every request reads them; a write per request would turn every read into a write that
/// waits for SQLite's one writer. So the stored times are exact to this much: a token's
/// `last_used_at` may be up to a minute old, and a session lasts its TTL from its last use
/// give or take a minute.
pub const LAST_USED_EVERY: std::time::Duration = std::time::Duration::from_secs(60);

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
pub async fn create(pool: &Pool, name: &str, role: Role) -> Result<Issued, TokenError> {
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
pub async fn revoke(pool: &Pool, id_or_name: &str) -> Result<TokenRow, TokenError> {
    let by_id = match id_or_name.trim().parse::<TokenId>() {
        Ok(id) => db::tokens::find(pool, &id).await?,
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
pub async fn ensure_first_admin(pool: &Pool) -> Result<Option<String>, TokenError> {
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

/// `now - LAST_USED_EVERY` and `now`, as stored.
fn throttle_window(now: time::OffsetDateTime) -> (String, String) {
    let every = time::Duration::try_from(LAST_USED_EVERY).expect("a minute fits");
    (db::timestamp(now - every), db::timestamp(now))
}

/// Record a use of the token, at most once per [`LAST_USED_EVERY`] (decided from the
/// row just read, so most requests write nothing). Best effort: a database that refuses
/// the write (full, read-only, busy) must not refuse the read that used the token, so
/// the failure is logged and the request goes on.
async fn note_use(pool: &Pool, row: &TokenRow, now: time::OffsetDateTime) {
    let (since, at) = throttle_window(now);
    if row
        .last_used_at
        .as_deref()
        .is_some_and(|t| t >= since.as_str())
    {
        return;
    }
    if let Err(e) = db::tokens::touch_token(pool, &row.id, &at, &since).await {
        tracing::warn!(token.name = %row.name, error = %e, "could not record the token's last use");
    }
}

/// How long a verified token is taken on trust without asking the database again.
pub const CACHE_TTL: Duration = Duration::from_secs(1);

/// The most tokens kept verified at once.
pub const CACHE_ENTRIES: usize = 10_000;

/// How long a token once verified still counts as known to the brake on failed sign-ins
/// (`crate::auth::brake`): looked up again, not braked, from an address that guessed. A
/// guess cannot hit a known token's hash, so this gives guessing nothing.
pub const KNOWN_FOR: Duration = Duration::from_secs(600);

/// Verified tokens (see the module doc).
#[derive(Debug, Default)]
pub struct TokenCache {
    entries: Mutex<HashMap<String, Verified>>,
}

#[derive(Debug)]
struct Verified {
    principal: Principal,
    at: Instant,
    /// [`crate::db::tokens::revocations`] when it was read from the database.
    revocations: u64,
}

impl TokenCache {
    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<String, Verified>> {
        self.entries.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The caller of a token verified less than [`CACHE_TTL`] ago and since no revocation.
    /// (An older entry stays, for [`Self::known`], until the token fails a lookup or the
    /// cache is full.)
    pub fn get(&self, token_hash: &str) -> Option<Principal> {
        let now_revoked = db::tokens::revocations();
        let entries = self.lock();
        entries
            .get(token_hash)
            .filter(|v| v.revocations == now_revoked && v.at.elapsed() < CACHE_TTL)
            .map(|v| v.principal.clone())
    }

    /// Whether this token signed someone in within [`KNOWN_FOR`] (revoked since or not).
    pub fn known(&self, token_hash: &str) -> bool {
        self.lock()
            .get(token_hash)
            .is_some_and(|v| v.at.elapsed() < KNOWN_FOR)
    }

    fn put(&self, token_hash: String, principal: Principal, revocations: u64, at: Instant) {
        let mut entries = self.lock();
        if entries.len() >= CACHE_ENTRIES {
            entries.retain(|_, v| v.at.elapsed() < CACHE_TTL);
            if entries.len() >= CACHE_ENTRIES {
                entries.clear();
            }
        }
        entries.insert(
            token_hash,
            Verified {
                principal,
                at,
                revocations,
            },
        );
    }

    fn forget(&self, token_hash: &str) {
        self.lock().remove(token_hash);
    }
}

/// [`principal_for_token`] through `cache`; also whether the cache answered.
pub async fn principal_for_token_cached(
    cache: &TokenCache,
    pool: &Pool,
    token: &str,
) -> Result<(Option<Principal>, bool), sqlx::Error> {
    if !secret::looks_like_token(token) {
        return Ok((None, false));
    }
    let hash = digest(token);
    if let Some(p) = cache.get(&hash) {
        return Ok((Some(p), true));
    }
    // Read before the lookup, and the clock too: a revocation during it makes the entry stale.
    let (revocations, at) = (db::tokens::revocations(), Instant::now());
    let found = principal_for_hash(pool, &hash).await?;
    match &found {
        Some(p) => cache.put(hash, p.clone(), revocations, at),
        None => cache.forget(&hash),
    }
    Ok((found, false))
}

/// The caller presenting this bearer token, if it is a token not revoked (its use
/// recorded, see [`note_use`]).
pub async fn principal_for_token(
    pool: &Pool,
    token: &str,
) -> Result<Option<Principal>, sqlx::Error> {
    if !secret::looks_like_token(token) {
        return Ok(None);
    }
    principal_for_hash(pool, &digest(token)).await
}

async fn principal_for_hash(
    pool: &Pool,
    token_hash: &str,
) -> Result<Option<Principal>, sqlx::Error> {
    let Some(row) = db::tokens::find_active_by_hash(pool, token_hash).await? else {
        return Ok(None);
    };
    let Some(role) = role_of(&row) else {
        return Ok(None);
    };
    note_use(pool, &row, time::OffsetDateTime::now_utc()).await;
    Ok(Some(Principal {
        name: row.name,
        role,
        csrf: None,
    }))
}

/// The caller behind a live session, and whether its expiry was moved on by this use.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SessionCaller {
    pub principal: Principal,
    /// The expiry slid to `ttl` from now: the cookie's `Max-Age` should be sent again.
    pub renewed: bool,
}

/// The caller behind this session id, if the session is live and its token not revoked.
/// Each use slides the session's expiry to `ttl` from now, at most once per
/// [`LAST_USED_EVERY`], and counts as a use of its token. A failed slide (a database that
/// refuses writes) leaves the old expiry and signs the caller in all the same.
pub async fn principal_for_session(
    pool: &Pool,
    session_id: &str,
    ttl: std::time::Duration,
) -> Result<Option<SessionCaller>, sqlx::Error> {
    if !secret::looks_like_session_id(session_id) {
        return Ok(None);
    }
    let id_hash = digest(session_id);
    let Some(s) = db::tokens::find_session(pool, &id_hash).await? else {
        return Ok(None);
    };
    let Some(role) = role_of(&s.token) else {
        return Ok(None);
    };
    let now = time::OffsetDateTime::now_utc();
    note_use(pool, &s.token, now).await;
    let ttl = time::Duration::try_from(ttl).unwrap_or(time::Duration::hours(12));
    let every = time::Duration::try_from(LAST_USED_EVERY).expect("a minute fits");
    // Slid less than a minute ago (or signed in then): its expiry is at least ttl − 1 min away.
    let unless_after = db::timestamp(now + ttl - every);
    let renewed = if s.expires_at.as_str() >= unless_after.as_str() {
        false
    } else {
        match db::tokens::extend_session(pool, &id_hash, &db::timestamp(now + ttl), &unless_after)
            .await
        {
            Ok(moved) => moved,
            Err(e) => {
                tracing::warn!(error = %e, "could not slide the session's expiry");
                false
            }
        }
    };
    Ok(Some(SessionCaller {
        principal: Principal {
            name: s.token.name,
            role,
            csrf: Some(secret::csrf_for(session_id)),
        },
        renewed,
    }))
}

/// Sign in with a token: a new session for it, lasting `ttl`. Returns the session id (the
/// cookie's value), or `None` when the token is not one that signs anyone in.
pub async fn start_session(
    pool: &Pool,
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
pub async fn end_session(pool: &Pool, session_id: &str) -> Result<(), sqlx::Error> {
    db::tokens::delete_session(pool, &digest(session_id))
        .await
        .map(|_| ())
}
