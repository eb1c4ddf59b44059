//! Pure biomechanics: no I/O, no HTTP, no SQL.
//!
//! Frame and units everywhere in this module (MODEL.md): sagittal plane, lab frame,
//! `y` craniocaudal (positive in the direction of travel), `z` vertical (positive up);
//! SI units (m, s, kg, N, N·m). A [`Vec2`] holds `(y, z)` as its `x` and `y` fields.

pub mod back;
pub mod filter;
pub mod fit;
pub mod gait;
pub mod invdyn;
pub mod kinematics;
pub mod matching;
pub mod metrics;
pub mod prediction;
pub mod reference;
pub mod segments;
pub mod stats;

/// The side the markers and the platform saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    #[default]
    Left,
    Right,
}

/// A point or vector in the sagittal plane: `.x` is `y` (craniocaudal, m or N), `.y` is
/// `z` (vertical). nalgebra's field names are kept; read `v.x` as "y" and `v.y` as "z".
pub type Vec2 = nalgebra::Vector2<f64>;

/// Standard gravity used throughout (MODEL.md: g = 9.81 m/s²).
pub const G_M_S2: f64 = 9.81;

/// The model version stored with every result so that a later version can reprocess.
pub const MODEL_VERSION: &str = concat!("horseback-model/", env!("CARGO_PKG_VERSION"));

/// The 2D cross product `r × F = r_y F_z − r_z F_y` (counter-clockwise positive with `y`
/// to the right and `z` up), MODEL.md §3.
#[inline]
pub fn cross2(r: Vec2, f: Vec2) -> f64 {
    r.x * f.y - r.y * f.x
}
