//! horseback: which horse suits which rider.
//!
//! The modules, lowest layer first. Each uses only modules listed before it, so there is no
//! import cycle (`tests/it/layers.rs` checks this from the source). docs/ARCHITECTURE.md
//! draws the layers and follows one trial from upload to match;
//! docs/model.md, docs/trial-format.md and docs/api.md describe the model, the upload
//! formats and the HTTP contract.
//!
//! - [`problem`]: the one "your input is wrong" type (field, column, line, message).
//! - [`domain`]: the record ids ([`domain::HorseId`], …) and states ([`domain::Status`],
//!   [`domain::JobKind`], [`domain::Role`]) every layer passes around, as types.
//! - [`model`]: pure biomechanics: segment scaling, filtering and kinematics, 2D inverse
//!   dynamics, gait events, the spring-damper back model with its weight anchor, fitting,
//!   statistics, profile metrics, predictions, herd bands and matching. It knows nothing of
//!   files, HTTP or SQL.
//! - [`ingest`]: trial parsing and validation (CSV, JSON, C3D) into [`ingest::Trial`], in SI
//!   units, through one [`ingest::parse`]. Every rejection names the column and line.
//! - [`synth`]: realistic synthetic walk trials and phone recordings with known ground
//!   truth, written as the files [`ingest`] reads.
//! - [`pipeline`]: one trial through the whole model: the upload's precheck and the full run.
//! - [`demo`]: the demo set loaded into an empty database (the thesis's seven horses).
//! - [`plot`]: the SVG plots of profiles and trials, for the API's `plot.svg` answers and the
//!   pages alike.
//! - [`db`]: every SQL statement: horses, trials, results, jobs, predictions, tokens, riders,
//!   backup.
//! - [`requests`]: the stateless operations (simulate, fit, inverse dynamics, matching) and
//!   the riders' records as JSON types with their validation.
//! - [`jobs`]: the persistent worker pool that processes trials and recomputes predictions.
//! - [`auth`]: roles, the rule table, tokens and web sessions (no HTTP).
//! - [`telemetry`]: request counters and latency histograms, the Prometheus text.
//! - [`app`]: the application state every request sees ([`app::AppState`]).
//! - [`service`]: the use cases the front ends share, and their only way to the database:
//!   trial intake, horses, trials, jobs, predictions, riders, tokens, matching, comparison.
//! - [`http`]: what the front ends share: problem+json errors, extractors, the upload reader,
//!   our layers and the authentication layer.
//! - [`api`]: the `/api/v1` handlers and their wire types.
//! - [`web`]: the server-rendered pages for centre staff, sign-in included.
//! - [`router`]: the whole service composed: routes, the OpenAPI document, the layers.
//! - [`server`]: `horseback serve`: start-up, migrations, workers, the demo load and a
//!   graceful shutdown.
//! - [`cli`]: the command line: JSON in, JSON out, exit status 2 on bad input.
#![forbid(unsafe_code)]
// `!(x > 0.0)` is how the model refuses NaN together with the values out of range, in one
// comparison; `partial_cmp` would say the same thing at three times the length.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod api;
pub mod app;
pub mod auth;
pub mod cli;
pub mod db;
pub mod demo;
pub mod domain;
pub mod http;
pub mod ingest;
pub mod jobs;
pub mod model;
pub mod pipeline;
pub mod plot;
pub mod problem;
pub mod requests;
pub mod router;
pub mod server;
pub mod service;
pub mod synth;
pub mod telemetry;
pub mod web;
