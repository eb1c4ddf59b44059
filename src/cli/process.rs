//! `horseback process`: one trial file through the whole model, or, with `--kind imu`, a
//! phone's export through the field analysis; the result as JSON.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use clap::ValueEnum;

use super::{parse_coefficients, write_json, CliError, SideArg};
use crate::ingest::imu::ImuFormat;
use crate::ingest::{Format, IngestOptions};
use crate::model::back::BackModel;
use crate::model::segments::SegmentTable;
use crate::model::Side;
use crate::pipeline::{ModelKind, ProcessOptions};

/// What the file holds: a lab trial or a phone recording.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum KindArg {
    Lab,
    Imu,
}

/// A phone export's format, when its header should not decide.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ImuFormatArg {
    Phyphox,
    SensorLogger,
    XsensDot,
    Plain,
    XsensMt,
}

impl ImuFormatArg {
    fn format(self) -> ImuFormat {
        match self {
            ImuFormatArg::Phyphox => ImuFormat::Phyphox,
            ImuFormatArg::SensorLogger => ImuFormat::SensorLogger,
            ImuFormatArg::XsensDot => ImuFormat::XsensDot,
            ImuFormatArg::Plain => ImuFormat::Plain,
            ImuFormatArg::XsensMt => ImuFormat::XsensMt,
        }
    }
}

/// The back model's inputs.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ModelArg {
    Full,
    Approximate,
}

/// The back model (docs/model.md#weight-anchor).
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum BackModelArg {
    /// The force under the load averages the load's weight (the default).
    Anchored,
    /// The thesis's model as published (its stride mean is free).
    Thesis,
}

/// Options of `horseback process`.
#[derive(Debug, clap::Args)]
pub struct ProcessArgs {
    /// The trial file; `.json` is read as JSON, `.c3d` as C3D, anything else as CSV.
    pub file: PathBuf,
    /// `lab` (default: markers, force plates, back sensors) or `imu` (a phone on the
    /// saddle).
    #[arg(long, value_enum, default_value = "lab")]
    pub kind: KindArg,
    /// `--kind imu` only: the export's format, when its header should not decide.
    #[arg(long, value_enum)]
    pub imu_format: Option<ImuFormatArg>,
    /// The horse's body mass, kg (a lab trial needs it).
    #[arg(long)]
    pub mass_kg: Option<f64>,
    /// The horse's breed (chooses the thesis's coefficients when there is nothing to fit).
    #[arg(long)]
    pub breed: Option<String>,
    /// The side the markers and platform saw (overrides the file's metadata).
    #[arg(long, value_enum)]
    pub side: Option<SideArg>,
    /// The load on the back, kg.
    #[arg(long)]
    pub load_kg: Option<f64>,
    /// Stride time, s (overrides stride detection).
    #[arg(long)]
    pub stride_time_s: Option<f64>,
    /// Marker low-pass cutoff, Hz (0: no filtering).
    #[arg(long)]
    pub filter_cutoff_hz: Option<f64>,
    /// Back-model inputs: joint forces (full) or vertical GRFs (approximate).
    #[arg(long, value_enum)]
    pub model: Option<ModelArg>,
    /// The back model: `anchored` (default; the back force averages the load's
    /// weight, docs/model.md#weight-anchor) or `thesis` (the thesis's numbers exactly).
    #[arg(long, value_enum)]
    pub back_model: Option<BackModelArg>,
    /// A segment table in the columns of data/segments_default.json.
    #[arg(long)]
    pub segments: Option<PathBuf>,
    /// Back-model coefficients (JSON object ks1..bh2) for a trial without back sensors.
    #[arg(long)]
    pub coefficients: Option<String>,
    /// Marker name mapping, JSON object: upload name → landmark name (for a C3D
    /// file: point label → landmark), given inline or as a path to a JSON file.
    #[arg(long)]
    pub marker_map: Option<String>,
    /// C3D only: the craniocaudal and vertical lab axes, e.g. `x,z` (default) or `-y,z`.
    #[arg(long)]
    pub axes: Option<String>,
    /// C3D only: direction of travel along the craniocaudal axis, `+`, `-` or `auto`.
    #[arg(long, allow_hyphen_values = true)]
    pub travel: Option<String>,
}

/// `process`: the file read and run through the model its `--kind` names.
pub(super) fn process(args: ProcessArgs, out: &mut Vec<u8>) -> Result<(), CliError> {
    let file = &args.file;
    let bytes = std::fs::read(file)
        .map_err(|e| CliError::Input(format!("cannot read trial file {}: {e}", file.display())))?;
    match args.kind {
        KindArg::Imu => process_imu(out, file, &bytes, args.imu_format.map(ImuFormatArg::format)),
        KindArg::Lab => process_lab(&args, &bytes, out),
    }
}

/// `process --kind lab`: the trial parsed as an upload is and run through
/// [`crate::pipeline::process`].
fn process_lab(args: &ProcessArgs, bytes: &[u8], out: &mut Vec<u8>) -> Result<(), CliError> {
    let file = &args.file;
    let mass_kg = args.mass_kg.ok_or_else(|| {
        CliError::Input(
            "--mass-kg is required for a lab trial: give the horse's body mass in kg".into(),
        )
    })?;
    let meta = lab_metadata(args);
    let options = ingest_options(args.marker_map.as_deref())?;
    // By the file's name, else its first bytes, as a form's file part is told.
    let format = Format::of_part(None, file.file_name().and_then(|n| n.to_str()), bytes);
    let trial = crate::ingest::parse(format, bytes, &meta, &options)
        .map_err(|e| CliError::Input(format!("{}: {e}", file.display())))?;
    let opts = process_options(args, mass_kg)?;
    let result = crate::pipeline::process(&trial, &opts)
        .map_err(|e| CliError::Input(format!("{}: {e}", file.display())))?;
    write_json(out, &result)
}

/// The options that stand in for the file's metadata, as its fields would.
fn lab_metadata(args: &ProcessArgs) -> BTreeMap<String, String> {
    let mut meta = BTreeMap::new();
    if let Some(s) = args.side {
        meta.insert("side".to_string(), Side::from(s).to_string());
    }
    for (k, v) in [
        ("load_kg", args.load_kg),
        ("stride_time_s", args.stride_time_s),
        ("filter_cutoff_hz", args.filter_cutoff_hz),
    ] {
        if let Some(v) = v {
            meta.insert(k.to_string(), v.to_string());
        }
    }
    for (k, v) in [("axes", &args.axes), ("travel", &args.travel)] {
        if let Some(v) = v {
            meta.insert(k.to_string(), v.clone());
        }
    }
    meta
}

/// The parser's options: `--marker-map`, inline JSON or the path of a JSON file.
fn ingest_options(marker_map: Option<&str>) -> Result<IngestOptions, CliError> {
    let mut options = IngestOptions::default();
    if let Some(m) = marker_map {
        let m = if m.trim_start().starts_with('{') {
            m.to_string()
        } else {
            std::fs::read_to_string(m)
                .map_err(|e| CliError::Input(format!("cannot read --marker-map file {m}: {e}")))?
        };
        options.marker_map = serde_json::from_str(&m).map_err(|e| {
            CliError::Input(format!(
                "--marker-map must be a JSON object of upload name → landmark name: {e}"
            ))
        })?;
    }
    Ok(options)
}

/// The model's options: mass, breed, inputs, back model, segment table and coefficients.
fn process_options(args: &ProcessArgs, mass_kg: f64) -> Result<ProcessOptions, CliError> {
    let mut opts = ProcessOptions::new(mass_kg);
    opts.breed = args.breed.clone();
    opts.model = args.model.map(|m| match m {
        ModelArg::Full => ModelKind::Full,
        ModelArg::Approximate => ModelKind::Approximate,
    });
    opts.back_model = match args.back_model {
        Some(BackModelArg::Thesis) => BackModel::Thesis,
        Some(BackModelArg::Anchored) | None => BackModel::Anchored,
    };
    if let Some(path) = &args.segments {
        let json = std::fs::read_to_string(path).map_err(|e| {
            CliError::Input(format!("cannot read segment table {}: {e}", path.display()))
        })?;
        opts.segment_table = SegmentTable::from_json(&json)
            .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
    }
    opts.coefficients = args
        .coefficients
        .as_deref()
        .map(parse_coefficients)
        .transpose()?;
    Ok(opts)
}

/// `process --kind imu`: the export read, the field analysis run (the same
/// [`crate::pipeline::field::analyse_recording`] as an upload), its profile written as JSON
/// with the format it was read as.
fn process_imu(
    out: &mut Vec<u8>,
    file: &Path,
    bytes: &[u8],
    format: Option<ImuFormat>,
) -> Result<(), CliError> {
    let fields: BTreeMap<String, String> = format
        .map(|f| ("imu_format".to_string(), f.as_str().to_string()))
        .into_iter()
        .collect();
    let (_, read) = crate::pipeline::field::analyse_recording(bytes, &fields)
        .map_err(|e| CliError::Input(format!("{}: {e}", file.display())))?;
    #[derive(serde::Serialize)]
    struct Answer<'a> {
        kind: &'static str,
        format: ImuFormat,
        sample_rate_hz: f64,
        duration_s: f64,
        export: &'a crate::ingest::imu::ExportRead,
        /// The walking bouts used, and the whole recording's timeline.
        bouts: &'a [crate::model::imu::BoutUsed],
        segments: &'a [crate::model::imu::timeline::Segment],
        #[serde(flatten)]
        profile: &'a crate::model::imu::ImuProfile,
    }
    write_json(
        out,
        &Answer {
            kind: Format::Imu.as_str(),
            format: read.format,
            sample_rate_hz: read.sample_rate_hz,
            duration_s: read.duration_s,
            export: &read.export,
            bouts: &read.bouts,
            segments: &read.segments,
            profile: &read.profile,
        },
    )
}
