//! Synthetic phone recordings with a known truth (docs/model.md#field-measurement):
//! a back-force profile under the 12 kg reference load, its vertical acceleration
//! `a_v = F/m − g` with fore-aft and side-to-side motion, seen by a phone held in a random
//! fixed orientation with a gain error and noise, written in each app's layout
//! ([`crate::ingest::imu::ImuFormat`]). The truth comes back beside the file, so tests can
//! check the reader and the analysis against it.
//!
//! [`motion`] says what the load does in each part of a recording, [`scene`] turns the
//! parts into the phone's readings, and [`export`] writes them in an app's layout.

use std::f64::consts::PI;

use nalgebra::Rotation3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::ingest::imu::{ImuFormat, Platform};
use crate::model::imu::timeline::SegmentKind;
use crate::model::imu::Vec3;

mod export;
mod motion;
mod scene;

pub use export::{recording, recording_as, zip_export, zip_of, CsvLayout, ZipLayout};
pub use motion::{force_from_trough, vertical_at, STRIDE_LENGTH_M};
pub use scene::HANDLING_TURN_S;

use motion::{AP_M_S2, ML_M_S2};
use scene::{scene_readings, Plan, Scene, Sensor};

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

#[cfg(test)]
mod real_life_tests;
#[cfg(test)]
mod tests;
