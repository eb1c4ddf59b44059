//! SVG plots rendered on the server (so they also work in a report or an email).
//! OWNER: helper "plots-demo". Contract below; keep the signatures.

use crate::pipeline::TrialResult;

/// Which of a trial's plots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrialPlot {
    /// Back force: model against measured (with r and RMSE when fitted), N vs % stride.
    Back,
    /// Joint reaction forces: fore top (the thesis's shoulder) and hip, N vs % stride.
    Jrf,
    /// Ground reaction forces: fore and hind, vertical and craniocaudal, N vs % stride.
    Grf,
}

/// A complete standalone SVG document for one trial's plot.
pub fn trial_plot_svg(_result: &TrialResult, _kind: TrialPlot, _title: &str) -> String {
    todo!("plots-demo helper")
}

/// A back-force profile over one stride (101 points, 0..100 %), with an optional
/// uncertainty band (lower, upper), as a standalone SVG document.
pub fn profile_plot_svg(_phase_pct: &[f64], _force_n: &[f64], _band: Option<(&[f64], &[f64])>, _title: &str) -> String {
    todo!("plots-demo helper")
}
