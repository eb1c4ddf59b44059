//! The recording's world over time: its parts blended one into the next ([`Plan`]), the
//! phone's orientation and the load's specific force at each moment ([`Scene`]), and the
//! readings the phone's sensors make of them.

use std::f64::consts::PI;

use nalgebra::{Rotation3, UnitQuaternion};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::motion::{motion_at, saddle_share, stride_hz_of, turn_and_lean, STRIDE_LENGTH_M};
use super::{ImuParams, Part, Reading};
use crate::model::imu::Vec3;
use crate::model::STANDARD_GRAVITY_M_S2 as G;

/// Seconds a handling part turns the phone over.
pub const HANDLING_TURN_S: f64 = 2.0;

/// Waves a hand's jolts are made of, on each axis (about 2 m/s² RMS in all: a phone being
/// handled reads 0.1–0.35 g of irregular motion).
pub(super) const JOLT_WAVES: usize = 12;

/// Seconds over which one part gives way to the next.
pub(super) const BLEND_S: f64 = 0.5;

/// A smooth step from 0 (before `at − BLEND_S/2`) to 1 (after `at + BLEND_S/2`).
pub(super) fn step(t: f64, at: f64) -> f64 {
    let x = ((t - at) / BLEND_S + 0.5).clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// The parts of a recording with their start times, and its length.
pub(super) struct Plan {
    pub(super) parts: Vec<(f64, Part)>,
    pub(super) seconds: f64,
}

impl Plan {
    pub(super) fn of(params: &ImuParams) -> Plan {
        let list: Vec<Part> = if params.parts.is_empty() {
            vec![Part::Walk {
                seconds: params.seconds,
            }]
        } else {
            params.parts.clone()
        };
        let mut at = 0.0;
        let parts = list
            .into_iter()
            .map(|p| {
                let start = at;
                at += p.seconds();
                (start, p)
            })
            .collect();
        Plan { parts, seconds: at }
    }

    /// The parts that count at `t` and each one's weight (they sum to 1).
    pub(super) fn weights(&self, t: f64) -> impl Iterator<Item = (Part, f64)> + '_ {
        let n = self.parts.len();
        self.parts
            .iter()
            .enumerate()
            .filter_map(move |(k, &(start, part))| {
                let end = self.parts.get(k + 1).map_or(f64::INFINITY, |p| p.0);
                let rise = if k == 0 { 1.0 } else { step(t, start) };
                let fall = if k + 1 == n { 0.0 } else { step(t, end) };
                let w = rise - fall;
                (w > 0.0).then_some((part, w))
            })
    }

    /// The part at `t`.
    pub(super) fn at(&self, t: f64) -> Part {
        self.parts
            .iter()
            .rev()
            .find(|(start, _)| *start <= t)
            .map_or(self.parts[0].1, |p| p.1)
    }
}

/// The state of the world at one moment: the phone's orientation in it, and the load's
/// specific force in the world's frame.
pub(super) struct Moment {
    pub(super) phone: Rotation3<f64>,
    pub(super) force: Vec3,
}

/// What the recording's moments are made from.
pub(super) struct Scene<'a> {
    pub(super) params: &'a ImuParams,
    pub(super) plan: Plan,
    /// The phone's orientation on the saddle before each handling part and after it (one
    /// more than there are handlings).
    pub(super) seated: Vec<Rotation3<f64>>,
    pub(super) drift_axis: nalgebra::Unit<Vec3>,
    /// The jolts of a hand: (amplitude m/s², angular frequency rad/s, phase) of each of a
    /// dozen waves per axis, at frequencies that share no rhythm.
    pub(super) jolts: [[(f64, f64, f64); JOLT_WAVES]; 3],
}

impl Scene<'_> {
    /// The moment at time `t`, the stride phase then being `phase` and the heading `heading`.
    pub(super) fn moment(&self, t: f64, phase: f64, heading: f64) -> Moment {
        let p = self.params;
        let (mut motion, mut share, mut lean, mut inwards) = (Vec3::zeros(), 0.0, 0.0, 0.0);
        for (part, w) in self.plan.weights(t) {
            motion += motion_at(part, phase, p.asymmetry) * w;
            share += saddle_share(part) * w;
            let (turn, leaning) = turn_and_lean(part);
            lean += leaning * w;
            if let Part::Circle { .. } = part {
                inwards += STRIDE_LENGTH_M * p.stride_hz * turn * w;
            }
            if let Part::Handling { .. } = part {
                motion += self.jolt(t) * w;
            }
        }
        let w = 2.0 * PI * phase;
        let pitch = share * p.pitch_deg.to_radians() * (2.0 * w + 0.7).sin();
        let list = share * p.list_deg.to_radians() * (w + 0.2).sin();
        let twist = share * p.twist_deg.to_radians() * (w - 1.1).sin();
        // Leaning towards the centre (+y, left, for a turn to the left) is a roll of −lean.
        let saddle = Rotation3::from_euler_angles(list - lean, pitch, twist);
        let drift = Rotation3::from_axis_angle(
            &self.drift_axis,
            (p.drift_deg_per_min * t / 60.0).to_radians(),
        );
        let phone = Rotation3::from_axis_angle(&Vec3::z_axis(), heading)
            * saddle
            * self.seated_at(t)
            * drift;
        // The load's acceleration in the level frame, with the circle's towards its centre.
        let level = motion + Vec3::new(0.0, inwards, 0.0);
        let force =
            Rotation3::from_axis_angle(&Vec3::z_axis(), heading) * level + Vec3::new(0.0, 0.0, G);
        Moment { phone, force }
    }

    /// The phone's orientation on the saddle at `t`: turned smoothly from one seat to the
    /// next in the middle of each handling part, over [`HANDLING_TURN_S`] (or the whole part
    /// if it is shorter), the hand's jolts before and after (a phone is turned by 15–90°
    /// within 1–4 s when it is put in place or taken off).
    pub(super) fn seated_at(&self, t: f64) -> Rotation3<f64> {
        let mut k = 0;
        for &(start, part) in &self.plan.parts {
            if let Part::Handling { seconds } = part {
                if t < start {
                    break;
                }
                let turn = HANDLING_TURN_S.min(seconds);
                let x = ((t - start - (seconds - turn) / 2.0) / turn).clamp(0.0, 1.0);
                let s = x * x * (3.0 - 2.0 * x);
                if x < 1.0 {
                    // By quaternions: a rotation matrix's own slerp can leave it a rounding off
                    // orthonormal, and its angle's arccosine then NaN.
                    let (a, b) = (
                        UnitQuaternion::from_rotation_matrix(&self.seated[k]),
                        UnitQuaternion::from_rotation_matrix(&self.seated[k + 1]),
                    );
                    return a.slerp(&b, s).to_rotation_matrix();
                }
                k += 1;
            }
        }
        self.seated[k]
    }

    /// A hand's jolts at `t`, m/s².
    pub(super) fn jolt(&self, t: f64) -> Vec3 {
        Vec3::from_fn(|axis, _| {
            self.jolts[axis]
                .iter()
                .map(|&(a, f, ph)| a * (f * t + ph).sin())
                .sum()
        })
    }
}

/// The phone's sensors: the accelerometer's gain and noise, the gyroscope's bias and noise.
pub(super) struct Sensor {
    pub(super) gain: f64,
    pub(super) bias: Vec3,
    pub(super) noise: Normal<f64>,
    pub(super) gyro_noise: Normal<f64>,
}

/// The readings of `scene`: the moments on a grid of half steps (the gyroscope's rate is
/// the turn between the moments either side of a reading), less those within gaps, clipped
/// at the sensor's range.
pub(super) fn scene_readings(
    scene: &Scene<'_>,
    sensor: &Sensor,
    rng: &mut ChaCha8Rng,
    gyro_rng: &mut ChaCha8Rng,
) -> Vec<Reading> {
    let p = scene.params;
    let dt = 1.0 / p.fs_hz;
    let n = (scene.plan.seconds * p.fs_hz) as usize;
    let (mut phase, mut heading) = (0.0f64, 0.0f64);
    let mut rows = Vec::with_capacity(n);
    let mut before = scene.moment(-dt / 2.0, phase, heading);
    let advance = |t: f64, phase: &mut f64, heading: &mut f64, h: f64| {
        let (mut f, mut turn) = (0.0, 0.0);
        for (part, w) in scene.plan.weights(t) {
            f += stride_hz_of(part, p.stride_hz) * w;
            turn += turn_and_lean(part).0 * w;
        }
        *phase += f * h;
        *heading += turn * h;
    };
    for i in 0..n {
        let t = i as f64 / p.fs_hz;
        advance(t - dt / 4.0, &mut phase, &mut heading, dt / 2.0);
        let now = scene.moment(t, phase.fract(), heading);
        let (mut ahead_phase, mut ahead_heading) = (phase, heading);
        advance(t + dt / 4.0, &mut ahead_phase, &mut ahead_heading, dt / 2.0);
        let after = scene.moment(t + dt / 2.0, ahead_phase.fract(), ahead_heading);
        let turn = before.phone.inverse() * after.phone;
        let mut gyro = UnitQuaternion::from_rotation_matrix(&turn).scaled_axis() / dt + sensor.bias;
        let mut acc = now.phone.inverse() * now.force * sensor.gain;
        for k in 0..3 {
            acc[k] += sensor.noise.sample(rng);
            gyro[k] += sensor.gyro_noise.sample(gyro_rng);
        }
        if let Some(range) = p.range_g {
            acc = acc.map(|v| v.clamp(-range * G, range * G));
        }
        let gravity = now.phone.inverse() * Vec3::new(0.0, 0.0, G);
        (phase, heading) = (ahead_phase, ahead_heading);
        before = after;
        if !matches!(scene.plan.at(t), Part::Gap { .. }) {
            rows.push(Reading {
                t,
                acc,
                gravity,
                gyro,
            });
        }
    }
    rows
}
