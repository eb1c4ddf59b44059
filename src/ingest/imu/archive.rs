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
    /// [`super::find_header`]'s); its problems say which file.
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
mod tests {
    use std::io::{Cursor, Write};

    use super::*;

    /// A zip of `files` (name, text), deflated as the apps do.
    fn zip_of(files: &[(&str, &str)]) -> Vec<u8> {
        let mut w = zip::ZipWriter::new(Cursor::new(Vec::new()));
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        for (name, text) in files {
            w.start_file(*name, options).unwrap();
            w.write_all(text.as_bytes()).unwrap();
        }
        w.finish().unwrap().into_inner()
    }

    /// `n` readings of Sensor Logger's layout at 100 Hz from `t0`: `f(t)` gives x, y, z.
    fn logger(n: usize, t0: f64, f: impl Fn(f64) -> [f64; 3]) -> String {
        let mut out = "time,seconds_elapsed,z,y,x\n".to_string();
        for i in 0..n {
            let t = t0 + i as f64 / 100.0;
            let [x, y, z] = f(t);
            out.push_str(&format!(
                "{},{t},{z},{y},{x}\n",
                1_700_000_000_000_000_000u64 + (t * 1e9) as u64
            ));
        }
        out
    }

    #[test]
    fn phyphox_zip_reads_its_raw_data_and_a_mismatched_name_is_refused() {
        let mut csv = "\"Time (s)\",\"Acceleration x (m/s^2)\",\"Acceleration y (m/s^2)\",\"Acceleration z (m/s^2)\",\"Absolute acceleration (m/s^2)\"\n".to_string();
        for i in 0..500 {
            csv.push_str(&format!(
                "{:.9E},1.0E-1,2.0E-1,9.8E0,9.8E0\n",
                i as f64 / 100.0
            ));
        }
        let zip = zip_of(&[
            ("Raw Data.csv", &csv),
            ("meta/device.csv", "property,value\n"),
            ("meta/time.csv", "event,experiment time\n"),
        ]);
        assert!(is_zip(&zip));
        let file = super::super::parse(&zip, None).expect("phyphox zip");
        assert_eq!(file.format, ImuFormat::Phyphox);
        assert_eq!(file.export.files, vec!["Raw Data.csv"]);
        assert!(
            (file.recording.fs_hz - 100.0).abs() < 0.01 && file.recording.acc.len() >= 499,
            "{} readings",
            file.recording.acc.len()
        );
        assert!((file.recording.acc[7].y - 0.2).abs() < 1e-12);
        let e = super::super::parse(&zip, Some(ImuFormat::XsensDot)).unwrap_err();
        assert_eq!(e.problems[0].field.as_deref(), Some("imu_format"), "{e}");
    }

    #[test]
    fn sensor_loggers_two_files_are_added_on_one_time_base_and_an_iphone_turned() {
        // Android-convention truth: gravity +9.81 along z, the motion along x; the gravity
        // channel starts 3 ms later at its own rate, as a second sensor does.
        let user = logger(1000, 0.0, |t| [0.5 * (3.0 * t).sin(), 0.0, 0.0]);
        let gravity = logger(1000, 0.003, |_| [0.0, 0.0, 9.81]);
        let gyro = logger(1000, 0.001, |t| [0.1 * t, 0.0, 0.0]);
        for (platform, standardise, sign) in [
            ("android", "", 1.0),
            ("iOS", "false", -1.0),
            ("iOS", "true", 1.0),
        ] {
            let meta = format!("version,device name,recording time,platform,standardisation\n3,phone,2026-12-16_10-00-00,{platform},{standardise}\n");
            // The platform's own signs in the files.
            let flip = |text: &str| {
                if sign < 0.0 {
                    negate(text)
                } else {
                    text.to_string()
                }
            };
            let zip = zip_of(&[
                ("2026-12-16_10-00-00/Accelerometer.csv", &flip(&user)),
                ("2026-12-16_10-00-00/Gravity.csv", &flip(&gravity)),
                ("2026-12-16_10-00-00/Gyroscope.csv", &gyro),
                ("2026-12-16_10-00-00/Metadata.csv", &meta),
                (
                    "2026-12-16_10-00-00/Location.csv",
                    "time,seconds_elapsed,latitude\n",
                ),
            ]);
            let file =
                super::super::parse(&zip, None).unwrap_or_else(|e| panic!("{platform}: {e}"));
            assert_eq!(file.format, ImuFormat::SensorLogger);
            assert_eq!(
                file.export.files,
                vec!["Accelerometer.csv", "Gravity.csv", "Gyroscope.csv"]
            );
            let expected = if platform == "android" {
                Platform::Android
            } else {
                Platform::Ios
            };
            assert_eq!(file.export.platform, Some(expected));
            assert_eq!(
                file.export.notes.len(),
                if sign < 0.0 { 2 } else { 1 },
                "{:?}",
                file.export.notes
            );
            let rec = &file.recording;
            for k in [10, 500, 990] {
                let t = k as f64 / 100.0;
                let a = rec.acc[k];
                assert!(
                    (a.z - 9.81).abs() < 1e-9 && (a.x - 0.5 * (3.0 * t).sin()).abs() < 1e-9,
                    "{platform} {k}: {a:?}"
                );
                let g = rec.gravity.as_ref().expect("gravity channel")[k];
                assert!((g.z - 9.81).abs() < 1e-9, "{platform}: {g:?}");
                let w = rec.gyro.as_ref().expect("gyroscope")[k];
                assert!(
                    (w.x - 0.1 * t).abs() < 1e-9,
                    "{platform} {k}: {w:?} (the gyroscope keeps its sign)"
                );
            }
        }
    }

    /// Every value after the two time columns negated (the other platform's signs).
    fn negate(text: &str) -> String {
        text.lines()
            .enumerate()
            .map(|(i, line)| {
                if i == 0 {
                    return line.to_string() + "\n";
                }
                let cells: Vec<String> = line
                    .split(',')
                    .enumerate()
                    .map(|(j, c)| {
                        if j < 2 {
                            c.to_string()
                        } else {
                            format!("{}", -c.parse::<f64>().unwrap())
                        }
                    })
                    .collect();
                cells.join(",") + "\n"
            })
            .collect()
    }

    #[test]
    fn a_zip_without_the_files_or_with_bad_ones_is_refused_naming_them() {
        let e = super::super::parse(&zip_of(&[("notes.txt", "hello")]), None).unwrap_err();
        assert!(
            e.to_string().contains("Raw Data.csv") && e.to_string().contains("notes.txt"),
            "{e}"
        );
        let user = logger(500, 0.0, |_| [0.0, 0.0, 0.0]);
        let e = super::super::parse(&zip_of(&[("Accelerometer.csv", &user)]), None).unwrap_err();
        assert!(e.to_string().contains("Gravity.csv"), "{e}");
        // A gravity channel that stops half-way.
        let short = logger(250, 0.0, |_| [0.0, 0.0, 9.81]);
        let e = super::super::parse(
            &zip_of(&[("Accelerometer.csv", &user), ("Gravity.csv", &short)]),
            None,
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("in `Gravity.csv` of the zip")
                && e.to_string().contains("together"),
            "{e}"
        );
        // A word among the numbers names the file, line and column.
        let bad = "time,seconds_elapsed,z,y,x\n1,0,9.8,0,0\n2,0.01,nine,0,0\n";
        let e = super::super::parse(&zip_of(&[("TotalAcceleration.csv", bad)]), None).unwrap_err();
        assert_eq!(
            (e.problems[0].line, e.problems[0].column.as_deref()),
            (Some(3), Some("z")),
            "{e}"
        );
        assert!(e.to_string().contains("TotalAcceleration.csv"), "{e}");
        // Not a zip after its first bytes.
        let e = super::super::parse(b"PK\x03\x04 and then nothing of a zip", None).unwrap_err();
        assert!(e.to_string().contains("zip could not be read"), "{e}");
    }

    /// A zip of `files`: each a header line, then `blank_mib` MiB of empty lines (which
    /// read as no readings, so only the bounds stop them), deflated about a thousandfold.
    fn blanks_zip(files: &[(&str, u64)]) -> Vec<u8> {
        let mut w = zip::ZipWriter::new(Cursor::new(Vec::new()));
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        let block = vec![b'\n'; 1 << 20];
        for (name, blank_mib) in files {
            w.start_file(*name, options).unwrap();
            w.write_all(b"time,seconds_elapsed,z,y,x\n").unwrap();
            for _ in 0..*blank_mib {
                w.write_all(&block).unwrap();
            }
        }
        w.finish().unwrap().into_inner()
    }

    #[test]
    fn a_file_that_unpacks_beyond_the_bound_is_refused_unread() {
        let zip = blanks_zip(&[("TotalAcceleration.csv", (MAX_ENTRY_BYTES >> 20) + 1)]);
        assert!(
            zip.len() < crate::ingest::MAX_UPLOAD_BYTES,
            "{} bytes",
            zip.len()
        );
        let e = super::super::parse(&zip, None).unwrap_err();
        assert!(
            e.to_string()
                .contains("`TotalAcceleration.csv` in the zip unpacks to more than 128 MiB"),
            "{e}"
        );
    }

    #[test]
    fn files_each_under_the_bound_are_refused_once_their_sum_passes_the_bound_of_the_upload() {
        // Three of Sensor Logger's files of 100 MiB each: each under the 128 MiB of one file,
        // 300 MiB together. Read in the order gravity, acceleration, gyroscope, the sum
        // passes the 256 MiB of one upload in the third.
        let each = 100;
        assert!(
            each << 20 < MAX_ENTRY_BYTES
                && 3 * (each << 20) > MAX_UNPACKED_BYTES
                && 2 * (each << 20) < MAX_UNPACKED_BYTES
        );
        let zip = blanks_zip(&[
            ("TotalAcceleration.csv", each),
            ("Gravity.csv", each),
            ("Gyroscope.csv", each),
        ]);
        let e = super::super::parse(&zip, None).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("unpack to more than 256 MiB together")
                && text.contains("in `Gyroscope.csv`"),
            "{e}"
        );
        // Two of them fit, and the reading goes on to the next problem (no readings).
        let zip = blanks_zip(&[("TotalAcceleration.csv", each), ("Gravity.csv", each)]);
        let e = super::super::parse(&zip, None).unwrap_err();
        assert!(!e.to_string().contains("MiB"), "{e}");
    }

    /// `n` readings of phyphox's layout `head` at 100 Hz from `t0`: `f(t)` gives x, y, z.
    fn phyphox_csv(head: &str, n: usize, t0: f64, f: impl Fn(f64) -> [f64; 3]) -> String {
        let mut out = format!("{head}\n");
        for i in 0..n {
            let t = t0 + i as f64 / 100.0;
            let [x, y, z] = f(t);
            out.push_str(&format!("{t:.9E},{x:.9E},{y:.9E},{z:.9E}\n"));
        }
        out
    }

    const IOS_ACC: &str = "\"Time (s)\",\"X (m/s^2)\",\"Y (m/s^2)\",\"Z (m/s^2)\"";
    const IOS_GYRO: &str = "\"Time (s)\",\"X (rad/s)\",\"Y (rad/s)\",\"Z (rad/s)\"";
    const META: [(&str, &str); 2] = [
        ("meta/device.csv", "\"property\",\"value\"\n"),
        (
            "meta/time.csv",
            "\"event\",\"experiment time\",\"system time\",\"system time text\"\n",
        ),
    ];

    #[test]
    fn a_phyphox_zip_of_sensors_reads_its_accelerometer_and_its_gyroscope_on_the_accelerometers_times(
    ) {
        // The gyroscope ticks on its own: 5 ms later, and a reading shorter at the end.
        let acc = phyphox_csv(IOS_ACC, 1000, 0.0, |t| [0.3 * (2.0 * t).sin(), 0.0, 9.81]);
        let gyro = phyphox_csv(IOS_GYRO, 998, 0.005, |t| [0.1 * t, -0.2 * t, 0.0]);
        let zip = zip_of(&[
            ("Accelerometer.csv", &acc),
            ("Gyroscope.csv", &gyro),
            ("Magnetometer.csv", "\"Time (s)\"\n"),
            META[0],
            META[1],
        ]);
        let file = super::super::parse(&zip, None).expect("phyphox's sensors");
        assert_eq!(
            (file.format, file.export.files.clone()),
            (
                ImuFormat::Phyphox,
                vec!["Accelerometer.csv".to_string(), "Gyroscope.csv".to_string()]
            )
        );
        let g = file.recording.gyro.as_ref().expect("the gyroscope");
        for k in [10, 500, 990] {
            // Linear in time, so the interpolation onto the accelerometer's times is exact.
            let t = k as f64 / 100.0;
            assert!(
                (g[k].x - 0.1 * t).abs() < 1e-9 && (g[k].y + 0.2 * t).abs() < 1e-9,
                "{k}: {:?}",
                g[k]
            );
            assert!(
                (file.recording.acc[k].x - 0.3 * (2.0 * t).sin()).abs() < 1e-8,
                "{k}"
            );
        }
        // A gyroscope that stopped half-way is named.
        let short = phyphox_csv(IOS_GYRO, 500, 0.0, |_| [0.0; 3]);
        let zip = zip_of(&[
            ("Accelerometer.csv", &acc),
            ("Gyroscope.csv", &short),
            META[1],
        ]);
        let e = super::super::parse(&zip, None).unwrap_err();
        assert!(
            e.to_string().contains("in `Gyroscope.csv` of the zip"),
            "{e}"
        );
    }

    #[test]
    fn phyphox_zips_without_gravity_are_refused_saying_so() {
        // An experiment built with the linear accelerometer only (iOS names its file so);
        // the ready-made "Linear Acceleration" experiment's `Raw Data.csv`.
        let linear = phyphox_csv(IOS_ACC, 500, 0.0, |t| [0.0, 0.0, (3.0 * t).sin()]);
        let raw = "\"Time (s)\",\"Linear Acceleration x (m/s^2)\",\"Linear Acceleration y (m/s^2)\",\"Linear Acceleration z (m/s^2)\",\"Absolute acceleration (m/s^2)\"\n0,0,0,0,0\n";
        for zip in [
            zip_of(&[("Linear Accelerometer.csv", &linear), META[0]]),
            zip_of(&[("Raw Data.csv", raw), META[0]]),
        ] {
            let e = super::super::parse(&zip, None).unwrap_err();
            assert!(
                e.to_string().contains("this export has gravity removed")
                    && e.to_string().contains("Acceleration with g"),
                "{e}"
            );
        }
    }

    #[test]
    fn sensor_loggers_uncalibrated_accelerometer_is_read_when_nothing_better_is_in_the_zip() {
        // An iPhone without "Standardise Units & Frames": in g, with iOS's signs (-1 g along
        // z at rest). The Android-convention truth: +9.81 m/s² along z, motion along x.
        let g0 = crate::model::STANDARD_GRAVITY_M_S2;
        let ios = logger(1000, 0.0, |t| [-0.05 * (3.0 * t).sin(), 0.0, -1.0]);
        let gyro = logger(1000, 0.002, |t| [0.1 * t, 0.0, 0.0]);
        let meta = "version,device name,recording time,platform,standardisation\n3,phone,2026-12-16_10-00-00,ios,false\n";
        let zip = zip_of(&[
            ("rec/AccelerometerUncalibrated.csv", &ios),
            ("rec/GyroscopeUncalibrated.csv", &gyro),
            ("rec/Metadata.csv", meta),
            ("rec/Accelerometer.csv", &logger(1000, 0.0, |_| [0.0; 3])),
        ]);
        let file = super::super::parse(&zip, None).expect("the uncalibrated accelerometer");
        assert_eq!(
            file.export.files,
            vec!["AccelerometerUncalibrated.csv", "GyroscopeUncalibrated.csv"]
        );
        assert_eq!(file.export.notes.len(), 3, "{:?}", file.export.notes);
        for k in [10, 500] {
            let t = k as f64 / 100.0;
            let a = file.recording.acc[k];
            assert!(
                (a.z - g0).abs() < 1e-9 && (a.x - 0.05 * g0 * (3.0 * t).sin()).abs() < 1e-9,
                "{k}: {a:?}"
            );
            assert!(
                (file.recording.gyro.as_ref().expect("gyroscope")[k].x - 0.1 * t).abs() < 1e-9,
                "{k}"
            );
        }
        // Android writes it in m/s² with its own signs: read as it is.
        let android = logger(1000, 0.0, |_| [0.0, 0.0, 9.81]);
        let meta = meta.replace(",ios,false", ",android,");
        let file = super::super::parse(
            &zip_of(&[
                ("AccelerometerUncalibrated.csv", &android),
                ("Metadata.csv", &meta),
            ]),
            None,
        )
        .expect("Android");
        assert!(
            (file.recording.acc[5].z - 9.81).abs() < 1e-9 && file.export.notes.len() == 1,
            "{:?}",
            file.export.notes
        );
        // `Accelerometer.csv` alone has gravity removed.
        let e = super::super::parse(
            &zip_of(&[("Accelerometer.csv", &logger(500, 0.0, |_| [0.0; 3]))]),
            None,
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("this export has gravity removed")
                && e.to_string().contains("Gravity.csv"),
            "{e}"
        );
    }
}
