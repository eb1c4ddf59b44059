//! The checks of a fit request before any work: the sample rate, the series' lengths and
//! values, a measured force that varies, and bounds that are positive, finite and ordered.
//! Every rejection names the request's field (`shoulder_jrf_n`, `bounds.lower.ks1`, …).

use super::{Bounds, FitError, MIN_SAMPLES};
use crate::model::back::COEFFICIENT_NAMES;

pub(super) fn invalid(field: impl Into<String>, message: impl Into<String>) -> FitError {
    FitError::Invalid {
        field: field.into(),
        message: message.into(),
    }
}

#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(a < b)` also rejects NaN
pub(super) fn validate(
    f1: &[f64],
    f2: &[f64],
    measured: &[f64],
    fs_hz: f64,
    bounds: &Bounds,
) -> Result<(), FitError> {
    if !(fs_hz.is_finite() && fs_hz > 0.0) {
        return Err(invalid(
            "fs_hz",
            format!("must be a positive number of Hz, is {fs_hz}"),
        ));
    }
    let n = f1.len();
    if n < MIN_SAMPLES {
        return Err(invalid(
            "shoulder_jrf_n",
            format!("needs at least {MIN_SAMPLES} samples of one stride, has {n}"),
        ));
    }
    for (name, series) in [("hip_jrf_n", f2), ("measured_back_force_n", measured)] {
        if series.len() != n {
            return Err(invalid(
                name,
                format!(
                    "must have the same length as shoulder_jrf_n ({n}), has {}",
                    series.len()
                ),
            ));
        }
    }
    for (name, series) in [
        ("shoulder_jrf_n", f1),
        ("hip_jrf_n", f2),
        ("measured_back_force_n", measured),
    ] {
        if let Some(i) = series.iter().position(|v| !v.is_finite()) {
            return Err(invalid(
                name,
                format!(
                    "sample {i} is {}, every sample must be a finite number of N",
                    series[i]
                ),
            ));
        }
    }
    let (mmin, mmax) = measured
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if mmin == mmax {
        return Err(invalid(
            "measured_back_force_n",
            "is constant over the stride; a fit needs a varying measured force",
        ));
    }
    let lower = bounds.lower.to_array();
    let upper = bounds.upper.to_array();
    for i in 0..8 {
        let name = COEFFICIENT_NAMES[i];
        let (l, u) = (lower[i], upper[i]);
        if !(l.is_finite() && l > 0.0) {
            return Err(invalid(
                format!("bounds.lower.{name}"),
                format!("must be positive and finite (the fit works in log space), is {l}"),
            ));
        }
        if !u.is_finite() {
            return Err(invalid(
                format!("bounds.upper.{name}"),
                format!("must be finite, is {u}"),
            ));
        }
        if !(l < u) {
            return Err(invalid(
                format!("bounds.upper.{name}"),
                format!("must be above bounds.lower.{name} ({l}), is {u}"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::fit;
    use super::super::test_support::{thesis_h1, walk_inputs};
    use super::*;
    use crate::model::back::back_force;
    use crate::model::fit::FitResult;

    #[test]
    fn invalid_inputs_name_the_field() {
        let (f1, f2) = walk_inputs(40);
        let m = back_force(&f1, &f2, &thesis_h1(), 200.0).back_force_n;
        let field = |r: Result<FitResult, FitError>| match r {
            Err(FitError::Invalid { field, .. }) => field,
            Ok(_) => panic!("accepted bad input"),
        };
        let b = Bounds::default();
        assert_eq!(field(fit(&f1, &f2[..39], &m, 200.0, &b)), "hip_jrf_n");
        assert_eq!(
            field(fit(&f1, &f2, &m[..39], 200.0, &b)),
            "measured_back_force_n"
        );
        assert_eq!(
            field(fit(&f1[..10], &f2[..10], &m[..10], 200.0, &b)),
            "shoulder_jrf_n"
        );
        assert_eq!(field(fit(&f1, &f2, &m, 0.0, &b)), "fs_hz");
        assert_eq!(field(fit(&f1, &f2, &m, f64::NAN, &b)), "fs_hz");
        let mut bad = f2.clone();
        bad[3] = f64::INFINITY;
        assert_eq!(field(fit(&f1, &bad, &m, 200.0, &b)), "hip_jrf_n");
        assert_eq!(
            field(fit(&f1, &f2, &[5.0; 40], 200.0, &b)),
            "measured_back_force_n"
        );
        let mut bb = b;
        bb.lower.kh2 = 0.0;
        assert_eq!(field(fit(&f1, &f2, &m, 200.0, &bb)), "bounds.lower.kh2");
        let mut bb = b;
        bb.upper.bs1 = 0.005;
        assert_eq!(field(fit(&f1, &f2, &m, 200.0, &bb)), "bounds.upper.bs1");
    }
}
