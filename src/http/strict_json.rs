//! JSON read as strictly as the OpenAPI document describes it.
//!
//! serde's derived `Deserialize` for a struct accepts a JSON array as well as an object
//! (the fields by position), so `"needs": [null, null]` or a whole body `["Bella", …]` was
//! read as if the fields had been named, although the document says "an object". And a
//! JSON object with a key twice is read by `serde_json::Value` as its last value. Here a
//! body is first read into a [`Value`], refusing a repeated key (as serde's derive does for
//! a struct), then deserialised from that value by [`Strict`], which answers a struct only
//! from an object. Everything else is `serde_json::Value`'s own deserialiser, so numbers,
//! strings, options and enums read as before.

use std::collections::HashSet;
use std::fmt;

use serde::de::{self, DeserializeSeed, Deserializer, Error as _, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use serde_json::{Map, Value};

/// A JSON value whose objects have no key twice.
pub struct UniqueKeys(pub Value);

impl<'de> Deserialize<'de> for UniqueKeys {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(UniqueKeysVisitor).map(UniqueKeys)
    }
}

struct UniqueKeysVisitor;

impl<'de> Visitor<'de> for UniqueKeysVisitor {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::String(v.to_string()))
    }
    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }
    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_none<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        UniqueKeys::deserialize(d).map(|u| u.0)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1 << 16));
        while let Some(UniqueKeys(v)) = seq.next_element()? {
            out.push(v);
        }
        Ok(Value::Array(out))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut out = Map::new();
        let mut seen = HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            if !seen.insert(key.clone()) {
                return Err(A::Error::custom(format_args!(
                    "duplicate field `{key}`: give each field once"
                )));
            }
            let UniqueKeys(v) = map.next_value()?;
            out.insert(key, v);
        }
        Ok(Value::Object(out))
    }
}

/// A deserialiser over a [`Value`] that reads a struct only from an object.
pub struct Strict<'a>(pub &'a Value);

type Error = serde_json::Error;

impl<'de> Deserializer<'de> for Strict<'de> {
    type Error = Error;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        match self.0 {
            Value::Array(items) => visitor.visit_seq(StrictSeq(items.iter())),
            Value::Object(map) => visitor.visit_map(StrictMap {
                entries: map.iter(),
                value: None,
            }),
            scalar => scalar.deserialize_any(visitor),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        match self.0 {
            Value::Null => visitor.visit_none(),
            _ => visitor.visit_some(self),
        }
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Error> {
        match self.0 {
            Value::Object(_) => self.deserialize_any(visitor),
            other => Err(Error::invalid_type(unexpected(other), &visitor)),
        }
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, Error> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        name: &'static str,
        variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Error> {
        self.0.deserialize_enum(name, variants, visitor)
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        unit unit_struct seq tuple tuple_struct map identifier ignored_any
    }
}

fn unexpected(v: &Value) -> de::Unexpected<'_> {
    match v {
        Value::Null => de::Unexpected::Unit,
        Value::Bool(b) => de::Unexpected::Bool(*b),
        Value::Number(n) => match n.as_f64() {
            Some(f) => de::Unexpected::Float(f),
            None => de::Unexpected::Other("number"),
        },
        Value::String(s) => de::Unexpected::Str(s),
        Value::Array(_) => de::Unexpected::Seq,
        Value::Object(_) => de::Unexpected::Map,
    }
}

struct StrictSeq<'a>(std::slice::Iter<'a, Value>);

impl<'de> SeqAccess<'de> for StrictSeq<'de> {
    type Error = Error;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, Error> {
        self.0
            .next()
            .map(|v| seed.deserialize(Strict(v)))
            .transpose()
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.0.len())
    }
}

struct StrictMap<'a> {
    entries: serde_json::map::Iter<'a>,
    value: Option<&'a Value>,
}

impl<'de> MapAccess<'de> for StrictMap<'de> {
    type Error = Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, Error> {
        match self.entries.next() {
            Some((k, v)) => {
                self.value = Some(v);
                seed.deserialize(de::value::BorrowedStrDeserializer::<Error>::new(k.as_str()))
                    .map(Some)
            }
            None => Ok(None),
        }
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, Error> {
        let v = self
            .value
            .take()
            .ok_or_else(|| Error::custom("a value was asked for before its key"))?;
        seed.deserialize(Strict(v))
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.entries.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Inner {
        a: f64,
        #[serde(default)]
        b: Option<String>,
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Outer {
        inner: Option<Inner>,
        list: Vec<Inner>,
        kind: Kind,
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(rename_all = "snake_case")]
    enum Kind {
        Walk,
    }

    fn read<T: for<'de> Deserialize<'de>>(text: &str) -> Result<T, String> {
        let UniqueKeys(v) = serde_json::from_str(text).map_err(|e| e.to_string())?;
        T::deserialize(Strict(&v)).map_err(|e| e.to_string())
    }

    #[test]
    fn an_object_reads_as_serde_would() {
        let o: Outer =
            read(r#"{"inner": {"a": 1}, "list": [{"a": 2.5, "b": "x"}], "kind": "walk"}"#).unwrap();
        assert_eq!(o.inner, Some(Inner { a: 1.0, b: None }));
        assert_eq!(
            o.list,
            vec![Inner {
                a: 2.5,
                b: Some("x".into())
            }]
        );
        let o: Outer = read(r#"{"inner": null, "list": [], "kind": "walk"}"#).unwrap();
        assert_eq!(o.inner, None);
    }

    #[test]
    fn a_struct_is_not_read_from_an_array() {
        // serde_json alone takes these by position.
        assert!(serde_json::from_str::<Inner>("[1, null]").is_ok());
        let e = read::<Inner>("[1, null]").unwrap_err();
        assert!(e.contains("invalid type: sequence"), "{e}");
        let e = read::<Outer>(r#"{"inner": [1], "list": [], "kind": "walk"}"#).unwrap_err();
        assert!(e.contains("invalid type: sequence"), "{e}");
        let e = read::<Outer>(r#"{"inner": null, "list": [[1]], "kind": "walk"}"#).unwrap_err();
        assert!(e.contains("invalid type: sequence"), "{e}");
    }

    #[test]
    fn a_repeated_key_is_refused_at_any_depth() {
        let e = read::<Inner>(r#"{"a": 1, "a": 2}"#).unwrap_err();
        assert!(e.contains("duplicate field `a`"), "{e}");
        let e =
            read::<Outer>(r#"{"inner": {"a": 1, "b": "x", "b": "y"}, "list": [], "kind": "walk"}"#)
                .unwrap_err();
        assert!(e.contains("duplicate field `b`"), "{e}");
    }

    #[test]
    fn unknown_fields_and_wrong_types_are_still_named() {
        let e = read::<Inner>(r#"{"a": 1, "c": 2}"#).unwrap_err();
        assert!(e.contains("unknown field `c`"), "{e}");
        let e = read::<Inner>(r#"{"a": "one"}"#).unwrap_err();
        assert!(e.contains("invalid type: string"), "{e}");
        let e = read::<Inner>(r#"{"b": "x"}"#).unwrap_err();
        assert!(e.contains("missing field `a`"), "{e}");
    }
}
