//! An export's data lines read into readings: each line's wanted cells as numbers, a long
//! export in parts on several cores, the parts joined in file order.

use super::header::{candidates, head, Header};
use super::layout::Layout;
use super::text::{line_end, number, trim_cell, utf8};
use super::time_base::unwrap_counter;
use super::{problem, ImuFormat};
use crate::model::imu::Vec3;
use crate::problem::InvalidInput;

/// The rows of one CSV as they are, before any check of their time base: times in seconds,
/// the three axes, the gyroscope's (rad/s) when the file has one.
pub(super) struct Rows {
    pub(super) format: ImuFormat,
    /// Index of the header line (lines after it are numbered from it).
    pub(super) header_index: usize,
    pub(super) t: Vec<f64>,
    pub(super) acc: Vec<Vec3>,
    pub(super) gyro: Option<Vec<Vec3>>,
    /// What was done to the readings on the way, in words.
    pub(super) notes: Vec<String>,
}

/// Exports with this many bytes of readings or more are read in parts on several cores
/// (about 20,000 lines of an export with a gyroscope, 40,000 without).
pub(super) const PARALLEL_BYTES: usize = 512 * 1024;
/// How a data line of an export is read: the delimiter, which column fills which slot
/// (time, the three axes, then the gyroscope's three), and the units.
pub(super) struct RowSpec {
    pub(super) delimiter: u8,
    pub(super) decimal_comma: bool,
    pub(super) slot_of: Vec<usize>,
    pub(super) slots: usize,
    pub(super) names: [&'static str; 4],
    pub(super) gyro_names: [&'static str; 3],
    pub(super) time_scale: f64,
    pub(super) gyro_scale: f64,
}

/// The readings of some lines.
pub(super) struct Part {
    pub(super) t: Vec<f64>,
    pub(super) acc: Vec<Vec3>,
    pub(super) gyro: Option<Vec<Vec3>>,
    /// The lines read, blank ones too.
    pub(super) lines: usize,
}

impl RowSpec {
    pub(super) fn of(header: &Header) -> RowSpec {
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
    pub(super) fn read_part(&self, bytes: &[u8], at: usize) -> Result<Part, InvalidInput> {
        self.read(utf8(bytes, at)?)
    }

    /// The readings of the whole lines `data`, numbered from 1. The delimiters are ASCII, so
    /// every cut is at a character boundary; no cell is copied.
    pub(super) fn read(&self, data: &str) -> Result<Part, InvalidInput> {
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
    pub(super) fn push(
        &self,
        part: &mut Part,
        wanted: &[&str; 7],
        line_no: u64,
    ) -> Result<(), InvalidInput> {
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
pub(super) fn read_rows(bytes: &[u8], named: Option<ImuFormat>) -> Result<Rows, InvalidInput> {
    read_rows_as(bytes, &candidates(named), true)
}

/// [`read_rows`] with the layouts `wanted` (and `refuse` as [`super::header::find_header`]'s).
pub(super) fn read_rows_as(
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
pub(super) struct Assembly {
    pub(super) t: Vec<f64>,
    pub(super) acc: Vec<Vec3>,
    pub(super) gyro: Option<Vec<Vec3>>,
    /// Lines before the next part: the header's and those of the parts before it.
    pub(super) before: usize,
}

impl Assembly {
    pub(super) fn new(header: &Header, rows: usize) -> Assembly {
        Assembly {
            t: Vec::with_capacity(rows),
            acc: Vec::with_capacity(rows),
            gyro: header.gyro.map(|_| Vec::with_capacity(rows)),
            before: header.index + 1,
        }
    }

    /// The next part, or its problem numbered as a line of the file.
    pub(super) fn push(&mut self, part: Result<Part, InvalidInput>) -> Result<(), InvalidInput> {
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
    pub(super) fn rows(mut self, header: &Header) -> Rows {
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
pub(super) const DEGREES_BOUND: f64 = 10.0;

/// Whether the gyroscope readings `g`, read as rad/s, were in deg/s; if so they are turned
/// to rad/s ([`DEGREES_BOUND`]).
pub(super) fn in_degrees(g: &mut [Vec3]) -> bool {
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

/// A part's problems renumbered as lines of the file: the part began after `lines` lines.
pub(super) fn after_lines(mut e: InvalidInput, lines: usize) -> InvalidInput {
    for p in &mut e.problems {
        p.line = p.line.map(|l| l + lines as u64);
    }
    e
}
