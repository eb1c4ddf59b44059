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
use crate::domain::{dates, plausible};
use serde::{Deserialize, Serialize};

use super::matching::{criteria, MatchRequest, Needs, Rider, MAX_RIDER_MASS_KG};
use super::{present, problem};
use crate::problem::{InvalidInput, Problem};

/// Longest rider name (a pseudonym or initials), characters after trimming.
pub const MAX_NAME_CHARS: usize = 60;
/// Longest session note, characters after trimming.
pub const MAX_NOTE_CHARS: usize = 500;
/// Longest session, minutes (ten hours: a typing mistake beyond;
/// [`plausible::SESSION_MINUTES`]).
pub const MAX_SESSION_MINUTES: i64 = plausible::SESSION_MINUTES.hard.1 as i64;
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
    /// Body mass, kg, 8 to 250; usually 12 to 150 (docs/plausible-input.md).
    #[schema(minimum = 8.0, maximum = 250.0, example = 45.0)]
    pub mass_kg: f64,
    /// Height, m, 0.6 to 2.5; usually 0.85 to 2.05.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0.6, maximum = 2.5, example = 1.42)]
    pub height_m: Option<f64>,
    /// The therapy needs: the same object as in `POST /matches`; none when left out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub needs: Option<Needs>,
    /// A number outside its usual range (but inside its bounds) is refused unless this is
    /// true (docs/plausible-input.md). Not stored.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub confirm_unusual: bool,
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
    #[schema(value_type = f64, minimum = 8.0, maximum = 250.0)]
    pub mass_kg: Option<Option<f64>>,
    #[serde(deserialize_with = "present", skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<f64>, minimum = 0.6, maximum = 2.5)]
    pub height_m: Option<Option<f64>>,
    #[serde(deserialize_with = "present", skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Needs>)]
    pub needs: Option<Option<Needs>>,
    /// A number outside its usual range (but inside its bounds) is refused unless this is
    /// true (docs/plausible-input.md). Not stored.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub confirm_unusual: bool,
}

/// `POST /riders/{id}/sessions` body: which horse the rider rode, when, for how long and
/// how it went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NewSession {
    #[schema(format = Uuid)]
    pub horse_id: String,
    /// The day of the session, `YYYY-MM-DD` (2026-12-16) or day first `DD.MM.YYYY`
    /// (16.12.2026, also 5.1.2026): a real calendar date, at most one day after today (UTC).
    /// Stored and answered as `YYYY-MM-DD`.
    #[schema(format = Date, example = "2026-12-16")]
    pub date: String,
    /// Length of the session, minutes, 1 to 600; usually 5 to 90 (docs/plausible-input.md).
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
    /// A number outside its usual range (but inside its bounds) is refused unless this is
    /// true (docs/plausible-input.md). Not stored.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub confirm_unusual: bool,
}

impl SessionFields {
    /// The date as stored, `YYYY-MM-DD`.
    pub fn date_text(&self) -> String {
        dates::iso(self.date)
    }
}

impl NewRider {
    /// The rider to store, or every problem with this body.
    pub fn validate(&self) -> Result<RiderFields, InvalidInput> {
        let mut problems = Vec::new();
        let name = optional_text("name", self.name.as_deref(), &NAME, &mut problems);
        let needs = self.needs.clone().unwrap_or_default();
        problems.extend(match_problems(Some(self.mass_kg), self.height_m, &needs));
        if !self.confirm_unusual {
            problems.extend(unusual(Some(self.mass_kg), self.height_m));
        }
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
                    format!("a rider's mass cannot be cleared: give it in kg, {}, or leave the field out", plausible::RIDER_MASS_KG.hard_words()),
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
        if !self.confirm_unusual {
            problems.extend(unusual(mass_kg, self.height_m.flatten()));
        }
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
        let minutes =
            match plausible::SESSION_MINUTES.check(self.minutes as f64, self.confirm_unusual) {
                Some(p) => {
                    problems.push(p);
                    None
                }
                None => Some(self.minutes),
            };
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

fn finish(problems: Vec<Problem>) -> Result<(), InvalidInput> {
    if problems.is_empty() {
        Ok(())
    } else {
        Err(InvalidInput { problems })
    }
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

/// The session's day, `YYYY-MM-DD` or `DD.MM.YYYY` ([`dates::parse_day`]), in the
/// calendar, not after `today` + 1.
fn session_date(text: &str, today: time::Date, problems: &mut Vec<Problem>) -> Option<time::Date> {
    if text.trim().is_empty() {
        // A browser's date picker sends nothing when it could not read what was typed.
        problems.push(problem(
            "date",
            "is empty: give the day of the session, picked from the calendar or typed as 23.12.2026 or 2026-12-23",
        ));
        return None;
    }
    let date = match dates::parse_day(text) {
        Ok(date) => date,
        Err(e) => {
            problems.push(problem("date", format!("{e} (the day of the session)")));
            return None;
        }
    };
    let latest = today.next_day().unwrap_or(today);
    if date > latest {
        problems.push(problem(
            "date",
            format!(
                "{} is in the future: a session can be recorded for at most one day after today ({}); record it once it took place",
                dates::iso(date),
                dates::iso(latest)
            ),
        ));
        return None;
    }
    Some(date)
}

/// The rider's numbers that lie inside their hard ranges but outside the usual ones
/// (docs/plausible-input.md): a record asks for confirmation, a match does not.
fn unusual(mass_kg: Option<f64>, height_m: Option<f64>) -> Vec<Problem> {
    let mass = mass_kg.and_then(|m| plausible::RIDER_MASS_KG.unusual(m));
    let height = height_m.and_then(|h| plausible::RIDER_HEIGHT_M.unusual(h));
    mass.into_iter().chain(height).collect()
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
mod tests;
