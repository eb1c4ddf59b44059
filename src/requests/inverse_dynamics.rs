//! `/inverse-dynamics` request and response (docs/api.md#model-endpoints): 2D inverse dynamics of one planar
//! chain of segments, listed distal to proximal, from per-frame point trajectories and the
//! ground reaction force on the first segment. Not limited to horses.
//!
//! Owns the JSON shape, its validation (every problem names its field path) and the steps
//! of docs/model.md#kinematics, #inverse-dynamics: filter the points (zero-lag Butterworth, `filter_cutoff_hz`, default
//! 6 Hz, `0` for none), derive the accelerations that are not supplied (central
//! differences of the filtered CoM and of the distal→proximal segment angle), and solve the
//! chain ([`crate::model::invdyn::solve_chain`]). Supplied accelerations are used as they
//! are; the response says, per segment, which were supplied and which derived.
//!
//! The GRF and the CoP are not filtered (they are force-plate signals, not markers). The
//! filtered points give the moment arms as well as the derived accelerations.
//!
//! Frame and units: sagittal plane, `y` craniocaudal (forward), `z` up; m, s, kg, N, N·m.
//! Moments are counter-clockwise positive (`y` to the right, `z` up); a joint's loads are
//! those the segment above exerts on the segment below it (docs/model.md#inverse-dynamics).

use super::problem;
use crate::model::filter::{filter_points, FilterError};
use crate::model::invdyn::{solve_chain, JointLoads, SegmentMotion};
use crate::model::kinematics::{point_acceleration, second_derivative, segment_angle};
use crate::model::Vec2;
use crate::problem::{InvalidInput, Problem};
use serde::{Deserialize, Serialize};

/// The default marker low-pass cutoff (Hz, single-pass design frequency), docs/model.md#kinematics.
pub const DEFAULT_FILTER_CUTOFF_HZ: f64 = 6.0;

/// The most frames a request may hold: as many as a trial's rows ([`crate::ingest::MAX_ROWS`],
/// over 8 minutes at 2 kHz). The work is linear in frames × segments, and the body limit
/// (64 MiB of JSON) bounds their product well before this.
pub const MAX_FRAMES: usize = crate::ingest::MAX_ROWS;

/// The most segments in one chain: a limb has four or five, a planar model of a whole
/// body a dozen or two.
pub const MAX_SEGMENTS: usize = 32;

/// A request's series of one vector, `y` and `z` one value per frame each, the fields
/// named with their unit: the same shape and bounds for every quantity.
macro_rules! yz_series {
    ($(#[$doc:meta])* $name:ident { $y:ident, $z:ident }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            #[schema(min_items = 3, max_items = 1_000_000)]
            pub $y: Vec<f64>,
            #[schema(min_items = 3, max_items = 1_000_000)]
            pub $z: Vec<f64>,
        }
    };
}

yz_series! {
    /// A point trajectory, one value per frame, metres.
    PointSeries { y_m, z_m }
}

yz_series! {
    /// A linear acceleration, one value per frame, m/s².
    AccelerationSeries { y_m_s2, z_m_s2 }
}

yz_series! {
    /// A force, one value per frame, newtons.
    ForceSeries { y_n, z_n }
}

/// One segment of the chain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SegmentInput {
    /// Not blank.
    #[schema(pattern = r"\S")]
    pub name: String,
    /// Name of the joint at this segment's proximal end, used in the response; default: the
    /// segment's `name`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_name: Option<String>,
    /// kg.
    #[schema(exclusive_minimum = 0)]
    pub mass_kg: f64,
    /// Moment of inertia about the CoM, kg·m².
    #[schema(exclusive_minimum = 0)]
    pub inertia_kgm2: f64,
    pub distal: PointSeries,
    pub proximal: PointSeries,
    pub com: PointSeries,
    /// CoM acceleration; derived from `com` when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub com_acc: Option<AccelerationSeries>,
    /// Angular acceleration, rad/s², counter-clockwise positive; derived from the
    /// distal→proximal line when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(min_items = 3, max_items = 1_000_000)]
    pub angular_acc_rad_s2: Option<Vec<f64>>,
}

/// `POST /inverse-dynamics` body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct InverseDynamicsRequest {
    /// The chain, distal to proximal; the GRF acts on the first. At most 32 segments.
    #[schema(min_items = 1, max_items = 32)]
    pub segments: Vec<SegmentInput>,
    /// Ground reaction force on the first segment (zeros in swing).
    pub grf: ForceSeries,
    /// Where the GRF acts; absent: at the first segment's distal point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cop: Option<PointSeries>,
    /// Sample rate, Hz.
    #[schema(exclusive_minimum = 0)]
    pub fs_hz: f64,
    /// Marker low-pass cutoff (Hz); default 6, `0` for no filtering; below half of `fs_hz`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0)]
    pub filter_cutoff_hz: Option<f64>,
}

/// Loads at one joint (a segment's proximal end), per frame: the force on the segment
/// below (N) and the net moment on it (N·m, counter-clockwise positive).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct JointOutput {
    pub name: String,
    /// The segment below the joint.
    pub segment: String,
    pub force_y_n: Vec<f64>,
    pub force_z_n: Vec<f64>,
    /// `|P_i|`.
    pub force_n: Vec<f64>,
    pub moment_nm: Vec<f64>,
}

/// Where a segment's accelerations came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
#[schema(as = AccelerationSource)]
pub enum Source {
    Supplied,
    Derived,
}

/// Per segment: whether its accelerations were supplied or derived.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct AccelerationSources {
    pub segment: String,
    pub com_acc: Source,
    pub angular_acc: Source,
}

/// `POST /inverse-dynamics` result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct InverseDynamicsResponse {
    /// One per segment, the joint at its proximal end, in the request's order.
    pub joints: Vec<JointOutput>,
    pub accelerations: Vec<AccelerationSources>,
    /// The cutoff applied to the points (Hz, single-pass design frequency; 0: none).
    pub filter_cutoff_hz: f64,
    /// What was assumed, in words.
    pub notes: Vec<String>,
}

/// Run the request: validate, filter, differentiate, solve. Every problem found is
/// reported at once, each naming its field path (e.g. `segments[2].proximal.z_m`).
pub fn inverse_dynamics(
    req: &InverseDynamicsRequest,
) -> Result<InverseDynamicsResponse, InvalidInput> {
    let cutoff_hz = validate(req)?;
    let mut chain = Vec::with_capacity(req.segments.len());
    let mut sources = Vec::with_capacity(req.segments.len());
    for (i, s) in req.segments.iter().enumerate() {
        chain.push(segment_motion(i, s, req.fs_hz, cutoff_hz)?);
        sources.push(acceleration_sources(s));
    }
    let grf: Vec<Vec2> = req
        .grf
        .y_n
        .iter()
        .zip(&req.grf.z_n)
        .map(|(&y, &z)| Vec2::new(y, z))
        .collect();
    let grf_point = match &req.cop {
        Some(cop) => points(cop),
        None => chain[0].distal.clone(),
    };
    let notes = notes(req.cop.is_some(), cutoff_hz, &sources);
    let joints = joint_outputs(solve_chain(&chain, &grf, &grf_point), &req.segments);
    Ok(InverseDynamicsResponse {
        joints,
        accelerations: sources,
        filter_cutoff_hz: cutoff_hz,
        notes,
    })
}

/// Segment `i`'s filtered points and its accelerations, supplied or derived from them.
fn segment_motion(
    i: usize,
    s: &SegmentInput,
    fs: f64,
    cutoff_hz: f64,
) -> Result<SegmentMotion, InvalidInput> {
    let filter = |points: Vec<Vec2>, field: String| -> Result<Vec<Vec2>, InvalidInput> {
        filter_points(&points, fs, cutoff_hz).map_err(|e| filter_problem(e, field))
    };
    let distal = filter(points(&s.distal), format!("segments[{i}].distal"))?;
    let proximal = filter(points(&s.proximal), format!("segments[{i}].proximal"))?;
    let com = filter(points(&s.com), format!("segments[{i}].com"))?;
    let com_acc = match &s.com_acc {
        Some(a) => a
            .y_m_s2
            .iter()
            .zip(&a.z_m_s2)
            .map(|(&y, &z)| Vec2::new(y, z))
            .collect(),
        None => point_acceleration(&com, fs),
    };
    let angular_acc = match &s.angular_acc_rad_s2 {
        Some(a) => a.clone(),
        None => second_derivative(&segment_angle(&distal, &proximal), fs),
    };
    Ok(SegmentMotion {
        name: s.joint_name.clone().unwrap_or_else(|| s.name.clone()),
        mass_kg: s.mass_kg,
        inertia_kgm2: s.inertia_kgm2,
        distal,
        proximal,
        com,
        com_acc,
        angular_acc,
    })
}

/// Whether the segment's accelerations were supplied or are derived.
fn acceleration_sources(s: &SegmentInput) -> AccelerationSources {
    AccelerationSources {
        segment: s.name.clone(),
        com_acc: if s.com_acc.is_some() {
            Source::Supplied
        } else {
            Source::Derived
        },
        angular_acc: if s.angular_acc_rad_s2.is_some() {
            Source::Supplied
        } else {
            Source::Derived
        },
    }
}

/// What was assumed, in words: where the GRF acts, the filter, the accelerations' sources.
fn notes(cop_given: bool, cutoff_hz: f64, sources: &[AccelerationSources]) -> Vec<String> {
    let mut notes = Vec::new();
    if !cop_given {
        notes.push(
            "no cop given: the GRF acts at the first segment's (filtered) distal point".to_string(),
        );
    }
    if cutoff_hz > 0.0 {
        notes.push(format!(
            "points low-pass filtered: 2nd-order Butterworth forward and backward, {cutoff_hz} Hz single-pass cutoff; GRF and CoP unfiltered"
        ));
    } else {
        notes.push("points not filtered (filter_cutoff_hz = 0)".to_string());
    }
    if sources
        .iter()
        .any(|s| s.com_acc == Source::Supplied || s.angular_acc == Source::Supplied)
    {
        notes.push("supplied accelerations used as given (see accelerations)".to_string());
    }
    if sources
        .iter()
        .any(|s| s.com_acc == Source::Derived || s.angular_acc == Source::Derived)
    {
        notes.push(
            "accelerations not supplied were derived by central differences of the filtered points"
                .to_string(),
        );
    }
    notes
}

/// The solved joint loads in the response's shape, each named with its segment.
fn joint_outputs(loads: Vec<JointLoads>, segments: &[SegmentInput]) -> Vec<JointOutput> {
    loads
        .into_iter()
        .zip(segments)
        .map(|(loads, s)| JointOutput {
            name: loads.name,
            segment: s.name.clone(),
            force_y_n: loads.force.iter().map(|f| f.x).collect(),
            force_z_n: loads.force.iter().map(|f| f.y).collect(),
            force_n: loads.force.iter().map(|f| f.norm()).collect(),
            moment_nm: loads.moment_nm,
        })
        .collect()
}

fn points(p: &PointSeries) -> Vec<Vec2> {
    p.y_m
        .iter()
        .zip(&p.z_m)
        .map(|(&y, &z)| Vec2::new(y, z))
        .collect()
}

fn filter_problem(e: FilterError, field: String) -> InvalidInput {
    InvalidInput::field(field, e.to_string())
}

/// Checks one per-frame array: length `n` (like `reference`) and finite values.
fn check_series(
    problems: &mut Vec<Problem>,
    field: &str,
    values: &[f64],
    n: usize,
    reference: &str,
) {
    if values.len() != n {
        problems.push(problem(
            field,
            format!("has {} frames, expected {n} like {reference}", values.len()),
        ));
    }
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        problems.push(problem(
            format!("{field}[{k}]"),
            format!(
                "is {}, not a finite number; fill marker gaps before inverse dynamics",
                values[k]
            ),
        ));
    }
}

fn check_positive(problems: &mut Vec<Problem>, field: &str, v: f64, unit: &str) {
    if !(v.is_finite() && v > 0.0) {
        problems.push(problem(
            field,
            format!("must be a finite number above 0 {unit}, got {v}"),
        ));
    }
}

/// All problems at once; on success the filter cutoff to apply.
fn validate(req: &InverseDynamicsRequest) -> Result<f64, InvalidInput> {
    let mut problems = Vec::new();
    let cutoff_hz = check_rates(req, &mut problems);
    let reference = "grf.z_n";
    let n = req.grf.z_n.len();
    check_frames(reference, n, &mut problems);
    if req.segments.len() > MAX_SEGMENTS {
        problems.push(problem(
            "segments",
            format!(
                "has {} segments; a chain may have at most {MAX_SEGMENTS}",
                req.segments.len()
            ),
        ));
        return Err(InvalidInput { problems });
    }
    check_grf_and_cop(req, n, reference, &mut problems);
    if req.segments.is_empty() {
        problems.push(problem(
            "segments",
            "is empty; give at least one segment, distal first",
        ));
    }
    for (i, s) in req.segments.iter().enumerate() {
        check_segment(i, s, n, reference, &mut problems);
    }
    if problems.is_empty() {
        Ok(cutoff_hz)
    } else {
        Err(InvalidInput { problems })
    }
}

/// Checks `fs_hz` and the filter cutoff (finite, ≥ 0, below Nyquist); returns the cutoff to apply.
fn check_rates(req: &InverseDynamicsRequest, problems: &mut Vec<Problem>) -> f64 {
    check_positive(problems, "fs_hz", req.fs_hz, "Hz");
    let cutoff_hz = req.filter_cutoff_hz.unwrap_or(DEFAULT_FILTER_CUTOFF_HZ);
    if !(cutoff_hz.is_finite() && cutoff_hz >= 0.0) {
        problems.push(problem(
            "filter_cutoff_hz",
            format!("must be finite and ≥ 0 Hz (0: no filtering), got {cutoff_hz}"),
        ));
    } else if req.fs_hz.is_finite() && req.fs_hz > 0.0 && cutoff_hz >= req.fs_hz / 2.0 {
        problems.push(problem(
            "filter_cutoff_hz",
            format!(
                "{cutoff_hz} Hz must be below the Nyquist frequency {} Hz (half of fs_hz)",
                req.fs_hz / 2.0
            ),
        ));
    }
    cutoff_hz
}

/// Checks the frame count `n` of `reference`: enough to differentiate, not more than a trial's rows.
fn check_frames(reference: &str, n: usize, problems: &mut Vec<Problem>) {
    if n < 3 {
        problems.push(problem(
            reference,
            format!("has {n} frames; at least 3 are needed to differentiate"),
        ));
    }
    if n > MAX_FRAMES {
        problems.push(problem(
            reference,
            format!("has {n} frames; at most {MAX_FRAMES} (a trial's rows) are taken: split the recording"),
        ));
    }
}

/// Checks the GRF's and, when given, the CoP's per-frame arrays.
fn check_grf_and_cop(
    req: &InverseDynamicsRequest,
    n: usize,
    reference: &str,
    problems: &mut Vec<Problem>,
) {
    check_series(problems, reference, &req.grf.z_n, n, reference);
    check_series(problems, "grf.y_n", &req.grf.y_n, n, reference);
    if let Some(cop) = &req.cop {
        check_series(problems, "cop.y_m", &cop.y_m, n, reference);
        check_series(problems, "cop.z_m", &cop.z_m, n, reference);
    }
}

/// Checks segment `i`: its name, mass, inertia, points and supplied accelerations.
fn check_segment(
    i: usize,
    s: &SegmentInput,
    n: usize,
    reference: &str,
    problems: &mut Vec<Problem>,
) {
    let at = |f: &str| format!("segments[{i}].{f}");
    if s.name.trim().is_empty() {
        problems.push(problem(at("name"), "is empty; name every segment"));
    }
    check_positive(problems, &at("mass_kg"), s.mass_kg, "kg");
    check_positive(problems, &at("inertia_kgm2"), s.inertia_kgm2, "kg·m²");
    for (key, p) in [
        ("distal", &s.distal),
        ("proximal", &s.proximal),
        ("com", &s.com),
    ] {
        check_series(problems, &at(&format!("{key}.y_m")), &p.y_m, n, reference);
        check_series(problems, &at(&format!("{key}.z_m")), &p.z_m, n, reference);
    }
    if let Some(a) = &s.com_acc {
        check_series(problems, &at("com_acc.y_m_s2"), &a.y_m_s2, n, reference);
        check_series(problems, &at("com_acc.z_m_s2"), &a.z_m_s2, n, reference);
    }
    if let Some(a) = &s.angular_acc_rad_s2 {
        check_series(problems, &at("angular_acc_rad_s2"), a, n, reference);
    }
}

#[cfg(test)]
mod tests;
