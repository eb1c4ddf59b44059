//! `/api/v1/tokens` for admins: list the tokens (never their text), make one (its text
//! answered once), revoke one.

use crate::domain::TokenId;
use axum::extract::State;
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::app::AppState;
use crate::auth::tokens::{self, TokenError};
use crate::auth::Role;
use crate::http::extract::{ApiJson, IdPath};
use crate::http::ApiError;
use crate::service::tokens::TokenRow;

/// A token as listed: who it is for and what it may do, never its text.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TokenInfo {
    #[schema(format = Uuid)]
    pub id: TokenId,
    pub name: String,
    pub role: Role,
    #[schema(format = DateTime)]
    pub created_at: String,
    /// When it was revoked; null while it signs callers in.
    #[schema(format = DateTime)]
    pub revoked_at: Option<String>,
    /// When it last signed a request in (a web session signed in with it counts), to the
    /// minute: written at most once a minute per token, so it may be up to a minute old.
    /// Null if it has not been used since horseback began recording it.
    #[schema(format = DateTime)]
    pub last_used_at: Option<String>,
}

impl TokenInfo {
    fn from_row(r: TokenRow) -> Result<Self, ApiError> {
        let role = tokens::role_of(&r)
            .ok_or_else(|| ApiError::internal(format!("token {} has role `{}`", r.id, r.role)))?;
        Ok(TokenInfo {
            id: r.id,
            name: r.name,
            role,
            created_at: r.created_at,
            revoked_at: r.revoked_at,
            last_used_at: r.last_used_at,
        })
    }
}

/// All tokens, oldest first (there are a handful, so one page).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TokenPage {
    pub items: Vec<TokenInfo>,
    /// Always null: every token is on this page.
    pub next: Option<String>,
}

/// `POST /tokens` body.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateToken {
    /// Who or what uses it (`front desk`, `ci`); unique among tokens not revoked. Trimmed;
    /// not blank, at most 100 characters, no control characters.
    #[schema(
        min_length = 1,
        max_length = 100,
        pattern = r"^[^\u0000-\u001f\u007f-\u009f]*[^\s\u0000-\u001f\u007f-\u009f][^\u0000-\u001f\u007f-\u009f]*$"
    )]
    pub name: String,
    pub role: Role,
}

/// A token just made, with its text: shown this once, stored only as a hash.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct IssuedToken {
    #[schema(format = Uuid)]
    pub id: TokenId,
    pub name: String,
    pub role: Role,
    #[schema(format = DateTime)]
    pub created_at: String,
    /// `hb_…`: send it as `Authorization: Bearer hb_…`. It cannot be shown again.
    pub token: String,
}

impl From<TokenError> for ApiError {
    fn from(e: TokenError) -> Self {
        match e {
            TokenError::InvalidName(m) => ApiError::field("name", m),
            e @ TokenError::NameTaken(_) => ApiError::conflict(e.to_string()),
            e @ TokenError::NotFound(_) => ApiError::not_found(e.to_string()),
            TokenError::Db(e) => e.into(),
        }
    }
}

/// List the tokens (admin).
#[utoipa::path(
    get, path = "/api/v1/tokens", tag = "tokens",
    responses((status = 200, description = "Every token, revoked ones too", body = TokenPage))
)]
pub async fn list_tokens(State(state): State<AppState>) -> Result<Json<TokenPage>, ApiError> {
    let items = crate::service::tokens::list(&state.db)
        .await?
        .into_iter()
        .map(TokenInfo::from_row)
        .collect::<Result<_, _>>()?;
    Ok(Json(TokenPage { items, next: None }))
}

/// Make a token (admin). The answer holds its text, which is not stored and cannot be
/// shown again.
#[utoipa::path(
    post, path = "/api/v1/tokens", tag = "tokens",
    request_body = CreateToken,
    responses(
        (status = 201, description = "The token, with its text", body = IssuedToken,
         headers(("location" = String, description = "/api/v1/tokens/{id}"))),
        (status = 409, description = "A token not revoked has this name"),
        (status = 422, description = "The name or role is wrong (`errors` names it)"),
    )
)]
pub async fn create_token(
    State(state): State<AppState>,
    ApiJson(body): ApiJson<CreateToken>,
) -> Result<Response, ApiError> {
    let issued = tokens::create(&state.db, &body.name, body.role).await?;
    tracing::info!(token.id = %issued.row.id, token.name = %issued.row.name, token.role = %issued.row.role, "token made");
    let location = format!("/api/v1/tokens/{}", issued.row.id);
    let info = TokenInfo::from_row(issued.row)?;
    let answer = IssuedToken {
        id: info.id,
        name: info.name,
        role: info.role,
        created_at: info.created_at,
        token: issued.token,
    };
    Ok((
        StatusCode::CREATED,
        [
            (header::LOCATION, location),
            (header::CACHE_CONTROL, "no-store".to_string()),
        ],
        Json(answer),
    )
        .into_response())
}

/// Revoke a token (admin): it and the sessions signed in with it stop working at once.
/// Revoking a revoked token changes nothing.
#[utoipa::path(
    delete, path = "/api/v1/tokens/{id}", tag = "tokens",
    params(("id" = String, Path, description = "Token id")),
    responses(
        (status = 204, description = "Revoked"),
        (status = 404, description = "No such token"),
    )
)]
pub async fn revoke_token(
    State(state): State<AppState>,
    IdPath(id): IdPath<TokenId>,
) -> Result<StatusCode, ApiError> {
    match crate::service::tokens::revoke(&state.db, &id).await? {
        Some(r) => {
            tracing::info!(token.id = %r.id, token.name = %r.name, "token revoked");
            Ok(StatusCode::NO_CONTENT)
        }
        None => Err(ApiError::not_found(format!("there is no token `{id}`"))),
    }
}
