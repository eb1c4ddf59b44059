//! `horseback token create`, `list` and `revoke`: the API tokens of a service's database.

use clap::{Subcommand, ValueEnum};

use super::{
    database_error, with_database, write_json, CliError, DATABASE_URL_ENV, DEFAULT_DATABASE_URL,
};
use crate::auth::tokens::{self, TokenError};
use crate::auth::Role;

/// A token's role on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum RoleArg {
    Viewer,
    Editor,
    Admin,
}

/// `horseback token …`: each takes the database of the service (`--database-url`).
#[derive(Debug, Subcommand)]
pub enum TokenCommand {
    /// Make a token. Its text is printed on stdout this once (only its hash is stored);
    /// its id, name and role go to stderr.
    Create {
        #[arg(long, value_enum)]
        role: RoleArg,
        /// Who or what uses it (`front desk`, `ci`); unique among tokens not revoked.
        #[arg(long)]
        name: String,
        #[arg(long, env = DATABASE_URL_ENV, default_value = DEFAULT_DATABASE_URL)]
        database_url: String,
    },
    /// List the tokens (never their text) as JSON, as GET /api/v1/tokens does.
    List {
        #[arg(long, env = DATABASE_URL_ENV, default_value = DEFAULT_DATABASE_URL)]
        database_url: String,
    },
    /// Revoke a token by id or name: it and its web sessions stop working at once.
    Revoke {
        /// The token's id, or the name of a token not revoked.
        id_or_name: String,
        #[arg(long, env = DATABASE_URL_ENV, default_value = DEFAULT_DATABASE_URL)]
        database_url: String,
    },
}

impl TokenCommand {
    /// The database the command works on.
    fn database_url(&self) -> &str {
        match self {
            TokenCommand::Create { database_url, .. }
            | TokenCommand::List { database_url }
            | TokenCommand::Revoke { database_url, .. } => database_url,
        }
    }
}

impl From<RoleArg> for Role {
    fn from(role: RoleArg) -> Role {
        match role {
            RoleArg::Viewer => Role::Viewer,
            RoleArg::Editor => Role::Editor,
            RoleArg::Admin => Role::Admin,
        }
    }
}

/// Run a `horseback token …` command against its database.
pub(super) fn token_command(command: TokenCommand, out: &mut Vec<u8>) -> Result<(), CliError> {
    let url = command.database_url().to_string();
    let token_error = |e: TokenError| match e {
        TokenError::Db(e) => CliError::Other(format!("the database {url}: {e}")),
        e => CliError::Input(e.to_string()),
    };
    with_database(&url, async |pool| match command {
        TokenCommand::Create { role, name, .. } => {
            let issued = tokens::create(pool, &name, role.into())
                .await
                .map_err(token_error)?;
            eprintln!(
                "horseback: token {} `{}` ({}) made. Its text, on stdout, is shown this once: store it now.",
                issued.row.id, issued.row.name, issued.row.role
            );
            out.extend_from_slice(issued.token.as_bytes());
            out.push(b'\n');
            Ok(())
        }
        TokenCommand::List { .. } => {
            let rows = crate::service::tokens::list(pool)
                .await
                .map_err(|e| database_error("reading the tokens of", &url, e))?;
            let items: Vec<serde_json::Value> = rows.into_iter().map(token_json).collect();
            write_json(out, &serde_json::json!({"items": items, "next": null}))
        }
        TokenCommand::Revoke { id_or_name, .. } => {
            let row = tokens::revoke(pool, &id_or_name)
                .await
                .map_err(token_error)?;
            write_json(out, &token_json(row))
        }
    })
}

/// A token as `token list` and `token revoke` print it (never its text).
fn token_json(r: crate::service::tokens::TokenRow) -> serde_json::Value {
    serde_json::json!({"id": r.id, "name": r.name, "role": r.role, "created_at": r.created_at,
                       "revoked_at": r.revoked_at, "last_used_at": r.last_used_at})
}
