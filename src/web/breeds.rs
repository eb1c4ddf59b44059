//! `/breeds`: every breed model and the horses of the breed.

use std::collections::{HashMap, HashSet};

use axum::extract::State;
use axum::response::Response;

use super::view::{self, item, num};
use super::words::coefficient_words;
use super::PageChrome;
use super::{render, OnPage, WebError, PAGE_LIMIT};
use crate::app::AppState;
use crate::model::matching::{HorseCandidate, PredictedNumbers};
use crate::model::prediction::{BreedModel, Dampers, Springs, ALL_HORSES_KEY};
use crate::service::horses::{Horse, HorseFilter};

/// The most horses a breed shows the plots of on the breeds page.
pub const BREED_PLOTS: usize = 4;

/// `/breeds`: every breed model and the horses of the breed.
pub async fn breeds(
    State(state): State<AppState>,
    PageChrome { chrome, .. }: PageChrome,
) -> Result<Response, WebError> {
    let models = crate::service::matching::breed_models(&state.db)
        .await
        .on_page(&chrome)?;
    let horses = crate::service::horses::list(
        &state.db,
        &HorseFilter {
            breed_key: None,
            q: None,
            after: None,
            limit: PAGE_LIMIT,
        },
    )
    .await
    .on_page(&chrome)?
    .items;
    let candidates = state.candidates.get(&state.db).await.on_page(&chrome)?;

    let names: HashMap<String, &str> = horses
        .iter()
        .map(|h| (h.id.to_string(), h.name.as_str()))
        .collect();
    let mut breeds: Vec<view::BreedRow> = models
        .iter()
        .map(|m| breed_row(m, &horses, &names))
        .collect();
    let top_n = add_breed_plots(&mut breeds, &predicted_by_horse(candidates.as_slice()));
    let axis_note = shared_force_axis(&mut breeds, top_n);
    Ok(render(&view::BreedsPage {
        chrome,
        breeds,
        axis_note,
    }))
}

/// Each predicted horse's numbers, by its id.
fn predicted_by_horse(candidates: &[HorseCandidate]) -> HashMap<&str, &PredictedNumbers> {
    candidates
        .iter()
        .filter_map(|c| c.prediction.as_ref().map(|p| (c.horse_id.as_str(), p)))
        .collect()
}

/// One breed model's row, without its plots.
fn breed_row(m: &BreedModel, horses: &[Horse], names: &HashMap<String, &str>) -> view::BreedRow {
    let members = breed_members(m, horses);
    let from_other = fitted_from_other(m, &members, names);
    let springs = |k: &Springs| [k.ks1, k.kh1, k.ks2, k.kh2];
    let dampers = |b: &Dampers| [b.bs1, b.bh1, b.bs2, b.bh2];
    view::BreedRow {
        key: m.breed_key.clone(),
        breed: if m.breed_key == ALL_HORSES_KEY {
            "All horses".to_string()
        } else {
            m.breed.clone()
        },
        horses: m.horses,
        fitted_horses: m.fitted_horses,
        source: view::breed_source_words(m.source).to_string(),
        springs: coefficient_items(
            ["ks1", "kh1", "ks2", "kh2"].map(|n| coefficient_words(n, " per kg")),
            springs(&m.kappa),
            m.kappa_sd.as_ref().map(springs),
            3,
            "N/m per kg",
        ),
        dampers: coefficient_items(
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
}

/// The listed horses of the model's breed (every horse for the all-horses model), each
/// marked when the model was fitted from it.
fn breed_members(m: &BreedModel, horses: &[Horse]) -> Vec<view::HorseLink> {
    let from: HashSet<&str> = m.from_horses.iter().map(String::as_str).collect();
    horses
        .iter()
        .filter(|h| m.breed_key == ALL_HORSES_KEY || h.breed_key == m.breed_key)
        .map(|h| view::HorseLink {
            id: h.id.to_string(),
            name: h.name.clone(),
            fitted: from.contains(h.id.to_string().as_str()),
        })
        .collect()
}

/// The names of the horses the model was fitted from that are not among its members.
fn fitted_from_other(
    m: &BreedModel,
    members: &[view::HorseLink],
    names: &HashMap<String, &str>,
) -> Vec<String> {
    m.from_horses
        .iter()
        .filter(|id| !members.iter().any(|h| &h.id == *id))
        .map(|id| {
            names
                .get(id.as_str())
                .map(|n| n.to_string())
                // Beyond the page's first horses: said so, never by its id.
                .unwrap_or_else(|| "a horse not listed here".to_string())
        })
        .collect()
}

/// One row per coefficient: value ± spread (when there is one), in its unit.
fn coefficient_items(
    names: [String; 4],
    v: [f64; 4],
    sd: Option<[f64; 4]>,
    d: usize,
    unit: &str,
) -> Vec<view::Item> {
    (0..4)
        .map(|i| {
            let spread = sd
                .map(|s| format!(" ± {}", num(Some(s[i]), d)))
                .unwrap_or_default();
            item(&names[i], format!("{}{spread} {unit}", num(Some(v[i]), d)))
        })
        .collect()
}

/// Adds each breed's first few predicted horses' plots (without their address yet) and
/// returns the highest force any of them reaches.
fn add_breed_plots(
    breeds: &mut [view::BreedRow],
    predicted: &HashMap<&str, &PredictedNumbers>,
) -> f64 {
    // Each breed's first few predicted horses, all on one force axis so that their heights
    // compare (the all-horses model would repeat every horse: it has none).
    let mut top_n: f64 = 0.0;
    for b in breeds.iter_mut().filter(|b| b.key != ALL_HORSES_KEY) {
        let with: Vec<(&view::HorseLink, &&PredictedNumbers)> = b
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
    top_n
}

/// Points every plot at one force axis up to `top_n` and returns the note that says so; with
/// no axis to share, drops the plots and returns an empty note.
fn shared_force_axis(breeds: &mut [view::BreedRow], top_n: f64) -> String {
    match crate::plot::nice_ceiling(top_n) {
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
    }
}
