//! Properties of the ranking (proptest) over random candidates and requests: no horse that
//! breaks a hard criterion is ranked, every horse is ranked or excluded, the order of the
//! candidates does not matter, moving a metric toward its target never lowers a score, a
//! horse that meets more targets scores higher, verdicts follow the checks, and adding
//! horses changes no horse's movement word.

use std::collections::BTreeMap;

use horseback::model::bands::Intensity;
use horseback::model::matching::{Fit, HorseCandidate, MatchItem};
use horseback::model::reference::breed_key;
use horseback::model::G_M_S2;
use horseback::requests::matching::{MatchRequest, MatchResponse, Needs, TargetIn};
use proptest::prelude::*;

use super::{cand, numbers, request, run_match, t, BREEDS, SOURCES};

fn candidate() -> impl Strategy<Value = HorseCandidate> {
    let prediction =
        prop::option::weighted(0.9, (0..3usize, 0.3..2.5f64, 5.0..120.0f64, 0.6..1.1f64));
    (
        250.0..750.0f64,
        prop::option::weighted(0.8, 1.2..1.9f64),
        0..3usize,
        prediction,
        prop::option::weighted(0.7, 0.0..12.0f64),
    )
        .prop_map(|(mass, height, b, p, si)| {
            let p = p.map(|(s, dlf, range, f)| numbers(SOURCES[s], dlf, range, f));
            cand("", BREEDS[b], mass, height, p, si)
        })
}

fn candidates() -> impl Strategy<Value = Vec<HorseCandidate>> {
    prop::collection::vec(candidate(), 0..40).prop_map(|mut v| {
        for (i, c) in v.iter_mut().enumerate() {
            c.horse_id = format!("h{i:03}");
        }
        v
    })
}

fn target_in(lo: f64, hi: f64) -> impl Strategy<Value = Option<TargetIn>> {
    prop::option::of((prop::option::of(lo..hi), prop::option::of(lo..hi))).prop_map(|t| {
        t.map(|(a, b)| match (a, b) {
            (Some(a), Some(b)) => TargetIn {
                min: Some(a.min(b)),
                max: Some(a.max(b)),
            },
            (a, b) => TargetIn { min: a, max: b },
        })
    })
}

fn subset<T: Clone + std::fmt::Debug + 'static>(
    all: &'static [T],
) -> impl Strategy<Value = Option<Vec<T>>> {
    prop::option::of(prop::sample::subsequence(all.to_vec(), 1..=all.len()))
}

fn match_request() -> impl Strategy<Value = MatchRequest> {
    (
        20.0..120.0f64,
        (
            target_in(100.0, 2500.0),
            target_in(0.3, 2.5),
            target_in(10.0, 500.0),
            target_in(0.6, 1.1),
            target_in(1.2, 1.9),
        ),
        prop::option::of(0.1..0.3f64),
        subset(&BREEDS),
        prop::option::of(any::<bool>()),
        subset(&SOURCES),
    )
        .prop_map(
            |(m, (peak, dlf, range, freq, height), ratio, breeds, sound, sources)| {
                request(
                    m,
                    Needs {
                        peak_force_n: peak,
                        dynamic_load_factor: dlf,
                        range_n: range,
                        stride_frequency_hz: freq,
                        horse_height_m: height,
                        max_load_ratio: ratio,
                        breeds: breeds.map(|b| b.iter().map(|s| s.to_string()).collect()),
                        require_sound: sound,
                        sources,
                        ..Needs::default()
                    },
                )
            },
        )
}

/// The hard criteria, written out again from docs/model.md#matching and the module docs.
fn violates_a_hard_criterion(c: &HorseCandidate, req: &MatchRequest) -> bool {
    let n = &req.needs;
    let Some(p) = &c.prediction else { return true };
    let too_heavy = req.rider.mass_kg / c.mass_kg > n.max_load_ratio.unwrap_or(0.2);
    let breed = n
        .breeds
        .as_ref()
        .is_some_and(|b| !b.iter().any(|x| breed_key(x) == c.breed_key));
    let source = n.sources.as_ref().is_some_and(|s| !s.contains(&p.source));
    // Soundness required: a flagged horse, and one whose soundness is unknown.
    let lame = n.require_sound.unwrap_or(true)
        && c.symmetry
            .as_ref()
            .is_none_or(|s| s.si_max_pct.unwrap() > 5.0);
    let height = match (n.horse_height_m, c.height_m) {
        (Some(t), Some(h)) => t.min.is_some_and(|lo| h < lo) || t.max.is_some_and(|hi| h > hi),
        _ => false,
    };
    too_heavy || breed || source || lame || height
}

fn score_of(r: &MatchResponse, id: &str) -> Option<(usize, f64)> {
    r.items
        .iter()
        .position(|i| i.horse.id == id)
        .map(|k| (k, r.items[k].score))
}

proptest! {
    #[test]
    fn no_horse_that_violates_a_hard_criterion_is_ranked_and_every_exclusion_is_justified(
        cands in candidates(), req in match_request()
    ) {
        let r = run_match(&req, &cands).unwrap();
        let by_id: BTreeMap<&str, &HorseCandidate> = cands.iter().map(|c| (c.horse_id.as_str(), c)).collect();
        for item in &r.items {
            prop_assert!(!violates_a_hard_criterion(by_id[item.horse.id.as_str()], &req), "{} ranked", item.horse.id);
            prop_assert!((0.0..=1.0).contains(&item.score));
            let shares: f64 = item.checks.iter().map(|c| c.share).sum();
            if item.checks.iter().any(|c| !c.hard) {
                prop_assert!((shares - item.score).abs() < 1e-12);
            } else {
                prop_assert_eq!(item.score, 1.0, "no soft target: every ranked horse scores 1");
            }
        }
        prop_assert_eq!(r.excluded.total, r.excluded.horses.len());
        for e in &r.excluded.horses {
            prop_assert!(violates_a_hard_criterion(by_id[e.horse_id.as_str()], &req), "{} excluded", e.horse_id);
            prop_assert!(!e.reasons.is_empty());
        }
    }

    #[test]
    fn every_horse_is_ranked_or_excluded_never_both(cands in candidates(), req in match_request()) {
        let r = run_match(&req, &cands).unwrap();
        let ranked: Vec<&str> = r.items.iter().map(|i| i.horse.id.as_str()).collect();
        let excluded: Vec<&str> = r.excluded.horses.iter().map(|e| e.horse_id.as_str()).collect();
        let mut all: Vec<&str> = ranked.iter().chain(&excluded).copied().collect();
        all.sort();
        let mut expected: Vec<&str> = cands.iter().map(|c| c.horse_id.as_str()).collect();
        expected.sort();
        prop_assert_eq!(all, expected);
        prop_assert_eq!(r.ranked_total, ranked.len());
    }

    #[test]
    fn identical_requests_give_identical_answers_whatever_the_candidate_order(
        cands in candidates(), req in match_request(), seed in any::<u64>()
    ) {
        let a = run_match(&req, &cands).unwrap();
        let b = run_match(&req, &cands).unwrap();
        prop_assert_eq!(&a, &b);
        // The database may hand the candidates over in any order.
        let mut shuffled = cands.clone();
        let n = shuffled.len();
        for i in (1..n).rev() {
            shuffled.swap(i, (seed.wrapping_mul(6364136223846793005).wrapping_add(i as u64) % (i as u64 + 1)) as usize);
        }
        let c = run_match(&req, &shuffled).unwrap();
        prop_assert_eq!(&a.items, &c.items);
        let sorted = |r: &MatchResponse| {
            let mut v = r.excluded.horses.clone();
            v.sort_by(|x, y| x.horse_id.cmp(&y.horse_id));
            v
        };
        prop_assert_eq!(sorted(&a), sorted(&c));
    }

    #[test]
    fn moving_a_horses_metric_toward_its_target_never_lowers_its_score_or_its_rank(
        cands in candidates(), req in match_request(), pick in any::<prop::sample::Index>(),
        criterion in 0..4usize, lambda in 0.0..=1.0f64
    ) {
        let mut req = req;
        let m = req.rider.mass_kg;
        let n = &mut req.needs;
        // Peak force and DLF are one metric for a given rider (peak = DLF·m·g): move one
        // with the other's target removed. Give the moved criterion a target.
        let default_target = t(Some(0.9), Some(1.1));
        match criterion {
            0 => { n.dynamic_load_factor = None; n.peak_force_n = n.peak_force_n.or(t(Some(600.0), Some(900.0))); }
            1 => { n.peak_force_n = None; n.dynamic_load_factor = n.dynamic_load_factor.or(default_target); }
            2 => n.range_n = n.range_n.or(t(Some(100.0), Some(200.0))),
            _ => n.stride_frequency_hz = n.stride_frequency_hz.or(t(Some(0.8), Some(0.9))),
        }
        let before = run_match(&req, &cands).unwrap();
        prop_assume!(!before.items.is_empty());
        let id = before.items[pick.index(before.items.len())].horse.id.clone();
        let (rank0, score0) = score_of(&before, &id).unwrap();

        let mut moved = cands.clone();
        let c = moved.iter_mut().find(|c| c.horse_id == id).unwrap();
        let p = c.prediction.as_mut().unwrap();
        let toward = |v: f64, t: TargetIn| {
            let goal = match (t.min, t.max) {
                (Some(lo), _) if v < lo => lo,
                (_, Some(hi)) if v > hi => hi,
                _ => v,
            };
            v + lambda * (goal - v)
        };
        let scale = m / p.load_kg; // rider force per force at the prediction's load
        match criterion {
            0 => {
                let peak = toward(p.dynamic_load_factor * m * G_M_S2, req.needs.peak_force_n.unwrap());
                p.dynamic_load_factor = peak / (m * G_M_S2);
            }
            1 => p.dynamic_load_factor = toward(p.dynamic_load_factor, req.needs.dynamic_load_factor.unwrap()),
            2 => p.range_n = toward(p.range_n * scale, req.needs.range_n.unwrap()) / scale,
            _ => p.stride_frequency_hz = toward(p.stride_frequency_hz, req.needs.stride_frequency_hz.unwrap()),
        }
        let after = run_match(&req, &moved).unwrap();
        let (rank1, score1) = score_of(&after, &id).unwrap();
        // Division and multiplication by the rider's scale can cost an ulp either way.
        prop_assert!(score1 >= score0 - 1e-12, "score {score0} → {score1}");
        if score1 >= score0 {
            prop_assert!(rank1 <= rank0, "rank {rank0} → {rank1}");
        }
    }
}

/// The soft targets a ranked horse meets.
fn targets_met(m: &MatchItem) -> usize {
    m.checks
        .iter()
        .filter(|c| !c.hard && c.pass == Some(true))
        .count()
}

/// Whether a ranked horse misses a soft target by more than its tolerance.
fn misses_beyond_tolerance(m: &MatchItem) -> bool {
    m.checks
        .iter()
        .any(|c| !c.hard && matches!((c.missed_by, c.tolerance), (Some(d), Some(t)) if d > t))
}

proptest! {
    /// docs/model.md#matching: a horse that meets more of the rider's targets always scores
    /// higher; a miss by more than its tolerance keeps a score below 90 %; the verdict
    /// follows the checks (written out again here); the list runs fits, fits partly, does
    /// not fit.
    #[test]
    fn a_horse_that_meets_more_targets_scores_higher_and_a_clear_miss_stays_below_90(
        cands in candidates(), req in match_request()
    ) {
        let r = run_match(&req, &cands).unwrap();
        for a in &r.items {
            for b in &r.items {
                if targets_met(a) > targets_met(b) {
                    prop_assert!(a.score > b.score, "{} meets more than {} but scores {} ≤ {}",
                        a.horse.id, b.horse.id, a.score, b.score);
                }
            }
            if misses_beyond_tolerance(a) {
                prop_assert!(a.score < 0.9, "{}: {}", a.horse.id, a.score);
            }
            let soft = a.checks.iter().filter(|c| !c.hard).count();
            let expected = if targets_met(a) == soft {
                Fit::Fits
            } else if targets_met(a) > 0 || !misses_beyond_tolerance(a) {
                Fit::FitsPartly
            } else {
                Fit::DoesNotFit
            };
            prop_assert_eq!(a.fit, Some(expected));
            prop_assert_eq!(a.meets_all_targets, expected == Fit::Fits);
        }
        let verdicts: Vec<Fit> = r.items.iter().map(|m| m.fit.unwrap()).collect();
        prop_assert!(verdicts.windows(2).all(|w| w[0] <= w[1]), "{verdicts:?}");
    }

    /// With no target beyond the safety rules, every horse that passes them fits with a
    /// full score, and the headline says why they are in this order.
    #[test]
    fn with_no_targets_every_safe_horse_fits(cands in candidates(), req in match_request()) {
        let mut req = req;
        let n = &mut req.needs;
        (n.peak_force_n, n.dynamic_load_factor, n.range_n, n.stride_frequency_hz) = (None, None, None, None);
        let r = run_match(&req, &cands).unwrap();
        for m in &r.items {
            prop_assert_eq!(m.fit, Some(Fit::Fits));
            prop_assert_eq!(m.score, 1.0);
            prop_assert!(m.headline.contains("every horse that passes the safety rules fits"), "{}", m.headline);
        }
        // Ordered by trust, then the heavier horse first.
        for w in r.items.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            prop_assert!(a.source.rank() <= b.source.rank());
            if a.source == b.source {
                prop_assert!(a.horse.mass_kg >= b.horse.mass_kg, "{} before {}", a.horse.mass_kg, b.horse.mass_kg);
            }
        }
    }

    /// A horse's movement word does not change when other horses are added to the herd.
    #[test]
    fn adding_horses_changes_no_horse_s_movement_word(
        cands in candidates(), more in candidates(), req in match_request()
    ) {
        let words = |r: &MatchResponse| -> BTreeMap<String, Option<Intensity>> {
            r.items.iter().map(|m| (m.horse.id.clone(), m.intensity)).collect()
        };
        let before = words(&run_match(&req, &cands).unwrap());
        let mut bigger = cands.clone();
        bigger.extend(more.into_iter().map(|mut c| { c.horse_id = format!("new-{}", c.horse_id); c }));
        let mut req = req;
        req.limit = Some(500);
        let after = words(&run_match(&req, &bigger).unwrap());
        for (id, w) in &before {
            prop_assert!(w.is_some());
            prop_assert_eq!(after.get(id), Some(w), "{}", id);
        }
    }
}
