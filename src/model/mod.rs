//! Pure biomechanics: no I/O, no HTTP, no SQL.
//!
//! Frame and units everywhere in this module (docs/model.md#frame-and-units): sagittal plane, lab frame,
//! `y` craniocaudal (positive in the direction of travel), `z` vertical (positive up);
//! SI units (m, s, kg, N, N·m). A [`Vec2`] holds `(y, z)` as its `x` and `y` fields.

/// A fieldless enum the model writes on the wire: copied, compared, ordered and hashed
/// like a small number, (de)serialised, and given an OpenAPI schema. Attributes written
/// inside, before `enum` (docs, `serde` renames, further derives), stay on the enum.
macro_rules! wire_enum {
    ($(#[$attr:meta])* $vis:vis enum $name:ident { $($body:tt)* }) => {
        #[derive(
            Debug,
            Clone,
            Copy,
            PartialEq,
            Eq,
            PartialOrd,
            Ord,
            Hash,
            serde::Serialize,
            serde::Deserialize,
            utoipa::ToSchema,
        )]
        $(#[$attr])*
        $vis enum $name { $($body)* }
    };
}

pub mod back;
pub mod bands;
pub mod cancel;
pub mod filter;
pub mod fit;
pub mod gait;
pub mod history;
pub mod imu;
pub mod invdyn;
pub mod kinematics;
pub mod matching;
pub mod metrics;
pub mod prediction;
pub mod reference;
pub mod segments;
pub mod stats;

wire_enum! {
    /// The side the markers and the platform saw.
    #[derive(Default)]
    #[serde(rename_all = "lowercase")]
    pub enum Side {
        #[default]
        Left,
        Right,
    }
}

impl Side {
    /// Both sides, in order.
    pub const ALL: [Side; 2] = [Side::Left, Side::Right];

    /// The name as stored and sent: `left`, `right`.
    pub fn as_str(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

impl std::fmt::Display for Side {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A name back to its side (exactly `left` or `right`); any other is an error naming it.
impl std::str::FromStr for Side {
    type Err = crate::domain::UnknownName;

    fn from_str(s: &str) -> Result<Side, crate::domain::UnknownName> {
        Side::ALL
            .into_iter()
            .find(|v| v.as_str() == s)
            .ok_or_else(|| crate::domain::UnknownName {
                name: s.to_string(),
                what: "side",
                choices: "left or right",
            })
    }
}

/// A point or vector in the sagittal plane: `.x` is `y` (craniocaudal, m or N), `.y` is
/// `z` (vertical). nalgebra's field names are kept; read `v.x` as "y" and `v.y` as "z".
pub type Vec2 = nalgebra::Vector2<f64>;

/// Gravity for inverse dynamics, the dynamic load factor and a rider's weight
/// (docs/model.md#frame-and-units: g = 9.81 m/s²).
pub const G_M_S2: f64 = 9.81;

/// Standard gravity (9.80665 m/s²), the value the weight anchor uses (docs/model.md#weight-anchor):
/// the anchored back force averages `m_load · STANDARD_GRAVITY_M_S2` over a stride.
///
/// It differs from [`G_M_S2`] by 0.034 %: a 12 kg load weighs 117.68 N by the anchor and
/// 117.72 N by the dynamic load factor's `load_kg · G_M_S2`. So an anchored profile has
/// `DLF ≥ 1` whenever its peak exceeds its mean by more than 0.040 N per 12 kg of load
/// (every walking horse's does, by newtons; the invariant tests check it), and its DLF
/// would be 0.99966 only for a perfectly flat profile. README "Model assumptions".
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

/// The model version stored with every result so that a later version can reprocess.
///
/// Version 2 made the weight anchor (docs/model.md#weight-anchor) the default and fits the
/// gain-corrected measured series (docs/model.md#sensor-gain); results stored by an earlier version are
/// reprocessed at start ([`crate::jobs::recompute_if_stale`]). Version 3 puts a phone
/// profile's phase 0 at the trough of its smooth shape and takes a phone's vertical from its
/// gyroscope's filter when it has one (docs/model.md#field-measurement). Bump the leading
/// number whenever stored numbers would change.
pub const MODEL_VERSION: &str = concat!("horseback-model/4+", env!("CARGO_PKG_VERSION"));

/// The 2D cross product `r × F = r_y F_z − r_z F_y` (counter-clockwise positive with `y`
/// to the right and `z` up), docs/model.md#inverse-dynamics.
#[inline]
pub fn cross2(r: Vec2, f: Vec2) -> f64 {
    r.x * f.y - r.y * f.x
}
