//! `/trials/{id}`: a trial's status, metadata, results, the three plots and the
//! downloads, with the sensor check in words.

use std::collections::BTreeMap;

use axum::extract::{Query, State};
use axum::response::{IntoResponse, Redirect, Response};

use super::form::PageForm;
use super::view::{self, item, num, Chrome};
use super::words::{coefficient_words, side_words, trial_name, uploaded_at};
use super::PageChrome;
use super::{may, render, MaybePrincipal, OnPage, PagePath, WebError};
use crate::app::AppState;
use crate::auth::Role;
use crate::domain::{Status, TrialId};

/// `/trials/{id}`: status, metadata, results, the three plots and the downloads.
pub async fn trial(
    State(state): State<AppState>,
    PageChrome { principal, chrome }: PageChrome,
    PagePath(id): PagePath<TrialId>,
    Query(q): Query<BTreeMap<String, String>>,
) -> Result<Response, WebError> {
    let (t, horse_name) = trial_and_horse(&state, &id, &chrome).await?;
    if t.format == crate::ingest::Format::Imu {
        return phone_trial(
            &state,
            principal,
            t,
            horse_name,
            chrome,
            q.contains_key("duplicate"),
        )
        .await;
    }
    let id = t.id;
    let result = if t.status == Status::Done {
        crate::service::trials::result(&state.db, &id)
            .await
            .on_page(&chrome)?
    } else {
        None
    };

    let fit = result.as_ref().and_then(|r| r.fit.as_ref());
    let mut warnings = t.warnings.clone();
    if let Some(r) = &result {
        warnings.extend(r.warnings.iter().cloned());
    }
    let page = view::TrialPage {
        chrome,
        title: trial_name(t.file_name.as_deref(), &t.created_at),
        horse_id: t.horse_id.to_string(),
        horse_name,
        status_words: view::status_words(t.status).to_string(),
        active: t.status.is_active(),
        job_id: t.job_id.map(|j| j.to_string()).unwrap_or_default(),
        error: t.error.clone().unwrap_or_default(),
        duplicate: q.contains_key("duplicate"),
        details: trial_details(&t),
        done: result.is_some(),
        metrics: result.as_ref().map_or_else(Vec::new, result_metrics),
        fit: fit.map_or_else(Vec::new, fit_items),
        fit_coefficients: fit.map_or_else(Vec::new, fit_coefficients),
        fit_note: match &result {
            Some(r) if r.fit.is_none() => {
                "No back sensors in this trial: the back force is the model's only.".into()
            }
            _ => String::new(),
        },
        warnings,
        phone: false,
        timeline: Vec::new(),
        walks_used: String::new(),
        status: t.status,
        id: t.id.to_string(),
        excluded: t.excluded,
        can_edit: may(&principal, Role::Editor),
        can_delete: may(&principal, Role::Admin),
    };
    Ok(render(&page))
}

/// A lab trial's upload details: when, which side, its samples and the fields given.
fn trial_details(t: &crate::service::trials::Trial) -> Vec<view::Item> {
    let mut details = vec![
        item("Uploaded (UTC)", uploaded_at(&t.created_at)),
        item("Side seen", side_words(&t.side)),
    ];
    details.extend(reading_items(t, ("Sample rate", "Samples")));
    details.extend(field_items(
        &t.metadata_fields,
        &super::upload::metadata_labels(),
        super::upload::metadata_value_words,
    ));
    details
}

/// How many readings a trial holds, how often they were taken and the file's size, under
/// the labels of its kind (`rate`, `count`).
fn reading_items(
    t: &crate::service::trials::Trial,
    (rate, count): (&str, &str),
) -> [view::Item; 3] {
    [
        item(rate, format!("{} Hz", num(Some(t.sample_rate_hz), 0))),
        item(count, t.row_count.to_string()),
        item("Size", format!("{} bytes", t.size_bytes)),
    ]
}

/// A lab result's figures: its model, load, stride, peak forces and the sensor check.
fn result_metrics(r: &crate::pipeline::TrialResult) -> Vec<view::Item> {
    let m = &r.metrics;
    let mut metrics = vec![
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
    ];
    metrics.extend(back_force_items(m, r.load_kg));
    metrics.push(item("Model version", r.model_version.clone()).help("model-version"));
    metrics.extend(sensor_check(r));
    metrics
}

/// How well the model matched the back sensors: correlation, errors and the thesis's test.
fn fit_items(f: &crate::model::fit::FitResult) -> Vec<view::Item> {
    vec![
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
    ]
}

/// The fitted back coefficients, each ± its standard error, in its unit.
fn fit_coefficients(f: &crate::model::fit::FitResult) -> Vec<view::Item> {
    let (c, se) = (f.coefficients.to_array(), f.standard_errors.to_array());
    crate::model::back::COEFFICIENT_NAMES
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let unit = if name.starts_with('k') {
                "N/m"
            } else {
                "N·s/m"
            };
            item(
                &coefficient_words(name, ""),
                format!("{} ± {} {unit}", num(Some(c[i]), 2), num(Some(se[i]), 2)),
            )
        })
        .collect()
}

/// The fields given with an upload, each under its label ("Other" for an unknown name)
/// and in words.
fn field_items(
    fields: &BTreeMap<String, String>,
    labels: &[(String, String)],
    words: fn(&str, &str) -> String,
) -> Vec<view::Item> {
    fields
        .iter()
        .filter(|(_, v)| !v.trim().is_empty())
        .map(|(k, v)| {
            let key = k.trim().to_ascii_lowercase();
            let label = labels
                .iter()
                .find(|(name, _)| *name == key)
                .map(|(_, label)| label.as_str())
                .unwrap_or("Other");
            item(label, words(&key, v))
        })
        .collect()
}

/// A phone recording's timeline, a line a stretch, in words.
fn timeline_words(segments: &[crate::model::imu::timeline::Segment]) -> Vec<String> {
    segments
        .iter()
        .map(|s| {
            format!(
                "{}–{} s: {}",
                num(Some(s.start_s), 0),
                num(Some(s.end_s), 0),
                s.kind.words()
            )
        })
        .collect()
}

/// Which walks made a phone recording's profile, in a sentence.
fn walks_used(bouts: &[crate::model::imu::BoutUsed]) -> String {
    let each: Vec<String> = bouts
        .iter()
        .map(|b| {
            format!(
                "{}–{} s ({} strides)",
                num(Some(b.start_s), 0),
                num(Some(b.end_s), 0),
                b.strides
            )
        })
        .collect();
    match each.len() {
        0 => String::new(),
        1 => format!("The profile is made from one walk: {}.", each[0]),
        n => format!(
            "The profile is made from {n} walks, their strides lined up and averaged: {}.",
            each.join(", ")
        ),
    }
}

/// A phone recording's page (docs/model.md#field-measurement): its profile and figures in
/// words, how it was recorded, and its use in predictions.
async fn phone_trial(
    state: &AppState,
    principal: MaybePrincipal,
    t: crate::service::trials::Trial,
    horse_name: String,
    chrome: Chrome,
    duplicate: bool,
) -> Result<Response, WebError> {
    let field = if t.status == Status::Done {
        crate::service::trials::field_result(&state.db, &t.id)
            .await
            .on_page(&chrome)?
    } else {
        None
    };

    let mut warnings = t.warnings.clone();
    if let Some(f) = &field {
        for w in &f.result.profile.warnings {
            if !warnings.contains(w) {
                warnings.push(w.clone());
            }
        }
    }
    let page = view::TrialPage {
        chrome,
        title: match t.file_name.as_deref() {
            Some(name) => format!("Phone recording {name}"),
            None => format!("Phone recording of {}", uploaded_at(&t.created_at)),
        },
        horse_id: t.horse_id.to_string(),
        horse_name,
        status_words: view::status_words(t.status).to_string(),
        active: t.status.is_active(),
        job_id: t.job_id.map(|j| j.to_string()).unwrap_or_default(),
        error: t.error.clone().unwrap_or_default(),
        duplicate,
        details: phone_details(&t, field.as_ref()),
        done: field.is_some(),
        metrics: field.as_ref().map_or_else(Vec::new, phone_metrics),
        fit: Vec::new(),
        fit_coefficients: Vec::new(),
        fit_note: String::new(),
        warnings,
        phone: true,
        timeline: field
            .as_ref()
            .map_or_else(Vec::new, |f| timeline_words(&f.result.segments)),
        walks_used: field
            .as_ref()
            .map_or_else(String::new, |f| walks_used(&f.result.bouts)),
        status: t.status,
        id: t.id.to_string(),
        excluded: t.excluded,
        can_edit: may(&principal, Role::Editor),
        can_delete: may(&principal, Role::Admin),
    };
    Ok(render(&page))
}

/// A phone recording's upload details and, once analysed, how it was recorded and read.
fn phone_details(
    t: &crate::service::trials::Trial,
    field: Option<&crate::service::trials::StoredField>,
) -> Vec<view::Item> {
    let mut details = vec![item("Uploaded (UTC)", uploaded_at(&t.created_at))];
    details.extend(reading_items(t, ("Readings per second", "Readings")));
    details.extend(field_items(
        &t.metadata_fields,
        &super::upload::phone_labels(),
        super::upload::phone_value_words,
    ));
    let Some(f) = field else {
        return details;
    };
    let r = &f.result;
    details.insert(1, item("Recorded with", r.format.in_words()));
    details.insert(
        2,
        item(
            "Length of the recording",
            format!("{} s", num(Some(r.duration_s), 0)),
        ),
    );
    if !r.export.files.is_empty() {
        details.insert(
            3,
            item("Files read from the zip", r.export.files.join(", ")),
        );
    }
    if let Some(platform) = r.export.platform {
        let words = match platform {
            crate::ingest::imu::Platform::Ios => "An iPhone",
            crate::ingest::imu::Platform::Android => "An Android phone",
        };
        details.insert(3, item("Phone", words));
    }
    if !r.export.notes.is_empty() {
        details.push(item(
            "How the readings were read",
            view::sentence(&r.export.notes.join("; ")),
        ));
    }
    details
}

/// A phone recording's figures: its back force, strides, the saddle's travel and the checks.
fn phone_metrics(f: &crate::service::trials::StoredField) -> Vec<view::Item> {
    let p = &f.result.profile;
    let m = &p.metrics;
    let mut items = vec![item(
        "Load the force is given for",
        "12 kg (scaled to a rider on the match pages)",
    )];
    items.extend(back_force_items(m, crate::model::imu::REFERENCE_LOAD_KG));
    items.extend([
        item(
            "Stride time",
            format!(
                "{} s ({} strides a minute)",
                num(Some(m.stride_time_s), 2),
                num(Some(60.0 * m.stride_frequency_hz), 0)
            ),
        )
        .help("stride"),
        item("Strides used", p.strides.to_string()),
        item(
            "Evenness of the steps (1 = every step alike)",
            format!(
                "{} from one step to the next, {} from one stride to the next",
                num(Some(p.step_regularity), 2),
                num(Some(p.stride_regularity), 2)
            ),
        ),
        item(
            "Rhythm (harmonic ratio: higher is smoother)",
            num(Some(p.harmonic_ratio), 2),
        ),
        item(
            "Up-and-down travel of the saddle",
            format!("{} mm", num(Some(p.vertical_range_mm), 0)),
        ),
        saddle_travel(p),
        item("How the phone found which way is up", which_way_up(p)),
        item(
            "Sensor check (phone's reading of gravity ÷ gravity)",
            format!("{:.3}: divided out", p.sensor_gain),
        )
        .help("sensor-gain"),
        item(
            "Phone's tilt change during the recording",
            format!("{:.1}°", p.tilt_change_deg),
        ),
        item("Model version", f.model_version.clone()).help("model-version"),
    ]);
    items
}

/// The back force's peak (beside the weight of the load it carries), range and dynamic
/// load factor, as both kinds of trial show them.
fn back_force_items(m: &crate::model::metrics::ProfileMetrics, load_kg: f64) -> [view::Item; 3] {
    [
        item(
            "Peak back force",
            super::words::load_peak(m.peak_n, load_kg),
        )
        .help("peak"),
        item(
            "Range of the back force",
            format!("{} N", num(Some(m.range_n), 0)),
        )
        .help("range"),
        item("Dynamic load factor", num(m.dynamic_load_factor, 2)).help("dlf"),
    ]
}

/// The saddle's fore-and-back and side-to-side travel, or why it was not measured.
fn saddle_travel(p: &crate::model::imu::ImuProfile) -> view::Item {
    match (p.fore_aft_range_mm, p.side_to_side_range_mm) {
        (Some(fore), Some(side)) => item(
            "Fore-and-back and side-to-side travel of the saddle",
            format!(
                "{} mm fore and back, {} mm side to side (told apart by their rhythm: the back sways to each side once a stride and surges with every step, so the horse should have walked straight)",
                num(Some(fore), 0),
                num(Some(side), 0)
            ),
        ),
        _ => item(
            "Fore-and-back and side-to-side travel of the saddle",
            if p.horizontal_source.is_none() {
                "not measured: it needs the phone's gyroscope or gravity sensor in the export (the saddle's rocking would otherwise be taken for travel)"
            } else {
                "not measured: the side-to-side sway was too small or too uneven to tell the directions apart"
            },
        ),
    }
}

/// How the phone found which way is up, in words.
fn which_way_up(p: &crate::model::imu::ImuProfile) -> String {
    use crate::model::imu::GravitySource;
    match (p.gravity_source, p.horizontal_source) {
        (GravitySource::Channel, _) => "from the phone's own gravity sensor, which follows the saddle's rocking".to_string(),
        (GravitySource::Gyroscope, _) => "from its gyroscope and its sensing of gravity together, which follow the saddle's rocking within each stride".to_string(),
        (_, Some(GravitySource::Gyroscope)) => "from its average direction of gravity over the recording; its gyroscope followed the saddle's rocking for the travel fore and back and side to side".to_string(),
        _ => "from its average direction of gravity over the recording".to_string(),
    }
}

/// The back model a result used and, for a trial with back sensors, the sensor check
/// (docs/model.md#sensor-gain), in words.
pub(super) fn sensor_check(r: &crate::pipeline::TrialResult) -> Vec<view::Item> {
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

/// The trial and its horse's name, for the pages that change it.
async fn trial_and_horse(
    state: &AppState,
    id: &TrialId,
    chrome: &Chrome,
) -> Result<(crate::service::trials::Trial, String), WebError> {
    let t = crate::service::trials::find(&state.db, id)
        .await
        .on_page(chrome)?
        .ok_or_else(|| WebError::not_found("trial", chrome))?;
    let horse = crate::service::horses::find(&state.db, &t.horse_id)
        .await
        .on_page(chrome)?
        .map(|h| h.name)
        .unwrap_or_default();
    Ok((t, horse))
}

/// `POST /trials/{id}/exclude` (`excluded=1` leaves it out of predictions, `0` takes it
/// back): through [`crate::service::trials::set_excluded`], then back to the trial.
pub async fn exclude(
    State(state): State<AppState>,
    PagePath(id): PagePath<TrialId>,
    PageForm { chrome, values, .. }: PageForm,
) -> Result<Response, WebError> {
    let (t, _) = trial_and_horse(&state, &id, &chrome).await?;
    let excluded = values.get("excluded").map(String::as_str) != Some("0");
    crate::service::trials::set_excluded(&state.db, &state.queue, &t.id, excluded)
        .await
        .on_page(&chrome)?;
    Ok(Redirect::to(&format!("/trials/{}", t.id)).into_response())
}

/// `GET /trials/{id}/delete`: "Delete this trial?", with what it deletes.
pub async fn delete_confirm(
    State(state): State<AppState>,
    PageChrome { chrome, .. }: PageChrome,
    PagePath(id): PagePath<TrialId>,
) -> Result<Response, WebError> {
    let (t, horse_name) = trial_and_horse(&state, &id, &chrome).await?;
    Ok(render(&view::TrialDeletePage {
        chrome,
        title: trial_name(t.file_name.as_deref(), &t.created_at),
        id: t.id.to_string(),
        horse_id: t.horse_id.to_string(),
        horse_name,
    }))
}

/// `POST /trials/{id}/delete` (admins: the rule of routes ending in `/delete`): through
/// [`crate::service::trials::delete`], then to the horse.
pub async fn delete(
    State(state): State<AppState>,
    PagePath(id): PagePath<TrialId>,
    PageForm { chrome, .. }: PageForm,
) -> Result<Response, WebError> {
    let (t, _) = trial_and_horse(&state, &id, &chrome).await?;
    let horse_id = crate::service::trials::delete(&state.db, &state.queue, &t.id)
        .await
        .on_page(&chrome)?;
    Ok(Redirect::to(&format!("/horses/{horse_id}")).into_response())
}
