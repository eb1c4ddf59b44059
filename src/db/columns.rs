//! The column kinds the `Any` driver does not read or write as this crate needs: JSON in
//! a TEXT column, a flag in an INTEGER one, and an optional `f64` bound so that PostgreSQL
//! gets a NULL `double precision`.

use sqlx::Any;

use crate::ingest::Format;
use crate::model::Side;

// A trial's format and a result's side are TEXT columns holding their names; a name this
// server does not know is a decoding error naming it, as a job's status is.
crate::domain::text_column!(Format);
crate::domain::text_column!(Side);

/// The stored `side` of a trial that saw none (a phone recording sees the whole back).
pub const NO_SIDE: &str = "none";

/// A trial's stored side as text: its name, or [`NO_SIDE`].
pub fn side_text(side: Option<Side>) -> &'static str {
    side.map_or(NO_SIDE, Side::as_str)
}

/// A trial's `side` column: `left`, `right` or [`NO_SIDE`] (`: side` in `from_row!`).
/// Anything else is a decoding error naming it.
pub(crate) fn side_column(
    row: &sqlx::any::AnyRow,
    column: &str,
) -> Result<Option<Side>, sqlx::Error> {
    let text: String = sqlx::Row::try_get(row, column)?;
    if text == NO_SIDE {
        return Ok(None);
    }
    text.parse()
        .map(Some)
        .map_err(|e| sqlx::Error::ColumnDecode {
            index: column.to_string(),
            source: Box::new(e),
        })
}

/// A value as JSON text, for a TEXT column (the `Any` driver binds no `Json`).
pub(crate) fn json_text<T: serde::Serialize + ?Sized>(value: &T) -> Result<String, sqlx::Error> {
    serde_json::to_string(value).map_err(|e| sqlx::Error::Encode(e.into()))
}

/// A TEXT column holding JSON, read into `T` by [`json_column`] (sqlx's `Json` needs a
/// decoder the `Any` driver lacks).
pub struct JsonText<T>(T);

impl<T> sqlx::Type<Any> for JsonText<T> {
    fn type_info() -> sqlx::any::AnyTypeInfo {
        <String as sqlx::Type<Any>>::type_info()
    }

    fn compatible(ty: &sqlx::any::AnyTypeInfo) -> bool {
        <String as sqlx::Type<Any>>::compatible(ty)
    }
}

impl<'r, T: serde::de::DeserializeOwned> sqlx::Decode<'r, Any> for JsonText<T> {
    fn decode(value: sqlx::any::AnyValueRef<'r>) -> Result<Self, sqlx::error::BoxDynError> {
        let text = <&str as sqlx::Decode<'r, Any>>::decode(value)?;
        Ok(JsonText(serde_json::from_str(text)?))
    }
}

/// A JSON TEXT column of `row` read into `T` (`: json` in `from_row!`).
pub(crate) fn json_column<T: serde::de::DeserializeOwned>(
    row: &sqlx::any::AnyRow,
    column: &str,
) -> Result<T, sqlx::Error> {
    Ok(sqlx::Row::try_get::<JsonText<T>, _>(row, column)?.0)
}

/// A flag column of `row` (`: flag` in `from_row!`).
pub(crate) fn flag_column(row: &sqlx::any::AnyRow, column: &str) -> Result<bool, sqlx::Error> {
    Ok(sqlx::Row::try_get::<Flag, _>(row, column)?.0 != 0)
}

/// An optional `f64` to bind: bind every `Option<f64>` through [`real`]. sqlx 0.8.6's `Any`
/// driver sends a NULL `f64` to PostgreSQL as a NULL `real` (4 bytes; the two float kinds are
/// swapped in `AnyArguments::convert_to`, sqlx issue #4284). PostgreSQL then prepares the
/// cached statement with a 4-byte parameter, and the next call with a number fails with
/// "incorrect binary data format". This sends a NULL as the kind that arrives as a NULL
/// `double precision`; `tests/it/backends/` fails if an upgrade of sqlx changes that.
pub struct Real(Option<f64>);

/// See [`Real`].
pub fn real(v: Option<f64>) -> Real {
    Real(v)
}

impl sqlx::Type<Any> for Real {
    fn type_info() -> sqlx::any::AnyTypeInfo {
        <f64 as sqlx::Type<Any>>::type_info()
    }
}

impl<'q> sqlx::Encode<'q, Any> for Real {
    fn encode_by_ref(
        &self,
        buf: &mut sqlx_core::any::AnyArgumentBuffer<'q>,
    ) -> Result<sqlx::encode::IsNull, sqlx::error::BoxDynError> {
        match self.0 {
            Some(v) => {
                buf.0.push(sqlx_core::any::AnyValueKind::Double(v));
                Ok(sqlx::encode::IsNull::No)
            }
            None => {
                buf.0.push(sqlx_core::any::AnyValueKind::Null(
                    sqlx::any::AnyTypeInfoKind::Real,
                ));
                Ok(sqlx::encode::IsNull::Yes)
            }
        }
    }
}

/// A flag column (`INTEGER` 0/1 with a CHECK on both backends), read as a `bool` by
/// [`flag_column`]: the `Any` driver decodes a `bool` only from a boolean.
pub struct Flag(i64);

impl sqlx::Type<Any> for Flag {
    fn type_info() -> sqlx::any::AnyTypeInfo {
        <i64 as sqlx::Type<Any>>::type_info()
    }

    fn compatible(ty: &sqlx::any::AnyTypeInfo) -> bool {
        <i64 as sqlx::Type<Any>>::compatible(ty)
    }
}

impl<'r> sqlx::Decode<'r, Any> for Flag {
    fn decode(value: sqlx::any::AnyValueRef<'r>) -> Result<Self, sqlx::error::BoxDynError> {
        Ok(Flag(<i64 as sqlx::Decode<'r, Any>>::decode(value)?))
    }
}
