//! A match's answer in words, as the match page and the rider pages show it: the ranked
//! horses grouped by verdict (fits, fits partly, does not fit), each with its figures for
//! the rider beside the rider's weight, its movement word and its checks; the nearest
//! horses when none passes; and why each other horse is left out.
//!
//! A match saved before the verdicts and the fixed movement words keeps what it was
//! answered with: its horses are listed in one group, and the page says that the score and
//! the words were then worked out differently.

use super::view::{self, num};
use crate::model::matching::{Check, Criterion, Fit, MatchItem, Reason};
use crate::requests::matching::MatchResponse;

/// The ranked answer in words on the match page: the ranked horses by verdict with their
/// figures and checks, the nearest when none passes, the movement words, and why each
/// other horse is left out. `rider_mass_kg` scales the plots. The rider pages show a
/// saved answer with it too.
pub(super) fn show_answer(page: &mut view::MatchPage, r: MatchResponse, rider_mass_kg: f64) {
    page.ran = true;
    page.ranked_total = r.ranked_total;
    page.assumption = r.assumption;
    let saved_before = r.items.iter().any(|m| m.fit.is_none());
    let old_words = r
        .items
        .iter()
        .any(|m| m.intensity.is_none() && m.bands.is_some());
    page.bands = bands_note(&r.bands, old_words);
    page.intensity = r
        .intensity
        .map(|i| view::sentence(&i.note))
        .unwrap_or_default();
    page.compare = compare_link(&r.items, rider_mass_kg);
    let y_max = r
        .items
        .iter()
        .map(|m| m.predicted.peak_force_n)
        .fold(0.0f64, f64::max);
    let no_targets = r.items.iter().all(|m| m.checks.iter().all(|c| c.hard));
    let rows: Vec<(Option<Fit>, view::MatchRow)> = r
        .items
        .into_iter()
        .enumerate()
        .map(|(i, m)| (m.fit, match_row(i + 1, m, rider_mass_kg, y_max)))
        .collect();
    page.groups = if saved_before {
        vec![view::MatchGroup {
            title: format!("Ranked horses ({})", rows.len()),
            hint: SAVED_BEFORE.into(),
            items: rows.into_iter().map(|(_, row)| row).collect(),
        }]
    } else {
        groups(rows, no_targets)
    };
    show_left_out(page, r.excluded, r.nearest);
}

/// What a match saved before the verdicts says of itself.
const SAVED_BEFORE: &str = "This match was saved before each horse was called fits, fits partly or does not fit. Its scores were then the average of how close each target came, and its movement words were the lowest, middle and highest third of the horses at the time. It is shown as it was answered.";

/// The verdict groups, in order, with what each means; groups with no horse are left out.
fn groups(rows: Vec<(Option<Fit>, view::MatchRow)>, no_targets: bool) -> Vec<view::MatchGroup> {
    let fits_hint = if no_targets {
        "No therapy targets were given beyond the safety rules, so every horse that passes them fits. They are listed with the most trusted predictions first, then the heavier horse first, for whom the rider is a smaller share of its mass."
    } else {
        "Meets every target you gave. Listed with the most trusted predictions first, then the heavier horse first, for whom the rider is a smaller share of its mass."
    };
    let kinds = [
        (Fit::Fits, "Fits", fits_hint),
        (Fit::FitsPartly, "Fits partly", "Misses a target, but meets another or misses each by no more than 5 %. Each says which target it misses and by how much."),
        (Fit::DoesNotFit, "Does not fit", "Meets none of your targets, and misses at least one by more than 5 %. Listed in case a target can be relaxed."),
    ];
    let mut rows = rows;
    kinds
        .into_iter()
        .filter_map(|(fit, title, hint)| {
            let (mine, rest): (Vec<_>, Vec<_>) = rows.drain(..).partition(|(f, _)| *f == Some(fit));
            rows = rest;
            (!mine.is_empty()).then(|| view::MatchGroup {
                title: format!("{title} ({})", mine.len()),
                hint: hint.into(),
                items: mine.into_iter().map(|(_, row)| row).collect(),
            })
        })
        .collect()
}

/// What the movement words mean: the fixed thresholds, or, in a match saved before them,
/// the herd's thirds it was answered with.
fn bands_note(bands: &Option<crate::requests::matching::BandsAnswer>, old_words: bool) -> String {
    match bands {
        Some(b) if old_words => format!(
            "The movement words of this saved match are those of the time: the lowest, middle and highest third of the {} horses then. By dynamic load factor: gentle below {}, strong above {}; by force range for this rider: gentle below {} N, strong above {} N. Today the words come from fixed thresholds.",
            b.horses,
            num(Some(b.dynamic_load_factor.lower), 2),
            num(Some(b.dynamic_load_factor.upper), 2),
            num(Some(b.range_n.lower), 0),
            num(Some(b.range_n.upper), 0),
        ),
        Some(b) => format!(
            "{} For this rider the force range is gentle below {} N and strong above {} N.",
            super::words::intensity_note(),
            num(Some(b.range_n.lower), 0),
            num(Some(b.range_n.upper), 0)
        ),
        None => super::words::intensity_note(),
    }
}

/// `/compare` of the best (up to four) ranked horses for this rider; empty below two.
fn compare_link(items: &[MatchItem], rider_mass_kg: f64) -> String {
    let top: Vec<&str> = items
        .iter()
        .take(crate::service::compare::MAX_HORSES)
        .map(|m| m.horse.id.as_str())
        .collect();
    if top.len() >= 2 {
        format!(
            "/compare?horses={}&rider_mass_kg={rider_mass_kg}",
            top.join(",")
        )
    } else {
        String::new()
    }
}

/// The excluded horses, counted per rule and listed with their reasons, and the nearest
/// when none passes.
fn show_left_out(
    page: &mut view::MatchPage,
    excluded: crate::requests::matching::ExcludedSummary,
    nearest: Vec<crate::model::matching::Nearest>,
) {
    page.excluded_total = excluded.total;
    page.excluded_counts = excluded
        .by_reason
        .iter()
        .map(|c| super::words::excluded_count(c.criterion, c.count))
        .collect();
    page.excluded = excluded
        .horses
        .into_iter()
        .map(|x| view::ExcludedRow {
            id: x.horse_id,
            name: x.name,
            demo: x.demo,
            reasons: x.reasons.into_iter().map(reason_words).collect(),
        })
        .collect();
    page.nearest = nearest
        .into_iter()
        .map(|n| view::ExcludedRow {
            id: n.horse.id,
            name: n.horse.name,
            demo: n.horse.demo,
            reasons: n.reasons.into_iter().map(reason_words).collect(),
        })
        .collect();
}

/// A reason a horse is left out, in words. "Soundness: soundness unknown: …" says it
/// twice: the rule's name goes first only when the reason does not start with it.
fn reason_words(r: Reason) -> String {
    let name = view::criterion_words(r.criterion);
    let r = match r.criterion {
        Criterion::LoadRatio => Reason {
            message: super::words::load_reason(&r.message).unwrap_or(r.message),
            ..r
        },
        _ => r,
    };
    let message = spelled_out(&r.message);
    if message.to_lowercase().starts_with(&name.to_lowercase()) {
        view::sentence(&message)
    } else {
        format!("{name}: {}", view::sentence(&message))
    }
}

/// A model message with its abbreviation spelled out: the GRF symmetry index is how evenly
/// the left and right legs load the ground.
fn spelled_out(message: &str) -> String {
    message.replace(
        "GRF symmetry index",
        "left–right symmetry index (how evenly the legs load the ground)",
    )
}

/// The score as a whole percentage, rounded down, so that a horse that misses a target
/// never shows 100 %.
fn score_percent(score: f64) -> String {
    format!("{}%", (score * 100.0).floor().clamp(0.0, 100.0) as u32)
}

/// A ranked horse's movement in words: its one word and its place in the herd, or, in a
/// match saved before the fixed words, its two bands among the herd then.
fn movement_words(m: &MatchItem) -> String {
    match (m.bands, m.intensity) {
        (Some(b), Some(_)) => super::words::intensity(b, m.herd_position),
        (Some(b), None) => format!(
            "{} by dynamic load factor and {} by force range, among the horses at the time.",
            view::sentence(b.dynamic_load_factor.word()).trim_end_matches('.'),
            b.range.word()
        ),
        (None, _) => String::new(),
    }
}

fn match_row(rank: usize, m: MatchItem, rider_mass_kg: f64, y_max_n: f64) -> view::MatchRow {
    use crate::model::matching::Confidence;
    let p = &m.predicted;
    view::MatchRow {
        rank,
        id: m.horse.id.clone(),
        name: m.horse.name.clone(),
        breed: m.horse.breed.clone(),
        demo: m.horse.demo,
        score: score_percent(m.score),
        headline: m.headline.clone(),
        meets_all: m.meets_all_targets,
        source: view::source_words(m.source).to_string(),
        confidence: match m.confidence {
            Confidence::High => "High confidence",
            Confidence::Moderate => "Moderate confidence",
            Confidence::Low => "Low confidence",
        }
        .to_string(),
        confidence_note: view::sentence(&m.confidence_note),
        bands: movement_words(&m),
        plot: format!(
            "/api/v1/horses/{}/prediction/plot.svg?rider_mass_kg={}&y_max={}",
            m.horse.id,
            rider_mass_kg,
            (y_max_n * 1.1).ceil()
        ),
        predicted: vec![
            view::item(
                "Peak back force for this rider",
                super::words::rider_peak(p.peak_force_n, rider_mass_kg),
            )
            .help("above-weight"),
            view::item(
                "Force range for this rider",
                super::words::rider_range(p.range_n, rider_mass_kg),
            )
            .help("range"),
            view::item("Dynamic load factor", num(Some(p.dynamic_load_factor), 2)),
            view::item("Strides per second", num(Some(p.stride_frequency_hz), 2)),
        ],
        checks: m.checks.iter().map(check_row).collect(),
    }
}

/// One criterion as judged for one horse, in words.
fn check_row(c: &Check) -> view::CheckRow {
    let target = c.criterion.target_words(&c.target);
    view::CheckRow {
        criterion: view::criterion_words(c.criterion).to_string(),
        value: match (c.criterion, c.value) {
            (Criterion::LoadRatio, Some(v)) => super::words::share_of_horse(v),
            (Criterion::Soundness, Some(v)) => {
                format!("left and right differ by {}%", num(Some(v), 1))
            }
            (cr, Some(v)) => cr.value_words(v),
            (_, None) => "not known".into(),
        },
        target: match c.criterion {
            Criterion::LoadRatio => c.target.max.map_or("any".into(), |v| {
                format!("at most {}", super::words::share_of_horse(v))
            }),
            Criterion::Soundness => format!("at most {}% difference", num(c.target.max, 0)),
            _ => target,
        },
        verdict: verdict_words(c),
        share: if c.hard {
            "a rule, not scored".into()
        } else {
            score_percent(c.share)
        },
        note: c
            .note
            .as_deref()
            .map(|n| view::sentence(&spelled_out(n)))
            .unwrap_or_default(),
    }
}

/// A check's verdict: met, missed by how much (just or well outside), or not checked.
fn verdict_words(c: &Check) -> String {
    match (c.pass, c.miss_words()) {
        (Some(true), _) => "meets it".into(),
        (Some(false), Some(how)) => format!("misses it {how}"),
        (Some(false), None) => "misses it".into(),
        (None, _) => "not checked".into(),
    }
}
