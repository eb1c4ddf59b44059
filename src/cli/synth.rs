//! `horseback synth`: a realistic synthetic walk trial (CSV) with its known ground truth.

use clap::ValueEnum;

use super::{parse_coefficients, CliError, GeneratedOutput, SideArg};
use crate::synth::{generate, Platforms, SynthParams};

/// How many force plates the synthetic trial has.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum PlatformsArg {
    Single,
    Two,
}

/// Options of `horseback synth`.
#[derive(Debug, clap::Args)]
pub struct SynthArgs {
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[arg(long, default_value = "Thoroughbred")]
    pub breed: String,
    #[arg(long, default_value_t = 500.0)]
    pub mass_kg: f64,
    /// Coefficients (JSON object ks1..bh2) for the back sensors; default: the thesis's breed mean.
    #[arg(long)]
    pub coefficients: Option<String>,
    /// Standard deviation of white noise on the total back force, N.
    #[arg(long, default_value_t = 2.0)]
    pub noise_n: f64,
    /// Standard deviation of white noise on each marker coordinate, mm.
    #[arg(long, default_value_t = 0.5)]
    pub marker_noise_mm: f64,
    /// Standard deviation of white noise on each GRF component, N.
    #[arg(long, default_value_t = 2.0)]
    pub grf_noise_n: f64,
    #[arg(long, default_value_t = 200.0)]
    pub fs_hz: f64,
    #[arg(long)]
    pub stride_time_s: Option<f64>,
    #[arg(long, value_enum, default_value = "single")]
    pub platforms: PlatformsArg,
    #[arg(long, value_enum, default_value = "left")]
    pub side: SideArg,
    /// Multiply this side's GRF (e.g. 0.9 for the less loaded side of a lame horse).
    #[arg(long, default_value_t = 1.0)]
    pub grf_scale: f64,
    /// Leave out the back-sensor columns.
    #[arg(long)]
    pub no_sensors: bool,
    #[command(flatten)]
    pub output: GeneratedOutput,
}

/// `synth`: the trial's CSV to `--output` or stdout, its truth to `--truth`.
pub(super) fn synth(args: SynthArgs, out: &mut Vec<u8>) -> Result<(), CliError> {
    let params = synth_params(&args)?;
    let trial = generate(&params).map_err(|e| CliError::Input(e.to_string()))?;
    let csv = trial.to_csv();
    args.output.write(csv.as_bytes(), &trial.truth, out)
}

/// The generator's parameters from the options.
fn synth_params(args: &SynthArgs) -> Result<SynthParams, CliError> {
    let mut p = SynthParams::new(args.seed, &args.breed, args.mass_kg);
    p.coefficients = args
        .coefficients
        .as_deref()
        .map(parse_coefficients)
        .transpose()?;
    p.noise_n = args.noise_n;
    p.marker_noise_mm = args.marker_noise_mm;
    p.grf_noise_n = args.grf_noise_n;
    p.sample_rate_hz = args.fs_hz;
    p.stride_time_s = args.stride_time_s;
    p.platforms = match args.platforms {
        PlatformsArg::Single => Platforms::Single,
        PlatformsArg::Two => Platforms::Two,
    };
    p.side = args.side.into();
    p.grf_scale = args.grf_scale;
    p.sensors = !args.no_sensors;
    Ok(p)
}
