//! Gravity's direction from the gyroscope and the accelerometer together: Madgwick's
//! orientation filter for an IMU without magnetometer (Madgwick, Harrison & Vaidyanathan
//! 2011, "Estimation of IMU and MARG orientation using a gradient descent algorithm").
//!
//! The gyroscope's rate turns the orientation from one reading to the next; a step of
//! size `beta` (rad/s) down the gradient of the misfit between the predicted and measured
//! direction of the specific force pulls it back towards the accelerometer. Where the
//! low-pass of [`super::vertical::gravity_low_pass`] sees only the phone's mean
//! orientation, this follows the saddle's pitching within a stride. Which one the
//! analysis uses was measured on generated recordings (docs/model.md#gyroscope).

use super::Vec3;

/// The filter's gain, rad/s. Madgwick's 0.033 (a gyroscope error of about 2°/s) lets the
/// walk's own fore-aft acceleration, which tilts the reading ±5° with every step, pull the
/// estimate round by a degree; much lower, a gyroscope's bias (about 0.1°/s) is not held.
/// 0.01 gave the smallest error of the fore-aft and side-to-side travel on generated walks
/// (0.002–0.1 tried; docs/model.md#gyroscope).
pub const BETA_RAD_S: f64 = 0.01;

/// Seconds the filter runs over (there and back) before its answer, to start settled.
pub const SETTLE_S: f64 = 10.0;

/// A unit quaternion (w, x, y, z): the phone's frame to the world's.
type Quaternion = [f64; 4];

/// The world's up (+z) in the phone's frame for orientation `q`.
fn up_in_sensor(q: Quaternion) -> Vec3 {
    let [w, x, y, z] = q;
    Vec3::new(
        2.0 * (x * z - w * y),
        2.0 * (w * x + y * z),
        w * w - x * x - y * y + z * z,
    )
}

/// One update by a reading of specific force `a` (any units) and rate `g` (rad/s, the mean
/// over the step) over `dt`.
fn update(q: Quaternion, a: Vec3, g: Vec3, dt: f64, beta: f64) -> Quaternion {
    let [q0, q1, q2, q3] = q;
    // The rate of change from the gyroscope: ½ q ⊗ (0, g).
    let mut dq = [
        0.5 * (-q1 * g.x - q2 * g.y - q3 * g.z),
        0.5 * (q0 * g.x + q2 * g.z - q3 * g.y),
        0.5 * (q0 * g.y - q1 * g.z + q3 * g.x),
        0.5 * (q0 * g.z + q1 * g.y - q2 * g.x),
    ];
    // Divisions are a reciprocal each, then products: the update is a chain from one reading
    // to the next, and a division's latency is several multiplications'.
    let norm = a.norm();
    if norm > 0.0 {
        let a = a * norm.recip();
        // The misfit f = up(q) − a, and the gradient Jᵀf of its square.
        let f = [
            2.0 * (q1 * q3 - q0 * q2) - a.x,
            2.0 * (q0 * q1 + q2 * q3) - a.y,
            2.0 * (0.5 - q1 * q1 - q2 * q2) - a.z,
        ];
        let grad = [
            -2.0 * q2 * f[0] + 2.0 * q1 * f[1],
            2.0 * q3 * f[0] + 2.0 * q0 * f[1] - 4.0 * q1 * f[2],
            -2.0 * q0 * f[0] + 2.0 * q3 * f[1] - 4.0 * q2 * f[2],
            2.0 * q1 * f[0] + 2.0 * q2 * f[1],
        ];
        let len = grad.iter().map(|v| v * v).sum::<f64>().sqrt();
        if len > 0.0 {
            let step = beta / len;
            for k in 0..4 {
                dq[k] -= step * grad[k];
            }
        }
    }
    let mut next = [
        q0 + dq[0] * dt,
        q1 + dq[1] * dt,
        q2 + dq[2] * dt,
        q3 + dq[3] * dt,
    ];
    // Back onto the unit sphere. A step leaves it by about ε = (|dq|·dt)², where one Newton
    // step of 1/√(1 + ε) from 1, (3 − len²)/2, is exact to 3ε²/8 (under 4·10⁻⁹ for
    // ε < 10⁻⁴) and keeps a root and a division off the chain from reading to reading;
    // farther off (a fast turn at a low rate), the root.
    let len2 = next.iter().map(|v| v * v).sum::<f64>();
    let scale = if (len2 - 1.0).abs() < 1e-4 {
        0.5 * (3.0 - len2)
    } else {
        len2.sqrt().recip()
    };
    for v in &mut next {
        *v *= scale;
    }
    next
}

/// The orientation whose up is `a`'s direction (the shortest turn from +z), to start from.
fn from_up(a: Vec3) -> Quaternion {
    let u = a.normalize();
    // The turn taking the world's +z to u in the phone's frame is the inverse of the one
    // taking u to +z: axis u × z, angle acos(u·z).
    let (w, v) = (1.0 + u.z, Vec3::new(u.y, -u.x, 0.0));
    if w < 1e-9 {
        return [0.0, 1.0, 0.0, 0.0];
    }
    let len = (w * w + v.norm_squared()).sqrt();
    [w / len, v.x / len, v.y / len, v.z / len]
}

/// The up direction (unit, phone's frame) at each reading of specific force `acc` and rate
/// `gyro` at `fs_hz`. It starts from the mean reading of the first second, and runs over
/// the first `settle_s` seconds and back again before the pass that gives the answer, so
/// that it starts settled: at `beta` it corrects `2·settle_s·beta` radians on the way
/// (11° for the defaults), more than a walk's pitching puts between the first second's mean
/// and its first reading.
pub fn up_directions(
    acc: &[Vec3],
    gyro: &[Vec3],
    fs_hz: f64,
    beta: f64,
    settle_s: f64,
) -> Vec<Vec3> {
    let n = acc.len().min(gyro.len());
    if n == 0 {
        return Vec::new();
    }
    let dt = 1.0 / fs_hz;
    let first: Vec3 = acc[..n.min(fs_hz as usize).max(1)].iter().sum();
    let mut q = from_up(first);
    let settle = ((settle_s * fs_hz) as usize).min(n);
    // The rate over the step into reading i: the mean of its ends (the step's midpoint, so
    // the orientation does not lag the readings by half a step).
    let rate = |i: usize| (gyro[i - 1] + gyro[i]) / 2.0;
    for (i, &a) in acc.iter().enumerate().take(settle).skip(1) {
        q = update(q, a, rate(i), dt, beta);
    }
    for i in (1..settle).rev() {
        q = update(q, acc[i - 1], -rate(i), dt, beta);
    }
    // The settled state is at reading 0; each later reading is one step on.
    (0..n)
        .map(|i| {
            if i > 0 {
                q = update(q, acc[i], rate(i), dt, beta);
            }
            up_in_sensor(q)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn the_starting_orientation_has_the_readings_up() {
        for a in [
            Vec3::new(0.0, 0.0, 9.8),
            Vec3::new(3.0, -4.0, 1.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.2, 0.1, -9.0),
        ] {
            let up = up_in_sensor(from_up(a));
            assert!((up - a.normalize()).norm() < 1e-12, "{a:?}: {up:?}");
        }
    }

    /// The largest angle between `found` and `truth`, degrees, after the first second.
    fn worst_angle_deg(found: &[Vec3], truth: &[Vec3]) -> f64 {
        found
            .iter()
            .zip(truth)
            .skip(100)
            .map(|(f, t)| f.angle(t).to_degrees())
            .fold(0.0, f64::max)
    }

    #[test]
    fn a_phone_pitching_is_followed_through_its_gyroscope() {
        // A phone turned by `rot`, rocking ±5° about the world's y at 1.6 Hz; its readings
        // are gravity alone (no acceleration), its gyroscope exact.
        let rot = Rotation3::from_euler_angles(0.4, -1.1, 2.0);
        let fs = 100.0;
        let (amp, w) = (5f64.to_radians(), 2.0 * std::f64::consts::PI * 1.6);
        let mut acc = Vec::new();
        let mut gyro = Vec::new();
        let mut truth = Vec::new();
        for i in 0..3000 {
            let t = i as f64 / fs;
            let to_phone =
                (Rotation3::from_axis_angle(&Vec3::y_axis(), amp * (w * t).sin()) * rot).inverse();
            let up = to_phone * Vec3::z();
            acc.push(up * 9.81);
            gyro.push(rot.inverse() * Vec3::new(0.0, amp * w * (w * t).cos(), 0.0));
            truth.push(up);
        }
        let found = up_directions(&acc, &gyro, fs, BETA_RAD_S, SETTLE_S);
        let worst = worst_angle_deg(&found, &truth);
        assert!(worst < 0.2, "{worst}° off");
        // Without the gyroscope's rate, the accelerometer alone still holds it near, but late.
        let still = up_directions(&acc, &vec![Vec3::zeros(); 3000], fs, BETA_RAD_S, SETTLE_S);
        let lagging = worst_angle_deg(&still, &truth);
        assert!(lagging > 1.0, "{lagging}°: the gyroscope should matter");
    }
}
