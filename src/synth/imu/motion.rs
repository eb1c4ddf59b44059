//! What the load does in each part of a recording: its acceleration at each stride phase of
//! the walk, trot and canter, the saddle's share of the walk's rotations, and each part's
//! stride frequency, turn and lean.

use std::f64::consts::PI;

use super::Part;
use crate::model::imu::{Vec3, REFERENCE_LOAD_KG};
use crate::model::STANDARD_GRAVITY_M_S2 as G;

/// The vertical acceleration of the load at stride phase `p` of the walk, m/s²: two rises
/// per stride, the halves unequal by `asymmetry` (1: the generator's usual walk, RMS near
/// 1 m/s² as saddle recordings at the walk; 0: the halves alike, as a sound horse's).
pub fn vertical_at(p: f64, asymmetry: f64) -> f64 {
    let w = 2.0 * PI * p;
    1.2 * (2.0 * w).sin() + asymmetry * 0.3 * (w + 0.5).sin() + 0.25 * (4.0 * w + 1.0).cos()
}

/// The 12 kg force over one stride of [`vertical_at`], 100 points, phase 0 at its lowest
/// force as the analysis puts it (docs/model.md#field-measurement): the trough found by
/// looking at every 100,000th of the stride, so to a thousandth of a point.
pub fn force_from_trough(asymmetry: f64) -> Vec<f64> {
    const LOOK: usize = 100_000;
    let v = |p: f64| vertical_at(p, asymmetry);
    let trough = (0..LOOK)
        .map(|i| i as f64 / LOOK as f64)
        .min_by(|a, b| v(*a).total_cmp(&v(*b)))
        .unwrap_or(0.0);
    (0..100)
        .map(|i| REFERENCE_LOAD_KG * (G + v(trough + i as f64 / 100.0)))
        .collect()
}

/// Amplitudes of the fore-aft (twice per stride) and side-to-side (once) acceleration, m/s².
pub(super) const AP_M_S2: f64 = 0.8;
pub(super) const ML_M_S2: f64 = 0.4;

/// The load's acceleration in the horse's level frame (fore, left, up), m/s², at stride
/// phase `p` of each gait: the walk's ([`vertical_at`], fore-aft twice a stride, side to side
/// once); a trot's, two beats a stride with seven times the motion; a canter's, one beat, its
/// peaks above 2 g.
pub(super) fn motion_at(part: Part, p: f64, asymmetry: f64) -> Vec3 {
    let w = 2.0 * PI * p;
    match part {
        Part::Walk { .. } | Part::Circle { .. } | Part::Gap { .. } => Vec3::new(
            AP_M_S2 * (2.0 * w + 1.2).sin(),
            ML_M_S2 * (w - 0.3).sin(),
            vertical_at(p, asymmetry),
        ),
        Part::Turn { .. } => motion_at(Part::Walk { seconds: 0.0 }, p, asymmetry) * 0.6,
        Part::Trot { .. } => Vec3::new(
            2.5 * (2.0 * w + 1.2).sin(),
            0.5 * (w - 0.3).sin(),
            9.0 * (2.0 * w).sin() + 2.0 * (4.0 * w + 1.0).cos() + 0.5 * (w + 0.5).sin(),
        ),
        Part::Canter { .. } => Vec3::new(
            2.5 * (w + 0.8).sin(),
            1.5 * (w - 0.3).sin(),
            12.0 * w.sin() + 4.0 * (2.0 * w + 0.5).sin(),
        ),
        Part::Halt { .. } | Part::Handling { .. } => Vec3::zeros(),
    }
}

/// How much of the walk's rotations of the saddle (pitch, list, twist) a part has.
pub(super) fn saddle_share(part: Part) -> f64 {
    match part {
        Part::Walk { .. } | Part::Circle { .. } | Part::Gap { .. } => 1.0,
        Part::Turn { .. } => 0.6,
        Part::Trot { .. } | Part::Canter { .. } => 2.0,
        Part::Halt { .. } | Part::Handling { .. } => 0.0,
    }
}

/// The stride frequency of a part, Hz.
pub(super) fn stride_hz_of(part: Part, walk_hz: f64) -> f64 {
    match part {
        Part::Trot { stride_hz, .. } | Part::Canter { stride_hz, .. } => stride_hz,
        Part::Turn { .. } => 0.8 * walk_hz,
        _ => walk_hz,
    }
}

/// The heading's turn rate (rad/s) and the lean (rad) of a part.
pub(super) fn turn_and_lean(part: Part) -> (f64, f64) {
    match part {
        Part::Circle {
            lean_deg,
            turn_deg_s,
            ..
        } => (turn_deg_s.to_radians(), lean_deg.to_radians()),
        Part::Turn { seconds, degrees } => ((degrees / seconds.max(1e-9)).to_radians(), 0.0),
        _ => (0.0, 0.0),
    }
}

/// A walking stride's length, m: the walking speed is this times the stride frequency.
pub const STRIDE_LENGTH_M: f64 = 1.6;
