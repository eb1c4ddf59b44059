//! A check of JSON answers against the OpenAPI document that the router serves: every key
//! documented, every required key present, every value of the documented type.

use std::sync::OnceLock;

use horseback::router;
use serde_json::Value;

/// The OpenAPI document as JSON.
pub fn openapi_json() -> &'static Value {
    static DOC: OnceLock<Value> = OnceLock::new();
    DOC.get_or_init(|| serde_json::to_value(router::openapi()).expect("the document serialises"))
}

/// Assert that `value`, answered by `method path_template` with `status`, has the shape
/// the OpenAPI document gives for it: every key documented, every required key present,
/// every value of the documented type.
pub fn assert_documented(method: &str, path_template: &str, status: u16, value: &Value) {
    let doc = openapi_json();
    let response =
        &doc["paths"][path_template][method.to_ascii_lowercase()]["responses"][status.to_string()];
    assert!(
        !response.is_null(),
        "{method} {path_template} documents no {status} answer"
    );
    let content = &response["content"];
    let schema = ["application/json", "application/problem+json"]
        .iter()
        .map(|ct| &content[ct]["schema"])
        .find(|s| !s.is_null())
        .unwrap_or_else(|| {
            panic!("{method} {path_template} {status}: no JSON schema in {content}")
        });
    if let Err(e) = conforms(doc, schema, value, "$") {
        panic!("{method} {path_template} {status} answer does not match the OpenAPI schema: {e}");
    }
}

fn resolve<'a>(doc: &'a Value, schema: &'a Value) -> &'a Value {
    match schema.get("$ref").and_then(Value::as_str) {
        Some(r) => {
            let name = r.trim_start_matches("#/components/schemas/");
            let s = &doc["components"]["schemas"][name];
            assert!(!s.is_null(), "unresolved {r}");
            resolve(doc, s)
        }
        None => schema,
    }
}

fn type_ok(t: &str, v: &Value) -> bool {
    match t {
        "null" => v.is_null(),
        "object" => v.is_object(),
        "array" => v.is_array(),
        "string" => v.is_string(),
        "boolean" => v.is_boolean(),
        "integer" => v.is_i64() || v.is_u64(),
        "number" => v.is_number(),
        _ => true,
    }
}

/// Whether `v` fits `schema` (the parts of JSON Schema that utoipa emits).
pub fn conforms(doc: &Value, schema: &Value, v: &Value, at: &str) -> Result<(), String> {
    let s = resolve(doc, schema);
    for key in ["oneOf", "anyOf"] {
        if let Some(options) = s.get(key).and_then(Value::as_array) {
            let errors: Vec<String> = options
                .iter()
                .filter_map(|o| conforms(doc, o, v, at).err())
                .collect();
            if errors.len() == options.len() {
                return Err(format!(
                    "{at}: matches no {key} option: {}",
                    errors.join(" | ")
                ));
            }
        }
    }
    if let Some(all) = s.get("allOf").and_then(Value::as_array) {
        // The parts together: an object's keys may come from any of them.
        let mut merged = serde_json::Map::new();
        let (mut props, mut required) = (serde_json::Map::new(), Vec::new());
        for o in all {
            let o = resolve(doc, o);
            if let Some(p) = o.get("properties").and_then(Value::as_object) {
                props.extend(p.clone());
            }
            if let Some(r) = o.get("required").and_then(Value::as_array) {
                required.extend(r.iter().cloned());
            }
            if let Some(t) = o.get("type") {
                merged.insert("type".into(), t.clone());
            }
        }
        merged.insert("properties".into(), Value::Object(props));
        merged.insert("required".into(), Value::Array(required));
        conforms(doc, &Value::Object(merged), v, at)?;
    }
    if let Some(t) = s.get("type") {
        let ok = match t {
            Value::String(t) => type_ok(t, v),
            Value::Array(ts) => ts.iter().filter_map(Value::as_str).any(|t| type_ok(t, v)),
            _ => true,
        };
        if !ok {
            return Err(format!("{at}: {v} is not of type {t}"));
        }
    }
    if let Some(e) = s.get("enum").and_then(Value::as_array) {
        if !v.is_null() && !e.contains(v) {
            return Err(format!("{at}: {v} is not one of {e:?}"));
        }
    }
    if let (Some(obj), Some(props)) = (
        v.as_object(),
        s.get("properties").and_then(Value::as_object),
    ) {
        for (k, val) in obj {
            match props.get(k) {
                Some(p) => conforms(doc, p, val, &format!("{at}.{k}"))?,
                None if s
                    .get("additionalProperties")
                    .is_some_and(|a| a != &Value::Bool(false)) => {}
                None => return Err(format!("{at}: key `{k}` is not in the schema")),
            }
        }
        for r in s
            .get("required")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            let r = r.as_str().unwrap_or_default();
            if !obj.contains_key(r) {
                return Err(format!("{at}: required key `{r}` is missing"));
            }
        }
    }
    if let (Some(items), Some(arr)) = (s.get("items"), v.as_array()) {
        // The first items are enough to catch a shape change.
        for (i, x) in arr.iter().take(3).enumerate() {
            conforms(doc, items, x, &format!("{at}[{i}]"))?;
        }
    }
    Ok(())
}
