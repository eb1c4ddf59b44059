//! API tokens for the admins' endpoints (`/api/v1/tokens`); the command line has its own
//! in [`crate::auth::tokens`].

use super::ServiceError;
use crate::db::{self, Pool};
use crate::domain::TokenId;

pub use crate::db::tokens::TokenRow;

/// Every token, revoked ones too, oldest first.
pub async fn list(db: &Pool) -> Result<Vec<TokenRow>, ServiceError> {
    Ok(db::tokens::list(db).await?)
}

/// Revoke the token with this id; `None` when there is none.
pub async fn revoke(db: &Pool, id: &TokenId) -> Result<Option<TokenRow>, ServiceError> {
    Ok(db::tokens::revoke(db, id).await?)
}
