//! The application state every handler sees: [`AppState`], a cheap clone of `Arc<App>`.

use std::ops::Deref;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

use crate::db::Pool;

use crate::auth::AuthConfig;
use crate::jobs::Queue;
use crate::telemetry::HttpMetrics;

/// Settings of the HTTP layer.
#[derive(Debug, Clone, PartialEq)]
pub struct ApiConfig {
    /// A request that takes longer is answered 503 (problem+json).
    pub request_timeout: Duration,
    /// The centre's name, shown in the header of printed pages (`--centre-name`,
    /// `HORSEBACK_CENTRE_NAME`); `None` leaves it out.
    pub centre_name: Option<String>,
    /// The memory all uploads in flight may hold together, bytes (`--upload-memory-mib`;
    /// [`UploadBudget`]).
    pub upload_memory_bytes: usize,
}

/// The default of [`ApiConfig::upload_memory_bytes`]: 384 MiB, room for one zip's unpacking
/// (256 MiB) beside a few uploads of CSV, and within what a small server has to spare.
pub const DEFAULT_UPLOAD_MEMORY_BYTES: usize = 384 << 20;

impl Default for ApiConfig {
    fn default() -> Self {
        ApiConfig {
            request_timeout: Duration::from_secs(60),
            centre_name: None,
            upload_memory_bytes: DEFAULT_UPLOAD_MEMORY_BYTES,
        }
    }
}

/// Everything a request may need.
#[derive(Debug)]
pub struct App {
    /// The database (SQLite through sqlx); the only place state lives.
    pub db: Pool,
    /// The job queue shared with the worker pool: limits, wake-ups, worker liveness and
    /// job outcome counters.
    pub queue: Arc<Queue>,
    /// Request counts and latency histograms for `/metrics`.
    pub metrics: HttpMetrics,
    /// The horses as matching sees them, held in memory while the database says they are
    /// current (see [`crate::db::predictions::CandidateCache`]).
    pub candidates: crate::db::predictions::CandidateCache,
    /// Matches computed at once: one per core. A match is CPU work, so more at once only
    /// adds memory (a heavy answer holds a few MB while it is written); the others wait
    /// their turn without holding a thread.
    pub match_slots: tokio::sync::Semaphore,
    /// What every upload in flight may hold together (the API's and the web form's).
    pub upload_budget: UploadBudget,
    pub config: ApiConfig,
    /// Who may do what: on/off, cookie and session settings (`crate::auth`).
    pub auth: AuthConfig,
    /// Bearer tokens verified within the last second ([`crate::auth::tokens::TokenCache`]).
    pub token_cache: crate::auth::tokens::TokenCache,
    /// Failed sign-ins per client address ([`crate::auth::brake`]).
    pub brake: crate::auth::brake::Brake,
    /// Set when a graceful shutdown began: `/readyz` then answers 503 so that a load
    /// balancer stops sending work.
    pub shutting_down: AtomicBool,
}

/// A byte semaphore: what every upload in flight may hold together (the upload handlers
/// charge it, `crate::http::upload`). Counted in KiB, so that its permits cover terabytes.
#[derive(Debug)]
pub struct UploadBudget {
    permits: Arc<tokio::sync::Semaphore>,
    units: u32,
}

/// A share of an [`UploadBudget`], given back when dropped.
#[derive(Debug)]
pub struct Charge(tokio::sync::OwnedSemaphorePermit);

/// The budget stayed short of the share asked for throughout the wait.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BudgetFull;

const BUDGET_UNIT: usize = 1024;

impl UploadBudget {
    /// A budget of `bytes`.
    pub fn new(bytes: usize) -> UploadBudget {
        let units = (bytes / BUDGET_UNIT).clamp(1, u32::MAX as usize >> 4) as u32;
        UploadBudget {
            permits: Arc::new(tokio::sync::Semaphore::new(units as usize)),
            units,
        }
    }

    /// The budget's size, bytes.
    pub fn bytes(&self) -> usize {
        self.units as usize * BUDGET_UNIT
    }

    /// What is not charged now, bytes.
    pub fn free_bytes(&self) -> usize {
        self.permits.available_permits() * BUDGET_UNIT
    }

    /// `bytes` of the budget (all of it, if `bytes` is more), waiting at most `wait`.
    pub async fn charge(&self, bytes: usize, wait: Duration) -> Result<Charge, BudgetFull> {
        let units = bytes.div_ceil(BUDGET_UNIT).clamp(1, self.units as usize) as u32;
        match tokio::time::timeout(wait, self.permits.clone().acquire_many_owned(units)).await {
            Ok(Ok(permit)) => Ok(Charge(permit)),
            _ => Err(BudgetFull),
        }
    }

    /// Add `bytes` to `charge`, as [`Self::charge`] does, the total kept within the budget.
    pub async fn extend(
        &self,
        charge: &mut Charge,
        bytes: usize,
        wait: Duration,
    ) -> Result<(), BudgetFull> {
        let held = charge.0.num_permits() * BUDGET_UNIT;
        let more = bytes.min(self.bytes().saturating_sub(held));
        if more == 0 {
            return Ok(());
        }
        let extra = self.charge(more, wait).await?;
        charge.0.merge(extra.0);
        Ok(())
    }
}

/// The state handed to handlers.
#[derive(Debug, Clone)]
pub struct AppState(pub Arc<App>);

impl AppState {
    /// The state with access control on ([`AuthConfig::default`]).
    pub fn new(db: Pool, queue: Arc<Queue>, config: ApiConfig) -> Self {
        AppState::with_auth(db, queue, config, AuthConfig::default())
    }

    pub fn with_auth(db: Pool, queue: Arc<Queue>, config: ApiConfig, auth: AuthConfig) -> Self {
        let brake = crate::auth::brake::Brake::new(auth.brake.clone());
        AppState(Arc::new(App {
            db,
            queue,
            metrics: HttpMetrics::default(),
            candidates: Default::default(),
            match_slots: tokio::sync::Semaphore::new(
                std::thread::available_parallelism().map_or(2, |n| n.get()),
            ),
            upload_budget: UploadBudget::new(config.upload_memory_bytes),
            config,
            auth,
            token_cache: Default::default(),
            brake,
            shutting_down: AtomicBool::new(false),
        }))
    }
}

impl Deref for AppState {
    type Target = App;

    fn deref(&self) -> &App {
        &self.0
    }
}
