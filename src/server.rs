//! Start-up and shutdown of `horseback serve`: configuration, telemetry, the database
//! (migrations applied, jobs of a dead process re-queued), the worker pool, the demo set,
//! the HTTP server, and a graceful stop on SIGTERM or Ctrl-C.
//!
//! The listener is bound before anything else is announced, and the bound address is
//! printed on stdout (`horseback listening on http://ADDR`), so `--bind 127.0.0.1:0` works
//! and a script can read the port.

use std::io::Write;
use std::sync::atomic::Ordering;
use std::time::Duration;

use anyhow::Context;
use tokio::net::TcpListener;
use tracing::{error, info, warn};

use crate::app::{ApiConfig, App, AppState};
use crate::db;
use crate::db::horses::NewHorse;
use crate::ingest::Format;
use crate::jobs::{self, Queue, QueueConfig, WorkerPool};
use crate::service::intake::{self, Accepted, Upload};

/// Everything `serve` needs to know.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// `sqlite://horseback.db` (created if missing), `sqlite:///abs/path.db`, …
    pub database_url: String,
    /// `127.0.0.1:8080`; port 0 picks a free port (printed at start).
    pub bind: String,
    /// Worker count; at least 1.
    pub workers: usize,
    /// Skip loading the demo set into an empty database.
    pub no_demo: bool,
    pub queue: QueueConfig,
    pub api: ApiConfig,
    /// Access control: on unless `--no-auth`; cookie and session settings.
    pub auth: crate::auth::AuthConfig,
    /// How long a graceful stop waits for running jobs before putting them back in the queue.
    pub shutdown_grace: Duration,
    /// `tracing` filter (`info`, `horseback=debug,tower_http=info`, …).
    pub log_filter: String,
    /// Logs as JSON lines instead of text.
    pub log_json: bool,
    /// What one client may hold: connections, time to send a request head.
    pub conn_limits: crate::http::serve::ConnLimits,
}

/// The `serve` flags of the bounds against hostile clients (README, configuration; each
/// also from its environment variable). Flattened into [`crate::cli::ServeArgs`].
#[derive(Debug, Clone, clap::Args)]
pub struct LimitArgs {
    /// Seconds a client has to send a whole request head; also the most a keep-alive
    /// connection sits idle between requests.
    #[arg(long, env = "HORSEBACK_HEADER_READ_TIMEOUT_S", default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..=3600))]
    pub header_read_timeout_s: u64,
    /// Connections served at once; over it the oldest connection not in a request is closed.
    #[arg(long, env = "HORSEBACK_MAX_CONNECTIONS", default_value_t = 512, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub max_connections: u64,
    /// Computations at once, the workers' and the model endpoints' (`/fit`,
    /// `/inverse-dynamics`) together (default: one per core). A request that finds every
    /// slot busy for a second is answered 503.
    #[arg(long, env = "HORSEBACK_COMPUTE_SLOTS", value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub compute_slots: Option<u64>,
    /// MiB that all uploads in flight may hold together (their bodies, parses and zip
    /// unpacking); an upload that cannot get its share within 2 s is answered 503.
    #[arg(long, env = "HORSEBACK_UPLOAD_MEMORY_MIB", default_value_t = (crate::app::DEFAULT_UPLOAD_MEMORY_BYTES >> 20) as u64, value_parser = clap::value_parser!(u64).range(1..=1 << 20))]
    pub upload_memory_mib: u64,
    /// Failed sign-ins (bearer tokens that sign no one in, failed `/login`s) one client
    /// address may make at once before it is answered 429.
    #[arg(long, env = "HORSEBACK_AUTH_BRAKE_BURST", default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..))]
    pub auth_brake_burst: u32,
    /// Failed sign-ins a client address regains per minute.
    #[arg(long, env = "HORSEBACK_AUTH_BRAKE_PER_MINUTE", default_value_t = 60, value_parser = clap::value_parser!(u32).range(1..))]
    pub auth_brake_per_minute: u32,
    /// Addresses of proxies whose `X-Forwarded-For` names the client (comma-separated);
    /// none by default, and the header is then ignored.
    #[arg(long, env = "HORSEBACK_TRUSTED_PROXY", value_delimiter = ',')]
    pub trusted_proxy: Vec<std::net::IpAddr>,
}

impl LimitArgs {
    /// Write these settings into `config`.
    pub fn apply(&self, config: &mut Config) {
        config.conn_limits = crate::http::serve::ConnLimits {
            header_read_timeout: Duration::from_secs(self.header_read_timeout_s),
            max_connections: self.max_connections as usize,
        };
        config.api.upload_memory_bytes = (self.upload_memory_mib as usize) << 20;
        config.auth.brake = crate::auth::brake::BrakeConfig {
            burst: self.auth_brake_burst,
            per_minute: self.auth_brake_per_minute,
            trusted_proxies: self.trusted_proxy.clone(),
        };
        if let Some(n) = self.compute_slots {
            config.queue.compute_slots = n as usize;
        }
    }
}

impl Default for Config {
    fn default() -> Self {
        Config {
            database_url: "sqlite://horseback.db".to_string(),
            bind: "127.0.0.1:8080".to_string(),
            workers: default_workers(),
            no_demo: false,
            queue: QueueConfig::default(),
            api: ApiConfig::default(),
            auth: crate::auth::AuthConfig::default(),
            shutdown_grace: Duration::from_secs(30),
            log_filter: "info".to_string(),
            log_json: false,
            conn_limits: Default::default(),
        }
    }
}

/// Two workers per core. A job waits for the database between its computations (loading
/// the upload, the claim's and the result's commits, each behind the one writer), so with
/// one worker per core a core sat idle while its worker waited: with two, one computes while
/// the other waits. Measured with `scripts/load.sh --skip-http --uploads 1000` on 2 cores
/// (docs/PERFORMANCE.md, "1,000 uploads"). The computations themselves run on the
/// blocking pool, so HTTP is served beside them either way.
pub fn default_workers() -> usize {
    2 * std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(2)
}

/// Structured logs on stderr (stdout carries only the listening line).
pub fn init_telemetry(filter: &str, json: bool) {
    let filter = tracing_subscriber::EnvFilter::try_new(filter).unwrap_or_else(|e| {
        eprintln!("horseback: log filter `{filter}` is not valid ({e}); using `info`");
        tracing_subscriber::EnvFilter::new("info")
    });
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(ansi)
        .with_writer(std::io::stderr);
    // A second initialisation (tests) keeps the first. Text lines write every value
    // escaped (telemetry::EscapedFields); JSON escapes its strings itself.
    let _ = if json {
        builder.json().try_init()
    } else {
        builder
            .fmt_fields(crate::telemetry::EscapedFields)
            .try_init()
    };
}

/// Run the server on a new tokio runtime until SIGTERM or Ctrl-C.
pub fn serve_blocking(config: Config) -> anyhow::Result<()> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    let result = runtime.block_on(run(config));
    // A computation still running after the grace period was put back in the queue; do
    // not wait for its thread (dropping the runtime would).
    runtime.shutdown_timeout(Duration::from_secs(1));
    result
}

/// Run the server until SIGTERM or Ctrl-C.
pub async fn run(config: Config) -> anyhow::Result<()> {
    init_telemetry(&config.log_filter, config.log_json);
    let workers = config.workers;
    let pool = open_database(&config).await?;
    let listener = TcpListener::bind(&config.bind)
        .await
        .with_context(|| format!("binding {}", config.bind))?;
    let addr = listener.local_addr().context("reading the bound address")?;

    let queue = Queue::new(config.queue.clone());
    let first_admin = if config.auth.enabled {
        crate::auth::tokens::ensure_first_admin(&pool)
            .await
            .context("making the first admin token")?
    } else {
        None
    };
    let state = AppState::with_auth(
        pool.clone(),
        queue.clone(),
        config.api.clone(),
        config.auth.clone(),
    );
    if db::Backend::of(&pool) == db::Backend::Postgres {
        // Other nodes' revocations drop this node's verified tokens at once.
        tokio::spawn(db::tokens::listen_for_revocations(
            config.database_url.clone(),
        ));
    }
    let worker_pool = WorkerPool::start(pool.clone(), queue.clone(), workers);
    queue_recompute_if_stale(&pool, &queue).await;
    if !config.no_demo {
        spawn_demo_load(state.clone());
    }

    announce_listening(&config, addr)?;
    announce_access(&config, first_admin.as_deref(), addr);

    let stop_rx = stop_on_signal(state.clone());
    crate::http::serve::serve(
        listener,
        crate::router::app(state.clone()),
        config.conn_limits,
        stop_rx,
    )
    .await;

    stop_workers(worker_pool, config.shutdown_grace).await;
    pool.close().await;
    Ok(())
}

/// Open the database, apply the migrations and re-queue the jobs a stopped process left running.
async fn open_database(config: &Config) -> anyhow::Result<db::Pool> {
    let workers = config.workers;
    // Workers, the demo loader and requests share the pool; SQLite serialises writers anyway.
    let pool = db::connect_with(
        &config.database_url,
        (workers as u32 + 8).max(16),
        db::Checkpoints::InBackground,
    )
    .await
    .with_context(|| format!("opening the database {}", config.database_url))?;
    db::migrate(&pool)
        .await
        .context("applying the database migrations")?;
    let (requeued, failed) = jobs::recover(&pool, config.queue.lease)
        .await
        .context("re-queueing jobs left running")?;
    if requeued + failed > 0 {
        warn!(requeued, failed, "jobs whose lease ran out (left running by a process that stopped) were re-queued, or failed when out of attempts");
    }
    Ok(pool)
}

/// The start's recompute of the predictions ([`jobs::recompute_if_stale`]); a failure is only logged.
async fn queue_recompute_if_stale(pool: &db::Pool, queue: &Queue) {
    // Predictions stored by an older model version (or before predictions were stored)
    // are stale: queue one recompute of every horse.
    match jobs::recompute_if_stale(pool, queue).await {
        Ok(true) => {
            info!("the stored predictions may be stale: a recompute of every horse is queued")
        }
        Ok(false) => {}
        Err(e) => {
            warn!(error = %e, "queueing the prediction recompute at start failed; the next change retries it")
        }
    }
}

/// Load the demo set into an empty database in the background, logging the outcome.
fn spawn_demo_load(app: AppState) {
    tokio::spawn(async move {
        match load_demo(&app).await {
            Ok(0) => {}
            Ok(n) => info!(horses = n, "demo set loaded (marked `demo: true`)"),
            Err(e) => error!(error = %format!("{e:#}"), "loading the demo set failed"),
        }
    });
}

/// Log and print on stdout the bound address (`horseback listening on http://ADDR`).
fn announce_listening(config: &Config, addr: std::net::SocketAddr) -> anyhow::Result<()> {
    info!(%addr, workers = config.workers, database = %config.database_url, "listening");
    let mut out = std::io::stdout().lock();
    writeln!(out, "horseback listening on http://{addr}").context("writing to stdout")?;
    out.flush().context("writing to stdout")?;
    Ok(())
}

/// On SIGTERM or Ctrl-C, mark the state shutting down and signal the server to stop.
fn stop_on_signal(state: AppState) -> tokio::sync::watch::Receiver<bool> {
    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    tokio::spawn(async move {
        shutdown_signal().await;
        info!("stopping: no new requests or jobs; finishing those running");
        state.shutting_down.store(true, Ordering::SeqCst);
        let _ = stop_tx.send(true);
    });
    stop_rx
}

/// Stop the worker pool, waiting up to `grace` for running jobs, and log what became of them.
async fn stop_workers(worker_pool: WorkerPool, grace: Duration) {
    let report = worker_pool.shutdown(grace).await;
    info!(
        finished = report.finished,
        requeued = report.requeued,
        "workers stopped"
    );
}

/// Say on the console how access works for this run: a loud warning when authentication
/// is off, or where the first admin token is. On a terminal the token is printed once,
/// framed (never a log line). When stderr is not a terminal (a service manager that sends
/// it to the log, a container), the token goes to a file only its user may read, beside
/// the database ([`first_token_path`]), and only that file's path is printed.
fn announce_access(config: &Config, first_admin: Option<&str>, addr: std::net::SocketAddr) {
    let rule = "=".repeat(78);
    if !config.auth.enabled {
        warn!("AUTHENTICATION IS OFF (--no-auth): every request is an admin; for local experiments only");
        eprintln!("{rule}\n  WARNING: AUTHENTICATION IS OFF (--no-auth / HORSEBACK_NO_AUTH).\n  Anyone who can reach http://{addr} can read, change and delete everything.\n  Use this for local experiments only.\n{rule}");
        return;
    }
    let Some(token) = first_admin else { return };
    let more = "More tokens: horseback token create --role viewer|editor|admin --name NAME";
    if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        info!("first start: an admin token was made and printed once on the console (not in the logs)");
        eprintln!("{rule}\n  First start: an admin token was made. It is shown this once; store it now.\n\n  HORSEBACK_ADMIN_TOKEN={token}\n\n  API:  curl -H 'Authorization: Bearer {token}' http://{addr}/api/v1/horses\n  Web:  sign in at http://{addr}/login by pasting the token.\n  {more}\n{rule}");
        return;
    }
    let path = first_token_path(&config.database_url);
    match write_private(&path, &format!("{token}\n")) {
        Ok(()) => {
            info!(path = %path.display(), "first start: an admin token was made and written to a file readable by this user only (not to the logs)");
            eprintln!("{rule}\n  First start: an admin token was made and written to\n\n  {}\n\n  (readable by this user only). Read it, store it, then delete the file.\n  Sign in at http://{addr}/login by pasting it. {more}\n{rule}", path.display());
        }
        Err(e) => error!(
            path = %path.display(), error = %e,
            "first start: an admin token was made but could not be written to its file, and is not shown; make one with `horseback token create --role admin --name NAME` on this database"
        ),
    }
}

/// Where a first start writes its admin token when stderr is not a terminal: beside a
/// SQLite database file (`horseback.db` → `horseback.db.admin-token`), else (PostgreSQL,
/// an in-memory database) `horseback-admin-token` in the working directory.
pub fn first_token_path(database_url: &str) -> std::path::PathBuf {
    match db::backup::database_path(database_url) {
        Ok(db) if db::Backend::of_url(database_url) == Ok(db::Backend::Sqlite) => {
            let name = db
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            db.with_file_name(format!("{name}.admin-token"))
        }
        _ => std::path::PathBuf::from("horseback-admin-token"),
    }
}

/// Write `text` to `path` with mode 0600: to a new file beside it (so no other user's
/// permissions or an old file's mode carry over), then renamed over `path`.
fn write_private(path: &std::path::Path, text: &str) -> std::io::Result<()> {
    let tmp = path.with_extension(format!("tmp-{}", uuid::Uuid::new_v4().simple()));
    let mut options = std::fs::OpenOptions::new();
    options.write(true).create_new(true);
    #[cfg(unix)]
    std::os::unix::fs::OpenOptionsExt::mode(&mut options, 0o600);
    let written = options.open(&tmp).and_then(|mut f| {
        f.write_all(text.as_bytes())?;
        f.sync_all()
    });
    match written.and_then(|()| std::fs::rename(&tmp, path)) {
        Ok(()) => Ok(()),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

async fn shutdown_signal() {
    let ctrl_c = async {
        if let Err(e) = tokio::signal::ctrl_c().await {
            error!(error = %e, "cannot listen for Ctrl-C");
            std::future::pending::<()>().await;
        }
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(e) => {
                error!(error = %e, "cannot listen for SIGTERM");
                std::future::pending::<()>().await;
            }
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {}
        _ = terminate => {}
    }
}

/// Load the demo set ([`crate::demo::demo_set`]) into an empty database: its horses marked
/// `demo`, its trials uploaded through the same path as the API's (so the workers process
/// them). Returns the number of horses loaded (0 when the database had horses).
pub async fn load_demo(app: &App) -> anyhow::Result<usize> {
    if !db::horses::claim_demo_load(&app.db).await? {
        return Ok(0);
    }
    let set = tokio::task::spawn_blocking(crate::demo::demo_set)
        .await
        .context("making the demo set")?;
    let mut loaded = 0;
    for h in set {
        let horse = db::horses::insert(
            &app.db,
            &NewHorse {
                name: h.name.clone(),
                breed: h.breed.clone(),
                mass_kg: h.mass_kg,
                height_m: Some(h.height_m),
                age_years: Some(h.age_years),
                sex: Some(h.sex.clone()),
                notes: Some(h.notes.clone()),
                demo: true,
            },
        )
        .await
        .with_context(|| format!("storing demo horse {}", h.name))?;
        loaded += 1;
        for t in h.trials {
            let upload = Upload {
                bytes: t.csv.into_bytes().into(),
                format: Format::Csv,
                file_name: Some(t.file_name.clone()),
                fields: t.metadata.into_iter().collect(),
                options: Default::default(),
            };
            match intake::accept(&app.db, &app.queue, &horse, upload).await {
                Ok(Accepted::Created { .. }) | Ok(Accepted::Duplicate { .. }) => {}
                Err(e) => {
                    warn!(horse = %h.name, file = %t.file_name, error = %e, "a demo trial was rejected")
                }
            }
        }
    }
    Ok(loaded)
}
