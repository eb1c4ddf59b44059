//! The wire shapes of `/api/v1/riders`: a rider, a saved match, a session, their pages.

use serde::Serialize;
use utoipa::ToSchema;

use crate::domain::{HorseId, RiderId, RiderSessionId, SavedMatchId};
use crate::requests::matching::{MatchRequest, MatchResponse, Needs};

/// A rider: a pseudonym or initials (or none), a mass, a height and the therapy needs.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct RiderRecord {
    #[schema(format = Uuid)]
    pub id: RiderId,
    /// The pseudonym or initials; null when the centre gave none.
    pub name: Option<String>,
    /// kg, in (0, 250].
    pub mass_kg: f64,
    /// m, in (0, 2.5]; null when not given.
    pub height_m: Option<f64>,
    /// The `needs` of `POST /matches`; `{}` for none.
    pub needs: Needs,
    #[schema(format = DateTime)]
    pub created_at: String,
    #[schema(format = DateTime)]
    pub updated_at: String,
}

from_fields!(crate::service::riders::Rider => RiderRecord {
    id, name, mass_kg, height_m, needs, created_at, updated_at,
});

/// A page of riders.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct RiderPage {
    pub items: Vec<RiderRecord>,
    /// Pass as `after` for the next page; null on the last page.
    pub next: Option<String>,
}

/// A saved match: the request and the answer exactly as they were sent and answered, the
/// model version that answered and when.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct SavedMatchDoc {
    #[schema(format = Uuid)]
    pub id: SavedMatchId,
    #[schema(format = Uuid)]
    pub rider_id: RiderId,
    pub model_version: String,
    /// When it was saved.
    #[schema(format = DateTime)]
    pub created_at: String,
    /// The `POST /matches` request made from the rider as they were then.
    pub request: MatchRequest,
    /// The answer, byte for byte as it was answered then.
    pub answer: MatchResponse,
}

/// A saved match in a list: when, by which model version, for which request, and its best
/// horse (read it whole at its own address).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct SavedMatchBrief {
    #[schema(format = Uuid)]
    pub id: SavedMatchId,
    #[schema(format = Uuid)]
    pub rider_id: RiderId,
    pub model_version: String,
    #[schema(format = DateTime)]
    pub created_at: String,
    /// The request as it was sent.
    pub request: MatchRequest,
    /// Horses that passed every rule then.
    pub ranked_total: usize,
    /// The name of the best-ranked horse then; null when none passed.
    pub best: Option<String>,
}

/// A page of saved matches.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct SavedMatchPage {
    pub items: Vec<SavedMatchBrief>,
    /// Pass as `after` for the next page; null on the last page.
    pub next: Option<String>,
}

/// A session: which horse the rider rode, when, for how long, and how it went.
#[derive(Debug, Clone, Serialize, ToSchema)]
#[schema(as = RiderSession)]
pub struct SessionRecord {
    #[schema(format = Uuid)]
    pub id: RiderSessionId,
    #[schema(format = Uuid)]
    pub rider_id: RiderId,
    /// Null once the horse was deleted (the session stays, with the horse's name).
    #[schema(format = Uuid)]
    pub horse_id: Option<HorseId>,
    /// The horse's current name, or its name when the session was recorded if it is gone.
    pub horse_name: String,
    #[schema(format = Date)]
    pub date: String,
    pub minutes: i64,
    /// 1 (went badly) to 5 (went very well).
    pub outcome: i64,
    pub note: Option<String>,
    #[schema(format = DateTime)]
    pub created_at: String,
}

from_fields!(crate::service::riders::RiderSession => SessionRecord {
    id, rider_id, horse_id, horse_name, date, minutes, outcome, note, created_at,
});

/// A page of sessions.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct SessionPage {
    pub items: Vec<SessionRecord>,
    /// Pass as `after` for the next page; null on the last page.
    pub next: Option<String>,
}

/// The paging of the rider lists (docs/api.md#pagination), for the OpenAPI document.
#[derive(utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
#[allow(dead_code)]
pub(super) struct PageQuery {
    /// Page size, 1 to 500 (default 50).
    #[param(minimum = 1, maximum = 500)]
    pub limit: Option<u32>,
    /// The `next` of the previous page (an id); empty is none.
    #[param(
        pattern = r"^\s*([0-9a-fA-F]{8}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{12})?\s*$"
    )]
    pub after: Option<String>,
}

/// The 404 of an operation on a rider id that names no rider, as the operations document it.
#[derive(utoipa::IntoResponses)]
#[response(status = 404, description = "No such rider")]
pub struct NoSuchRider;
