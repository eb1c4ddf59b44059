//! Horse–rider matching (docs/api.md#matching): hard criteria that exclude a horse, with
//! the reasons, and soft targets that rank the others by a score a therapist can read.
//!
//! Pure and cheap: one pass over the candidates without allocation decides who is ranked
//! and with what score; only the returned top `limit` and the excluded horses get their
//! checks and reasons written out. O(n) plus O(k log k) for the `k` returned (a partial
//! selection), so 10,000 candidates take well under a millisecond.
//!
//! # Hard criteria (exclude; every failed one is listed)
//!
//! - `prediction`: a horse with nothing predicted yet cannot be matched.
//! - `load_ratio`: rider mass / horse mass above `max_load_ratio` (default 0.20).
//! - `breed`: the horse's breed key is not among the requested breeds.
//! - `source`: its prediction's source is not among the allowed ones.
//! - `soundness` (when `require_sound`, the default): its GRF symmetry index is above 5 %,
//!   or it is unknown (no left and right trials yet). A therapist who asks for sound horses
//!   must not get a horse nobody has checked; the reason says what to record.
//! - `demo` (when `exclude_demo`): a horse of the demo set.
//! - `horse_height_m`: its height is outside the requested range. Treated as hard because
//!   a therapist chooses the height for mounting (ramp, hoist) and for the side walkers'
//!   reach, which no other quality makes up for.
//!
//! An unknown height does not exclude: a horse without a recorded height is ranked, and
//! its check says `pass: null` with what to do (measuring a height takes a minute).
//! Unknown soundness does exclude while soundness is required (above): a possibly lame
//! horse is a risk to the rider, and only a left and a right trial can rule it out.
//!
//! # Soft targets (rank)
//!
//! `peak_force_n`, `range_n`, `dynamic_load_factor` and `stride_frequency_hz`, each an
//! optional `{min, max}`. Forces are for THIS rider (docs/model.md#rider-scaling, linear in the load):
//! `peak = DLF · m_r · g`, `range = range_at_load · m_r / load`. For a value `v` and a
//! target with distance `d` outside it (0 inside),
//!
//! ```text
//! criterion score  c = 1 / (1 + d / w)        (1 inside; ½ one width outside)
//! w = max − min when both are given and differ, else |the bound that is missed|
//!     (else 1, for a bound of 0)
//! score = mean of c over the targets given    (equal weights; 1, with no shares, when
//!                                              no target is given)
//! share = c / (number of targets)             (the shares add up to the score)
//! ```
//!
//! Ties are broken by the confidence of the source (fitted, then breed_mass, then
//! breed_template), then by horse id, so that the answer is deterministic and does not
//! depend on the order of the candidates.
//!
//! # What the answer says besides the score
//!
//! - Each ranked horse's herd bands ([`super::bands`]), its [`Confidence`] with the reason
//!   in words, and a headline that says "misses" whenever a soft target is missed (a score
//!   of 0.9996 is not a full score, however it rounds).
//! - The excluded horses: their total, the count per rule, and the first `excluded_limit`
//!   with their reasons (a 10,000-horse herd would otherwise answer megabytes of reasons).
//! - When no horse passes: the [`NEAREST`] nearest excluded horses, fewest broken rules
//!   first, each with the rules it breaks, so the therapist sees which rule to relax.
//!
//! # The files
//!
//! - `types.rs`: a candidate as matching sees it, and the answer's types.
//! - `criteria.rs`: the criteria, the targets, the rider's figures, the hard rules as bits
//!   and the soft targets as given.
//! - `candidates.rs`: the candidates packed for the pass over every horse.
//! - `confidence.rs`: how far a prediction can be trusted, in words.
//! - `rank.rs`: the score, the selection of the best and of the nearest, a ranked item.
//! - `words.rs`: the headline of a ranked horse and the reasons of an excluded one.

mod candidates;
mod confidence;
mod criteria;
mod needs;
mod rank;
mod types;
mod words;

pub use candidates::Candidates;
pub use confidence::{source_words, Confidence};
pub use criteria::{rider_numbers, Criteria, Criterion, RiderNumbers, Target};
pub use needs::{Needs, TargetIn};
pub use rank::{rank, rank_with};
pub use types::{
    own_trials, Check, Excluded, HorseCandidate, HorseRef, MatchItem, Nearest, PredictedNumbers,
    Ranking, Reason, ReasonCount, NEAREST,
};
