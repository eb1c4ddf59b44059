//! The stateless model operations shared by the CLI and the HTTP API: each takes a serde
//! request (the JSON of docs/api.md#model-endpoints) and returns a serde response, or an
//! [`InvalidInput`](crate::problem::InvalidInput) naming the field that is wrong. Here too
//! what the validations of JSON bodies share (the request modules', the service's):
//! `problem` and `present`.

pub mod fit;
pub mod inverse_dynamics;
pub mod matching;
pub mod riders;
pub mod simulate;

use crate::problem::Problem;
use serde::{Deserialize, Deserializer};

/// A problem with the request field `field` (a JSON path such as `rider.mass_kg`).
pub(crate) fn problem(field: impl Into<String>, message: impl Into<String>) -> Problem {
    Problem {
        field: Some(field.into()),
        column: None,
        line: None,
        message: message.into(),
    }
}

/// A field that is present (`Some`), maybe as `null` (`Some(None)`); absent is `None` by
/// `#[serde(default)]`.
pub(crate) fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> Result<Option<Option<T>>, D::Error> {
    Option::<T>::deserialize(d).map(Some)
}
