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

pub mod archive;
mod layout;
mod metadata;
mod stream;

pub use metadata::{imu_metadata, ImuMetadata, Placement, IMU_METADATA_FIELDS};

use crate::model::imu::{Recording, Vec3, MIN_RATE_HZ};
use crate::problem::{InvalidInput, Problem};
use layout::{Clock, Fits, Layout};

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

/// One line split on `delimiter`, each cell trimmed of spaces and quotes.
fn cells(line: &str, delimiter: char) -> Vec<String> {
    split(line, delimiter).map(str::to_string).collect()
}

/// The cells of a line, trimmed of spaces and quotes, without copying them.
fn split(line: &str, delimiter: char) -> impl Iterator<Item = &str> {
    line.split(delimiter).map(trim_cell)
}

/// A cell without the spaces and quotes around it. Most cells have none, and are returned
/// after looking at their two ends.
fn trim_cell(cell: &str) -> &str {
    let b = cell.as_bytes();
    let plain = |c: u8| c != b'"' && !c.is_ascii_whitespace();
    match (b.first(), b.last()) {
        (Some(&f), Some(&l)) if plain(f) && plain(l) => cell,
        _ => cell.trim().trim_matches('"').trim(),
    }
}

/// The header line (index), its delimiter, the layout it matched, the columns' positions
/// (time, then the three axes) and the gyroscope's, when the file has one, and the time
/// column's unit: seconds a unit, and the period after which it wraps, s.
struct Header {
    index: usize,
    delimiter: char,
    layout: &'static Layout,
    positions: [usize; 4],
    gyro: Option<[usize; 3]>,
    time_scale: f64,
    wrap_s: Option<f64>,
}

/// The acceleration layouts a file may be read with: `named`'s, or all of them.
fn candidates(named: Option<ImuFormat>) -> Vec<&'static Layout> {
    layout::LAYOUTS
        .iter()
        .filter(|l| named.is_none_or(|n| n.admits(l.format)))
        .collect()
}

/// The header among the first lines: the first line that holds one of the `wanted`
/// layouts' columns. With `refuse`, a line that holds columns refused by name (gravity
/// removed, a gyroscope alone) is answered with the reason.
fn find_header(
    lines: &[&str],
    wanted: &[&'static Layout],
    refuse: bool,
) -> Result<Header, InvalidInput> {
    for (index, line) in lines.iter().enumerate().take(HEADER_LINES) {
        for delimiter in [',', '\t', ';'] {
            let names = cells(line, delimiter);
            if names.len() < 4 {
                // Not split by this delimiter: no layout has fewer than four columns.
                continue;
            }
            for &layout in wanted {
                if let Some(header) = matched(layout, &names, lines, index, delimiter)? {
                    return Ok(header);
                }
            }
            let has = |columns: &[&str]| columns.iter().all(|c| names.iter().any(|n| n == c));
            if let Some(r) = layout::REFUSED.iter().find(|r| refuse && has(r.columns)) {
                return Err(problem(Some(index as u64 + 1), None, r.message.to_string()));
            }
        }
    }
    let mut expected: Vec<String> = Vec::new();
    for l in wanted {
        let columns = format!("{}, {}", l.time, l.axes.join(", "));
        if !expected.contains(&columns) {
            expected.push(columns);
        }
    }
    Err(problem(
        None,
        None,
        format!(
            "no header of a phone or IMU export was found in the first 64 lines: expected the columns {}",
            expected.join("; or ")
        ),
    ))
}

/// `layout` against the header line `names` (line `index` of `lines`, split at
/// `delimiter`): the header, when its columns are there and the lines around it fit.
fn matched(
    layout: &'static Layout,
    names: &[String],
    lines: &[&str],
    index: usize,
    delimiter: char,
) -> Result<Option<Header>, InvalidInput> {
    let at = |w: &str| names.iter().position(|n| n == w);
    let [Some(t), Some(x), Some(y), Some(z)] =
        [layout.time, layout.axes[0], layout.axes[1], layout.axes[2]].map(at)
    else {
        return Ok(None);
    };
    let mt_manager = delimiter == '\t'
        || lines[..index]
            .iter()
            .any(|l| l.trim_start().starts_with("//"));
    let fits = match layout.fits {
        Fits::Any => true,
        Fits::MtManager => mt_manager,
        Fits::NotMtManager => !mt_manager,
    };
    // MT Manager writes the `SampleTimeFine` column even when the sample time was not
    // recorded, and leaves it empty (or `NaN`): then the time is the packet counter's.
    if !fits
        || (layout.format == ImuFormat::XsensMt
            && layout.time == "SampleTimeFine"
            && !first_is_number(lines, index, delimiter, t))
    {
        return Ok(None);
    }
    let gyro = layout.gyro.and_then(|(g, _)| match g.map(at) {
        [Some(gx), Some(gy), Some(gz)] => Some([gx, gy, gz]),
        _ => None,
    });
    let (time_scale, wrap_s) = match layout.clock {
        Clock::Time { scale, wrap } => (scale, wrap.map(|w| w * scale)),
        Clock::Readings { wrap } => {
            let hz = layout::header_rate_hz(&lines[..index])
                .or_else(|| rate_from_velocity_increments(names, lines, index, delimiter));
            let Some(hz) = hz else {
                return Err(problem(
                    Some(index as u64 + 1),
                    Some("SampleTimeFine"),
                    "the readings have no times: `SampleTimeFine` is empty, no line before the columns gives the rate (such as `// Update Rate: 100.0Hz`), and there are no `VelInc_*` columns to tell it; export again from MT Manager with the sample time ticked, or with its header lines".to_string(),
                ));
            };
            (1.0 / hz, Some(wrap / hz))
        }
    };
    Ok(Some(Header {
        index,
        delimiter,
        layout,
        positions: [t, x, y, z],
        gyro,
        time_scale,
        wrap_s,
    }))
}

/// The rates an Xsens MT sensor records at, Hz.
const XSENS_RATES_HZ: [f64; 14] = [
    1.0, 2.0, 4.0, 5.0, 10.0, 20.0, 25.0, 40.0, 50.0, 60.0, 80.0, 100.0, 120.0, 200.0,
];

/// The rate of an MT Manager export without times or a rate line, from its velocity
/// increments: `VelInc` is the specific force integrated over one sample's interval, so
/// `|VelInc| / |Acc|` is that interval (exactly, but for the motion within it). The median
/// over the data lines in the file's head, taken to the nearest rate an Xsens sensor
/// records at when within 2 % of it (as real exports are: 0.0100 s at 100 Hz).
fn rate_from_velocity_increments(
    names: &[String],
    lines: &[&str],
    index: usize,
    delimiter: char,
) -> Option<f64> {
    let at = |w: &str| names.iter().position(|n| n == w);
    let columns: Vec<usize> = [
        "Acc_X", "Acc_Y", "Acc_Z", "VelInc_X", "VelInc_Y", "VelInc_Z",
    ]
    .iter()
    .map(|c| at(c))
    .collect::<Option<_>>()?;
    let mut steps: Vec<f64> = lines[index + 1..]
        .iter()
        .filter_map(|line| {
            let cells: Vec<&str> = split(line, delimiter).collect();
            let v: Vec<f64> = columns
                .iter()
                .map(|&c| cells.get(c).and_then(|x| x.parse::<f64>().ok()))
                .collect::<Option<_>>()?;
            let (acc, inc) = (
                Vec3::new(v[0], v[1], v[2]).norm(),
                Vec3::new(v[3], v[4], v[5]).norm(),
            );
            (acc > 1.0).then(|| inc / acc)
        })
        .collect();
    if steps.len() < 10 {
        return None;
    }
    let middle = steps.len() / 2;
    let hz = 1.0 / *steps.select_nth_unstable_by(middle, f64::total_cmp).1;
    XSENS_RATES_HZ
        .into_iter()
        .find(|r| (hz / r - 1.0).abs() < 0.02)
}

/// Whether the first data line after the header (line `index`) holds a number in column
/// `column`; true when no data line is among `lines`.
fn first_is_number(lines: &[&str], index: usize, delimiter: char, column: usize) -> bool {
    match lines[index + 1..].iter().find(|l| !l.trim().is_empty()) {
        Some(line) => split(line, delimiter)
            .nth(column)
            .and_then(|c| number(c, delimiter != ','))
            .is_some(),
        None => true,
    }
}

/// A number as the apps write it; `decimal_comma` when the values are separated by
/// semicolons or tabs, which phyphox offers with a comma for the decimal point.
fn number(cell: &str, decimal_comma: bool) -> Option<f64> {
    let v = if decimal_comma && cell.contains(',') {
        cell.replace(',', ".").parse::<f64>()
    } else {
        cell.parse::<f64>()
    };
    v.ok().filter(|x| x.is_finite())
}

/// The rows of one CSV as they are, before any check of their time base: times in seconds,
/// the three axes, the gyroscope's (rad/s) when the file has one.
struct Rows {
    format: ImuFormat,
    /// Index of the header line (lines after it are numbered from it).
    header_index: usize,
    t: Vec<f64>,
    acc: Vec<Vec3>,
    gyro: Option<Vec<Vec3>>,
    /// What was done to the readings on the way, in words.
    notes: Vec<String>,
}

/// Exports with this many bytes of readings or more are read in parts on several cores
/// (about 20,000 lines of an export with a gyroscope, 40,000 without).
const PARALLEL_BYTES: usize = 512 * 1024;
/// Lines a header is looked for in.
const HEADER_LINES: usize = 64;

/// How a data line of an export is read: the delimiter, which column fills which slot
/// (time, the three axes, then the gyroscope's three), and the units.
struct RowSpec {
    delimiter: u8,
    decimal_comma: bool,
    slot_of: Vec<usize>,
    slots: usize,
    names: [&'static str; 4],
    gyro_names: [&'static str; 3],
    time_scale: f64,
    gyro_scale: f64,
}

/// The readings of some lines.
struct Part {
    t: Vec<f64>,
    acc: Vec<Vec3>,
    gyro: Option<Vec<Vec3>>,
    /// The lines read, blank ones too.
    lines: usize,
}

impl RowSpec {
    fn of(header: &Header) -> RowSpec {
        let layout = header.layout;
        let names = [layout.time, layout.axes[0], layout.axes[1], layout.axes[2]];
        let (gyro_names, gyro_scale) = layout.gyro.unwrap_or((["", "", ""], 1.0));
        let mut positions: Vec<usize> = header.positions.to_vec();
        positions.extend(header.gyro.iter().flatten());
        let max_position = positions.iter().copied().max().unwrap_or(0);
        let mut slot_of = vec![usize::MAX; max_position + 1];
        for (k, &p) in positions.iter().enumerate() {
            slot_of[p] = k;
        }
        RowSpec {
            delimiter: header.delimiter as u8,
            decimal_comma: header.delimiter != ',',
            slot_of,
            slots: positions.len(),
            names,
            gyro_names,
            time_scale: header.time_scale,
            gyro_scale,
        }
    }

    /// The readings of whole lines, `bytes` at offset `at` of the file, their problems
    /// numbered from their first line (line 1).
    fn read_part(&self, bytes: &[u8], at: usize) -> Result<Part, InvalidInput> {
        self.read(utf8(bytes, at)?)
    }

    /// The readings of the whole lines `data`, numbered from 1. The delimiters are ASCII, so
    /// every cut is at a character boundary; no cell is copied.
    fn read(&self, data: &str) -> Result<Part, InvalidInput> {
        let bytes = data.as_bytes();
        // About 60 bytes a line (7 numbers): enough room for most exports without regrowing.
        let guess = bytes.len() / 48 + 1;
        let mut part = Part {
            t: Vec::with_capacity(guess),
            acc: Vec::with_capacity(guess),
            // The gyroscope's three slots follow the time's and the axes' four.
            gyro: (self.slots > 4).then(|| Vec::with_capacity(guess)),
            lines: 0,
        };
        let max_position = self.slot_of.len() - 1;
        // Held in locals, so that the search for the next cut is a loop of two compares a
        // byte (read through `self`, the delimiter was reloaded at every byte: a fifth of
        // the whole read and analysis, docs/PERFORMANCE.md).
        let (delimiter, len) = (self.delimiter, bytes.len());
        let mut wanted = [""; 7];
        let (mut at, mut column, mut from, mut line_start, mut line) = (0, 0, 0, 0, 0);
        loop {
            while at < len && bytes[at] != delimiter && bytes[at] != b'\n' {
                at += 1;
            }
            if column <= max_position {
                if let Some(&k) = self.slot_of.get(column).filter(|&&k| k != usize::MAX) {
                    wanted[k] = trim_cell(&data[from..at]);
                }
                column += 1;
            }
            let line_end = at == len || bytes[at] == b'\n';
            if line_end && at == len && line_start == len {
                // The end of the text right after a line's end: no line there.
                break;
            }
            if line_end {
                line += 1;
                if !data[line_start..at].trim().is_empty() {
                    self.push(&mut part, &wanted, line as u64)?;
                }
                (wanted, column, line_start) = ([""; 7], 0, at + 1);
            }
            if at == len {
                break;
            }
            at += 1;
            from = at;
        }
        part.lines = line;
        Ok(part)
    }

    /// The numbers of one line's wanted cells (line `line_no` of the file) into `part`.
    fn push(&self, part: &mut Part, wanted: &[&str; 7], line_no: u64) -> Result<(), InvalidInput> {
        let mut v = [0.0; 7];
        for (k, cell) in wanted.iter().enumerate().take(self.slots) {
            let cell = *cell;
            let name = if k < 4 {
                self.names[k]
            } else {
                self.gyro_names[k - 4]
            };
            v[k] = number(cell, self.decimal_comma).ok_or_else(|| {
                problem(
                    Some(line_no),
                    Some(name),
                    format!("`{cell}` is not a number"),
                )
            })?;
        }
        part.t.push(v[0] * self.time_scale);
        part.acc.push(Vec3::new(v[1], v[2], v[3]));
        if let Some(g) = part.gyro.as_mut() {
            g.push(Vec3::new(v[4], v[5], v[6]) * self.gyro_scale);
        }
        Ok(())
    }
}

/// Read the rows of a CSV export; `named` forces a format instead of the header's.
fn read_rows(bytes: &[u8], named: Option<ImuFormat>) -> Result<Rows, InvalidInput> {
    read_rows_as(bytes, &candidates(named), true)
}

/// The header of an export in its first bytes (`head`: whole lines, at least the first
/// [`HEADER_LINES`] when the file has them), read as one of `wanted` ([`find_header`]),
/// and the offset where the data begin, after the header's line.
fn head(
    head: &[u8],
    wanted: &[&'static Layout],
    refuse: bool,
) -> Result<(Header, usize), InvalidInput> {
    // The rest is checked for UTF-8 by the part that reads it.
    let head = utf8(&head[..line_end(head, HEADER_LINES)], 0)?;
    let lines: Vec<&str> = head.lines().collect();
    let header = find_header(&lines, wanted, refuse)?;
    let data_start = head
        .split_inclusive('\n')
        .take(header.index + 1)
        .map(str::len)
        .sum();
    Ok((header, data_start))
}

/// [`read_rows`] with the layouts `wanted` (and `refuse` as [`find_header`]'s).
fn read_rows_as(
    bytes: &[u8],
    wanted: &[&'static Layout],
    refuse: bool,
) -> Result<Rows, InvalidInput> {
    let (header, data_start) = head(bytes, wanted, refuse)?;
    let spec = RowSpec::of(&header);
    let data = &bytes[data_start..];
    // A long export is read in parts on the machine's cores (at most four), each cut at a
    // line's end; each part's problems are numbered from its first line, and then from the
    // file's, and the first problem in file order is the one answered.
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get().min(4));
    let parts = if cores > 1 && data.len() >= PARALLEL_BYTES {
        cores
    } else {
        1
    };
    let mut chunks: Vec<(&[u8], usize)> = Vec::with_capacity(parts);
    let (mut rest, mut offset) = (data, data_start);
    for p in (1..=parts).rev() {
        let cut = if p == 1 {
            rest.len()
        } else {
            line_end(&rest[rest.len() / p..], 1) + rest.len() / p
        };
        let (chunk, after) = rest.split_at(cut);
        chunks.push((chunk, offset));
        offset += cut;
        rest = after;
    }
    let read: Vec<Result<Part, InvalidInput>> = if parts == 1 {
        vec![spec.read_part(data, data_start)]
    } else {
        std::thread::scope(|scope| {
            let spec = &spec;
            let handles: Vec<_> = chunks
                .iter()
                .map(|&(chunk, at)| scope.spawn(move || spec.read_part(chunk, at)))
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("a reader's part does not panic"))
                .collect()
        })
    };
    let rows: usize = read
        .iter()
        .map(|p| p.as_ref().map_or(0, |p| p.t.len()))
        .sum();
    let mut all = Assembly::new(&header, rows);
    for part in read {
        all.push(part)?;
    }
    Ok(all.rows(&header))
}

/// The readings of an export's parts joined in file order.
struct Assembly {
    t: Vec<f64>,
    acc: Vec<Vec3>,
    gyro: Option<Vec<Vec3>>,
    /// Lines before the next part: the header's and those of the parts before it.
    before: usize,
}

impl Assembly {
    fn new(header: &Header, rows: usize) -> Assembly {
        Assembly {
            t: Vec::with_capacity(rows),
            acc: Vec::with_capacity(rows),
            gyro: header.gyro.map(|_| Vec::with_capacity(rows)),
            before: header.index + 1,
        }
    }

    /// The next part, or its problem numbered as a line of the file.
    fn push(&mut self, part: Result<Part, InvalidInput>) -> Result<(), InvalidInput> {
        let part = part.map_err(|e| after_lines(e, self.before))?;
        self.before += part.lines;
        self.t.extend(part.t);
        self.acc.extend(part.acc);
        if let (Some(g), Some(p)) = (self.gyro.as_mut(), part.gyro) {
            g.extend(p);
        }
        Ok(())
    }

    /// The rows, a wrapping time counter unwrapped, and an Xsens MT gyroscope in deg/s
    /// turned to rad/s.
    fn rows(mut self, header: &Header) -> Rows {
        if let Some(period) = header.wrap_s {
            unwrap_counter(&mut self.t, period);
        }
        let mut notes = Vec::new();
        if let (ImuFormat::XsensMt, Some(g)) = (header.layout.format, self.gyro.as_mut()) {
            if in_degrees(g) {
                notes.push(format!("the gyroscope's readings (`Gyr_X`, `Gyr_Y`, `Gyr_Z`) are too large for radians per second at the walk (a tenth of them over {DEGREES_BOUND} rad/s), so they were read as degrees per second"));
            }
        }
        let format = header.layout.format;
        Rows {
            format,
            header_index: header.index,
            t: self.t,
            acc: self.acc,
            gyro: self.gyro,
            notes,
        }
    }
}

/// A gyroscope read in rad/s whose tenth largest readings exceed this, rad/s, was in
/// deg/s: a saddle at the walk turns at about 1 rad/s at most (pitching a few degrees
/// with each step), 10 rad/s is over 570°/s, and in deg/s the walk reads 5–60.
const DEGREES_BOUND: f64 = 10.0;

/// Whether the gyroscope readings `g`, read as rad/s, were in deg/s; if so they are turned
/// to rad/s ([`DEGREES_BOUND`]).
fn in_degrees(g: &mut [Vec3]) -> bool {
    if g.is_empty() {
        return false;
    }
    let mut sizes: Vec<f64> = g.iter().map(|w| w.norm()).collect();
    let tenth = sizes.len() * 9 / 10;
    let (_, &mut p90, _) = sizes.select_nth_unstable_by(tenth, f64::total_cmp);
    if p90 <= DEGREES_BOUND {
        return false;
    }
    for w in g.iter_mut() {
        *w *= std::f64::consts::PI / 180.0;
    }
    true
}

/// The offset just after the `lines`-th line end of `bytes`, or its length if it has fewer.
fn line_end(bytes: &[u8], lines: usize) -> usize {
    bytes
        .iter()
        .enumerate()
        .filter(|(_, &b)| b == b'\n')
        .nth(lines.saturating_sub(1))
        .map_or(bytes.len(), |(i, _)| i + 1)
}

/// `bytes` as text, or the problem that they are not UTF-8, naming the offset in the file
/// (`bytes` start at offset `at`).
fn utf8(bytes: &[u8], at: usize) -> Result<&str, InvalidInput> {
    std::str::from_utf8(bytes).map_err(|e| {
        problem(
            None,
            None,
            format!(
                "the file is not UTF-8 text (the bytes from offset {} are not UTF-8): upload the app's CSV or zip export",
                at + e.valid_up_to()
            ),
        )
    })
}

/// A part's problems renumbered as lines of the file: the part began after `lines` lines.
fn after_lines(mut e: InvalidInput, lines: usize) -> InvalidInput {
    for p in &mut e.problems {
        p.line = p.line.map(|l| l + lines as u64);
    }
    e
}

/// Read an export: a CSV, or a zip of phyphox or Sensor Logger ([`archive`]); `named`
/// forces a format instead of recognising it from the header.
pub fn parse(bytes: &[u8], named: Option<ImuFormat>) -> Result<ImuFile, InvalidInput> {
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

/// The fastest rate the analysis works at, readings a second (docs/model.md#field-measurement).
/// A walk's vertical acceleration has no content worth measuring above its 20th harmonic
/// (about 20 Hz), which 200 Hz resolves ten times over; a faster recording's steady grid is
/// averaged in groups of [`averaged_by`] samples, which also averages its noise down, and
/// a 20-minute recording at 500 Hz is analysed at 167 Hz in a third of the memory and time.
pub const MAX_ANALYSIS_RATE_HZ: f64 = 200.0;

/// How many samples of the steady grid at `fs_hz` make one of the analysis: the fewest that
/// bring it to [`MAX_ANALYSIS_RATE_HZ`] or below (1 up to it). A mean of `k` samples passes
/// the walk's 20 Hz at 99 % or more for any rate (its response at `f` is
/// `sin(πfk/fs) / (k·sin(πf/fs))`, and `k/fs` is at most 1/100 s).
pub fn averaged_by(fs_hz: f64) -> usize {
    ((fs_hz / MAX_ANALYSIS_RATE_HZ) * (1.0 - 1e-9))
        .ceil()
        .max(1.0) as usize
}

/// The rows (and the gravity channel on their times) without the readings whose time is
/// the one before's, and how many there were: a logging phone writes its last reading
/// again around a drop of samples (seen in real exports), and a repeated time would read
/// as time standing still. Time going backwards is still refused by [`check_time`].
fn without_repeated_times(
    mut rows: Rows,
    gravity: Option<Vec<Vec3>>,
) -> (Rows, Option<Vec<Vec3>>, usize) {
    let keep: Vec<bool> = (0..rows.t.len())
        .map(|i| i == 0 || rows.t[i] != rows.t[i - 1])
        .collect();
    let repeated = keep.iter().filter(|k| !**k).count();
    if repeated == 0 {
        return (rows, gravity, 0);
    }
    fn kept<T: Copy>(v: &[T], keep: &[bool]) -> Vec<T> {
        v.iter()
            .zip(keep)
            .filter(|(_, k)| **k)
            .map(|(x, _)| *x)
            .collect()
    }
    rows.t = kept(&rows.t, &keep);
    rows.acc = kept(&rows.acc, &keep);
    rows.gyro = rows.gyro.map(|g| kept(&g, &keep));
    (rows, gravity.map(|g| kept(&g, &keep)), repeated)
}

/// The samples of a steady grid (`len` samples at `fs_hz` from `t0`) from time `from_s` to
/// `to_s`, both ends included where they fall on the grid.
fn grid_range(t0: f64, fs_hz: f64, len: usize, from_s: f64, to_s: f64) -> std::ops::Range<usize> {
    // A reading's place on the grid is a whole sample but for the rounding of times and
    // rates: within a millionth of a sample counts as on it.
    let at = |s: f64| ((s - t0) * fs_hz).max(0.0);
    let start = ((at(from_s) + 1e-6).floor() as usize).min(len);
    let end = (((at(to_s) - 1e-6).ceil() as usize) + 1).min(len);
    start..end.max(start)
}

/// Ranges in increasing order with those that touch or overlap joined.
fn merged(mut ranges: Vec<std::ops::Range<usize>>) -> Vec<std::ops::Range<usize>> {
    ranges.sort_by_key(|r| r.start);
    let mut out: Vec<std::ops::Range<usize>> = Vec::with_capacity(ranges.len());
    for r in ranges {
        match out.last_mut() {
            Some(last) if r.start <= last.end => last.end = last.end.max(r.end),
            _ => out.push(r),
        }
    }
    out
}

/// A time counter that wraps at `period` made to keep counting.
fn unwrap_counter(t: &mut [f64], period: f64) {
    let mut offset = 0.0;
    for i in 1..t.len() {
        if t[i] + offset < t[i - 1] - period / 2.0 {
            offset += period;
        }
        t[i] += offset;
    }
}

/// A recording's time base: its rate, and the pauses between readings that are not
/// bridged (each its last time before and first time after).
struct TimeBase {
    fs_hz: f64,
    gaps: Vec<(f64, f64)>,
}

/// The time base (the rate from the median step) after checking that time never goes back
/// and that the readings come fast enough (a time repeated is a reading written twice,
/// not a step). A pause of more than [`MAX_GAP_S`] is
/// not refused: it is a gap of the timeline, which no stride crosses. A pause of more than
/// [`MAX_PAUSE_S`], or pauses adding up to more than [`MAX_PAUSED_SHARE`] of the recording,
/// are refused: the steady time base would be mostly filled in.
fn check_time(t: &[f64], header_index: usize) -> Result<TimeBase, InvalidInput> {
    if t.len() < 2 {
        return Err(problem(
            None,
            None,
            "the file has fewer than two readings: upload a whole recording".into(),
        ));
    }
    let line = |i: usize| Some((header_index + 2 + i) as u64);
    let mut steps = Vec::with_capacity(t.len() - 1);
    let mut gaps = Vec::new();
    for i in 1..t.len() {
        let dt = t[i] - t[i - 1];
        if dt < 0.0 {
            return Err(problem(line(i), None, format!("time goes backwards ({:.6} s after {:.6} s): export the recording again without editing it", t[i], t[i - 1])));
        }
        if dt == 0.0 {
            // A reading written again with its time: left out by the caller.
            continue;
        }
        if dt > MAX_PAUSE_S {
            return Err(problem(line(i), None, format!("a pause of {dt:.1} s in the readings (more than {MAX_PAUSE_S} s): upload the parts before and after it as two recordings")));
        }
        if dt > MAX_GAP_S {
            gaps.push((t[i - 1], t[i]));
        } else {
            steps.push(dt);
        }
    }
    if steps.is_empty() && gaps.is_empty() {
        return Err(problem(
            None,
            None,
            "every reading has the same time: export the recording again without editing it".into(),
        ));
    }
    if steps.is_empty() {
        return Err(problem(None, None, format!("every pause between readings is longer than {MAX_GAP_S} s: record at {MIN_RATE_HZ} Hz or more")));
    }
    let paused: f64 = gaps.iter().map(|(a, b)| b - a).sum();
    let total = t[t.len() - 1] - t[0];
    if paused > MAX_PAUSED_SHARE * total {
        return Err(problem(None, None, format!("the readings pause for {paused:.1} s of the recording's {total:.1} s (more than {:.0} %): the sensor lost its connection; record again closer to the phone", 100.0 * MAX_PAUSED_SHARE)));
    }
    // The median step: the middle one in order, found without sorting them all.
    let middle = steps.len() / 2;
    let (_, median, _) = steps.select_nth_unstable_by(middle, f64::total_cmp);
    let fs_hz = 1.0 / *median;
    if fs_hz < MIN_RATE_HZ {
        return Err(problem(None, None, format!("the sample rate is {fs_hz:.1} Hz: set the app to record at {MIN_RATE_HZ} Hz or more")));
    }
    Ok(TimeBase { fs_hz, gaps })
}

/// The runs of readings (row ranges) where an axis sits at its extreme, for each axis and
/// extreme that does so [`MIN_FLAT_TOPS`] times or more: the sensor's range was too small
/// for the motion (flat tops), so the peaks there are lost. Two passes over the readings:
/// the axes' extremes, then the runs at all six.
fn clipped_runs(acc: &[Vec3]) -> Vec<std::ops::Range<usize>> {
    // Each axis's highest and lowest reading.
    let mut extremes = [[f64::NEG_INFINITY, f64::INFINITY]; 3];
    for a in acc {
        for (axis, [max, min]) in extremes.iter_mut().enumerate() {
            *max = max.max(a[axis]);
            *min = min.min(a[axis]);
        }
    }
    let mut tops: [FlatTops; 6] = Default::default();
    for (i, a) in acc.iter().enumerate() {
        for axis in 0..3 {
            for e in 0..2 {
                tops[2 * axis + e].see(i, a[axis] == extremes[axis][e]);
            }
        }
    }
    let mut runs = Vec::new();
    for axis in 0..3 {
        // A constant axis has no tops to be flat: nothing to judge.
        if extremes[axis][0] == extremes[axis][1] {
            continue;
        }
        for e in 0..2 {
            let mut top = std::mem::take(&mut tops[2 * axis + e]);
            top.see(acc.len(), false);
            if top.runs.len() >= MIN_FLAT_TOPS {
                runs.extend(top.runs);
            }
        }
    }
    runs
}

/// Stretches of at least three readings in a row at exactly an axis's extreme: a moving
/// signal passes its extreme in one reading or two, a clipped one stays there.
#[derive(Debug, Clone, Default)]
struct FlatTops {
    run: usize,
    runs: Vec<std::ops::Range<usize>>,
}

impl FlatTops {
    /// Reading `i`, at the extreme or not.
    fn see(&mut self, i: usize, at_extreme: bool) {
        if at_extreme {
            self.run += 1;
            return;
        }
        if self.run >= 3 {
            self.runs.push(i - self.run..i);
        }
        self.run = 0;
    }
}

/// Readings at times `t` linearly interpolated onto a steady grid at `fs_hz` from `t[0]`.
#[cfg(test)]
fn resample(t: &[f64], acc: &[Vec3], fs_hz: f64) -> Vec<Vec3> {
    at_places(acc, &places(t, steady_times(t, fs_hz)))
}

/// The times of a steady grid at `fs_hz` from `t[0]` to the last of `t` (two or more).
fn steady_times(t: &[f64], fs_hz: f64) -> impl Iterator<Item = f64> + '_ {
    // Within a millionth of a sample of the last reading counts as reaching it: times
    // written in ticks, counters over a rate or scientific notation round a little short.
    let n = ((t[t.len() - 1] - t[0]) * fs_hz + 1e-6).floor() as usize + 1;
    (0..n).map(move |k| t[0] + k as f64 / fs_hz)
}

/// Readings `v` at increasing times `t` (two or more) linearly interpolated at the
/// increasing times `at`, held at the ends.
fn interpolate(t: &[f64], v: &[Vec3], at: impl Iterator<Item = f64>) -> Vec<Vec3> {
    at_places(v, &places(t, at))
}

/// For each of the increasing times `at`: the index `j` of the reading at or before it in
/// the increasing times `t` (two or more), and the fraction of the way to reading `j + 1`,
/// held at the ends.
fn places(t: &[f64], at: impl Iterator<Item = f64>) -> Vec<(usize, f64)> {
    let mut j = 0;
    at.map(|x| {
        while j + 2 < t.len() && t[j + 1] < x {
            j += 1;
        }
        (j, ((x - t[j]) / (t[j + 1] - t[j])).clamp(0.0, 1.0))
    })
    .collect()
}

/// The readings `v` at `places` (from [`places`] on their times).
fn at_places(v: &[Vec3], places: &[(usize, f64)]) -> Vec<Vec3> {
    at_places_averaged(v, places, 1)
}

/// The readings `v` at `places`, each `k` in a row averaged into one (a last group of fewer
/// left out): the full-rate grid is never held.
fn at_places_averaged(v: &[Vec3], places: &[(usize, f64)], k: usize) -> Vec<Vec3> {
    let at = |&(j, f): &(usize, f64)| v[j] * (1.0 - f) + v[j + 1] * f;
    if k == 1 {
        return places.iter().map(at).collect();
    }
    places
        .chunks_exact(k)
        .map(|group| group.iter().map(at).sum::<Vec3>() / k as f64)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(n: usize, fs: f64, line: impl Fn(f64, [f64; 3]) -> String) -> String {
        (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                let z = 9.81 + (2.0 * std::f64::consts::PI * 1.6 * t).sin();
                line(t, [0.1, 0.2, z]) + "\n"
            })
            .collect()
    }

    #[test]
    fn each_export_is_recognised_by_its_header() {
        let phyphox = format!(
            "\"Time (s)\",\"Acceleration x (m/s^2)\",\"Acceleration y (m/s^2)\",\"Acceleration z (m/s^2)\",\"Absolute acceleration (m/s^2)\"\n{}",
            rows(500, 100.0, |t, a| format!("{t:.9E},{:.9E},{:.9E},{:.9E},{:.9E}", a[0], a[1], a[2], 9.8))
        );
        let semicolon = format!(
            "\"Time (s)\";\"Acceleration x (m/s^2)\";\"Acceleration y (m/s^2)\";\"Acceleration z (m/s^2)\"\n{}",
            rows(500, 100.0, |t, a| format!("{t:.6};{:.6};{:.6};{:.6}", a[0], a[1], a[2]).replace('.', ","))
        );
        let logger = format!(
            "time,seconds_elapsed,z,y,x\n{}",
            rows(500, 100.0, |t, a| format!(
                "{},{t},{},{},{}",
                1_700_000_000_000_000_000u64 + (t * 1e9) as u64,
                a[2],
                a[1],
                a[0]
            ))
        );
        let xsens = format!(
            "DeviceTag: horse\nFirmware Version: 2.0\nPacketCounter,SampleTimeFine,Quat_W,Acc_X,Acc_Y,Acc_Z,Gyr_X\n{}",
            rows(500, 60.0, |t, a| format!("{},{},1,{},{},{},0", (t * 60.0) as u64, 4_294_000_000u64.wrapping_add((t * 1e6) as u64) % 4_294_967_296, a[0], a[1], a[2]))
        );
        let plain = format!(
            "time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2\n{}",
            rows(500, 50.0, |t, a| format!("{t},{},{},{}", a[0], a[1], a[2]))
        );
        for (text, format, fs) in [
            (phyphox, ImuFormat::Phyphox, 100.0),
            (semicolon, ImuFormat::Phyphox, 100.0),
            (logger, ImuFormat::SensorLogger, 100.0),
            (xsens, ImuFormat::XsensDot, 60.0),
            (plain, ImuFormat::Plain, 50.0),
        ] {
            let file = parse(text.as_bytes(), None).unwrap_or_else(|e| panic!("{format:?}: {e}"));
            assert_eq!(file.format, format);
            assert!(
                (file.recording.fs_hz - fs).abs() < 0.01 * fs,
                "{format:?}: {}",
                file.recording.fs_hz
            );
            let a = file.recording.acc[10];
            assert!(
                (a.x - 0.1).abs() < 1e-5 && (a.y - 0.2).abs() < 1e-5,
                "{format:?}: {a:?} (axes in order x, y, z)"
            );
            assert!(file.recording.acc.len() >= 495, "{format:?}");
        }
    }

    #[test]
    fn bad_files_are_refused_naming_the_line() {
        let head = "time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2\n";
        let e = parse(b"hello,world\n1,2\n", None).unwrap_err();
        assert!(e.to_string().contains("no header"), "{e}");
        let back = format!("{head}0,0,0,9.8\n0.01,0,0,9.8\n0.005,0,0,9.8\n");
        let e = parse(back.as_bytes(), None).unwrap_err();
        assert_eq!(e.problems[0].line, Some(4), "{e}");
        assert!(e.to_string().contains("backwards"), "{e}");
        // A reading written twice with its time (as a phone does around dropped samples)
        // is left out, and said so; time standing still for two different readings is too.
        let twice = format!(
            "{head}{}",
            rows(300, 100.0, |t, a| format!("{t},{},{},{}", a[0], a[1], a[2]))
        );
        let mut lines: Vec<&str> = twice.lines().collect();
        lines.insert(101, lines[100]);
        let file = parse((lines.join("\n") + "\n").as_bytes(), None)
            .expect("a repeated reading is left out");
        // 3 s at 100 Hz: the steady grid's 300 samples (299 when the median step rounds up).
        assert!(
            (299..=300).contains(&file.recording.acc.len()),
            "{}",
            file.recording.acc.len()
        );
        assert!(
            file.export
                .notes
                .iter()
                .any(|n| n.starts_with("1 readings with the same time")),
            "{:?}",
            file.export.notes
        );
        // A pause of 11 minutes: two recordings, not one.
        let pause = format!("{head}0,0,0,9.8\n0.01,0,0,9.8\n660.01,0,0,9.8\n");
        let e = parse(pause.as_bytes(), None).unwrap_err();
        assert!(
            e.to_string().contains("pause of 660.0 s") && e.problems[0].line == Some(4),
            "{e}"
        );
        // Pauses that would make most of the time base filled in.
        let mostly =
            format!("{head}0,0,0,9.8\n0.01,0,0,9.8\n0.02,0,0,9.8\n5,0,0,9.8\n5.01,0,0,9.8\n");
        assert!(parse(mostly.as_bytes(), None)
            .unwrap_err()
            .to_string()
            .contains("pause for 5.0 s"));
        let slow = format!(
            "{head}{}",
            rows(100, 20.0, |t, a| format!("{t},{},{},{}", a[0], a[1], a[2]))
        );
        assert!(parse(slow.as_bytes(), None)
            .unwrap_err()
            .to_string()
            .contains("20.0 Hz"));
        let word = format!("{head}0,0,0,9.8\n0.01,zero,0,9.8\n");
        let e = parse(word.as_bytes(), None).unwrap_err();
        assert_eq!(
            (e.problems[0].line, e.problems[0].column.as_deref()),
            (Some(3), Some("acc_x_m_s2"))
        );
    }

    #[test]
    fn a_gap_is_marked_on_the_time_base_and_bridged_by_a_straight_line() {
        // 100 Hz readings from 0 to 10 s with none from 4.00 to 5.50 s (exclusive): a pause
        // of 1.5 s, more than MAX_GAP_S, is a gap of the grid, not a refusal. A pause of
        // 0.2 s at 8 s is bridged as before.
        let head = "time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2\n";
        let mut text = head.to_string();
        for i in 0..=1000 {
            let t = i as f64 / 100.0;
            if (t > 4.0 && t < 5.5) || (t > 8.0 && t < 8.2) {
                continue;
            }
            text.push_str(&format!("{t},{t},0,9.8\n"));
        }
        let file = parse(text.as_bytes(), None).expect("a recording with a gap");
        let rec = &file.recording;
        assert!((rec.fs_hz - 100.0).abs() < 1e-6, "{}", rec.fs_hz);
        assert_eq!(rec.acc.len(), 1001, "the grid spans the gap");
        // The grid samples from the last reading before (4.00 s, sample 400) to the first
        // after (5.50 s, sample 550), both ends included.
        assert_eq!(rec.gaps, vec![400..551]);
        // The straight line across the gap: x is the time on both sides, so also between.
        assert!((rec.acc[475].x - 4.75).abs() < 1e-9, "{:?}", rec.acc[475]);
        assert!(rec.clipped.is_empty());
    }

    #[test]
    fn a_fast_recording_is_analysed_at_200_hz_or_below_by_averaging_whole_groups() {
        for (fs, k) in [
            (25.0, 1),
            (100.0, 1),
            (200.0, 1),
            (208.0, 2),
            (400.0, 2),
            (500.0, 3),
            (1000.0, 5),
        ] {
            assert_eq!(averaged_by(fs), k, "{fs} Hz");
        }
        // 1000 Hz for 20 s: a ramp on x (a mean of k samples of a straight line is its value
        // at their middle time), and the walk's 20th harmonic, 20 Hz, on z, whose amplitude
        // a mean of 5 samples at 1 kHz keeps at sin(π·20·5/1000)/(5·sin(π·20/1000)) = 0.99342.
        let fs = 1000.0;
        let mut text = "time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2\n".to_string();
        for i in 0..20_000 {
            let t = i as f64 / fs;
            text.push_str(&format!(
                "{t:.3},{},0,{}\n",
                0.1 * t,
                9.81 + (2.0 * std::f64::consts::PI * 20.0 * t).sin()
            ));
        }
        let file = parse(text.as_bytes(), None).expect("reads");
        let rec = &file.recording;
        assert!(
            (file.sample_rate_hz - 1000.0).abs() < 1e-6,
            "the recording's own rate is reported: {}",
            file.sample_rate_hz
        );
        assert!((rec.fs_hz - 200.0).abs() < 1e-6, "{}", rec.fs_hz);
        assert_eq!(rec.acc.len(), 4000);
        for (m, a) in rec.acc.iter().enumerate() {
            let middle = (5 * m) as f64 / fs + 2.0 / fs;
            assert!(
                (a.x - 0.1 * middle).abs() < 1e-9,
                "sample {m}: {} against {}",
                a.x,
                0.1 * middle
            );
        }
        let amplitude = rec.acc[1000..3000]
            .iter()
            .map(|a| (a.z - 9.81).abs())
            .fold(0.0, f64::max);
        let expected =
            (std::f64::consts::PI * 0.1).sin() / (5.0 * (std::f64::consts::PI * 0.02).sin());
        assert!(
            (amplitude - expected).abs() < 2e-3,
            "{amplitude} against {expected}"
        );
    }

    #[test]
    fn the_stretches_where_the_sensor_was_clipped_are_marked_and_the_rest_kept() {
        // A vertical axis of 9.81 + 12 sin(2π·1.6 t) m/s² cut off at 19.6 (a ±2 g sensor)
        // from 20 to 30 s only: every peak there sits at the cut for several readings, and
        // nowhere else does a reading reach it.
        let (fs, cut) = (100.0, 19.6);
        // The large motion from 20 s to `until`, elsewhere 1 m/s², all of it cut at `cut`.
        let recording = |until: f64| {
            let mut text = "time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2\n".to_string();
            for i in 0..5000 {
                let t = i as f64 / fs;
                let amplitude = if (20.0..until).contains(&t) {
                    12.0
                } else {
                    1.0
                };
                let z = (9.81 + amplitude * (2.0 * std::f64::consts::PI * 1.6 * t).sin()).min(cut);
                text.push_str(&format!("{t},0.1,0.2,{z}\n"));
            }
            text
        };
        let text = recording(30.0);
        let rec = parse(text.as_bytes(), None)
            .expect("clipped stretches are marked, not refused")
            .recording;
        assert_eq!(rec.acc.len(), 5000);
        // 16 peaks in the 10 s at 1.6 Hz, each a stretch of its own within 20–30 s.
        assert_eq!(rec.clipped.len(), 16, "{:?}", rec.clipped);
        for r in &rec.clipped {
            assert!(r.start >= 2000 && r.end <= 3001 && r.len() >= 3, "{r:?}");
            assert!(
                rec.acc[r.start..r.end]
                    .iter()
                    .all(|a| (a.z - cut).abs() < 1e-9),
                "{r:?}"
            );
        }
        assert!(rec.gaps.is_empty());
        // Two flat tops are not enough to call the sensor clipped: the large motion only from
        // 20 to 21.25 s, where the sine peaks twice (at 20.16 and 20.78 s).
        let rec = parse(recording(21.25).as_bytes(), None)
            .expect("a recording")
            .recording;
        assert!(rec.clipped.is_empty(), "{:?}", rec.clipped);
    }

    #[test]
    fn a_long_export_read_in_parts_is_the_file_in_order_and_its_problems_name_their_lines() {
        // Each line has 20 bytes or more, so this is at least twice the bytes read in parts.
        let n = PARALLEL_BYTES / 10;
        let head = "time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s\n";
        let mut text = head.to_string();
        for i in 0..n {
            let t = i as f64 / 100.0;
            text.push_str(&format!("{t},{i},{},9.8,{},0,0\n", 2 * i, 0.5 * i as f64));
        }
        assert!(text.len() - head.len() >= 2 * PARALLEL_BYTES);
        let rows = read_rows(text.as_bytes(), None).expect("a long export");
        assert_eq!(rows.t.len(), n);
        let gyro = rows.gyro.expect("the gyroscope columns");
        for i in [0, 1, n / 2 - 1, n / 2, n / 2 + 1, n - 1] {
            assert_eq!(rows.acc[i].x, i as f64, "row {i}");
            assert_eq!(rows.acc[i].y, (2 * i) as f64, "row {i}");
            assert_eq!(gyro[i].x, 0.5 * i as f64, "row {i}");
            assert!((rows.t[i] - i as f64 / 100.0).abs() < 1e-12, "row {i}");
        }
        // Two bad cells, one in each half: the first in the file is the one named.
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        lines[n - 10] = "1,2,three,9.8,0,0,0".to_string();
        lines[n / 3] = "1,two,3,9.8,0,0,0".to_string();
        let e = read_rows((lines.join("\n") + "\n").as_bytes(), None)
            .err()
            .expect("refused");
        assert_eq!(
            (e.problems[0].line, e.problems[0].column.as_deref()),
            (Some(n as u64 / 3 + 1), Some("acc_x_m_s2")),
            "{e}"
        );
        lines[n / 3] = "1,2,3,9.8,0,0,0".to_string();
        let e = read_rows((lines.join("\n") + "\n").as_bytes(), None)
            .err()
            .expect("refused");
        assert_eq!(
            (e.problems[0].line, e.problems[0].column.as_deref()),
            (Some((n - 10) as u64 + 1), Some("acc_y_m_s2")),
            "{e}"
        );
        // A byte that is not UTF-8 in the last part is named by its offset in the file.
        let mut bytes = (lines.join("\n") + "\n").into_bytes();
        let at = bytes.len() - 100;
        bytes[at] = 0xFF;
        let e = read_rows(&bytes, None).err().expect("refused");
        assert!(
            e.problems[0]
                .message
                .contains(&format!("the bytes from offset {at} are not UTF-8")),
            "{e}"
        );
    }

    #[test]
    fn line_ends_blank_lines_and_extra_columns_read_as_the_plain_file() {
        // The same readings written with LF, with CRLF and no newline at the end, with blank
        // and space-only lines between them, and with columns after the wanted ones (some
        // holding delimiters inside quotes): all read alike, on both the one-part and the
        // in-parts path.
        // 200 lines are read in one part; PARALLEL_BYTES / 10 lines of 12 bytes or more, in
        // parts.
        for n in [200, PARALLEL_BYTES / 10] {
            let row = |i: usize| format!("{},{},{},9.8", i as f64 / 100.0, i, 2 * i);
            let head = "time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2";
            let plain = format!(
                "{head}\n{}\n",
                (0..n).map(row).collect::<Vec<_>>().join("\n")
            );
            let crlf = format!(
                "{head}\r\n{}",
                (0..n).map(row).collect::<Vec<_>>().join("\r\n")
            );
            let blanks = format!(
                "{head}\n\n{}\n  \n\r\n",
                (0..n)
                    .map(|i| if i % 7 == 3 {
                        format!("{}\n \t", row(i))
                    } else {
                        row(i)
                    })
                    .collect::<Vec<_>>()
                    .join("\n")
            );
            let extra = format!(
                "{head},note,more\n{}\n",
                (0..n)
                    .map(|i| format!("{},\"a, b\",{i},,", row(i)))
                    .collect::<Vec<_>>()
                    .join("\n")
            );
            let want = read_rows(plain.as_bytes(), None).expect("the plain file");
            assert_eq!(want.t.len(), n);
            for (name, text) in [
                ("crlf", &crlf),
                ("blank lines", &blanks),
                ("extra columns", &extra),
            ] {
                let got = read_rows(text.as_bytes(), None)
                    .unwrap_or_else(|e| panic!("{name}, {n} rows: {e}"));
                assert_eq!(
                    (got.t.clone(), got.acc.clone()),
                    (want.t.clone(), want.acc.clone()),
                    "{name}, {n} rows"
                );
            }
            // A bad cell after blank lines is named by its line in the file: line 1 is the
            // header, then two lines for each row of the blank-lines file up to row 3
            // (rows 0–3, the blank line before them, and the space-only line after row 3).
            let bad = blanks.replacen(
                &format!("\n{}\n", row(10)),
                &format!("\n{},x,1,9.8\n", 0.1),
                1,
            );
            let e = read_rows(bad.as_bytes(), None).err().expect("refused");
            // Lines: header 1, blank 2, rows 0–3 at 3–6, space-only 7, rows 4–9 at 8–13, row 10 at 14.
            assert_eq!(
                (e.problems[0].line, e.problems[0].column.as_deref()),
                (Some(14), Some("acc_x_m_s2")),
                "{n} rows: {e}"
            );
        }
    }

    #[test]
    fn a_jittery_time_base_is_resampled_onto_a_steady_one() {
        let t: Vec<f64> = (0..200)
            .map(|i| i as f64 * 0.01 + if i % 2 == 1 { 0.002 } else { 0.0 })
            .collect();
        let acc: Vec<Vec3> = t.iter().map(|&x| Vec3::new(x, 2.0 * x, 9.8)).collect();
        let out = resample(&t, &acc, 100.0);
        for (k, a) in out.iter().enumerate() {
            let at = k as f64 / 100.0;
            assert!(
                (a.x - at).abs() < 1e-12 && (a.y - 2.0 * at).abs() < 1e-12,
                "{k}: {a:?}"
            );
        }
    }

    /// `n` readings at `fs` Hz of a walk-like signal with gravity along z.
    fn walk(n: usize, fs: f64) -> Vec<(f64, [f64; 3])> {
        (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                (
                    t,
                    [
                        0.1,
                        0.2,
                        9.81 + (2.0 * std::f64::consts::PI * 1.6 * t).sin(),
                    ],
                )
            })
            .collect()
    }

    #[test]
    fn phyphox_layouts_of_both_platforms_and_each_separator_are_read() {
        // iOS's experiments built from sensors name the axes `X (m/s^2)`; Android's, and the
        // ready-made experiments, `Acceleration x (m/s^2)`. phyphox offers comma, tab or
        // semicolon between values, with a decimal point, or (tab, semicolon) a decimal comma.
        let ios = "\"Time (s)\",\"X (m/s^2)\",\"Y (m/s^2)\",\"Z (m/s^2)\"";
        let android = "\"Time (s)\"\t\"Acceleration x (m/s^2)\"\t\"Acceleration y (m/s^2)\"\t\"Acceleration z (m/s^2)\"";
        let cases = [
            (ios, ',', false),
            (android, '\t', true),
            (&ios.replace(',', ";"), ';', false),
            (&android.replace('\t', ";"), ';', true),
        ];
        for (head, sep, comma) in cases {
            let mut text = format!("{head}\n");
            for (t, a) in walk(600, 100.0) {
                let line = [t, a[0], a[1], a[2]]
                    .map(|v| format!("{v:.9E}"))
                    .join(&sep.to_string());
                text.push_str(&(if comma { line.replace('.', ",") } else { line }));
                text.push('\n');
            }
            let file = parse(text.as_bytes(), None).unwrap_or_else(|e| panic!("{head}: {e}"));
            assert_eq!(file.format, ImuFormat::Phyphox, "{head}");
            assert!(
                (file.recording.fs_hz - 100.0).abs() < 1e-6,
                "{head}: {}",
                file.recording.fs_hz
            );
            let a = file.recording.acc[25];
            assert!(
                (a.x - 0.1).abs() < 1e-9
                    && (a.y - 0.2).abs() < 1e-9
                    && (a.z - 9.81 - (std::f64::consts::PI * 0.8).sin()).abs() < 1e-6,
                "{head}: {a:?}"
            );
        }
    }

    /// MT Manager's text export: its `//` lines, then tab-separated columns.
    #[test]
    fn an_mt_manager_export_without_times_or_a_rate_line_takes_its_rate_from_the_velocity_increments(
    ) {
        // As the Moving Reality exports are: `//` lines without a rate, `SampleTimeFine`
        // empty, the 16-bit counter, and `VelInc_*` = Acc · (1/60 s) at 60 Hz.
        let mut text = String::from("// General information:\n//  MT Manager version: 2019.2.0\n// Coordinate system: ENU\n");
        text.push_str("PacketCounter\tSampleTimeFine\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\tVelInc_X\tVelInc_Y\tVelInc_Z\n");
        for i in 0..600u32 {
            let t = i as f64 / 60.0;
            let z = 9.81 + (2.0 * std::f64::consts::PI * 1.6 * t).sin();
            let (x, y) = (0.3, -0.2);
            text.push_str(&format!(
                "{}\t\t{x}\t{y}\t{z}\t0\t0\t0\t{}\t{}\t{}\n",
                (i + 65_000) % 65_536,
                x / 60.0,
                y / 60.0,
                z / 60.0
            ));
        }
        let file = parse(text.as_bytes(), None).expect("the rate from VelInc");
        assert_eq!(file.format, ImuFormat::XsensMt);
        assert!(
            (file.recording.fs_hz - 60.0).abs() < 1e-6,
            "{}",
            file.recording.fs_hz
        );
        assert!(
            (file.duration_s - 599.0 / 60.0).abs() < 1e-6,
            "{}: the counter's wrap unwrapped",
            file.duration_s
        );
        // Without the increments: refused, saying what is missing.
        let bare: String = text
            .lines()
            .map(|l| l.split('\t').take(8).collect::<Vec<_>>().join("\t") + "\n")
            .collect();
        let e = parse(bare.as_bytes(), None).unwrap_err();
        assert!(e.to_string().contains("no `VelInc_*` columns"), "{e}");
    }

    fn mt_manager(rate_line: &str, rows: impl Iterator<Item = String>) -> String {
        let mut text = format!("// Start Time: Unknown\n{rate_line}// Filter Profile: human (46.1)\n// Firmware Version: 4.0.2\n");
        text.push_str("PacketCounter\tSampleTimeFine\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\n");
        for row in rows {
            text.push_str(&row);
            text.push('\n');
        }
        text
    }

    #[test]
    fn an_mt_manager_export_is_timed_by_its_sample_time_or_by_its_packet_counter_and_rate() {
        let n = 1000;
        let w = |t: f64| 0.5 * (2.0 * std::f64::consts::PI * 1.6 * t).sin();
        // SampleTimeFine in ticks of 10 kHz (100 a reading at 100 Hz), the counter wrapping.
        let fine = mt_manager(
            "",
            walk(n, 100.0).into_iter().enumerate().map(|(i, (t, a))| {
                format!(
                    "{:05}\t{}\t{}\t{}\t{}\t{}\t0\t0",
                    (65_000 + i) % 65_536,
                    1_000_000 + 100 * i,
                    a[0],
                    a[1],
                    a[2],
                    w(t)
                )
            }),
        );
        // SampleTimeFine left empty: the 16-bit PacketCounter over the update rate.
        let counted = |rate_line: &str| {
            mt_manager(
                rate_line,
                walk(n, 50.0).into_iter().enumerate().map(|(i, (t, a))| {
                    format!(
                        "{:05}\t\t{}\t{}\t{}\t{}\t0\t0",
                        (65_000 + i) % 65_536,
                        a[0],
                        a[1],
                        a[2],
                        w(t)
                    )
                }),
            )
        };
        for (text, fs) in [
            (fine, 100.0),
            (counted("// Update Rate: 50.0Hz\n"), 50.0),
            (counted("Acquisition frequency: 50 Hz\n"), 50.0),
        ] {
            let file = parse(text.as_bytes(), None).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(file.format, ImuFormat::XsensMt);
            // The steady grid may end a reading short of the last (rounding of the times).
            assert!(
                (file.recording.fs_hz - fs).abs() < 1e-6 && file.recording.acc.len() >= n - 1,
                "{} Hz, {}",
                file.recording.fs_hz,
                file.recording.acc.len()
            );
            // Through the counter's wrap, the times go on steadily.
            assert!(
                (file.duration_s - (n - 1) as f64 / fs).abs() < 1e-6,
                "{}",
                file.duration_s
            );
            let g = file.recording.gyro.as_ref().expect("the gyroscope, rad/s");
            let k = 700;
            assert!(
                (g[k].x - w(k as f64 / fs)).abs() < 1e-9 && file.export.notes.is_empty(),
                "{:?}",
                g[k]
            );
        }
        // Without a rate, the counter gives no times: the refusal says what to export.
        let e = parse(counted("").as_bytes(), None).unwrap_err();
        assert_eq!(
            e.problems[0].column.as_deref(),
            Some("SampleTimeFine"),
            "{e}"
        );
        assert!(e.to_string().contains("Update Rate"), "{e}");
        // A gyroscope exported in deg/s is told by its size and turned to rad/s.
        let degrees = counted("// Update Rate: 50.0Hz\n").replace("\t0\t0\n", "\t40\t0\n");
        let file = parse(degrees.as_bytes(), None).expect("deg/s");
        let g = file.recording.gyro.as_ref().expect("gyroscope")[10];
        assert!(
            (g.y - 40f64.to_radians()).abs() < 1e-9
                && file.export.notes[0].contains("degrees per second"),
            "{g:?} {:?}",
            file.export.notes
        );
    }

    #[test]
    fn exports_with_gravity_removed_are_refused_saying_so_and_what_to_export_instead() {
        // By their names: phyphox's "Linear Acceleration", Xsens's free acceleration.
        let linear = "\"Time (s)\",\"Linear Acceleration x (m/s^2)\",\"Linear Acceleration y (m/s^2)\",\"Linear Acceleration z (m/s^2)\",\"Absolute acceleration (m/s^2)\"\n0,0,0,0,0\n";
        let free = "DeviceTag: horse\nPacketCounter,SampleTimeFine,FreeAcc_X,FreeAcc_Y,FreeAcc_Z\n0,0,0,0,0\n";
        // By their readings, which average to nothing: iOS's linear accelerometer (named as
        // its accelerometer) and Sensor Logger's `Accelerometer.csv` (named as the total).
        let moving = |i: usize| 0.8 * (2.0 * std::f64::consts::PI * 1.6 * i as f64 / 100.0).sin();
        let mut ios = "\"Time (s)\",\"X (m/s^2)\",\"Y (m/s^2)\",\"Z (m/s^2)\"\n".to_string();
        let mut logger = "time,seconds_elapsed,z,y,x\n".to_string();
        for i in 0..1000 {
            ios.push_str(&format!(
                "{},{},{},{}\n",
                i as f64 / 100.0,
                0.3 * moving(i + 7),
                0.1,
                moving(i)
            ));
            logger.push_str(&format!(
                "{},{},{},0.02,{}\n",
                1_700_000_000_000_000_000u64 + i as u64 * 10_000_000,
                i as f64 / 100.0,
                moving(i),
                -0.4 * moving(i + 3)
            ));
        }
        for (text, instead) in [
            (linear, "Acceleration with g"),
            (free, "`Acc_X`"),
            (ios.as_str(), "Acceleration with g"),
            (logger.as_str(), "TotalAcceleration.csv"),
        ] {
            let e = parse(text.as_bytes(), None).unwrap_err();
            let message = e.to_string();
            assert!(
                message.contains("this export has gravity removed") && message.contains(instead),
                "{message}"
            );
        }
        // The same readings with gravity are read.
        let with_gravity = logger
            .lines()
            .enumerate()
            .map(|(i, l)| {
                if i == 0 {
                    l.to_string()
                } else {
                    let c: Vec<&str> = l.split(',').collect();
                    format!(
                        "{},{},{},{},{}",
                        c[0],
                        c[1],
                        c[2].parse::<f64>().unwrap() + 9.81,
                        c[3],
                        c[4]
                    )
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        assert!(parse(with_gravity.as_bytes(), None).is_ok());
    }
}
