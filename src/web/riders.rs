//! `/riders`: the centre's riders, each with their pseudonym (or none), when they were
//! added, their mass and their therapy needs in words; and what the rider pages share:
//! finding a rider for a page, a rider's name, dates and needs in words.
//!
//! Riders are personal data: only editors and admins reach these pages
//! ([`crate::auth::rules`]); a viewer gets the refusal page.

use askama::Template;
use axum::extract::{Query, State};
use axum::response::Response;
use axum::Extension;

use super::view::{self, num, Chrome};
use super::PageChrome;
use super::{render, MaybePrincipal, OnPage, WebError, PAGE_LIMIT};
use crate::app::AppState;
use crate::auth::Role;
use crate::domain::RiderId;
use crate::model::matching::{Criterion, Target};
use crate::requests::matching::{Needs, TargetIn};
use crate::service::riders::{Rider, RiderFilter};
use crate::service::ServiceError;

/// What a page calls a rider: their pseudonym, or that they have none.
pub(super) fn rider_name(r: &Rider) -> String {
    r.name
        .clone()
        .unwrap_or_else(|| "Rider without a name".to_string())
}

const MONTHS: [&str; 12] = [
    "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
];

/// A stored date or time (`2026-12-16`, `2026-12-16T06:30:00.000Z`) as a short date:
/// "16 Dec 2026"; anything else as it is.
pub(super) fn short_date(at: &str) -> String {
    let parts: Vec<&str> = at.get(..10).unwrap_or(at).split('-').collect();
    match parts.as_slice() {
        [y, m, d] => match (m.parse::<usize>(), d.parse::<u32>()) {
            (Ok(m @ 1..=12), Ok(d)) => format!("{d} {} {y}", MONTHS[m - 1]),
            _ => at.to_string(),
        },
        _ => at.to_string(),
    }
}

/// A stored time as a short date with the time of day (UTC): "16 Dec 2026, 06:30".
pub(super) fn short_time(at: &str) -> String {
    match at.get(11..16) {
        Some(hm) => format!("{}, {hm}", short_date(at)),
        None => short_date(at),
    }
}

/// A rider's needs in words, one phrase each; none when there are none.
pub(super) fn needs_words(n: &Needs) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(i) = n.intensity {
        out.push(format!(
            "{} movement",
            view::sentence(i.word()).trim_end_matches('.')
        ));
    }
    let ranges: [(Criterion, &str, Option<TargetIn>); 5] = [
        (
            Criterion::PeakForceN,
            "Peak back force for this rider",
            n.peak_force_n,
        ),
        (Criterion::RangeN, "Force range for this rider", n.range_n),
        (
            Criterion::DynamicLoadFactor,
            "Dynamic load factor",
            n.dynamic_load_factor,
        ),
        (
            Criterion::StrideFrequencyHz,
            "Strides",
            n.stride_frequency_hz,
        ),
        (Criterion::HorseHeightM, "Horse height", n.horse_height_m),
    ];
    for (c, label, t) in ranges {
        if let Some(t) = t.filter(|t| t.min.is_some() || t.max.is_some()) {
            let target = c.target_words(&Target {
                min: t.min,
                max: t.max,
            });
            out.push(format!("{label} {target}"));
        }
    }
    if let Some(r) = n.max_load_ratio {
        out.push(format!(
            "The rider weighs at most {}",
            super::words::share_of_horse(r)
        ));
    }
    if let Some(b) = n.breeds.as_ref().filter(|b| !b.is_empty()) {
        out.push(format!("Only these breeds: {}", b.join(", ")));
    }
    if n.require_sound == Some(false) {
        out.push("Horses not known to be sound may be chosen too".to_string());
    }
    if let Some(s) = n.sources.as_ref().filter(|s| !s.is_empty()) {
        let words: Vec<String> = s
            .iter()
            .map(|s| view::source_words(*s).to_lowercase())
            .collect();
        out.push(format!(
            "Predictions only of these kinds: {}",
            words.join("; ")
        ));
    }
    if n.exclude_demo == Some(true) {
        out.push("Leave out the demo horses".to_string());
    }
    out
}

/// The needs in one line for a list: "No particular needs" when none.
pub(super) fn needs_line(n: &Needs) -> String {
    let words = needs_words(n);
    if words.is_empty() {
        "No particular needs".to_string()
    } else {
        words.join("; ")
    }
}

/// A rider's mass in words: "45 kg" (to a tenth when it has one).
pub(super) fn mass_words(kg: f64) -> String {
    let digits = if (kg * 10.0).round() % 10.0 == 0.0 {
        0
    } else {
        1
    };
    format!("{} kg", num(Some(kg), digits))
}

/// The rider at `id` for a page (a 404 page when there is none).
pub(super) async fn find_rider(
    state: &AppState,
    id: &RiderId,
    chrome: &Chrome,
) -> Result<Rider, WebError> {
    match crate::service::riders::find(&state.db, id).await {
        Ok(r) => Ok(r),
        Err(ServiceError::NotFound(_)) => Err(WebError::not_found("rider", chrome)),
        Err(e) => Err(WebError::api(e.into(), chrome)),
    }
}

/// Whether the caller is an admin (who may delete a rider).
pub(super) fn is_admin(principal: &MaybePrincipal) -> bool {
    principal
        .as_ref()
        .is_some_and(|Extension(p)| p.role >= Role::Admin)
}

/// One rider in the list.
#[derive(Debug, Clone)]
pub struct RiderRow {
    pub id: String,
    pub name: String,
    pub added: String,
    pub mass: String,
    pub needs: String,
}

#[derive(Template)]
#[template(path = "riders.html")]
pub struct RidersPage {
    pub chrome: Chrome,
    pub q: String,
    pub rows: Vec<RiderRow>,
    /// More riders than the page lists.
    pub more: bool,
}

/// `GET /riders`: the riders, oldest first, with a search by name.
pub async fn riders(
    State(state): State<AppState>,
    PageChrome { chrome, .. }: PageChrome,
    Query(q): Query<std::collections::BTreeMap<String, String>>,
) -> Result<Response, WebError> {
    let text = q.get("q").map(|s| s.trim().to_string()).unwrap_or_default();
    let filter = RiderFilter {
        q: (!text.is_empty()).then(|| text.clone()),
        after: None,
        limit: PAGE_LIMIT,
    };
    let page = crate::service::riders::list(&state.db, &filter)
        .await
        .on_page(&chrome)?;
    let rows = page
        .items
        .iter()
        .map(|r| RiderRow {
            id: r.id.to_string(),
            name: rider_name(r),
            added: short_date(&r.created_at),
            mass: mass_words(r.mass_kg),
            needs: needs_line(&r.needs),
        })
        .collect();
    Ok(render(&RidersPage {
        chrome,
        q: text,
        rows,
        more: page.next.is_some(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::bands::Intensity;

    #[test]
    fn dates_read_short_and_needs_read_as_words() {
        assert_eq!(short_date("2026-12-16T06:30:00.000Z"), "16 Dec 2026");
        assert_eq!(short_date("2026-01-05"), "5 Jan 2026");
        assert_eq!(short_time("2026-12-16T06:30:00.000Z"), "16 Dec 2026, 06:30");
        assert_eq!(short_date("soon"), "soon");
        assert_eq!(needs_line(&Needs::default()), "No particular needs");
        let n = Needs {
            intensity: Some(Intensity::Gentle),
            peak_force_n: Some(TargetIn {
                min: None,
                max: Some(600.0),
            }),
            max_load_ratio: Some(0.15),
            exclude_demo: Some(true),
            require_sound: Some(true),
            ..Needs::default()
        };
        assert_eq!(
            needs_words(&n),
            [
                "Gentle movement",
                "Peak back force for this rider at most 600 N",
                "The rider weighs at most 15 % of the horse's mass",
                "Leave out the demo horses",
            ]
        );
        assert_eq!(
            (mass_words(45.0), mass_words(45.3)),
            ("45 kg".to_string(), "45.3 kg".to_string())
        );
    }
}
