//! 2D recursive Newton-Euler inverse dynamics for any planar open chain, distal to
//! proximal (MODEL.md §3).
//!
//! OWNER: helper "invdyn".

use super::Vec2;

/// One segment's motion over all frames, everything in the lab frame, SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentMotion {
    pub name: String,
    pub mass_kg: f64,
    /// Moment of inertia about the CoM, kg·m².
    pub inertia_kgm2: f64,
    pub distal: Vec<Vec2>,
    pub proximal: Vec<Vec2>,
    pub com: Vec<Vec2>,
    /// CoM linear acceleration, m/s².
    pub com_acc: Vec<Vec2>,
    /// Angular acceleration, rad/s², counter-clockwise positive.
    pub angular_acc: Vec<f64>,
}

/// Loads at the proximal joint of one segment: the force on the segment below it, `P_i`
/// (N), and the net moment `M_p,i` (N·m), per frame.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLoads {
    pub name: String,
    pub force: Vec<Vec2>,
    pub moment_nm: Vec<f64>,
}

/// Solve the chain (segments distal to proximal) with `grf` acting on the first segment at
/// `grf_point` (per frame). Returns one [`JointLoads`] per segment, in the chain's order.
pub fn solve_chain(_chain: &[SegmentMotion], _grf: &[Vec2], _grf_point: &[Vec2]) -> Vec<JointLoads> {
    todo!("invdyn helper")
}
