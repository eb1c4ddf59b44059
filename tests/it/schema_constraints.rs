//! The OpenAPI document states the constraints the server enforces: the enums
//! of `kind`, `format`, `status`, `role` and `side`, the bounds of `limit`, masses, sample
//! rates and plot axes, the least lengths of the model endpoints' arrays and a token name
//! that is not empty. Each bound is compared with the constant the server checks, so the
//! document cannot drift from the validation; and no answer is an untyped `{}`.

use serde_json::Value;

use super::api_helpers::openapi_json;

/// The schema of query parameter `name` of `method path`, `$ref`s resolved.
fn param(method: &str, path: &str, name: &str) -> Value {
    let doc = openapi_json();
    let params = doc["paths"][path][method]["parameters"]
        .as_array()
        .unwrap_or_else(|| panic!("{method} {path} has no parameters"));
    let p = params
        .iter()
        .find(|p| p["name"] == name)
        .unwrap_or_else(|| panic!("{method} {path} has no parameter `{name}`"));
    resolve(&p["schema"])
}

/// A named component schema.
fn component(name: &str) -> Value {
    let s = &openapi_json()["components"]["schemas"][name];
    assert!(s.is_object(), "no schema `{name}`");
    s.clone()
}

/// A property of a component, `$ref`s and `oneOf [null, …]` resolved.
fn property(schema: &str, name: &str) -> Value {
    let p = &component(schema)["properties"][name];
    assert!(p.is_object(), "{schema} has no property `{name}`");
    resolve(p)
}

fn resolve(s: &Value) -> Value {
    if let Some(r) = s["$ref"].as_str() {
        return component(r.trim_start_matches("#/components/schemas/"));
    }
    if let Some(options) = s["oneOf"].as_array() {
        if let Some(o) = options.iter().find(|o| o["type"] != "null") {
            return resolve(o);
        }
    }
    s.clone()
}

fn strings(v: &Value) -> Vec<&str> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_str().expect("a string"))
        .collect()
}

fn number(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("no `{key}` in {v}"))
}

#[test]
fn query_parameters_state_their_enums_and_bounds() {
    let max = f64::from(horseback::http::extract::MAX_LIMIT);
    for path in ["/api/v1/horses", "/api/v1/horses/{id}/trials"] {
        let limit = param("get", path, "limit");
        assert_eq!(
            (number(&limit, "minimum"), number(&limit, "maximum")),
            (1.0, max),
            "{path}"
        );
        // An id, or empty (the server takes `after=` as no cursor).
        let after = param("get", path, "after");
        assert!(
            after["pattern"]
                .as_str()
                .is_some_and(|p| p.contains("{12}")),
            "{path}: {after}"
        );
    }
    assert_eq!(
        strings(&param("get", "/api/v1/horses/{id}/trials", "status")["enum"]),
        ["queued", "running", "done", "failed"]
    );
    assert_eq!(
        strings(&param("get", "/api/v1/trials/{id}/plot.svg", "kind")["enum"]),
        ["back", "jrf", "grf", "timeline"]
    );
    assert_eq!(
        strings(&param("get", "/api/v1/trials/{id}/series", "format")["enum"]),
        ["json", "csv"]
    );
    let upload = "/api/v1/horses/{id}/trials";
    assert_eq!(
        strings(&param("post", upload, "side")["enum"]),
        ["left", "right"]
    );
    assert_eq!(
        strings(&param("post", upload, "condition")["enum"]),
        ["unloaded", "surcingle", "loaded"]
    );
    assert_eq!(
        strings(&param("post", upload, "model")["enum"]),
        ["full", "approximate"]
    );
    let load = param("post", upload, "load_kg");
    assert_eq!(
        (number(&load, "exclusiveMinimum"), number(&load, "maximum")),
        (0.0, 200.0)
    );

    let rider_max = horseback::api::predictions::MAX_RIDER_MASS_KG;
    for path in [
        "/api/v1/horses/{id}/prediction",
        "/api/v1/horses/{id}/prediction/plot.svg",
    ] {
        let m = param("get", path, "rider_mass_kg");
        assert_eq!(number(&m, "minimum"), 8.0, "{path}");
        assert_eq!(number(&m, "maximum"), rider_max, "{path}");
    }
    for path in [
        "/api/v1/horses/{id}/prediction/plot.svg",
        "/api/v1/trials/{id}/plot.svg",
    ] {
        let y = param("get", path, "y_max");
        assert_eq!(number(&y, "exclusiveMinimum"), 0.0, "{path}");
        assert_eq!(
            number(&y, "maximum"),
            horseback::plot::MAX_Y_MAX_N,
            "{path}"
        );
    }
}

#[test]
fn bodies_state_their_bounds_and_least_lengths() {
    use horseback::requests::{matching, simulate};
    for (schema, arrays, least) in [
        (
            "SimulateRequest",
            &["shoulder_jrf_n", "hip_jrf_n"][..],
            simulate::MIN_SAMPLES,
        ),
        (
            "FitRequest",
            &["shoulder_jrf_n", "hip_jrf_n", "measured_back_force_n"][..],
            horseback::model::fit::MIN_SAMPLES,
        ),
    ] {
        assert_eq!(
            number(&property(schema, "fs_hz"), "exclusiveMinimum"),
            0.0,
            "{schema}"
        );
        assert_eq!(
            number(&property(schema, "load_kg"), "exclusiveMinimum"),
            0.0,
            "{schema}"
        );
        for a in arrays {
            assert_eq!(
                number(&property(schema, a), "minItems"),
                least as f64,
                "{schema}.{a}"
            );
        }
        // `back_model` may be left out but not sent as null.
        assert!(
            property(schema, "back_model")["enum"].is_array(),
            "{schema}"
        );
        assert!(!strings(&component(schema)["required"]).contains(&"back_model"));
    }
    for name in horseback::model::back::COEFFICIENT_NAMES {
        assert_eq!(
            number(&property("Coefficients", name), "exclusiveMinimum"),
            0.0,
            "{name}"
        );
    }
    assert_eq!(
        number(
            &property("InverseDynamicsRequest", "fs_hz"),
            "exclusiveMinimum"
        ),
        0.0
    );
    assert_eq!(
        number(&property("InverseDynamicsRequest", "segments"), "minItems"),
        1.0
    );
    for m in ["mass_kg", "inertia_kgm2"] {
        assert_eq!(
            number(&property("SegmentInput", m), "exclusiveMinimum"),
            0.0,
            "{m}"
        );
    }
    assert!(property("SegmentInput", "name")["pattern"].is_string());
    for p in ["y_m", "z_m"] {
        assert_eq!(number(&property("PointSeries", p), "minItems"), 3.0, "{p}");
    }

    let rider_mass = property("Rider", "mass_kg");
    let (low, high) = horseback::domain::plausible::RIDER_MASS_KG.hard;
    assert_eq!(number(&rider_mass, "minimum"), low);
    assert_eq!(number(&rider_mass, "maximum"), high);
    assert_eq!(high, matching::MAX_RIDER_MASS_KG);
    let limit = property("MatchRequest", "limit");
    assert_eq!(number(&limit, "minimum"), 1.0);
    assert_eq!(number(&limit, "maximum"), matching::MAX_LIMIT as f64);
    assert_eq!(
        number(&property("MatchRequest", "excluded_limit"), "maximum"),
        matching::MAX_EXCLUDED_LIMIT as f64
    );
    let ratio = property("Needs", "max_load_ratio");
    assert_eq!(
        (
            number(&ratio, "exclusiveMinimum"),
            number(&ratio, "maximum")
        ),
        (0.0, 1.0)
    );

    let name = property("CreateToken", "name");
    assert_eq!(number(&name, "minLength"), 1.0);
    assert_eq!(
        number(&name, "maxLength"),
        horseback::auth::tokens::NAME_CHARS as f64
    );
    assert!(
        name["pattern"].is_string(),
        "a blank name is refused: {name}"
    );
    assert_eq!(
        strings(&property("CreateToken", "role")["enum"]),
        ["viewer", "editor", "admin"]
    );
}

#[test]
fn answers_state_their_enums() {
    assert_eq!(
        strings(&property("Job", "kind")["enum"]),
        ["process_trial", "recompute_predictions"]
    );
    assert_eq!(
        strings(&property("Job", "status")["enum"]),
        ["queued", "running", "done", "failed"]
    );
    for schema in ["Trial", "TrialListItem", "TrialResults"] {
        assert_eq!(
            strings(&property(schema, "side")["enum"]),
            ["left", "right"],
            "{schema}"
        );
    }
    assert_eq!(
        strings(&property("Trial", "format")["enum"]),
        ["csv", "json", "c3d", "imu"]
    );
    assert_eq!(
        strings(&property("PredictionBrief", "source")["enum"]),
        ["fitted", "measured_imu", "breed_mass", "breed_template"]
    );
}

/// Every JSON answer has a schema that says what it is: no `{}` and no bare `object`.
#[test]
fn no_json_answer_is_untyped() {
    let doc = openapi_json();
    for (path, item) in doc["paths"].as_object().expect("paths") {
        for (method, op) in item.as_object().expect("path item") {
            for (status, r) in op["responses"].as_object().expect("responses") {
                let Some(s) = r["content"]["application/json"].get("schema") else {
                    continue;
                };
                let untyped = s.as_object().is_some_and(|o| o.is_empty())
                    || (s["type"] == "object" && s.get("properties").is_none());
                assert!(!untyped, "{method} {path} {status}: {s}");
            }
        }
    }
}

#[test]
fn horse_bodies_state_the_bounds_the_service_checks() {
    use horseback::service::horses::bounds;
    for schema in ["CreateHorse", "UpdateHorse"] {
        // Both ends of a hard range are inclusive (docs/plausible-input.md).
        for (field, (low, high)) in [
            ("mass_kg", bounds::MASS_KG),
            ("height_m", bounds::HEIGHT_M),
            ("age_years", bounds::AGE_YEARS),
        ] {
            let p = property(schema, field);
            assert_eq!(number(&p, "minimum"), low, "{schema}.{field}");
            assert_eq!(number(&p, "maximum"), high, "{schema}.{field}");
        }
        for (field, max) in [
            ("name", bounds::NAME_CHARS),
            ("breed", bounds::BREED_CHARS),
            ("sex", bounds::SEX_CHARS),
            ("notes", bounds::NOTES_CHARS),
        ] {
            assert_eq!(
                number(&property(schema, field), "maxLength"),
                max as f64,
                "{schema}.{field}"
            );
        }
        for field in ["name", "breed"] {
            assert!(
                property(schema, field)["pattern"].is_string(),
                "{schema}.{field}: a blank value is refused"
            );
        }
    }
    // A patch may leave out the required fields but not clear them with null.
    let patch = component("UpdateHorse");
    for field in ["name", "breed", "mass_kg"] {
        let p = &patch["properties"][field];
        assert!(
            p.get("oneOf").is_none()
                && p["type"] != serde_json::json!(["string", "null"])
                && p["type"] != serde_json::json!(["number", "null"]),
            "UpdateHorse.{field} is not nullable: {p}"
        );
    }
    for field in ["height_m", "age_years", "sex", "notes"] {
        let p = &patch["properties"][field];
        assert!(
            p.to_string().contains("null"),
            "UpdateHorse.{field}: null clears it: {p}"
        );
    }
}

#[test]
fn rider_and_session_bodies_state_the_hard_ranges_of_the_plausible_table() {
    use horseback::domain::plausible::{RIDER_HEIGHT_M, RIDER_MASS_KG, SESSION_MINUTES};
    for (schema, field, row) in [
        ("NewRider", "mass_kg", RIDER_MASS_KG),
        ("NewRider", "height_m", RIDER_HEIGHT_M),
        ("RiderPatch", "mass_kg", RIDER_MASS_KG),
        ("RiderPatch", "height_m", RIDER_HEIGHT_M),
        ("Rider", "height_m", RIDER_HEIGHT_M),
        ("NewSession", "minutes", SESSION_MINUTES),
    ] {
        let p = property(schema, field);
        assert_eq!(number(&p, "minimum"), row.hard.0, "{schema}.{field}");
        assert_eq!(number(&p, "maximum"), row.hard.1, "{schema}.{field}");
    }
    for schema in [
        "CreateHorse",
        "UpdateHorse",
        "NewRider",
        "RiderPatch",
        "NewSession",
    ] {
        assert_eq!(
            property(schema, "confirm_unusual")["type"],
            "boolean",
            "{schema}"
        );
    }
}
