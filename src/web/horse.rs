//! `/horses/{id}`: a horse's details, its trials with live status, its predicted back
//! force with what it assumes, its symmetry and movement among the herd, its breed model.

use crate::domain::HorseId;
use axum::extract::State;
use axum::response::Response;

use super::view::{self, item, num, TrialRow};
use super::words::{side_words, trial_name, uploaded_at};
use super::PageOf;
use super::{may, render, OnPage, WebError, PAGE_LIMIT};
use crate::app::AppState;
use crate::auth::Role;
use crate::model::prediction::SOUND_SI_PCT;
use crate::service::horses::Horse;

/// How riders got on with a horse, from their sessions (editors and admins only: it is
/// drawn from rider records, and with few riders even a count and a mean can point at a
/// person, so a viewer sees neither).
#[derive(Debug, Clone)]
pub struct Feedback {
    /// "Ridden by 3 riders in 7 sessions."; "No sessions recorded on this horse yet."
    pub summary: String,
    /// Per rider intensity band: (band in words, riders, sessions, mean outcome in words).
    pub bands: Vec<(String, usize, usize, String)>,
}

/// The feedback of the sessions on horse `id`, in words.
async fn feedback(
    state: &AppState,
    id: &HorseId,
) -> Result<Feedback, crate::service::ServiceError> {
    let s = crate::service::horses::feedback(&state.db, id).await?;
    let plural = |n: usize, one: &str, many: &str| {
        if n == 1 {
            format!("1 {one}")
        } else {
            format!("{n} {many}")
        }
    };
    Ok(Feedback {
        summary: if s.sessions == 0 {
            "No sessions have been recorded on this horse yet.".to_string()
        } else {
            format!(
                "Ridden by {} in {}.",
                plural(s.riders, "rider", "riders"),
                plural(s.sessions, "session", "sessions")
            )
        },
        bands: s
            .by_band
            .iter()
            .map(|b| {
                let band = match b.band {
                    Some(i) => format!("Riders who need {} movement", i.word()),
                    None => "Riders with no movement set in their needs".to_string(),
                };
                let mean = format!(
                    "{:.1} of 5 ({})",
                    b.mean_outcome,
                    crate::service::riders::outcome_words(b.mean_outcome.round() as i64)
                );
                (band, b.riders, b.sessions, mean)
            })
            .collect(),
    })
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
        MeasuredImu => {
            let n = p.from_trials.len();
            let recordings = if n == 1 { "one recording".to_string() } else { format!("{n} recordings") };
            format!(
                "It was measured with a phone strapped to its saddle ({recordings}, no gait lab needed): the phone feels how the saddle rises and falls, which gives the force under a load that moves with the saddle."
            )
        }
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
        out.push(
            "Fits that matched the measured force poorly were not used for its back model.".into(),
        );
    }
    if said("another model version") {
        out.push(
            "Some of the trials were processed by an older version of the model: reprocess them."
                .into(),
        );
    }
    if p.source == MeasuredImu {
        out.push("The force was measured for a 12 kg load and scaled to the load shown: it grows in step with the load's weight, and averages that weight over a stride.".into());
        return out;
    }
    out.push("The model's result is read as the force under the load on the back, in newtons, as the thesis does.".into());
    out
}

/// The shaded band of a prediction's plot in plain sentences: what it spans, over what,
/// and what it leaves out.
fn uncertainty_words(u: &crate::model::prediction::Uncertainty) -> String {
    use crate::model::prediction::UncertaintyBasis::*;
    if u.basis == Strides {
        return format!(
            "The shaded band is one standard deviation either side of the line, over the {} strides of its one phone recording: how much one stride differed from the next. A second recording on another day would show how much the horse itself varies.",
            u.n
        );
    }
    let over = match (&u.basis, u.n) {
        (HorseTrials, 1) => "the horse's one trial".to_string(),
        (HorseTrials, n) => format!("the horse's {n} trials"),
        (BreedHorses, 1) => "the one horse of its breed template".to_string(),
        (BreedHorses, n) => format!("the {n} horses of its breed template"),
        (Recordings, n) => format!("the horse's {n} phone recordings"),
        (Strides, n) => format!("the {n} strides of its phone recording"),
    };
    if u.band.is_some() {
        format!(
            "The shaded band runs from the lowest to the highest of {over} at each point of the stride. It does not include the uncertainty of the measurement or the model itself."
        )
    } else {
        format!(
            "There is no shaded band: the prediction rests on {over}, and a spread needs at least two."
        )
    }
}

fn trial_row(row: crate::service::trials::TrialListItem) -> TrialRow {
    let t = row.trial;
    TrialRow {
        name: trial_name(t.file_name.as_deref(), &t.created_at),
        created: uploaded_at(&t.created_at),
        side: side_words(&t.side),
        status_words: view::status_words(t.status).to_string(),
        active: t.status.is_active(),
        status: t.status,
        job_id: t.job_id.map(|j| j.to_string()).unwrap_or_default(),
        error: t.error.unwrap_or_default(),
        peak: num(row.back_force_peak_n, 0),
        dlf: num(row.dynamic_load_factor, 2),
        fit_r: num(row.fit_r, 3),
        id: t.id.to_string(),
    }
}

/// `/horses/{id}`: details, trials with live status, prediction plot and metrics,
/// symmetry, breed model.
pub async fn horse(
    State(state): State<AppState>,
    PageOf {
        principal,
        chrome,
        record: h,
    }: PageOf<Horse>,
) -> Result<Response, WebError> {
    let id = h.id;
    let chrome = chrome.printable(&state, format!("Horse profile: {}", h.name));
    let feedback = if may(&principal, Role::Editor) {
        Some(feedback(&state, &id).await.on_page(&chrome)?)
    } else {
        None
    };
    let stored = crate::service::predictions::find(&state.db, &id)
        .await
        .on_page(&chrome)?;
    let trials: Vec<TrialRow> =
        crate::service::trials::list_for_horse(&state.db, &id, None, None, PAGE_LIMIT)
            .await
            .on_page(&chrome)?
            .items
            .into_iter()
            .map(trial_row)
            .collect();
    let herd = state.candidates.get(&state.db).await.on_page(&chrome)?;

    let p = stored.as_ref().map(|s| &s.prediction);
    let symmetry = stored.as_ref().and_then(|s| s.symmetry.as_ref());
    let page = view::HorsePage {
        chrome,
        id: h.id.to_string(),
        name: h.name.clone(),
        details: horse_details(&h),
        notes: h.notes.clone().unwrap_or_default(),
        any_active: trials.iter().any(|t| t.active),
        trials,
        prediction: match p {
            Some(p) => prediction_items(p, &herd),
            None => Vec::new(),
        },
        no_prediction: if stored.is_none() {
            no_prediction_words(&h, from_joint_forces(&herd))
        } else {
            String::new()
        },
        plot_alt: p.map_or_else(String::new, |p| plot_alt(&h.name, p)),
        uncertainty_note: p.map_or_else(String::new, |p| uncertainty_words(&p.uncertainty)),
        assumptions: p.map_or_else(Vec::new, |p| assumption_words(p, h.mass_kg)),
        symmetry: symmetry.map_or_else(Vec::new, symmetry_items),
        symmetry_note: if symmetry.is_none() {
            "Symmetry needs processed trials of both the left and the right side.".into()
        } else {
            String::new()
        },
        breed_model: p.map_or_else(Vec::new, breed_model_items),
        breed_model_key: p.and_then(|p| p.breed_model.as_ref()).map_or_else(
            || crate::model::reference::breed_key(&h.breed),
            |r| r.breed_key.clone(),
        ),
        feedback,
    };
    Ok(render(&page))
}

/// The horse's own details: breed, mass, height, age, sex, and whether it is a demo horse.
fn horse_details(h: &crate::service::horses::Horse) -> Vec<view::Item> {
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
    details
}

/// How many horses of the herd have a prediction from joint forces (any source but a
/// phone's): while one has, a horse without trials gets a template from them.
fn from_joint_forces(herd: &crate::model::matching::Candidates) -> usize {
    use crate::model::prediction::PredictionSource;
    herd.as_slice()
        .iter()
        .filter_map(|c| c.prediction.as_ref())
        .filter(|p| p.source != PredictionSource::MeasuredImu)
        .count()
}

/// Why nothing can be predicted for the horse yet, with `predicted` other horses predicted
/// from joint forces,
/// and what happens next.
fn no_prediction_words(h: &crate::service::horses::Horse, predicted: usize) -> String {
    let pending = h.trials.queued + h.trials.running;
    let waiting = match pending {
        0 => String::new(),
        1 => " One of its trials is waiting or being processed.".to_string(),
        n => format!(" {n} of its trials are waiting or being processed."),
    };
    if predicted > 0 {
        // Any horse's trials with joint forces give a template (docs/model.md#predictions):
        // the prediction is only not worked out yet, which takes seconds after a change.
        format!(
            "The first prediction for {} is being worked out from the other horses' trials; reload this page in a few seconds.{waiting}",
            h.name
        )
    } else {
        format!(
            "Nothing can be predicted for {} yet: no horse here has a processed trial with forces in its legs (a trial with markers) or a phone recording.{}",
            h.name,
            if pending == 0 { " Upload one to begin." } else { waiting.as_str() }
        )
    }
}

/// The prediction's figures, how far to trust it, its place in the herd and its agreement
/// with the phone.
fn prediction_items(
    p: &crate::model::prediction::Prediction,
    herd: &crate::model::matching::Candidates,
) -> Vec<view::Item> {
    let mut items = prediction_figures(p);
    let (_, trust) =
        crate::model::matching::Confidence::of(p.source, crate::model::matching::own_trials(p));
    items.insert(
        1,
        item("How far to trust it", view::sentence(&trust)).help("sources"),
    );
    items.extend(herd_item(p, herd));
    items.extend(phone_agreement_item(p));
    items
}

/// The predicted back force's figures, each ± its spread when there is one.
fn prediction_figures(p: &crate::model::prediction::Prediction) -> Vec<view::Item> {
    let m = &p.metrics;
    let sd = &p.uncertainty.sd;
    let pm = |v: f64, sd: Option<f64>, d: usize, unit: &str| match sd {
        Some(sd) if sd.is_finite() => {
            format!("{} ± {} {unit}", num(Some(v), d), num(Some(sd), d))
        }
        _ => format!("{} {unit}", num(Some(v), d)),
    };
    vec![
        item("Where it comes from", view::source_words(p.source))
            .help(view::source_anchor(p.source)),
        item(
            "Load on the back",
            format!("{} kg", num(Some(p.load_kg), 1)),
        ),
        item(
            "Peak back force",
            match sd.peak_n.filter(|s| s.is_finite()) {
                Some(s) => format!(
                    "{} (± {} N)",
                    super::words::load_peak(m.peak_n, p.load_kg),
                    num(Some(s), 0)
                ),
                None => super::words::load_peak(m.peak_n, p.load_kg),
            },
        )
        .help("peak"),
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
    ]
}

/// How strongly the horse moves its rider (fixed thresholds) and its place among the
/// herd, when it has a load factor.
fn herd_item(
    p: &crate::model::prediction::Prediction,
    herd: &crate::model::matching::Candidates,
) -> Option<view::Item> {
    let m = &p.metrics;
    let dlf = m.dynamic_load_factor?;
    let b = crate::model::bands::HorseBands::of(dlf, m.range_n, p.load_kg)?;
    Some(
        item(
            "Movement",
            super::words::intensity(b, herd.herd(false).position(dlf)),
        )
        .help("bands"),
    )
}

/// How the horse's phone recordings agree with the lab, when it has any.
fn phone_agreement_item(p: &crate::model::prediction::Prediction) -> Option<view::Item> {
    let a = p.field_agreement.as_ref()?;
    let recordings = if a.recordings == 1 {
        "its phone recording".to_string()
    } else {
        format!("its {} phone recordings", a.recordings)
    };
    Some(
        item(
            "Phone against the lab",
            format!(
                "Measured with {recordings}, the force follows the lab's with a correlation of {:.2} (1 is the same shape), differs from it by {} N on average, and peaks {} N {} (under the {} kg load).",
                a.r,
                num(Some(a.rmse_n), 1),
                num(Some(a.peak_difference_n.abs()), 1),
                if a.peak_difference_n >= 0.0 { "higher" } else { "lower" },
                num(Some(p.load_kg), 0)
            ),
        )
        .help("source-phone"),
    )
}

/// The prediction plot's text alternative: its peak and lowest force.
fn plot_alt(name: &str, p: &crate::model::prediction::Prediction) -> String {
    format!(
        "Predicted back force of {} over one stride: peak {} N, lowest {} N.",
        name,
        num(Some(p.metrics.peak_n), 0),
        num(Some(p.metrics.min_n), 0)
    )
}

/// The horse's symmetry: both indices, the peak forces of each side, and its soundness.
fn symmetry_items(sym: &crate::model::prediction::Symmetry) -> Vec<view::Item> {
    let pct = |v: Option<f64>| v.map(|x| format!("{x:.1} %")).unwrap_or_else(|| "–".into());
    vec![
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
    ]
}

/// The breed model behind the prediction: where its coefficients come from and their values.
fn breed_model_items(p: &crate::model::prediction::Prediction) -> Vec<view::Item> {
    let mut items = Vec::new();
    if let Some(r) = &p.breed_model {
        items.push(item(
            "Coefficients from",
            view::breed_source_words(r.source),
        ));
    }
    if let Some(c) = &p.coefficients {
        items.push(
            item(
                "Springs: shoulder and hip pattern, shoulder and hip offset",
                format!("{:.1}, {:.1}, {:.1}, {:.1} N/m", c.ks1, c.kh1, c.ks2, c.kh2),
            )
            .help("back-model"),
        );
        items.push(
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
    items
}
