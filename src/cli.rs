//! The command-line front: the same JSON as the HTTP API (docs/api.md), on stdin and stdout.
//!
//! Bad input on any command: a message on stderr naming what is wrong, exit status 2,
//! nothing on stdout. Anything else that fails (an I/O error writing the output): exit 1.

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use serde::Serialize;

use crate::ingest::{Format, IngestOptions, Side};
use crate::model::back::{BackModel, Coefficients};
use crate::model::segments::SegmentTable;
use crate::pipeline::{process, ModelKind, ProcessOptions};
use crate::problem::InvalidInput;
use crate::synth::{generate, Platforms, SynthParams};

#[derive(Debug, Parser)]
#[command(
    name = "horseback",
    version,
    about = "Which horse suits which rider: inverse dynamics and a spring-damper back model for therapeutic riding"
)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Cli {
    /// With no command: `serve` (with the options below).
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub serve: ServeArgs,
}

/// Log output format of `serve`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LogFormat {
    Text,
    Json,
}

/// Options of `horseback serve` (each also from its environment variable).
#[derive(Debug, Clone, clap::Args)]
pub struct ServeArgs {
    /// SQLite database URL; the file is created if missing.
    #[arg(
        long,
        env = "HORSEBACK_DATABASE_URL",
        default_value = "sqlite://horseback.db"
    )]
    pub database_url: String,
    /// Address to listen on; port 0 picks a free port (the bound address is printed).
    #[arg(long, env = "HORSEBACK_BIND", default_value = "127.0.0.1:8080")]
    pub bind: String,
    /// Workers processing trials (default: twice the number of cores). 0 makes this node
    /// serve HTTP only, leaving the jobs to other nodes on the same PostgreSQL database.
    #[arg(long, env = "HORSEBACK_WORKERS")]
    pub workers: Option<usize>,
    /// Seconds a running job stays its node's without a heartbeat (renewed every third of
    /// it); after a node is killed, its jobs run again elsewhere (or after its restart)
    /// once this has passed.
    #[arg(long, env = "HORSEBACK_JOB_LEASE_S", default_value_t = 30, value_parser = clap::value_parser!(u64).range(2..=3600))]
    pub job_lease_s: u64,
    /// Do not load the demo set into an empty database.
    #[arg(long, env = "HORSEBACK_NO_DEMO")]
    pub no_demo: bool,
    /// Uploads answer 503 while this many jobs are queued.
    #[arg(long, env = "HORSEBACK_QUEUE_LIMIT", default_value_t = 10_000)]
    pub queue_limit: u64,
    /// Seconds a graceful stop waits for running jobs before re-queueing them.
    #[arg(long, env = "HORSEBACK_SHUTDOWN_GRACE_S", default_value_t = 30)]
    pub shutdown_grace_s: u64,
    /// Seconds before a request is answered 503.
    #[arg(long, env = "HORSEBACK_REQUEST_TIMEOUT_S", default_value_t = 60)]
    pub request_timeout_s: u64,
    /// Log filter (`info`, `horseback=debug,tower_http=debug`, …).
    #[arg(long, env = "HORSEBACK_LOG", default_value = "info")]
    pub log: String,
    #[arg(long, env = "HORSEBACK_LOG_FORMAT", value_enum, default_value = "text")]
    pub log_format: LogFormat,
    /// Turn authentication off: everyone is an admin. For local experiments only; said
    /// loudly at start and in an `x-horseback-auth: off` header on every answer.
    #[arg(long, env = "HORSEBACK_NO_AUTH")]
    pub no_auth: bool,
    /// Always mark the session cookie `Secure` (else only over https, as told by a TLS
    /// proxy's `X-Forwarded-Proto: https`).
    #[arg(long, env = "HORSEBACK_SECURE_COOKIES")]
    pub secure_cookies: bool,
    /// Hours a web session lasts after signing in.
    #[arg(long, env = "HORSEBACK_SESSION_HOURS", default_value_t = 12)]
    pub session_hours: u64,
    /// Serve `/metrics` without a token (else it needs a viewer).
    #[arg(long, env = "HORSEBACK_PUBLIC_METRICS")]
    pub public_metrics: bool,
    /// The centre's name, printed in the header of printed pages (horse profiles, match
    /// reports); none by default.
    #[arg(long, env = "HORSEBACK_CENTRE_NAME")]
    pub centre_name: Option<String>,
    #[command(flatten)]
    pub limits: crate::server::LimitArgs,
}

impl ServeArgs {
    /// The server's configuration.
    pub fn config(&self) -> crate::server::Config {
        let mut c = crate::server::Config {
            database_url: self.database_url.clone(),
            bind: self.bind.clone(),
            no_demo: self.no_demo,
            shutdown_grace: std::time::Duration::from_secs(self.shutdown_grace_s),
            log_filter: self.log.clone(),
            log_json: self.log_format == LogFormat::Json,
            ..Default::default()
        };
        if let Some(w) = self.workers {
            c.workers = w;
        }
        c.queue.lease = std::time::Duration::from_secs(self.job_lease_s);
        c.queue.queue_limit = self.queue_limit;
        c.api.request_timeout = std::time::Duration::from_secs(self.request_timeout_s.max(1));
        c.api.centre_name = self
            .centre_name
            .as_deref()
            .map(|n| n.split_whitespace().collect::<Vec<_>>().join(" "))
            .filter(|n| !n.is_empty())
            .map(|n| n.chars().take(120).collect());
        c.auth = crate::auth::AuthConfig {
            enabled: !self.no_auth,
            secure_cookies: self.secure_cookies,
            session_ttl: std::time::Duration::from_secs(
                self.session_hours.clamp(1, 24 * 365) * 3600,
            ),
            public_metrics: self.public_metrics,
            brake: Default::default(),
        };
        self.limits.apply(&mut c);
        c
    }
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum KindArg {
    Lab,
    Imu,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ImuFormatArg {
    Phyphox,
    SensorLogger,
    XsensDot,
    Plain,
    XsensMt,
}

impl ImuFormatArg {
    fn format(self) -> crate::ingest::imu::ImuFormat {
        use crate::ingest::imu::ImuFormat;
        match self {
            ImuFormatArg::Phyphox => ImuFormat::Phyphox,
            ImuFormatArg::SensorLogger => ImuFormat::SensorLogger,
            ImuFormatArg::XsensDot => ImuFormat::XsensDot,
            ImuFormatArg::Plain => ImuFormat::Plain,
            ImuFormatArg::XsensMt => ImuFormat::XsensMt,
        }
    }
}

/// `process --kind imu`: the export read, the field analysis run (the same
/// [`crate::pipeline::field::analyse_recording`] as an upload), its profile written as JSON
/// with the format it was read as.
fn process_imu(
    out: &mut Vec<u8>,
    file: &std::path::Path,
    bytes: &[u8],
    format: Option<crate::ingest::imu::ImuFormat>,
) -> Result<(), CliError> {
    let fields: std::collections::BTreeMap<String, String> = format
        .map(|f| ("imu_format".to_string(), f.as_str().to_string()))
        .into_iter()
        .collect();
    let (_, read) = crate::pipeline::field::analyse_recording(bytes, &fields)
        .map_err(|e| CliError::Input(format!("{}: {e}", file.display())))?;
    #[derive(serde::Serialize)]
    struct Answer<'a> {
        kind: &'static str,
        format: crate::ingest::imu::ImuFormat,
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
            kind: "imu",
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

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum SideArg {
    Left,
    Right,
}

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

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum PlatformsArg {
    Single,
    Two,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Serve the HTTP API (the default with no command): SQLite, worker pool, demo set.
    Serve(ServeArgs),
    /// Back force for one stride of joint forces: a `/simulate` request on stdin.
    Simulate,
    /// Fit the eight back-model coefficients: a `/fit` request on stdin.
    Fit,
    /// Joint forces and moments of any planar chain: an `/inverse-dynamics` request on stdin.
    InverseDynamics,
    /// API tokens: make (the text is printed once), list, revoke.
    Token {
        #[command(subcommand)]
        command: TokenCommand,
    },
    /// Rank a database's horses for a rider: a `/matches` request on stdin.
    Match {
        /// SQLite database URL of a service's database (its stored predictions are used).
        #[arg(
            long,
            env = "HORSEBACK_DATABASE_URL",
            default_value = "sqlite://horseback.db"
        )]
        database_url: String,
    },
    /// Run one trial file (CSV, JSON or C3D; docs/trial-format.md) through the whole model,
    /// or, with `--kind imu`, a phone's accelerometer export through the field analysis
    /// (docs/trial-format.md#phone-recordings, docs/model.md#field-measurement).
    Process {
        /// The trial file; `.json` is read as JSON, `.c3d` as C3D, anything else as CSV.
        file: PathBuf,
        /// `lab` (default: markers, force plates, back sensors) or `imu` (a phone on the
        /// saddle).
        #[arg(long, value_enum, default_value = "lab")]
        kind: KindArg,
        /// `--kind imu` only: the export's format, when its header should not decide.
        #[arg(long, value_enum)]
        imu_format: Option<ImuFormatArg>,
        /// The horse's body mass, kg (a lab trial needs it).
        #[arg(long)]
        mass_kg: Option<f64>,
        /// The horse's breed (chooses the thesis's coefficients when there is nothing to fit).
        #[arg(long)]
        breed: Option<String>,
        /// The side the markers and platform saw (overrides the file's metadata).
        #[arg(long, value_enum)]
        side: Option<SideArg>,
        /// The load on the back, kg.
        #[arg(long)]
        load_kg: Option<f64>,
        /// Stride time, s (overrides stride detection).
        #[arg(long)]
        stride_time_s: Option<f64>,
        /// Marker low-pass cutoff, Hz (0: no filtering).
        #[arg(long)]
        filter_cutoff_hz: Option<f64>,
        /// Back-model inputs: joint forces (full) or vertical GRFs (approximate).
        #[arg(long, value_enum)]
        model: Option<ModelArg>,
        /// The back model: `anchored` (default; the back force averages the load's
        /// weight, docs/model.md#weight-anchor) or `thesis` (the thesis's numbers exactly).
        #[arg(long, value_enum)]
        back_model: Option<BackModelArg>,
        /// A segment table in the columns of data/segments_default.json.
        #[arg(long)]
        segments: Option<PathBuf>,
        /// Back-model coefficients (JSON object ks1..bh2) for a trial without back sensors.
        #[arg(long)]
        coefficients: Option<String>,
        /// Marker name mapping, JSON object: upload name → landmark name (for a C3D
        /// file: point label → landmark), given inline or as a path to a JSON file.
        #[arg(long)]
        marker_map: Option<String>,
        /// C3D only: the craniocaudal and vertical lab axes, e.g. `x,z` (default) or `-y,z`.
        #[arg(long)]
        axes: Option<String>,
        /// C3D only: direction of travel along the craniocaudal axis, `+`, `-` or `auto`.
        #[arg(long, allow_hyphen_values = true)]
        travel: Option<String>,
    },
    /// Write a realistic synthetic walk trial (CSV) with known ground truth.
    Synth {
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long, default_value = "Thoroughbred")]
        breed: String,
        #[arg(long, default_value_t = 500.0)]
        mass_kg: f64,
        /// Coefficients (JSON object ks1..bh2) for the back sensors; default: the thesis's breed mean.
        #[arg(long)]
        coefficients: Option<String>,
        /// Standard deviation of white noise on the total back force, N.
        #[arg(long, default_value_t = 2.0)]
        noise_n: f64,
        /// Standard deviation of white noise on each marker coordinate, mm.
        #[arg(long, default_value_t = 0.5)]
        marker_noise_mm: f64,
        /// Standard deviation of white noise on each GRF component, N.
        #[arg(long, default_value_t = 2.0)]
        grf_noise_n: f64,
        #[arg(long, default_value_t = 200.0)]
        fs_hz: f64,
        #[arg(long)]
        stride_time_s: Option<f64>,
        #[arg(long, value_enum, default_value = "single")]
        platforms: PlatformsArg,
        #[arg(long, value_enum, default_value = "left")]
        side: SideArg,
        /// Multiply this side's GRF (e.g. 0.9 for the less loaded side of a lame horse).
        #[arg(long, default_value_t = 1.0)]
        grf_scale: f64,
        /// Leave out the back-sensor columns.
        #[arg(long)]
        no_sensors: bool,
        /// Write the CSV here instead of stdout.
        #[arg(long, short)]
        output: Option<PathBuf>,
        /// Also write the ground truth (JSON) here.
        #[arg(long)]
        truth: Option<PathBuf>,
    },
    /// Write a synthetic phone recording of a walk (the plain CSV, gravity included), with
    /// its ground truth: for trying an upload, and for the long-recording benchmark.
    SynthPhone {
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Length of the walk, seconds.
        #[arg(long, default_value_t = 90.0)]
        seconds: f64,
        /// Readings a second.
        #[arg(long, default_value_t = 100.0)]
        fs_hz: f64,
        /// Strides a second.
        #[arg(long, default_value_t = 0.8)]
        stride_hz: f64,
        /// Write the gyroscope's columns too.
        #[arg(long)]
        gyro: bool,
        /// Write the CSV here instead of stdout.
        #[arg(long, short)]
        output: Option<PathBuf>,
        /// Also write the ground truth (JSON) here.
        #[arg(long)]
        truth: Option<PathBuf>,
    },
    /// A consistent copy of a database (`VACUUM INTO`), also while a server is running on it.
    Backup {
        /// Where to write the copy; an existing file is refused unless --force.
        path: PathBuf,
        #[arg(
            long,
            env = "HORSEBACK_DATABASE_URL",
            default_value = "sqlite://horseback.db"
        )]
        database_url: String,
        /// Replace an existing file at PATH.
        #[arg(long)]
        force: bool,
    },
    /// Put a backup back: checked first, refused while a server has the database open;
    /// the replaced file is kept as `<name>.pre-restore-<seconds>`.
    Restore {
        /// The backup file.
        path: PathBuf,
        #[arg(
            long,
            env = "HORSEBACK_DATABASE_URL",
            default_value = "sqlite://horseback.db"
        )]
        database_url: String,
    },
}

/// A token's role on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum RoleArg {
    Viewer,
    Editor,
    Admin,
}

/// `horseback token …`: each takes the database of the service (`--database-url`).
#[derive(Debug, Subcommand)]
pub enum TokenCommand {
    /// Make a token. Its text is printed on stdout this once (only its hash is stored);
    /// its id, name and role go to stderr.
    Create {
        #[arg(long, value_enum)]
        role: RoleArg,
        /// Who or what uses it (`front desk`, `ci`); unique among tokens not revoked.
        #[arg(long)]
        name: String,
        #[arg(
            long,
            env = "HORSEBACK_DATABASE_URL",
            default_value = "sqlite://horseback.db"
        )]
        database_url: String,
    },
    /// List the tokens (never their text) as JSON, as GET /api/v1/tokens does.
    List {
        #[arg(
            long,
            env = "HORSEBACK_DATABASE_URL",
            default_value = "sqlite://horseback.db"
        )]
        database_url: String,
    },
    /// Revoke a token by id or name: it and its web sessions stop working at once.
    Revoke {
        /// The token's id, or the name of a token not revoked.
        id_or_name: String,
        #[arg(
            long,
            env = "HORSEBACK_DATABASE_URL",
            default_value = "sqlite://horseback.db"
        )]
        database_url: String,
    },
}

/// What ended a command that did not succeed.
#[derive(Debug)]
pub enum CliError {
    /// Bad input: exit status 2.
    Input(String),
    /// Anything else: exit status 1.
    Other(String),
}

impl From<InvalidInput> for CliError {
    fn from(e: InvalidInput) -> Self {
        CliError::Input(e.to_string())
    }
}

/// Run the command line; returns the process exit status.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let command = cli.command.unwrap_or(Command::Serve(cli.serve));
    let mut out = Vec::new();
    match run(command, &mut std::io::stdin().lock(), &mut out) {
        Ok(()) => match std::io::stdout().lock().write_all(&out) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("horseback: writing the output failed: {e}");
                ExitCode::from(1)
            }
        },
        Err(CliError::Input(msg)) => {
            eprintln!("horseback: {msg}");
            ExitCode::from(2)
        }
        Err(CliError::Other(msg)) => {
            eprintln!("horseback: {msg}");
            ExitCode::from(1)
        }
    }
}

/// Run one command, reading `stdin` and writing the output to `out` only on success.
pub fn run(command: Command, stdin: &mut dyn Read, out: &mut Vec<u8>) -> Result<(), CliError> {
    match command {
        Command::Serve(args) => crate::server::serve_blocking(args.config())
            .map_err(|e| CliError::Other(format!("{e:#}"))),
        Command::Simulate => {
            let req: crate::requests::simulate::SimulateRequest = read_json(stdin)?;
            write_json(out, &crate::requests::simulate::simulate(req)?)
        }
        Command::Fit => {
            let req: crate::requests::fit::FitRequest = read_json(stdin)?;
            write_json(out, &crate::requests::fit::fit(req)?)
        }
        Command::InverseDynamics => {
            let req: crate::requests::inverse_dynamics::InverseDynamicsRequest = read_json(stdin)?;
            write_json(
                out,
                &crate::requests::inverse_dynamics::inverse_dynamics(&req)?,
            )
        }
        Command::Backup {
            path,
            database_url,
            force,
        } => {
            sqlite_only_command("backup", &database_url)?;
            let report = crate::db::backup::backup_blocking(&database_url, &path, force)
                .map_err(backup_error)?;
            out.extend_from_slice(format!("backup written: {report}\n").as_bytes());
            Ok(())
        }
        Command::Restore { path, database_url } => {
            sqlite_only_command("restore", &database_url)?;
            let report =
                crate::db::backup::restore_blocking(&path, &database_url).map_err(backup_error)?;
            out.extend_from_slice(format!("restored: {report}\n").as_bytes());
            Ok(())
        }
        Command::Token { command } => token_command(command, out),
        Command::Match { database_url } => {
            let req: crate::requests::matching::MatchRequest = read_json(stdin)?;
            let candidates = match_candidates(&database_url)?;
            write_json(
                out,
                &crate::requests::matching::run_match(&req, &candidates)?,
            )
        }
        Command::Process {
            file,
            kind,
            imu_format,
            mass_kg,
            breed,
            side,
            load_kg,
            stride_time_s,
            filter_cutoff_hz,
            model,
            back_model,
            segments,
            coefficients,
            marker_map,
            axes,
            travel,
        } => {
            let bytes = std::fs::read(&file).map_err(|e| {
                CliError::Input(format!("cannot read trial file {}: {e}", file.display()))
            })?;
            if let KindArg::Imu = kind {
                return process_imu(out, &file, &bytes, imu_format.map(ImuFormatArg::format));
            }
            let mass_kg = mass_kg.ok_or_else(|| {
                CliError::Input(
                    "--mass-kg is required for a lab trial: give the horse's body mass in kg"
                        .into(),
                )
            })?;
            let mut meta = BTreeMap::new();
            if let Some(s) = side {
                meta.insert("side".to_string(), side_name(s).to_string());
            }
            for (k, v) in [
                ("load_kg", load_kg),
                ("stride_time_s", stride_time_s),
                ("filter_cutoff_hz", filter_cutoff_hz),
            ] {
                if let Some(v) = v {
                    meta.insert(k.to_string(), v.to_string());
                }
            }
            for (k, v) in [("axes", axes), ("travel", travel)] {
                if let Some(v) = v {
                    meta.insert(k.to_string(), v);
                }
            }
            let mut options = IngestOptions::default();
            if let Some(m) = marker_map {
                let m = if m.trim_start().starts_with('{') {
                    m
                } else {
                    std::fs::read_to_string(&m).map_err(|e| {
                        CliError::Input(format!("cannot read --marker-map file {m}: {e}"))
                    })?
                };
                options.marker_map = serde_json::from_str(&m).map_err(|e| {
                    CliError::Input(format!(
                        "--marker-map must be a JSON object of upload name → landmark name: {e}"
                    ))
                })?;
            }
            // By the file's name, else its first bytes, as a form's file part is told.
            let format = Format::of_part(None, file.file_name().and_then(|n| n.to_str()), &bytes);
            let trial = crate::ingest::parse(format, &bytes, &meta, &options)
                .map_err(|e| CliError::Input(format!("{}: {e}", file.display())))?;
            let mut opts = ProcessOptions::new(mass_kg);
            opts.breed = breed;
            opts.model = model.map(|m| match m {
                ModelArg::Full => ModelKind::Full,
                ModelArg::Approximate => ModelKind::Approximate,
            });
            opts.back_model = match back_model {
                Some(BackModelArg::Thesis) => BackModel::Thesis,
                Some(BackModelArg::Anchored) | None => BackModel::Anchored,
            };
            if let Some(path) = segments {
                let json = std::fs::read_to_string(&path).map_err(|e| {
                    CliError::Input(format!("cannot read segment table {}: {e}", path.display()))
                })?;
                opts.segment_table = SegmentTable::from_json(&json)
                    .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
            }
            opts.coefficients = coefficients
                .as_deref()
                .map(parse_coefficients)
                .transpose()?;
            let result = process(&trial, &opts)
                .map_err(|e| CliError::Input(format!("{}: {e}", file.display())))?;
            write_json(out, &result)
        }
        Command::SynthPhone {
            seed,
            seconds,
            fs_hz,
            stride_hz,
            gyro,
            output,
            truth,
        } => {
            let params = crate::synth::imu::ImuParams {
                seed,
                seconds,
                fs_hz,
                stride_hz,
                gyro,
                pitch_deg: 2.0,
                list_deg: 2.0,
                twist_deg: 3.0,
                ..crate::synth::imu::ImuParams::default()
            };
            synth_phone(&params, output, truth, out)
        }
        Command::Synth {
            seed,
            breed,
            mass_kg,
            coefficients,
            noise_n,
            marker_noise_mm,
            grf_noise_n,
            fs_hz,
            stride_time_s,
            platforms,
            side,
            grf_scale,
            no_sensors,
            output,
            truth,
        } => {
            let mut p = SynthParams::new(seed, &breed, mass_kg);
            p.coefficients = coefficients
                .as_deref()
                .map(parse_coefficients)
                .transpose()?;
            p.noise_n = noise_n;
            p.marker_noise_mm = marker_noise_mm;
            p.grf_noise_n = grf_noise_n;
            p.sample_rate_hz = fs_hz;
            p.stride_time_s = stride_time_s;
            p.platforms = match platforms {
                PlatformsArg::Single => Platforms::Single,
                PlatformsArg::Two => Platforms::Two,
            };
            p.side = match side {
                SideArg::Left => Side::Left,
                SideArg::Right => Side::Right,
            };
            p.grf_scale = grf_scale;
            p.sensors = !no_sensors;
            let trial = generate(&p).map_err(|e| CliError::Input(e.to_string()))?;
            if let Some(path) = truth {
                let json = serde_json::to_vec_pretty(&trial.truth).expect("truth serialises");
                std::fs::write(&path, json).map_err(|e| {
                    CliError::Other(format!("cannot write {}: {e}", path.display()))
                })?;
            }
            let csv = trial.to_csv();
            match output {
                Some(path) => std::fs::write(&path, csv)
                    .map_err(|e| CliError::Other(format!("cannot write {}: {e}", path.display()))),
                None => {
                    out.extend_from_slice(csv.as_bytes());
                    Ok(())
                }
            }
        }
    }
}

/// `synth-phone`: a walk with the saddle's pitch, list and twist, in a random orientation.
fn synth_phone(
    params: &crate::synth::imu::ImuParams,
    output: Option<PathBuf>,
    truth: Option<PathBuf>,
    out: &mut Vec<u8>,
) -> Result<(), CliError> {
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
    let (csv, known) = crate::synth::imu::recording(params);
    let write = |path: &PathBuf, bytes: &[u8]| {
        std::fs::write(path, bytes)
            .map_err(|e| CliError::Other(format!("cannot write {}: {e}", path.display())))
    };
    if let Some(path) = truth {
        let json = serde_json::json!({"stride_hz": known.stride_hz, "force_n": known.force_n, "fore_aft_range_mm": known.ap_range_mm, "side_to_side_range_mm": known.ml_range_mm});
        write(
            &path,
            &serde_json::to_vec_pretty(&json).expect("truth serialises"),
        )?;
    }
    match output {
        Some(path) => write(&path, csv.as_bytes()),
        None => {
            out.extend_from_slice(csv.as_bytes());
            Ok(())
        }
    }
}

fn side_name(s: SideArg) -> &'static str {
    match s {
        SideArg::Left => "left",
        SideArg::Right => "right",
    }
}

fn parse_coefficients(s: &str) -> Result<Coefficients, CliError> {
    let c: Coefficients = serde_json::from_str(s).map_err(|e| {
        CliError::Input(format!(
            "--coefficients must be a JSON object with ks1, bs1, kh1, bh1, ks2, bs2, kh2, bh2 (N/m and N·s/m): {e}"
        ))
    })?;
    for (name, v) in crate::model::back::COEFFICIENT_NAMES
        .iter()
        .zip(c.to_array())
    {
        if !(v.is_finite() && v > 0.0) {
            return Err(CliError::Input(format!(
                "--coefficients: {name} must be a positive number, got {v}"
            )));
        }
    }
    Ok(c)
}

/// Run a `horseback token …` command against its database.
fn token_command(command: TokenCommand, out: &mut Vec<u8>) -> Result<(), CliError> {
    use crate::auth::tokens::{self, TokenError};
    use crate::auth::Role;
    let url = match &command {
        TokenCommand::Create { database_url, .. }
        | TokenCommand::List { database_url }
        | TokenCommand::Revoke { database_url, .. } => database_url.clone(),
    };
    let other =
        |what: &str, e: &dyn std::fmt::Display| CliError::Other(format!("{what} {url}: {e}"));
    let token_error = |e: TokenError| match e {
        TokenError::Db(e) => CliError::Other(format!("the database {url}: {e}")),
        e => CliError::Input(e.to_string()),
    };
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| other("starting the async runtime for", &e))?;
    runtime.block_on(async {
        let pool = crate::db::connect(&url, 2).await.map_err(|e| other("opening the database", &e))?;
        crate::db::migrate(&pool).await.map_err(|e| other("migrating the database", &e))?;
        let result = match command {
            TokenCommand::Create { role, name, .. } => {
                let role = match role {
                    RoleArg::Viewer => Role::Viewer,
                    RoleArg::Editor => Role::Editor,
                    RoleArg::Admin => Role::Admin,
                };
                let issued = tokens::create(&pool, &name, role).await.map_err(token_error)?;
                eprintln!(
                    "horseback: token {} `{}` ({}) made. Its text, on stdout, is shown this once: store it now.",
                    issued.row.id, issued.row.name, issued.row.role
                );
                out.extend_from_slice(issued.token.as_bytes());
                out.push(b'\n');
                Ok(())
            }
            TokenCommand::List { .. } => {
                let rows = crate::db::tokens::list(&pool).await.map_err(|e| other("reading the tokens of", &e))?;
                let items: Vec<serde_json::Value> = rows
                    .into_iter()
                    .map(token_json)
                    .collect();
                write_json(out, &serde_json::json!({"items": items, "next": null}))
            }
            TokenCommand::Revoke { id_or_name, .. } => {
                let row = tokens::revoke(&pool, &id_or_name).await.map_err(token_error)?;
                write_json(out, &token_json(row))
            }
        };
        pool.close().await;
        result
    })
}

/// The stored horses of the database at `url` as matching candidates.
/// A refused backup or restore is the user's to fix (status 2); a failure is status 1.
/// `backup` and `restore` copy a SQLite file; a PostgreSQL registry is backed up with the
/// server's own tools (README "Running a registry on PostgreSQL").
fn sqlite_only_command(what: &str, database_url: &str) -> Result<(), CliError> {
    match crate::db::Backend::of_url(database_url) {
        Ok(crate::db::Backend::Sqlite) => Ok(()),
        Ok(crate::db::Backend::Postgres) => Err(CliError::Input(format!(
            "`horseback {what}` copies a SQLite database file; {} is PostgreSQL: use \
             `pg_dump --format=custom` to back it up and `pg_restore` to restore it \
             (README: Running a registry on PostgreSQL)",
            crate::db::redact(database_url)
        ))),
        Err(e) => Err(CliError::Input(e)),
    }
}

fn backup_error(e: crate::db::backup::BackupError) -> CliError {
    use crate::db::backup::BackupError as B;
    match e {
        B::Exists(_) | B::BadBackup { .. } | B::InUse(_) | B::NotAFile(_) => {
            CliError::Input(e.to_string())
        }
        _ => CliError::Other(e.to_string()),
    }
}

fn match_candidates(url: &str) -> Result<crate::model::matching::Candidates, CliError> {
    let other =
        |what: &str, e: &dyn std::fmt::Display| CliError::Other(format!("{what} {url}: {e}"));
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| other("starting the async runtime for", &e))?;
    runtime.block_on(async {
        let pool = crate::db::connect(url, 2)
            .await
            .map_err(|e| other("opening the database", &e))?;
        crate::db::migrate(&pool)
            .await
            .map_err(|e| other("migrating the database", &e))?;
        let c = crate::db::predictions::candidates(&pool)
            .await
            .map_err(|e| other("reading the horses of", &e))?;
        pool.close().await;
        Ok(crate::model::matching::Candidates::new(c))
    })
}

fn read_json<T: serde::de::DeserializeOwned>(stdin: &mut dyn Read) -> Result<T, CliError> {
    let mut buf = Vec::new();
    stdin
        .read_to_end(&mut buf)
        .map_err(|e| CliError::Input(format!("cannot read the request on stdin: {e}")))?;
    if buf.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(CliError::Input(
            "expected a JSON request on stdin, got nothing".to_string(),
        ));
    }
    serde_json::from_slice(&buf)
        .map_err(|e| CliError::Input(format!("the request on stdin is not valid: {e}")))
}

fn write_json<T: Serialize>(out: &mut Vec<u8>, value: &T) -> Result<(), CliError> {
    serde_json::to_writer_pretty(&mut *out, value)
        .map_err(|e| CliError::Other(format!("cannot encode the output: {e}")))?;
    out.push(b'\n');
    Ok(())
}

/// A token as `token list` and `token revoke` print it (never its text).
fn token_json(r: crate::db::tokens::TokenRow) -> serde_json::Value {
    serde_json::json!({"id": r.id, "name": r.name, "role": r.role, "created_at": r.created_at,
                       "revoked_at": r.revoked_at, "last_used_at": r.last_used_at})
}
