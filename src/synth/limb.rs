//! One limb of a synthetic horse: analytic kinematics, GRF shapes and the exact joint
//! force at its top.
//!
//! Cycle time `tc` is the time since this limb's platform strike; it may be negative or
//! exceed a stride (the motion repeats with the stride; the platform sees one stance).
//! Positions are in m, `y` relative to where the hoof stood at the platform strike.
//!
//! The limb hangs between two prescribed paths: the hoof (fixed in stance, a C² arc in
//! swing) and the top of the limb, which moves with the trunk at the walking speed with a
//! small vertical oscillation. The segments' orientations within a distal and a proximal
//! group follow a mean pose plus a swing flexion; the two groups' directions are solved by
//! two-link inverse kinematics, so the heavy proximal segments move smoothly in swing, as
//! they do on a horse, instead of being flung by the hoof.

use std::f64::consts::PI;

use rand::Rng;

use crate::model::invdyn::{solve_chain, SegmentMotion};
use crate::model::segments::{com_position, scale, Chain, ScaledSegment, SegmentTable};
use crate::model::Vec2;

/// Mean orientation (deg from vertical, positive when the proximal end is cranial of the
/// distal end) and the extra rotation at mid-swing, per segment distal to proximal.
const FORE_POSE_DEG: [(f64, f64); 5] = [
    (-35.0, 30.0),
    (0.0, 40.0),
    (0.0, -15.0),
    (35.0, 0.0),
    (-30.0, 0.0),
];
const HIND_POSE_DEG: [(f64, f64); 4] = [(-35.0, 30.0), (-5.0, -20.0), (35.0, 15.0), (-30.0, 10.0)];

/// A synthetic limb.
#[derive(Debug, Clone)]
pub struct Limb {
    pub chain: Chain,
    /// Landmarks distal to proximal (`fore_coffin` … `fore_scapula`).
    pub landmark_names: Vec<String>,
    pub segment_names: Vec<String>,
    pub lengths_m: Vec<f64>,
    segments: Vec<ScaledSegment>,
    mean_rad: Vec<f64>,
    swing_rad: Vec<f64>,
    /// Segments `0..split` form the distal group (hoof to the IK joint), the rest the
    /// proximal group.
    split: usize,
    /// +1 or −1: which way the IK joint bends (from the mean pose).
    bend: f64,
    /// Height of the top above the ground (m) and its vertical oscillation amplitude (m).
    top_z_m: f64,
    top_bob_m: f64,
    stride_time_s: f64,
    duty: f64,
    stride_length_m: f64,
    lift_m: f64,
    hoof_z_m: f64,
    peak_grf_z_n: f64,
    /// Vertical shape: `sin(πu) + c3 sin(3πu) + skew sin(2πu) sin(πu)`, normalised.
    c3: f64,
    skew: f64,
    shape_max: f64,
    /// Craniocaudal shape: `peak · (brake · (−sin 2πu) + push · sin πu)`.
    brake: f64,
    push: f64,
}

impl Limb {
    /// A limb of a horse of `mass_kg` whose linear size is `size` times the reference
    /// horse's, walking with the given stride time (s), duty factor, speed (m/s) and peak
    /// vertical GRF (N).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        table: &SegmentTable,
        chain: Chain,
        mass_kg: f64,
        size: f64,
        stride_time_s: f64,
        duty: f64,
        speed_m_s: f64,
        peak_grf_z_n: f64,
        rng: &mut impl Rng,
    ) -> Limb {
        let defs: Vec<_> = table.chain(chain).collect();
        let pose: &[(f64, f64)] = match chain {
            Chain::Fore => &FORE_POSE_DEG,
            Chain::Hind => &HIND_POSE_DEG,
        };
        let lengths_m: Vec<f64> = defs
            .iter()
            .map(|d| d.ref_length_m * size * rng.random_range(0.97..1.03))
            .collect();
        let segments = defs
            .iter()
            .zip(&lengths_m)
            .map(|(d, &l)| scale(d, mass_kg, l))
            .collect();
        let mut landmark_names = vec![defs[0].distal.clone()];
        landmark_names.extend(defs.iter().map(|d| d.proximal.clone()));
        let jitter = |rng: &mut dyn rand::RngCore| rng.random_range(-3.0..3.0f64);
        let mean_rad: Vec<f64> = pose
            .iter()
            .take(defs.len())
            .map(|p| (p.0 + jitter(rng)).to_radians())
            .collect();
        let swing_rad: Vec<f64> = pose
            .iter()
            .take(defs.len())
            .map(|p| p.1.to_radians())
            .collect();
        let (c3, brake, push) = match chain {
            Chain::Fore => (0.22, 0.09, 0.0),
            Chain::Hind => (0.15, 0.05, 0.03),
        };
        let skew = rng.random_range(-0.08..0.08);
        let mut limb = Limb {
            chain,
            landmark_names,
            segment_names: defs.iter().map(|d| d.name.clone()).collect(),
            lengths_m,
            segments,
            mean_rad,
            swing_rad,
            split: match chain {
                Chain::Fore => 3,
                Chain::Hind => 2,
            },
            bend: 1.0,
            top_z_m: 0.0,
            top_bob_m: 0.015 * size,
            stride_time_s,
            duty,
            stride_length_m: speed_m_s * stride_time_s,
            lift_m: match chain {
                Chain::Fore => 0.10,
                Chain::Hind => 0.08,
            } * size,
            hoof_z_m: super::COFFIN_HEIGHT_M * size,
            peak_grf_z_n,
            c3,
            skew,
            shape_max: 1.0,
            brake,
            push,
        };
        limb.shape_max = (0..=2000)
            .map(|i| limb.raw_shape(i as f64 / 2000.0))
            .fold(0.0, f64::max);
        limb.place_top();
        limb
    }

    /// The two groups' vectors for the given segment orientations (rad from vertical).
    fn group_vectors(&self, theta: &[f64]) -> (Vec2, Vec2) {
        let v = |i: usize| {
            Vec2::new(
                self.lengths_m[i] * theta[i].sin(),
                self.lengths_m[i] * theta[i].cos(),
            )
        };
        let lower = (0..self.split).map(v).fold(Vec2::zeros(), |a, b| a + b);
        let upper = (self.split..self.lengths_m.len())
            .map(v)
            .fold(Vec2::zeros(), |a, b| a + b);
        (lower, upper)
    }

    /// The top's height: the highest for which the chain, in its pose of the moment,
    /// never needs more than 95% of its reach over the stride (a straightened limb would
    /// make a kink in the kinematics). The bend direction is the mean pose's.
    fn place_top(&mut self) {
        let (lower, upper) = self.group_vectors(&self.mean_rad);
        let d = lower + upper;
        self.bend = if crate::model::cross2(d, lower) >= 0.0 {
            1.0
        } else {
            -1.0
        };
        let times: Vec<f64> = (0..400)
            .map(|i| i as f64 / 400.0 * self.stride_time_s)
            .collect();
        let fits = |limb: &Limb| {
            times.iter().all(|&t| {
                let (lo, up) = limb.group_vectors(&limb.pose(t));
                (limb.top(t) - limb.hoof(t)).norm() <= 0.95 * (lo.norm() + up.norm())
            })
        };
        let (mut lo, mut hi) = (
            self.hoof_z_m + 0.3 * d.norm(),
            self.hoof_z_m + d.norm() + 0.5,
        );
        for _ in 0..50 {
            self.top_z_m = 0.5 * (lo + hi);
            if fits(self) {
                lo = self.top_z_m;
            } else {
                hi = self.top_z_m;
            }
        }
        self.top_z_m = lo;
    }

    /// The top of the limb: with the trunk at the walking speed, above the hoof at
    /// mid-stance, bobbing twice per stride by `top_bob_m`.
    pub fn top(&self, tc: f64) -> Vec2 {
        let w = 2.0 * PI / self.stride_time_s;
        let speed = self.stride_length_m / self.stride_time_s;
        let t_mid = 0.5 * self.stance_s();
        Vec2::new(
            speed * (tc - t_mid),
            self.top_z_m + self.top_bob_m * (2.0 * w * (tc - t_mid)).cos(),
        )
    }

    fn raw_shape(&self, u: f64) -> f64 {
        (PI * u).sin()
            + self.c3 * (3.0 * PI * u).sin()
            + self.skew * (2.0 * PI * u).sin() * (PI * u).sin()
    }

    /// Position in the current stride and the number of whole strides since the strike.
    fn split(&self, tc: f64) -> (f64, f64) {
        let k = (tc / self.stride_time_s).floor();
        (tc - k * self.stride_time_s, k)
    }

    fn stance_s(&self) -> f64 {
        self.duty * self.stride_time_s
    }

    /// Swing progress in [0, 1], or `None` in stance.
    fn swing_u(&self, c: f64) -> Option<f64> {
        (c >= self.stance_s())
            .then(|| (c - self.stance_s()) / (self.stride_time_s - self.stance_s()))
    }

    /// The coffin joint: fixed in stance; in swing forward by `S·(u − sin 2πu / 2π)` and up by
    /// `lift · sin⁴ πu`, both with zero velocity and acceleration at lift-off and strike (C²).
    pub fn hoof(&self, tc: f64) -> Vec2 {
        let (c, k) = self.split(tc);
        let y0 = k * self.stride_length_m;
        match self.swing_u(c) {
            None => Vec2::new(y0, self.hoof_z_m),
            Some(u) => Vec2::new(
                y0 + self.stride_length_m * (u - (2.0 * PI * u).sin() / (2.0 * PI)),
                self.hoof_z_m + self.lift_m * (PI * u).sin().powi(4),
            ),
        }
    }

    /// Segment orientations within their groups (rad from vertical, cranial positive):
    /// the mean pose plus a swing flexion `sin⁴ πu` (C² at lift-off and strike).
    fn pose(&self, tc: f64) -> Vec<f64> {
        let (c, _) = self.split(tc);
        let flex = self
            .swing_u(c)
            .map(|u| (PI * u).sin().powi(4))
            .unwrap_or(0.0);
        self.mean_rad
            .iter()
            .zip(&self.swing_rad)
            .map(|(m, s)| m + s * flex)
            .collect()
    }

    /// Segment orientations (rad from vertical, cranial positive): the pose with each group
    /// turned so that the chain joins the hoof to the top (two-link inverse kinematics).
    pub fn angles(&self, tc: f64) -> Vec<f64> {
        let pose = self.pose(tc);
        let (lower, upper) = self.group_vectors(&pose);
        let (l1, l2) = (lower.norm(), upper.norm());
        let d = self.top(tc) - self.hoof(tc);
        let dist = d.norm().clamp((l1 - l2).abs() + 1e-9, l1 + l2 - 1e-9);
        let cos_a = ((l1 * l1 + dist * dist - l2 * l2) / (2.0 * l1 * dist)).clamp(-1.0, 1.0);
        // Angles here are counter-clockwise from +y; a segment's θ from vertical is π/2 − that.
        let ccw = |v: Vec2| v.y.atan2(v.x);
        let lower_dir = ccw(d) + self.bend * cos_a.acos();
        let elbow = Vec2::new(l1 * lower_dir.cos(), l1 * lower_dir.sin());
        let upper_dir = ccw(d - elbow);
        let turn_lower = lower_dir - ccw(lower);
        let turn_upper = upper_dir - ccw(upper);
        pose.iter()
            .enumerate()
            .map(|(i, th)| {
                th - if i < self.split {
                    turn_lower
                } else {
                    turn_upper
                }
            })
            .collect()
    }

    /// Landmarks distal to proximal, built up from the hoof.
    pub fn landmarks(&self, tc: f64) -> Vec<Vec2> {
        let mut p = self.hoof(tc);
        let mut out = Vec::with_capacity(self.lengths_m.len() + 1);
        out.push(p);
        for (theta, l) in self.angles(tc).iter().zip(&self.lengths_m) {
            p += Vec2::new(l * theta.sin(), l * theta.cos());
            out.push(p);
        }
        out
    }

    /// The GRF of the stance in the current stride (N): `(y, z)`.
    pub fn stance_grf(&self, tc: f64) -> Vec2 {
        let (c, _) = self.split(tc);
        if c >= self.stance_s() {
            return Vec2::zeros();
        }
        let u = c / self.stance_s();
        let z = self.peak_grf_z_n * self.raw_shape(u) / self.shape_max;
        let y =
            self.peak_grf_z_n * (-self.brake * (2.0 * PI * u).sin() + self.push * (PI * u).sin());
        Vec2::new(y, z.max(0.0))
    }

    /// The GRF the platform sees: the stance that starts at `tc = 0` only.
    pub fn platform_grf(&self, tc: f64) -> Vec2 {
        if (0.0..self.stride_time_s).contains(&tc) {
            self.stance_grf(tc)
        } else {
            Vec2::zeros()
        }
    }

    /// Where the GRF acts in stance: the centre of pressure, ahead of the coffin joint on
    /// the ground (`z = 0`).
    fn grf_point(&self, tc: f64) -> Vec2 {
        Vec2::new(self.hoof(tc).x + super::COP_AHEAD_M, 0.0)
    }

    /// `|P_top|` (N) over one stride from the strike, `n` samples at `fs_hz`, from the exact
    /// analytic kinematics (accelerations by a 4th-order central difference of the analytic
    /// positions with a 0.1 ms step: truncation and rounding errors far below 1e-3 m/s²).
    pub fn top_force_cycle(&self, n: usize, fs_hz: f64) -> Vec<f64> {
        let times: Vec<f64> = (0..n).map(|i| i as f64 / fs_hz).collect();
        let chain = self.motions(&times);
        let grf: Vec<Vec2> = times.iter().map(|&t| self.stance_grf(t)).collect();
        let point: Vec<Vec2> = times.iter().map(|&t| self.grf_point(t)).collect();
        let loads = solve_chain(&chain, &grf, &point);
        let top = loads.last().expect("a chain has segments");
        top.force.iter().map(|f| f.norm()).collect()
    }

    fn motions(&self, times: &[f64]) -> Vec<SegmentMotion> {
        const H: f64 = 1e-4;
        let d2 = |f: &dyn Fn(f64) -> f64, t: f64| {
            (-f(t + 2.0 * H) + 16.0 * f(t + H) - 30.0 * f(t) + 16.0 * f(t - H) - f(t - 2.0 * H))
                / (12.0 * H * H)
        };
        self.segments
            .iter()
            .enumerate()
            .map(|(i, seg)| {
                let com = |t: f64| {
                    let p = self.landmarks(t);
                    com_position(seg.com_along, seg.com_perp, p[i], p[i + 1])
                };
                let angle = |t: f64| {
                    let p = self.landmarks(t);
                    let v = p[i + 1] - p[i];
                    v.y.atan2(v.x)
                };
                SegmentMotion {
                    name: seg.name.clone(),
                    mass_kg: seg.mass_kg,
                    inertia_kgm2: seg.inertia_kgm2,
                    distal: times.iter().map(|&t| self.landmarks(t)[i]).collect(),
                    proximal: times.iter().map(|&t| self.landmarks(t)[i + 1]).collect(),
                    com: times.iter().map(|&t| com(t)).collect(),
                    com_acc: times
                        .iter()
                        .map(|&t| Vec2::new(d2(&|s| com(s).x, t), d2(&|s| com(s).y, t)))
                        .collect(),
                    angular_acc: times.iter().map(|&t| d2(&angle, t)).collect(),
                }
            })
            .collect()
    }
}
