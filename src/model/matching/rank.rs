//! The ranking (docs/model.md#matching): one pass over every packed horse decides who is
//! excluded (the rule bits) and who is ranked, with what score; a heap keeps the best
//! `limit`, another the nearest excluded horses while none passes; only those returned get
//! their checks and reasons written out.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::candidates::Key;
use super::criteria::{
    allowed_breeds, failures, fit_of, load_ratio, rider_values, soft_targets, total_score,
    SoftTargets, HARD,
};
use super::words::{headline, reasons, ReasonTexts, SOUNDNESS_UNKNOWN};
use super::{
    rider_numbers, Candidates, Check, Confidence, Criteria, Criterion, Excluded, HorseCandidate,
    HorseRef, MatchItem, Nearest, Ranking, ReasonCount, Target, NEAREST,
};
use crate::model::bands::{Herd, HorseBands};
use crate::model::prediction::SOUND_SI_PCT;

/// `PartialOrd`, `PartialEq` and `Eq` of a type from its `Ord`.
macro_rules! order_from_cmp {
    ($t:ty) => {
        impl PartialOrd for $t {
            fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
                Some(self.cmp(o))
            }
        }

        impl PartialEq for $t {
            fn eq(&self, o: &Self) -> bool {
                self.cmp(o) == Ordering::Equal
            }
        }

        impl Eq for $t {}
    };
}

/// The score of a packed horse (module docs, [`total_score`]), from the closeness of each
/// target in [`soft_targets`]' order, as [`item`] scores it.
fn key_score(key: &Key, k: &Criteria, soft: &SoftTargets) -> f64 {
    if soft.n == 0 {
        return 1.0;
    }
    let r = rider_values(
        key.dynamic_load_factor,
        key.range_n,
        key.load_kg,
        key.stride_frequency_hz,
        k.rider_mass_kg,
    );
    let values = [
        r.peak_force_n,
        r.range_n,
        r.dynamic_load_factor,
        r.stride_frequency_hz,
    ];
    total_score(
        soft.targets[..soft.n]
            .iter()
            .map(|(which, t)| t.score(values[*which])),
    )
}

/// A ranked horse in the selection of the best: score, source rank, horse mass, position.
#[derive(Debug, Clone, Copy)]
struct Ranked(f64, u8, f64, u32);

/// Best first ("less" is better): score, then source confidence, then the heavier horse
/// (the rider is the smaller share of its mass: the wider margin on the load limit), then
/// position (the horse id's order in [`Candidates`]).
impl Ord for Ranked {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0)
            .then(self.1.cmp(&o.1))
            .then(o.2.total_cmp(&self.2))
            .then(self.3.cmp(&o.3))
    }
}

order_from_cmp!(Ranked);

/// Rank `candidates` by `k`, returning the best `limit` and every excluded horse (in
/// horse-id order): [`rank_with`] without a limit on the excluded horses listed.
pub fn rank(k: &Criteria, candidates: &Candidates, limit: usize) -> Ranking {
    rank_with(k, candidates, limit, usize::MAX)
}

/// Rank `candidates` by `k`: the best `limit`, and the first `excluded_limit` excluded
/// horses with their reasons (all of them counted). One pass keeps the best `limit` in a
/// heap whose top is the worst of them, so a horse that does not make the list costs one
/// comparison; an excluded horse beyond the limit costs its rule bits and no text.
pub fn rank_with(
    k: &Criteria,
    candidates: &Candidates,
    limit: usize,
    excluded_limit: usize,
) -> Ranking {
    let scan = Scan::run(k, candidates, limit, excluded_limit);
    let herd = candidates.herd(k.exclude_demo);
    let texts = ReasonTexts::new(k);
    let excluded = scan
        .failed
        .iter()
        .map(|&i| {
            let c = &candidates.list[i as usize];
            Excluded {
                horse_id: c.horse_id.clone(),
                name: c.name.clone(),
                reasons: reasons(c, &candidates.texts[i as usize], k, &texts),
                demo: c.demo,
            }
        })
        .collect();
    let nearest = if scan.ranked_total == 0 {
        nearest(scan.near, candidates, k, &texts)
    } else {
        Vec::new()
    };
    let list = candidates.as_slice();
    let items = scan
        .best
        .into_sorted_vec()
        .iter()
        .map(|&Ranked(s, _, _, i)| item(&list[i as usize], k, s, herd))
        .collect();
    Ranking {
        items,
        ranked_total: scan.ranked_total,
        excluded,
        excluded_total: scan.excluded_total,
        excluded_counts: HARD
            .iter()
            .zip(scan.counts)
            .filter(|(_, n)| *n > 0)
            .map(|(&criterion, count)| ReasonCount { criterion, count })
            .collect(),
        nearest,
        herd_horses: herd.horses(),
    }
}

/// What one pass over the candidates finds: the best `limit` of those that pass, how many
/// pass and how many do not, how many break each hard rule, the first excluded horses
/// (positions), and, while nothing passes, the nearest excluded horses so far.
struct Scan {
    best: BinaryHeap<Ranked>,
    ranked_total: usize,
    excluded_total: usize,
    counts: [usize; HARD.len()],
    failed: Vec<u32>,
    near: BinaryHeap<Near>,
}

impl Scan {
    fn run(k: &Criteria, candidates: &Candidates, limit: usize, excluded_limit: usize) -> Scan {
        let breeds = allowed_breeds(k, &candidates.breeds);
        let soft = SoftTargets::new(k);
        let mut scan = Scan {
            best: BinaryHeap::with_capacity(limit.min(candidates.keys.len()) + 1),
            ranked_total: 0,
            excluded_total: 0,
            counts: [0; HARD.len()],
            failed: Vec::new(),
            near: BinaryHeap::new(),
        };
        for (i, key) in candidates.keys.iter().enumerate() {
            let f = failures(key, k, breeds.as_deref());
            if f == 0 {
                let source = key.source.expect("a horse that passes has a prediction");
                scan.ranked_total += 1;
                let r = Ranked(
                    key_score(key, k, &soft),
                    source.rank(),
                    key.mass_kg,
                    i as u32,
                );
                keep_best(&mut scan.best, r, limit);
                continue;
            }
            scan.excluded_total += 1;
            for (b, c) in scan.counts.iter_mut().enumerate() {
                *c += usize::from(f >> b & 1 == 1);
            }
            if scan.failed.len() < excluded_limit {
                scan.failed.push(i as u32);
            }
            if scan.ranked_total == 0 {
                let score = key.source.map_or(-1.0, |_| key_score(key, k, &soft));
                let n = Near(
                    f.count_ones(),
                    score,
                    key.source.map_or(u8::MAX, |s| s.rank()),
                    i as u32,
                );
                keep_best(&mut scan.near, n, NEAREST);
            }
        }
        scan
    }
}

/// `x` kept in `heap` if it is among the best `limit` ("less" is better; the heap's top is
/// the worst kept).
fn keep_best<T: Ord>(heap: &mut BinaryHeap<T>, x: T, limit: usize) {
    if heap.len() < limit {
        heap.push(x);
    } else if let Some(mut worst) = heap.peek_mut() {
        if x < *worst {
            *worst = x;
        }
    }
}

/// The nearest excluded horses, nearest first, with their reasons and what they would
/// give the rider.
fn nearest(
    near: BinaryHeap<Near>,
    candidates: &Candidates,
    k: &Criteria,
    texts: &ReasonTexts,
) -> Vec<Nearest> {
    near.into_sorted_vec()
        .iter()
        .map(|&Near(_, score, _, i)| {
            let c = &candidates.list[i as usize];
            Nearest {
                horse: horse_ref(c),
                reasons: reasons(c, &candidates.texts[i as usize], k, texts),
                score: c.prediction.as_ref().map(|_| score),
                predicted: c
                    .prediction
                    .as_ref()
                    .map(|p| rider_numbers(p, k.rider_mass_kg)),
            }
        })
        .collect()
}

/// An excluded horse in the selection of the nearest: broken rules, score (−1 without a
/// prediction), source rank (`u8::MAX` without), position. "Less" is nearer.
#[derive(Debug, Clone, Copy)]
struct Near(u32, f64, u8, u32);

impl Ord for Near {
    fn cmp(&self, o: &Self) -> Ordering {
        self.0
            .cmp(&o.0)
            .then(o.1.total_cmp(&self.1))
            .then(self.2.cmp(&o.2))
            .then(self.3.cmp(&o.3))
    }
}

order_from_cmp!(Near);

fn horse_ref(c: &HorseCandidate) -> HorseRef {
    HorseRef {
        id: c.horse_id.clone(),
        name: c.name.clone(),
        breed: c.breed.clone(),
        mass_kg: c.mass_kg,
        height_m: c.height_m,
        demo: c.demo,
    }
}

fn hard_check(
    criterion: Criterion,
    value: Option<f64>,
    target: Target,
    pass: Option<bool>,
    note: Option<String>,
) -> Check {
    Check {
        criterion,
        hard: true,
        value,
        target,
        pass,
        share: 0.0,
        missed_by: None,
        tolerance: None,
        note,
    }
}

/// The soft checks of a ranked horse, each target given met or missed by how much, with
/// its share of the score (a met target `1/n`; the misses share the closeness of the
/// worst, so that the shares add up to the score); and the verdict from the same
/// closeness.
fn soft_checks(k: &Criteria, r: &super::RiderNumbers) -> (Vec<Check>, super::Fit) {
    let given: Vec<(Criterion, Target, f64)> = soft_targets(k, r)
        .into_iter()
        .filter_map(|(criterion, t, v)| t.map(|t| (criterion, t, v)))
        .collect();
    let n = given.len() as f64;
    let closeness: Vec<f64> = given.iter().map(|(_, t, v)| t.score(*v)).collect();
    let missed = closeness.iter().filter(|c| **c < 1.0).count();
    let worst = closeness.iter().copied().fold(1.0f64, f64::min);
    let checks = given
        .iter()
        .zip(&closeness)
        .map(|(&(criterion, t, v), &c)| Check {
            criterion,
            hard: false,
            value: Some(v),
            target: t,
            pass: Some(c == 1.0),
            share: if c == 1.0 {
                1.0 / n
            } else {
                worst / (missed as f64 * n)
            },
            missed_by: (c < 1.0).then(|| t.missed_by(v)),
            tolerance: Some(t.tolerance(v)).filter(|_| c < 1.0),
            note: None,
        })
        .collect();
    (checks, fit_of(closeness))
}

/// The ranked horse's answer: its figures for the rider, every check and its verdict.
fn item(c: &HorseCandidate, k: &Criteria, score: f64, herd: &Herd) -> MatchItem {
    let p = c
        .prediction
        .as_ref()
        .expect("ranked horses have a prediction");
    let r = rider_numbers(p, k.rider_mass_kg);
    let (mut checks, fit) = soft_checks(k, &r);
    checks.push(hard_check(
        Criterion::LoadRatio,
        Some(load_ratio(c, k)),
        Target {
            min: None,
            max: Some(k.max_load_ratio),
        },
        Some(true),
        None,
    ));
    if k.require_sound {
        let target = Target {
            min: None,
            max: Some(SOUND_SI_PCT),
        };
        checks.push(match &c.symmetry {
            Some(s) => hard_check(
                Criterion::Soundness,
                s.si_max_pct,
                target,
                Some(true),
                Some(s.note.clone()),
            ),
            None => hard_check(
                Criterion::Soundness,
                None,
                target,
                None,
                Some(SOUNDNESS_UNKNOWN.into()),
            ),
        });
    }
    if let Some(t) = k.horse_height_m {
        checks.push(match c.height_m {
            Some(h) => hard_check(Criterion::HorseHeightM, Some(h), t, Some(true), None),
            None => hard_check(
                Criterion::HorseHeightM,
                None,
                t,
                None,
                Some("height unknown: record the horse's height at the withers".into()),
            ),
        });
    }
    let (confidence, confidence_note) = Confidence::of(p.source, p.own_trials);
    let meets_all_targets = checks.iter().all(|c| c.hard || c.pass == Some(true));
    let headline = headline(c, k, &checks, confidence, &confidence_note);
    let bands = HorseBands::of(p.dynamic_load_factor, p.range_n, p.load_kg);
    MatchItem {
        horse: horse_ref(c),
        fit: Some(fit),
        score,
        predicted: r,
        checks,
        source: p.source,
        confidence,
        confidence_note,
        bands,
        intensity: bands.map(|b| b.word()),
        herd_position: herd.position(p.dynamic_load_factor),
        meets_all_targets,
        headline,
    }
}
