//! Synthetic walk trials with a known ground truth (`horseback synth`).
//!
//! A trial is one pass of a horse over the force platform: the limb kinematics are
//! analytic (each segment's orientation a smooth periodic function of time, the hoof fixed
//! on the ground in stance and swung forward on a C² path in swing), the ground reaction
//! forces have the walk's shapes and the magnitudes of the thesis and the literature (fore
//! peak 6.3–7.1 N/kg, hind 4.2–4.7 N/kg, stance 60–65% of a 0.9–1.3 s stride), and the back
//! sensors carry the back force that the model (docs/model.md#back-model, weight-anchored by default,
//! docs/model.md#weight-anchor; [`SynthParams::back_model`]) gives with known coefficients
//! for the exact joint forces. The truth is returned beside the trial, so tests can check
//! the pipeline against it.
//!
//! Every file written says that it is synthetic (a `#` comment line before the header).
//!
//! [`generate`] draws the stride and the limbs ([`Limb`]); [`columns`] writes what the
//! plates, the markers and the back sensors measure of them.

mod columns;
pub mod imu;
mod limb;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::ingest::Side;
use crate::model::back::{model_back_force, BackModel, Coefficients};
use crate::model::reference::{breed_gait, thesis_breed_coefficients};
use crate::model::segments::{Chain, SegmentTable};

pub use limb::Limb;

use columns::{grf_columns, marker_columns, sensor_columns};

/// How the ground reaction forces are recorded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Platforms {
    /// One platform, fore hoof then the ipsilateral hind (the thesis's protocol):
    /// `grf_y_n`, `grf_z_n`, `cop_y_mm`.
    #[default]
    Single,
    /// Separate fore and hind forces: `fore_grf_*`, `hind_grf_*`.
    Two,
}

/// What to generate. Unset values are drawn from the seed within realistic ranges.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SynthParams {
    pub seed: u64,
    pub breed: String,
    pub mass_kg: f64,
    /// Back-model coefficients for the sensor columns; default: the thesis's breed means.
    pub coefficients: Option<Coefficients>,
    /// Standard deviation of white noise on the total back force, N.
    pub noise_n: f64,
    /// Standard deviation of white noise on each marker coordinate, mm.
    pub marker_noise_mm: f64,
    /// Standard deviation of white noise on each GRF component, N.
    pub grf_noise_n: f64,
    pub sample_rate_hz: f64,
    pub stride_time_s: Option<f64>,
    pub platforms: Platforms,
    pub side: Side,
    /// Multiplies this side's GRF (e.g. 0.9 for the unloaded side of a lame horse).
    pub grf_scale: f64,
    /// Write the four back-sensor columns (12 kg load).
    pub sensors: bool,
    /// The back model behind the sensor columns and the truth (docs/model.md#weight-anchor); default
    /// anchored: the sensors average the load's weight, as real ones do.
    #[serde(default)]
    pub back_model: BackModel,
    /// Multiplies the sensor readings (a calibration error: 0.7 reads 30 % low; the sensor gain
    /// of docs/model.md#sensor-gain). The truth's `back_force_n` is the force before it.
    #[serde(default = "one")]
    pub sensor_gain: f64,
}

fn one() -> f64 {
    1.0
}

impl SynthParams {
    pub fn new(seed: u64, breed: &str, mass_kg: f64) -> Self {
        SynthParams {
            seed,
            breed: breed.to_string(),
            mass_kg,
            coefficients: None,
            noise_n: 0.0,
            marker_noise_mm: 0.0,
            grf_noise_n: 0.0,
            sample_rate_hz: 200.0,
            stride_time_s: None,
            platforms: Platforms::Single,
            side: Side::Left,
            grf_scale: 1.0,
            sensors: true,
            back_model: BackModel::default(),
            sensor_gain: 1.0,
        }
    }
}

/// The truth behind a synthetic trial, on the fore limb's stride cycle (sample 0 = fore
/// strike, `N` samples).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SynthTruth {
    pub stride_time_s: f64,
    pub samples_per_stride: usize,
    pub fore_strike_s: f64,
    pub hind_strike_s: f64,
    pub hind_phase: f64,
    pub duty_factor: f64,
    pub speed_m_s: f64,
    pub coefficients: Coefficients,
    /// `|P_top|` of the fore chain (the thesis's shoulder force), N.
    pub fore_top_force_n: Vec<f64>,
    /// `|P_hip|`, placed on the fore cycle, N.
    pub hip_force_n: Vec<f64>,
    /// The model's back force for these forces and coefficients, N.
    pub back_force_n: Vec<f64>,
    pub fore_peak_grf_z_n: f64,
    pub hind_peak_grf_z_n: f64,
    pub segment_lengths_m: Vec<(String, f64)>,
}

/// A generated trial: named columns (CSV names and units) and its truth.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthTrial {
    pub params: SynthParams,
    pub columns: Vec<(String, Vec<f64>)>,
    pub truth: SynthTruth,
}

/// Why parameters cannot make a trial.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SynthError {
    #[error("--mass-kg must be between 100 and 1500 kg, got {0}")]
    Mass(f64),
    #[error("--stride-time-s must be between 0.7 and 1.6 s, got {0}")]
    StrideTime(f64),
    #[error("--fs-hz must be between 50 and 2000 Hz, got {0}")]
    SampleRate(f64),
    #[error("--{name} must be a finite non-negative number, got {value}")]
    Noise { name: &'static str, value: f64 },
    #[error("--grf-scale must be between 0.5 and 1.5, got {0}")]
    GrfScale(f64),
    #[error("sensor_gain must be between 0.1 and 3 (1 for sensors that read the load's weight), got {0}")]
    SensorGain(f64),
}

/// Time from the start of the recording to the fore strike, s.
const LEAD_IN_S: f64 = 0.25;
/// Time recorded after the end of the hind limb's analysed stride, s.
const LEAD_OUT_S: f64 = 0.25;
/// The vertical position of the coffin joint above the ground in stance, m.
const COFFIN_HEIGHT_M: f64 = 0.05;
/// The centre of pressure ahead of the coffin joint in stance, m.
const COP_AHEAD_M: f64 = 0.03;
/// The platform's position along the runway, m.
const PLATFORM_Y_M: f64 = 2.0;
/// Back-sensor share of the total force (an uneven load, summing to 1).
const SENSOR_SHARE: [f64; 4] = [0.27, 0.23, 0.26, 0.24];
/// The thesis's load on the back, kg.
pub const SENSOR_LOAD_KG: f64 = 12.0;

fn check(p: &SynthParams) -> Result<(), SynthError> {
    if !(100.0..=1500.0).contains(&p.mass_kg) {
        return Err(SynthError::Mass(p.mass_kg));
    }
    if let Some(t) = p.stride_time_s {
        if !(0.7..=1.6).contains(&t) {
            return Err(SynthError::StrideTime(t));
        }
    }
    if !(50.0..=2000.0).contains(&p.sample_rate_hz) {
        return Err(SynthError::SampleRate(p.sample_rate_hz));
    }
    for (name, value) in [
        ("noise-n", p.noise_n),
        ("marker-noise-mm", p.marker_noise_mm),
        ("grf-noise-n", p.grf_noise_n),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(SynthError::Noise { name, value });
        }
    }
    if !(0.5..=1.5).contains(&p.grf_scale) {
        return Err(SynthError::GrfScale(p.grf_scale));
    }
    if !(0.1..=3.0).contains(&p.sensor_gain) {
        return Err(SynthError::SensorGain(p.sensor_gain));
    }
    Ok(())
}

/// Make a trial.
pub fn generate(params: &SynthParams) -> Result<SynthTrial, SynthError> {
    check(params)?;
    // One random stream, drawn from in a fixed order (the stride, the limbs, then the
    // noise of the forces, the markers and the back sensors), so that a seed always makes
    // the same trial.
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let stride = Stride::draw(params, &mut rng);
    let [fore, hind] = [Chain::Fore, Chain::Hind].map(|chain| stride.limb(params, chain, &mut rng));
    let times = Times::of(&stride);
    // Truth on each limb's own cycle, then the hind placed on the fore cycle.
    let fore_truth = fore.top_force_cycle(stride.n, stride.fs);
    let hind_truth = hind.top_force_cycle(stride.n, stride.fs);
    let hip_on_fore = crate::model::gait::place_on_fore_cycle(&hind_truth, stride.hind_phase);
    let back = model_back_force(
        &fore_truth,
        &hip_on_fore,
        &stride.coefficients,
        stride.fs,
        params.back_model,
        SENSOR_LOAD_KG,
    );
    let mut columns: Vec<(String, Vec<f64>)> = vec![("time_s".into(), times.time.clone())];
    columns.extend(grf_columns(params, &times, [&fore, &hind], &mut rng));
    columns.extend(marker_columns(params, &times, [&fore, &hind], &mut rng));
    if params.sensors {
        columns.extend(sensor_columns(
            params,
            &back.back_force_n,
            &times,
            stride.n,
            &mut rng,
        ));
    }
    let truth = SynthTruth {
        stride_time_s: stride.stride_time,
        samples_per_stride: stride.n,
        fore_strike_s: times.fore_strike_s,
        hind_strike_s: times.hind_strike_s,
        hind_phase: stride.hind_phase,
        duty_factor: stride.duty,
        speed_m_s: stride.speed,
        coefficients: stride.coefficients,
        fore_top_force_n: fore_truth,
        hip_force_n: hip_on_fore,
        back_force_n: back.back_force_n,
        fore_peak_grf_z_n: stride.fore_peak,
        hind_peak_grf_z_n: stride.hind_peak,
        segment_lengths_m: segment_lengths(&fore, &hind),
    };
    Ok(SynthTrial {
        params: params.clone(),
        columns,
        truth,
    })
}

/// The stride drawn for a trial: its samples and length, the limbs' timing, speed and peak
/// forces, and the back model's coefficients.
struct Stride {
    fs: f64,
    /// Samples a stride, and the stride's time (a whole number of samples), s.
    n: usize,
    stride_time: f64,
    duty: f64,
    speed: f64,
    /// The hind limb's strike after the fore's, samples, and as a share of the stride.
    hind_shift: usize,
    hind_phase: f64,
    fore_peak: f64,
    hind_peak: f64,
    coefficients: Coefficients,
}

impl Stride {
    /// The stride of `params`' breed, with its natural spread.
    fn draw(params: &SynthParams, rng: &mut ChaCha8Rng) -> Stride {
        let fs = params.sample_rate_hz;
        let gait = breed_gait(&params.breed);
        let stride_time = params
            .stride_time_s
            .unwrap_or_else(|| gait.stride_time_s * rng.random_range(0.95..1.05));
        let n = (stride_time * fs).round() as usize;
        let stride_time = n as f64 / fs;
        let duty = rng.random_range(0.60..0.65);
        let speed = rng.random_range(1.3..1.7);
        let hind_phase_target = rng.random_range(0.73..0.77);
        let hind_shift = (hind_phase_target * n as f64).round() as usize;
        let hind_phase = hind_shift as f64 / n as f64;
        let peak = |n_per_kg: f64, rng: &mut ChaCha8Rng| {
            n_per_kg * rng.random_range(0.98..1.02) * params.mass_kg * params.grf_scale
        };
        let fore_peak = peak(gait.fore_peak_n_per_kg, rng);
        let hind_peak = peak(gait.hind_peak_n_per_kg, rng);
        let coefficients = params
            .coefficients
            .unwrap_or_else(|| thesis_breed_coefficients(Some(&params.breed)).0);
        Stride {
            fs,
            n,
            stride_time,
            duty,
            speed,
            hind_shift,
            hind_phase,
            fore_peak,
            hind_peak,
            coefficients,
        }
    }

    /// The fore or hind limb walking this stride, scaled to the horse's mass.
    fn limb(&self, params: &SynthParams, chain: Chain, rng: &mut ChaCha8Rng) -> Limb {
        let peak = match chain {
            Chain::Fore => self.fore_peak,
            Chain::Hind => self.hind_peak,
        };
        Limb::new(
            &SegmentTable::default_horse(),
            chain,
            params.mass_kg,
            (params.mass_kg / 538.0).cbrt(),
            self.stride_time,
            self.duty,
            self.speed,
            peak,
            rng,
        )
    }
}

/// The recording's times: its samples, and where each hoof strikes.
struct Times {
    time: Vec<f64>,
    fore_strike_i: usize,
    fore_strike_s: f64,
    hind_strike_s: f64,
}

impl Times {
    /// A lead-in, the fore's strike, the hind's a stride share later, its whole stride and a
    /// lead-out.
    fn of(stride: &Stride) -> Times {
        let fs = stride.fs;
        let fore_strike_i = (LEAD_IN_S * fs).round() as usize;
        let hind_strike_i = fore_strike_i + stride.hind_shift;
        let total = hind_strike_i + stride.n + (LEAD_OUT_S * fs).round() as usize;
        Times {
            time: (0..total).map(|i| i as f64 / fs).collect(),
            fore_strike_i,
            fore_strike_s: fore_strike_i as f64 / fs,
            hind_strike_s: hind_strike_i as f64 / fs,
        }
    }
}

/// Each limb's segment lengths, m, named `fore_…` and `hind_…`.
fn segment_lengths(fore: &Limb, hind: &Limb) -> Vec<(String, f64)> {
    fore.segment_names
        .iter()
        .map(|s| format!("fore_{s}"))
        .zip(fore.lengths_m.iter().copied())
        .chain(
            hind.segment_names
                .iter()
                .map(|s| format!("hind_{s}"))
                .zip(hind.lengths_m.iter().copied()),
        )
        .collect()
}

/// Idealised one-stride back-model inputs (model::reference, where the model's own tests
/// find them too), for the tests and benchmarks that make trials here.
pub use crate::model::reference::idealised_walk_forces;

impl SynthTrial {
    /// The trial as CSV (docs/trial-format.md#csv), opened by `#` comment lines that say it is
    /// synthetic and how it was made.
    pub fn to_csv(&self) -> String {
        let p = &self.params;
        let mut out = String::new();
        out.push_str(&format!(
            "# SYNTHETIC trial made by `horseback synth` (seed {}, breed {}, mass {} kg): not a measurement.\n",
            p.seed, p.breed, p.mass_kg
        ));
        out.push_str(&format!(
            "# side {}, stride {:.4} s, hind phase {:.4}, back sensors {}, coefficients {}\n",
            p.side,
            self.truth.stride_time_s,
            self.truth.hind_phase,
            if p.sensors { "yes (12 kg load)" } else { "no" },
            serde_json::to_string(&self.truth.coefficients).expect("coefficients serialise"),
        ));
        let names: Vec<&str> = self.columns.iter().map(|(n, _)| n.as_str()).collect();
        out.push_str(&names.join(","));
        out.push('\n');
        let rows = self.columns.first().map(|c| c.1.len()).unwrap_or(0);
        for i in 0..rows {
            for (j, (name, values)) in self.columns.iter().enumerate() {
                if j > 0 {
                    out.push(',');
                }
                let v = values[i];
                if name == "time_s" {
                    out.push_str(&format!("{v:.6}"));
                } else {
                    out.push_str(&format!("{v:.4}"));
                }
            }
            out.push('\n');
        }
        out
    }

    /// Metadata that goes with the trial (query parameters or form fields).
    pub fn metadata(&self) -> Vec<(String, String)> {
        let mut m = vec![
            ("side".to_string(), self.params.side.to_string()),
            (
                "speed_m_s".to_string(),
                format!("{:.3}", self.truth.speed_m_s),
            ),
            (
                "notes".to_string(),
                format!("synthetic trial, seed {}", self.params.seed),
            ),
        ];
        if self.params.sensors {
            m.push(("condition".to_string(), "loaded".to_string()));
            m.push(("load_kg".to_string(), format!("{SENSOR_LOAD_KG}")));
        }
        m
    }
}
