//! The force axis's scale: "nice" ticks in steps of 1, 2 or 5 times a power of ten
//! ([`nice_ticks`]), the top of a common axis that is itself a tick ([`nice_ceiling`]),
//! and tick labels with the decimals the step needs.

/// Axis ticks covering `[lo, hi]`: multiples of a step of 1, 2 or 5 × 10ⁿ chosen so that
/// about five intervals span the range; only ticks inside the range (within rounding) are
/// returned. Empty when the range is not finite or not increasing.
pub fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let Some(step) = nice_step(lo, hi) else {
        return Vec::new();
    };
    let eps = step * 1e-9;
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last)
        .map(|k| k as f64 * step)
        .filter(|v| *v >= lo - eps && *v <= hi + eps)
        .map(|v| if v.abs() < eps { 0.0 } else { v })
        .collect()
}

pub(super) fn nice_step(lo: f64, hi: f64) -> Option<f64> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return None;
    }
    let raw = (hi - lo) / 5.0;
    let magnitude = 10f64.powf(raw.log10().floor());
    let norm = raw / magnitude;
    let nice = if norm < 1.5 {
        1.0
    } else if norm < 3.0 {
        2.0
    } else if norm < 7.0 {
        5.0
    } else {
        10.0
    };
    // A range too small for a power of ten (5e-324 N) has no step: without this guard a
    // zero step made `nice_ticks` count to i64::MAX (a request's `y_max=5e-324` ended the
    // server out of memory).
    let step = nice * magnitude;
    (step.is_finite() && step > 0.0).then_some(step)
}

/// The top of a common force axis over values up to `max_n`: the next multiple of a nice
/// step (as [`nice_ticks`] would use) at or above `max_n`, so the top is a labelled tick.
/// `None` when `max_n` is not a positive finite number.
pub fn nice_ceiling(max_n: f64) -> Option<f64> {
    let mut top = max_n;
    // Rounding up can change the step the axis would use (153 → 160 wants steps of 50):
    // round again until the top is a multiple of its own axis's step.
    for _ in 0..4 {
        let step = nice_step(0.0, top)?;
        let next = (top / step - 1e-9).ceil() * step;
        if nice_step(0.0, next) == Some(step) {
            return Some(next);
        }
        top = next;
    }
    Some(top)
}

/// Tick label with as many decimals as the step needs.
pub(super) fn tick_label(v: f64, step: f64) -> String {
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_one_two_five_steps_inside_the_range() {
        assert_eq!(nice_ticks(0.0, 153.5), vec![0.0, 50.0, 100.0, 150.0]);
        assert_eq!(
            nice_ticks(0.0, 1.0),
            vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
        assert_eq!(nice_ticks(-3.0, 7.0), vec![-2.0, 0.0, 2.0, 4.0, 6.0]);
        assert_eq!(
            nice_ticks(80.0, 150.0),
            vec![80.0, 90.0, 100.0, 110.0, 120.0, 130.0, 140.0, 150.0]
        );
        assert!(nice_ticks(1.0, 1.0).is_empty());
        assert!(nice_ticks(f64::NAN, 1.0).is_empty());
        // The smallest range there is has no step, and so no ticks (it used to count forever).
        assert!(nice_ticks(0.0, 5e-324).is_empty());
        assert_eq!(nice_ceiling(5e-324), None);
        assert!(nice_ticks(0.0, 1e-300).len() <= 11);
    }

    #[test]
    fn a_common_axis_top_is_a_labelled_tick() {
        for v in [1.0, 9.0, 135.0, 153.0, 160.0, 441.3, 999.0, 5400.0] {
            let top = nice_ceiling(v).expect("a top");
            assert!(top >= v, "{v} → {top}");
            assert!(top <= 2.0 * v, "{v} → {top}");
            let ticks = nice_ticks(0.0, top);
            assert_eq!(ticks.last().copied(), Some(top), "{v} → {top}: {ticks:?}");
        }
        assert_eq!(nice_ceiling(0.0), None);
        assert_eq!(nice_ceiling(f64::NAN), None);
    }
}
