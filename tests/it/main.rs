//! The one integration-test binary. Tests that read the workplace's `../shared` skip,
//! saying so, when it is absent (see `support::shared_dir`).

mod c3d;
mod cli;
mod ingest;
mod fit_coverage;
mod support;
mod validation_isb;
mod validation_leg2d;
mod pipeline;
mod prediction;
mod anchor;
mod matching;
mod api_demo;
mod api_errors;
mod api_helpers;
mod api_horses;
mod api_jobs;
mod api_model;
mod api_predictions;
mod api_riders;
mod api_matching;
mod api_ops;
mod api_trials;
mod service_helpers;
mod service_kill;
mod service_tcp;
mod hostile;
mod backup;
mod crash;
mod web_pages;
mod web_match;
mod web_riders;
mod web_e2e;
mod auth_matrix;
mod layers;
mod records;
