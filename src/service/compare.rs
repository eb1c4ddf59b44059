//! Horses side by side (`/compare?horses=a,b,c`): read the list of horses asked
//! for, and gather for each its record, its stored prediction and its place among the
//! herd. The compare page and its plot (`/api/v1/compare/plot.svg`) both call [`compare`],
//! so they refuse the same lists with the same words.

use crate::db::Pool;
use crate::domain::HorseId;

use super::ServiceError;
use crate::db;
use crate::model::bands::{HerdPosition, HorseBands};

/// The most horses one comparison shows: each has its own colour and dash on the plot
/// ([`crate::plot::MAX_COMPARED`]).
pub const MAX_HORSES: usize = crate::plot::MAX_COMPARED;

/// One horse of a comparison.
#[derive(Debug, Clone)]
pub struct Compared {
    pub horse: db::horses::Horse,
    /// `None` while nothing can be predicted for it.
    pub prediction: Option<db::predictions::StoredPrediction>,
    /// Its intensity (fixed thresholds); `None` without a prediction.
    pub bands: Option<HorseBands>,
    /// Its place among the herd; `None` without a prediction or another horse with one.
    pub position: Option<HerdPosition>,
}

/// The ids of `horses=a,b,c` (commas or spaces between them; repeats count once), in the
/// order given; an error naming `horses` with the bound when there are none, more than
/// [`MAX_HORSES`], or one is not an id.
pub fn parse_ids(raw: &str) -> Result<Vec<HorseId>, ServiceError> {
    let mut ids: Vec<HorseId> = Vec::new();
    for part in raw
        .split([',', ' '])
        .map(str::trim)
        .filter(|p| !p.is_empty())
    {
        let id: HorseId = part.parse().map_err(|_| {
            ServiceError::field(
                "horses",
                format!(
                    "`{part}` is not a horse's id: give 1 to {MAX_HORSES} ids separated by commas"
                ),
            )
        })?;
        if !ids.contains(&id) {
            ids.push(id);
        }
    }
    match ids.len() {
        0 => Err(ServiceError::field(
            "horses",
            format!("no horse to compare: give 1 to {MAX_HORSES} horse ids separated by commas"),
        )),
        n if n > MAX_HORSES => Err(ServiceError::field(
            "horses",
            format!("{n} horses are too many to compare on one page: give at most {MAX_HORSES}"),
        )),
        _ => Ok(ids),
    }
}

/// The horses of `horses=…` with their predictions and bands; a horse that does not exist
/// is an error naming `horses`.
pub async fn compare(
    db: &Pool,
    candidates: &crate::db::predictions::CandidateCache,
    raw: &str,
) -> Result<Vec<Compared>, ServiceError> {
    let ids = parse_ids(raw)?;
    let herd = candidates.get(db).await?;
    let mut out = Vec::with_capacity(ids.len());
    for id in ids {
        let horse = db::horses::find(db, &id).await?.ok_or_else(|| {
            ServiceError::field(
                "horses",
                format!("there is no horse `{id}`: it may have been deleted"),
            )
        })?;
        let prediction = db::predictions::find(db, &id).await?;
        let key = id.to_string();
        let candidate = herd
            .as_slice()
            .binary_search_by(|c| c.horse_id.as_str().cmp(&key))
            .ok()
            .map(|i| &herd.as_slice()[i]);
        let bands = candidate.and_then(|c| herd.bands_of(c));
        let position = candidate.and_then(|c| herd.position_of(c));
        out.push(Compared {
            horse,
            prediction,
            bands,
            position,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_message(e: ServiceError) -> (String, String) {
        match e {
            ServiceError::Invalid { problems, .. } => (
                problems[0].field.clone().unwrap_or_default(),
                problems[0].message.clone(),
            ),
            other => panic!("not a field error: {other:?}"),
        }
    }

    #[test]
    fn one_to_four_ids_are_read_in_order_and_anything_else_names_the_field_and_bound() {
        let ids: Vec<HorseId> = (0..5).map(|_| HorseId::fresh()).collect();
        let joined = |n: usize| {
            ids[..n]
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(",")
        };
        assert_eq!(parse_ids(&joined(4)).expect("four"), ids[..4]);
        // Spaces, empty entries and repeats are forgiven.
        let messy = format!(" {} ,, {},{} ", ids[1], ids[0], ids[1]);
        assert_eq!(parse_ids(&messy).expect("two"), [ids[1], ids[0]]);
        let (field, message) = field_message(parse_ids(&joined(5)).expect_err("five"));
        assert_eq!(field, "horses");
        assert!(message.contains("at most 4"), "{message}");
        let (field, message) = field_message(parse_ids(" , ").expect_err("none"));
        assert_eq!(field, "horses");
        assert!(message.contains("1 to 4"), "{message}");
        let (_, message) = field_message(parse_ids("bella").expect_err("not an id"));
        assert!(message.contains("`bella`"), "{message}");
    }
}
