//! Plausible input: for each number a person types (a horse's mass, height and age, a
//! rider's mass and height, a session's length), its unit, its hard range and its usual
//! range, in one table (docs/plausible-input.md, which gives each number's source).
//!
//! A value outside the hard range is refused (422). A value inside the hard range but
//! outside the usual one is refused too, with a problem that says so, unless the body
//! confirms it (`confirm_unusual: true`; on a page, the box "Yes, this value is right").
//! Both bounds of both ranges are inclusive.

use crate::problem::Problem;

/// One number a person types: what it is, its unit and its two ranges.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plausible {
    /// The field's name in the bodies and forms (`mass_kg`).
    pub field: &'static str,
    /// What has this number, as in "the lightest horse" (`horse`, `rider`, `session`).
    pub subject: &'static str,
    /// The quantity in words (`mass`, `height at the withers`).
    pub quantity: &'static str,
    /// The unit, as written after a number (`kg`).
    pub unit: &'static str,
    /// The words for the low and the high end of the hard range (`lightest`, `heaviest`).
    pub ends: (&'static str, &'static str),
    /// Outside: refused.
    pub hard: (f64, f64),
    /// Outside (but inside `hard`): accepted only when confirmed.
    pub usual: (f64, f64),
}

/// The phrase every "unusual" problem carries, so that a page can tell it from a refusal
/// and offer the confirmation box ([`asks_confirmation`]).
pub const CONFIRM_HINT: &str = "if it is right, send `confirm_unusual: true`";

/// A horse's body mass, kg. Hard: 25 kg (Thumbelina, the smallest horse on record, about
/// 26 kg) to 1,500 kg (the service's earlier bound, stricter than Sampson's 1,524 kg).
/// Usual: 150 kg (a Shetland pony) to 1,100 kg (a Shire stallion).
pub const HORSE_MASS_KG: Plausible = Plausible {
    field: "mass_kg",
    subject: "horse",
    quantity: "mass",
    unit: "kg",
    ends: ("lightest", "heaviest"),
    hard: (25.0, 1500.0),
    usual: (150.0, 1100.0),
};

/// A horse's height at the withers, m. Hard: 0.40 m (Thumbelina, 0.43 m) to 2.25 m
/// (Sampson, 2.19 m). Usual: 0.95 m (a Shetland pony) to 1.90 m (a tall draught horse).
pub const HORSE_HEIGHT_M: Plausible = Plausible {
    field: "height_m",
    subject: "horse",
    quantity: "height at the withers",
    unit: "m",
    ends: ("shortest", "tallest"),
    hard: (0.40, 2.25),
    usual: (0.95, 1.90),
};

/// A horse's age, years. Hard: 0 to 60 (the service's earlier bound, stricter than Old
/// Billy's 62 years). Usual: 2 (ridden in therapy) to 32.
pub const HORSE_AGE_YEARS: Plausible = Plausible {
    field: "age_years",
    subject: "horse",
    quantity: "age",
    unit: "years",
    ends: ("youngest", "oldest"),
    hard: (0.0, 60.0),
    usual: (2.0, 32.0),
};

/// A rider's body mass, kg. Hard: 8 to 250 kg. Usual: 12 kg (a two-year-old, WHO growth
/// charts) to 150 kg.
pub const RIDER_MASS_KG: Plausible = Plausible {
    field: "mass_kg",
    subject: "rider",
    quantity: "mass",
    unit: "kg",
    ends: ("lightest", "heaviest"),
    hard: (8.0, 250.0),
    usual: (12.0, 150.0),
};

/// A rider's height, m. Hard: 0.60 to 2.50 m. Usual: 0.85 m (a two-year-old) to 2.05 m.
pub const RIDER_HEIGHT_M: Plausible = Plausible {
    field: "height_m",
    subject: "rider",
    quantity: "height",
    unit: "m",
    ends: ("shortest", "tallest"),
    hard: (0.60, 2.50),
    usual: (0.85, 2.05),
};

/// A session's length, minutes. Hard: 1 to 600 (ten hours: a typing mistake beyond).
/// Usual: 5 to 90 (a therapy session is about half an hour).
pub const SESSION_MINUTES: Plausible = Plausible {
    field: "minutes",
    subject: "session",
    quantity: "length",
    unit: "minutes",
    ends: ("shortest", "longest"),
    hard: (1.0, 600.0),
    usual: (5.0, 90.0),
};

/// Every row of the table.
pub const TABLE: [Plausible; 6] = [
    HORSE_MASS_KG,
    HORSE_HEIGHT_M,
    HORSE_AGE_YEARS,
    RIDER_MASS_KG,
    RIDER_HEIGHT_M,
    SESSION_MINUTES,
];

/// A number as people write it: `1500`, `0.4`, `1,100`.
fn num(v: f64) -> String {
    let s = format!("{v}");
    let (int, frac) = s.split_once('.').unwrap_or((&s, ""));
    let (sign, digits) = int.strip_prefix('-').map_or(("", int), |d| ("-", d));
    let mut grouped = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            grouped.push(',');
        }
        grouped.push(c);
    }
    if frac.is_empty() {
        format!("{sign}{grouped}")
    } else {
        format!("{sign}{grouped}.{frac}")
    }
}

impl Plausible {
    /// The usual range in words, for a form's help: "usually 150 to 1,100 kg".
    pub fn usual_words(&self) -> String {
        let (low, high) = self.usual;
        format!("usually {} to {} {}", num(low), num(high), self.unit)
    }

    /// The hard range in words: "25 to 1,500 kg".
    pub fn hard_words(&self) -> String {
        let (low, high) = self.hard;
        format!("{} to {} {}", num(low), num(high), self.unit)
    }

    /// The refusal of a value outside the hard range, or `None` when it is inside.
    pub fn refusal(&self, v: f64) -> Option<Problem> {
        let (low, high) = self.hard;
        let (fewest, most) = self.ends;
        let (subject, unit) = (self.subject, self.unit);
        let fix = format!("give the {} in {unit}", self.quantity);
        let message = if !v.is_finite() {
            format!("is not a number: {fix}, from {}", self.hard_words())
        } else if v < low {
            format!(
                "{} {unit} is below the {fewest} {subject} this service accepts, {} {unit}: {fix}",
                num(v),
                num(low)
            )
        } else if v > high {
            format!(
                "{} {unit} is above the {most} {subject} this service accepts, {} {unit}: {fix}",
                num(v),
                num(high)
            )
        } else {
            return None;
        };
        Some(self.problem(message))
    }

    /// The problem of a value inside the hard range but outside the usual one, or `None`.
    pub fn unusual(&self, v: f64) -> Option<Problem> {
        let (low, high) = self.usual;
        if self.refusal(v).is_some() || (low..=high).contains(&v) {
            return None;
        }
        Some(self.problem(format!(
            "{} {} is an unusual {} for a {} (usually {} to {} {}): check it, and {CONFIRM_HINT}",
            num(v),
            self.unit,
            self.quantity,
            self.subject,
            num(low),
            num(high),
            self.unit
        )))
    }

    /// The problem with `v`, if any: a refusal, or, unless `confirmed`, its unusualness.
    pub fn check(&self, v: f64, confirmed: bool) -> Option<Problem> {
        self.refusal(v)
            .or_else(|| if confirmed { None } else { self.unusual(v) })
    }

    fn problem(&self, message: String) -> Problem {
        Problem {
            field: Some(self.field.to_string()),
            column: None,
            line: None,
            message,
        }
    }
}

/// Whether `p` is an "unusual value" problem, which a confirmation answers.
pub fn asks_confirmation(p: &Problem) -> bool {
    p.message.contains(CONFIRM_HINT)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_usual_range_lies_inside_its_hard_range_and_every_bound_is_finite() {
        for row in TABLE {
            let (hl, hh) = row.hard;
            let (ul, uh) = row.usual;
            for b in [hl, hh, ul, uh] {
                assert!(b.is_finite(), "{}: {b}", row.field);
            }
            assert!(hl <= ul && ul < uh && uh <= hh, "{row:?}");
        }
    }

    #[test]
    fn a_five_kg_horse_is_refused_in_words_and_a_120_kg_one_asks_for_confirmation() {
        let p = HORSE_MASS_KG.check(5.0, true).unwrap();
        assert_eq!(p.field.as_deref(), Some("mass_kg"));
        assert_eq!(
            p.message,
            "5 kg is below the lightest horse this service accepts, 25 kg: give the mass in kg"
        );
        assert!(!asks_confirmation(&p));
        let p = HORSE_MASS_KG.check(120.0, false).unwrap();
        assert!(asks_confirmation(&p), "{p}");
        assert!(p.message.contains("150 to 1,100 kg"), "{p}");
        assert_eq!(HORSE_MASS_KG.check(120.0, true), None);
        assert_eq!(HORSE_MASS_KG.check(520.0, false), None);
        assert!(HORSE_MASS_KG.check(f64::NAN, true).is_some());
        assert!(HORSE_MASS_KG
            .check(1600.0, true)
            .unwrap()
            .message
            .contains("above the heaviest horse this service accepts, 1,500 kg"));
    }

    #[test]
    fn the_bounds_themselves_are_inside() {
        for row in TABLE {
            for b in [row.hard.0, row.hard.1] {
                assert_eq!(row.refusal(b), None, "{}: {b}", row.field);
            }
            for b in [row.usual.0, row.usual.1] {
                assert_eq!(row.check(b, false), None, "{}: {b}", row.field);
            }
        }
    }
}
