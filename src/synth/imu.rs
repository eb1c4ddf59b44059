//! Synthetic phone recordings with a known truth (issue 15, docs/model.md#field-measurement):
//! a back-force profile under the 12 kg reference load, its vertical acceleration
//! `a_v = F/m − g` with fore-aft and side-to-side motion, seen by a phone held in a random
//! fixed orientation with a gain error and noise, written in each app's layout
//! ([`crate::ingest::imu::ImuFormat`]). The truth comes back beside the file, so tests can
//! check the reader and the analysis against it.

use std::f64::consts::PI;

use nalgebra::Rotation3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::ingest::imu::ImuFormat;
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
        }
    }
}

/// The truth of a recording.
#[derive(Debug, Clone)]
pub struct ImuTruth {
    /// The 12 kg force over one stride, N, 100 points from phase 0.
    pub force_n: Vec<f64>,
    pub stride_hz: f64,
    pub gain: f64,
}

/// The vertical acceleration of the load at stride phase `p`, m/s²: two rises per stride,
/// the halves a little unequal (RMS near 1 m/s², as saddle recordings at the walk).
pub fn vertical_at(p: f64) -> f64 {
    let w = 2.0 * PI * p;
    1.2 * (2.0 * w).sin() + 0.3 * (w + 0.5).sin() + 0.25 * (4.0 * w + 1.0).cos()
}

/// Fore-aft (twice per stride) and side-to-side (once) acceleration, m/s².
fn horizontal_at(p: f64) -> (f64, f64) {
    let w = 2.0 * PI * p;
    (0.8 * (2.0 * w + 1.2).sin(), 0.4 * (w - 0.3).sin())
}

/// A recording in `params.format`'s layout, and its truth.
pub fn recording(params: &ImuParams) -> (String, ImuTruth) {
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let rot = Rotation3::from_euler_angles(
        rng.random_range(-PI..PI),
        rng.random_range(-PI / 2.0..PI / 2.0),
        rng.random_range(-PI..PI),
    );
    let gain = rng.random_range(0.98..1.02);
    let noise = Normal::new(0.0, params.noise_m_s2.max(0.0)).expect("a finite SD");
    let n = (params.seconds * params.fs_hz) as usize;
    let mut rows = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 / params.fs_hz;
        let p = (params.stride_hz * t).fract();
        let (ap, ml) = horizontal_at(p);
        let world = Vec3::new(ap, ml, G + vertical_at(p));
        let mut read = rot.inverse() * world * gain;
        for k in 0..3 {
            read[k] += noise.sample(&mut rng);
        }
        if params.in_g {
            read /= G;
        }
        rows.push((t, read));
    }
    let truth = ImuTruth {
        force_n: (0..100).map(|i| REFERENCE_LOAD_KG * (G + vertical_at(i as f64 / 100.0))).collect(),
        stride_hz: params.stride_hz,
        gain,
    };
    (layout(params.format, &rows), truth)
}

/// `rows` (time, reading) written as the app writes them.
fn layout(format: ImuFormat, rows: &[(f64, Vec3)]) -> String {
    let mut out = String::new();
    match format {
        ImuFormat::Phyphox => {
            out.push_str("\"Time (s)\";\"Acceleration x (m/s^2)\";\"Acceleration y (m/s^2)\";\"Acceleration z (m/s^2)\";\"Absolute acceleration (m/s^2)\"\n");
            for (t, a) in rows {
                let line = format!("{t:.9E};{:.9E};{:.9E};{:.9E};{:.9E}\n", a.x, a.y, a.z, a.norm());
                out.push_str(&line.replace('.', ","));
            }
        }
        ImuFormat::SensorLogger => {
            out.push_str("time,seconds_elapsed,z,y,x\n");
            for (t, a) in rows {
                let ns = 1_765_000_000_000_000_000u64 + (t * 1e9).round() as u64;
                out.push_str(&format!("{ns},{t},{},{},{}\n", a.z, a.y, a.x));
            }
        }
        ImuFormat::XsensDot => {
            out.push_str("DeviceTag: synthetic (horseback synth)\nFirmware Version: 2.6.0\n");
            out.push_str("PacketCounter,SampleTimeFine,Acc_X,Acc_Y,Acc_Z,Gyr_X,Gyr_Y,Gyr_Z\n");
            for (i, (t, a)) in rows.iter().enumerate() {
                // The µs counter starts near its wrap, as a long-running sensor's does.
                let us = (4_290_000_000u64 + (t * 1e6).round() as u64) % (1u64 << 32);
                out.push_str(&format!("{i},{us},{},{},{},0,0,0\n", a.x, a.y, a.z));
            }
        }
        ImuFormat::Plain => {
            out.push_str("time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2\n");
            for (t, a) in rows {
                out.push_str(&format!("{t},{},{},{}\n", a.x, a.y, a.z));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ingest::imu;
    use crate::model::imu::{analyse, profile};

    /// Read and analyse; check the tolerances against the truth.
    fn recovered(params: &ImuParams) {
        let (text, truth) = recording(params);
        let file = imu::parse(text.as_bytes(), None).unwrap_or_else(|e| panic!("{params:?}: {e}"));
        assert_eq!(file.format, params.format);
        let found = analyse(&file.recording).unwrap_or_else(|e| panic!("{params:?}: {e}"));
        let want = profile::rotated(&truth.force_n, profile::lowest(&truth.force_n));
        let peak = want.iter().copied().fold(f64::MIN, f64::max);
        let rms = (found.force_n[..100].iter().zip(&want).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / 100.0).sqrt();
        assert!(rms < 0.02 * peak, "{params:?}: profile RMS {rms:.3} N of a {peak:.1} N peak");
        assert!((found.metrics.peak_n - peak).abs() < 0.02 * peak, "{params:?}: peak {}", found.metrics.peak_n);
        let hz = found.metrics.stride_frequency_hz;
        assert!((hz - truth.stride_hz).abs() < 0.005 * truth.stride_hz, "{params:?}: {hz} Hz");
        let weight = REFERENCE_LOAD_KG * G;
        assert!((found.metrics.mean_n - weight).abs() < 0.005 * weight, "{params:?}: mean {}", found.metrics.mean_n);
        assert!((found.sensor_gain - truth.gain).abs() < 0.005, "{params:?}: gain {} vs {}", found.sensor_gain, truth.gain);
    }

    #[test]
    fn every_format_is_read_and_its_profile_recovered() {
        for (seed, format) in ImuFormat::ALL.into_iter().enumerate() {
            recovered(&ImuParams { seed: seed as u64 + 10, format, ..ImuParams::default() });
        }
        // In g, at 50 Hz, a quicker walk.
        recovered(&ImuParams { seed: 3, in_g: true, fs_hz: 50.0, stride_hz: 1.1, ..ImuParams::default() });
        // Xsens DOT at its 60 Hz, a slow walk.
        recovered(&ImuParams { seed: 4, format: ImuFormat::XsensDot, fs_hz: 60.0, stride_hz: 0.65, ..ImuParams::default() });
    }
}
