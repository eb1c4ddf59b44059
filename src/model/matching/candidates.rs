//! The candidates packed for ranking: sorted by horse id, with the few figures the hard
//! rules and the score read kept apart from the full records, the distinct breeds, and
//! the herd's load factors (for a horse's place among them), all built once when the
//! candidates are loaded.

use super::criteria::{soundness_unknown, unsound};
use super::HorseCandidate;
use crate::model::bands::{Herd, HerdPosition, HorseBands};
use crate::model::prediction::PredictionSource;

/// Candidates ready to rank: in horse-id order (so that ties break by position), with the
/// few figures that the hard criteria and the score read packed apart, so that the pass
/// over every horse reads 56 bytes a horse rather than its whole record. Built once when
/// the candidates are loaded, not per request.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Candidates {
    pub(super) list: Vec<HorseCandidate>,
    pub(super) keys: Vec<Key>,
    pub(super) texts: Vec<Texts>,
    /// The distinct breed keys; [`Key::breed`] indexes them.
    pub(super) breeds: Vec<String>,
    /// The load factors of every horse with a prediction, and of those not of the demo.
    herd: Herd,
    herd_without_demo: Herd,
}

/// A candidate's figures as the exclusion messages write them (`{}` of the mass and height).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Texts {
    pub(super) mass: String,
    pub(super) height: String,
}

/// What [`rank`](super::rank)'s pass over every horse reads of one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Key {
    pub(super) mass_kg: f64,
    /// NaN when unknown.
    pub(super) height_m: f64,
    pub(super) dynamic_load_factor: f64,
    pub(super) range_n: f64,
    pub(super) load_kg: f64,
    pub(super) stride_frequency_hz: f64,
    pub(super) breed: u32,
    /// `None`: nothing predicted.
    pub(super) source: Option<PredictionSource>,
    pub(super) unsound: bool,
    pub(super) sound_unknown: bool,
    pub(super) demo: bool,
}

impl Candidates {
    /// Sort `list` by horse id and pack its keys.
    pub fn new(mut list: Vec<HorseCandidate>) -> Self {
        list.sort_by(|a, b| a.horse_id.cmp(&b.horse_id));
        let mut breeds: Vec<String> = list.iter().map(|c| c.breed_key.clone()).collect();
        breeds.sort();
        breeds.dedup();
        let keys = list
            .iter()
            .map(|c| {
                let breed = breeds
                    .binary_search(&c.breed_key)
                    .expect("every breed key is listed") as u32;
                let p = c.prediction.as_ref();
                Key {
                    mass_kg: c.mass_kg,
                    height_m: c.height_m.unwrap_or(f64::NAN),
                    dynamic_load_factor: p.map_or(f64::NAN, |p| p.dynamic_load_factor),
                    range_n: p.map_or(f64::NAN, |p| p.range_n),
                    load_kg: p.map_or(f64::NAN, |p| p.load_kg),
                    stride_frequency_hz: p.map_or(f64::NAN, |p| p.stride_frequency_hz),
                    breed,
                    source: p.map(|p| p.source),
                    unsound: unsound(c),
                    sound_unknown: soundness_unknown(c),
                    demo: c.demo,
                }
            })
            .collect();
        let texts = list
            .iter()
            .map(|c| Texts {
                mass: c.mass_kg.to_string(),
                height: c.height_m.map(|h| h.to_string()).unwrap_or_default(),
            })
            .collect();
        let herd_of = |with_demo: bool| {
            Herd::of(
                list.iter()
                    .filter(|c| with_demo || !c.demo)
                    .filter_map(|c| c.prediction.as_ref())
                    .map(|p| p.dynamic_load_factor),
            )
        };
        let herd = herd_of(true);
        let herd_without_demo = herd_of(false);
        Candidates {
            list,
            keys,
            texts,
            breeds,
            herd,
            herd_without_demo,
        }
    }

    /// The load factors of every horse with a prediction (or, `without_demo`, of those
    /// not of the demo set).
    pub fn herd(&self, without_demo: bool) -> &Herd {
        if without_demo {
            &self.herd_without_demo
        } else {
            &self.herd
        }
    }

    /// The intensity of one horse (fixed thresholds); `None` without a prediction.
    pub fn bands_of(&self, c: &HorseCandidate) -> Option<HorseBands> {
        let p = c.prediction.as_ref()?;
        HorseBands::of(p.dynamic_load_factor, p.range_n, p.load_kg)
    }

    /// The place of one horse among the whole herd; `None` without a prediction or
    /// another horse with one.
    pub fn position_of(&self, c: &HorseCandidate) -> Option<HerdPosition> {
        self.herd
            .position(c.prediction.as_ref()?.dynamic_load_factor)
    }

    /// The candidates, by horse id.
    pub fn as_slice(&self) -> &[HorseCandidate] {
        &self.list
    }
}
