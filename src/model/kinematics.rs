//! Kinematics from marker trajectories: derivatives, segment angles, CoM accelerations
//! (docs/model.md#kinematics).
//!
//! Owns the finite differences and the step from points (already filtered or not: the
//! caller's choice, see [`super::filter::filter_points`]) to a [`SegmentMotion`].
//! All derivatives are second-order accurate: central differences inside, second-order
//! one-sided formulas at the two ends.

use super::invdyn::SegmentMotion;
use super::Vec2;

/// First derivative (units of `x` per second) by central differences,
/// `(x[i+1] − x[i−1]) · fs / 2`, and at the ends the second-order one-sided
/// `(−3x₀ + 4x₁ − x₂) · fs / 2` (mirrored at the end). Fewer than 3 samples: a 2-sample
/// series gets the forward difference at both ends, a 0/1-sample series zeros.
pub fn first_derivative(x: &[f64], fs_hz: f64) -> Vec<f64> {
    let n = x.len();
    match n {
        0 => Vec::new(),
        1 => vec![0.0],
        2 => vec![(x[1] - x[0]) * fs_hz; 2],
        _ => (0..n)
            .map(|i| {
                let h2 = fs_hz / 2.0;
                if i == 0 {
                    (-3.0 * x[0] + 4.0 * x[1] - x[2]) * h2
                } else if i == n - 1 {
                    (3.0 * x[n - 1] - 4.0 * x[n - 2] + x[n - 3]) * h2
                } else {
                    (x[i + 1] - x[i - 1]) * h2
                }
            })
            .collect(),
    }
}

/// Second derivative (units of `x` per second²) by central differences,
/// `(x[i+1] − 2x[i] + x[i−1]) · fs²`, and at the ends the second-order one-sided
/// `(2x₀ − 5x₁ + 4x₂ − x₃) · fs²` (mirrored at the end). With 3 samples the ends take the
/// one central value (first-order there); fewer than 3 samples give zeros.
pub fn second_derivative(x: &[f64], fs_hz: f64) -> Vec<f64> {
    let n = x.len();
    let fs2 = fs_hz * fs_hz;
    if n < 3 {
        return vec![0.0; n];
    }
    if n == 3 {
        return vec![(x[2] - 2.0 * x[1] + x[0]) * fs2; 3];
    }
    (0..n)
        .map(|i| {
            if i == 0 {
                (2.0 * x[0] - 5.0 * x[1] + 4.0 * x[2] - x[3]) * fs2
            } else if i == n - 1 {
                (2.0 * x[n - 1] - 5.0 * x[n - 2] + 4.0 * x[n - 3] - x[n - 4]) * fs2
            } else {
                (x[i + 1] - 2.0 * x[i] + x[i - 1]) * fs2
            }
        })
        .collect()
}

/// Unwrapped angle (rad, counter-clockwise from +y toward +z) of the vector from `from` to
/// `to`, frame by frame: `atan2(Δz, Δy)`, with multiples of 2π added so that successive
/// frames never jump by more than π. Uses the shorter of the two inputs.
pub fn segment_angle(from: &[Vec2], to: &[Vec2]) -> Vec<f64> {
    let mut out = Vec::with_capacity(from.len().min(to.len()));
    let mut offset = 0.0;
    let mut previous: Option<f64> = None;
    for (a, b) in from.iter().zip(to) {
        let d = b - a;
        let raw = d.y.atan2(d.x);
        if let Some(p) = previous {
            let mut v = raw + offset;
            while v - p > std::f64::consts::PI {
                offset -= std::f64::consts::TAU;
                v -= std::f64::consts::TAU;
            }
            while v - p < -std::f64::consts::PI {
                offset += std::f64::consts::TAU;
                v += std::f64::consts::TAU;
            }
            out.push(v);
            previous = Some(v);
        } else {
            out.push(raw);
            previous = Some(raw);
        }
    }
    out
}

/// Second derivative of each coordinate of a point trajectory (m/s² for metres).
pub fn point_acceleration(points: &[Vec2], fs_hz: f64) -> Vec<Vec2> {
    let y: Vec<f64> = points.iter().map(|p| p.x).collect();
    let z: Vec<f64> = points.iter().map(|p| p.y).collect();
    second_derivative(&y, fs_hz)
        .into_iter()
        .zip(second_derivative(&z, fs_hz))
        .map(|(y, z)| Vec2::new(y, z))
        .collect()
}

/// A [`SegmentMotion`] from point trajectories (m, lab frame, per frame at `fs_hz`):
/// `com_acc` is the second derivative of the CoM's `y` and `z`; `angular_acc` (rad/s²,
/// counter-clockwise positive) is the second derivative of the unwrapped angle of the
/// distal→proximal line ([`segment_angle`]). No filtering happens here.
pub fn segment_motion(
    name: impl Into<String>,
    mass_kg: f64,
    inertia_kgm2: f64,
    distal: &[Vec2],
    proximal: &[Vec2],
    com: &[Vec2],
    fs_hz: f64,
) -> SegmentMotion {
    let angle = segment_angle(distal, proximal);
    SegmentMotion {
        name: name.into(),
        mass_kg,
        inertia_kgm2,
        distal: distal.to_vec(),
        proximal: proximal.to_vec(),
        com: com.to_vec(),
        com_acc: point_acceleration(com, fs_hz),
        angular_acc: second_derivative(&angle, fs_hz),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    #[test]
    fn derivatives_of_a_cubic_are_exact_inside_and_second_order_at_the_ends() {
        // x = t³ − 2t² + t: x' = 3t² − 4t + 1, x'' = 6t − 4. Central and one-sided
        // second-order formulas are exact for quadratics; for a cubic the error is
        // O(h²)·x''' = small and known: central 2nd difference of t³ is exact (6t).
        let fs = 50.0;
        let t: Vec<f64> = (0..20).map(|i| i as f64 / fs).collect();
        let x: Vec<f64> = t.iter().map(|t| t * t * t - 2.0 * t * t + t).collect();
        let d1 = first_derivative(&x, fs);
        let d2 = second_derivative(&x, fs);
        let h = 1.0 / fs;
        for i in 1..19 {
            // Central first difference of t³ has error h² (x'''/6 · h² = h²).
            assert_relative_eq!(
                d1[i],
                3.0 * t[i] * t[i] - 4.0 * t[i] + 1.0 + h * h,
                epsilon = 1e-9
            );
            assert_relative_eq!(d2[i], 6.0 * t[i] - 4.0, epsilon = 1e-8);
        }
        // One-sided first derivative error for t³: −2h²·(x'''/6)·... check just the order.
        assert!((d1[0] - 1.0).abs() < 3.0 * h * h);
        assert!((d1[19] - (3.0 * t[19] * t[19] - 4.0 * t[19] + 1.0)).abs() < 3.0 * h * h);
        // The 4-point one-sided 2nd derivative is exact for cubics.
        assert_relative_eq!(d2[0], -4.0, epsilon = 1e-8);
        assert_relative_eq!(d2[19], 6.0 * t[19] - 4.0, epsilon = 1e-8);
    }

    #[test]
    fn second_derivative_of_a_sine_converges() {
        let fs = 1000.0;
        let x: Vec<f64> = (0..1000)
            .map(|i| (2.0 * PI * 2.0 * i as f64 / fs).sin())
            .collect();
        let d2 = second_derivative(&x, fs);
        let w2 = (2.0 * PI * 2.0_f64).powi(2);
        for (i, v) in d2.iter().enumerate() {
            assert!((v + w2 * x[i]).abs() < 1e-2 * w2, "sample {i}");
        }
    }

    #[test]
    fn short_series_do_not_panic() {
        assert!(second_derivative(&[], 10.0).is_empty());
        assert_eq!(second_derivative(&[1.0, 2.0], 10.0), vec![0.0, 0.0]);
        assert_eq!(second_derivative(&[0.0, 1.0, 4.0], 1.0), vec![2.0; 3]);
        assert_eq!(first_derivative(&[1.0], 10.0), vec![0.0]);
        assert_eq!(first_derivative(&[1.0, 2.0], 10.0), vec![10.0, 10.0]);
    }

    #[test]
    fn segment_angle_is_counter_clockwise_from_plus_y_and_unwrapped() {
        let o = Vec2::zeros();
        // A point turning counter-clockwise by 0.9 rad per frame through several turns.
        let to: Vec<Vec2> = (0..30)
            .map(|i| Vec2::new((0.9 * i as f64).cos(), (0.9 * i as f64).sin()))
            .collect();
        let from = vec![o; 30];
        let a = segment_angle(&from, &to);
        for (i, v) in a.iter().enumerate() {
            assert_relative_eq!(*v, 0.9 * i as f64, epsilon = 1e-12);
        }
        // Straight up is +π/2.
        assert_relative_eq!(segment_angle(&[o], &[Vec2::new(0.0, 1.0)])[0], PI / 2.0);
    }

    #[test]
    fn segment_motion_of_a_rotating_rod() {
        // Rod of length 1 rotating at constant angular acceleration about its distal end:
        // θ = θ0 + ½αt², CoM at the middle.
        let fs = 200.0;
        let alpha = 3.0;
        let theta: Vec<f64> = (0..100)
            .map(|i| 0.2 + 0.5 * alpha * (i as f64 / fs).powi(2))
            .collect();
        let distal = vec![Vec2::new(0.1, 0.2); 100];
        let proximal: Vec<Vec2> = theta
            .iter()
            .map(|t| Vec2::new(0.1 + t.cos(), 0.2 + t.sin()))
            .collect();
        let com: Vec<Vec2> = distal
            .iter()
            .zip(&proximal)
            .map(|(d, p)| (d + p) / 2.0)
            .collect();
        let m = segment_motion("rod", 2.0, 0.1, &distal, &proximal, &com, fs);
        assert_eq!(m.name, "rod");
        for v in &m.angular_acc {
            assert_relative_eq!(*v, alpha, epsilon = 1e-6);
        }
        // CoM acceleration: tangential α r and centripetal ω² r with r = 0.5.
        for (i, &th) in theta.iter().enumerate().take(90).skip(10) {
            let t = i as f64 / fs;
            let w = alpha * t;
            let want = Vec2::new(-th.sin(), th.cos()) * alpha * 0.5
                - Vec2::new(th.cos(), th.sin()) * w * w * 0.5;
            assert_relative_eq!(m.com_acc[i].x, want.x, epsilon = 1e-3);
            assert_relative_eq!(m.com_acc[i].y, want.y, epsilon = 1e-3);
        }
    }
}
