//! The states a record can be in, as enums: a trial's and a job's [`Status`], a job's
//! [`JobKind`], a token's [`Role`]. Each is stored as the lower-case name the schema's
//! CHECK constraints list, and read back through [`FromStr`]; a stored name that is none of
//! them is a decoding error naming it, not a silent default.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A stored or given name that is not one of a state's names.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{name}` is not a {what}: give {choices}")]
pub struct UnknownName {
    pub name: String,
    pub what: &'static str,
    pub choices: &'static str,
}

/// The words of a state enum: its names, parsing, display and its database column.
macro_rules! named_states {
    ($t:ident, $err:ty, $mk_err:expr, { $($v:ident => $s:literal),* $(,)? }) => {
        impl $t {
            /// Every state, in order.
            pub const ALL: &'static [$t] = &[$($t::$v),*];

            /// The name as stored and sent.
            pub fn as_str(self) -> &'static str {
                match self {
                    $($t::$v => $s),*
                }
            }
        }

        impl fmt::Display for $t {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
            }
        }

        impl FromStr for $t {
            type Err = $err;

            fn from_str(s: &str) -> Result<$t, $err> {
                let name = s.trim();
                $t::ALL
                    .iter()
                    .copied()
                    .find(|v| v.as_str() == name)
                    .ok_or_else(|| $mk_err(s))
            }
        }

        text_column!($t);
    };
}

fn unknown(what: &'static str, choices: &'static str) -> impl Fn(&str) -> UnknownName {
    move |name| UnknownName {
        name: name.to_string(),
        what,
        choices,
    }
}

/// Where a trial, or the job that processes it, is: `queued` → `running` → `done` or
/// `failed` (a transient failure goes back to `queued`, to be retried later).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    Queued,
    Running,
    Done,
    Failed,
}

named_states!(Status, UnknownName,
    unknown("status", "queued, running, done or failed"), {
    Queued => "queued",
    Running => "running",
    Done => "done",
    Failed => "failed",
});

impl Status {
    /// Still to finish: queued or running.
    pub fn is_active(self) -> bool {
        matches!(self, Status::Queued | Status::Running)
    }

    /// Finished, well or not.
    pub fn is_finished(self) -> bool {
        !self.is_active()
    }
}

/// What a job does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JobKind {
    /// Process one trial (its `trial_id`).
    ProcessTrial,
    /// Recompute the predictions of a breed's horses and the breed models.
    RecomputePredictions,
}

named_states!(JobKind, UnknownName,
    unknown("job kind", "process_trial or recompute_predictions"), {
    ProcessTrial => "process_trial",
    RecomputePredictions => "recompute_predictions",
});

/// What a caller may do; each role includes the ones before it.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Read everything, run matches and the stateless model endpoints.
    Viewer,
    /// Also create and change horses, upload and reprocess trials.
    Editor,
    /// Also delete, and manage tokens.
    Admin,
}

named_states!(Role, UnknownRole,
    |s: &str| UnknownRole(s.to_string()), {
    Viewer => "viewer",
    Editor => "editor",
    Admin => "admin",
});

impl Role {
    /// What the role may do, in words for the pages ("… who may {this}").
    pub fn in_words(self) -> &'static str {
        match self {
            Role::Viewer => "look at horses and run matches",
            Role::Editor => "look, run matches, add and change horses and upload trials",
            Role::Admin => "do everything, including deleting and managing access keys",
        }
    }
}

/// A role name that is not one of the three.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{0}` is not a role: give viewer, editor or admin")]
pub struct UnknownRole(pub String);

#[cfg(test)]
mod tests {
    use super::*;

    /// The names are the schema's: the CHECK constraints of the migrations list them.
    #[test]
    fn the_names_are_the_ones_the_schema_checks() {
        let schema = concat!(
            include_str!("../../migrations/sqlite/20250101000000_initial.sql"),
            include_str!("../../migrations/sqlite/20261214000002_auth.sql"),
        );
        for s in Status::ALL {
            assert!(
                schema.contains(&format!("'{s}'")),
                "{s} is in the trials CHECK"
            );
        }
        for r in Role::ALL {
            assert!(
                schema.contains(&format!("'{r}'")),
                "{r} is in the tokens CHECK"
            );
        }
    }

    #[test]
    fn each_name_reads_back_as_its_state_and_serde_agrees() {
        for s in Status::ALL {
            assert_eq!(s.as_str().parse::<Status>(), Ok(*s));
            assert_eq!(serde_json::to_value(s).unwrap(), s.as_str());
        }
        for k in JobKind::ALL {
            assert_eq!(k.as_str().parse::<JobKind>(), Ok(*k));
            assert_eq!(serde_json::to_value(k).unwrap(), k.as_str());
        }
        for r in Role::ALL {
            assert_eq!(r.as_str().parse::<Role>(), Ok(*r));
            assert_eq!(serde_json::to_value(r).unwrap(), r.as_str());
        }
    }

    #[test]
    fn an_unknown_name_is_refused_with_the_choices() {
        let e = "finished".parse::<Status>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "`finished` is not a status: give queued, running, done or failed"
        );
        let e = "something_else".parse::<JobKind>().unwrap_err();
        assert!(
            e.to_string()
                .contains("process_trial or recompute_predictions"),
            "{e}"
        );
        assert_eq!("owner".parse::<Role>(), Err(UnknownRole("owner".into())));
    }

    #[test]
    fn roles_nest_in_the_order_given() {
        assert!(Role::Viewer < Role::Editor && Role::Editor < Role::Admin);
    }
}
