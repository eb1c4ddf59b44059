//! `horseback serve` (also the command line with no command): its options, each also from
//! an environment variable, and the server's configuration made from them.

use clap::ValueEnum;

use super::{CliError, DATABASE_URL_ENV, DEFAULT_DATABASE_URL};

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
    #[arg(long, env = DATABASE_URL_ENV, default_value = DEFAULT_DATABASE_URL)]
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

/// `serve`: the HTTP API until it is stopped.
pub(super) fn serve(args: &ServeArgs) -> Result<(), CliError> {
    crate::server::serve_blocking(args.config()).map_err(|e| CliError::Other(format!("{e:#}")))
}
