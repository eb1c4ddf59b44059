//! Which parser reads a trial file ([`Format`]), and how it is told from what an upload
//! says of itself: its media type, its file name, or its first bytes
//! (docs/trial-format.md). [`super::parse`] is the one place that maps a format to its
//! parser; the upload, the worker and the command line all go through it.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::domain::UnknownName;

/// How the raw bytes of a trial are parsed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// The CSV of docs/trial-format.md.
    Csv,
    /// The JSON of docs/trial-format.md (`{"metadata": …, "columns": …}`).
    Json,
    /// A C3D motion-capture/force-plate file ([`super::c3d`]).
    C3d,
    /// A phone's or IMU's accelerometer export ([`super::imu`]): a field recording, not a
    /// lab trial. Only an upload that says so (`kind=imu`) is one: its CSV is not told
    /// from a lab CSV by its media type.
    Imu,
}

/// The media type a C3D upload is stored and served with.
pub const C3D_TYPE: &str = "application/octet-stream";

/// Media types read as CSV.
pub const CSV_TYPES: &[&str] = &[
    "text/csv",
    "text/plain",
    "application/csv",
    "text/tab-separated-values",
    "application/vnd.ms-excel",
];

/// Media types of a zip body: only a phone app's export is a zip (`kind=imu`).
pub const ZIP_TYPES: &[&str] = &[
    "application/zip",
    "application/x-zip-compressed",
    "application/x-zip",
];

/// Media types of a C3D body: `application/octet-stream` (what clients send for a binary
/// file) and `application/x-c3d`/`application/c3d`.
pub const C3D_TYPES: &[&str] = &[C3D_TYPE, "application/x-c3d", "application/c3d"];

impl Format {
    /// Every format, in order.
    pub const ALL: [Format; 4] = [Format::Csv, Format::Json, Format::C3d, Format::Imu];

    /// The name as stored and sent: `csv`, `json`, `c3d`, `imu`.
    pub fn as_str(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Json => "json",
            Format::C3d => "c3d",
            Format::Imu => "imu",
        }
    }

    /// The media type an upload of this format is stored and served with.
    pub fn content_type(self) -> &'static str {
        match self {
            Format::Csv => "text/csv",
            Format::Json => "application/json",
            Format::C3d => C3D_TYPE,
            Format::Imu => "text/csv",
        }
    }

    /// The media type to store an upload of this format with, its bytes looked at: a phone
    /// app's zip export is `application/zip`.
    pub fn content_type_of(self, bytes: &[u8]) -> &'static str {
        if self == Format::Imu && crate::ingest::imu::archive::is_zip(bytes) {
            ZIP_TYPES[0]
        } else {
            self.content_type()
        }
    }

    /// The format a media type (lower case, without parameters) names, if it names one.
    /// A zip is a phone recording's.
    pub fn of_media_type(m: &str) -> Option<Format> {
        if ZIP_TYPES.contains(&m) {
            Some(Format::Imu)
        } else if C3D_TYPES.contains(&m) {
            Some(Format::C3d)
        } else if CSV_TYPES.contains(&m) {
            Some(Format::Csv)
        } else if m == "application/json" || (m.starts_with("application/") && m.ends_with("+json"))
        {
            Some(Format::Json)
        } else {
            None
        }
    }

    /// A form's file part: by its media type, else its file name, else its first bytes.
    /// A part typed `application/octet-stream` (browsers' type for any unknown file) is
    /// told by its name and bytes.
    pub fn of_part(media: Option<&str>, file_name: Option<&str>, bytes: &[u8]) -> Format {
        if let Some(f) = media
            .map(|m| {
                m.split(';')
                    .next()
                    .unwrap_or("")
                    .trim()
                    .to_ascii_lowercase()
            })
            .filter(|m| m.as_str() != C3D_TYPE)
            .and_then(|m| Format::of_media_type(&m))
        {
            return f;
        }
        match file_name
            .and_then(|n| n.rsplit_once('.'))
            .map(|(_, ext)| ext.to_ascii_lowercase())
        {
            Some(ext) if ext == "json" => return Format::Json,
            Some(ext) if ext == "c3d" => return Format::C3d,
            Some(ext) if ext == "zip" => return Format::Imu,
            Some(ext) if ["csv", "txt", "tsv"].contains(&ext.as_str()) => return Format::Csv,
            _ => {}
        }
        if looks_like_c3d(bytes) {
            Format::C3d
        } else if crate::ingest::imu::archive::is_zip(bytes) {
            Format::Imu
        } else if bytes.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'{') {
            Format::Json
        } else {
            Format::Csv
        }
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A stored name back to its format (`db` reads the `format` column through it); any
/// other name is an error naming it.
impl FromStr for Format {
    type Err = UnknownName;

    fn from_str(s: &str) -> Result<Format, UnknownName> {
        Format::ALL
            .into_iter()
            .find(|f| f.as_str() == s)
            .ok_or_else(|| UnknownName {
                name: s.to_string(),
                what: "trial format",
                choices: "csv, json, c3d or imu",
            })
    }
}

/// Whether the bytes look like a C3D file: a first byte naming the parameter block (a
/// small number, never printable text), 0x50 next, and at least the header block.
fn looks_like_c3d(bytes: &[u8]) -> bool {
    bytes.len() >= 512 && bytes[1] == 0x50 && (2..0x20).contains(&bytes[0])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for f in Format::ALL {
            assert_eq!(f.as_str().parse::<Format>(), Ok(f));
            assert_eq!(serde_json::to_value(f).unwrap(), f.as_str());
        }
        assert_eq!(
            "xlsx".parse::<Format>().unwrap_err().to_string(),
            "`xlsx` is not a trial format: give csv, json, c3d or imu"
        );
    }

    #[test]
    fn a_part_is_told_by_type_then_name_then_bytes() {
        assert_eq!(
            Format::of_part(Some("text/csv; charset=utf-8"), Some("a.json"), b"{"),
            Format::Csv
        );
        assert_eq!(
            Format::of_part(Some(C3D_TYPE), Some("walk.C3D"), b"x"),
            Format::C3d
        );
        assert_eq!(
            Format::of_part(None, Some("walk.json"), b"time_s"),
            Format::Json
        );
        assert_eq!(
            Format::of_part(None, None, b"  {\"columns\": {}}"),
            Format::Json
        );
        let mut c3d = vec![0u8; 512];
        c3d[0] = 2;
        c3d[1] = 0x50;
        assert_eq!(Format::of_part(Some(C3D_TYPE), None, &c3d), Format::C3d);
        assert_eq!(
            Format::of_part(None, None, b"time_s,grf_z_n\n"),
            Format::Csv
        );
        assert_eq!(
            Format::of_media_type("application/vnd.horse+json"),
            Some(Format::Json)
        );
        assert_eq!(Format::of_media_type("image/png"), None);
    }
}
