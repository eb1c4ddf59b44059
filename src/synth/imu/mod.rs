//! Synthetic phone recordings with a known truth (docs/model.md#field-measurement):
//! a back-force profile under the 12 kg reference load, its vertical acceleration
//! `a_v = F/m − g` with fore-aft and side-to-side motion, seen by a phone held in a random
//! fixed orientation with a gain error and noise, written in each app's layout
//! ([`crate::ingest::imu::ImuFormat`]). The truth comes back beside the file, so tests can
//! check the reader and the analysis against it.

use std::f64::consts::PI;

use nalgebra::{Rotation3, UnitQuaternion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::ingest::imu::{ImuFormat, Platform};
use crate::model::imu::timeline::SegmentKind;
use crate::model::imu::{Vec3, REFERENCE_LOAD_KG};
use crate::model::STANDARD_GRAVITY_M_S2 as G;

/// What to record.
#[derive(Debug, Clone)]
pub struct ImuParams {
    pub seed: u64,
    pub format: ImuFormat,
    pub seconds: f64,
    pub fs_hz: f64,
    pub stride_hz: f64,
    /// Noise SD on each axis, m/s².
    pub noise_m_s2: f64,
    /// Readings in g instead of m/s² (the plain format only; the apps write m/s²).
    pub in_g: bool,
    /// The saddle's pitching, degrees either side, twice per stride (with each step), which
    /// the phone follows; 0 keeps the phone's orientation fixed.
    pub pitch_deg: f64,
    /// Write the gyroscope: the plain format's `gyr_*_rad_s` columns, Sensor Logger's
    /// `Gyroscope.csv`. Xsens DOT always writes its `Gyr_*` columns.
    pub gyro: bool,
    /// Noise SD of the gyroscope on each axis, rad/s.
    pub gyro_noise_rad_s: f64,
    /// A constant bias of the gyroscope, rad/s, in a random direction (a phone's calibrated
    /// gyroscope keeps about 0.1°/s).
    pub gyro_bias_rad_s: f64,
    /// The phone's platform (Sensor Logger): an iPhone's readings carry the opposite sign
    /// unless `standardised`.
    pub platform: Platform,
    pub standardised: bool,
    /// What the recording holds, in order; empty: one walk of `seconds`.
    pub parts: Vec<Part>,
    /// The walk's two halves unequal by this (1: the usual walk; 0: alike, as a sound
    /// horse's): [`vertical_at`].
    pub asymmetry: f64,
    /// The saddle's list (roll) and twist (yaw), degrees either side, once a stride.
    pub list_deg: f64,
    pub twist_deg: f64,
    /// The phone turning slowly on the saddle, degrees a minute, about a random axis.
    pub drift_deg_per_min: f64,
    /// The accelerometer's range, g: readings beyond it are clipped (a ±2 g sensor at the
    /// canter). None: no limit.
    pub range_g: Option<f64>,
    /// The phone lies flat on the saddle (its z axis up, as in a saddle pad's pocket) rather
    /// than in a random orientation.
    pub upright: bool,
}

impl Default for ImuParams {
    fn default() -> Self {
        ImuParams {
            seed: 1,
            format: ImuFormat::Plain,
            seconds: 90.0,
            fs_hz: 100.0,
            stride_hz: 0.8,
            noise_m_s2: 0.05,
            in_g: false,
            pitch_deg: 0.0,
            gyro: false,
            gyro_noise_rad_s: 0.005,
            gyro_bias_rad_s: 0.002,
            platform: Platform::Android,
            standardised: false,
            parts: Vec::new(),
            asymmetry: 1.0,
            list_deg: 0.0,
            twist_deg: 0.0,
            drift_deg_per_min: 0.0,
            range_g: None,
            upright: false,
        }
    }
}

/// A stretch of a generated recording: what the horse (and the phone) did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Part {
    /// The walk at [`ImuParams::stride_hz`], straight.
    Walk { seconds: f64 },
    /// The walk on a circle, turning at `turn_deg_s`: the load's steady acceleration towards
    /// the centre is `v·ω` (`v` a stride of [`STRIDE_LENGTH_M`] a stride), and the horse
    /// leans in by `lean_deg` (about the fore-aft axis), which need not balance it (`tan θ =
    /// v·ω/g`): the phone's up then turns by the difference.
    Circle {
        seconds: f64,
        lean_deg: f64,
        turn_deg_s: f64,
    },
    /// Standing.
    Halt { seconds: f64 },
    /// A trot at `stride_hz`: two beats a stride, seven times the walk's vertical motion (a
    /// saddle's reads about 0.7 g RMS).
    Trot { seconds: f64, stride_hz: f64 },
    /// A canter at `stride_hz`: one beat a stride.
    Canter { seconds: f64, stride_hz: f64 },
    /// The phone handled: turned to a new orientation on the saddle with the jolts of a
    /// hand, the horse standing.
    Handling { seconds: f64 },
    /// A sharp turn (a U-turn, a turn on the forehand): the horse turns `degrees` at a slow
    /// walk.
    Turn { seconds: f64, degrees: f64 },
    /// No readings (the sensor's link dropped them) while the horse walks on.
    Gap { seconds: f64 },
}

impl Part {
    fn seconds(self) -> f64 {
        match self {
            Part::Walk { seconds }
            | Part::Circle { seconds, .. }
            | Part::Halt { seconds }
            | Part::Trot { seconds, .. }
            | Part::Canter { seconds, .. }
            | Part::Handling { seconds }
            | Part::Turn { seconds, .. }
            | Part::Gap { seconds } => seconds,
        }
    }

    /// What the analysis is to find the part to be.
    pub fn kind(self) -> SegmentKind {
        match self {
            Part::Walk { .. } | Part::Circle { .. } => SegmentKind::Walk,
            Part::Halt { .. } => SegmentKind::Halt,
            Part::Trot { .. } | Part::Canter { .. } => SegmentKind::OtherGait,
            Part::Handling { .. } => SegmentKind::Handling,
            Part::Turn { .. } => SegmentKind::Turn,
            Part::Gap { .. } => SegmentKind::Gap,
        }
    }
}

/// The truth of a recording.
#[derive(Debug, Clone)]
pub struct ImuTruth {
    /// The 12 kg force over one stride of the walk, N, 100 points from phase 0.
    pub force_n: Vec<f64>,
    /// The walk's stride frequency, Hz.
    pub stride_hz: f64,
    pub gain: f64,
    /// The fore-aft and side-to-side travel of the load over a stride of the walk, mm (peak
    /// to trough).
    pub ap_range_mm: f64,
    pub ml_range_mm: f64,
    /// Each part, as (start, end, kind), seconds from the first reading.
    pub parts: Vec<(f64, f64, SegmentKind)>,
    /// The stretches of walk (walks and circles in a row made one; a gap ends one), seconds.
    pub walks: Vec<(f64, f64)>,
}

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
const AP_M_S2: f64 = 0.8;
const ML_M_S2: f64 = 0.4;

/// The load's acceleration in the horse's level frame (fore, left, up), m/s², at stride
/// phase `p` of each gait: the walk's ([`vertical_at`], fore-aft twice a stride, side to side
/// once); a trot's, two beats a stride with seven times the motion; a canter's, one beat, its
/// peaks above 2 g.
fn motion_at(part: Part, p: f64, asymmetry: f64) -> Vec3 {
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
fn saddle_share(part: Part) -> f64 {
    match part {
        Part::Walk { .. } | Part::Circle { .. } | Part::Gap { .. } => 1.0,
        Part::Turn { .. } => 0.6,
        Part::Trot { .. } | Part::Canter { .. } => 2.0,
        Part::Halt { .. } | Part::Handling { .. } => 0.0,
    }
}

/// The stride frequency of a part, Hz.
fn stride_hz_of(part: Part, walk_hz: f64) -> f64 {
    match part {
        Part::Trot { stride_hz, .. } | Part::Canter { stride_hz, .. } => stride_hz,
        Part::Turn { .. } => 0.8 * walk_hz,
        _ => walk_hz,
    }
}

/// The heading's turn rate (rad/s) and the lean (rad) of a part.
fn turn_and_lean(part: Part) -> (f64, f64) {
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

/// Seconds a handling part turns the phone over.
pub const HANDLING_TURN_S: f64 = 2.0;

/// Waves a hand's jolts are made of, on each axis (about 2 m/s² RMS in all: a phone being
/// handled reads 0.1–0.35 g of irregular motion).
const JOLT_WAVES: usize = 12;

/// A walking stride's length, m: the walking speed is this times the stride frequency.
pub const STRIDE_LENGTH_M: f64 = 1.6;

/// Seconds over which one part gives way to the next.
const BLEND_S: f64 = 0.5;

/// A smooth step from 0 (before `at − BLEND_S/2`) to 1 (after `at + BLEND_S/2`).
fn step(t: f64, at: f64) -> f64 {
    let x = ((t - at) / BLEND_S + 0.5).clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// The parts of a recording with their start times, and its length.
struct Plan {
    parts: Vec<(f64, Part)>,
    seconds: f64,
}

impl Plan {
    fn of(params: &ImuParams) -> Plan {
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
    fn weights(&self, t: f64) -> impl Iterator<Item = (Part, f64)> + '_ {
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
    fn at(&self, t: f64) -> Part {
        self.parts
            .iter()
            .rev()
            .find(|(start, _)| *start <= t)
            .map_or(self.parts[0].1, |p| p.1)
    }
}

/// One reading as the phone sees it: acceleration with gravity, the gravity it senses
/// (an app's gravity channel: exact, of gravity's magnitude), and its rotation rate, all in
/// its own frame and Android's convention.
#[derive(Debug, Clone, Copy)]
pub struct Reading {
    pub t: f64,
    pub acc: Vec3,
    pub gravity: Vec3,
    pub gyro: Vec3,
}

/// The state of the world at one moment: the phone's orientation in it, and the load's
/// specific force in the world's frame.
struct Moment {
    phone: Rotation3<f64>,
    force: Vec3,
}

/// What the recording's moments are made from.
struct Scene<'a> {
    params: &'a ImuParams,
    plan: Plan,
    /// The phone's orientation on the saddle before each handling part and after it (one
    /// more than there are handlings).
    seated: Vec<Rotation3<f64>>,
    drift_axis: nalgebra::Unit<Vec3>,
    /// The jolts of a hand: (amplitude m/s², angular frequency rad/s, phase) of each of a
    /// dozen waves per axis, at frequencies that share no rhythm.
    jolts: [[(f64, f64, f64); JOLT_WAVES]; 3],
}

impl Scene<'_> {
    /// The moment at time `t`, the stride phase then being `phase` and the heading `heading`.
    fn moment(&self, t: f64, phase: f64, heading: f64) -> Moment {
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
    fn seated_at(&self, t: f64) -> Rotation3<f64> {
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
    fn jolt(&self, t: f64) -> Vec3 {
        Vec3::from_fn(|axis, _| {
            self.jolts[axis]
                .iter()
                .map(|&(a, f, ph)| a * (f * t + ph).sin())
                .sum()
        })
    }
}

/// The readings of a recording with `params`, and its truth.
pub fn readings(params: &ImuParams) -> (Vec<Reading>, ImuTruth) {
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let rot = Rotation3::from_euler_angles(
        rng.random_range(-PI..PI),
        rng.random_range(-PI / 2.0..PI / 2.0),
        rng.random_range(-PI..PI),
    );
    let rot = if params.upright {
        Rotation3::identity()
    } else {
        rot
    };
    let gain = rng.random_range(0.98..1.02);
    let noise = Normal::new(0.0, params.noise_m_s2.max(0.0)).expect("a finite SD");
    let gyro_noise = Normal::new(0.0, params.gyro_noise_rad_s.max(0.0)).expect("a finite SD");
    // The gyroscope's noise from its own stream, so the accelerometer's readings of a seed
    // are the same with or without it; the scene's handling and drift from a third.
    let mut gyro_rng = ChaCha8Rng::seed_from_u64(params.seed ^ 0x9E37_79B9_7F4A_7C15);
    let unit = Normal::new(0.0, 1.0).expect("a finite SD");
    let direction =
        |r: &mut ChaCha8Rng| Vec3::new(unit.sample(r), unit.sample(r), unit.sample(r)).normalize();
    let bias = direction(&mut gyro_rng) * params.gyro_bias_rad_s;
    let mut scene_rng = ChaCha8Rng::seed_from_u64(params.seed ^ 0x5851_F42D_4C95_7F2D);
    let plan = Plan::of(params);
    let handlings = plan
        .parts
        .iter()
        .filter(|(_, p)| matches!(p, Part::Handling { .. }))
        .count();
    let mut seated = vec![rot];
    for _ in 0..handlings {
        // A phone put in place or taken off is lifted and tilted, not only turned about the
        // vertical: the turn's axis lies within 30° of the horizontal (in the world's frame,
        // so that it tilts the phone's up by most of its angle).
        let d = direction(&mut scene_rng);
        let axis = Vec3::new(
            d.x,
            d.y,
            0.5 * d.z.clamp(-1.0, 1.0) * (d.x.hypot(d.y)).max(0.1),
        );
        let turn = Rotation3::from_axis_angle(
            &nalgebra::Unit::new_normalize(axis),
            scene_rng.random_range(0.7..2.5),
        );
        seated.push(turn * *seated.last().expect("one seat"));
    }
    let drift_axis = nalgebra::Unit::new_normalize(direction(&mut scene_rng));
    let jolts = std::array::from_fn(|_| {
        std::array::from_fn(|_| {
            let amplitude = scene_rng.random_range(0.2..0.8);
            (
                amplitude,
                2.0 * PI * scene_rng.random_range(0.3..4.0),
                scene_rng.random_range(0.0..2.0 * PI),
            )
        })
    });
    let scene = Scene {
        params,
        plan,
        seated,
        drift_axis,
        jolts,
    };
    let sensor = Sensor {
        gain,
        bias,
        noise,
        gyro_noise,
    };
    let rows = scene_readings(&scene, &sensor, &mut rng, &mut gyro_rng);
    let truth = truth_of(&scene, gain);
    (rows, truth)
}

/// The phone's sensors: the accelerometer's gain and noise, the gyroscope's bias and noise.
struct Sensor {
    gain: f64,
    bias: Vec3,
    noise: Normal<f64>,
    gyro_noise: Normal<f64>,
}

/// The readings of `scene`: the moments on a grid of half steps (the gyroscope's rate is
/// the turn between the moments either side of a reading), less those within gaps, clipped
/// at the sensor's range.
fn scene_readings(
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

/// The truth of `scene`'s recording.
fn truth_of(scene: &Scene<'_>, gain: f64) -> ImuTruth {
    let p = scene.params;
    let plan = &scene.plan;
    let parts: Vec<(f64, f64, SegmentKind)> = plan
        .parts
        .iter()
        .map(|&(start, part)| (start, start + part.seconds(), part.kind()))
        .collect();
    let mut walks: Vec<(f64, f64)> = Vec::new();
    let mut joined = false;
    for &(start, end, kind) in &parts {
        match (kind, walks.last_mut()) {
            (SegmentKind::Walk, Some(last)) if joined => last.1 = end,
            (SegmentKind::Walk, _) => walks.push((start, end)),
            _ => {}
        }
        joined = kind == SegmentKind::Walk;
    }
    let two_pi_f = 2.0 * PI * p.stride_hz;
    ImuTruth {
        force_n: force_from_trough(p.asymmetry),
        stride_hz: p.stride_hz,
        gain,
        // A sinusoid of amplitude A at ω travels A/ω² either side.
        ap_range_mm: 1000.0 * 2.0 * AP_M_S2 / (2.0 * two_pi_f).powi(2),
        ml_range_mm: 1000.0 * 2.0 * ML_M_S2 / two_pi_f.powi(2),
        parts,
        walks,
    }
}

mod export;
pub use export::{recording, recording_as, zip_export, zip_of, CsvLayout, ZipLayout};

#[cfg(test)]
mod real_life_tests;
#[cfg(test)]
mod tests;
