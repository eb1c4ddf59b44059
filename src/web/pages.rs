//! The pages that only show things (GET): horses, a horse, a trial, a job's progress and
//! the breed models. Each reads through the same `db` functions or API handlers as the
//! JSON API.

use std::collections::{BTreeMap, HashMap};

use axum::extract::{Path, Query, State};
use axum::response::Response;
use axum::Extension;

use super::view::{self, item, num, Chrome, Field, HorseRow, Kind, TrialRow};
use super::{render, WebError};
use crate::api::AppState;
use crate::auth::Principal;
use crate::db;
use crate::db::horses::HorseFilter;
use crate::model::prediction::SOUND_SI_PCT;
use crate::model::reference::breed_key;

type MaybePrincipal = Option<Extension<Principal>>;

/// The most horses and trials a page lists (the API's largest page).
pub const PAGE_LIMIT: u32 = 500;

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
            "Prediction source",
            Kind::Select(vec![
                (String::new(), "Any".into()),
                ("fitted".into(), "Fitted to its own trials".into()),
                ("breed_mass".into(), "Breed model and mass".into()),
                ("breed_template".into(), "Breed template".into()),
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
    }))
}

fn trial_row(row: db::trials::TrialListItem) -> TrialRow {
    let t = row.trial;
    TrialRow {
        name: t
            .file_name
            .clone()
            .unwrap_or_else(|| format!("Trial {}", &t.id[..8])),
        created: t
            .created_at
            .get(..16)
            .unwrap_or(&t.created_at)
            .replace('T', " "),
        side: t.side.clone(),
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
                item("Source", view::source_words(p.source)),
                item(
                    "Load on the back",
                    format!("{} kg", num(Some(p.load_kg), 1)),
                ),
                item("Peak back force", pm(m.peak_n, sd.peak_n, 0, "N")),
                item("Lowest back force", pm(m.min_n, sd.min_n, 0, "N")),
                item("Mean back force", pm(m.mean_n, sd.mean_n, 0, "N")),
                item("Range (peak to trough)", pm(m.range_n, sd.range_n, 0, "N")),
                item(
                    "Dynamic load factor (peak ÷ load weight)",
                    match m.dynamic_load_factor {
                        Some(d) => pm(d, sd.dynamic_load_factor, 2, ""),
                        None => "–".into(),
                    },
                ),
                item(
                    "Stride time",
                    format!("{} s", num(Some(m.stride_time_s), 2)),
                ),
                item(
                    "Stride frequency",
                    pm(m.stride_frequency_hz, sd.stride_frequency_hz, 2, "Hz"),
                ),
                item("Peaks per stride", m.peaks.to_string()),
            ];
            page.plot_alt = format!(
                "Predicted back force of {} over one stride: peak {} N, lowest {} N.",
                h.name,
                num(Some(m.peak_n), 0),
                num(Some(m.min_n), 0)
            );
            page.uncertainty_note = if p.uncertainty.band.is_some() {
                format!(
                    "The shaded band is ± one standard deviation over {} members. {}",
                    p.uncertainty.n, p.uncertainty.note
                )
            } else {
                format!("No uncertainty band: {}", p.uncertainty.note)
            };
            page.assumptions = p.assumptions.clone();
            match &s.symmetry {
                Some(sym) => {
                    let pct = |v: Option<f64>| {
                        v.map(|x| format!("{x:.1} %")).unwrap_or_else(|| "–".into())
                    };
                    page.symmetry = vec![
                        item("Fore symmetry index", pct(sym.si_fore_pct)),
                        item("Hind symmetry index", pct(sym.si_hind_pct)),
                        item(
                            "Fore peak vertical GRF, left / right",
                            format!(
                                "{} / {} N",
                                num(Some(sym.left_fore_peak_n), 0),
                                num(Some(sym.right_fore_peak_n), 0)
                            ),
                        ),
                        item(
                            "Hind peak vertical GRF, left / right",
                            format!(
                                "{} / {} N",
                                num(Some(sym.left_hind_peak_n), 0),
                                num(Some(sym.right_hind_peak_n), 0)
                            ),
                        ),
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
                        ),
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
            page.breed_model.push(item(
                "Springs used (ks1, kh1, ks2, kh2)",
                format!("{:.1}, {:.1}, {:.1}, {:.1} N/m", c.ks1, c.kh1, c.ks2, c.kh2),
            ));
            page.breed_model.push(item(
                "Dampers used (bs1, bh1, bs2, bh2)",
                format!(
                    "{:.2}, {:.2}, {:.2}, {:.2} N·s/m",
                    c.bs1, c.bh1, c.bs2, c.bh2
                ),
            ));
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
                result.push(item(
                    "Peak back force",
                    format!("{} N", num(Some(r.metrics.peak_n), 0)),
                ));
                result.push(item(
                    "Dynamic load factor",
                    num(r.metrics.dynamic_load_factor, 2),
                ));
                result.push(item(
                    "Stride time",
                    format!("{} s", num(Some(r.stride.time_s), 2)),
                ));
                if let Some(f) = &r.fit {
                    result.push(item(
                        "Fit to the back sensors",
                        format!("r = {:.3}, RMSE = {:.1} N", f.r, f.rmse_n),
                    ));
                }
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
    let title = t
        .file_name
        .clone()
        .unwrap_or_else(|| format!("Trial {}", &t.id[..8]));
    let mut details = vec![
        item(
            "Uploaded",
            t.created_at
                .get(..16)
                .unwrap_or(&t.created_at)
                .replace('T', " "),
        ),
        item("Side seen", t.side.clone()),
        item(
            "Sample rate",
            format!("{} Hz", num(Some(t.sample_rate_hz), 0)),
        ),
        item("Samples", t.row_count.to_string()),
        item("Size", format!("{} bytes", t.size_bytes)),
    ];
    for (k, v) in &t.metadata_fields {
        if !v.trim().is_empty() {
            details.push(item(k, v.clone()));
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
            item("Model", format!("{:?}", r.model).to_lowercase()),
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
                "Peak fore vertical GRF",
                format!("{} N", num(Some(r.peaks.fore_grf_z_n), 0)),
            ),
            item(
                "Peak hind vertical GRF",
                format!("{} N", num(Some(r.peaks.hind_grf_z_n), 0)),
            ),
            item("Peak back force", format!("{} N", num(Some(m.peak_n), 0))),
            item(
                "Range of the back force",
                format!("{} N", num(Some(m.range_n), 0)),
            ),
            item("Dynamic load factor", num(m.dynamic_load_factor, 2)),
            item("Model version", r.model_version.clone()),
        ];
        match &r.fit {
            Some(f) => {
                page.fit = vec![
                    item("Correlation r", format!("{:.3}", f.r)),
                    item("p-value", format!("{:.2e}", f.p_value)),
                    item("RMSE", format!("{:.1} N", f.rmse_n)),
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
                        name,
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

/// `/breeds`: every breed model and the horses of the breed.
pub async fn breeds(
    State(state): State<AppState>,
    principal: MaybePrincipal,
) -> Result<Response, WebError> {
    let chrome = Chrome::new(&principal, "breeds");
    let axum::Json(models) = crate::api::predictions::list_breeds(State(state.clone()))
        .await
        .map_err(|e| WebError::api(e, &chrome))?;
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
    let breeds = models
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
                        .unwrap_or_else(|| id.clone())
                })
                .collect();
            // One row per coefficient: value ± spread (when there is one), in its unit.
            let rows = |names: [&str; 4], v: [f64; 4], sd: Option<[f64; 4]>, d: usize, unit: &str| {
                (0..4)
                    .map(|i| {
                        let spread = sd
                            .map(|s| format!(" ± {}", num(Some(s[i]), d)))
                            .unwrap_or_default();
                        item(names[i], format!("{}{spread} {unit}", num(Some(v[i]), d)))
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
                    ["κ ks1", "κ kh1", "κ ks2", "κ kh2"],
                    springs(&m.kappa),
                    m.kappa_sd.as_ref().map(springs),
                    3,
                    "N/m per kg",
                ),
                dampers: rows(
                    ["bs1", "bh1", "bs2", "bh2"],
                    dampers(&m.dampers),
                    m.dampers_sd.as_ref().map(dampers),
                    2,
                    "N·s/m",
                ),
                members,
                from_other,
            }
        })
        .collect();
    Ok(render(&view::BreedsPage { chrome, breeds }))
}
