//! `horseback synth-phone`: a synthetic phone recording of a walk (the plain CSV, gravity
//! included) with its known stride, force and ranges.

use super::{CliError, GeneratedOutput};
use crate::synth::imu::ImuParams;

/// Options of `horseback synth-phone`.
#[derive(Debug, clap::Args)]
pub struct SynthPhoneArgs {
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Length of the walk, seconds.
    #[arg(long, default_value_t = 90.0)]
    pub seconds: f64,
    /// Readings a second.
    #[arg(long, default_value_t = 100.0)]
    pub fs_hz: f64,
    /// Strides a second.
    #[arg(long, default_value_t = 0.8)]
    pub stride_hz: f64,
    /// Write the gyroscope's columns too.
    #[arg(long)]
    pub gyro: bool,
    #[command(flatten)]
    pub output: GeneratedOutput,
}

/// `synth-phone`: a walk with the saddle's pitch, list and twist, in a random orientation.
pub(super) fn synth_phone(args: SynthPhoneArgs, out: &mut Vec<u8>) -> Result<(), CliError> {
    let params = ImuParams {
        seed: args.seed,
        seconds: args.seconds,
        fs_hz: args.fs_hz,
        stride_hz: args.stride_hz,
        gyro: args.gyro,
        pitch_deg: 2.0,
        list_deg: 2.0,
        twist_deg: 3.0,
        ..ImuParams::default()
    };
    check(&params)?;
    let (csv, known) = crate::synth::imu::recording(&params);
    let truth = serde_json::json!({"stride_hz": known.stride_hz, "force_n": known.force_n, "fore_aft_range_mm": known.ap_range_mm, "side_to_side_range_mm": known.ml_range_mm});
    args.output.write(csv.as_bytes(), &truth, out)
}

/// The length, rate and stride refused unless they make a walk of at most 1,000,000 readings.
fn check(params: &ImuParams) -> Result<(), CliError> {
    if !(params.seconds.is_finite()
        && params.seconds > 0.0
        && params.fs_hz.is_finite()
        && params.fs_hz > 0.0)
    {
        return Err(CliError::Input(
            "--seconds and --fs-hz must be positive numbers".into(),
        ));
    }
    if params.seconds * params.fs_hz > 1_000_000.0 {
        return Err(CliError::Input(format!(
            "--seconds × --fs-hz is {:.0} readings; a recording may hold at most 1,000,000",
            params.seconds * params.fs_hz
        )));
    }
    let (slowest, fastest) = crate::model::imu::strides::WALK_STRIDE_HZ;
    if !(slowest..=fastest).contains(&params.stride_hz) {
        return Err(CliError::Input(format!(
            "--stride-hz {} is not a walk's: {slowest}–{fastest} strides a second",
            params.stride_hz
        )));
    }
    Ok(())
}
