//! The zip exports of the phone apps (docs/trial-format.md#zip-exports), from each app's
//! own documentation and export code:
//! - **phyphox** writes one CSV per data set of the experiment, named after it, and a
//!   `meta/` folder (`device.csv`, `time.csv`), which is not needed. Its ready-made
//!   experiments have one set, `Raw Data.csv` (for "Acceleration with g", the columns of
//!   its CSV export); an experiment built in the app from sensors has one set per sensor:
//!   `Accelerometer.csv` (with gravity), `Gyroscope.csv` (rad/s, on its own time base),
//!   `Linear Accelerometer.csv` (iOS) or `Linear Acceleration.csv` (Android) without
//!   gravity, `Gravity.csv`, and others;
//! - **Sensor Logger** exports a recording as a zip of its folder: one CSV per sensor, each
//!   `time,seconds_elapsed,z,y,x`, and `Metadata.csv` (the platform, and on newer versions
//!   whether "Standardise Units & Frames" was on). The acceleration with gravity is
//!   `TotalAcceleration.csv` (Android), or `Accelerometer.csv` (without gravity) plus
//!   `Gravity.csv`, or else `AccelerometerUncalibrated.csv` (with gravity; in g on an iPhone
//!   unless standardised, m/s² otherwise); `Gyroscope.csv` and `GyroscopeUncalibrated.csv`
//!   are rad/s.
//!
//! iOS and Android differ by a sign on all three axes of the acceleration, the uncalibrated
//! acceleration and gravity (Sensor Logger's cross-platform notes) unless the recording
//! standardised them to Android's. An iPhone's unstandardised readings are turned to
//! Android's convention (specific force: +9.81 m/s² up at rest), so every recording reaches
//! the analysis in one convention and beside its gyroscope (whose sign the platforms share).
//! phyphox writes Android's convention on both. The vertical itself does not depend on it
//! (docs/model.md#field-measurement).
//!
//! A sensor's files are matched by their name in any folder of the zip, and read as they
//! are unpacked ([`super::stream`]): each at most [`MAX_ENTRY_BYTES`] far, and all of them
//! together at most [`MAX_UNPACKED_BYTES`], whatever the zip's directory claims, so a zip
//! bomb is refused as soon as it passes the bound rather than unpacked.

use super::layout::{self, Layout};
use super::stream::{read_rows_from, Fill};
use super::{
    candidates, check_gravity, finish, problem, ExportRead, ImuFile, ImuFormat, Platform, Rows,
};
use crate::model::imu::Vec3;
use crate::model::STANDARD_GRAVITY_M_S2;
use crate::problem::InvalidInput;

/// The most a file inside a zip may unpack to, bytes (128 MiB): twice an upload's worth (a
/// CSV packs to about a quarter of its size, so a zip of a 20-minute 500 Hz recording still
/// fits).
pub const MAX_ENTRY_BYTES: u64 = 128 << 20;
/// The most all the files read from one zip may unpack to together, bytes (256 MiB): two
/// files at the bound of one. Sensor Logger's three files of a 20-minute recording at
/// 500 Hz come to about 160 MiB. Counted as the bytes are unpacked, so a zip of many files
/// each under [`MAX_ENTRY_BYTES`] is refused as soon as their sum passes it.
pub const MAX_UNPACKED_BYTES: u64 = 256 << 20;
/// The most of Sensor Logger's `Metadata.csv` that is read (a header line and one line of
/// values).
const METADATA_BYTES: usize = 64 << 10;

/// Whether the bytes are a zip (a local file header, or the end record of an empty zip).
pub fn is_zip(bytes: &[u8]) -> bool {
    bytes.starts_with(b"PK\x03\x04") || bytes.starts_with(b"PK\x05\x06")
}

/// A file in the zip: its path, its name (the part after the last `/`) and its index.
struct Entry {
    path: String,
    name: String,
    index: usize,
}

/// The entries of a zip by their file name, and the bytes unpacked from it so far.
struct Archive<'a> {
    zip: zip::ZipArchive<std::io::Cursor<&'a [u8]>>,
    /// Each file that is not a folder.
    files: Vec<Entry>,
    unpacked: u64,
}

impl<'a> Archive<'a> {
    fn open(bytes: &'a [u8]) -> Result<Archive<'a>, InvalidInput> {
        let zip = zip::ZipArchive::new(std::io::Cursor::new(bytes)).map_err(|e| {
            problem(
                None,
                None,
                format!(
                    "the zip could not be read ({e}): upload the app's export as it is, or its CSV"
                ),
            )
        })?;
        let files = (0..zip.len())
            .filter_map(|index| {
                let path = zip.name_for_index(index)?;
                if path.ends_with('/') {
                    return None;
                }
                let name = path.rsplit(['/', '\\']).next().unwrap_or(path).to_string();
                Some(Entry {
                    path: path.replace('\\', "/"),
                    name,
                    index,
                })
            })
            .collect();
        Ok(Archive {
            zip,
            files,
            unpacked: 0,
        })
    }

    /// The index of the file called `name` (case aside), in any folder, if the zip has one.
    fn find(&self, name: &str) -> Option<usize> {
        self.files
            .iter()
            .find(|e| e.name.eq_ignore_ascii_case(name))
            .map(|e| e.index)
    }

    /// Whether the zip has a file whose path ends with `path` (case aside), such as
    /// phyphox's `meta/time.csv`.
    fn has(&self, path: &str) -> bool {
        let path = path.to_ascii_lowercase();
        self.files.iter().any(|e| {
            let own = e.path.to_ascii_lowercase();
            own == path || own.ends_with(&format!("/{path}"))
        })
    }

    /// `read` given the bytes of file `index` as they are unpacked, each counted against
    /// the bounds of one file and of the whole upload.
    fn unpack<T>(
        &mut self,
        index: usize,
        name: &str,
        read: impl FnOnce(&mut Fill<'_>) -> Result<T, InvalidInput>,
    ) -> Result<T, InvalidInput> {
        use std::io::Read;
        let unreadable = |e: &dyn std::fmt::Display| {
            problem(
                None,
                None,
                format!(
                    "`{name}` in the zip could not be unpacked ({e}): export the recording again"
                ),
            )
        };
        let mut file = self.zip.by_index(index).map_err(|e| unreadable(&e))?;
        let unpacked = &mut self.unpacked;
        let mut of_file = 0u64;
        let mut fill = |buf: &mut [u8]| -> Result<usize, InvalidInput> {
            let n = file.read(buf).map_err(|e| unreadable(&e))?;
            of_file += n as u64;
            *unpacked += n as u64;
            if of_file > MAX_ENTRY_BYTES {
                return Err(problem(None, None, format!(
                    "`{name}` in the zip unpacks to more than {} MiB, the most one file may: upload a recording of a few minutes",
                    MAX_ENTRY_BYTES >> 20
                )));
            }
            if *unpacked > MAX_UNPACKED_BYTES {
                return Err(problem(None, None, format!(
                    "the files read from the zip unpack to more than {} MiB together, the most one upload may: upload a recording of a few minutes, or its CSV alone",
                    MAX_UNPACKED_BYTES >> 20
                )));
            }
            Ok(n)
        };
        read(&mut fill)
    }

    /// At most the first `cap` bytes of file `index`.
    fn read_start(
        &mut self,
        index: usize,
        name: &str,
        cap: usize,
    ) -> Result<Vec<u8>, InvalidInput> {
        self.unpack(index, name, |fill| {
            let mut out = vec![0; cap];
            let mut len = 0;
            while len < cap {
                match fill(&mut out[len..])? {
                    0 => break,
                    n => len += n,
                }
            }
            out.truncate(len);
            Ok(out)
        })
    }

    /// The rows of the CSV called `name`, read as one of `wanted` (`refuse` as
    /// [`super::header::find_header`]'s); its problems say which file.
    fn rows(
        &mut self,
        name: &str,
        wanted: &[&'static Layout],
        refuse: bool,
    ) -> Result<Option<Rows>, InvalidInput> {
        let Some(index) = self.find(name) else {
            return Ok(None);
        };
        self.unpack(index, name, |fill| read_rows_from(fill, wanted, refuse))
            .map(Some)
            .map_err(|e| in_file(name, e))
    }

    fn names(&self) -> String {
        let mut names: Vec<&str> = self
            .files
            .iter()
            .map(|e| e.name.as_str())
            .take(12)
            .collect();
        if names.is_empty() {
            names.push("nothing");
        }
        names.join(", ")
    }

    /// The app whose zip this is: phyphox by its experiment's `Raw Data.csv` or its `meta/`
    /// folder, Sensor Logger by its acceleration files.
    fn app(&self) -> Option<ImuFormat> {
        if self.find("Raw Data.csv").is_some()
            || self.has("meta/time.csv")
            || self.has("meta/device.csv")
        {
            return Some(ImuFormat::Phyphox);
        }
        let logger = [
            "TotalAcceleration.csv",
            "Accelerometer.csv",
            "AccelerometerUncalibrated.csv",
        ];
        logger
            .iter()
            .any(|n| self.find(n).is_some())
            .then_some(ImuFormat::SensorLogger)
    }
}

/// Each problem of a file inside the zip says which file it is in.
fn in_file(name: &str, mut e: InvalidInput) -> InvalidInput {
    for p in &mut e.problems {
        p.message = format!("in `{name}` of the zip: {}", p.message);
    }
    e
}

/// Read a zip export; `named` must agree with the app the zip comes from.
pub fn parse(bytes: &[u8], named: Option<ImuFormat>) -> Result<ImuFile, InvalidInput> {
    let mut zip = Archive::open(bytes)?;
    let Some(app) = zip.app() else {
        return Err(problem(None, None, format!(
            "the zip holds neither phyphox's files (`Raw Data.csv`, or `Accelerometer.csv` with its `meta/` folder) nor Sensor Logger's (`TotalAcceleration.csv`, `Accelerometer.csv` with `Gravity.csv`, or `AccelerometerUncalibrated.csv`); it holds {}: upload the export of phyphox's \"Acceleration with g\" or of a Sensor Logger recording with its accelerometer on",
            zip.names()
        )));
    };
    if let Some(named) = named.filter(|&n| n != app) {
        let mut e = problem(None, None, format!(
            "the zip is {}'s export, but `imu_format` says {}: leave `imu_format` out, or upload {}'s file",
            app.in_words(), named.in_words(), named.in_words()
        ));
        e.problems[0].field = Some("imu_format".to_string());
        return Err(e);
    }
    match app {
        ImuFormat::Phyphox => phyphox(&mut zip),
        _ => sensor_logger(&mut zip),
    }
}

/// phyphox's zip: the accelerometer of an experiment built from sensors, else the one set
/// of a ready-made experiment, with the gyroscope's own file when there is one.
fn phyphox(zip: &mut Archive) -> Result<ImuFile, InvalidInput> {
    let format = ImuFormat::Phyphox;
    let Some(main) = ["Accelerometer.csv", "Raw Data.csv"]
        .into_iter()
        .find(|n| zip.find(n).is_some())
    else {
        let linear = ["Linear Accelerometer.csv", "Linear Acceleration.csv"]
            .into_iter()
            .find(|n| zip.find(n).is_some());
        return Err(match linear {
            Some(name) => problem(None, None, format!(
                "this export has gravity removed: the zip holds phyphox's `{name}` (the acceleration without gravity) and no `Accelerometer.csv`, and the measurement needs gravity in the readings; {}",
                layout::instead(format)
            )),
            None => problem(None, None, format!(
                "the zip is phyphox's, but holds neither `Accelerometer.csv` nor `Raw Data.csv` (it holds {}): {}",
                zip.names(),
                layout::instead(format)
            )),
        });
    };
    let mut rows = zip
        .rows(main, &candidates(Some(format)), true)?
        .expect("found above");
    check_gravity(&rows).map_err(|e| in_file(main, e))?;
    let mut export = ExportRead {
        files: vec![main.to_string()],
        notes: std::mem::take(&mut rows.notes),
        ..ExportRead::default()
    };
    let gyroscopes: Vec<&'static Layout> = layout::PHYPHOX_GYROSCOPE.iter().collect();
    if let Some(g) = zip.rows("Gyroscope.csv", &gyroscopes, false)? {
        rows.gyro = Some(
            at_times(&g.t, &g.acc, &rows.t)
                .map_err(|m| in_file("Gyroscope.csv", problem(None, None, m)))?,
        );
        export.files.push("Gyroscope.csv".to_string());
    }
    finish(rows, None, export).map_err(|e| in_file(main, e))
}

/// Sensor Logger's folder: the acceleration with gravity (one file or two, or the
/// uncalibrated accelerometer), its gravity channel and gyroscope when recorded, turned to
/// Android's convention when an iPhone did not standardise it.
fn sensor_logger(zip: &mut Archive) -> Result<ImuFile, InvalidInput> {
    let logger = candidates(Some(ImuFormat::SensorLogger));
    let (platform, standardised) = match zip.find("Metadata.csv") {
        Some(i) => metadata(&zip.read_start(i, "Metadata.csv", METADATA_BYTES)?),
        None => (None, false),
    };
    let turn = platform == Some(Platform::Ios) && !standardised;
    let gravity = zip.rows("Gravity.csv", &logger, false)?;
    let mut export = ExportRead {
        platform,
        ..ExportRead::default()
    };
    let (mut rows, main) = logger_acceleration(zip, &logger, gravity.as_ref(), turn, &mut export)?;
    let gyro = match zip.rows("Gyroscope.csv", &logger, false)? {
        Some(g) => Some((g, "Gyroscope.csv")),
        None => zip
            .rows("GyroscopeUncalibrated.csv", &logger, false)?
            .map(|g| (g, "GyroscopeUncalibrated.csv")),
    };
    check_gravity(&rows).map_err(|e| in_file(main, e))?;
    export.files.push(main.to_string());
    let mut gravity_on_t = match &gravity {
        Some(g) => {
            export.files.push("Gravity.csv".to_string());
            Some(
                at_times(&g.t, &g.acc, &rows.t)
                    .map_err(|m| in_file("Gravity.csv", problem(None, None, m)))?,
            )
        }
        None => None,
    };
    if let Some((g, name)) = &gyro {
        export.files.push(name.to_string());
        rows.gyro = Some(
            at_times(&g.t, &g.acc, &rows.t).map_err(|m| in_file(name, problem(None, None, m)))?,
        );
    }
    if turn {
        for a in rows.acc.iter_mut().chain(gravity_on_t.iter_mut().flatten()) {
            *a = -*a;
        }
        export.notes.push("the iPhone's readings (recorded without Sensor Logger's \"Standardise Units & Frames\") were turned to the signs an Android phone gives".to_string());
    }
    finish(rows, gravity_on_t, export).map_err(|e| in_file(main, e))
}

/// Sensor Logger's acceleration with gravity and the file it came from: its total
/// acceleration, else its acceleration without gravity with its gravity added back, else
/// its uncalibrated accelerometer (in g on an iPhone that did not standardise, `turn`).
fn logger_acceleration(
    zip: &mut Archive,
    logger: &[&'static Layout],
    gravity: Option<&Rows>,
    turn: bool,
    export: &mut ExportRead,
) -> Result<(Rows, &'static str), InvalidInput> {
    if let Some(rows) = zip.rows("TotalAcceleration.csv", logger, true)? {
        return Ok((rows, "TotalAcceleration.csv"));
    }
    if let (Some(gravity), true) = (gravity, zip.find("Accelerometer.csv").is_some()) {
        let mut rows = zip
            .rows("Accelerometer.csv", logger, true)?
            .expect("found above");
        let g = at_times(&gravity.t, &gravity.acc, &rows.t)
            .map_err(|m| in_file("Gravity.csv", problem(None, None, m)))?;
        for (a, g) in rows.acc.iter_mut().zip(&g) {
            *a += g;
        }
        export.notes.push("the phone's movement readings and its gravity readings were added together (Sensor Logger exports them apart)".to_string());
        return Ok((rows, "Accelerometer.csv"));
    }
    if let Some(mut rows) = zip.rows("AccelerometerUncalibrated.csv", logger, true)? {
        export.notes.push("the uncalibrated accelerometer was read: the zip has neither `TotalAcceleration.csv` nor `Accelerometer.csv` with `Gravity.csv`".to_string());
        if turn {
            for a in &mut rows.acc {
                *a *= STANDARD_GRAVITY_M_S2;
            }
            export.notes.push("the iPhone's uncalibrated readings, in g as Sensor Logger writes them without \"Standardise Units & Frames\", were turned to m/s²".to_string());
        }
        return Ok((rows, "AccelerometerUncalibrated.csv"));
    }
    Err(problem(None, None, "this export has gravity removed: the zip has Sensor Logger's `Accelerometer.csv` (the acceleration without gravity) but no `Gravity.csv` to add back to it, no `TotalAcceleration.csv` and no `AccelerometerUncalibrated.csv`; the measurement needs gravity in the readings: record again with the gravity sensor (or the total or uncalibrated acceleration) on, and upload the zip of the whole recording".to_string()))
}

/// The platform in `Metadata.csv` (a header line, then one line of values), and whether
/// "Standardise Units & Frames" was on (a column whose name starts `standardi`, true).
fn metadata(bytes: &[u8]) -> (Option<Platform>, bool) {
    let text = String::from_utf8_lossy(bytes);
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let (Some(head), Some(values)) = (lines.next(), lines.next()) else {
        return (None, false);
    };
    let names = super::cells(head, ',');
    let values = super::cells(values, ',');
    let value = |wanted: &dyn Fn(&str) -> bool| {
        names
            .iter()
            .position(|n| wanted(&n.to_ascii_lowercase()))
            .and_then(|i| values.get(i))
            .map(|v| v.to_ascii_lowercase())
    };
    let platform = match value(&|n| n == "platform").as_deref() {
        Some("ios") => Some(Platform::Ios),
        Some("android") => Some(Platform::Android),
        _ => None,
    };
    let standardised = value(&|n| n.starts_with("standardi"))
        .is_some_and(|v| matches!(v.as_str(), "true" | "1" | "yes" | "on"));
    (platform, standardised)
}

/// Another sensor's readings (at times `t`) at the times `at`, linearly interpolated; an
/// error when its times do not cover the recording (a sensor started late or stopped early
/// by more than a reading or two) or go backwards.
fn at_times(t: &[f64], v: &[Vec3], at: &[f64]) -> Result<Vec<Vec3>, String> {
    if t.len() < 2 {
        return Err(
            "fewer than two readings: export the recording with this sensor on throughout"
                .to_string(),
        );
    }
    if let Some(i) = (1..t.len()).find(|&i| t[i] <= t[i - 1]) {
        return Err(format!("time goes backwards or stands still at line {} ({:.6} s after {:.6} s): export the recording again", i + 2, t[i], t[i - 1]));
    }
    let step = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    let (first, last) = (
        at.first().copied().unwrap_or(0.0),
        at.last().copied().unwrap_or(0.0),
    );
    if t[0] > first + 2.0 * step || t[t.len() - 1] < last - 2.0 * step {
        return Err(format!(
            "its readings run from {:.3} s to {:.3} s, but the acceleration's from {first:.3} s to {last:.3} s: record all sensors together",
            t[0], t[t.len() - 1]
        ));
    }
    Ok(super::interpolate(t, v, at.iter().copied()))
}

#[cfg(test)]
mod tests;
