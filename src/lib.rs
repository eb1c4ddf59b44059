//! horseback: which horse suits which rider.
//!
//! Layers, lowest first (see `../shared/STYLE.md` in the workplace, and README.md):
//!
//! - [`model`]: pure biomechanics. Segment scaling, filtering and kinematics, 2D inverse
//!   dynamics, gait events and stride assembly, the spring-damper back model, fitting,
//!   statistics and profile metrics. Knows nothing of files, HTTP or SQL.
//! - [`ingest`]: trial parsing and validation (CSV, JSON) into [`ingest::Trial`]. Every
//!   rejection names the column and line.
//! - [`pipeline`]: one trial through the whole model (`horseback process`).
//! - [`synth`]: realistic synthetic walk trials with known ground truth.
//! - [`requests`]: the stateless operations (simulate, fit, inverse dynamics) as JSON types.
//! - [`problem`]: the one "your input is wrong" type.
//! - [`cli`]: the command-line front: JSON in, JSON out, exit status 2 on bad input.
#![forbid(unsafe_code)]

pub mod api;
pub mod auth;
pub mod cli;
pub mod db;
pub mod demo;
pub mod ingest;
pub mod jobs;
pub mod model;
pub mod pipeline;
pub mod problem;
pub mod requests;
pub mod server;
pub mod synth;
pub mod web;
