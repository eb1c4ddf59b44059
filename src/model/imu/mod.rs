//! Field measurement: the back-force profile of a walking horse from an accelerometer (a
//! phone) strapped to the saddle (docs/model.md#field-measurement).
//!
//! The force under a rigid load on the back is `F(t) = m_load · (g + a_v(t))`, `a_v` the
//! load's vertical acceleration: the quantity the thesis's 12 kg load on back sensors
//! measured. So the profile follows from the recording in four steps, each its own module:
//! the vertical ([`vertical`]: gravity's direction by a low-pass, the sensor's gain divided
//! out), the strides ([`strides`]: the autocorrelation's step and stride peaks, then each
//! stride matched to the mean one), and the profile ([`profile`]: each stride's force for
//! the reference load, averaged, with the stride-to-stride spread as its band).
//!
//! This module is pure: readers of the apps' files live in `ingest`.

pub mod ahrs;
pub mod bouts;
pub mod profile;
pub mod strides;
pub mod timeline;
pub mod vertical;

use thiserror::Error;

use crate::model::back;
use crate::model::metrics::{profile_metrics, ProfileMetrics};

/// A vector in the sensor's frame.
pub type Vec3 = nalgebra::Vector3<f64>;

/// The reference load of a measured profile, kg: the thesis's 12 kg on the back sensors.
pub const REFERENCE_LOAD_KG: f64 = 12.0;
/// The lowest sample rate taken, Hz: the walk's back motion has harmonics up to about
/// 10 Hz (the 6th of a 1.6 Hz step), which 25 Hz still resolves.
pub const MIN_RATE_HZ: f64 = 25.0;
/// The RMS vertical acceleration above which the motion is too large for a walk, m/s²: a
/// horse's walk reads about 1 on the saddle, its trot and canter about 7; a person's walk
/// reads 1–2 at the lower back and up to 5 in a trouser pocket.
pub const MAX_WALK_RMS_M_S2: f64 = 5.0;

/// Why a recording makes no profile. Each message says what to do.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ImuError {
    #[error("the mean acceleration is {mean:.3}, which is gravity neither in m/s² (about 9.81) nor in g (about 1): export the acceleration *with* gravity, in m/s² or g")]
    Magnitude { mean: f64 },
    #[error("the sample rate is {rate_hz:.1} Hz: record at {MIN_RATE_HZ} Hz or more")]
    RateTooLow { rate_hz: f64 },
    #[error("no walking rhythm was found (no repeating step and stride in the vertical motion): record the horse walking steadily in a straight line or large circle")]
    NoRhythm,
    #[error("not enough steady walk to measure: {strides} whole strides were found in walks of at least {min_bout} strides, and {min} are needed. The recording holds: {timeline}. Record at least a minute of the horse walking steadily, in a straight line or on a large circle")]
    NoWalk {
        strides: usize,
        min_bout: usize,
        min: usize,
        timeline: String,
    },
    #[error("the recording could not be filtered: {0}")]
    Filter(String),
}

/// How gravity's direction was found.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum GravitySource {
    /// The acceleration with gravity, low-passed.
    LowPass,
    /// The app's own gravity channel.
    Channel,
    /// The gyroscope and the accelerometer together (an orientation filter, [`ahrs`]).
    Gyroscope,
}

/// How the up direction is found when the recording has a gyroscope and no gravity
/// channel: measured on generated recordings with the saddle pitching 0–6°
/// (docs/model.md#gyroscope, `synth::imu` tests).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpChoice {
    /// The vertical from the gyroscope's filter rather than the low-pass. The low-pass's
    /// error from the pitching is second order, but it shows: the profile's error grew from
    /// 0.05 % of the peak without pitching to 0.19 % at 6°, where the filter's stayed at
    /// 0.06 %; so the vertical takes the filter (1.4 ms more of a 5-minute recording's
    /// analysis, which then waits for the filter).
    pub vertical_from_gyroscope: bool,
    /// The filter's gain for the horizontal travel, which needs the up direction to follow
    /// the phone within a stride.
    pub beta_rad_s: f64,
}

/// The measured choice.
pub const UP_CHOICE: UpChoice = UpChoice {
    vertical_from_gyroscope: true,
    beta_rad_s: ahrs::BETA_RAD_S,
};

/// A recording: readings with gravity at a steady rate (readers resample onto one).
#[derive(Debug, Clone)]
pub struct Recording {
    pub fs_hz: f64,
    /// Accelerometer readings with gravity, m/s² or g.
    pub acc: Vec<Vec3>,
    /// An app's gravity estimate, m/s², when it exports one.
    pub gravity: Option<Vec<Vec3>>,
    /// The gyroscope's readings, rad/s, when the export has them.
    pub gyro: Option<Vec<Vec3>>,
    /// Stretches of the steady time base (sample index ranges, increasing, not overlapping)
    /// that no reading covers: the sensor or its link dropped readings for longer than a
    /// reader bridges. The readings there are filled in by straight lines and never measured:
    /// each is a segment of the timeline of its own (docs/model.md#field-measurement).
    pub gaps: Vec<std::ops::Range<usize>>,
    /// Stretches (sample index ranges, increasing, not overlapping) where an axis of the
    /// accelerometer sat at its range: the peaks there are lost, so they are never measured.
    pub clipped: Vec<std::ops::Range<usize>>,
}

/// What a recording gives.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, utoipa::ToSchema)]
pub struct ImuProfile {
    /// Force under the reference 12 kg load over one stride, N, 101 points (phase 0 at the
    /// lowest force; the last repeats the first).
    pub force_n: Vec<f64>,
    /// The stride-to-stride standard deviation at each point, N.
    pub spread_n: Vec<f64>,
    pub metrics: ProfileMetrics,
    pub strides: usize,
    /// Moe-Nilssen–Helbostad step and stride regularity (autocorrelation at the step and
    /// stride lags, 1 = every step alike).
    pub step_regularity: f64,
    pub stride_regularity: f64,
    /// Even over odd harmonics of the vertical acceleration, mean over strides.
    pub harmonic_ratio: f64,
    /// Up-and-down travel of the load over a stride, mm (twice-integrated, drift-free).
    pub vertical_range_mm: f64,
    /// Fore-aft travel over a stride, mm, when the up direction followed the phone within the
    /// stride (a gyroscope or the app's gravity channel) and the side-to-side direction could
    /// be told ([`profile::horizontal_travel`]; it assumes the horse walked straight:
    /// docs/model.md#horizontal-travel).
    #[serde(default)]
    pub fore_aft_range_mm: Option<f64>,
    /// Side-to-side travel over a stride, mm, likewise.
    #[serde(default)]
    pub side_to_side_range_mm: Option<f64>,
    /// The readings' unit, as recognised.
    pub unit: vertical::AccelerationUnit,
    /// How the up direction of the vertical was found.
    pub gravity_source: GravitySource,
    /// How the up direction of the horizontal travel was found: one that follows the phone
    /// within a stride (the app's gravity channel, or the gyroscope), or none.
    #[serde(default)]
    pub horizontal_source: Option<GravitySource>,
    /// The sensor's gain (mean gravity read over standard gravity), divided out.
    pub sensor_gain: f64,
    pub tilt_change_deg: f64,
    /// Things a person should know (a small tilt, a conversion from g).
    pub warnings: Vec<String>,
}

/// A walking bout whose strides made the profile, seconds from the first reading.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, utoipa::ToSchema)]
pub struct BoutUsed {
    /// The first stride's start.
    pub start_s: f64,
    /// The last stride's end.
    pub end_s: f64,
    pub strides: usize,
    /// The bout's own stride frequency, Hz.
    pub stride_frequency_hz: f64,
    /// The peak of the bout's own mean profile under the reference load, N.
    pub peak_n: f64,
}

/// The vertical acceleration over the whole recording, for a picture of its timeline: the
/// lowest and highest reading in each of a few hundred equal steps of time.
#[derive(
    Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize, utoipa::ToSchema,
)]
pub struct VerticalTrace {
    /// Each step's length, s.
    pub step_s: f64,
    /// The lowest vertical acceleration in each step, m/s² (gravity taken off).
    pub low_m_s2: Vec<f64>,
    /// The highest.
    pub high_m_s2: Vec<f64>,
}

/// What a recording gives: the profile of its walking bouts, the bouts, and the whole
/// timeline with what each stretch held.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    pub profile: ImuProfile,
    pub bouts: Vec<BoutUsed>,
    pub segments: Vec<timeline::Segment>,
    pub trace: VerticalTrace,
}

/// The profile of a recording, or why it has none.
pub fn analyse(rec: &Recording) -> Result<Measurement, ImuError> {
    analyse_with(rec, UP_CHOICE)
}

/// [`analyse`] with the up direction found as `choice` says (the measured choice is
/// [`UP_CHOICE`]; open so that it can be measured).
///
/// The recording is cut into its timeline ([`timeline`]); each walking stretch is measured
/// as a bout of its own ([`bouts`]), and one that is too short or not a walk's rhythm is
/// marked so; the bouts' strides, lined up on one phase, make the profile.
pub fn analyse_with(rec: &Recording, choice: UpChoice) -> Result<Measurement, ImuError> {
    if !(rec.fs_hz >= MIN_RATE_HZ) {
        return Err(ImuError::RateTooLow { rate_hz: rec.fs_hz });
    }
    let (acc, unit) = vertical::to_m_s2(&rec.acc, rec.fs_hz)?;
    let (spans, trace) = timeline::spans(
        &acc,
        rec.gyro.as_deref(),
        rec.fs_hz,
        &rec.gaps,
        &rec.clipped,
    );
    let measured = measure_walks(rec, &acc, &spans, choice);
    let (mut found, mut cut) = (Vec::new(), Vec::new());
    for (span, pieces) in spans.into_iter().zip(measured) {
        let Some(pieces) = pieces else {
            cut.push(span);
            continue;
        };
        for piece in pieces {
            found.extend(piece.bout);
            cut.push(timeline::Span {
                range: piece.range,
                kind: piece.kind,
            });
        }
    }
    let segments = timeline::segments(&timeline::joined(cut), rec.fs_hz);
    let strides: usize = found.iter().map(bouts::Bout::strides).sum();
    if found.is_empty() || strides < strides::MIN_STRIDES {
        return Err(ImuError::NoWalk {
            strides,
            min_bout: bouts::MIN_BOUT_STRIDES,
            min: strides::MIN_STRIDES,
            timeline: timeline::described(&segments),
        });
    }
    let (profile, used) = pooled(&found, rec.fs_hz, unit)?;
    Ok(Measurement {
        profile,
        bouts: used,
        segments,
        trace,
    })
}

/// Each span measured if it is a walk (`None` for the others), the bouts side by side on
/// the machine's cores (a bout's gyroscope filter is a chain from reading to reading).
fn measure_walks(
    rec: &Recording,
    acc: &[Vec3],
    spans: &[timeline::Span],
    choice: UpChoice,
) -> Vec<Option<Vec<bouts::Piece>>> {
    let readings = |r: &std::ops::Range<usize>| bouts::BoutReadings {
        offset: r.start,
        fs_hz: rec.fs_hz,
        acc: &acc[r.clone()],
        gravity: rec.gravity.as_deref().map(|g| &g[r.clone()]),
        gyro: rec.gyro.as_deref().map(|g| &g[r.clone()]),
    };
    std::thread::scope(|scope| {
        let handles: Vec<_> = spans
            .iter()
            .map(|s| {
                (s.kind == timeline::SegmentKind::Walk).then(|| {
                    let r = readings(&s.range);
                    scope.spawn(move || bouts::measure(r, choice))
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.map(|h| h.join().expect("a bout's measurement does not panic")))
            .collect()
    })
}

/// The profile of the bouts' strides, each bout turned to the phase of the longest, and the
/// bouts as used.
fn pooled(
    found: &[bouts::Bout],
    fs_hz: f64,
    unit: vertical::AccelerationUnit,
) -> Result<(ImuProfile, Vec<BoutUsed>), ImuError> {
    let count: usize = found.iter().map(bouts::Bout::strides).sum();
    let reference = (0..found.len())
        .max_by_key(|&i| found[i].strides())
        .expect("one bout");
    let aligned = aligned_strides(found, reference);
    let av_strides: Vec<&Vec<f64>> = aligned.iter().flatten().collect();
    let forces: Vec<Vec<f64>> = av_strides
        .iter()
        .map(|s| profile::force(s, REFERENCE_LOAD_KG))
        .collect();
    let (mean, spread) = profile::mean_and_spread(&forces);
    let stride_s = found
        .iter()
        .map(|b| b.span().end - b.span().start)
        .sum::<f64>()
        / count as f64
        / fs_hz;
    let weight = back::load_weight_n(REFERENCE_LOAD_KG);
    let mean_av: Vec<f64> = mean
        .iter()
        .map(|f| (f - weight) / REFERENCE_LOAD_KG)
        .collect();
    let vertical_range_mm = 1000.0 * profile::range(&profile::displacement(&mean_av, stride_s));
    let start = profile::phase_origin(&mean);
    let (mean, spread) = (
        profile::turned_at(&mean, start),
        profile::turned_linear(&spread, start),
    );
    let metrics =
        profile_metrics(&mean, stride_s, Some(REFERENCE_LOAD_KG)).ok_or(ImuError::NoRhythm)?;
    let used = bouts_used(found, &aligned, fs_hz);
    let weighted = |f: &dyn Fn(&bouts::Bout) -> f64| {
        found.iter().map(|b| f(b) * b.strides() as f64).sum::<f64>() / count as f64
    };
    let longest = &found[reference];
    let tilt_change_deg = found.iter().map(|b| b.tilt_change_deg).fold(0.0, f64::max);
    let travel = travel(found);
    let mut warnings = Vec::new();
    if unit == vertical::AccelerationUnit::StandardGravity {
        warnings.push("the readings were in g and were converted to m/s²".to_string());
    }
    if tilt_change_deg > vertical::MAX_TILT_CHANGE_DEG {
        warnings.push(format!(
            "the phone's orientation changed by {tilt_change_deg:.1}° within a walk (a lean on a circle is a few degrees): check that it was strapped firmly"
        ));
    }
    warnings.extend(bouts_differ(found, &used, &forces, fs_hz));
    let profile = ImuProfile {
        force_n: closed(mean),
        spread_n: closed(spread),
        metrics,
        strides: count,
        step_regularity: weighted(&|b| b.regularity.step),
        stride_regularity: weighted(&|b| b.regularity.stride),
        harmonic_ratio: av_strides
            .iter()
            .map(|s| profile::harmonic_ratio(s))
            .sum::<f64>()
            / count as f64,
        vertical_range_mm,
        fore_aft_range_mm: travel.map(|(fore, _)| 1000.0 * fore),
        side_to_side_range_mm: travel.map(|(_, side)| 1000.0 * side),
        unit,
        gravity_source: longest.gravity_source,
        horizontal_source: longest.horizontal_source,
        sensor_gain: weighted(&|b| b.gain),
        tilt_change_deg,
        warnings,
    };
    Ok((profile, used))
}

/// Each bout's strides, turned to line up with those of bout `reference`.
fn aligned_strides(found: &[bouts::Bout], reference: usize) -> Vec<Vec<Vec<f64>>> {
    let marks = phase_marks(&found[reference]);
    found
        .iter()
        .enumerate()
        .map(|(i, b)| {
            if i == reference {
                return b.av_strides.clone();
            }
            let shift = profile::best_shift(&phase_marks(b), &marks);
            b.av_strides
                .iter()
                .map(|s| profile::turned_at(s, shift))
                .collect()
        })
        .collect()
}

/// The bouts as used, from their strides lined up.
fn bouts_used(found: &[bouts::Bout], aligned: &[Vec<Vec<f64>>], fs_hz: f64) -> Vec<BoutUsed> {
    found
        .iter()
        .zip(aligned)
        .map(|(b, strides)| {
            let forces: Vec<Vec<f64>> = strides
                .iter()
                .map(|s| profile::force(s, REFERENCE_LOAD_KG))
                .collect();
            let (mean, _) = profile::mean_and_spread(&forces);
            BoutUsed {
                start_s: timeline::centiseconds(b.span().start / fs_hz),
                end_s: timeline::centiseconds(b.span().end / fs_hz),
                strides: b.strides(),
                stride_frequency_hz: 1.0 / b.stride_s(fs_hz),
                peak_n: mean.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            }
        })
        .collect()
}

/// The fore-aft and side-to-side travel, m: the mean of the bouts' that have one, weighted by
/// their strides (each bout's directions are its own: the phone may sit differently in each).
fn travel(found: &[bouts::Bout]) -> Option<(f64, f64)> {
    let with: Vec<(f64, f64, f64)> = found
        .iter()
        .filter_map(|b| {
            b.travel
                .map(|(fore, side)| (fore, side, b.strides() as f64))
        })
        .collect();
    let strides: f64 = with.iter().map(|w| w.2).sum();
    (strides > 0.0).then(|| {
        let fore = with.iter().map(|w| w.0 * w.2).sum::<f64>() / strides;
        let side = with.iter().map(|w| w.1 * w.2).sum::<f64>() / strides;
        (fore, side)
    })
}

/// What lines a bout's strides up with another's: its mean vertical stride and, with a
/// gyroscope, its mean yaw-rate stride (which tells the two halves of a stride apart when
/// the vertical's are alike), each scaled to unit RMS.
fn phase_marks(b: &bouts::Bout) -> Vec<Vec<f64>> {
    let (mean, _) = profile::mean_and_spread(&b.av_strides);
    let mut marks = vec![unit_rms(&mean)];
    if let Some(y) = &b.yaw_stride {
        marks.push(unit_rms(y));
    }
    marks
}

/// `x` less its mean, scaled to an RMS of 1 (left at 0 if it is constant).
fn unit_rms(x: &[f64]) -> Vec<f64> {
    let m = back::mean(x);
    let rms = (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / x.len().max(1) as f64).sqrt();
    x.iter()
        .map(|v| (v - m) / rms.max(f64::MIN_POSITIVE))
        .collect()
}

/// A warning when the bouts' stride frequencies or peaks differ by more than the strides
/// within them do (the pooled SD of each stride's frequency and peak about its bout's).
fn bouts_differ(
    found: &[bouts::Bout],
    used: &[BoutUsed],
    forces: &[Vec<f64>],
    fs_hz: f64,
) -> Option<String> {
    if used.len() < 2 {
        return None;
    }
    let (mut freq_dev, mut peak_dev) = (Vec::new(), Vec::new());
    let mut at = 0;
    for (b, u) in found.iter().zip(used) {
        freq_dev.extend(
            b.starts
                .windows(2)
                .map(|w| fs_hz / (w[1] - w[0]) - u.stride_frequency_hz),
        );
        let peaks = forces[at..at + b.strides()]
            .iter()
            .map(|f| f.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        peak_dev.extend(peaks.map(|p| p - u.peak_n));
        at += b.strides();
    }
    let sd = |d: &[f64]| {
        (d.iter().map(|v| v * v).sum::<f64>() / (d.len() - used.len()).max(1) as f64).sqrt()
    };
    let (sd_f, sd_p) = (sd(&freq_dev), sd(&peak_dev));
    let span = |f: &dyn Fn(&BoutUsed) -> f64| {
        let v = used.iter().map(f);
        (
            v.clone().fold(f64::INFINITY, f64::min),
            v.fold(f64::NEG_INFINITY, f64::max),
        )
    };
    let (f_lo, f_hi) = span(&|u| u.stride_frequency_hz);
    let (p_lo, p_hi) = span(&|u| u.peak_n);
    if f_hi - f_lo <= sd_f && p_hi - p_lo <= sd_p {
        return None;
    }
    Some(format!(
        "the {} walks differ by more than stride to stride: stride frequency {f_lo:.2}–{f_hi:.2} Hz (strides vary by {sd_f:.2} Hz), peak force {p_lo:.0}–{p_hi:.0} N (strides vary by {sd_p:.0} N); the profile is their average, and its band shows the spread",
        used.len()
    ))
}

/// A stride of [`profile::STRIDE_POINTS`] with its first point repeated at 100 %.
fn closed(mut x: Vec<f64>) -> Vec<f64> {
    if let Some(&first) = x.first() {
        x.push(first);
    }
    x
}

#[cfg(test)]
pub(crate) mod test_support;
#[cfg(test)]
mod tests;
