//! The pages that only show things (GET): horses, a horse, a trial, a job's progress and
//! the breed models. Each reads through the same `db` functions or API handlers as the
//! JSON API.

use std::collections::{BTreeMap, HashMap};

use axum::extract::{Path, Query, State};
use axum::response::Response;
use axum::Extension;

use super::view::{self, item, num, Chrome, Field, HorseRow, Kind, TrialRow};
use super::{render, WebError};
use crate::app::AppState;
use crate::auth::Principal;
use crate::db;
use crate::db::horses::HorseFilter;
use crate::model::prediction::SOUND_SI_PCT;
use crate::model::reference::breed_key;

type MaybePrincipal = Option<Extension<Principal>>;

/// The most horses and trials a page lists (the API's largest page).
pub const PAGE_LIMIT: u32 = 500;

/// The most horses a breed shows the plots of on the breeds page.
pub const BREED_PLOTS: usize = 4;

/// A path id that is not a UUID is a 404 page, like one that names nothing.
pub(crate) fn page_id(id: &str, what: &str, chrome: &Chrome) -> Result<String, WebError> {
    uuid::Uuid::parse_str(id)
        .map(|u| u.to_string())
        .map_err(|_| WebError::not_found(what, chrome))
}

pub(crate) fn db_error(e: sqlx::Error, chrome: &Chrome) -> WebError {
    WebError::api(e.into(), chrome)
}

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
                ("breed_template".into(), "Breed template, no trial of its own".into()),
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

/// `/horses`: the list with its filters.
pub async fn horses(
    State(state): State<AppState>,
    principal: MaybePrincipal,
    Query(q): Query<BTreeMap<String, String>>,
) -> Result<Response, WebError> {
    let chrome = Chrome::new(&principal, "horses");
    let page = db::horses::list(
        &state.db,
        &HorseFilter {
            breed_key: None,
            q: q.get("q").filter(|s| !s.trim().is_empty()).cloned(),
            after: None,
            limit: PAGE_LIMIT,
        },
    )
    .await
    .map_err(|e| db_error(e, &chrome))?;
    // The compact candidates matching holds in memory (numbers and symmetry), not every
    // full prediction: the page shows only those.
    let candidates = state
        .candidates
        .get(&state.db)
        .await
        .map_err(|e| db_error(e, &chrome))?;
    let predictions: HashMap<&str, &crate::model::matching::HorseCandidate> = candidates
        .as_slice()
        .iter()
        .map(|c| (c.horse_id.as_str(), c))
        .collect();
    let mut breeds: BTreeMap<String, String> = BTreeMap::new();
    for h in &page.items {
        breeds
            .entry(h.breed_key.clone())
            .or_insert_with(|| h.breed.clone());
    }
    let mut filters = horse_filters(&q, breeds.into_iter().collect());
    let height_min = number_filter(&mut filters[2]);
    let height_max = number_filter(&mut filters[3]);
    let breed = q
        .get("breed")
        .map(|b| breed_key(b))
        .filter(|b| !b.is_empty());
    let source = q.get("source").cloned().unwrap_or_default();
    let soundness = q.get("soundness").cloned().unwrap_or_default();
    let total = page.items.len();
    let mut rows = Vec::new();
    for h in page.items {
        let c = predictions.get(h.id.as_str());
        let p = c.and_then(|c| c.prediction.as_ref());
        let si = c
            .and_then(|c| c.symmetry.as_ref())
            .and_then(|s| s.si_max_pct);
        let unsound = c
            .and_then(|c| c.symmetry.as_ref())
            .map(|s| s.possibly_unsound);
        let src = p.map(|p| view::source_key(p.source));
        let keep = breed.as_ref().is_none_or(|b| &h.breed_key == b)
            && height_min.is_none_or(|m| h.height_m.is_some_and(|x| x >= m))
            && height_max.is_none_or(|m| h.height_m.is_some_and(|x| x <= m))
            && match source.as_str() {
                "" => true,
                "none" => src.is_none(),
                s => src == Some(s),
            }
            && match soundness.as_str() {
                "sound" => unsound == Some(false) && si.is_some(),
                "unsound" => unsound == Some(true),
                "unknown" => si.is_none(),
                _ => true,
            };
        if !keep {
            continue;
        }
        let bands = c.and_then(|c| candidates.bands_of(c));
        let t = &h.trials;
        let mut trials = format!("{} done", t.done);
        for (n, w) in [(t.queued + t.running, "in progress"), (t.failed, "failed")] {
            if n > 0 {
                trials.push_str(&format!(", {n} {w}"));
            }
        }
        rows.push(HorseRow {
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
            soundness: match unsound {
                _ if si.is_none() => "Not known".to_string(),
                Some(true) => "Possibly unsound".to_string(),
                _ => "Sound".to_string(),
            },
            trials,
            demo: h.demo,
            dlf_band: bands.map_or("–".into(), |b| b.dynamic_load_factor.word().to_string()),
            range_band: bands.map_or("–".into(), |b| b.range.word().to_string()),
            id: h.id,
        });
    }
    let filtered = rows.len() != total;
    Ok(render(&view::HorsesPage {
        chrome,
        filters,
        rows,
        total,
        filtered,
        more: page.next.is_some(),
        herd: candidates.herd(false).map_or(0, |h| h.horses),
    }))
}

/// When a trial was uploaded, to the minute (UTC): `2026-05-14 10:30`.
fn uploaded_at(created_at: &str) -> String {
    created_at
        .get(..16)
        .unwrap_or(created_at)
        .replace('T', " ")
}

/// A trial's name for people: its file's name, else when it was uploaded (never its id).
fn trial_name(file_name: Option<&str>, created_at: &str) -> String {
    match file_name {
        Some(f) if !f.trim().is_empty() => f.to_string(),
        _ => format!("Trial of {}", uploaded_at(created_at)),
    }
}

/// The side a trial saw, in words.
fn side_words(side: &str) -> String {
    match side {
        "left" => "Left".to_string(),
        "right" => "Right".to_string(),
        other => view::sentence(other).trim_end_matches('.').to_string(),
    }
}

/// A back-model coefficient (`ks1`, …, docs/model.md#back-model) in words, its thesis symbol after:
/// "Shoulder pattern spring (ks1)"; `per` goes after the kind ("spring per kg").
fn coefficient_words(symbol: &str, per: &str) -> String {
    let kind = if symbol.starts_with('k') { "spring" } else { "damper" };
    let place = if symbol.get(1..2) == Some("s") { "Shoulder" } else { "Hip" };
    let part = if symbol.ends_with('1') { "pattern" } else { "offset" };
    format!("{place} {part} {kind}{per} ({symbol})")
}

/// What a prediction assumes, in plain sentences for the horse page, from its source and
/// the notes the model adds. The model's own notes (in the API's answer) name trials by id
/// and use the model's symbols, so the page says the same in words instead.
fn assumption_words(p: &crate::model::prediction::Prediction, mass_kg: f64) -> Vec<String> {
    use crate::model::prediction::{BreedModelSource, PredictionSource::*};
    let mass = num(Some(mass_kg), 0);
    let trials = match p.from_trials.len() {
        1 => "its one trial with joint forces".to_string(),
        n => format!("its {n} trials with joint forces"),
    };
    let mut out = vec![match p.source {
        Fitted => format!(
            "Its back model was fitted to the force measured under the load in its own trials, and applied to {trials}."
        ),
        BreedMass => format!(
            "It has no usable trial with sensors under the load, so its back model is its breed's, with the springs scaled to its body mass ({mass} kg), applied to {trials}."
        ),
        BreedTemplate => {
            let of = match p.breed_model.as_ref().map(|b| b.source) {
                Some(BreedModelSource::Breed) => "its breed",
                _ => "all the horses here (none of its breed has a trial with joint forces)",
            };
            format!(
                "It has no trial of its own with joint forces yet, so the prediction is the typical horse of {of}, scaled to its body mass ({mass} kg). Its confidence is lower: upload a trial of it to improve it."
            )
        }
    }];
    let said = |needle: &str| p.assumptions.iter().any(|a| a.contains(needle));
    if said("weight anchor") {
        out.push("The force averages the load's weight over a stride, as a load that moves with the back must (the thesis's model left that average free).".into());
    }
    if said("without joint forces") && said("skipped") {
        out.push("Trials without markers (the approximate model) were left out: they give no forces at the shoulder and hip.".into());
    }
    if said("were not used as the horse's coefficients") {
        out.push("Fits that matched the measured force poorly were not used for its back model.".into());
    }
    if said("another model version") {
        out.push("Some of the trials were processed by an older version of the model: reprocess them.".into());
    }
    out.push("The model's result is read as the force under the load on the back, in newtons, as the thesis does.".into());
    out
}

/// The shaded band of a prediction's plot in plain sentences: what it spans, over what,
/// and what it leaves out.
fn uncertainty_words(u: &crate::model::prediction::Uncertainty) -> String {
    use crate::model::prediction::UncertaintyBasis::*;
    let over = match (&u.basis, u.n) {
        (HorseTrials, 1) => "the horse's one trial".to_string(),
        (HorseTrials, n) => format!("the horse's {n} trials"),
        (BreedHorses, 1) => "the one horse of its breed template".to_string(),
        (BreedHorses, n) => format!("the {n} horses of its breed template"),
    };
    if u.band.is_some() {
        format!(
            "The shaded band is one standard deviation either side of the line, over {over}. It does not include the uncertainty of the back model itself."
        )
    } else {
        format!(
            "There is no shaded band: the prediction rests on {over}, and a spread needs at least two."
        )
    }
}

fn trial_row(row: db::trials::TrialListItem) -> TrialRow {
    let t = row.trial;
    TrialRow {
        name: trial_name(t.file_name.as_deref(), &t.created_at),
        created: uploaded_at(&t.created_at),
        side: side_words(&t.side),
        status_words: view::status_words(&t.status).to_string(),
        active: t.status == "queued" || t.status == "running",
        status: t.status,
        job_id: t.job_id.unwrap_or_default(),
        error: t.error.unwrap_or_default(),
        peak: num(row.back_force_peak_n, 0),
        dlf: num(row.dynamic_load_factor, 2),
        fit_r: num(row.fit_r, 3),
        id: t.id,
    }
}

/// `/horses/{id}`: details, trials with live status, prediction plot and metrics,
/// symmetry, breed model.
pub async fn horse(
    State(state): State<AppState>,
    principal: MaybePrincipal,
    Path(id): Path<String>,
) -> Result<Response, WebError> {
    let chrome = Chrome::new(&principal, "horses");
    let id = page_id(&id, "horse", &chrome)?;
    let h = db::horses::find(&state.db, &id)
        .await
        .map_err(|e| db_error(e, &chrome))?
        .ok_or_else(|| WebError::not_found("horse", &chrome))?;
    let stored = db::predictions::find(&state.db, &id)
        .await
        .map_err(|e| db_error(e, &chrome))?;
    let trials: Vec<TrialRow> = db::trials::list_for_horse(&state.db, &id, None, None, PAGE_LIMIT)
        .await
        .map_err(|e| db_error(e, &chrome))?
        .items
        .into_iter()
        .map(trial_row)
        .collect();
    let mut details = vec![
        item("Breed", h.breed.clone()),
        item("Mass", format!("{} kg", num(Some(h.mass_kg), 0))),
        item(
            "Height at the withers",
            h.height_m
                .map(|x| format!("{x:.2} m"))
                .unwrap_or_else(|| "not given".into()),
        ),
        item(
            "Age",
            h.age_years
                .map(|x| format!("{} years", num(Some(x), 0)))
                .unwrap_or_else(|| "not given".into()),
        ),
        item("Sex", h.sex.clone().unwrap_or_else(|| "not given".into())),
    ];
    if h.demo {
        details.push(item(
            "Demo",
            "yes: synthetic trials made from the thesis's figures",
        ));
    }
    let mut page = view::HorsePage {
        chrome,
        id: h.id.clone(),
        name: h.name.clone(),
        details,
        notes: h.notes.clone().unwrap_or_default(),
        any_active: trials.iter().any(|t| t.active),
        trials,
        prediction: Vec::new(),
        no_prediction: String::new(),
        plot_alt: String::new(),
        uncertainty_note: String::new(),
        assumptions: Vec::new(),
        symmetry: Vec::new(),
        symmetry_note: String::new(),
        breed_model: Vec::new(),
        breed_model_key: String::new(),
    };
    match &stored {
        None => {
            page.no_prediction = format!(
                "Nothing can be predicted for {} yet: a processed trial with joint forces (one with markers) is needed, for this horse, its breed or any horse. {} of its trials are waiting or processing.",
                h.name,
                h.trials.queued + h.trials.running
            );
        }
        Some(s) => {
            let p = &s.prediction;
            let m = &p.metrics;
            let sd = &p.uncertainty.sd;
            let pm = |v: f64, sd: Option<f64>, d: usize, unit: &str| match sd {
                Some(sd) if sd.is_finite() => {
                    format!("{} ± {} {unit}", num(Some(v), d), num(Some(sd), d))
                }
                _ => format!("{} {unit}", num(Some(v), d)),
            };
            page.prediction = vec![
                item("Where it comes from", view::source_words(p.source))
                    .help(view::source_anchor(p.source)),
                item(
                    "Load on the back",
                    format!("{} kg", num(Some(p.load_kg), 1)),
                ),
                item("Peak back force", pm(m.peak_n, sd.peak_n, 0, "N")).help("peak"),
                item("Lowest back force", pm(m.min_n, sd.min_n, 0, "N")),
                item("Mean back force", pm(m.mean_n, sd.mean_n, 0, "N")).help("weight-anchor"),
                item("Range (peak to trough)", pm(m.range_n, sd.range_n, 0, "N")).help("range"),
                item(
                    "Dynamic load factor (peak ÷ load's weight)",
                    match m.dynamic_load_factor {
                        Some(d) => pm(d, sd.dynamic_load_factor, 2, ""),
                        None => "–".into(),
                    },
                )
                .help("dlf"),
                item(
                    "Stride time",
                    format!("{} s", num(Some(m.stride_time_s), 2)),
                )
                .help("stride"),
                item(
                    "Strides per second",
                    pm(m.stride_frequency_hz, sd.stride_frequency_hz, 2, "Hz"),
                ),
                item("Peaks per stride", m.peaks.to_string()),
            ];
            let (_, trust) = crate::model::matching::Confidence::of(
                p.source,
                crate::model::matching::own_trials(p),
            );
            page.prediction.insert(1, item("How far to trust it", view::sentence(&trust)).help("sources"));
            let herd = state
                .candidates
                .get(&state.db)
                .await
                .map_err(|e| db_error(e, &page.chrome))?;
            if let (Some(herd), Some(d)) = (herd.herd(false), m.dynamic_load_factor) {
                if let Some(b) = herd.of_horse(d, m.range_n, p.load_kg) {
                    page.prediction.push(
                        item(
                            &format!("Movement among these {} horses", herd.horses),
                            format!(
                                "{} by dynamic load factor, {} by range",
                                view::sentence(b.dynamic_load_factor.word()).trim_end_matches('.'),
                                b.range.word()
                            ),
                        )
                        .help("bands"),
                    );
                }
            }
            page.plot_alt = format!(
                "Predicted back force of {} over one stride: peak {} N, lowest {} N.",
                h.name,
                num(Some(m.peak_n), 0),
                num(Some(m.min_n), 0)
            );
            page.uncertainty_note = uncertainty_words(&p.uncertainty);
            page.assumptions = assumption_words(p, h.mass_kg);
            match &s.symmetry {
                Some(sym) => {
                    let pct = |v: Option<f64>| {
                        v.map(|x| format!("{x:.1} %")).unwrap_or_else(|| "–".into())
                    };
                    page.symmetry = vec![
                        item("Fore symmetry index", pct(sym.si_fore_pct)).help("si"),
                        item("Hind symmetry index", pct(sym.si_hind_pct)).help("si"),
                        item(
                            "Fore peak vertical ground reaction force, left / right",
                            format!(
                                "{} / {} N",
                                num(Some(sym.left_fore_peak_n), 0),
                                num(Some(sym.right_fore_peak_n), 0)
                            ),
                        )
                        .help("grf"),
                        item(
                            "Hind peak vertical ground reaction force, left / right",
                            format!(
                                "{} / {} N",
                                num(Some(sym.left_hind_peak_n), 0),
                                num(Some(sym.right_hind_peak_n), 0)
                            ),
                        )
                        .help("grf"),
                        item(
                            "Trials, left / right",
                            format!("{} / {}", sym.left_trials, sym.right_trials),
                        ),
                        item(
                            "Soundness",
                            if sym.si_max_pct.is_none() {
                                "not known".to_string()
                            } else if sym.possibly_unsound {
                                format!("possibly unsound (an index above {SOUND_SI_PCT} %)")
                            } else {
                                format!("sound (both indices within {SOUND_SI_PCT} %)")
                            },
                        )
                        .help("soundness"),
                    ];
                }
                None => {
                    page.symmetry_note =
                        "Symmetry needs processed trials of both the left and the right side."
                            .into()
                }
            }
            if let Some(r) = &p.breed_model {
                page.breed_model_key = r.breed_key.clone();
                page.breed_model.push(item(
                    "Coefficients from",
                    view::breed_source_words(r.source),
                ));
            }
            let c = &p.coefficients;
            page.breed_model.push(
                item(
                    "Springs: shoulder and hip pattern, shoulder and hip offset",
                    format!("{:.1}, {:.1}, {:.1}, {:.1} N/m", c.ks1, c.kh1, c.ks2, c.kh2),
                )
                .help("back-model"),
            );
            page.breed_model.push(
                item(
                    "Dampers: shoulder and hip pattern, shoulder and hip offset",
                    format!(
                        "{:.2}, {:.2}, {:.2}, {:.2} N·s/m",
                        c.bs1, c.bh1, c.bs2, c.bh2
                    ),
                )
                .help("back-model"),
            );
        }
    }
    Ok(render(&page))
}

/// `/jobs/{id}`: a job's progress; once done, the trial's result in brief.
pub async fn job(
    State(state): State<AppState>,
    principal: MaybePrincipal,
    Path(id): Path<String>,
) -> Result<Response, WebError> {
    let chrome = Chrome::new(&principal, "horses");
    let id = page_id(&id, "job", &chrome)?;
    let j = db::jobs::find(&state.db, &id)
        .await
        .map_err(|e| db_error(e, &chrome))?
        .ok_or_else(|| WebError::not_found("job", &chrome))?;
    let trial = match &j.trial_id {
        Some(t) => db::trials::find(&state.db, t)
            .await
            .map_err(|e| db_error(e, &chrome))?,
        None => None,
    };
    let horse = match &trial {
        Some(t) => db::horses::find(&state.db, &t.horse_id)
            .await
            .map_err(|e| db_error(e, &chrome))?,
        None => None,
    };
    let finished = j.status == "done" || j.status == "failed";
    let mut result = Vec::new();
    let mut warnings = Vec::new();
    if j.status == "done" {
        if let Some(t) = &trial {
            if let Some(r) = db::results::find_full(&state.db, &t.id)
                .await
                .map_err(|e| db_error(e, &chrome))?
            {
                result.push(
                    item(
                        "Peak back force",
                        format!("{} N", num(Some(r.metrics.peak_n), 0)),
                    )
                    .help("peak"),
                );
                result.push(
                    item("Dynamic load factor", num(r.metrics.dynamic_load_factor, 2)).help("dlf"),
                );
                result.push(
                    item(
                        "Stride time",
                        format!("{} s", num(Some(r.stride.time_s), 2)),
                    )
                    .help("stride"),
                );
                if let Some(f) = &r.fit {
                    result.push(
                        item(
                            "Fit to the back sensors",
                            format!("r = {:.3}, RMSE = {:.1} N", f.r, f.rmse_n),
                        )
                        .help("fit"),
                    );
                }
                result.extend(sensor_check(&r));
                warnings = r.warnings.clone();
            }
        }
    }
    Ok(render(&view::JobPage {
        chrome,
        status_words: view::status_words(&j.status).to_string(),
        progress: j.progress.clamp(0.0, 1.0),
        progress_pct: format!("{:.0} %", 100.0 * j.progress.clamp(0.0, 1.0)),
        finished,
        attempts: format!("{} of {}", j.attempts, j.max_attempts),
        error: j.error.clone().unwrap_or_default(),
        trial_id: j.trial_id.clone().unwrap_or_default(),
        horse_id: horse.as_ref().map(|h| h.id.clone()).unwrap_or_default(),
        horse_name: horse.map(|h| h.name).unwrap_or_default(),
        status: j.status,
        id: j.id,
        result,
        warnings,
    }))
}

/// `/trials/{id}`: status, metadata, results, the three plots and the downloads.
pub async fn trial(
    State(state): State<AppState>,
    principal: MaybePrincipal,
    Path(id): Path<String>,
    Query(q): Query<BTreeMap<String, String>>,
) -> Result<Response, WebError> {
    let chrome = Chrome::new(&principal, "horses");
    let id = page_id(&id, "trial", &chrome)?;
    let t = db::trials::find(&state.db, &id)
        .await
        .map_err(|e| db_error(e, &chrome))?
        .ok_or_else(|| WebError::not_found("trial", &chrome))?;
    let horse = db::horses::find(&state.db, &t.horse_id)
        .await
        .map_err(|e| db_error(e, &chrome))?;
    let result = if t.status == "done" {
        db::results::find_full(&state.db, &id)
            .await
            .map_err(|e| db_error(e, &chrome))?
    } else {
        None
    };
    let title = trial_name(t.file_name.as_deref(), &t.created_at);
    let mut details = vec![
        item("Uploaded (UTC)", uploaded_at(&t.created_at)),
        item("Side seen", side_words(&t.side)),
        item(
            "Sample rate",
            format!("{} Hz", num(Some(t.sample_rate_hz), 0)),
        ),
        item("Samples", t.row_count.to_string()),
        item("Size", format!("{} bytes", t.size_bytes)),
    ];
    let labels = super::forms::metadata_labels();
    for (k, v) in &t.metadata_fields {
        if !v.trim().is_empty() {
            let key = k.trim().to_ascii_lowercase();
            let label = labels
                .iter()
                .find(|(name, _)| *name == key)
                .map(|(_, label)| label.as_str())
                .unwrap_or("Other");
            details.push(item(label, super::forms::metadata_value_words(&key, v)));
        }
    }
    let mut page = view::TrialPage {
        chrome,
        title,
        horse_id: t.horse_id.clone(),
        horse_name: horse.map(|h| h.name).unwrap_or_default(),
        status_words: view::status_words(&t.status).to_string(),
        active: t.status == "queued" || t.status == "running",
        job_id: t.job_id.clone().unwrap_or_default(),
        error: t.error.clone().unwrap_or_default(),
        duplicate: q.contains_key("duplicate"),
        details,
        done: result.is_some(),
        metrics: Vec::new(),
        fit: Vec::new(),
        fit_coefficients: Vec::new(),
        fit_note: String::new(),
        warnings: t.warnings.clone(),
        status: t.status.clone(),
        id: t.id.clone(),
    };
    if let Some(r) = result {
        let m = &r.metrics;
        page.metrics = vec![
            item(
                "Model",
                match r.model {
                    crate::pipeline::ModelKind::Full => "Full (joint forces from the markers)",
                    crate::pipeline::ModelKind::Approximate => {
                        "Approximate (vertical ground reaction forces only)"
                    }
                },
            )
            .help("model"),
            item(
                "Load on the back",
                format!("{} kg", num(Some(r.load_kg), 1)),
            ),
            item(
                "Stride time",
                format!(
                    "{} s{}",
                    num(Some(r.stride.time_s), 2),
                    if r.stride.estimated {
                        " (estimated)"
                    } else {
                        ""
                    }
                ),
            ),
            item(
                "Peak fore top (shoulder) force",
                format!("{} N", num(r.peaks.fore_top_force_n, 0)),
            ),
            item(
                "Peak hip force",
                format!("{} N", num(r.peaks.hip_force_n, 0)),
            ),
            item(
                "Peak fore vertical ground reaction force",
                format!("{} N", num(Some(r.peaks.fore_grf_z_n), 0)),
            )
            .help("grf"),
            item(
                "Peak hind vertical ground reaction force",
                format!("{} N", num(Some(r.peaks.hind_grf_z_n), 0)),
            )
            .help("grf"),
            item("Peak back force", format!("{} N", num(Some(m.peak_n), 0))).help("peak"),
            item(
                "Range of the back force",
                format!("{} N", num(Some(m.range_n), 0)),
            )
            .help("range"),
            item("Dynamic load factor", num(m.dynamic_load_factor, 2)).help("dlf"),
            item("Model version", r.model_version.clone()),
        ];
        page.metrics.extend(sensor_check(&r));
        match &r.fit {
            Some(f) => {
                page.fit = vec![
                    item("Correlation r", format!("{:.3}", f.r)).help("fit"),
                    item(
                        "Chance the match is a fluke (p-value)",
                        if f.p_value < 0.001 {
                            "less than 1 in 1,000".to_string()
                        } else {
                            format!("{:.3}", f.p_value)
                        },
                    ),
                    item("Typical difference (RMSE)", format!("{:.1} N", f.rmse_n)).help("fit"),
                    item("Peak error", format!("{:.1} N", f.peak_error_n)),
                    item(
                        "Peaks, measured / model",
                        format!("{} / {}", f.peaks_measured, f.peaks_simulated),
                    ),
                    item(
                        "Thesis acceptance",
                        if f.thesis_acceptance {
                            "passed"
                        } else {
                            "not passed"
                        },
                    ),
                ];
                let (c, se) = (f.coefficients.to_array(), f.standard_errors.to_array());
                for (i, name) in crate::model::back::COEFFICIENT_NAMES.iter().enumerate() {
                    let unit = if name.starts_with('k') {
                        "N/m"
                    } else {
                        "N·s/m"
                    };
                    page.fit_coefficients.push(item(
                        &coefficient_words(name, ""),
                        format!("{} ± {} {unit}", num(Some(c[i]), 2), num(Some(se[i]), 2)),
                    ));
                }
            }
            None => {
                page.fit_note =
                    "No back sensors in this trial: the back force is the model's only.".into()
            }
        }
        page.warnings.extend(r.warnings.iter().cloned());
    }
    Ok(render(&page))
}

/// The back model a result used and, for a trial with back sensors, the sensor check
/// (docs/model.md#sensor-gain), in words.
fn sensor_check(r: &crate::pipeline::TrialResult) -> Vec<view::Item> {
    use crate::model::back::BackModel;
    let mut out = vec![item(
        "Back model",
        match r.back_model {
            BackModel::Anchored => "averages the load's weight over a stride",
            BackModel::Thesis => "the thesis's, not anchored at the load's weight",
        },
    )
    .help("weight-anchor")];
    if let Some(g) = r.sensor_gain {
        let verdict = if (0.9..=1.1).contains(&g) {
            "within 0.90 to 1.10: the sensors read the load's weight"
        } else {
            "outside 0.90 to 1.10: check the sensors (see the notes below)"
        };
        out.push(
            item(
                "Sensor check (measured mean ÷ the load's weight)",
                format!("{g:.2}, {verdict}"),
            )
            .help("weight-anchor"),
        );
    }
    out
}

/// `/breeds`: every breed model and the horses of the breed.
pub async fn breeds(
    State(state): State<AppState>,
    principal: MaybePrincipal,
) -> Result<Response, WebError> {
    let chrome = Chrome::new(&principal, "breeds");
    let models = crate::service::matching::breed_models(&state.db)
        .await
        .map_err(|e| WebError::api(e.into(), &chrome))?;
    let horses = db::horses::list(
        &state.db,
        &HorseFilter {
            breed_key: None,
            q: None,
            after: None,
            limit: PAGE_LIMIT,
        },
    )
    .await
    .map_err(|e| db_error(e, &chrome))?
    .items;
    let names: HashMap<&str, &str> = horses
        .iter()
        .map(|h| (h.id.as_str(), h.name.as_str()))
        .collect();
    let candidates = state
        .candidates
        .get(&state.db)
        .await
        .map_err(|e| db_error(e, &chrome))?;
    let predicted: HashMap<&str, &crate::model::matching::PredictedNumbers> = candidates
        .as_slice()
        .iter()
        .filter_map(|c| c.prediction.as_ref().map(|p| (c.horse_id.as_str(), p)))
        .collect();
    let mut breeds: Vec<view::BreedRow> = models
        .iter()
        .map(|m| {
            let from: std::collections::HashSet<&str> =
                m.from_horses.iter().map(String::as_str).collect();
            let members = horses
                .iter()
                .filter(|h| {
                    m.breed_key == crate::model::prediction::ALL_HORSES_KEY
                        || h.breed_key == m.breed_key
                })
                .map(|h| view::HorseLink {
                    id: h.id.clone(),
                    name: h.name.clone(),
                    fitted: from.contains(h.id.as_str()),
                })
                .collect::<Vec<_>>();
            let from_other = m
                .from_horses
                .iter()
                .filter(|id| !members.iter().any(|h| &h.id == *id))
                .map(|id| {
                    names
                        .get(id.as_str())
                        .map(|n| n.to_string())
                        // Beyond the page's first horses: said so, never by its id.
                        .unwrap_or_else(|| "a horse not listed here".to_string())
                })
                .collect();
            // One row per coefficient: value ± spread (when there is one), in its unit.
            let rows = |names: [String; 4], v: [f64; 4], sd: Option<[f64; 4]>, d: usize, unit: &str| {
                (0..4)
                    .map(|i| {
                        let spread = sd
                            .map(|s| format!(" ± {}", num(Some(s[i]), d)))
                            .unwrap_or_default();
                        item(&names[i], format!("{}{spread} {unit}", num(Some(v[i]), d)))
                    })
                    .collect()
            };
            let springs = |k: &crate::model::prediction::Springs| [k.ks1, k.kh1, k.ks2, k.kh2];
            let dampers = |b: &crate::model::prediction::Dampers| [b.bs1, b.bh1, b.bs2, b.bh2];
            view::BreedRow {
                key: m.breed_key.clone(),
                breed: if m.breed_key == crate::model::prediction::ALL_HORSES_KEY {
                    "All horses".to_string()
                } else {
                    m.breed.clone()
                },
                horses: m.horses,
                fitted_horses: m.fitted_horses,
                source: view::breed_source_words(m.source).to_string(),
                springs: rows(
                    ["ks1", "kh1", "ks2", "kh2"].map(|n| coefficient_words(n, " per kg")),
                    springs(&m.kappa),
                    m.kappa_sd.as_ref().map(springs),
                    3,
                    "N/m per kg",
                ),
                dampers: rows(
                    ["bs1", "bh1", "bs2", "bh2"].map(|n| coefficient_words(n, "")),
                    dampers(&m.dampers),
                    m.dampers_sd.as_ref().map(dampers),
                    2,
                    "N·s/m",
                ),
                plots: Vec::new(),
                more_plots: 0,
                members,
                from_other,
            }
        })
        .collect();
    // Each breed's first few predicted horses, all on one force axis so that their heights
    // compare (the all-horses model would repeat every horse: it has none).
    let mut top_n: f64 = 0.0;
    for b in breeds.iter_mut().filter(|b| b.key != crate::model::prediction::ALL_HORSES_KEY) {
        let with: Vec<(&view::HorseLink, &&crate::model::matching::PredictedNumbers)> = b
            .members
            .iter()
            .filter_map(|h| predicted.get(h.id.as_str()).map(|p| (h, p)))
            .collect();
        b.more_plots = with.len().saturating_sub(BREED_PLOTS);
        for (h, p) in with.into_iter().take(BREED_PLOTS) {
            top_n = top_n.max(p.peak_force_n + 2.0 * p.peak_force_sd_n.unwrap_or(0.0));
            b.plots.push(view::HorsePlot {
                id: h.id.clone(),
                name: h.name.clone(),
                src: String::new(),
                alt: format!(
                    "Predicted back force of {} over one stride: peak {} N.",
                    h.name,
                    num(Some(p.peak_force_n), 0)
                ),
            });
        }
    }
    let axis_note = match crate::plot::nice_ceiling(top_n) {
        Some(y_max) => {
            for p in breeds.iter_mut().flat_map(|b| b.plots.iter_mut()) {
                p.src = format!("/api/v1/horses/{}/prediction/plot.svg?y_max={y_max}", p.id);
            }
            format!(
                "Every plot on this page has the same force axis, from 0 to {} N, so their heights compare.",
                num(Some(y_max), 0)
            )
        }
        None => {
            breeds.iter_mut().for_each(|b| b.plots.clear());
            String::new()
        }
    };
    Ok(render(&view::BreedsPage {
        chrome,
        breeds,
        axis_note,
    }))
}
