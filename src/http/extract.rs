//! Extractors whose rejection is an [`ApiError`] (problem+json naming the field), and the
//! parsing of the small values that arrive in paths and query strings.

use std::collections::BTreeMap;

use axum::body::Bytes;
use axum::extract::{FromRequest, FromRequestParts, Request};
use axum::http::request::Parts;
use axum::http::{header, HeaderMap};
use serde::de::DeserializeOwned;
use uuid::Uuid;

use super::error::ApiError;
use super::strict_json::{Strict, UniqueKeys};
use crate::domain::RecordId;
use crate::problem::Problem;

/// A JSON body (`application/json` or `…+json`), deserialised with the path of the field
/// that is wrong: a syntax error is a 400, a wrong or missing field a 422 naming it.
///
/// `MAX` bounds the body in bytes, below the server's [`super::BODY_LIMIT_BYTES`] for an
/// endpoint whose input is small by nature ([`STRIDE_BODY_LIMIT_BYTES`]): a larger body is
/// a 413 before a byte of it is parsed (docs/api.md#model-endpoints).
#[derive(Debug, Clone)]
pub struct ApiJson<T, const MAX: usize = { super::BODY_LIMIT_BYTES }>(pub T);

/// The largest body of `/simulate` and `/fit`, bytes (2 MiB): their three series of at most
/// [`crate::requests::simulate::MAX_SAMPLES`] numbers each take under 1 MiB at full
/// precision, pretty-printed (32 bytes a number). Parsing a larger body would cost more than
/// the work it asks for before the sample bound could refuse it.
pub const STRIDE_BODY_LIMIT_BYTES: usize = 2 << 20;

impl<T: DeserializeOwned, S: Send + Sync, const MAX: usize> FromRequest<S> for ApiJson<T, MAX> {
    type Rejection = ApiError;

    async fn from_request(req: Request, _state: &S) -> Result<Self, ApiError> {
        if !is_json(req.headers()) {
            return Err(ApiError::unsupported_media_type(
                "send the request body as JSON, with `Content-Type: application/json`",
            ));
        }
        let bytes = if MAX < super::BODY_LIMIT_BYTES {
            bounded_body_bytes(req, MAX).await?
        } else {
            body_bytes(req).await?
        };
        parse_json(&bytes).map(ApiJson)
    }
}

/// Whether the request says its body is JSON.
pub fn is_json(headers: &HeaderMap) -> bool {
    media_type(headers).is_some_and(|m| {
        m == "application/json" || (m.starts_with("application/") && m.ends_with("+json"))
    })
}

/// The request's media type, lower case, without parameters.
pub fn media_type(headers: &HeaderMap) -> Option<String> {
    let v = headers.get(header::CONTENT_TYPE)?.to_str().ok()?;
    Some(
        v.split(';')
            .next()
            .unwrap_or("")
            .trim()
            .to_ascii_lowercase(),
    )
}

/// The whole body, refused as a 413 naming `max` when its `Content-Length` says it is over,
/// or as soon as more than `max` bytes have arrived.
async fn bounded_body_bytes(req: Request, max: usize) -> Result<Bytes, ApiError> {
    collect_within(req, max, || {
        ApiError::too_large(format!(
            "the request body is larger than this endpoint accepts ({} KiB): send one stride of at most {} samples",
            max >> 10,
            crate::requests::simulate::MAX_SAMPLES
        ))
    })
    .await
}

/// The body's length as its `Content-Length` declares it, if it does.
pub fn content_length(headers: &HeaderMap) -> Option<u64> {
    headers
        .get(header::CONTENT_LENGTH)?
        .to_str()
        .ok()?
        .trim()
        .parse()
        .ok()
}

/// The whole body; a body over the limit is a 413 problem.
pub async fn body_bytes(req: Request) -> Result<Bytes, ApiError> {
    collect_within(req, super::BODY_LIMIT_BYTES, || {
        ApiError::too_large(format!(
            "the request body is larger than this server accepts ({} MiB)",
            super::BODY_LIMIT_BYTES >> 20
        ))
    })
    .await
}

/// The body gathered into one buffer of its declared length, each chunk copied in as it
/// arrives and then let go: a 45 MB upload takes 45 MB, where gathering the chunks first
/// and joining them took twice that (docs/PERFORMANCE.md, "A long phone recording"). Over
/// `max` (declared, or as it arrives): `too_large`.
async fn collect_within(
    req: Request,
    max: usize,
    too_large: impl Fn() -> ApiError,
) -> Result<Bytes, ApiError> {
    use http_body_util::BodyExt;
    let declared = content_length(req.headers());
    if declared.is_some_and(|n| n > max as u64) {
        return Err(too_large());
    }
    let mut buf = bytes::BytesMut::with_capacity(declared.unwrap_or(0) as usize);
    let mut body = req.into_body();
    while let Some(frame) = body.frame().await {
        let frame = frame.map_err(|e| {
            let over = std::error::Error::source(&e)
                .is_some_and(|s| s.is::<http_body_util::LengthLimitError>());
            if over {
                too_large()
            } else {
                ApiError::bad_request(format!("the request body could not be read: {e}"))
            }
        })?;
        if let Ok(data) = frame.into_data() {
            if buf.len() + data.len() > max {
                return Err(too_large());
            }
            buf.extend_from_slice(&data);
        }
    }
    Ok(buf.freeze())
}

/// Deserialise JSON, naming the field that is wrong.
///
/// The body is read strictly ([`super::strict_json`]): a struct only from an object, and
/// no key twice; trailing text after the value is a syntax error.
pub fn parse_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    let value = serde_path_to_error::deserialize::<_, UniqueKeys>(&mut *de).map_err(json_error)?;
    de.end()
        .map_err(|e| ApiError::bad_request(format!("the request body is not valid JSON: {e}")))?;
    if let Some(field) = nul_in(&value.0, "") {
        return Err(nul_error(&field));
    }
    serde_path_to_error::deserialize::<_, T>(Strict(&value.0)).map_err(json_error)
}

/// The path of the first string (or key) in `v` that holds a NUL character, if any. No
/// text of the service may hold one: PostgreSQL's text cannot, so neither backend takes it.
fn nul_in(v: &serde_json::Value, path: &str) -> Option<String> {
    let here = |p: &str| {
        if p.is_empty() {
            "body".to_string()
        } else {
            p.to_string()
        }
    };
    match v {
        serde_json::Value::String(s) if s.contains('\0') => Some(here(path)),
        serde_json::Value::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(i, x)| nul_in(x, &format!("{path}[{i}]"))),
        serde_json::Value::Object(m) => m.iter().find_map(|(k, x)| {
            let p = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            if k.contains('\0') {
                Some(here(path))
            } else {
                nul_in(x, &p)
            }
        }),
        _ => None,
    }
}

/// A 422 for a NUL character in `field`.
pub fn nul_error(field: &str) -> ApiError {
    let message = "holds a NUL character (\\u0000 or %00), which no text here can hold: remove it"
        .to_string();
    ApiError::invalid(
        format!("field `{field}`: {message}"),
        vec![Problem {
            field: Some(field.to_string()),
            column: None,
            line: None,
            message,
        }],
    )
}

/// Refuse a NUL character in any name or value of `fields` (a query string, a form).
pub fn refuse_nul(fields: &BTreeMap<String, String>) -> Result<(), ApiError> {
    match fields
        .iter()
        .find(|(k, v)| k.contains('\0') || v.contains('\0'))
    {
        Some((k, _)) => Err(nul_error(&k.replace('\0', "\\u0000"))),
        None => Ok(()),
    }
}

/// A JSON error as a 400 (syntax) or a 422 naming the field (data).
fn json_error(e: serde_path_to_error::Error<serde_json::Error>) -> ApiError {
    let path = e.path().to_string();
    let inner = e.into_inner();
    if !inner.is_data() {
        return ApiError::bad_request(format!("the request body is not valid JSON: {inner}"));
    }
    let message = inner.to_string();
    let field = field_of(&path, &message);
    ApiError::invalid(
        format!("field `{field}`: {message}"),
        vec![Problem {
            field: Some(field),
            column: None,
            line: None,
            message,
        }],
    )
}

/// The field a serde message is about: the path, or for a missing or unknown field the
/// name in the message appended to the path of the object that lacks or has it.
fn field_of(path: &str, message: &str) -> String {
    let named = ["missing field `", "unknown field `", "duplicate field `"]
        .iter()
        .find_map(|p| message.strip_prefix(p))
        .and_then(|rest| rest.split('`').next());
    let base = if path == "." { "" } else { path };
    // serde_path_to_error already ends the path with an unknown field's name.
    let named = named.filter(|n| !(base == *n || base.ends_with(&format!(".{n}"))));
    match named {
        Some(name) if base.is_empty() => name.to_string(),
        Some(name) => format!("{base}.{name}"),
        None if base.is_empty() => "body".to_string(),
        None => base.to_string(),
    }
}

/// The query string as name → value (the last value of a repeated name wins).
#[derive(Debug, Clone, Default)]
pub struct QueryMap(pub BTreeMap<String, String>);

impl<S: Send + Sync> FromRequestParts<S> for QueryMap {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, ApiError> {
        let q = parts.uri.query().unwrap_or("");
        let map = axum::extract::Query::<Vec<(String, String)>>::try_from_uri(&parts.uri)
            .map(|axum::extract::Query(pairs)| QueryMap(pairs.into_iter().collect()))
            .map_err(|e| {
                ApiError::bad_request(format!(
                    "the query string `{q}` is not valid: {}",
                    e.body_text()
                ))
            })?;
        refuse_nul(&map.0)?;
        Ok(map)
    }
}

impl QueryMap {
    /// Refuse names not in `known` (a typo such as `limt` would otherwise be ignored).
    pub fn only(&self, known: &[&str]) -> Result<(), ApiError> {
        let errors: Vec<Problem> = self
            .0
            .keys()
            .filter(|k| !known.contains(&k.as_str()))
            .map(|k| Problem {
                field: Some(k.clone()),
                column: None,
                line: None,
                message: format!(
                    "unknown query parameter `{k}`; this endpoint takes {}",
                    known.join(", ")
                ),
            })
            .collect();
        if errors.is_empty() {
            Ok(())
        } else {
            Err(ApiError::invalid("unknown query parameters", errors))
        }
    }

    /// A non-empty value.
    pub fn get(&self, name: &str) -> Option<&str> {
        self.given(name).filter(|s| !s.is_empty())
    }

    /// The value as given, trimmed, even when empty: for a parameter whose empty value is
    /// refused (an enum, a number, a flag) rather than taken as absent.
    pub fn given(&self, name: &str) -> Option<&str> {
        self.0.get(name).map(|s| s.trim())
    }

    /// `limit`: default 50, 1 to 500 (docs/api.md#pagination).
    /// Given but empty (`limit=`) is refused: the schema says a whole number, and a link
    /// that lost its value should not silently fall back to the default.
    pub fn limit(&self) -> Result<u32, ApiError> {
        match self.given("limit") {
            None => Ok(DEFAULT_LIMIT),
            Some(v) => match v.parse::<u32>() {
                Ok(n) if (1..=MAX_LIMIT).contains(&n) => Ok(n),
                _ => Err(ApiError::field(
                    "limit",
                    format!("`{v}` is not a page size: give a whole number from 1 to {MAX_LIMIT}, or leave `limit` out for {DEFAULT_LIMIT}"),
                )),
            },
        }
    }

    /// `after`: the `next` of the previous page (an id).
    pub fn after(&self) -> Result<Option<Uuid>, ApiError> {
        self.get("after")
            .map(|v| {
                Uuid::parse_str(v).map_err(|_| {
                    ApiError::field(
                        "after",
                        format!("`{v}` is not an id: give the `next` of the previous page"),
                    )
                })
            })
            .transpose()
    }
}

/// The default page size of list endpoints.
pub const DEFAULT_LIMIT: u32 = 50;
/// The largest page size.
pub const MAX_LIMIT: u32 = 500;

/// The ids a route's path carries, parsed from its parameters in order: one id, or two
/// (a rider's and a saved match's). A parameter that is not a UUID names nothing: the
/// error says which and what it should have named.
pub trait PathIds: Sized {
    fn from_params(params: &[(String, String)]) -> Result<Self, NotAnId>;
}

/// A path parameter that is not an id of the record it should name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NotAnId {
    /// What it should have named ("horse").
    pub what: &'static str,
    /// The text given.
    pub raw: String,
}

impl NotAnId {
    /// In words, for the 404 of both front ends.
    pub fn detail(&self) -> String {
        format!("there is no {} `{}`: ids are UUIDs", self.what, self.raw)
    }
}

fn path_id<T: RecordId>(param: Option<&(String, String)>) -> Result<T, NotAnId> {
    let raw = param.map(|(_, v)| v.as_str()).unwrap_or_default();
    raw.parse().map_err(|_| NotAnId {
        what: T::WHAT,
        raw: raw.to_string(),
    })
}

impl<T: RecordId> PathIds for T {
    fn from_params(params: &[(String, String)]) -> Result<T, NotAnId> {
        path_id(params.first())
    }
}

impl<A: RecordId, B: RecordId> PathIds for (A, B) {
    fn from_params(params: &[(String, String)]) -> Result<(A, B), NotAnId> {
        Ok((path_id(params.first())?, path_id(params.get(1))?))
    }
}

/// The path's parameters as given, for [`PathIds`]; a route without any is a bug (500).
pub async fn path_params(parts: &mut Parts) -> Result<Vec<(String, String)>, ApiError> {
    axum::extract::Path::<Vec<(String, String)>>::from_request_parts(parts, &())
        .await
        .map(|axum::extract::Path(p)| p)
        .map_err(|e| ApiError::internal(format!("the route's path parameters: {e}")))
}

/// The typed ids of an API route's path (`IdPath(id): IdPath<HorseId>`); a parameter that
/// is not a UUID is the same 404 problem as an id that names nothing.
#[derive(Debug, Clone, Copy)]
pub struct IdPath<T>(pub T);

impl<S: Send + Sync, T: PathIds> FromRequestParts<S> for IdPath<T> {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, ApiError> {
        let params = path_params(parts).await?;
        T::from_params(&params)
            .map(IdPath)
            .map_err(|e| ApiError::not_found(e.detail()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Inner {
        y_m: Vec<f64>,
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Outer {
        mass_kg: f64,
        com: Inner,
    }

    #[test]
    fn json_errors_name_the_field_by_its_path() {
        let e = parse_json::<Outer>(br#"{"mass_kg": "heavy", "com": {"y_m": []}}"#).unwrap_err();
        assert_eq!(e.errors[0].field.as_deref(), Some("mass_kg"));
        let e = parse_json::<Outer>(br#"{"mass_kg": 1, "com": {}}"#).unwrap_err();
        assert_eq!(e.errors[0].field.as_deref(), Some("com.y_m"));
        let e =
            parse_json::<Outer>(br#"{"mass_kg": 1, "com": {"y_m": []}, "masss": 2}"#).unwrap_err();
        assert_eq!(e.errors[0].field.as_deref(), Some("masss"));
        let e = parse_json::<Outer>(br#"{"mass_kg": 1, "#).unwrap_err();
        assert_eq!(e.status, axum::http::StatusCode::BAD_REQUEST);
    }
}
