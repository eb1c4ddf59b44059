//! Matching in words: each criterion, value and target as a therapist reads it, the
//! one-sentence headline of a ranked horse, and the reasons an excluded horse is given
//! (the request's parts of them written once per request).

use super::candidates::Texts;
use super::criteria::{load_ratio, soundness_unknown, too_heavy, unsound};
use super::{source_words, Check, Confidence, Criteria, Criterion, HorseCandidate, Reason, Target};

impl Criterion {
    /// The criterion in a therapist's words.
    pub fn words(self) -> &'static str {
        match self {
            Criterion::Prediction => "a prediction",
            Criterion::LoadRatio => "rider-to-horse weight",
            Criterion::Breed => "breed",
            Criterion::Source => "where the prediction comes from",
            Criterion::Soundness => "soundness",
            Criterion::HorseHeightM => "horse height",
            Criterion::Demo => "demo horse",
            Criterion::PeakForceN => "peak back force",
            Criterion::RangeN => "force range",
            Criterion::DynamicLoadFactor => "dynamic load factor",
            Criterion::StrideFrequencyHz => "stride frequency",
        }
    }

    /// A value of this criterion in words with its unit (forces to the newton; a dynamic
    /// load factor with how far its peak lies above the weight: "1.18, 18 % above the
    /// weight").
    pub fn value_words(self, v: f64) -> String {
        match self {
            Criterion::DynamicLoadFactor => {
                format!("{v:.2} ({:.0} % above the weight)", (v - 1.0) * 100.0)
            }
            Criterion::PeakForceN | Criterion::RangeN => format!("{v:.0} N"),
            Criterion::StrideFrequencyHz => format!("{v:.2} per second"),
            Criterion::HorseHeightM => format!("{v:.2} m"),
            _ => format!("{v:.2}"),
        }
    }

    /// How far a value misses a target, in words with its unit (a load factor's in points
    /// of the weight: "0.03, 3 % of the weight").
    pub fn difference_words(self, d: f64) -> String {
        match self {
            Criterion::DynamicLoadFactor => {
                format!("{d:.2} ({:.0} % of the weight)", d * 100.0)
            }
            c => c.value_words(d),
        }
    }

    /// A target of this criterion in words ("between 1.10 and 1.25", "at most 600 N").
    pub fn target_words(self, t: &Target) -> String {
        if self == Criterion::DynamicLoadFactor {
            let pct = |v: f64| format!("{:.0} %", (v - 1.0) * 100.0);
            return match (t.min, t.max) {
                (Some(a), Some(b)) => format!(
                    "between {a:.2} and {b:.2} ({} to {} above the weight)",
                    pct(a),
                    pct(b)
                ),
                (Some(a), None) => format!("at least {a:.2} ({} above the weight)", pct(a)),
                (None, Some(b)) => format!("at most {b:.2} ({} above the weight)", pct(b)),
                (None, None) => "any".into(),
            };
        }
        match (t.min, t.max) {
            (Some(a), Some(b)) => format!(
                "between {} and {}",
                self.value_words(a),
                self.value_words(b)
            ),
            (Some(a), None) => format!("at least {}", self.value_words(a)),
            (None, Some(b)) => format!("at most {}", self.value_words(b)),
            (None, None) => "any".into(),
        }
    }
}

/// The one-sentence verdict of a ranked horse: the targets it misses (never "meets" with
/// a miss), else that it meets them all, then every caution the therapist should read.
pub(super) fn headline(
    c: &HorseCandidate,
    k: &Criteria,
    checks: &[Check],
    confidence: Confidence,
    note: &str,
) -> String {
    let missed: Vec<&Check> = checks
        .iter()
        .filter(|c| !c.hard && c.pass == Some(false))
        .collect();
    let soft = checks.iter().filter(|c| !c.hard).count();
    let mut h = match missed.as_slice() {
        [] if soft == 0 => NO_TARGETS.to_string(),
        [] => "Meets every target".to_string(),
        [first, rest @ ..] => {
            let mut m = format!(
                "Misses the {} target{}: {} for this rider, wanted {}",
                first.criterion.words(),
                miss_words(first),
                first
                    .value
                    .map_or("unknown".into(), |v| first.criterion.value_words(v)),
                first.criterion.target_words(&first.target)
            );
            if !rest.is_empty() {
                let names: Vec<String> = rest
                    .iter()
                    .map(|c| {
                        format!(
                            "{}{}, wanted {}",
                            c.criterion.words(),
                            miss_words(c),
                            c.criterion.target_words(&c.target)
                        )
                    })
                    .collect();
                m.push_str(&format!("; also misses {}", names.join(" and ")));
            }
            m
        }
    };
    if confidence != Confidence::High {
        let word = match confidence {
            Confidence::Moderate => "Moderate",
            _ => "Low",
        };
        h.push_str(&format!(". {word} confidence: {note}"));
    }
    if !k.require_sound {
        if unsound(c) {
            h.push_str(
                ". Flagged possibly unsound: its left and right legs load the ground unevenly",
            );
        } else if soundness_unknown(c) {
            h.push_str(". Soundness not checked yet: no left and right trials");
        }
    }
    if c.demo {
        h.push_str(". A demo horse: made-up data, not a horse of this centre");
    }
    h.push('.');
    h
}

/// The headline of a ranked horse when no therapy target is given.
pub(super) const NO_TARGETS: &str = "No therapy targets given, so every horse that passes the safety rules fits: ranked by how far its prediction can be trusted, then the heavier horse first (the rider is a smaller share of its mass)";

impl Check {
    /// How far a missed check misses, in words: "by 12 N, just outside it" (within its
    /// tolerance) or "by 40 N, well outside it"; `None` for a check that is not a miss.
    pub fn miss_words(&self) -> Option<String> {
        let (d, t) = self.missed_by.zip(self.tolerance)?;
        let how = if d <= t {
            "just outside"
        } else {
            "well outside"
        };
        Some(format!(
            "by {}, {how} it",
            self.criterion.difference_words(d)
        ))
    }
}

/// [`Check::miss_words`] after a space, or nothing, to follow a criterion's name.
fn miss_words(c: &Check) -> String {
    c.miss_words().map(|w| format!(" {w}")).unwrap_or_default()
}

fn fmt_target(t: &Target) -> String {
    match (t.min, t.max) {
        (Some(a), Some(b)) => format!("{a}–{b}"),
        (Some(a), None) => format!("at least {a}"),
        (None, Some(b)) => format!("at most {b}"),
        (None, None) => "any".into(),
    }
}

/// The parts of the exclusion messages that depend only on the request, written once per
/// request (float formatting is most of what writing the reasons costs).
pub(super) struct ReasonTexts {
    /// `the rider (70 kg) is `
    load_prefix: String,
    /// ` kg), above the allowed 0.2`
    load_suffix: String,
    /// ` m is outside the requested at most 1.65 m`
    height_suffix: String,
}

impl ReasonTexts {
    pub(super) fn new(k: &Criteria) -> Self {
        ReasonTexts {
            load_prefix: format!("the rider ({} kg) is ", k.rider_mass_kg),
            load_suffix: format!(" kg), above the allowed {}", k.max_load_ratio),
            height_suffix: k
                .horse_height_m
                .map(|t| format!(" m is outside the requested {} m", fmt_target(&t)))
                .unwrap_or_default(),
        }
    }
}

/// `{:.3}` of a non-negative ratio, by integer arithmetic (the float formatter is slow).
fn fixed3(v: f64) -> String {
    if !(v.is_finite() && (0.0..1e12).contains(&v)) {
        return format!("{v:.3}");
    }
    let m = (v * 1000.0).round() as u64;
    format!("{}.{:03}", m / 1000, m % 1000)
}

/// Why a horse whose soundness is unknown is excluded while soundness is required.
pub(super) const SOUNDNESS_UNKNOWN: &str = "soundness unknown: no left and right trials yet, so the symmetry of its steps cannot be checked; record a left and a right trial at the walk";

/// Every hard criterion `c` fails, in words. `texts`: the candidate's display texts.
pub(super) fn reasons(
    c: &HorseCandidate,
    texts: &Texts,
    k: &Criteria,
    rt: &ReasonTexts,
) -> Vec<Reason> {
    let mut out = Vec::with_capacity(2);
    let mut push = |criterion, message: String| out.push(Reason { criterion, message });
    if c.prediction.is_none() {
        push(Criterion::Prediction, "nothing is predicted for this horse yet: upload a walk trial with kinematics for it or for its breed".into());
    }
    let ratio = load_ratio(c, k);
    if too_heavy(ratio, k.max_load_ratio) {
        let ratio = fixed3(ratio);
        let mut m = String::with_capacity(
            rt.load_prefix.len() + ratio.len() + 24 + texts.mass.len() + rt.load_suffix.len(),
        );
        m.push_str(&rt.load_prefix);
        m.push_str(&ratio);
        m.push_str(" of the horse's mass (");
        m.push_str(&texts.mass);
        m.push_str(&rt.load_suffix);
        push(Criterion::LoadRatio, m);
    }
    if let Some(b) = &k.breed_keys {
        if !b.contains(&c.breed_key) {
            push(
                Criterion::Breed,
                format!("its breed, {}, is not among the breeds asked for", c.breed),
            );
        }
    }
    if let (Some(s), Some(p)) = (&k.sources, &c.prediction) {
        if !s.contains(&p.source) {
            push(
                Criterion::Source,
                format!(
                    "its prediction is {}, which was not asked for",
                    source_words(p.source)
                ),
            );
        }
    }
    if k.require_sound && unsound(c) {
        let s = c.symmetry.as_ref().expect("unsound implies a symmetry");
        push(Criterion::Soundness, s.note.clone());
    } else if k.require_sound && soundness_unknown(c) {
        push(Criterion::Soundness, SOUNDNESS_UNKNOWN.into());
    }
    if let (Some(t), Some(h)) = (&k.horse_height_m, c.height_m) {
        if !t.contains(h) {
            let mut m = String::with_capacity(7 + texts.height.len() + rt.height_suffix.len());
            m.push_str("height ");
            m.push_str(&texts.height);
            m.push_str(&rt.height_suffix);
            push(Criterion::HorseHeightM, m);
        }
    }
    if k.exclude_demo && c.demo {
        push(
            Criterion::Demo,
            "a demo horse (made-up data), and the demo horses were left out".into(),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed3_rounds_to_three_decimals_like_the_formatter() {
        for v in [0.0, 0.1236, 0.2, 1.5, 0.9995, 12.3456] {
            assert_eq!(fixed3(v), format!("{v:.3}"), "{v}");
        }
        // 70 kg on 350 kg is 0.2 exactly.
        assert_eq!(fixed3(70.0 / 350.0), "0.200");
        assert_eq!(fixed3(f64::NAN), "NaN");
    }

    #[test]
    fn targets_read_as_words_with_their_units() {
        let both = Target {
            min: Some(1.1),
            max: Some(1.25),
        };
        // A load factor also says how far the peak lies above the weight: 1.10 is 10 %.
        assert_eq!(
            Criterion::DynamicLoadFactor.target_words(&both),
            "between 1.10 and 1.25 (10 % to 25 % above the weight)"
        );
        assert_eq!(
            Criterion::DynamicLoadFactor.value_words(1.18),
            "1.18 (18 % above the weight)"
        );
        assert_eq!(
            Criterion::DynamicLoadFactor.difference_words(0.03),
            "0.03 (3 % of the weight)"
        );
        let at_most = Target {
            min: None,
            max: Some(600.0),
        };
        assert_eq!(
            Criterion::PeakForceN.target_words(&at_most),
            "at most 600 N"
        );
        assert_eq!(fmt_target(&at_most), "at most 600");
        assert_eq!(
            Criterion::StrideFrequencyHz.value_words(0.875),
            "0.88 per second"
        );
    }
}
