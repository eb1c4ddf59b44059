//! The vertical acceleration of the load from an accelerometer in any orientation
//! (docs/model.md#field-measurement).
//!
//! An accelerometer measures specific force: at rest it reads gravity's magnitude pointing
//! up, so low-passed well below the stride frequency its reading is the up direction in the
//! sensor's frame, scaled by the sensor's gain. The vertical acceleration is the reading's
//! projection on that direction less its magnitude, divided by the gain.

use super::{ImuError, Vec3};
use crate::model::back::mean;
use crate::model::filter::low_pass_zero_lag_lanes;
use crate::model::STANDARD_GRAVITY_M_S2;

/// Cut-off of the gravity low-pass, Hz: an eighth of a slow walk's stride frequency
/// (0.8 Hz), where a 2nd-order dual-pass Butterworth leaves 2·10⁻⁴ of the stride motion.
pub const GRAVITY_CUTOFF_HZ: f64 = 0.1;

/// A reading whose mean magnitude lies in this range, m/s², is in m/s² (a phone's gain is
/// within a few percent of 1).
pub const M_S2_RANGE: (f64, f64) = (8.8, 10.8);
/// … and in this range, in g.
pub const G_RANGE: (f64, f64) = (0.9, 1.1);

/// The slow direction of "up" turning by more than this within one walk, degrees, is said
/// in a warning: the phone may have moved on the saddle. It is followed (a walk's up is its
/// mean over a few strides), and a lean on a circle turns it by a few degrees; a sudden turn
/// is the phone handled, a segment of its own (docs/model.md#segments).
pub const MAX_TILT_CHANGE_DEG: f64 = 10.0;

/// The unit the readings arrived in.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum AccelerationUnit {
    MetresPerSecondSquared,
    StandardGravity,
}

/// Readings in m/s², and the unit they arrived in, recognised by the magnitude of gravity
/// (9.81 m/s² or 1 g): the median, over the recording's seconds, of the magnitude of each
/// second's mean reading at `fs_hz`. The mean of the readings' magnitudes is not gravity's
/// when the motion is large (a phone in a trouser pocket reads 11.4 m/s² on average: the
/// magnitude of gravity plus a motion is larger, on average, than gravity's); a second's mean
/// reading is gravity, less what is left of the motion, whichever way the phone faces.
pub fn to_m_s2(acc: &[Vec3], fs_hz: f64) -> Result<(Vec<Vec3>, AccelerationUnit), ImuError> {
    let magnitude = gravity_magnitude(acc, fs_hz);
    if (M_S2_RANGE.0..=M_S2_RANGE.1).contains(&magnitude) {
        return Ok((acc.to_vec(), AccelerationUnit::MetresPerSecondSquared));
    }
    if (G_RANGE.0..=G_RANGE.1).contains(&magnitude) {
        let scaled = acc.iter().map(|a| a * STANDARD_GRAVITY_M_S2).collect();
        return Ok((scaled, AccelerationUnit::StandardGravity));
    }
    Err(ImuError::Magnitude { mean: magnitude })
}

/// The median over whole seconds (all the readings, if under one) of the magnitude of each
/// second's mean reading.
fn gravity_magnitude(acc: &[Vec3], fs_hz: f64) -> f64 {
    let second = (fs_hz.round() as usize).clamp(1, acc.len().max(1));
    let mut norms: Vec<f64> = acc
        .chunks(second)
        .filter(|c| c.len() == second)
        .map(|c| (c.iter().sum::<Vec3>() / c.len() as f64).norm())
        .collect();
    if norms.is_empty() {
        return f64::NAN;
    }
    let middle = norms.len() / 2;
    *norms.select_nth_unstable_by(middle, f64::total_cmp).1
}

/// The up direction at each sample (unit vectors) and the sensor's gain, from readings in
/// m/s² that include gravity.
#[derive(Debug, Clone)]
pub struct Gravity {
    pub up: Vec<Vec3>,
    /// Mean magnitude of the low-passed reading over standard gravity (1 for a perfect
    /// sensor; docs/model.md#sensor-gain).
    pub gain: f64,
    /// The largest angle between the up direction at any moment and its mean, degrees.
    pub tilt_change_deg: f64,
}

/// [`Gravity`] from the low-passed readings.
pub fn gravity_low_pass(acc: &[Vec3], fs_hz: f64) -> Result<Gravity, ImuError> {
    // The three axes side by side, each filtered as alone.
    let lanes: Vec<[f64; 3]> = acc.iter().map(|a| [a.x, a.y, a.z]).collect();
    let low = low_pass_zero_lag_lanes(&lanes, fs_hz, GRAVITY_CUTOFF_HZ)
        .map_err(|e| ImuError::Filter(e.to_string()))?;
    let low: Vec<Vec3> = low.into_iter().map(Vec3::from).collect();
    from_gravity_channel(&low, acc)
}

/// [`Gravity`] from a gravity channel (an app's own estimate, m/s², or the low-passed
/// readings) and the readings `acc` it belongs to. The gain is the readings' own: their
/// mean along the up direction over standard gravity (the vertical acceleration averages
/// zero over whole strides), so an app's channel, which has gravity's exact magnitude
/// whatever the sensor's gain, does not hide that gain.
pub fn from_gravity_channel(gravity: &[Vec3], acc: &[Vec3]) -> Result<Gravity, ImuError> {
    // One root and one division per reading: the norm is looked at once, for the direction
    // and for the check that every reading has one.
    let mut all_nonzero = true;
    let up: Vec<Vec3> = gravity
        .iter()
        .map(|g| {
            let norm = g.norm();
            all_nonzero &= norm > 0.0;
            g * norm.max(f64::MIN_POSITIVE).recip()
        })
        .collect();
    let along: Vec<f64> = acc.iter().zip(&up).map(|(a, u)| a.dot(u)).collect();
    let magnitude = mean(&along);
    if !(magnitude.is_finite() && magnitude > 0.0 && all_nonzero) {
        return Err(ImuError::Magnitude { mean: magnitude });
    }
    Ok(Gravity {
        tilt_change_deg: tilt_change_deg(&up),
        up,
        gain: magnitude / STANDARD_GRAVITY_M_S2,
    })
}

/// The largest angle between any of the unit vectors `up` and their mean, degrees.
fn tilt_change_deg(up: &[Vec3]) -> f64 {
    let sum: Vec3 = up.iter().sum();
    let mean_up = sum / sum.norm().max(f64::MIN_POSITIVE);
    // The largest angle is the smallest cosine: one `acos` instead of one per reading.
    let smallest = up.iter().map(|u| u.dot(&mean_up)).fold(1.0, f64::min);
    smallest.clamp(-1.0, 1.0).acos().to_degrees()
}

impl Gravity {
    /// The samples `range` only, their tilt change measured anew.
    pub fn slice(&self, range: std::ops::Range<usize>) -> Gravity {
        let up = self.up[range].to_vec();
        Gravity {
            tilt_change_deg: tilt_change_deg(&up),
            up,
            gain: self.gain,
        }
    }
}

/// The vertical acceleration, m/s², positive up: each reading projected on the up direction,
/// less gravity as the sensor reads it, divided by the gain.
pub fn vertical_acceleration(acc: &[Vec3], gravity: &Gravity) -> Vec<f64> {
    let g_read = gravity.gain * STANDARD_GRAVITY_M_S2;
    acc.iter()
        .zip(&gravity.up)
        .map(|(a, u)| (a.dot(u) - g_read) / gravity.gain)
        .collect()
}

/// The horizontal part of each reading, divided by the gain, in a fixed frame of the
/// horizontal plane (two axes perpendicular to the mean up direction).
pub fn horizontal_acceleration(acc: &[Vec3], gravity: &Gravity) -> Vec<[f64; 2]> {
    let sum: Vec3 = gravity.up.iter().sum();
    let up = sum / sum.norm().max(f64::MIN_POSITIVE);
    let seed = if up.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let e1 = (seed - up * seed.dot(&up)).normalize();
    let e2 = up.cross(&e1);
    acc.iter()
        .zip(&gravity.up)
        .map(|(a, u)| {
            let h = a - u * a.dot(u);
            [h.dot(&e1) / gravity.gain, h.dot(&e2) / gravity.gain]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    const G: f64 = STANDARD_GRAVITY_M_S2;

    /// A load moving up and down as `a_v(t) = 1.0 sin(2π·1.6 t)` m/s², read by a sensor
    /// turned by `rot` (sensor = rot⁻¹ · world) with gain `gain`.
    fn readings(rot: Rotation3<f64>, gain: f64, fs: f64, seconds: f64) -> (Vec<Vec3>, Vec<f64>) {
        let n = (fs * seconds) as usize;
        let mut acc = Vec::with_capacity(n);
        let mut truth = Vec::with_capacity(n);
        for i in 0..n {
            let t = i as f64 / fs;
            let av = (2.0 * std::f64::consts::PI * 1.6 * t).sin();
            // Specific force in the world frame: the acceleration plus gravity's reaction.
            let world = Vec3::new(
                0.3 * (2.0 * std::f64::consts::PI * 0.8 * t).sin(),
                0.0,
                G + av,
            );
            acc.push(rot.inverse() * world * gain);
            truth.push(av);
        }
        (acc, truth)
    }

    #[test]
    fn the_unit_is_told_by_the_magnitude_of_gravity() {
        let rot = Rotation3::from_euler_angles(0.4, -1.1, 2.0);
        let (acc, _) = readings(rot, 1.0, 100.0, 20.0);
        assert_eq!(
            to_m_s2(&acc, 100.0).unwrap().1,
            AccelerationUnit::MetresPerSecondSquared
        );
        let in_g: Vec<Vec3> = acc.iter().map(|a| a / G).collect();
        let (back, unit) = to_m_s2(&in_g, 100.0).unwrap();
        assert_eq!(unit, AccelerationUnit::StandardGravity);
        assert!((back[7] - acc[7]).norm() < 1e-12);
        let in_mg: Vec<Vec3> = in_g.iter().map(|a| a * 1000.0).collect();
        assert!(matches!(
            to_m_s2(&in_mg, 100.0),
            Err(ImuError::Magnitude { .. })
        ));
        // A large motion on top of gravity: the readings' magnitudes average well above
        // gravity's (by half the motion's variance over g, for a small motion: here 5 m/s²
        // RMS across gravity), but each second's mean reading is gravity.
        let shaken: Vec<Vec3> = (0..2000)
            .map(|i| {
                let t = i as f64 / 100.0;
                let across = 7.0 * (2.0 * std::f64::consts::PI * 1.7 * t).sin();
                rot.inverse() * Vec3::new(across, across * 0.3, G)
            })
            .collect();
        let mean_norm = shaken.iter().map(|a| a.norm()).sum::<f64>() / shaken.len() as f64;
        assert!(
            mean_norm > M_S2_RANGE.1,
            "{mean_norm}: the motion is large enough to fool a mean"
        );
        assert_eq!(
            to_m_s2(&shaken, 100.0).unwrap().1,
            AccelerationUnit::MetresPerSecondSquared
        );
    }

    #[test]
    fn the_vertical_is_recovered_in_any_orientation_and_the_gain_divided_out() {
        for (i, (r, p, y)) in [
            (0.0, 0.0, 0.0),
            (3.1, 0.2, -0.5),
            (0.7, 1.4, 2.9),
            (-1.2, -0.6, 0.3),
        ]
        .into_iter()
        .enumerate()
        {
            let gain = 1.0 + 0.01 * i as f64;
            let (acc, truth) = readings(Rotation3::from_euler_angles(r, p, y), gain, 100.0, 30.0);
            let gravity = gravity_low_pass(&acc, 100.0).unwrap();
            assert!(
                (gravity.gain - gain).abs() < 1e-3,
                "gain {} for {gain}",
                gravity.gain
            );
            assert!(gravity.tilt_change_deg < 0.5, "{}", gravity.tilt_change_deg);
            let av = vertical_acceleration(&acc, &gravity);
            // Away from the filter's ends, within 1 % of the 1 m/s² amplitude.
            let worst = av[500..2500]
                .iter()
                .zip(&truth[500..2500])
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(worst < 0.01, "orientation {i}: worst error {worst} m/s²");
        }
    }

    #[test]
    fn a_phone_that_tilts_during_the_recording_is_seen() {
        let fs = 100.0;
        let up: Vec<Vec3> = (0..6000)
            .map(|i| {
                // Turning by 20° over the minute.
                let angle = (20.0f64 * i as f64 / 6000.0).to_radians();
                Vec3::new(angle.sin(), 0.0, angle.cos()) * G
            })
            .collect();
        let gravity = gravity_low_pass(&up, fs).unwrap();
        assert!(
            gravity.tilt_change_deg > 9.0 && gravity.tilt_change_deg < 11.0,
            "{}",
            gravity.tilt_change_deg
        );
    }
}
