//! `horseback match`: a `/matches` request on stdin, ranked against the horses stored in a
//! service's database.

use std::io::Read;

use super::{database_error, read_json, with_database, write_json, CliError};
use crate::model::matching::Candidates;
use crate::requests::matching::MatchRequest;

/// `match`: the request validated and the database's horses ranked for it.
pub(super) fn run_match(
    database_url: &str,
    stdin: &mut dyn Read,
    out: &mut Vec<u8>,
) -> Result<(), CliError> {
    let req: MatchRequest = read_json(stdin)?;
    let candidates = match_candidates(database_url)?;
    write_json(
        out,
        &crate::requests::matching::run_match(&req, &candidates)?,
    )
}

/// The stored horses of the database at `url` as matching candidates.
fn match_candidates(url: &str) -> Result<Candidates, CliError> {
    with_database(url, async |pool| {
        crate::service::matching::candidates(pool)
            .await
            .map_err(|e| database_error("reading the horses of", url, e))
    })
}
