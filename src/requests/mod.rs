//! The stateless model operations shared by the CLI and the HTTP API: each takes a serde
//! request (the JSON of docs/api.md#model-endpoints) and returns a serde response, or an
//! [`InvalidInput`](crate::problem::InvalidInput) naming the field that is wrong.

pub mod fit;
pub mod inverse_dynamics;
pub mod matching;
pub mod riders;
pub mod simulate;
