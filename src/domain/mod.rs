//! The names of things that every layer passes around: the ids of the stored records
//! ([`HorseId`], [`TrialId`], …) and the states a record can be in ([`Status`], [`JobKind`],
//! [`Role`]). They are types, so a horse's id passed where a trial's is expected, or a
//! misspelt status, does not compile; each is read from and written to the database as
//! the text the schema stores (docs/ARCHITECTURE.md, "Ids and states"). [`dates`] is the
//! one reader of a typed calendar day.

/// `sqlx` for the `Any` driver: `$t` read from and written to a TEXT column as its
/// `Display` text, parsed back through `FromStr` (a text that does not parse is a decoding
/// error that names it).
macro_rules! text_column {
    ($t:ty) => {
        impl sqlx::Type<sqlx::Any> for $t {
            fn type_info() -> sqlx::any::AnyTypeInfo {
                <String as sqlx::Type<sqlx::Any>>::type_info()
            }

            fn compatible(ty: &sqlx::any::AnyTypeInfo) -> bool {
                <String as sqlx::Type<sqlx::Any>>::compatible(ty)
            }
        }

        impl<'q> sqlx::Encode<'q, sqlx::Any> for $t {
            fn encode_by_ref(
                &self,
                buf: &mut <sqlx::Any as sqlx::Database>::ArgumentBuffer<'q>,
            ) -> Result<sqlx::encode::IsNull, sqlx::error::BoxDynError> {
                <String as sqlx::Encode<'q, sqlx::Any>>::encode(self.to_string(), buf)
            }
        }

        impl<'r> sqlx::Decode<'r, sqlx::Any> for $t {
            fn decode(value: sqlx::any::AnyValueRef<'r>) -> Result<Self, sqlx::error::BoxDynError> {
                let text = <&str as sqlx::Decode<'r, sqlx::Any>>::decode(value)?;
                Ok(text.parse()?)
            }
        }
    };
}
pub(crate) use text_column;

pub mod dates;
mod ids;
mod states;

pub use dates::{parse_day, BadDay, DAY_FORMS};
pub use ids::{
    HorseId, JobId, MalformedId, RecordId, RiderId, RiderSessionId, SavedMatchId, TokenId, TrialId,
};
pub use states::{JobKind, Role, Status, UnknownName, UnknownRole};
pub mod plausible;
pub use plausible::Plausible;
