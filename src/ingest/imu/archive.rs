//! The zip exports of the phone apps (docs/trial-format.md#zip-exports), from each app's
//! own documentation:
//! - **phyphox** exports an experiment as a zip holding `Raw Data.csv` (the same columns
//!   as its CSV export) and a `meta/` folder (device and time), which is not needed;
//! - **Sensor Logger** exports a recording as a zip of its folder: one CSV per sensor, each
//!   `time,seconds_elapsed,z,y,x`, and `Metadata.csv` (the platform, and on newer versions
//!   whether "Standardise Units & Frames" was on). The acceleration with gravity is
//!   `TotalAcceleration.csv`, or `Accelerometer.csv` (without gravity) plus `Gravity.csv`;
//!   `Gyroscope.csv` is rad/s.
//!
//! iOS and Android differ by a sign on all three axes of the acceleration and of gravity
//! (Sensor Logger's cross-platform notes) unless the recording standardised them to
//! Android's. An iPhone's unstandardised readings are turned to Android's convention
//! (specific force: +9.81 m/s² up at rest), so every recording reaches the analysis in one
//! convention and beside its gyroscope (whose sign the platforms share). The vertical
//! itself does not depend on it (docs/model.md#field-measurement).
//!
//! A sensor's files are matched by their name in any folder of the zip; each is read at
//! most [`MAX_ENTRY_BYTES`] far, whatever its header claims, so a zip bomb is refused
//! rather than unpacked.

use std::io::{Cursor, Read};

use super::{finish, problem, read_rows, ExportRead, ImuFile, ImuFormat, Platform, Rows};
use crate::ingest::MAX_UPLOAD_BYTES;
use crate::model::imu::Vec3;
use crate::problem::InvalidInput;

/// The most a file inside a zip may unpack to, bytes: four uploads' worth (a CSV packs to
/// about a quarter of its size, so a whole upload of one still fits).
pub const MAX_ENTRY_BYTES: u64 = 4 * MAX_UPLOAD_BYTES as u64;

/// Whether the bytes are a zip (a local file header, or the end record of an empty zip).
pub fn is_zip(bytes: &[u8]) -> bool {
    bytes.starts_with(b"PK\x03\x04") || bytes.starts_with(b"PK\x05\x06")
}

/// The entries of a zip by their file name (the part after the last `/`).
struct Archive<'a> {
    zip: zip::ZipArchive<Cursor<&'a [u8]>>,
    /// (file name, index) of each file that is not a folder.
    files: Vec<(String, usize)>,
}

impl<'a> Archive<'a> {
    fn open(bytes: &'a [u8]) -> Result<Archive<'a>, InvalidInput> {
        let zip = zip::ZipArchive::new(Cursor::new(bytes)).map_err(|e| {
            problem(None, None, format!("the zip could not be read ({e}): upload the app's export as it is, or its CSV"))
        })?;
        let files = (0..zip.len())
            .filter_map(|i| {
                let name = zip.name_for_index(i)?;
                if name.ends_with('/') {
                    return None;
                }
                let base = name.rsplit(['/', '\\']).next().unwrap_or(name);
                Some((base.to_string(), i))
            })
            .collect();
        Ok(Archive { zip, files })
    }

    /// The index of the file called `name` (case aside), in any folder, if the zip has one.
    fn find(&self, name: &str) -> Option<usize> {
        self.files.iter().find(|(base, _)| base.eq_ignore_ascii_case(name)).map(|&(_, i)| i)
    }

    /// The bytes of file `index`, at most [`MAX_ENTRY_BYTES`] of them.
    fn read(&mut self, index: usize, name: &str) -> Result<Vec<u8>, InvalidInput> {
        let unreadable = |e: &dyn std::fmt::Display| {
            problem(None, None, format!("`{name}` in the zip could not be unpacked ({e}): export the recording again"))
        };
        let file = self.zip.by_index(index).map_err(|e| unreadable(&e))?;
        let mut out = Vec::new();
        file.take(MAX_ENTRY_BYTES + 1).read_to_end(&mut out).map_err(|e| unreadable(&e))?;
        if out.len() as u64 > MAX_ENTRY_BYTES {
            return Err(problem(None, None, format!("`{name}` in the zip unpacks to more than {} MiB: upload a recording of a few minutes", MAX_ENTRY_BYTES >> 20)));
        }
        Ok(out)
    }

    /// The rows of the CSV called `name`, read as `format`; its problems say which file.
    fn rows(&mut self, name: &str, format: ImuFormat) -> Result<Option<Rows>, InvalidInput> {
        let Some(index) = self.find(name) else { return Ok(None) };
        let bytes = self.read(index, name)?;
        read_rows(&bytes, Some(format)).map(Some).map_err(|e| in_file(name, e))
    }

    fn names(&self) -> String {
        let mut names: Vec<&str> = self.files.iter().map(|(n, _)| n.as_str()).take(12).collect();
        if names.is_empty() {
            names.push("nothing");
        }
        names.join(", ")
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
    let app = if zip.find("Raw Data.csv").is_some() {
        ImuFormat::Phyphox
    } else if ["TotalAcceleration.csv", "Accelerometer.csv"].iter().any(|n| zip.find(n).is_some()) {
        ImuFormat::SensorLogger
    } else {
        return Err(problem(None, None, format!(
            "the zip holds neither phyphox's `Raw Data.csv` nor Sensor Logger's `TotalAcceleration.csv` or `Accelerometer.csv` (it holds {}): upload the export of phyphox's \"Acceleration with g\" or of a Sensor Logger recording with its accelerometer on",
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
        ImuFormat::Phyphox => {
            let rows = zip.rows("Raw Data.csv", ImuFormat::Phyphox)?.expect("found above");
            let export = ExportRead { files: vec!["Raw Data.csv".to_string()], ..ExportRead::default() };
            finish(rows, None, export).map_err(|e| in_file("Raw Data.csv", e))
        }
        _ => sensor_logger(&mut zip),
    }
}

/// Sensor Logger's folder: the acceleration with gravity (one file or two), its gravity
/// channel and gyroscope when recorded, turned to Android's convention when an iPhone did
/// not standardise it.
fn sensor_logger(zip: &mut Archive) -> Result<ImuFile, InvalidInput> {
    let format = ImuFormat::SensorLogger;
    let (platform, standardised) = match zip.find("Metadata.csv") {
        Some(i) => metadata(&zip.read(i, "Metadata.csv")?),
        None => (None, false),
    };
    let gravity = zip.rows("Gravity.csv", format)?;
    let gyro = zip.rows("Gyroscope.csv", format)?;
    let mut export = ExportRead { platform, ..ExportRead::default() };
    let (mut rows, main) = match zip.rows("TotalAcceleration.csv", format)? {
        Some(rows) => (rows, "TotalAcceleration.csv"),
        None => {
            let user = zip.rows("Accelerometer.csv", format)?.expect("found by parse");
            let Some(gravity) = &gravity else {
                return Err(problem(None, None, "the zip has `Accelerometer.csv` (acceleration without gravity) but no `Gravity.csv` to add to it: turn on the gravity sensor in Sensor Logger, or its total acceleration".to_string()));
            };
            let mut rows = user;
            let g = at_times(&gravity.t, &gravity.acc, &rows.t).map_err(|m| in_file("Gravity.csv", problem(None, None, m)))?;
            for (a, g) in rows.acc.iter_mut().zip(&g) {
                *a += g;
            }
            export.notes.push("the phone's movement readings and its gravity readings were added together (Sensor Logger exports them apart)".to_string());
            (rows, "Accelerometer.csv")
        }
    };
    export.files.push(main.to_string());
    let gravity_on_t = match &gravity {
        Some(g) => {
            export.files.push("Gravity.csv".to_string());
            Some(at_times(&g.t, &g.acc, &rows.t).map_err(|m| in_file("Gravity.csv", problem(None, None, m)))?)
        }
        None => None,
    };
    if let Some(g) = &gyro {
        export.files.push("Gyroscope.csv".to_string());
        rows.gyro = Some(at_times(&g.t, &g.acc, &rows.t).map_err(|m| in_file("Gyroscope.csv", problem(None, None, m)))?);
    }
    let mut gravity_on_t = gravity_on_t;
    if platform == Some(Platform::Ios) && !standardised {
        for a in rows.acc.iter_mut().chain(gravity_on_t.iter_mut().flatten()) {
            *a = -*a;
        }
        export.notes.push("the iPhone's readings (recorded without Sensor Logger's \"Standardise Units & Frames\") were turned to the signs an Android phone gives".to_string());
    }
    finish(rows, gravity_on_t, export).map_err(|e| in_file(main, e))
}

/// The platform in `Metadata.csv` (a header line, then one line of values), and whether
/// "Standardise Units & Frames" was on (a column whose name starts `standardi`, true).
fn metadata(bytes: &[u8]) -> (Option<Platform>, bool) {
    let text = String::from_utf8_lossy(bytes);
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let (Some(head), Some(values)) = (lines.next(), lines.next()) else { return (None, false) };
    let names = super::cells(head, ',');
    let values = super::cells(values, ',');
    let value = |wanted: &dyn Fn(&str) -> bool| {
        names.iter().position(|n| wanted(&n.to_ascii_lowercase())).and_then(|i| values.get(i)).map(|v| v.to_ascii_lowercase())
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
        return Err("fewer than two readings: export the recording with this sensor on throughout".to_string());
    }
    if let Some(i) = (1..t.len()).find(|&i| t[i] <= t[i - 1]) {
        return Err(format!("time goes backwards or stands still at line {} ({:.6} s after {:.6} s): export the recording again", i + 2, t[i], t[i - 1]));
    }
    let step = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    let (first, last) = (at.first().copied().unwrap_or(0.0), at.last().copied().unwrap_or(0.0));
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
    use std::io::Write;

    use super::*;

    /// A zip of `files` (name, text), deflated as the apps do.
    fn zip_of(files: &[(&str, &str)]) -> Vec<u8> {
        let mut w = zip::ZipWriter::new(Cursor::new(Vec::new()));
        let options = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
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
            out.push_str(&format!("{},{t},{z},{y},{x}\n", 1_700_000_000_000_000_000u64 + (t * 1e9) as u64));
        }
        out
    }

    #[test]
    fn phyphox_zip_reads_its_raw_data_and_a_mismatched_name_is_refused() {
        let mut csv = "\"Time (s)\",\"Acceleration x (m/s^2)\",\"Acceleration y (m/s^2)\",\"Acceleration z (m/s^2)\",\"Absolute acceleration (m/s^2)\"\n".to_string();
        for i in 0..500 {
            csv.push_str(&format!("{:.9E},1.0E-1,2.0E-1,9.8E0,9.8E0\n", i as f64 / 100.0));
        }
        let zip = zip_of(&[("Raw Data.csv", &csv), ("meta/device.csv", "property,value\n"), ("meta/time.csv", "event,experiment time\n")]);
        assert!(is_zip(&zip));
        let file = super::super::parse(&zip, None).expect("phyphox zip");
        assert_eq!(file.format, ImuFormat::Phyphox);
        assert_eq!(file.export.files, vec!["Raw Data.csv"]);
        assert!((file.recording.fs_hz - 100.0).abs() < 0.01 && file.recording.acc.len() >= 499, "{} readings", file.recording.acc.len());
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
        for (platform, standardise, sign) in [("android", "", 1.0), ("iOS", "false", -1.0), ("iOS", "true", 1.0)] {
            let meta = format!("version,device name,recording time,platform,standardisation\n3,phone,2026-12-16_10-00-00,{platform},{standardise}\n");
            // The platform's own signs in the files.
            let flip = |text: &str| if sign < 0.0 { negate(text) } else { text.to_string() };
            let zip = zip_of(&[
                ("2026-12-16_10-00-00/Accelerometer.csv", &flip(&user)),
                ("2026-12-16_10-00-00/Gravity.csv", &flip(&gravity)),
                ("2026-12-16_10-00-00/Gyroscope.csv", &gyro),
                ("2026-12-16_10-00-00/Metadata.csv", &meta),
                ("2026-12-16_10-00-00/Location.csv", "time,seconds_elapsed,latitude\n"),
            ]);
            let file = super::super::parse(&zip, None).unwrap_or_else(|e| panic!("{platform}: {e}"));
            assert_eq!(file.format, ImuFormat::SensorLogger);
            assert_eq!(file.export.files, vec!["Accelerometer.csv", "Gravity.csv", "Gyroscope.csv"]);
            let expected = if platform == "android" { Platform::Android } else { Platform::Ios };
            assert_eq!(file.export.platform, Some(expected));
            assert_eq!(file.export.notes.len(), if sign < 0.0 { 2 } else { 1 }, "{:?}", file.export.notes);
            let rec = &file.recording;
            for k in [10, 500, 990] {
                let t = k as f64 / 100.0;
                let a = rec.acc[k];
                assert!((a.z - 9.81).abs() < 1e-9 && (a.x - 0.5 * (3.0 * t).sin()).abs() < 1e-9, "{platform} {k}: {a:?}");
                let g = rec.gravity.as_ref().expect("gravity channel")[k];
                assert!((g.z - 9.81).abs() < 1e-9, "{platform}: {g:?}");
                let w = rec.gyro.as_ref().expect("gyroscope")[k];
                assert!((w.x - 0.1 * t).abs() < 1e-9, "{platform} {k}: {w:?} (the gyroscope keeps its sign)");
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
                    .map(|(j, c)| if j < 2 { c.to_string() } else { format!("{}", -c.parse::<f64>().unwrap()) })
                    .collect();
                cells.join(",") + "\n"
            })
            .collect()
    }

    #[test]
    fn a_zip_without_the_files_or_with_bad_ones_is_refused_naming_them() {
        let e = super::super::parse(&zip_of(&[("notes.txt", "hello")]), None).unwrap_err();
        assert!(e.to_string().contains("Raw Data.csv") && e.to_string().contains("notes.txt"), "{e}");
        let user = logger(500, 0.0, |_| [0.0, 0.0, 0.0]);
        let e = super::super::parse(&zip_of(&[("Accelerometer.csv", &user)]), None).unwrap_err();
        assert!(e.to_string().contains("Gravity.csv"), "{e}");
        // A gravity channel that stops half-way.
        let short = logger(250, 0.0, |_| [0.0, 0.0, 9.81]);
        let e = super::super::parse(&zip_of(&[("Accelerometer.csv", &user), ("Gravity.csv", &short)]), None).unwrap_err();
        assert!(e.to_string().contains("in `Gravity.csv` of the zip") && e.to_string().contains("together"), "{e}");
        // A word among the numbers names the file, line and column.
        let bad = "time,seconds_elapsed,z,y,x\n1,0,9.8,0,0\n2,0.01,nine,0,0\n";
        let e = super::super::parse(&zip_of(&[("TotalAcceleration.csv", bad)]), None).unwrap_err();
        assert_eq!((e.problems[0].line, e.problems[0].column.as_deref()), (Some(3), Some("z")), "{e}");
        assert!(e.to_string().contains("TotalAcceleration.csv"), "{e}");
        // Not a zip after its first bytes.
        let e = super::super::parse(b"PK\x03\x04 and then nothing of a zip", None).unwrap_err();
        assert!(e.to_string().contains("zip could not be read"), "{e}");
    }

    #[test]
    fn a_file_that_unpacks_beyond_the_bound_is_refused_unread() {
        // Zeros deflate about a thousandfold: a small zip of a file over the bound.
        let mut w = zip::ZipWriter::new(Cursor::new(Vec::new()));
        let options = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
        w.start_file("TotalAcceleration.csv", options).unwrap();
        let block = vec![b'0'; 1 << 20];
        for _ in 0..(MAX_ENTRY_BYTES >> 20) + 1 {
            w.write_all(&block).unwrap();
        }
        let zip = w.finish().unwrap().into_inner();
        assert!(zip.len() < MAX_UPLOAD_BYTES, "{} bytes", zip.len());
        let e = super::super::parse(&zip, None).unwrap_err();
        assert!(e.to_string().contains("unpacks to more than"), "{e}");
    }
}
