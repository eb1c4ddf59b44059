//! The C3D data section: how the points and analog channels are stored (from the `POINT`
//! and `ANALOG` parameters and the header), where the data start, and the frames read.

use super::{count, err, labels, Bytes, C3d, C3dError, BLOCK};

/// How the points are stored: how many, and their scale (negative for 32-bit floats,
/// positive for 16-bit integers times the scale).
struct PointFormat {
    used: usize,
    scale: f64,
    float: bool,
}

/// How the analog channels are stored: how many, samples of each per point frame, and
/// what turns a raw sample into a value.
struct AnalogFormat {
    used: usize,
    per_frame: usize,
    offsets: Vec<f64>,
    scales: Vec<f64>,
    gen_scale: f64,
    unsigned: bool,
}

/// Where the frames are: how many, the byte they start at, and the values in each.
struct Section {
    frames: usize,
    at: usize,
    frame_values: usize,
}

/// The data section of `c3d` (its parameters read) from the file `b`: the points, the
/// analog channels and what describes them.
pub(super) fn read_data(c3d: &mut C3d, b: Bytes) -> Result<(), C3dError> {
    let points = point_format(c3d)?;
    let analog = analog_format(c3d, b)?;
    let section = section(c3d, b, &points, &analog)?;
    read_frames(c3d, b, &points, &analog, &section)
}

/// `POINT:USED`, `POINT:SCALE` and `POINT:RATE` checked, and the points' rate, labels and
/// units set on `c3d`.
fn point_format(c3d: &mut C3d) -> Result<PointFormat, C3dError> {
    let used = count(c3d, "POINT:USED")?;
    let scale = c3d.number("POINT:SCALE")?;
    if !scale.is_finite() || scale == 0.0 {
        return err(format!(
            "C3D parameter POINT:SCALE is malformed: {scale} (negative for float data, positive for integers)"
        ));
    }
    let rate = c3d.number("POINT:RATE")?;
    if !(rate.is_finite() && rate > 0.0) {
        return err(format!("C3D parameter POINT:RATE is malformed: {rate} Hz"));
    }
    c3d.point_rate_hz = rate;
    let labels_found = labels(c3d, "POINT", used);
    if labels_found.len() < used {
        if c3d.param("POINT:LABELS").is_none() {
            return err("C3D parameter POINT:LABELS is missing");
        }
        return err(format!(
            "C3D parameter POINT:LABELS is malformed: {} labels for POINT:USED = {used} points",
            labels_found.len()
        ));
    }
    c3d.point_labels = labels_found;
    c3d.point_units = point_units(c3d);
    Ok(PointFormat {
        used,
        scale,
        float: scale < 0.0,
    })
}

/// `POINT:UNITS`, or `mm` with a warning when it is missing.
fn point_units(c3d: &mut C3d) -> String {
    match c3d
        .strings("POINT:UNITS")
        .and_then(|u| u.into_iter().next())
    {
        Some(u) if !u.is_empty() => u,
        _ => {
            c3d.warnings
                .push("C3D parameter POINT:UNITS is missing: positions are taken as mm".into());
            "mm".into()
        }
    }
}

/// The `ANALOG` parameters checked, and the channels' rate, labels and units set on `c3d`
/// (without channels, the analog rate is the point rate).
fn analog_format(c3d: &mut C3d, b: Bytes) -> Result<AnalogFormat, C3dError> {
    let used = match c3d.param("ANALOG:USED") {
        None => 0,
        Some(_) => count(c3d, "ANALOG:USED")?,
    };
    if used == 0 {
        c3d.analog_rate_hz = c3d.point_rate_hz;
        c3d.analog_per_frame = 1;
        return Ok(AnalogFormat {
            used,
            per_frame: 0,
            offsets: Vec::new(),
            scales: Vec::new(),
            gen_scale: 1.0,
            unsigned: false,
        });
    }
    let rate = c3d.point_rate_hz;
    let arate = analog_rate(c3d, b)?;
    let ratio = arate / rate;
    if !(arate.is_finite() && arate > 0.0)
        || (ratio - ratio.round()).abs() > 1e-6
        || ratio.round() < 1.0
        || ratio > 100_000.0
    {
        return err(format!(
            "C3D parameter ANALOG:RATE is malformed: {arate} Hz is not a whole multiple of POINT:RATE {rate} Hz"
        ));
    }
    let per_frame = ratio.round() as usize;
    c3d.analog_rate_hz = arate;
    let scales = c3d.numbers("ANALOG:SCALE")?;
    let mut offsets = c3d.numbers("ANALOG:OFFSET")?;
    let gen_scale = c3d.number("ANALOG:GEN_SCALE")?;
    for (key, n) in [
        ("ANALOG:SCALE", scales.len()),
        ("ANALOG:OFFSET", offsets.len()),
    ] {
        if n < used {
            return err(format!(
                "C3D parameter {key} is malformed: {n} values for ANALOG:USED = {used} channels"
            ));
        }
    }
    let unsigned = c3d
        .strings("ANALOG:FORMAT")
        .and_then(|f| f.into_iter().next())
        .is_some_and(|f| f.eq_ignore_ascii_case("UNSIGNED"));
    if unsigned {
        offsets.iter_mut().for_each(|o| {
            if *o < 0.0 {
                *o += 65536.0
            }
        });
    }
    c3d.analog_labels = labels(c3d, "ANALOG", used);
    while c3d.analog_labels.len() < used {
        c3d.analog_labels
            .push(format!("channel {}", c3d.analog_labels.len() + 1));
    }
    c3d.analog_units = c3d.strings("ANALOG:UNITS").unwrap_or_default();
    c3d.analog_per_frame = per_frame;
    Ok(AnalogFormat {
        used,
        per_frame,
        offsets,
        scales,
        gen_scale,
        unsigned,
    })
}

/// `ANALOG:RATE`, Hz; old files (the c3d.org INT sample) leave it to the header's word 10,
/// the analog samples per frame.
fn analog_rate(c3d: &mut C3d, b: Bytes) -> Result<f64, C3dError> {
    if c3d.param("ANALOG:RATE").is_some() {
        return c3d.number("ANALOG:RATE");
    }
    match b.u16(18, "the header")? {
        0 => err("C3D parameter ANALOG:RATE is missing"),
        spf => {
            c3d.warnings.push(format!(
                "C3D parameter ANALOG:RATE is missing: the header's {spf} analog samples per frame are used"
            ));
            Ok(spf as f64 * c3d.point_rate_hz)
        }
    }
}

/// The frames of the data section (`POINT:FRAMES`, or the header's first and last frame),
/// where they start (`POINT:DATA_START`, or the header's word 9), and the check that the
/// file holds them all.
fn section(
    c3d: &C3d,
    b: Bytes,
    points: &PointFormat,
    analog: &AnalogFormat,
) -> Result<Section, C3dError> {
    let header_frames = {
        let first = b.u16(6, "the header")? as usize;
        let last = b.u16(8, "the header")? as usize;
        (last + 1).saturating_sub(first.max(1))
    };
    let frames = match c3d.param("POINT:FRAMES") {
        Some(_) => count(c3d, "POINT:FRAMES")?.max(header_frames),
        None => header_frames,
    };
    let data_start = match c3d.param("POINT:DATA_START") {
        Some(_) => count(c3d, "POINT:DATA_START")?,
        None => b.u16(16, "the header")? as usize,
    };
    if data_start < 2 {
        return err(format!(
            "C3D parameter POINT:DATA_START is malformed: block {data_start} (the data start after the header and parameters)"
        ));
    }
    let value_size = if points.float { 4 } else { 2 };
    let frame_values = points
        .used
        .checked_mul(4)
        .zip(analog.used.checked_mul(analog.per_frame))
        .and_then(|(a, b)| a.checked_add(b))
        .ok_or_else(|| C3dError("C3D parameters POINT:USED and ANALOG:USED are malformed: too many values per frame".into()))?;
    let at = (data_start - 1) * BLOCK;
    let needed = frames
        .checked_mul(frame_values)
        .and_then(|v| v.checked_mul(value_size));
    let available = b.data.len().saturating_sub(at);
    match needed {
        Some(n) if n <= available => Ok(Section {
            frames,
            at,
            frame_values,
        }),
        _ => {
            let held = available / frame_values.saturating_mul(value_size).max(1);
            err(format!(
                "the C3D data section is truncated: {frames} frames of {} points and {} analog channels are declared (POINT:FRAMES, header), the file holds {held}",
                points.used, analog.used
            ))
        }
    }
}

/// Every frame's points (`NaN` where the residual marks them invalid) and analog samples,
/// into `c3d`.
fn read_frames(
    c3d: &mut C3d,
    b: Bytes,
    points: &PointFormat,
    analog: &AnalogFormat,
    section: &Section,
) -> Result<(), C3dError> {
    let (float, used) = (points.float, points.used);
    let value_size = if float { 4 } else { 2 };
    let read_value = |i: usize| -> Result<f64, C3dError> {
        let off = section.at + i * value_size;
        Ok(if float {
            b.f32(off, "the data section")? as f64
        } else {
            b.i16(off, "the data section")? as f64
        })
    };
    let read_analog = |i: usize| -> Result<f64, C3dError> {
        let off = section.at + i * value_size;
        Ok(if float {
            b.f32(off, "the data section")? as f64
        } else if analog.unsigned {
            b.u16(off, "the data section")? as f64
        } else {
            b.i16(off, "the data section")? as f64
        })
    };
    let point_scale = if float { 1.0 } else { points.scale };
    let frames = section.frames;
    let mut point_series = vec![Vec::with_capacity(frames); used];
    let mut analog_series = vec![Vec::with_capacity(frames * analog.per_frame); analog.used];
    for f in 0..frames {
        let base = f * section.frame_values;
        for (p, series) in point_series.iter_mut().enumerate() {
            let k = base + p * 4;
            let residual = read_value(k + 3)?;
            if residual < 0.0 {
                series.push([f64::NAN; 3]);
            } else {
                series.push([
                    read_value(k)? * point_scale,
                    read_value(k + 1)? * point_scale,
                    read_value(k + 2)? * point_scale,
                ]);
            }
        }
        for s in 0..analog.per_frame {
            for (c, series) in analog_series.iter_mut().enumerate() {
                let raw = read_analog(base + used * 4 + s * analog.used + c)?;
                series.push((raw - analog.offsets[c]) * analog.scales[c] * analog.gen_scale);
            }
        }
    }
    c3d.points = point_series;
    c3d.analog = analog_series;
    Ok(())
}
