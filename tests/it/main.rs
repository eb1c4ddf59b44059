//! The one integration-test binary. Tests that read the workplace's `../shared` skip,
//! saying so, when it is absent (see `support::shared_dir`).

mod cli;
mod ingest;
mod fit_coverage;
mod support;
mod validation_isb;
mod validation_leg2d;
mod pipeline;
mod prediction;
mod matching;
