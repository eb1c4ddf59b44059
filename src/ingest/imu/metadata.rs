//! The metadata of a phone recording (docs/trial-format.md#phone-recordings): where the
//! phone was strapped, the gait, when it was recorded, notes, and, when the header should
//! not decide, which app's export it is. Given as query parameters or form fields, like a
//! lab trial's; an unknown name is refused with the known ones.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::ImuFormat;
use crate::ingest::metadata::normalise_recorded_at;
use crate::problem::{InvalidInput, Problem};

/// The fields a phone recording takes.
pub const IMU_METADATA_FIELDS: &[&str] =
    &["placement", "gait", "recorded_at", "notes", "imu_format"];
/// Longest accepted notes, characters (as a lab trial's).
const MAX_NOTES_CHARS: usize = 10_000;

/// Where the phone was strapped.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Placement {
    /// On the saddle, over the rider's seat (the default: where a rider sits).
    #[default]
    Saddle,
    /// On a surcingle (a strap round the girth, no saddle).
    Surcingle,
    /// Over the withers.
    Withers,
}

impl Placement {
    pub fn parse(s: &str) -> Option<Placement> {
        match s.trim().to_ascii_lowercase().as_str() {
            "saddle" => Some(Placement::Saddle),
            "surcingle" => Some(Placement::Surcingle),
            "withers" => Some(Placement::Withers),
            _ => None,
        }
    }

    /// In words for a page: "on the saddle".
    pub fn in_words(self) -> &'static str {
        match self {
            Placement::Saddle => "on the saddle",
            Placement::Surcingle => "on a surcingle",
            Placement::Withers => "over the withers",
        }
    }
}

impl ImuFormat {
    /// The name a field or the CLI gives it: `phyphox`, `sensor_logger`, `xsens_dot`,
    /// `plain`, `xsens_mt`.
    pub fn as_str(self) -> &'static str {
        match self {
            ImuFormat::Phyphox => "phyphox",
            ImuFormat::SensorLogger => "sensor_logger",
            ImuFormat::XsensDot => "xsens_dot",
            ImuFormat::Plain => "plain",
            ImuFormat::XsensMt => "xsens_mt",
        }
    }

    pub fn parse(s: &str) -> Option<ImuFormat> {
        let s = s.trim().to_ascii_lowercase().replace(['-', ' '], "_");
        ImuFormat::ALL.into_iter().find(|f| f.as_str() == s)
    }

    /// The app, in words: "phyphox", "Sensor Logger", "Xsens DOT", "a plain CSV", "Xsens MT
    /// Manager".
    pub fn in_words(self) -> &'static str {
        match self {
            ImuFormat::Phyphox => "phyphox",
            ImuFormat::SensorLogger => "Sensor Logger",
            ImuFormat::XsensDot => "Xsens DOT",
            ImuFormat::Plain => "a plain CSV",
            ImuFormat::XsensMt => "Xsens MT Manager",
        }
    }
}

/// A phone recording's metadata, defaults applied.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ImuMetadata {
    pub placement: Placement,
    /// Lower case; only `walk` is measured.
    pub gait: String,
    /// ISO 8601, as a lab trial's (docs/trial-format.md#metadata).
    pub recorded_at: Option<String>,
    pub notes: Option<String>,
    /// The export named by the upload (`imu_format`); `None`: told from the header.
    pub named_format: Option<ImuFormat>,
}

fn field_problem(field: &str, message: String) -> Problem {
    Problem {
        field: Some(field.to_string()),
        column: None,
        line: None,
        message,
    }
}

/// The metadata of a phone recording from its fields (names as given, any case); every
/// problem is reported at once, each naming its field.
pub fn imu_metadata(fields: &BTreeMap<String, String>) -> Result<ImuMetadata, InvalidInput> {
    let mut m = ImuMetadata {
        gait: "walk".to_string(),
        ..ImuMetadata::default()
    };
    let mut problems = Vec::new();
    for (raw_key, value) in fields {
        let key = raw_key.trim().to_ascii_lowercase();
        let value = value.trim();
        if !IMU_METADATA_FIELDS.contains(&key.as_str()) {
            problems.push(field_problem(
                raw_key,
                format!(
                    "not a field of a phone recording; its fields are {}",
                    IMU_METADATA_FIELDS.join(", ")
                ),
            ));
            continue;
        }
        if value.is_empty() {
            continue;
        }
        match key.as_str() {
            "placement" => match Placement::parse(value) {
                Some(p) => m.placement = p,
                None => problems.push(field_problem(
                    "placement",
                    format!("`{value}` is not a placement: use `saddle`, `surcingle` or `withers`"),
                )),
            },
            "gait" => {
                let gait = value.to_lowercase();
                if gait == "walk" {
                    m.gait = gait;
                } else {
                    problems.push(field_problem(
                        "gait",
                        format!("`{value}`: only the walk is measured with a phone; record the horse at the walk"),
                    ));
                }
            }
            "recorded_at" => match normalise_recorded_at(value) {
                Ok(at) => m.recorded_at = Some(at),
                Err(message) => problems.push(field_problem("recorded_at", message)),
            },
            "notes" => {
                if value.chars().count() > MAX_NOTES_CHARS {
                    problems.push(field_problem("notes", format!("too long: at most {MAX_NOTES_CHARS} characters")));
                } else {
                    m.notes = Some(value.to_string());
                }
            }
            "imu_format" => match ImuFormat::parse(value) {
                Some(f) => m.named_format = Some(f),
                None => problems.push(field_problem(
                    "imu_format",
                    format!("`{value}` is not an export this server reads: use phyphox, sensor_logger, xsens_dot, xsens_mt or plain (or leave it out: the header tells)"),
                )),
            },
            _ => unreachable!("every name in IMU_METADATA_FIELDS has an arm above"),
        }
    }
    if problems.is_empty() {
        Ok(m)
    } else {
        Err(InvalidInput { problems })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fields(pairs: &[(&str, &str)]) -> BTreeMap<String, String> {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    }

    #[test]
    fn defaults_are_the_saddle_at_the_walk() {
        let m = imu_metadata(&BTreeMap::new()).expect("no fields");
        assert_eq!(m.placement, Placement::Saddle);
        assert_eq!(m.gait, "walk");
        assert_eq!(m.named_format, None);
    }

    #[test]
    fn each_field_is_read_and_each_bad_one_named() {
        let m = imu_metadata(&fields(&[
            ("Placement", "Surcingle"),
            ("recorded_at", "16.12.2026"),
            ("notes", "arena, left rein"),
            ("imu_format", "Sensor-Logger"),
        ]))
        .expect("valid");
        let mt = imu_metadata(&fields(&[("imu_format", "xsens mt")])).expect("MT Manager's name");
        assert_eq!(mt.named_format, Some(ImuFormat::XsensMt));
        assert_eq!(m.placement, Placement::Surcingle);
        assert_eq!(m.recorded_at.as_deref(), Some("2026-12-16"));
        assert_eq!(m.named_format, Some(ImuFormat::SensorLogger));
        let e = imu_metadata(&fields(&[
            ("placement", "girth"),
            ("gait", "trot"),
            ("side", "left"),
        ]))
        .expect_err("three problems");
        let named: Vec<_> = e.problems.iter().filter_map(|p| p.field.clone()).collect();
        assert_eq!(named, ["gait", "placement", "side"]);
        assert!(e.problems[0].message.contains("only the walk"));
    }
}
