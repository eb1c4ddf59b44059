//! The command-line front: the same JSON as the HTTP API (docs/api.md), on stdin and stdout.
//!
//! Bad input on any command: a message on stderr naming what is wrong, exit status 2,
//! nothing on stdout. Anything else that fails (an I/O error writing the output): exit 1.
//!
//! This file parses the arguments and sends each command to its own file: [`serve`],
//! [`stateless`] (simulate, fit, inverse-dynamics), [`process`], [`synth`], [`synth_phone`],
//! [`matching`], [`token`] and [`backup`] (backup and restore).

use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use serde::Serialize;

use crate::model::back::Coefficients;
use crate::problem::InvalidInput;

mod backup;
mod matching;
mod process;
mod serve;
mod stateless;
mod synth;
mod synth_phone;
mod token;

pub use process::{BackModelArg, ImuFormatArg, KindArg, ModelArg, ProcessArgs};
pub use serve::{LogFormat, ServeArgs};
pub use synth::{PlatformsArg, SynthArgs};
pub use synth_phone::SynthPhoneArgs;
pub use token::{RoleArg, TokenCommand};

/// The environment variable every command's `--database-url` is also read from.
const DATABASE_URL_ENV: &str = "HORSEBACK_DATABASE_URL";
/// The database every command's `--database-url` names when neither it nor
/// [`DATABASE_URL_ENV`] is given.
const DEFAULT_DATABASE_URL: &str = "sqlite://horseback.db";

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

/// The side of the horse the markers and platform saw.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum SideArg {
    Left,
    Right,
}

impl From<SideArg> for crate::model::Side {
    fn from(s: SideArg) -> crate::model::Side {
        match s {
            SideArg::Left => crate::model::Side::Left,
            SideArg::Right => crate::model::Side::Right,
        }
    }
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
        #[arg(long, env = DATABASE_URL_ENV, default_value = DEFAULT_DATABASE_URL)]
        database_url: String,
    },
    /// Run one trial file (CSV, JSON or C3D; docs/trial-format.md) through the whole model,
    /// or, with `--kind imu`, a phone's accelerometer export through the field analysis
    /// (docs/trial-format.md#phone-recordings, docs/model.md#field-measurement).
    Process(ProcessArgs),
    /// Write a realistic synthetic walk trial (CSV) with known ground truth.
    Synth(SynthArgs),
    /// Write a synthetic phone recording of a walk (the plain CSV, gravity included), with
    /// its ground truth: for trying an upload, and for the long-recording benchmark.
    SynthPhone(SynthPhoneArgs),
    /// A consistent copy of a database (`VACUUM INTO`), also while a server is running on it.
    Backup {
        /// Where to write the copy; an existing file is refused unless --force.
        path: PathBuf,
        #[arg(long, env = DATABASE_URL_ENV, default_value = DEFAULT_DATABASE_URL)]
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
        #[arg(long, env = DATABASE_URL_ENV, default_value = DEFAULT_DATABASE_URL)]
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
        Command::Serve(args) => serve::serve(&args),
        Command::Simulate => stateless::simulate(stdin, out),
        Command::Fit => stateless::fit(stdin, out),
        Command::InverseDynamics => stateless::inverse_dynamics(stdin, out),
        Command::Backup {
            path,
            database_url,
            force,
        } => backup::backup(&path, &database_url, force, out),
        Command::Restore { path, database_url } => backup::restore(&path, &database_url, out),
        Command::Token { command } => token::token_command(command, out),
        Command::Match { database_url } => matching::run_match(&database_url, stdin, out),
        Command::Process(args) => process::process(args, out),
        Command::SynthPhone(args) => synth_phone::synth_phone(args, out),
        Command::Synth(args) => synth::synth(args, out),
    }
}

/// `--coefficients`: a JSON object of the eight back-model coefficients, each positive.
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

/// Run `work` on the database at `url` (opened and migrated) on a runtime of its own, and
/// close the database after it.
fn with_database<T>(
    url: &str,
    work: impl AsyncFnOnce(&crate::service::Pool) -> Result<T, CliError>,
) -> Result<T, CliError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| database_error("starting the async runtime for", url, e))?;
    runtime.block_on(async {
        let pool = crate::service::store::connect(url, 2)
            .await
            .map_err(|e| database_error("opening the database", url, e))?;
        crate::service::store::migrate(&pool)
            .await
            .map_err(|e| database_error("migrating the database", url, e))?;
        let result = work(&pool).await;
        pool.close().await;
        result
    })
}

/// `error` as a failure that names the database at `url`: exit status 1.
fn database_error(what: &str, url: &str, error: impl std::fmt::Display) -> CliError {
    CliError::Other(format!("{what} {url}: {error}"))
}

/// The JSON request on stdin; nothing, or JSON that does not fit `T`, is bad input.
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

/// `value` as pretty JSON and a line end, onto `out`.
fn write_json<T: Serialize>(out: &mut Vec<u8>, value: &T) -> Result<(), CliError> {
    serde_json::to_writer_pretty(&mut *out, value)
        .map_err(|e| CliError::Other(format!("cannot encode the output: {e}")))?;
    out.push(b'\n');
    Ok(())
}

/// `bytes` written to `path`; a failure is exit status 1.
fn write_file(path: &std::path::Path, bytes: &[u8]) -> Result<(), CliError> {
    std::fs::write(path, bytes)
        .map_err(|e| CliError::Other(format!("cannot write {}: {e}", path.display())))
}

/// Where `synth` and `synth-phone` write: the generated file and its ground truth.
#[derive(Debug, clap::Args)]
pub struct GeneratedOutput {
    /// Write the CSV here instead of stdout.
    #[arg(long, short)]
    pub output: Option<PathBuf>,
    /// Also write the ground truth (JSON) here.
    #[arg(long)]
    pub truth: Option<PathBuf>,
}

impl GeneratedOutput {
    /// `truth` as pretty JSON to `--truth` when given, then `csv` to `--output`, else onto
    /// stdout's `out`.
    fn write(self, csv: &[u8], truth: &impl Serialize, out: &mut Vec<u8>) -> Result<(), CliError> {
        if let Some(path) = self.truth {
            let json = serde_json::to_vec_pretty(truth).expect("truth serialises");
            write_file(&path, &json)?;
        }
        write_output(self.output, csv, out)
    }
}

/// A generated file: to `output` when given, else onto stdout's `out`.
fn write_output(output: Option<PathBuf>, bytes: &[u8], out: &mut Vec<u8>) -> Result<(), CliError> {
    match output {
        Some(path) => write_file(&path, bytes),
        None => {
            out.extend_from_slice(bytes);
            Ok(())
        }
    }
}
