//! Kinematics from marker trajectories: derivatives, segment angles, CoM accelerations
//! (MODEL.md §2).
//!
//! OWNER: helper "invdyn".

use super::Vec2;

/// Second derivative by central differences (one-sided second-order at the ends), 1/s².
pub fn second_derivative(_x: &[f64], _fs_hz: f64) -> Vec<f64> {
    todo!("invdyn helper")
}

/// Unwrapped angle (rad, counter-clockwise from +y) of the vector from `from` to `to`.
pub fn segment_angle(_from: &[Vec2], _to: &[Vec2]) -> Vec<f64> {
    todo!("invdyn helper")
}
