//! One limb of a synthetic horse: analytic kinematics, GRF shapes and the exact joint
//! force at its top.
//!
//! Cycle time `tc` is the time since this limb's platform strike; it may be negative or
//! exceed a stride (the motion repeats with the stride; the platform sees one stance).
//! Positions are in m, `y` relative to where the hoof stood at the platform strike.

use std::f64::consts::PI;

use rand::Rng;

use crate::model::invdyn::{solve_chain, SegmentMotion};
use crate::model::segments::{com_position, scale, Chain, ScaledSegment, SegmentTable};
use crate::model::Vec2;

/// Mean orientation (deg from vertical, positive when the proximal end is cranial of the
/// distal end) and the extra rotation at mid-swing, per segment distal to proximal.
const FORE_POSE_DEG: [(f64, f64); 5] = [(-35.0, 30.0), (0.0, 40.0), (0.0, -15.0), (35.0, 0.0), (-30.0, 0.0)];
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
    amplitude_rad: f64,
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
        let lengths_m: Vec<f64> = defs.iter().map(|d| d.ref_length_m * size * rng.random_range(0.97..1.03)).collect();
        let segments = defs.iter().zip(&lengths_m).map(|(d, &l)| scale(d, mass_kg, l)).collect();
        let mut landmark_names = vec![defs[0].distal.clone()];
        landmark_names.extend(defs.iter().map(|d| d.proximal.clone()));
        let jitter = |rng: &mut dyn rand::RngCore| rng.random_range(-3.0..3.0f64);
        let mean_rad: Vec<f64> = pose.iter().take(defs.len()).map(|p| (p.0 + jitter(rng)).to_radians()).collect();
        let swing_rad: Vec<f64> = pose.iter().take(defs.len()).map(|p| p.1.to_radians()).collect();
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
            amplitude_rad: 0.0,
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
        limb.shape_max = (0..=2000).map(|i| limb.raw_shape(i as f64 / 2000.0)).fold(0.0, f64::max);
        limb.amplitude_rad = limb.amplitude_for_stance_travel();
        limb
    }

    /// The whole-limb rotation amplitude for which the top travels `D · S` while the hoof
    /// stands still (the body moves on at the walking speed during stance).
    fn amplitude_for_stance_travel(&self) -> f64 {
        let target = self.duty * self.stride_length_m;
        let s = (PI * self.duty).sin();
        let travel = |a: f64| -> f64 {
            self.mean_rad
                .iter()
                .zip(&self.lengths_m)
                .map(|(m, l)| l * ((m + a * s).sin() - (m - a * s).sin()))
                .sum()
        };
        let (mut lo, mut hi) = (0.0, 1.2);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if travel(mid) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    fn raw_shape(&self, u: f64) -> f64 {
        (PI * u).sin() + self.c3 * (3.0 * PI * u).sin() + self.skew * (2.0 * PI * u).sin() * (PI * u).sin()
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
        (c >= self.stance_s()).then(|| (c - self.stance_s()) / (self.stride_time_s - self.stance_s()))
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

    /// Segment orientations (rad from vertical, cranial positive): the mean pose, a
    /// whole-limb rotation `A sin(ω (c − D T / 2))` that carries the body over the planted
    /// hoof, and a swing flexion `sin⁴ πu` (C² at lift-off and strike).
    pub fn angles(&self, tc: f64) -> Vec<f64> {
        let (c, _) = self.split(tc);
        let w = 2.0 * PI / self.stride_time_s;
        let rot = self.amplitude_rad * (w * (c - 0.5 * self.stance_s())).sin();
        let flex = self.swing_u(c).map(|u| (PI * u).sin().powi(4)).unwrap_or(0.0);
        self.mean_rad.iter().zip(&self.swing_rad).map(|(m, s)| m + rot + s * flex).collect()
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
        let y = self.peak_grf_z_n * (-self.brake * (2.0 * PI * u).sin() + self.push * (PI * u).sin());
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
            (-f(t + 2.0 * H) + 16.0 * f(t + H) - 30.0 * f(t) + 16.0 * f(t - H) - f(t - 2.0 * H)) / (12.0 * H * H)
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
