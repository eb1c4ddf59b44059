//! `/horses`: the list of horses with its filters (breed, height, prediction source,
//! soundness) and each horse's movement among the herd.

use std::collections::{BTreeMap, HashMap};

use axum::extract::{Query, State};
use axum::response::Response;

use super::view::{self, num, Chrome, Field, HorseRow, Kind};
use super::PageChrome;
use super::{render, OnPage, WebError, PAGE_LIMIT};
use crate::app::AppState;
use crate::model::matching::{Candidates, HorseCandidate};
use crate::model::prediction::Soundness;
use crate::model::reference::breed_key;
use crate::service::horses::{Horse, HorseFilter};

/// The filters of the horses list, from its query.
fn horse_filters(q: &BTreeMap<String, String>, breeds: Vec<(String, String)>) -> Vec<Field> {
    let get = |k: &str| q.get(k).cloned().unwrap_or_default();
    let mut breed_options = vec![(String::new(), "Any breed".to_string())];
    breed_options.extend(breeds);
    vec![
        Field::new("q", "Name or notes contain", Kind::Text).value(get("q")),
        Field::new("breed", "Breed", Kind::Select(breed_options)).value(get("breed")),
        Field::new("height_min", "Height at least (m)", Kind::Number).value(get("height_min")),
        Field::new("height_max", "Height at most (m)", Kind::Number).value(get("height_max")),
        Field::new(
            "source",
            "Where the prediction comes from",
            Kind::Select(vec![
                (String::new(), "Any".into()),
                ("fitted".into(), "Measured and fitted on this horse".into()),
                ("breed_mass".into(), "From its breed and body mass".into()),
                (
                    "breed_template".into(),
                    "Breed template, no trial of its own".into(),
                ),
                ("none".into(), "No prediction yet".into()),
            ]),
        )
        .value(get("source")),
        Field::new(
            "soundness",
            "Soundness",
            Kind::Select(vec![
                (String::new(), "Any".into()),
                ("sound".into(), "Sound (symmetry within 5 %)".into()),
                ("unsound".into(), "Possibly unsound".into()),
                ("unknown".into(), "Not known (needs both sides)".into()),
            ]),
        )
        .value(get("soundness")),
    ]
}

/// A number filter: empty is no filter; text that is not a number is an error beside it.
fn number_filter(f: &mut Field) -> Option<f64> {
    let v = f.value.trim();
    if v.is_empty() {
        return None;
    }
    match v.parse::<f64>() {
        Ok(x) if x.is_finite() => Some(x),
        _ => {
            f.error = Some(format!("“{v}” is not a number: give metres, e.g. 1.55."));
            None
        }
    }
}

/// How many horses one page of the list shows; "Next page" leads on from the last.
pub const HORSES_PER_PAGE: usize = 200;

/// A query string of `q`'s filters (without the cursor), for the next page's link.
fn filter_query(q: &BTreeMap<String, String>) -> String {
    let mut parts = Vec::new();
    for k in [
        "q",
        "breed",
        "height_min",
        "height_max",
        "source",
        "soundness",
    ] {
        if let Some(v) = q.get(k).filter(|v| !v.trim().is_empty()) {
            parts.push(format!("{k}={}", urlencoding(v)));
        }
    }
    parts.join("&")
}

/// Percent-encode a query value (letters, digits and `-._~` stay).
fn urlencoding(v: &str) -> String {
    let mut out = String::new();
    for b in v.bytes() {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'.' | b'_' | b'~' => {
                out.push(b as char)
            }
            _ => out.push_str(&format!("%{b:02X}")),
        }
    }
    out
}

/// `/horses`: the list with its filters, [`HORSES_PER_PAGE`] horses a page (`after=` the
/// last horse of the page before).
pub async fn horses(
    State(state): State<AppState>,
    PageChrome { chrome, .. }: PageChrome,
    Query(q): Query<BTreeMap<String, String>>,
) -> Result<Response, WebError> {
    let after = page_after(&q, &chrome)?;
    let mut filter = HorseFilter {
        breed_key: None,
        q: q.get("q").filter(|s| !s.trim().is_empty()).cloned(),
        after,
        limit: PAGE_LIMIT,
    };
    let total = crate::service::horses::count(&state.db)
        .await
        .on_page(&chrome)?;
    // The compact candidates matching holds in memory (numbers and symmetry), not every
    // full prediction: the page shows only those.
    let candidates = state.candidates.get(&state.db).await.on_page(&chrome)?;
    let predictions: HashMap<&str, &HorseCandidate> = candidates
        .as_slice()
        .iter()
        .map(|c| (c.horse_id.as_str(), c))
        .collect();
    let candidate_of = |h: &Horse| predictions.get(h.id.to_string().as_str()).copied();
    let mut filters = horse_filters(&q, candidate_breeds(candidates.as_slice()));
    let narrowing = Narrowing {
        height_min: number_filter(&mut filters[2]),
        height_max: number_filter(&mut filters[3]),
        breed: q
            .get("breed")
            .map(|b| breed_key(b))
            .filter(|b| !b.is_empty()),
        source: q.get("source").cloned().unwrap_or_default(),
        soundness: q.get("soundness").cloned().unwrap_or_default(),
    };
    let filtered = filter.q.is_some() || narrowing.any();
    let (kept, next) = kept_horses(
        &state,
        &mut filter,
        |h| narrowing.keeps(h, candidate_of(h)),
        &chrome,
    )
    .await?;

    let rows = kept
        .iter()
        .map(|h| horse_row(h, candidate_of(h), &candidates))
        .collect();
    let query = filter_query(&q);
    Ok(render(&view::HorsesPage {
        chrome,
        filters,
        rows,
        total: usize::try_from(total).unwrap_or(0),
        filtered,
        later_page: after.is_some(),
        next: next.map_or_else(String::new, |id| list_link(&query, Some(&id))),
        first_page: list_link(&query, None),
        csv: csv_link(narrowing.breed.as_deref(), filter.q.as_deref()),
        herd: candidates.herd(false).horses(),
        intensity_note: super::words::intensity_note(),
    }))
}

/// The cursor of `after=`, if given; the page that says a page does not exist if it is no id.
fn page_after(
    q: &BTreeMap<String, String>,
    chrome: &Chrome,
) -> Result<Option<uuid::Uuid>, WebError> {
    match q.get("after").map(|a| a.trim()).filter(|a| !a.is_empty()) {
        None => Ok(None),
        Some(a) => Ok(Some(uuid::Uuid::parse_str(a).map_err(|_| {
            WebError::new(
                axum::http::StatusCode::UNPROCESSABLE_ENTITY,
                "This page of the list does not exist: go back to the first page of the horses.",
                chrome,
            )
        })?)),
    }
}

/// `(breed key, breed)` of every breed among the candidates, in key order.
fn candidate_breeds(candidates: &[HorseCandidate]) -> Vec<(String, String)> {
    let mut breeds: BTreeMap<String, String> = BTreeMap::new();
    for c in candidates {
        breeds
            .entry(c.breed_key.clone())
            .or_insert_with(|| c.breed.clone());
    }
    breeds.into_iter().collect()
}

/// What the list is narrowed to beyond the name's search.
struct Narrowing {
    breed: Option<String>,
    height_min: Option<f64>,
    height_max: Option<f64>,
    /// A prediction source's key, `none`, or empty for any.
    source: String,
    /// `sound`, `unsound`, `unknown`, or anything else for any.
    soundness: String,
}

impl Narrowing {
    /// Whether any of these filters is given.
    fn any(&self) -> bool {
        self.breed.is_some()
            || self.height_min.is_some()
            || self.height_max.is_some()
            || !self.source.is_empty()
            || !self.soundness.is_empty()
    }

    /// Whether horse `h`, with its candidate `c`, passes every filter.
    fn keeps(&self, h: &Horse, c: Option<&HorseCandidate>) -> bool {
        let sound = Soundness::of(c.and_then(|c| c.symmetry.as_ref()));
        let src = c
            .and_then(|c| c.prediction.as_ref())
            .map(|p| p.source.key());
        self.breed.as_ref().is_none_or(|b| &h.breed_key == b)
            && self
                .height_min
                .is_none_or(|m| h.height_m.is_some_and(|x| x >= m))
            && self
                .height_max
                .is_none_or(|m| h.height_m.is_some_and(|x| x <= m))
            && match self.source.as_str() {
                "" => true,
                "none" => src.is_none(),
                s => src == Some(s),
            }
            && match self.soundness.as_str() {
                "sound" => sound == Soundness::Sound,
                "unsound" => sound == Soundness::PossiblyUnsound,
                "unknown" => sound == Soundness::Unknown,
                _ => true,
            }
    }
}

/// Up to [`HORSES_PER_PAGE`] horses that `keep` keeps, read a page at a time from the
/// filter's cursor on, and the id of the last one when more are to come.
async fn kept_horses(
    state: &AppState,
    filter: &mut HorseFilter,
    keep: impl Fn(&Horse) -> bool,
    chrome: &Chrome,
) -> Result<(Vec<Horse>, Option<String>), WebError> {
    let mut kept: Vec<Horse> = Vec::new();
    loop {
        let page = crate::service::horses::list(&state.db, filter)
            .await
            .on_page(chrome)?;
        for h in page.items {
            if kept.len() == HORSES_PER_PAGE {
                // The id of the last horse shown when the page filled up with more to come.
                let last = kept.last().expect("a full page has a last row");
                let next = last.id.to_string();
                return Ok((kept, Some(next)));
            }
            if keep(&h) {
                kept.push(h);
            }
        }
        match page.next.as_deref().map(uuid::Uuid::parse_str) {
            Some(Ok(cursor)) => filter.after = Some(cursor),
            _ => return Ok((kept, None)),
        }
    }
}

/// One horse's row: its figures, prediction, symmetry, trials and place in the herd.
fn horse_row(h: &Horse, c: Option<&HorseCandidate>, candidates: &Candidates) -> HorseRow {
    let p = c.and_then(|c| c.prediction.as_ref());
    let sym = c.and_then(|c| c.symmetry.as_ref());
    let si = sym.and_then(|s| s.si_max_pct);
    let sound = Soundness::of(sym);
    let bands = c.and_then(|c| candidates.bands_of(c));
    let t = &h.trials;
    let mut trials = format!("{} done", t.done);
    for (n, w) in [(t.queued + t.running, "in progress"), (t.failed, "failed")] {
        if n > 0 {
            trials.push_str(&format!(", {n} {w}"));
        }
    }
    HorseRow {
        name: h.name.clone(),
        breed: h.breed.clone(),
        mass: num(Some(h.mass_kg), 0),
        height: num(h.height_m, 2),
        source: p
            .map(|p| view::source_words(p.source).to_string())
            .unwrap_or_else(|| "None yet".to_string()),
        peak: num(p.map(|p| p.peak_force_n), 0),
        dlf: num(p.map(|p| p.dynamic_load_factor), 2),
        symmetry: si
            .map(|s| format!("{s:.1} %"))
            .unwrap_or_else(|| "–".into()),
        soundness: sound.in_words().to_string(),
        trials,
        demo: h.demo,
        intensity: bands.map_or("–".into(), |b| super::words::intensity(b, None)),
        position: c
            .and_then(|c| candidates.position_of(c))
            .map_or_else(String::new, |p| super::words::herd_position(p) + "."),
        id: h.id.to_string(),
    }
}

/// The CSV download's address, with the breed and name filters it can apply.
fn csv_link(breed: Option<&str>, q: Option<&str>) -> String {
    let csv = "/api/v1/horses.csv".to_string();
    let csv_query: Vec<String> = [("breed", breed), ("q", q)]
        .into_iter()
        .filter_map(|(k, v)| v.map(|v| format!("{k}={}", urlencoding(v))))
        .collect();
    if csv_query.is_empty() {
        csv
    } else {
        format!("{csv}?{}", csv_query.join("&"))
    }
}

/// The list's address with `query`'s filters, from the horse `after` when given.
fn list_link(query: &str, after: Option<&str>) -> String {
    match (query.is_empty(), after) {
        (true, None) => "/horses".into(),
        (false, None) => format!("/horses?{query}"),
        (true, Some(id)) => format!("/horses?after={id}"),
        (false, Some(id)) => format!("/horses?{query}&after={id}"),
    }
}
