//! Record ids: UUID v7 newtypes, one a table, written as the hyphenated lower-case text the
//! schema stores (`ORDER BY id` is creation order) and shown in the API and the pages.

use std::fmt;
use std::str::FromStr;

use uuid::Uuid;

/// Text that is not a UUID, given where an id was expected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{text}` is not an id: ids are UUIDs such as 0190b5c2-7e1d-7c3a-9f55-3c4a1b2d9e10")]
pub struct MalformedId {
    pub text: String,
}

/// An id of a stored record, with the word for what it names ("horse", "saved match"), for
/// the 404 that answers an id naming nothing.
pub trait RecordId: FromStr<Err = MalformedId> + Copy + fmt::Display {
    /// What the id names, in words.
    const WHAT: &'static str;
}

macro_rules! id_type {
    ($(#[$doc:meta])* $name:ident, $what:literal) => {
        $(#[$doc])*
        #[derive(
            Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash,
            serde::Serialize, serde::Deserialize,
        )]
        #[serde(transparent)]
        pub struct $name(Uuid);

        impl $name {
            /// A fresh id (UUID v7: later ids sort after earlier ones). Not `Default`: an id
            /// made up where one was missing would name nothing.
            pub fn fresh() -> Self {
                $name(Uuid::now_v7())
            }

            /// The UUID it is.
            pub fn uuid(self) -> Uuid {
                self.0
            }
        }

        impl RecordId for $name {
            const WHAT: &'static str = $what;
        }

        impl From<Uuid> for $name {
            fn from(u: Uuid) -> Self {
                $name(u)
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                fmt::Display::fmt(&self.0.hyphenated(), f)
            }
        }

        impl FromStr for $name {
            type Err = MalformedId;

            fn from_str(text: &str) -> Result<Self, MalformedId> {
                Uuid::parse_str(text).map($name).map_err(|_| MalformedId {
                    text: text.to_string(),
                })
            }
        }

        impl utoipa::PartialSchema for $name {
            fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
                utoipa::openapi::ObjectBuilder::new()
                    .schema_type(utoipa::openapi::schema::Type::String)
                    .format(Some(utoipa::openapi::SchemaFormat::KnownFormat(
                        utoipa::openapi::KnownFormat::Uuid,
                    )))
                    .into()
            }
        }

        impl utoipa::ToSchema for $name {}

        text_column!($name);
    };
}

id_type!(
    /// A horse's id (`horses.id`).
    HorseId,
    "horse"
);
id_type!(
    /// A trial's id (`trials.id`; its upload, result, fit and field result share it).
    TrialId,
    "trial"
);
id_type!(
    /// A rider's id (`riders.id`).
    RiderId,
    "rider"
);
id_type!(
    /// A queued job's id (`jobs.id`).
    JobId,
    "job"
);
id_type!(
    /// An API token's id (`tokens.id`), not the secret token itself.
    TokenId,
    "token"
);
id_type!(
    /// A saved match's id (`saved_matches.id`).
    SavedMatchId,
    "saved match"
);
id_type!(
    /// A rider's session's id (`rider_sessions.id`).
    RiderSessionId,
    "rider's session"
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_id_is_written_as_the_hyphenated_lower_case_text_it_was_read_from() {
        let text = "0190b5c2-7e1d-7c3a-9f55-3c4a1b2d9e10";
        let id: HorseId = text.parse().expect("a UUID");
        assert_eq!(id.to_string(), text);
        let upper: HorseId = text.to_uppercase().parse().expect("a UUID in capitals");
        assert_eq!(upper, id, "the same id whatever the case it was given in");
        assert_eq!(serde_json::to_value(id).unwrap(), serde_json::json!(text));
    }

    #[test]
    fn text_that_is_not_a_uuid_is_refused_naming_it() {
        let err = "h1".parse::<TrialId>().unwrap_err();
        assert_eq!(err.text, "h1");
        assert!(err.to_string().contains("`h1` is not an id"), "{err}");
        assert!(serde_json::from_str::<TrialId>("\"not-an-id\"").is_err());
    }

    #[test]
    fn new_ids_sort_in_the_order_they_were_made() {
        let ids: Vec<JobId> = (0..50).map(|_| JobId::fresh()).collect();
        let mut sorted = ids.clone();
        sorted.sort();
        assert_eq!(ids, sorted);
        let texts: Vec<String> = ids.iter().map(ToString::to_string).collect();
        let mut sorted_texts = texts.clone();
        sorted_texts.sort();
        assert_eq!(
            texts, sorted_texts,
            "and so do their texts, as `ORDER BY id` needs"
        );
    }
}
