//! `/riders/{id}`: a rider, their needs in words, the matches saved for them (each opening
//! as it was then), their sessions with how each went, and the form to record one; and
//! `/riders/{id}/delete`, the admin's confirmation before a rider is erased.

use std::collections::BTreeMap;

use askama::Template;
use axum::extract::State;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Redirect, Response};

use super::form::text;
use super::form::PageForm;
use super::riders::{
    find_rider, is_admin, mass_words, needs_words, rider_name, short_date, short_time,
};
use super::view::{self, item, num, Chrome, Field, Item, Kind};
use super::PageOf;
use super::{render, OnPage, PagePath, WebError, PAGE_LIMIT};
use crate::app::AppState;
use crate::domain::{dates, HorseId, RiderId, SavedMatchId};
use crate::http::ApiError;
use crate::problem::Problem;
use crate::requests::riders::{NewSession, MAX_OUTCOME};
use crate::service::riders::Rider;
use crate::service::riders::{self, outcome_words};

/// A saved match in the rider's list.
#[derive(Debug, Clone)]
pub struct SavedRow {
    pub id: SavedMatchId,
    pub saved: String,
    pub model_version: String,
    /// The best horse then, in words.
    pub best: String,
}

/// A session in the rider's list.
#[derive(Debug, Clone)]
pub struct SessionRow {
    pub date: String,
    /// The horse's page, while it exists.
    pub horse_id: Option<HorseId>,
    pub horse: String,
    pub minutes: i64,
    pub outcome: String,
    pub note: String,
}

#[derive(Template)]
#[template(path = "rider.html")]
pub struct RiderPage {
    pub chrome: Chrome,
    pub id: RiderId,
    pub name: String,
    pub details: Vec<Item>,
    pub needs: Vec<String>,
    pub saved: Vec<SavedRow>,
    pub sessions: Vec<SessionRow>,
    /// The form to record a session, and its problems.
    pub session_form: Vec<Field>,
    pub problems: Vec<String>,
    /// No horse to choose in the session form.
    pub no_horses: bool,
    pub admin: bool,
}

/// The outcome scale as the form offers it.
fn outcome_options() -> Vec<(String, String)> {
    let mut out = vec![(String::new(), "Choose how it went".to_string())];
    out.extend(
        (1..=MAX_OUTCOME)
            .rev()
            .map(|o| (o.to_string(), format!("{o}: {}", outcome_words(o)))),
    );
    out
}

fn session_fields(horses: Vec<(String, String)>) -> Vec<Field> {
    let mut horse_options = vec![(String::new(), "Choose the horse".to_string())];
    horse_options.extend(horses);
    vec![
        Field::new("horse_id", "Horse", Kind::Select(horse_options)).required(),
        Field::new("date", "Day of the session", Kind::Date)
            .required()
            .help("Pick the day, or type it as day.month.year (23.12.2026) or year-month-day (2026-12-23)."),
        Field::new("minutes", "Minutes ridden", Kind::Number)
            .required()
            .help(&format!(
                "A whole number from {}.",
                super::form::range_words(&crate::domain::plausible::SESSION_MINUTES)
                    .trim_start_matches("From ")
            )),
        Field::new("outcome", "How it went", Kind::Select(outcome_options())).required(),
        Field::new("note", "Note", Kind::Textarea)
            .help("In a few words, e.g. “settled after five minutes” or “too much movement”. At most 500 letters."),
    ]
}

/// The centre's horses by name, for the session form: (id, name).
async fn horse_choices(
    state: &AppState,
    chrome: &Chrome,
) -> Result<Vec<(String, String)>, WebError> {
    let page = crate::service::horses::list(
        &state.db,
        &crate::service::horses::HorseFilter {
            breed_key: None,
            q: None,
            after: None,
            limit: PAGE_LIMIT,
        },
    )
    .await
    .on_page(chrome)?;
    let mut horses: Vec<(String, String)> = page
        .items
        .into_iter()
        .map(|h| (h.id.to_string(), h.name))
        .collect();
    horses.sort_by_key(|(_, name)| name.to_lowercase());
    Ok(horses)
}

/// The rider page, the session form filled with `values` and showing `problems`.
async fn rider_page(
    state: &AppState,
    chrome: Chrome,
    admin: bool,
    r: &Rider,
    values: &BTreeMap<String, String>,
    problems: &[Problem],
) -> Result<RiderPage, WebError> {
    let saved = crate::service::riders::saved_matches(&state.db, &r.id, None, PAGE_LIMIT)
        .await
        .on_page(&chrome)?;
    let saved = saved
        .items
        .into_iter()
        .rev()
        .map(|m| {
            let best = riders::saved_answer(&m)
                .map(|a| match a.items.first() {
                    Some(b) => format!(
                        "{} passed the rules; best: {}",
                        match a.ranked_total {
                            1 => "One horse".to_string(),
                            n => format!("{n} horses"),
                        },
                        b.horse.name
                    ),
                    None => "No horse passed the rules".to_string(),
                })
                .unwrap_or_else(|_| {
                    "Made by an earlier version; download it to read it".to_string()
                });
            SavedRow {
                saved: short_time(&m.created_at),
                model_version: m.model_version,
                best,
                id: m.id,
            }
        })
        .collect();
    let sessions = crate::service::riders::sessions(&state.db, &r.id, None, PAGE_LIMIT)
        .await
        .on_page(&chrome)?;
    let mut sessions = sessions.items;
    // The latest day first (by day, then as recorded).
    sessions.sort_by(|a, b| b.date.cmp(&a.date).then(b.id.cmp(&a.id)));
    let sessions = sessions
        .into_iter()
        .map(|s| SessionRow {
            date: short_date(&s.date),
            horse: s.horse_name,
            horse_id: s.horse_id,
            minutes: s.minutes,
            outcome: format!("{}: {}", s.outcome, outcome_words(s.outcome)),
            note: s.note.unwrap_or_default(),
        })
        .collect();
    let horses = horse_choices(state, &chrome).await?;
    let no_horses = horses.is_empty();
    let mut form = session_fields(horses);
    form.extend(super::form::confirm_box(problems));
    let mut values = values.clone();
    values
        .entry("date".to_string())
        .or_insert_with(|| dates::iso(time::OffsetDateTime::now_utc().date()));
    view::fill(&mut form, &values);
    let problems = view::place_problems(form.iter_mut(), None, problems, |f| f.to_string());
    Ok(RiderPage {
        chrome,
        id: r.id,
        name: rider_name(r),
        details: vec![
            item("Mass", mass_words(r.mass_kg)),
            item(
                "Height",
                r.height_m
                    .map(|h| format!("{} m", num(Some(h), 2)))
                    .unwrap_or_else(|| "Not given".to_string()),
            ),
            item("Added", short_date(&r.created_at)),
        ],
        needs: needs_words(&r.needs),
        saved,
        sessions,
        session_form: form,
        problems,
        no_horses,
        admin,
    })
}

/// `GET /riders/{id}`.
pub async fn rider(
    State(state): State<AppState>,
    rider: PageOf<Rider>,
) -> Result<Response, WebError> {
    let admin = is_admin(&rider.principal);
    let none = BTreeMap::new();
    let page = rider_page(&state, rider.chrome, admin, &rider.record, &none, &[]).await?;
    Ok(render(&page))
}

/// A whole number typed into the session form: empty is none (the API's check then says
/// what is missing).
fn whole(values: &BTreeMap<String, String>, name: &str, problems: &mut Vec<Problem>) -> i64 {
    let v = values.get(name).map(|s| s.trim()).unwrap_or("");
    match v.parse::<i64>() {
        Ok(n) => n,
        Err(_) => {
            let message = if v.is_empty() {
                match name {
                    "outcome" => "choose how the session went".to_string(),
                    _ => "give the minutes ridden".to_string(),
                }
            } else {
                format!("“{v}” is not a whole number; type digits, e.g. 30")
            };
            problems.push(Problem {
                field: Some(name.to_string()),
                column: None,
                line: None,
                message,
            });
            0
        }
    }
}

/// `POST /riders/{id}/sessions`: record a session, then back to the rider's sessions; a
/// problem shows the page again with the form as it was typed (422).
pub async fn record_session(
    State(state): State<AppState>,
    PagePath(id): PagePath<RiderId>,
    PageForm {
        chrome,
        values,
        principal,
    }: PageForm,
) -> Result<Response, WebError> {
    let r = find_rider(&state, &id, &chrome).await?;
    let mut problems = Vec::new();
    let minutes = whole(&values, "minutes", &mut problems);
    let outcome = whole(&values, "outcome", &mut problems);
    let horse_id = values.get("horse_id").cloned().unwrap_or_default();
    if horse_id.trim().is_empty() {
        problems.push(Problem {
            field: Some("horse_id".into()),
            column: None,
            line: None,
            message: "choose the horse the rider rode".into(),
        });
    }
    let body = NewSession {
        horse_id,
        date: values.get("date").cloned().unwrap_or_default(),
        minutes,
        outcome,
        note: text(&values, "note"),
        confirm_unusual: super::form::confirmed(&values),
    };
    let result = if problems.is_empty() {
        riders::record_session(&state.db, &r.id, &body)
            .await
            .map(drop)
            .map_err(ApiError::from)
    } else {
        if let Err(e) = body.validate_now() {
            for p in e.problems {
                if !problems.iter().any(|q| q.field == p.field) {
                    problems.push(p);
                }
            }
        }
        Err(ApiError::invalid("the form has problems", problems))
    };
    match result {
        Ok(()) => Ok(Redirect::to(&format!("/riders/{}#sessions", r.id)).into_response()),
        Err(e) if e.status == StatusCode::UNPROCESSABLE_ENTITY => {
            let page =
                rider_page(&state, chrome, is_admin(&principal), &r, &values, &e.errors).await?;
            Ok((StatusCode::UNPROCESSABLE_ENTITY, render(&page)).into_response())
        }
        Err(e) => Err(WebError::api(e, &chrome)),
    }
}

#[derive(Template)]
#[template(path = "rider_delete.html")]
pub struct DeletePage {
    pub chrome: Chrome,
    pub id: RiderId,
    pub name: String,
    /// How many sessions and saved matches go with the rider, in words.
    pub sessions: String,
    pub saved: String,
}

/// `GET /riders/{id}/delete`: what deleting erases, and the button (admins only).
pub async fn confirm_delete(
    State(state): State<AppState>,
    PageOf {
        principal,
        chrome,
        record: r,
    }: PageOf<Rider>,
) -> Result<Response, WebError> {
    if !is_admin(&principal) {
        return Err(WebError::new(
            StatusCode::FORBIDDEN,
            "Only an admin may delete a rider. Ask an admin, or sign in with an admin's access key.",
            &chrome,
        ));
    }
    let sessions = crate::service::riders::sessions(&state.db, &r.id, None, PAGE_LIMIT)
        .await
        .on_page(&chrome)?;
    let saved = crate::service::riders::saved_matches(&state.db, &r.id, None, PAGE_LIMIT)
        .await
        .on_page(&chrome)?;
    let count = |n: usize, more: bool| {
        if more {
            format!("more than {n}")
        } else {
            n.to_string()
        }
    };
    Ok(render(&DeletePage {
        chrome,
        name: rider_name(&r),
        id: r.id,
        sessions: count(sessions.items.len(), sessions.next.is_some()),
        saved: count(saved.items.len(), saved.next.is_some()),
    }))
}

/// `POST /riders/{id}/delete` (admin, by the route's name): erase the rider with their
/// sessions and saved matches, then back to the riders.
pub async fn delete_rider(
    State(state): State<AppState>,
    PagePath(id): PagePath<RiderId>,
    PageForm { chrome, .. }: PageForm,
) -> Result<Response, WebError> {
    let r = find_rider(&state, &id, &chrome).await?;
    riders::delete(&state.db, &r.id).await.on_page(&chrome)?;
    Ok(Redirect::to("/riders").into_response())
}
