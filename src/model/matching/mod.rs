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
//! target that it misses by `d` (0 inside),
//!
//! ```text
//! tolerance        t = 5 % of the bound missed       (0.05 for a bound of 0)
//! closeness        c = 1 / (1 + d / t)              (1 inside; ½ one tolerance outside)
//! score = (targets met + c of the worst miss) / targets given
//!                                                   (1 with no targets; no miss: met / n)
//! share of a met target  = 1 / n; of a missed one = c_worst / (misses · n)
//!                                                   (the shares add up to the score)
//! ```
//!
//! So a horse that meets more targets always scores higher than one that meets fewer
//! (`met / n ≤ score < (met + 1) / n`), and a horse whose worst miss lies beyond its
//! tolerance (c < ½) scores below `(n − ½) / n`, at most 87.5 % with the four targets
//! there are. The verdict ([`Fit`]): *fits* when it meets every target (every horse that
//! passes the rules, with no targets); *fits partly* when it misses a target but meets
//! another, or misses each only within its tolerance; *does not fit* when it meets none
//! and misses one by more than its tolerance. The score orders the verdicts too: fits is
//! 1, fits partly at least ½ / n, does not fit below it.
//!
//! Ties are broken by the confidence of the source (fitted, then breed_mass, then
//! breed_template), then by the heavier horse (the wider margin on the load limit), then
//! by horse id, so that the answer is deterministic and does not depend on the order of
//! the candidates.
//!
//! # What the answer says besides the score
//!
//! - Each ranked horse's verdict, its intensity word from fixed thresholds and its place
//!   among the herd ([`super::bands`]), its [`Confidence`] with the reason in words, and a
//!   headline that says "misses" (by how much, just or well outside) whenever a soft target
//!   is missed (a score of 0.9996 is not a full score, however it rounds).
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
pub use criteria::{total_score, TOLERANCE};
pub use needs::{Needs, TargetIn};
pub use rank::{rank, rank_with};
pub use types::{
    own_trials, Check, Excluded, Fit, HorseCandidate, HorseRef, MatchItem, Nearest,
    PredictedNumbers, Ranking, Reason, ReasonCount, NEAREST,
};
