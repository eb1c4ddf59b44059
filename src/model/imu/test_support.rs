//! A check that the analysis's tests share with the generator's: a profile found in a
//! recording against the profile the recording was made from.

use super::{ImuProfile, REFERENCE_LOAD_KG};
use crate::model::stats::rmse;
use crate::model::STANDARD_GRAVITY_M_S2 as G;

/// `found` against `want` (N, one stride from 100 points on) of a walk at `stride_hz`:
/// its RMS error and its peak within 2 % of the peak, and the stride frequency and the
/// mean force (the reference load's weight) within 0.5 %. `what` names the case.
pub(crate) fn assert_profile_near(found: &ImuProfile, want: &[f64], stride_hz: f64, what: &str) {
    let peak = want.iter().copied().fold(f64::MIN, f64::max);
    let rms = rmse(&found.force_n[..100], want);
    assert!(
        rms < 0.02 * peak,
        "{what}: profile RMS {rms:.3} N of a {peak:.1} N peak"
    );
    assert!(
        (found.metrics.peak_n - peak).abs() < 0.02 * peak,
        "{what}: peak {} vs {peak}",
        found.metrics.peak_n
    );
    let hz = found.metrics.stride_frequency_hz;
    assert!(
        (hz - stride_hz).abs() < 0.005 * stride_hz,
        "{what}: stride {hz} Hz vs {stride_hz}"
    );
    let weight = REFERENCE_LOAD_KG * G;
    assert!(
        (found.metrics.mean_n - weight).abs() < 0.005 * weight,
        "{what}: mean {}",
        found.metrics.mean_n
    );
}
