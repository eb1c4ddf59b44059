//! The names of things that every layer passes around: the ids of the stored records
//! ([`HorseId`], [`TrialId`], …) and the states a record can be in ([`Status`], [`JobKind`],
//! [`Role`]). They are types, so a horse's id passed where a trial's is expected, or a
//! misspelt status, does not compile; each is read from and written to the database as
//! the text the schema stores (docs/ARCHITECTURE.md, "Ids and states").

mod ids;
mod states;

pub use ids::{
    HorseId, JobId, MalformedId, RecordId, RiderId, RiderSessionId, SavedMatchId, TokenId, TrialId,
};
pub use states::{JobKind, Role, Status, UnknownName, UnknownRole};
