//! Riders and their therapy sessions: the JSON bodies of `POST /riders`,
//! `PATCH /riders/{id}` and `POST /riders/{id}/sessions`, and their validation.
//!
//! Each `validate` returns every problem at once, each naming its field, the bound and how
//! to fix it ([`InvalidInput`]), or the normalised values to store ([`RiderFields`],
//! [`RiderChanges`], [`SessionFields`]). The rider's mass, height and needs are checked by
//! the validation of `POST /matches` itself ([`super::matching::criteria`]), so a rider
//! that validates here can always be matched.
//!
//! Personal data kept small: a rider is a pseudonym or initials (or nothing), a mass, an
//! optional height and the needs. There is no field for a diagnosis, and none is accepted
//! (unknown fields are refused).

pub use crate::db::rider_sessions::SessionFields;
pub use crate::db::riders::{RiderChanges, RiderFields};
use crate::domain::HorseId;
use serde::{Deserialize, Deserializer, Serialize};

use super::matching::{criteria, MatchRequest, Needs, Rider, MAX_RIDER_MASS_KG};
use crate::problem::{InvalidInput, Problem};

/// Longest rider name (a pseudonym or initials), characters after trimming.
pub const MAX_NAME_CHARS: usize = 60;
/// Longest session note, characters after trimming.
pub const MAX_NOTE_CHARS: usize = 500;
/// Longest session, minutes (ten hours: a typing mistake beyond).
pub const MAX_SESSION_MINUTES: i64 = 600;
/// The outcome scale: 1 (went badly) to 5 (went very well).
pub const MAX_OUTCOME: i64 = 5;

/// `POST /riders` body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NewRider {
    /// A pseudonym or initials ("R. K."), never required: at most 60 characters, trimmed;
    /// empty means none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(
        max_length = 60,
        pattern = r"^[^\u0000-\u001f\u007f-\u009f]*$",
        example = "R. K."
    )]
    pub name: Option<String>,
    /// Body mass, kg, in (0, 250].
    #[schema(exclusive_minimum = 0.0, maximum = 250.0, example = 45.0)]
    pub mass_kg: f64,
    /// Height, m, in (0, 2.5].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0.0, maximum = 2.5, example = 1.42)]
    pub height_m: Option<f64>,
    /// The therapy needs: the same object as in `POST /matches`; none when left out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub needs: Option<Needs>,
}

/// `PATCH /riders/{id}` body: the fields to change; `null` clears `name` and `height_m`,
/// and sets `needs` to none. `needs` is replaced as a whole, not merged.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(default, deny_unknown_fields)]
pub struct RiderPatch {
    #[serde(deserialize_with = "present", skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<String>, max_length = 60, pattern = r"^[^\u0000-\u001f\u007f-\u009f]*$")]
    pub name: Option<Option<String>>,
    /// Required: `null` is refused.
    #[serde(deserialize_with = "present", skip_serializing_if = "Option::is_none")]
    #[schema(value_type = f64, exclusive_minimum = 0.0, maximum = 250.0)]
    pub mass_kg: Option<Option<f64>>,
    #[serde(deserialize_with = "present", skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<f64>, exclusive_minimum = 0.0, maximum = 2.5)]
    pub height_m: Option<Option<f64>>,
    #[serde(deserialize_with = "present", skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Needs>)]
    pub needs: Option<Option<Needs>>,
}

/// `POST /riders/{id}/sessions` body: which horse the rider rode, when, for how long and
/// how it went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NewSession {
    #[schema(format = Uuid)]
    pub horse_id: String,
    /// The day of the session, `YYYY-MM-DD`: a real calendar date, at most one day after
    /// today (UTC).
    #[schema(format = Date, example = "2026-12-16")]
    pub date: String,
    /// Length of the session, minutes, 1 to 600.
    #[schema(minimum = 1, maximum = 600, example = 30)]
    pub minutes: i64,
    /// How it went, 1 (badly) to 5 (very well).
    #[schema(minimum = 1, maximum = 5, example = 4)]
    pub outcome: i64,
    /// In words ("too much movement", "settled"): at most 500 characters, trimmed; empty
    /// means none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(max_length = 500)]
    pub note: Option<String>,
}

impl SessionFields {
    /// The date as stored, `YYYY-MM-DD`.
    pub fn date_text(&self) -> String {
        format!(
            "{:04}-{:02}-{:02}",
            self.date.year(),
            u8::from(self.date.month()),
            self.date.day()
        )
    }
}

impl NewRider {
    /// The rider to store, or every problem with this body.
    pub fn validate(&self) -> Result<RiderFields, InvalidInput> {
        let mut problems = Vec::new();
        let name = optional_text("name", self.name.as_deref(), &NAME, &mut problems);
        let needs = self.needs.clone().unwrap_or_default();
        problems.extend(match_problems(Some(self.mass_kg), self.height_m, &needs));
        finish(problems)?;
        Ok(RiderFields {
            name,
            mass_kg: self.mass_kg,
            height_m: self.height_m,
            needs,
        })
    }
}

impl RiderPatch {
    /// The changes to apply, or every problem with this body.
    pub fn validate(&self) -> Result<RiderChanges, InvalidInput> {
        let mut problems = Vec::new();
        let name = self
            .name
            .as_ref()
            .map(|n| optional_text("name", n.as_deref(), &NAME, &mut problems));
        let mass_kg = match self.mass_kg {
            Some(None) => {
                problems.push(problem(
                    "mass_kg",
                    format!("a rider's mass cannot be cleared: give it in kg, more than 0 and at most {MAX_RIDER_MASS_KG}, or leave the field out"),
                ));
                None
            }
            m => m.flatten(),
        };
        let needs = self.needs.clone().map(Option::unwrap_or_default);
        problems.extend(match_problems(
            mass_kg,
            self.height_m.flatten(),
            needs.as_ref().unwrap_or(&Needs::default()),
        ));
        finish(problems)?;
        Ok(RiderChanges {
            name,
            mass_kg,
            height_m: self.height_m,
            needs,
        })
    }
}

impl NewSession {
    /// The session to store, or every problem with this body. `today` is the server's
    /// date (UTC); a session may lie one day after it, for centres east of UTC whose
    /// local date is already tomorrow.
    pub fn validate(&self, today: time::Date) -> Result<SessionFields, InvalidInput> {
        let mut problems = Vec::new();
        let horse_id = match self.horse_id.trim().parse::<HorseId>() {
            Ok(id) => Some(id),
            Err(_) => {
                problems.push(problem(
                    "horse_id",
                    "is not a horse id: give the `id` of a horse (a UUID such as 0193b3c4-5d6e-7f80-9a1b-2c3d4e5f6a7b)",
                ));
                None
            }
        };
        let date = session_date(&self.date, today, &mut problems);
        let minutes = whole_number(
            "minutes",
            self.minutes,
            MAX_SESSION_MINUTES,
            "minutes: the length of the session",
            &mut problems,
        );
        let outcome = whole_number(
            "outcome",
            self.outcome,
            MAX_OUTCOME,
            "on the scale 1 (went badly) to 5 (went very well)",
            &mut problems,
        );
        let note = optional_text("note", self.note.as_deref(), &NOTE, &mut problems);
        match (horse_id, date, minutes, outcome) {
            (Some(horse_id), Some(date), Some(minutes), Some(outcome)) if problems.is_empty() => {
                Ok(SessionFields {
                    horse_id,
                    date,
                    // In range, so they fit.
                    minutes: minutes as u16,
                    outcome: outcome as u8,
                    note,
                })
            }
            _ => Err(InvalidInput { problems }),
        }
    }

    /// [`validate`](Self::validate) against the current UTC date.
    pub fn validate_now(&self) -> Result<SessionFields, InvalidInput> {
        self.validate(time::OffsetDateTime::now_utc().date())
    }
}

/// How a free-text field is checked.
struct TextRule {
    max_chars: usize,
    /// How to fix a text that breaks the rule.
    hint: &'static str,
    /// Refuse line breaks and other control characters.
    one_line: bool,
}

const NAME: TextRule = TextRule {
    max_chars: MAX_NAME_CHARS,
    hint: "use a pseudonym or initials",
    one_line: true,
};

const NOTE: TextRule = TextRule {
    max_chars: MAX_NOTE_CHARS,
    hint: "shorten it",
    one_line: false,
};

fn problem(field: &str, message: impl Into<String>) -> Problem {
    Problem {
        field: Some(field.to_string()),
        column: None,
        line: None,
        message: message.into(),
    }
}

fn finish(problems: Vec<Problem>) -> Result<(), InvalidInput> {
    if problems.is_empty() {
        Ok(())
    } else {
        Err(InvalidInput { problems })
    }
}

/// A field that is present (`Some`), maybe as `null` (`Some(None)`); absent is `None` by
/// `#[serde(default)]`.
fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> Result<Option<Option<T>>, D::Error> {
    Option::<T>::deserialize(d).map(Some)
}

/// Optional free text, trimmed: empty is none; breaking `rule` is a problem.
fn optional_text(
    field: &str,
    text: Option<&str>,
    rule: &TextRule,
    problems: &mut Vec<Problem>,
) -> Option<String> {
    let text = text.map(str::trim).filter(|t| !t.is_empty())?;
    let (chars, max, hint) = (text.chars().count(), rule.max_chars, rule.hint);
    if chars > max {
        problems.push(problem(
            field,
            format!("is {chars} characters long, more than the {max} allowed: {hint}"),
        ));
        return None;
    }
    if rule.one_line && text.chars().any(char::is_control) {
        problems.push(problem(
            field,
            format!(
                "holds a line break or another control character: write it on one line ({hint})"
            ),
        ));
        return None;
    }
    Some(text.to_string())
}

/// A whole number in `1..=max`, or a problem naming the bound.
fn whole_number(
    field: &str,
    value: i64,
    max: i64,
    what: &str,
    problems: &mut Vec<Problem>,
) -> Option<i64> {
    if (1..=max).contains(&value) {
        Some(value)
    } else {
        problems.push(problem(
            field,
            format!("must be a whole number from 1 to {max} ({what}), is {value}"),
        ));
        None
    }
}

/// The session's day: exactly `YYYY-MM-DD`, in the calendar, not after `today` + 1.
fn session_date(text: &str, today: time::Date, problems: &mut Vec<Problem>) -> Option<time::Date> {
    let format = time::macros::format_description!("[year]-[month]-[day]");
    let text = text.trim();
    let shaped = text.len() == 10
        && text.bytes().enumerate().all(|(i, b)| match i {
            4 | 7 => b == b'-',
            _ => b.is_ascii_digit(),
        });
    let date = if shaped {
        time::Date::parse(text, &format).ok()
    } else {
        None
    };
    let Some(date) = date else {
        let why = if shaped {
            "is not a date in the calendar"
        } else {
            "is not a date in the form YYYY-MM-DD"
        };
        problems.push(problem(
            "date",
            format!(
                "\"{}\" {why}: give the day of the session as year-month-day, e.g. 2026-12-16",
                text.chars().take(40).collect::<String>()
            ),
        ));
        return None;
    };
    let latest = today.next_day().unwrap_or(today);
    if date > latest {
        problems.push(problem(
            "date",
            format!("{text} is in the future: a session can be recorded for at most one day after today ({latest}); record it once it took place"),
        ));
        return None;
    }
    Some(date)
}

/// The problems `POST /matches` finds with this mass, height and needs, named as the
/// rider's fields (`mass_kg`, not `rider.mass_kg`): one validation serves both. A mass
/// not given (a patch that leaves it) is checked as a valid placeholder.
fn match_problems(mass_kg: Option<f64>, height_m: Option<f64>, needs: &Needs) -> Vec<Problem> {
    let probe = MatchRequest {
        rider: Rider {
            mass_kg: mass_kg.unwrap_or(MAX_RIDER_MASS_KG),
            height_m,
        },
        needs: needs.clone(),
        limit: None,
        excluded_limit: None,
    };
    let Err(e) = criteria(&probe) else {
        return Vec::new();
    };
    e.problems
        .into_iter()
        .map(|mut p| {
            if let Some(own) = p.field.as_deref().and_then(|f| f.strip_prefix("rider.")) {
                p.field = Some(own.to_string());
            }
            p
        })
        .collect()
}

#[cfg(test)]
mod tests {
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
        }
    }

    fn session() -> NewSession {
        NewSession {
            horse_id: "0193B3C4-5D6E-7F80-9A1B-2C3D4E5F6A7B".to_string(),
            date: "2026-12-16".to_string(),
            minutes: 30,
            outcome: 4,
            note: Some("  settled ".to_string()),
        }
    }

    fn day(y: i32, m: u8, d: u8) -> time::Date {
        time::Date::from_calendar_date(y, time::Month::try_from(m).expect("month"), d)
            .expect("date")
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
        assert!(rider(250.0).validate().is_ok());
        assert!(rider(0.001).validate().is_ok());
        for m in [0.0, -1.0, 250.01] {
            let e = rider(m).validate().expect_err("out of range");
            assert_eq!(fields(&e), ["mass_kg"], "{m}");
            assert!(
                e.problems[0].message.contains("250"),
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
            ..rider(45.0)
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
        for bad in [
            "2026-12-18",
            "2026-02-31",
            "2026-13-01",
            "2026-2-3",
            "16.12.2026",
            "2026-12-16T10:00",
            "today",
            "",
        ] {
            let e = on(bad).expect_err(bad);
            assert_eq!(fields(&e), ["date"], "{bad}");
        }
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
            e.problems[1].message.contains("1 to 600") && e.problems[1].message.contains("601")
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
        assert_eq!(r["mass_kg"]["exclusiveMinimum"], 0.0);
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
}
