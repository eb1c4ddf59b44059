//! The unit tests of [`super`] (`riders.rs`).

use super::*;
use crate::model::bands::Intensity;
use crate::requests::matching::TargetIn;

fn fields(e: &InvalidInput) -> Vec<&str> {
    e.problems
        .iter()
        .filter_map(|p| p.field.as_deref())
        .collect()
}

fn rider(mass_kg: f64) -> NewRider {
    NewRider {
        name: None,
        mass_kg,
        height_m: None,
        needs: None,
        confirm_unusual: false,
    }
}

fn session() -> NewSession {
    NewSession {
        horse_id: "0193B3C4-5D6E-7F80-9A1B-2C3D4E5F6A7B".to_string(),
        date: "2026-12-16".to_string(),
        minutes: 30,
        outcome: 4,
        note: Some("  settled ".to_string()),
        confirm_unusual: false,
    }
}

fn day(y: i32, m: u8, d: u8) -> time::Date {
    time::Date::from_calendar_date(y, time::Month::try_from(m).expect("month"), d).expect("date")
}

#[test]
fn the_issue_example_rider_validates_with_its_preset() {
    let body: NewRider = serde_json::from_str(
        r#"{"name": "R. K.", "mass_kg": 45, "height_m": 1.42, "needs": {"intensity": "gentle"}}"#,
    )
    .expect("parses");
    let r = body.validate().expect("valid");
    assert_eq!(r.name.as_deref(), Some("R. K."));
    assert_eq!(r.mass_kg, 45.0);
    assert_eq!(r.height_m, Some(1.42));
    assert_eq!(r.needs.intensity, Some(Intensity::Gentle));
}

#[test]
fn a_diagnosis_or_any_unknown_field_is_refused() {
    let e = serde_json::from_str::<NewRider>(r#"{"mass_kg": 45, "diagnosis": "x"}"#)
        .expect_err("unknown field");
    assert!(e.to_string().contains("diagnosis"), "{e}");
}

#[test]
fn a_name_is_trimmed_empty_is_none_and_sixty_characters_is_the_most() {
    let named = |n: &str| NewRider {
        name: Some(n.to_string()),
        ..rider(45.0)
    };
    assert_eq!(
        named("  R. K. ").validate().expect("ok").name.as_deref(),
        Some("R. K.")
    );
    assert_eq!(named("   ").validate().expect("ok").name, None);
    assert_eq!(
        named(&"é".repeat(60))
            .validate()
            .expect("ok")
            .name
            .map(|n| n.chars().count()),
        Some(60)
    );
    let e = named(&"é".repeat(61)).validate().expect_err("61");
    assert_eq!(fields(&e), ["name"]);
    assert!(
        e.problems[0].message.contains("61 characters") && e.problems[0].message.contains("60")
    );
    let e = named("R.\nK.").validate().expect_err("line break");
    assert_eq!(fields(&e), ["name"]);
}

#[test]
fn mass_and_height_bounds_are_the_match_requests_named_as_rider_fields() {
    // The ends of the hard range are unusual (docs/plausible-input.md): confirmed, they pass.
    let confirmed = |m: f64| NewRider {
        confirm_unusual: true,
        ..rider(m)
    };
    assert!(confirmed(250.0).validate().is_ok());
    assert!(confirmed(8.0).validate().is_ok());
    let e = rider(250.0).validate().expect_err("unusual");
    assert!(crate::domain::plausible::asks_confirmation(&e.problems[0]));
    for m in [0.0, -1.0, 7.99, 250.01] {
        let e = confirmed(m).validate().expect_err("out of range");
        assert_eq!(fields(&e), ["mass_kg"], "{m}");
        assert!(
            e.problems[0].message.contains("this service accepts"),
            "{}",
            e.problems[0].message
        );
    }
    let tall = NewRider {
        height_m: Some(2.51),
        ..rider(45.0)
    };
    assert_eq!(fields(&tall.validate().expect_err("tall")), ["height_m"]);
    let ok = NewRider {
        height_m: Some(2.5),
        ..confirmed(45.0)
    };
    assert!(ok.validate().is_ok());
}

#[test]
fn needs_are_checked_by_the_match_validation_with_their_field_path() {
    let r = NewRider {
        needs: Some(Needs {
            max_load_ratio: Some(1.5),
            peak_force_n: Some(TargetIn {
                min: Some(900.0),
                max: Some(400.0),
            }),
            ..Needs::default()
        }),
        ..rider(45.0)
    };
    let e = r.validate().expect_err("bad needs");
    let mut f = fields(&e);
    f.sort_unstable();
    assert_eq!(f, ["needs.max_load_ratio", "needs.peak_force_n.min"]);
}

#[test]
fn a_patch_changes_only_what_it_names_and_cannot_clear_the_mass() {
    let p: RiderPatch =
        serde_json::from_str(r#"{"height_m": null, "needs": null}"#).expect("parses");
    let c = p.validate().expect("valid");
    assert_eq!(
        c,
        RiderChanges {
            name: None,
            mass_kg: None,
            height_m: Some(None),
            needs: Some(Needs::default()),
        }
    );
    let p: RiderPatch =
        serde_json::from_str(r#"{"name": " Lou ", "mass_kg": 50}"#).expect("parses");
    let c = p.validate().expect("valid");
    assert_eq!(c.name, Some(Some("Lou".to_string())));
    assert_eq!(c.mass_kg, Some(50.0));
    assert_eq!(c.needs, None);
    let p: RiderPatch = serde_json::from_str(r#"{"name": ""}"#).expect("parses");
    assert_eq!(
        p.validate().expect("valid").name,
        Some(None),
        "empty clears"
    );
    let p: RiderPatch =
        serde_json::from_str(r#"{"mass_kg": null, "height_m": 3}"#).expect("parses");
    let e = p.validate().expect_err("null mass, too tall");
    assert_eq!(fields(&e), ["mass_kg", "height_m"]);
    assert!(e.problems[0].message.contains("cannot be cleared"));
    let p: RiderPatch =
        serde_json::from_str(r#"{"needs": {"max_load_ratio": 0}}"#).expect("parses");
    assert_eq!(
        fields(&p.validate().expect_err("ratio 0")),
        ["needs.max_load_ratio"]
    );
}

#[test]
fn a_session_is_normalised() {
    let s = session().validate(day(2026, 12, 16)).expect("valid");
    assert_eq!(
        s.horse_id.to_string(),
        "0193b3c4-5d6e-7f80-9a1b-2c3d4e5f6a7b"
    );
    assert_eq!(s.date_text(), "2026-12-16");
    assert_eq!((s.minutes, s.outcome), (30, 4));
    assert_eq!(s.note.as_deref(), Some("settled"));
    let blank = NewSession {
        note: Some(" ".to_string()),
        ..session()
    };
    assert_eq!(blank.validate(day(2026, 12, 16)).expect("valid").note, None);
}

#[test]
fn a_session_date_is_a_real_day_at_most_one_after_today() {
    let today = day(2026, 12, 16);
    let on = |d: &str| {
        NewSession {
            date: d.to_string(),
            ..session()
        }
        .validate(today)
    };
    assert!(on("2026-12-17").is_ok(), "tomorrow is allowed");
    assert!(on("2024-02-29").is_ok(), "a leap day");
    for (typed, stored) in [
        ("16.12.2026", "2026-12-16"),
        (" 5.1.2026 ", "2026-01-05"),
        ("17.12.2026", "2026-12-17"),
    ] {
        assert_eq!(on(typed).expect(typed).date_text(), stored, "{typed}");
    }
    for bad in [
        "2026-12-18",
        "18.12.2026",
        "2026-02-31",
        "31.02.2026",
        "2026-13-01",
        "2026-2-3",
        "16/12/2026",
        "2026-12-2316.12.2026",
        "2026-12-16T10:00",
        "today",
        "",
    ] {
        let e = on(bad).expect_err(bad);
        assert_eq!(fields(&e), ["date"], "{bad}");
    }
    let glued = on("2026-12-2323.12.2026").expect_err("glued").problems[0]
        .message
        .clone();
    for part in ["YYYY-MM-DD", "DD.MM.YYYY", "2026-12-23", "23.12.2026"] {
        assert!(glued.contains(part), "{part}: {glued}");
    }
    assert!(on("18.12.2026").expect_err("future").problems[0]
        .message
        .contains("2026-12-18 is in the future"));
    assert!(on("2026-12-18").expect_err("future").problems[0]
        .message
        .contains("2026-12-17"));
    // The last day of a year: tomorrow is in the next one.
    let new_year = NewSession {
        date: "2027-01-01".to_string(),
        ..session()
    };
    assert!(new_year.validate(day(2026, 12, 31)).is_ok());
}

#[test]
fn minutes_outcome_note_and_horse_id_have_their_bounds_all_reported_at_once() {
    let today = day(2026, 12, 16);
    for (minutes, outcome) in [(1, 1), (600, 5)] {
        let s = NewSession {
            minutes,
            outcome,
            confirm_unusual: true,
            ..session()
        };
        assert!(s.validate(today).is_ok(), "{minutes} {outcome}");
    }
    let bad = NewSession {
        horse_id: "bella".to_string(),
        minutes: 601,
        outcome: 0,
        note: Some("x".repeat(501)),
        ..session()
    };
    let e = bad.validate(today).expect_err("four problems");
    assert_eq!(fields(&e), ["horse_id", "minutes", "outcome", "note"]);
    assert!(
        e.problems[1]
            .message
            .contains("longest session this service accepts, 600")
            && e.problems[1].message.contains("601")
    );
    assert!(e.problems[2].message.contains("1 to 5"));
    assert!(e.problems[3].message.contains("500"));
    let e = NewSession {
        minutes: 0,
        outcome: 6,
        ..session()
    }
    .validate(today)
    .expect_err("two");
    assert_eq!(fields(&e), ["minutes", "outcome"]);
}

#[test]
fn the_schemas_state_the_bounds_that_validate_checks() {
    let schema = |s: utoipa::openapi::RefOr<utoipa::openapi::schema::Schema>| {
        serde_json::to_value(s).expect("serialises")["properties"].clone()
    };
    let r = schema(<NewRider as utoipa::PartialSchema>::schema());
    assert_eq!(r["mass_kg"]["minimum"], 8.0);
    assert_eq!(r["mass_kg"]["maximum"], 250.0);
    assert_eq!(r["height_m"]["maximum"], 2.5);
    assert_eq!(r["name"]["maxLength"], 60);
    let p = schema(<RiderPatch as utoipa::PartialSchema>::schema());
    assert_eq!(p["mass_kg"]["maximum"], 250.0);
    let s = schema(<NewSession as utoipa::PartialSchema>::schema());
    assert_eq!(
        (
            s["minutes"]["minimum"].clone(),
            s["minutes"]["maximum"].clone()
        ),
        (1.into(), 600.into())
    );
    assert_eq!(
        (
            s["outcome"]["minimum"].clone(),
            s["outcome"]["maximum"].clone()
        ),
        (1.into(), 5.into())
    );
    assert_eq!(s["note"]["maxLength"], 500);
}
