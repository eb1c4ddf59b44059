//! The segment model: inertial properties of the limb segments by scaling (docs/model.md#segments).
//!
//! A [`SegmentTable`] lists each chain's segments distal to proximal. The default table
//! (the thesis's appendix, reference values from Buchner et al. 1997) is data in
//! `data/segments_default.json`; a user may replace it with their own table in the same
//! columns. Scaling turns a table row, a body mass and a measured length into a
//! [`ScaledSegment`].
//!
//! CoM interpretation (docs/model.md#segments): `c` is the position along the
//! segment axis in % of the segment length measured from the proximal point toward the
//! distal point; `a` is the perpendicular offset in % of the length, positive cranially
//! (toward +y when the segment hangs vertically); `b` is mediolateral and unused in 2D.

use serde::{Deserialize, Serialize};

use super::Vec2;

wire_enum! {
    /// Which limb chain a segment belongs to.
    #[serde(rename_all = "lowercase")]
    pub enum Chain {
        Fore,
        Hind,
    }
}

impl Chain {
    pub fn as_str(self) -> &'static str {
        match self {
            Chain::Fore => "fore",
            Chain::Hind => "hind",
        }
    }
}

/// One row of a segment table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentDef {
    pub chain: Chain,
    pub name: String,
    /// Segment mass in % of body mass.
    pub mass_pct: f64,
    /// Reference segment mass (kg), length (m) and moment of inertia about the CoM (kg·m²).
    pub ref_mass_kg: f64,
    pub ref_length_m: f64,
    pub ref_inertia_kgm2: f64,
    /// CoM ratios in % of segment length: `a` perpendicular (cranial +), `b` mediolateral
    /// (unused), `c` along the axis from the proximal point.
    pub com_a_pct: f64,
    pub com_b_pct: f64,
    pub com_c_pct: f64,
    /// Landmark names of the segment's distal and proximal points.
    pub distal: String,
    pub proximal: String,
}

impl SegmentDef {
    /// The joint at the proximal end, named by its landmark without the chain prefix
    /// (`fore_scapula` → `scapula`, `hind_hip` → `hip`), docs/model.md#inverse-dynamics.
    pub fn joint_name(&self) -> &str {
        let prefix = format!("{}_", self.chain.as_str());
        self.proximal
            .strip_prefix(prefix.as_str())
            .unwrap_or(&self.proximal)
    }
}

/// A segment table: both chains, each distal to proximal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentTable {
    /// Where the numbers come from (free text).
    #[serde(default)]
    pub source: Option<String>,
    pub segments: Vec<SegmentDef>,
}

/// What is wrong with a user's segment table.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SegmentTableError {
    #[error("segment table is not valid JSON in the documented columns: {0}")]
    Json(String),
    #[error("segment table: segments[{index}] ({chain} {name}): {message}")]
    Row {
        index: usize,
        chain: &'static str,
        name: String,
        message: String,
    },
    #[error("segment table: the {0} chain has no segments; list each chain distal to proximal")]
    EmptyChain(&'static str),
    #[error("segment table: the {chain} chain is not connected: segments[{index}] starts at `{distal}` but the segment below it ends at `{expected}`; each segment's distal point must be the proximal point of the one listed before it")]
    Disconnected {
        chain: &'static str,
        index: usize,
        distal: String,
        expected: String,
    },
}

const DEFAULT_TABLE_JSON: &str = include_str!("../../data/segments_default.json");

impl SegmentTable {
    /// The thesis's table (docs/model.md#segments).
    pub fn default_horse() -> Self {
        Self::from_json(DEFAULT_TABLE_JSON).expect("the bundled default segment table is valid")
    }

    /// A user's table in the same columns as `data/segments_default.json`, validated.
    pub fn from_json(json: &str) -> Result<Self, SegmentTableError> {
        let table: SegmentTable =
            serde_json::from_str(json).map_err(|e| SegmentTableError::Json(e.to_string()))?;
        table.validate()?;
        Ok(table)
    }

    /// Positive finite masses, lengths and inertias; CoM ratios finite; both chains present
    /// and each connected distal to proximal.
    pub fn validate(&self) -> Result<(), SegmentTableError> {
        for (index, s) in self.segments.iter().enumerate() {
            let row_err = |message: String| SegmentTableError::Row {
                index,
                chain: s.chain.as_str(),
                name: s.name.clone(),
                message,
            };
            for (field, v) in [
                ("mass_pct", s.mass_pct),
                ("ref_mass_kg", s.ref_mass_kg),
                ("ref_length_m", s.ref_length_m),
                ("ref_inertia_kgm2", s.ref_inertia_kgm2),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(row_err(format!(
                        "{field} must be a positive number, got {v}"
                    )));
                }
            }
            if s.mass_pct >= 100.0 {
                return Err(row_err(format!(
                    "mass_pct is a percentage of body mass and must be below 100, got {}",
                    s.mass_pct
                )));
            }
            for (field, v) in [
                ("com_a_pct", s.com_a_pct),
                ("com_b_pct", s.com_b_pct),
                ("com_c_pct", s.com_c_pct),
            ] {
                if !v.is_finite() {
                    return Err(row_err(format!("{field} must be a finite number")));
                }
            }
            if s.distal == s.proximal || s.distal.is_empty() || s.proximal.is_empty() {
                return Err(row_err(
                    "distal and proximal must be two different landmark names".into(),
                ));
            }
        }
        for chain in [Chain::Fore, Chain::Hind] {
            let rows: Vec<(usize, &SegmentDef)> = self
                .segments
                .iter()
                .enumerate()
                .filter(|(_, s)| s.chain == chain)
                .collect();
            if rows.is_empty() {
                return Err(SegmentTableError::EmptyChain(chain.as_str()));
            }
            for pair in rows.windows(2) {
                let (_, below) = pair[0];
                let (index, above) = pair[1];
                if above.distal != below.proximal {
                    return Err(SegmentTableError::Disconnected {
                        chain: chain.as_str(),
                        index,
                        distal: above.distal.clone(),
                        expected: below.proximal.clone(),
                    });
                }
            }
        }
        Ok(())
    }

    /// One chain's rows, distal to proximal.
    pub fn chain(&self, chain: Chain) -> impl Iterator<Item = &SegmentDef> {
        self.segments.iter().filter(move |s| s.chain == chain)
    }

    /// Every landmark a chain needs, distal to proximal.
    pub fn landmarks(&self, chain: Chain) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        for s in self.chain(chain) {
            for p in [s.distal.as_str(), s.proximal.as_str()] {
                if !out.contains(&p) {
                    out.push(p);
                }
            }
        }
        out
    }
}

/// A segment scaled to one horse.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScaledSegment {
    pub chain: Chain,
    pub name: String,
    pub joint: String,
    pub mass_kg: f64,
    pub length_m: f64,
    pub inertia_kgm2: f64,
    /// CoM along the axis from the proximal point, fraction of the length (`c / 100`).
    pub com_along: f64,
    /// CoM perpendicular offset, fraction of the length, cranial positive (`a / 100`).
    pub com_perp: f64,
}

/// Scale a table row to a horse of `body_mass_kg` whose segment measures `length_m`:
/// `m = mass% / 100 · M`, `I = I_ref · (m / m_ref) · (L / L_ref)²` (docs/model.md#segments; the
/// thesis's MATLAB divided by `L_ref` once, a units error that this corrects).
pub fn scale(def: &SegmentDef, body_mass_kg: f64, length_m: f64) -> ScaledSegment {
    let mass_kg = def.mass_pct / 100.0 * body_mass_kg;
    let inertia_kgm2 =
        def.ref_inertia_kgm2 * (mass_kg / def.ref_mass_kg) * (length_m / def.ref_length_m).powi(2);
    ScaledSegment {
        chain: def.chain,
        name: def.name.clone(),
        joint: def.joint_name().to_string(),
        mass_kg,
        length_m,
        inertia_kgm2,
        com_along: def.com_c_pct / 100.0,
        com_perp: def.com_a_pct / 100.0,
    }
}

/// Root mean square of the distance between two point series (m): the segment length over
/// the analysed stride (thesis 5.1, Bobbert et al. 2007). `None` for empty input.
pub fn rms_length(distal: &[Vec2], proximal: &[Vec2]) -> Option<f64> {
    let n = distal.len().min(proximal.len());
    if n == 0 {
        return None;
    }
    let sum: f64 = distal
        .iter()
        .zip(proximal)
        .map(|(d, p)| (d - p).norm_squared())
        .sum();
    Some((sum / n as f64).sqrt())
}

/// The CoM of a segment from its distal and proximal points:
/// `com = p + along·(d − p) + perp·R₉₀(d − p)`, with `R₉₀(u) = (−u_z, u_y)` the
/// counter-clockwise quarter turn, so that for a segment hanging vertically (`d − p`
/// pointing down) a positive `perp` points toward +y (cranially). Using the instantaneous
/// vector `d − p` keeps the CoM fixed in the segment when the marker distance wobbles.
pub fn com_position(along: f64, perp: f64, distal: Vec2, proximal: Vec2) -> Vec2 {
    let u = distal - proximal;
    proximal + along * u + perp * Vec2::new(-u.y, u.x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn the_default_table_has_the_thesis_rows_in_order() {
        let t = SegmentTable::default_horse();
        let fore: Vec<&str> = t.chain(Chain::Fore).map(|s| s.name.as_str()).collect();
        let hind: Vec<&str> = t.chain(Chain::Hind).map(|s| s.name.as_str()).collect();
        assert_eq!(fore, ["pastern", "metacarpus", "forearm", "arm", "scapula"]);
        assert_eq!(hind, ["pastern", "metatarsus", "crus", "thigh"]);
        let joints: Vec<&str> = t.chain(Chain::Fore).map(|s| s.joint_name()).collect();
        assert_eq!(
            joints,
            ["fetlock", "carpus", "elbow", "shoulder", "scapula"]
        );
        let joints: Vec<&str> = t.chain(Chain::Hind).map(|s| s.joint_name()).collect();
        assert_eq!(joints, ["fetlock", "tarsus", "stifle", "hip"]);
    }

    #[test]
    fn reference_masses_are_close_to_the_percentages_of_the_538_kg_reference_horse() {
        // docs/model.md#segments: the reference values are Buchner's 538 kg horse.
        for s in SegmentTable::default_horse().segments {
            let m = s.mass_pct / 100.0 * 538.0;
            assert!(
                (m - s.ref_mass_kg).abs() / s.ref_mass_kg < 0.03,
                "{} {}: {m} vs {}",
                s.chain.as_str(),
                s.name,
                s.ref_mass_kg
            );
        }
    }

    #[test]
    fn inertia_scales_with_mass_and_length_squared() {
        let t = SegmentTable::default_horse();
        let forearm = t.chain(Chain::Fore).nth(2).unwrap();
        // At the reference mass and length the reference inertia comes back.
        let m_ref_body = forearm.ref_mass_kg / (forearm.mass_pct / 100.0);
        let s = scale(forearm, m_ref_body, forearm.ref_length_m);
        assert_relative_eq!(s.mass_kg, 6.7, epsilon = 1e-12);
        assert_relative_eq!(s.inertia_kgm2, 0.1220, epsilon = 1e-12);
        // Doubling the length quadruples the inertia; doubling the mass doubles it.
        let s2 = scale(forearm, m_ref_body, 2.0 * forearm.ref_length_m);
        assert_relative_eq!(s2.inertia_kgm2, 4.0 * 0.1220, epsilon = 1e-12);
        let s3 = scale(forearm, 2.0 * m_ref_body, forearm.ref_length_m);
        assert_relative_eq!(s3.inertia_kgm2, 2.0 * 0.1220, epsilon = 1e-12);
        // 500 kg horse, forearm 0.40 m: m = 6.2 kg, I = 0.122 · 6.2/6.7 · (0.40/0.434)².
        let s4 = scale(forearm, 500.0, 0.40);
        assert_relative_eq!(s4.mass_kg, 6.2, epsilon = 1e-12);
        assert_relative_eq!(
            s4.inertia_kgm2,
            0.122 * 6.2 / 6.7 * (0.40f64 / 0.434).powi(2),
            epsilon = 1e-12
        );
    }

    #[test]
    fn rms_length_of_a_wobbling_marker_pair() {
        // Distances 0.3 and 0.4: RMS = sqrt((0.09 + 0.16) / 2).
        let d = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0)];
        let p = [Vec2::new(0.0, 0.3), Vec2::new(1.0, 0.4)];
        assert_relative_eq!(
            rms_length(&d, &p).unwrap(),
            (0.125f64).sqrt(),
            epsilon = 1e-15
        );
        assert_eq!(rms_length(&[], &[]), None);
    }

    #[test]
    fn com_of_a_hanging_segment_is_offset_cranially_for_positive_a() {
        // Proximal at (0, 1), distal at (0, 0.5): hanging, length 0.5.
        let c = com_position(0.4, 0.1, Vec2::new(0.0, 0.5), Vec2::new(0.0, 1.0));
        assert_relative_eq!(c.y, 1.0 - 0.4 * 0.5, epsilon = 1e-15);
        assert_relative_eq!(c.x, 0.1 * 0.5, epsilon = 1e-15);
        // Rotated to point forward (distal ahead), the offset points up.
        let c = com_position(0.4, 0.1, Vec2::new(0.5, 1.0), Vec2::new(0.0, 1.0));
        assert_relative_eq!(c.x, 0.2, epsilon = 1e-15);
        assert_relative_eq!(c.y, 1.0 + 0.05, epsilon = 1e-15);
    }

    #[test]
    fn a_user_table_with_a_gap_in_a_chain_is_rejected_with_the_row() {
        let mut t = SegmentTable::default_horse();
        t.segments[2].distal = "fore_knee".into();
        let json = serde_json::to_string(&t).unwrap();
        let err = SegmentTable::from_json(&json).unwrap_err();
        assert!(err.to_string().contains("segments[2]"), "{err}");
        assert!(err.to_string().contains("fore_carpus"), "{err}");
    }

    #[test]
    fn a_user_table_with_a_zero_mass_is_rejected_naming_the_column() {
        let mut t = SegmentTable::default_horse();
        t.segments[6].mass_pct = 0.0;
        let err = SegmentTable::from_json(&serde_json::to_string(&t).unwrap()).unwrap_err();
        assert!(err.to_string().contains("mass_pct"), "{err}");
        assert!(err.to_string().contains("metatarsus"), "{err}");
    }

    #[test]
    fn a_user_table_with_a_misspelt_column_is_rejected() {
        let json = DEFAULT_TABLE_JSON.replacen("\"mass_pct\"", "\"mass_percent\"", 1);
        let err = SegmentTable::from_json(&json).unwrap_err();
        assert!(err.to_string().contains("mass_percent"), "{err}");
    }
}
