//! The one integration-test binary. Tests that read the workplace's `../shared` skip,
//! saying so, when it is absent (see `support::shared_dir`).

mod anchor;
mod api;
mod api_helpers;
mod auth;
mod backends;
mod backup;
mod c3d;
mod cli;
mod crash;
mod fit_coverage;
mod hostile;
mod ingest;
mod layers;
mod log_injection;
mod matching;
mod multinode;
mod phone_formats;
mod phone_real;
mod pipeline;
mod prediction;
mod records;
mod schema_constraints;
mod security_headers;
mod service_helpers;
mod service_kill;
mod service_tcp;
mod support;
mod validation_isb;
mod validation_leg2d;
mod web;
mod web_e2e;
