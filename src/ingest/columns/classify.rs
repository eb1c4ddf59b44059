//! What a column name means: time, a ground reaction force, a centre of pressure, a back
//! sensor, a marker axis with its length unit, a position in a unit not accepted, or a
//! column to ignore. Names are case-insensitive and trimmed ([`normalise`]).

/// Length unit of a marker or centre-of-pressure column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Unit {
    Mm,
    M,
}

impl Unit {
    pub(super) fn to_m(self) -> f64 {
        match self {
            Unit::Mm => 0.001,
            Unit::M => 1.0,
        }
    }

    pub(super) fn suffix(self) -> &'static str {
        match self {
            Unit::Mm => "mm",
            Unit::M => "m",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Axis {
    Y,
    Z,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(super) enum GrfCol {
    ForeY,
    ForeZ,
    HindY,
    HindZ,
    Y,
    Z,
}

pub(super) const TWO_HOOVES: [(GrfCol, &str); 4] = [
    (GrfCol::ForeY, "fore_grf_y_n"),
    (GrfCol::ForeZ, "fore_grf_z_n"),
    (GrfCol::HindY, "hind_grf_y_n"),
    (GrfCol::HindZ, "hind_grf_z_n"),
];
pub(super) const SINGLE: [(GrfCol, &str); 2] = [(GrfCol::Y, "grf_y_n"), (GrfCol::Z, "grf_z_n")];
pub(super) const BACK: [&str; 4] = ["back_s1_n", "back_s2_n", "back_s3_n", "back_s4_n"];
/// The stems of the centre-of-pressure columns (`fore_cop_y_mm`): fore, hind, single.
const COP_STEMS: [(&str, Cop); 3] = [
    ("fore_cop", Cop::Fore),
    ("hind_cop", Cop::Hind),
    ("cop", Cop::Single),
];

/// When a trial needs a column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Need {
    /// Every trial.
    Always,
    /// The forces of one platform: this pair, or the four of two platforms.
    OnePlatform,
    /// The forces of two platforms, instead of the one platform's pair.
    TwoPlatforms,
    /// Used when given.
    Optional,
}

/// A group of the CSV's columns described for people: the names (as a file writes them),
/// what they hold, their unit, and when a trial needs them. Built from the names this
/// module reads, so the upload page cannot list a column the reader does not take.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ColumnDoc {
    pub names: Vec<String>,
    pub what: &'static str,
    pub unit: &'static str,
    pub need: Need,
}

/// Every column group a lab trial's CSV may hold, the required ones first.
pub fn column_docs() -> Vec<ColumnDoc> {
    let names = |n: &[&str]| n.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let grf = |set: &[(GrfCol, &str)]| set.iter().map(|(_, n)| n.to_string()).collect();
    vec![
        ColumnDoc {
            names: names(&["time_s"]),
            what: "the time of each sample, increasing in steady steps, 20 samples a second or more",
            unit: "seconds",
            need: Need::Always,
        },
        ColumnDoc {
            names: grf(&SINGLE),
            what: "the force of the ground on the hoof, forwards and upwards, from one force platform that the fore hoof and then the hind hoof step on",
            unit: "newtons",
            need: Need::OnePlatform,
        },
        ColumnDoc {
            names: grf(&TWO_HOOVES),
            what: "the same forces for the fore and the hind hoof apart, from two platforms (instead of the pair above)",
            unit: "newtons",
            need: Need::TwoPlatforms,
        },
        ColumnDoc {
            names: COP_STEMS.iter().map(|(s, _)| format!("{s}_y_mm")).collect(),
            what: "where on the platform the force acts, along the direction of walking",
            unit: "millimetres (or metres, with names ending in m instead of mm)",
            need: Need::Optional,
        },
        ColumnDoc {
            names: names(&["<marker>_y_mm", "<marker>_z_mm"]),
            what: "the position of each marker, forwards and upwards, one pair of columns per marker; with the markers of the leg segments the full model runs, without them the approximate one",
            unit: "millimetres (or metres, with names ending in m instead of mm)",
            need: Need::Optional,
        },
        ColumnDoc {
            names: names(&BACK),
            what: "the four sensors under the load on the back, all four or none",
            unit: "newtons",
            need: Need::Optional,
        },
    ]
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Cop {
    Fore,
    Hind,
    Single,
}

/// What a (normalised) column name means.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Role {
    Time,
    Grf(GrfCol),
    Cop(Cop, Unit),
    Back(usize),
    Marker {
        name: String,
        axis: Axis,
        unit: Unit,
    },
    /// A position column in a unit this format does not take (`_cm`, `_in`).
    WrongUnit {
        unit: String,
    },
    /// Kept in the raw upload, listed in [`Trial::ignored_columns`](crate::ingest::Trial::ignored_columns).
    Ignored,
}

/// Column names are case-insensitive and trimmed; a UTF-8 byte-order mark (which some
/// spreadsheets put before the first name) is dropped.
pub(crate) fn normalise(name: &str) -> String {
    name.trim_start_matches('\u{feff}')
        .trim()
        .to_ascii_lowercase()
}

pub(super) fn classify(norm: &str) -> Role {
    if norm == "time_s" {
        return Role::Time;
    }
    if let Some(&(col, _)) = TWO_HOOVES
        .iter()
        .chain(SINGLE.iter())
        .find(|(_, n)| *n == norm)
    {
        return Role::Grf(col);
    }
    if let Some(i) = BACK.iter().position(|n| *n == norm) {
        return Role::Back(i);
    }
    let Some((stem, unit)) = norm.rsplit_once('_') else {
        return Role::Ignored;
    };
    let Some((name, axis)) = stem.rsplit_once('_') else {
        return Role::Ignored;
    };
    let unit = match unit {
        "mm" => Unit::Mm,
        "m" => Unit::M,
        "cm" | "in" | "inch" | "dm" if matches!(axis, "x" | "y" | "z") && !name.is_empty() => {
            return Role::WrongUnit {
                unit: unit.to_string(),
            }
        }
        _ => return Role::Ignored,
    };
    if name.is_empty() {
        return Role::Ignored;
    }
    let cop = COP_STEMS
        .iter()
        .find(|(stem, _)| *stem == name)
        .map(|&(_, c)| c);
    match (axis, cop) {
        ("y", Some(c)) => Role::Cop(c, unit),
        (_, Some(_)) => Role::Ignored,
        ("y", None) => Role::Marker {
            name: name.to_string(),
            axis: Axis::Y,
            unit,
        },
        ("z", None) => Role::Marker {
            name: name.to_string(),
            axis: Axis::Z,
            unit,
        },
        // `_x_` (mediolateral) is accepted and unused.
        _ => Role::Ignored,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_described_column_is_read() {
        for doc in column_docs() {
            for name in &doc.names {
                let name = name.replace("<marker>", "withers");
                assert_ne!(classify(&normalise(&name)), Role::Ignored, "{name}");
            }
        }
    }

    #[test]
    fn column_names_map_to_their_roles() {
        assert_eq!(classify("time_s"), Role::Time);
        assert_eq!(classify("grf_z_n"), Role::Grf(GrfCol::Z));
        assert_eq!(classify("cop_y_mm"), Role::Cop(Cop::Single, Unit::Mm));
        assert_eq!(classify("hind_cop_y_m"), Role::Cop(Cop::Hind, Unit::M));
        assert_eq!(classify("back_s3_n"), Role::Back(2));
        assert_eq!(
            classify("lf_hoof_z_mm"),
            Role::Marker {
                name: "lf_hoof".into(),
                axis: Axis::Z,
                unit: Unit::Mm
            }
        );
        assert_eq!(classify("fore_coffin_x_mm"), Role::Ignored);
        assert_eq!(classify("_y_mm"), Role::Ignored);
        assert_eq!(classify("speed"), Role::Ignored);
        assert_eq!(
            classify("withers_y_cm"),
            Role::WrongUnit { unit: "cm".into() }
        );
    }
}
