//! The C3D binary format, read by hand: the 512-byte header block, the parameter section
//! (groups and parameters), and the data section (points and analog samples).
//!
//! What is read (c3d.org, "The C3D File Format User Guide"):
//!
//! - Word 1 of the header gives the first parameter block; the parameter section's own
//!   4-byte header gives its block count and the processor type: 84 Intel (little-endian
//!   integers, IEEE floats), 85 DEC (little-endian integers, VAX F-floats, see
//!   [`dec_f32`]), 86 MIPS/SGI (big-endian integers and IEEE floats). Every number of
//!   the file, header included, is decoded in that processor's format.
//! - Parameters: `POINT:USED`, `POINT:SCALE` (its sign chooses the data format: negative
//!   = 32-bit floats, positive = 16-bit integers times the scale), `POINT:RATE`,
//!   `POINT:LABELS` (with `LABELS2`, `LABELS3`, … beyond 255), `POINT:UNITS`,
//!   `POINT:FRAMES` and `POINT:DATA_START` (else the header's words), `ANALOG:USED`,
//!   `ANALOG:RATE`, `ANALOG:SCALE`, `ANALOG:GEN_SCALE`, `ANALOG:OFFSET`, `ANALOG:LABELS`,
//!   `ANALOG:UNITS`, `ANALOG:FORMAT` (`UNSIGNED` for 16-bit unsigned samples). The
//!   `FORCE_PLATFORM` group is read by [`super::plates`].
//! - Points: x, y, z and a residual word per point and frame; a negative residual marks
//!   an invalid sample, read as `NaN`.
//! - Analog: `(raw − OFFSET) · SCALE · GEN_SCALE` per channel (`ANALOG:RATE / POINT:RATE`
//!   samples of every channel per frame, which must be a whole number).
//!
//! The data section is read by [`data`].
//!
//! Nothing here panics on a malformed file: every read is bounds-checked and every
//! rejection is a [`C3dError`] naming the parameter or the part of the file at fault.

use std::collections::BTreeMap;

mod data;

use data::read_data;

/// Size of a C3D block, bytes.
pub const BLOCK: usize = 512;

/// A malformed or unsupported C3D file: the message names the parameter or the part of
/// the file and how to fix it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct C3dError(pub String);

fn err<T>(message: impl Into<String>) -> Result<T, C3dError> {
    Err(C3dError(message.into()))
}

/// The processor (number format) the file was written on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Processor {
    Intel,
    Dec,
    Mips,
}

/// A VAX/DEC F-float (4 bytes as stored: two little-endian 16-bit words, the first holding
/// sign, 8-bit exponent with bias 128, and the top 7 fraction bits) as f32.
/// value = (−1)^s · (0.5 + f / 2^24) · 2^(e − 128); e = 0 is zero (the reserved operand,
/// s = 1 and e = 0, is read as zero too). Computed in f64, then rounded to f32 (DEC's
/// range lies within IEEE single precision's, so no value overflows).
pub fn dec_f32(b: [u8; 4]) -> f32 {
    let hi = u16::from_le_bytes([b[0], b[1]]) as u32;
    let lo = u16::from_le_bytes([b[2], b[3]]) as u32;
    let sign = hi >> 15;
    let exp = ((hi >> 7) & 0xff) as i32;
    if exp == 0 {
        return 0.0;
    }
    let fraction = ((hi & 0x7f) << 16) | lo;
    let mantissa = 0.5 + fraction as f64 / (1u64 << 24) as f64;
    let v = mantissa * 2f64.powi(exp - 128);
    (if sign == 1 { -v } else { v }) as f32
}

/// Bounds-checked number reads in the file's processor format.
#[derive(Clone, Copy)]
struct Bytes<'a> {
    data: &'a [u8],
    processor: Processor,
}

impl<'a> Bytes<'a> {
    fn slice(&self, at: usize, len: usize, what: &str) -> Result<&'a [u8], C3dError> {
        match at.checked_add(len).and_then(|end| self.data.get(at..end)) {
            Some(s) => Ok(s),
            None => err(format!(
                "the C3D file ends inside {what} (byte {at} of {}): the file is truncated",
                self.data.len()
            )),
        }
    }

    fn u8(&self, at: usize, what: &str) -> Result<u8, C3dError> {
        Ok(self.slice(at, 1, what)?[0])
    }

    fn two(&self, at: usize, what: &str) -> Result<[u8; 2], C3dError> {
        let s = self.slice(at, 2, what)?;
        Ok([s[0], s[1]])
    }

    fn i16(&self, at: usize, what: &str) -> Result<i16, C3dError> {
        let b = self.two(at, what)?;
        Ok(match self.processor {
            Processor::Mips => i16::from_be_bytes(b),
            _ => i16::from_le_bytes(b),
        })
    }

    fn u16(&self, at: usize, what: &str) -> Result<u16, C3dError> {
        Ok(self.i16(at, what)? as u16)
    }

    fn f32(&self, at: usize, what: &str) -> Result<f32, C3dError> {
        let s = self.slice(at, 4, what)?;
        let b = [s[0], s[1], s[2], s[3]];
        Ok(match self.processor {
            Processor::Intel => f32::from_le_bytes(b),
            Processor::Mips => f32::from_be_bytes(b),
            Processor::Dec => dec_f32(b),
        })
    }
}

/// A parameter's values.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    Char(Vec<u8>),
    Byte(Vec<i8>),
    Int(Vec<i16>),
    Float(Vec<f32>),
}

/// One parameter: its dimensions (first fastest, as in Fortran) and values.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    pub dims: Vec<usize>,
    pub values: Values,
}

impl Param {
    /// The values as numbers (integers as stored, signed; characters are not numbers).
    pub fn numbers(&self) -> Option<Vec<f64>> {
        match &self.values {
            Values::Char(_) => None,
            Values::Byte(v) => Some(v.iter().map(|&x| x as f64).collect()),
            Values::Int(v) => Some(v.iter().map(|&x| x as f64).collect()),
            Values::Float(v) => Some(v.iter().map(|&x| x as f64).collect()),
        }
    }

    /// The values as text: a character array of dims `[len, n, …]` is `n` strings (trailing
    /// blanks and NULs trimmed); dims `[len]` or `[]` is one string.
    pub fn strings(&self) -> Option<Vec<String>> {
        let Values::Char(bytes) = &self.values else {
            return None;
        };
        let len = self.dims.first().copied().unwrap_or(bytes.len()).max(1);
        Some(
            bytes
                .chunks(len)
                .map(|c| {
                    String::from_utf8_lossy(c)
                        .trim_end_matches(['\0', ' '])
                        .trim()
                        .to_string()
                })
                .collect(),
        )
    }
}

/// A whole C3D file, decoded.
#[derive(Debug, Clone, PartialEq)]
pub struct C3d {
    pub processor: Processor,
    /// `GROUP:NAME` (upper case) → parameter.
    pub params: BTreeMap<String, Param>,
    /// `POINT:RATE`, Hz.
    pub point_rate_hz: f64,
    /// The header's first frame number (1-based).
    pub first_frame: usize,
    /// Point labels (`POINT:LABELS`…), one per used point.
    pub point_labels: Vec<String>,
    /// `POINT:UNITS` as given (`mm` when absent, with a warning).
    pub point_units: String,
    /// Per point, per frame: (x, y, z) in `point_units`, `NaN` where invalid.
    pub points: Vec<Vec<[f64; 3]>>,
    /// `ANALOG:RATE`, Hz (the point rate when there are no analog channels).
    pub analog_rate_hz: f64,
    /// Analog samples of each channel per point frame.
    pub analog_per_frame: usize,
    pub analog_labels: Vec<String>,
    /// `ANALOG:UNITS` per channel, where given.
    pub analog_units: Vec<String>,
    /// Per channel, at the analog rate: `(raw − OFFSET) · SCALE · GEN_SCALE`.
    pub analog: Vec<Vec<f64>>,
    /// Things the reader assumed.
    pub warnings: Vec<String>,
}

impl C3d {
    pub fn param(&self, key: &str) -> Option<&Param> {
        self.params.get(key)
    }

    /// The parameter's numbers, or an error naming it (missing, or not numeric).
    pub fn numbers(&self, key: &str) -> Result<Vec<f64>, C3dError> {
        match self.param(key) {
            None => err(format!("C3D parameter {key} is missing")),
            Some(p) => match p.numbers() {
                Some(v) => Ok(v),
                None => err(format!(
                    "C3D parameter {key} is malformed: it holds characters, numbers are needed"
                )),
            },
        }
    }

    /// The parameter's first number, or an error naming it.
    pub fn number(&self, key: &str) -> Result<f64, C3dError> {
        match self.numbers(key)?.first() {
            Some(&v) => Ok(v),
            None => err(format!(
                "C3D parameter {key} is malformed: it holds no value"
            )),
        }
    }

    pub fn strings(&self, key: &str) -> Option<Vec<String>> {
        self.param(key).and_then(Param::strings)
    }

    /// Number of point frames.
    pub fn frames(&self) -> usize {
        self.points.first().map(Vec::len).unwrap_or_else(|| {
            self.analog.first().map(|a| a.len()).unwrap_or(0) / self.analog_per_frame.max(1)
        })
    }
}

/// Read a C3D file.
pub fn read(data: &[u8]) -> Result<C3d, C3dError> {
    if data.len() < BLOCK {
        return err(format!(
            "not a C3D file: {} bytes, shorter than the 512-byte header block",
            data.len()
        ));
    }
    if data[1] != 0x50 {
        return err(format!(
            "not a C3D file: byte 2 of the header is {:#04x}, a C3D file has 0x50 there",
            data[1]
        ));
    }
    let param_block = data[0] as usize;
    if param_block < 2 {
        return err(format!(
            "the C3D header's first word names parameter block {param_block}: it must be 2 or more"
        ));
    }
    let param_at = (param_block - 1) * BLOCK;
    let probe = Bytes {
        data,
        processor: Processor::Intel,
    };
    let blocks = probe.u8(param_at + 2, "the parameter section's header")? as usize;
    let processor = match probe.u8(param_at + 3, "the parameter section's header")? {
        84 => Processor::Intel,
        85 => Processor::Dec,
        86 => Processor::Mips,
        other => {
            return err(format!(
            "the C3D processor type is {other}: only 84 (Intel), 85 (DEC) and 86 (MIPS/SGI) exist"
        ))
        }
    };
    let b = Bytes { data, processor };
    let section_end = (param_at + blocks.max(1) * BLOCK).min(data.len());
    let params = read_params(b, param_at + 4, section_end)?;
    let mut c3d = C3d {
        processor,
        params,
        point_rate_hz: 0.0,
        first_frame: b.u16(6, "the header")?.max(1) as usize,
        point_labels: Vec::new(),
        point_units: String::new(),
        points: Vec::new(),
        analog_rate_hz: 0.0,
        analog_per_frame: 0,
        analog_labels: Vec::new(),
        analog_units: Vec::new(),
        analog: Vec::new(),
        warnings: Vec::new(),
    };
    read_data(&mut c3d, b)?;
    Ok(c3d)
}

/// The parameter section from byte `start` to `end`: each parameter under `GROUP:NAME`
/// (a parameter of a group with no name under `GROUP<id>`; the first of two alike kept).
fn read_params(b: Bytes, start: usize, end: usize) -> Result<BTreeMap<String, Param>, C3dError> {
    let mut groups: BTreeMap<i8, String> = BTreeMap::new();
    let mut raw: Vec<(i8, String, Param)> = Vec::new();
    let mut at = start;
    while at + 2 <= end {
        let name_len = (b.u8(at, "the parameter section")? as i8).unsigned_abs() as usize;
        let id = b.u8(at + 1, "the parameter section")? as i8;
        if name_len == 0 || id == 0 {
            break;
        }
        let name_bytes = b.slice(at + 2, name_len, "a parameter name")?;
        let name = String::from_utf8_lossy(name_bytes)
            .trim()
            .to_ascii_uppercase();
        let next_at = at + 2 + name_len;
        let next = b.i16(next_at, "a parameter record")?;
        if id < 0 {
            // Group −128 has no positive twin a parameter could name (ids are i8): skipped,
            // not negated (which overflows).
            if let Some(group) = id.checked_neg() {
                groups.insert(group, name);
            }
        } else {
            let what = format!("parameter {name}");
            let kind = b.u8(next_at + 2, &what)? as i8;
            let ndims = b.u8(next_at + 3, &what)? as usize;
            let mut dims = Vec::with_capacity(ndims);
            for d in 0..ndims {
                dims.push(b.u8(next_at + 4 + d, &what)? as usize);
            }
            let size = kind.unsigned_abs() as usize;
            let data_at = next_at + 4 + ndims;
            if !matches!(kind, -1 | 1 | 2 | 4) {
                return err(format!(
                    "C3D parameter {name} is malformed: data type {kind} (must be -1 char, 1 byte, 2 integer or 4 float)"
                ));
            }
            let count = dims.iter().try_fold(1usize, |a, &d| a.checked_mul(d));
            let fits = count
                .and_then(|c| c.checked_mul(size))
                .and_then(|n| n.checked_add(data_at))
                .is_some_and(|e| e <= end);
            let Some(count) = count.filter(|_| fits) else {
                return err(format!(
                    "C3D parameter {name} is malformed: its values (dimensions {dims:?}) run past the end of the parameter section (truncated file?)"
                ));
            };
            let values = match kind {
                -1 => Values::Char(b.slice(data_at, count, &what)?.to_vec()),
                1 => Values::Byte(
                    b.slice(data_at, count, &what)?
                        .iter()
                        .map(|&x| x as i8)
                        .collect(),
                ),
                2 => Values::Int(
                    (0..count)
                        .map(|i| b.i16(data_at + 2 * i, &what))
                        .collect::<Result<_, _>>()?,
                ),
                _ => Values::Float(
                    (0..count)
                        .map(|i| b.f32(data_at + 4 * i, &what))
                        .collect::<Result<_, _>>()?,
                ),
            };
            raw.push((id, name, Param { dims, values }));
        }
        if next <= 0 {
            break;
        }
        at = next_at + next as usize;
    }
    let mut params = BTreeMap::new();
    for (id, name, p) in raw {
        let group = groups
            .get(&id)
            .cloned()
            .unwrap_or_else(|| format!("GROUP{id}"));
        params.entry(format!("{group}:{name}")).or_insert(p);
    }
    Ok(params)
}

/// A count parameter that writers store as a signed 16-bit integer even past 32767.
fn count(c3d: &C3d, key: &str) -> Result<usize, C3dError> {
    let v = c3d.number(key)?;
    let v = if (-32768.0..0.0).contains(&v) {
        v + 65536.0
    } else {
        v
    };
    if !v.is_finite() || v < 0.0 || v.fract() != 0.0 {
        return err(format!(
            "C3D parameter {key} is malformed: {v} is not a count"
        ));
    }
    Ok(v as usize)
}

/// The `group`'s first `used` labels, from `LABELS` and then `LABELS2`, `LABELS3`, ….
fn labels(c3d: &C3d, group: &str, used: usize) -> Vec<String> {
    let mut out = c3d.strings(&format!("{group}:LABELS")).unwrap_or_default();
    let mut k = 2;
    while out.len() < used {
        match c3d.strings(&format!("{group}:LABELS{k}")) {
            Some(more) => out.extend(more),
            None => break,
        }
        k += 1;
    }
    out.truncate(used);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dec_one_is_0x4080_in_the_first_word() {
        // VAX F-float 1.0: sign 0, exponent 129, fraction 0 → first word 0x4080.
        assert_eq!(dec_f32([0x80, 0x40, 0, 0]), 1.0);
        // −2.5 = −0.625 · 2^2: exponent 130, fraction bits 0.101 → 0x4000 00 | 0x20 << 16.
        assert_eq!(dec_f32([0x20, 0xc1, 0, 0]), -2.5);
        assert_eq!(dec_f32([0, 0, 0x12, 0x34]), 0.0);
    }

    #[test]
    fn dec_matches_ieee_over_four_for_ordinary_values() {
        // The bit layouts agree after swapping the 16-bit words; the value is a quarter of
        // the IEEE reading (bias 128 vs 127, and 0.1f vs 1.f).
        for v in [0.001f32, 1.0, 3.25, -7.5, 12345.678, 1e-20, -1e20] {
            let ieee = (v * 4.0).to_le_bytes();
            let dec = [ieee[2], ieee[3], ieee[0], ieee[1]];
            assert_eq!(dec_f32(dec), v, "{v}");
        }
    }
}
