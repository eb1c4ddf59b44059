//! Accelerometer exports of phones and IMUs (docs/trial-format.md#phone-recordings): the
//! header tells the format, the rows become readings on a steady time base for
//! [`crate::model::imu::analyse`].
//!
//! Formats, from each app's own export code or documentation (the columns of each are in
//! [`layout`]):
//! - **phyphox**: `"Time (s)","Acceleration x (m/s^2)",…` ("Acceleration with g", and
//!   experiments built on Android) or `"Time (s)","X (m/s^2)",…` (experiments built on
//!   iOS), with a comma, tab or semicolon between values (a tab or semicolon with decimal
//!   commas, as phyphox offers), numbers such as `1.234000000E-1`;
//! - **Sensor Logger** `TotalAcceleration.csv`: `time` (ns, UTC), `seconds_elapsed`, `z`, `y`,
//!   `x`;
//! - **Xsens DOT**: device lines, then `PacketCounter,SampleTimeFine,…,Acc_X,Acc_Y,Acc_Z,…`
//!   (`SampleTimeFine` in µs, wrapping at 2³²);
//! - **Xsens MT Manager**: `//` lines (`// Update Rate: 100.0Hz`), then tab-separated
//!   `PacketCounter`, `SampleTimeFine` (10 kHz ticks; when empty, the time is the 16-bit
//!   counter over the update rate), `Acc_*` (m/s²), `Gyr_*` (rad/s);
//! - **plain**: `time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2`, optionally `gyr_x_rad_s,…`;
//! - the **zip exports** of phyphox (`Raw Data.csv`, or `Accelerometer.csv` with
//!   `Gyroscope.csv`) and Sensor Logger (its folder: `TotalAcceleration.csv`, or
//!   `Accelerometer.csv` with `Gravity.csv`, or `AccelerometerUncalibrated.csv`; `Gyroscope.csv`
//!   or `GyroscopeUncalibrated.csv`; `Metadata.csv`), read by [`archive`] as they are
//!   unpacked ([`stream`]), within a bound per file and one per upload.
//!
//! Gyroscope columns (Xsens DOT's `Gyr_*` in deg/s, MT Manager's in rad/s, the plain
//! `gyr_*_rad_s`, the apps' gyroscope files) are read in rad/s when present.
//!
//! Refused, each naming the line or file: no recognisable header; an export with gravity
//! removed (phyphox's "Linear Acceleration", Xsens's `FreeAcc_*` by their names; readings
//! that average to nothing, such as Sensor Logger's `Accelerometer.csv` alone), saying which
//! export to choose instead; a value that is not a number; time going backwards; a pause of
//! more than [`MAX_PAUSE_S`]; a rate below [`crate::model::imu::MIN_RATE_HZ`]. Marked on the
//! recording, not refused: the gaps of more than [`MAX_GAP_S`] (`Recording::gaps`) and the
//! stretches where the sensor was clipped (flat tops at its range, `Recording::clipped`): the
//! analysis leaves them out. A reading written again with the time of the one before is left
//! out, and said so.

//!
//! The reading is in steps, each in a file of its own: [`header`] finds the header line,
//! [`rows`] reads the data lines into readings ([`text`] splits them), [`time_base`] checks
//! their times, [`grid`] puts them on the steady time base and [`clipping`] finds where the
//! sensor was clipped.

pub mod archive;
mod clipping;
mod grid;
mod header;
mod layout;
mod metadata;
mod rows;
mod stream;
mod text;
mod time_base;

pub use grid::{averaged_by, MAX_ANALYSIS_RATE_HZ};
pub use metadata::{imu_metadata, ImuMetadata, Placement, IMU_METADATA_FIELDS};

use crate::model::imu::{Recording, Vec3};
use crate::problem::{InvalidInput, Problem};
use clipping::clipped_runs;
use grid::{at_places_averaged, grid_range, interpolate, merged, places, steady_times};
use header::{candidates, head, HEADER_LINES};
use layout::Layout;
use rows::{read_rows, Assembly, RowSpec, Rows};
use text::cells;
use time_base::{check_time, without_repeated_times};

/// The longest pause between two readings that is bridged, s: longer, it is a gap of the
/// timeline (the readings there are filled in by straight lines and never measured), and
/// no stride crosses it.
pub const MAX_GAP_S: f64 = 0.25;
/// The longest pause between two readings taken at all, s: longer, the parts before and
/// after it are two recordings.
pub const MAX_PAUSE_S: f64 = 600.0;
/// The most of a recording's time its pauses may take: more, and the steady time base would
/// be mostly filled in.
pub const MAX_PAUSED_SHARE: f64 = 0.5;
/// A sensor is clipped when an axis stays at its extreme (three readings or more in a row)
/// this many times.
pub const MIN_FLAT_TOPS: usize = 3;

/// The export a file came from.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum ImuFormat {
    Phyphox,
    SensorLogger,
    XsensDot,
    Plain,
    /// Xsens MT Manager's text export (an MTi or MTw sensor).
    XsensMt,
}

impl ImuFormat {
    /// All formats (the layouts of each, in the order a header is tried against them, are
    /// [`layout::LAYOUTS`]).
    pub const ALL: [ImuFormat; 5] = [
        ImuFormat::Phyphox,
        ImuFormat::SensorLogger,
        ImuFormat::XsensDot,
        ImuFormat::Plain,
        ImuFormat::XsensMt,
    ];

    /// Whether a file named as `self` may be read with `other`'s layouts: the two Xsens
    /// exports share their column names, and which it is shows in the file.
    fn admits(self, other: ImuFormat) -> bool {
        let xsens = |f| matches!(f, ImuFormat::XsensDot | ImuFormat::XsensMt);
        self == other || (xsens(self) && xsens(other))
    }
}

/// A file read: its format and the readings on a steady time base.
#[derive(Debug, Clone)]
pub struct ImuFile {
    pub format: ImuFormat,
    /// The recording's own rate (the median of its readings' intervals), readings a second.
    /// The analysis's ([`Recording::fs_hz`]) is the same up to [`MAX_ANALYSIS_RATE_HZ`],
    /// a whole fraction of it above.
    pub sample_rate_hz: f64,
    pub recording: Recording,
    pub duration_s: f64,
    pub export: ExportRead,
}

/// The phone's operating system, as Sensor Logger's `Metadata.csv` names it.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Platform {
    Ios,
    Android,
}

/// How an export was read: the files taken from a zip, the phone's platform, and what was
/// done to the readings on the way.
#[derive(
    Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize, utoipa::ToSchema,
)]
pub struct ExportRead {
    /// The files read from a zip export, in the order used (empty for a single CSV).
    #[serde(default)]
    pub files: Vec<String>,
    /// The phone's platform, when the export says (Sensor Logger's `Metadata.csv`).
    #[serde(default)]
    pub platform: Option<Platform>,
    /// What was done to the readings, in words (two files added, signs turned).
    #[serde(default)]
    pub notes: Vec<String>,
}

fn problem(line: Option<u64>, column: Option<&str>, message: String) -> InvalidInput {
    InvalidInput {
        problems: vec![Problem {
            field: None,
            column: column.map(str::to_string),
            line,
            message,
        }],
    }
}

/// Read an export: a CSV, or a zip of phyphox or Sensor Logger ([`archive`]); `named`
/// forces a format instead of recognising it from the header.
pub fn parse(bytes: &[u8], named: Option<ImuFormat>) -> Result<ImuFile, InvalidInput> {
    crate::ingest::sniff::check(bytes, true)?;
    if archive::is_zip(bytes) {
        return archive::parse(bytes, named);
    }
    let mut rows = read_rows(bytes, named)?;
    check_gravity(&rows)?;
    let export = ExportRead {
        notes: std::mem::take(&mut rows.notes),
        ..ExportRead::default()
    };
    finish(rows, None, export)
}

/// Below this share of their mean size, readings that average to (nearly) nothing have
/// had gravity taken out. With gravity, the readings' mean is gravity along the mean up
/// direction, nearly their whole size (0.9 and more with the phone put on and taken off);
/// without it, the motion averages to nothing over the strides (under 0.1).
const GRAVITY_SHARE: f64 = 0.3;

/// Whether the readings `acc` have had gravity removed: their mean is a small share of
/// their mean size ([`GRAVITY_SHARE`]), in whatever unit.
fn gravity_removed(acc: &[Vec3]) -> bool {
    let (mut sum, mut size) = (Vec3::zeros(), 0.0);
    for a in acc {
        sum += a;
        size += a.norm();
    }
    size > 0.0 && sum.norm() < GRAVITY_SHARE * size
}

/// Refuse readings from which the app took gravity out: the analysis measures the force
/// against gravity, and a gravity-free recording of a walk (about 1 m/s² in size) would
/// otherwise be taken for one in g.
fn check_gravity(rows: &Rows) -> Result<(), InvalidInput> {
    if !gravity_removed(&rows.acc) {
        return Ok(());
    }
    Err(problem(None, None, format!(
        "this export has gravity removed: its readings average to nearly nothing instead of gravity (about 9.81 m/s², or 1 g, towards the ground), and the measurement needs gravity in them; {}",
        layout::instead(rows.format)
    )))
}

/// The readings of `rows` (and an app's gravity channel on the same times) checked and put
/// on a steady time base, with the stretches that no reading covers ([`MAX_GAP_S`] or
/// longer) and the clipped stretches marked on it.
fn finish(
    rows: Rows,
    gravity: Option<Vec<Vec3>>,
    mut export: ExportRead,
) -> Result<ImuFile, InvalidInput> {
    // Checked before the repeated readings go, so that a problem names its line.
    let base = check_time(&rows.t, rows.header_index)?;
    let (rows, gravity, repeated) = without_repeated_times(rows, gravity);
    if repeated > 0 {
        export.notes.push(format!(
            "{repeated} readings with the same time as the one before them were left out (a sensor writes its last reading again when it drops some)"
        ));
    }
    let fs_hz = base.fs_hz;
    let clipped_rows = clipped_runs(&rows.acc);
    let t = &rows.t;
    let duration_s = t.last().copied().unwrap_or(0.0) - t.first().copied().unwrap_or(0.0);
    // One set of places on the steady grid for every channel read at these times; a fast
    // recording's grid averaged `k` samples at a time.
    let grid = places(t, steady_times(t, fs_hz));
    let k = averaged_by(fs_hz);
    let analysed_hz = fs_hz / k as f64;
    // An average's time is the middle of its samples'.
    let t0 = t[0] + (k - 1) as f64 / 2.0 / fs_hz;
    let len = grid.len() / k;
    let on_grid = |from_s: f64, to_s: f64| grid_range(t0, analysed_hz, len, from_s, to_s);
    Ok(ImuFile {
        format: rows.format,
        sample_rate_hz: fs_hz,
        recording: Recording {
            fs_hz: analysed_hz,
            acc: at_places_averaged(&rows.acc, &grid, k),
            gravity: gravity.map(|g| at_places_averaged(&g, &grid, k)),
            gyro: rows
                .gyro
                .as_deref()
                .map(|g| at_places_averaged(g, &grid, k)),
            gaps: base.gaps.iter().map(|&(a, b)| on_grid(a, b)).collect(),
            clipped: merged(
                clipped_rows
                    .iter()
                    .map(|r| on_grid(t[r.start], t[r.end - 1]))
                    .collect(),
            ),
        },
        duration_s,
        export,
    })
}

#[cfg(test)]
mod tests;
