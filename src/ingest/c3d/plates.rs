//! Force platforms (`FORCE_PLATFORM` group, types 1 to 4): the load each plate measured and
//! its centre of pressure, in the laboratory frame, one value per point frame.
//!
//! Conventions (c3d.org, "The FORCE_PLATFORM group"):
//!
//! - `CORNERS` (3 × 4 × USED, `POINT:UNITS`, lab frame) are the corners in the plate's
//!   quadrants +x+y, −x+y, −x−y, +x−y. The plate axes in the lab are
//!   x̂ = (c1 − c2)/|c1 − c2|, ẑ = x̂ × (c1 − c4) normalised, ŷ = ẑ × x̂; the rotation
//!   `R = [x̂ ŷ ẑ]` takes plate vectors to the lab. The working surface's centre is the mean
//!   of the corners.
//! - `ORIGIN` (type 2/4) is the vector from the plate's measurement origin to the centre of
//!   the working surface, in plate axes; its z is negative (the origin lies below the
//!   surface and plate z points down). A positive z is a known writer error: then all three
//!   components are negated (as Visual3D does), with a warning.
//! - Sign: in every sample file of the workplace's validation set (Vicon PiG, the c3d.org
//!   INT sample, the BTS type-1 sample), `R · (Fx, Fy, Fz)` points **up** during stance
//!   (plate z down, Fz negative): the channels hold the force the plate exerts on the
//!   subject, the ground reaction force, in plate axes. So the lab-frame force computed
//!   here is the GRF itself, not minus it (the moments share its sign, which leaves the
//!   centre of pressure unchanged).
//! - Type 1: `Fx Fy Fz Px Py Mz`, the centre of pressure given in plate axes, relative to
//!   the measurement origin (so the surface-centre position is `P − ORIGIN`; ORIGIN is
//!   taken as zero when absent). Type 2: `Fx Fy Fz Mx My Mz` at the measurement origin.
//!   Type 4: the same after multiplying the six channels by `CAL_MATRIX` (6 × 6, the first
//!   index the row, Fortran order). Type 3 (Kistler, 8 channels
//!   `Fx12 Fx34 Fy14 Fy23 Fz1 Fz2 Fz3 Fz4`, ORIGIN = (a, b, az0)): F = (Fx12 + Fx34,
//!   Fy14 + Fy23, ΣFz), Mx = b(Fz1 + Fz2 − Fz3 − Fz4), My = a(−Fz1 + Fz2 + Fz3 − Fz4) about
//!   the sensor-plane centre, which lies az0 below the surface centre.
//! - Centre of pressure from a load (F, M) at the measurement origin with the surface at
//!   plate z = o_z: `px = (o_z·Fx − My)/Fz`, `py = (Mx + o_z·Fy)/Fz` (from M = P × F + T ẑ).
//! - Moments are in N·m after conversion: a channel whose `ANALOG:UNITS` holds `mm`
//!   (`Nmm`, `ntmm`) is N·mm, one reading `Nm`/`N.m` is N·m, any other is N·(POINT:UNITS).
//!   Forces are taken as N.
//! - Resampling: each channel is averaged over the analog samples of a point frame (a box
//!   filter, so the frame value is the mean load over the frame's interval), before the
//!   centre of pressure is computed. `FORCE_PLATFORM:ZERO` is not applied (exports are
//!   usually baseline-corrected already).

use super::reader::{C3d, C3dError};

/// A 3-vector in the lab frame (or plate frame where said).
pub type V3 = [f64; 3];

/// One plate's load per point frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateLoad {
    /// 1-based plate number, as in the file.
    pub number: usize,
    /// Ground reaction force on the subject, lab frame, N (`R` times the force channels).
    pub force_n: Vec<V3>,
    /// Centre of pressure on the working surface, lab frame, m; `NaN` where Fz is zero.
    pub cop_m: Vec<V3>,
    /// Corners, lab frame, m.
    pub corners_m: [V3; 4],
}

fn err<T>(message: impl Into<String>) -> Result<T, C3dError> {
    Err(C3dError(message.into()))
}

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: V3) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn scale(a: V3, k: f64) -> V3 {
    [a[0] * k, a[1] * k, a[2] * k]
}

/// `R · v` with `R`'s columns `axes`.
fn rotate(axes: &[V3; 3], v: V3) -> V3 {
    let mut out = [0.0; 3];
    for (k, ax) in axes.iter().enumerate() {
        for i in 0..3 {
            out[i] += ax[i] * v[k];
        }
    }
    out
}

/// Metres per unit of a length unit name (`mm`, `cm`, `m`), case-insensitive.
pub fn metres_per(unit: &str) -> Option<f64> {
    match unit.trim().to_ascii_lowercase().as_str() {
        "mm" | "millimeter" | "millimetre" | "millimeters" | "millimetres" => Some(0.001),
        "cm" => Some(0.01),
        "m" | "meter" | "metre" | "meters" | "metres" => Some(1.0),
        _ => None,
    }
}

/// The plate axes from the four corners (see the module docs).
pub fn plate_axes(c: &[V3; 4]) -> Option<[V3; 3]> {
    let x = sub(c[0], c[1]);
    let nx = norm(x);
    let y0 = sub(c[0], c[3]);
    if nx < 1e-9 || norm(y0) < 1e-9 {
        return None;
    }
    let x = scale(x, 1.0 / nx);
    let z = cross(x, y0);
    let nz = norm(z);
    if nz < 1e-9 * norm(y0) {
        return None;
    }
    let z = scale(z, 1.0 / nz);
    let y = cross(z, x);
    Some([x, y, z])
}

/// How many channels a plate of `kind` has.
fn channels_of(kind: i64) -> Option<usize> {
    match kind {
        1 | 2 | 4 => Some(6),
        3 => Some(8),
        _ => None,
    }
}

/// N·m per unit of a moment channel.
fn moment_factor(unit: Option<&String>, length_m: f64) -> f64 {
    let u: String = unit
        .map(|u| {
            u.to_ascii_lowercase()
                .chars()
                .filter(char::is_ascii_alphanumeric)
                .collect()
        })
        .unwrap_or_default();
    if u.contains("mm") {
        0.001
    } else if u == "nm" {
        1.0
    } else {
        length_m
    }
}

/// Metres per unit of a type-1 centre-of-pressure channel.
fn position_factor(unit: Option<&String>, length_m: f64) -> f64 {
    unit.and_then(|u| metres_per(u)).unwrap_or(length_m)
}

/// Every plate's load per point frame. `length_m`: metres per `POINT:UNITS`.
pub fn loads(
    c3d: &C3d,
    length_m: f64,
    warnings: &mut Vec<String>,
) -> Result<Vec<PlateLoad>, C3dError> {
    let Some(group) = PlateGroup::read(c3d)? else {
        return Ok(Vec::new());
    };
    (0..group.used)
        .map(|p| {
            let plate = Plate::read(c3d, &group, p, length_m, warnings)?;
            Ok(plate.load(c3d))
        })
        .collect()
}

/// The `FORCE_PLATFORM` parameters every plate is read from.
struct PlateGroup {
    used: usize,
    types: Vec<f64>,
    /// `FORCE_PLATFORM:CHANNEL`'s values, and how many a plate has.
    channel_numbers: Vec<f64>,
    per_plate: usize,
    corners: Vec<f64>,
    origins: Option<Vec<f64>>,
}

impl PlateGroup {
    /// The group's parameters checked; `None` when the file has no plates.
    fn read(c3d: &C3d) -> Result<Option<PlateGroup>, C3dError> {
        let used = match c3d.param("FORCE_PLATFORM:USED") {
            None => return Ok(None),
            Some(_) => c3d.number("FORCE_PLATFORM:USED")?,
        };
        if !(used.is_finite() && used >= 0.0 && used.fract() == 0.0) {
            return err(format!(
                "C3D parameter FORCE_PLATFORM:USED is malformed: {used}"
            ));
        }
        let used = used as usize;
        if used == 0 {
            return Ok(None);
        }
        let types = c3d.numbers("FORCE_PLATFORM:TYPE")?;
        if types.len() < used {
            return err(format!(
                "C3D parameter FORCE_PLATFORM:TYPE is malformed: {} values for FORCE_PLATFORM:USED = {used} plates",
                types.len()
            ));
        }
        let channel = c3d
            .param("FORCE_PLATFORM:CHANNEL")
            .ok_or_else(|| C3dError("C3D parameter FORCE_PLATFORM:CHANNEL is missing".into()))?;
        let channel_numbers = c3d.numbers("FORCE_PLATFORM:CHANNEL")?;
        let per_plate = channel.dims.first().copied().unwrap_or(0);
        let corners = c3d.numbers("FORCE_PLATFORM:CORNERS")?;
        if corners.len() < 12 * used {
            return err(format!(
                "C3D parameter FORCE_PLATFORM:CORNERS is malformed: {} values, 3 × 4 × {used} plates are needed",
                corners.len()
            ));
        }
        Ok(Some(PlateGroup {
            used,
            types,
            channel_numbers,
            per_plate,
            corners,
            origins: c3d.numbers("FORCE_PLATFORM:ORIGIN").ok(),
        }))
    }
}

/// One plate as its parameters describe it (lengths in m).
struct Plate {
    /// 1-based, as in the file.
    number: usize,
    kind: i64,
    /// Its analog channels (0-based), in the order of its type.
    channels: Vec<usize>,
    corners: [V3; 4],
    axes: [V3; 3],
    centre: V3,
    origin: V3,
    /// Type 4: the calibration matrix (6 × 6, Fortran order).
    cal: Option<Vec<f64>>,
    /// Per channel: metres (type 1's centre of pressure) or N·m (moments) per unit.
    factors: Vec<f64>,
}

impl Plate {
    /// Plate `p` (0-based) of `group`, checked.
    fn read(
        c3d: &C3d,
        group: &PlateGroup,
        p: usize,
        length_m: f64,
        warnings: &mut Vec<String>,
    ) -> Result<Plate, C3dError> {
        let number = p + 1;
        let (kind, need) = plate_kind(group, p)?;
        let channels = plate_channels(group, p, kind, need, c3d.analog.len())?;
        let (corners, axes) = plate_corners(group, p, length_m)?;
        let centre = scale(
            [0, 1, 2].map(|i| corners.iter().map(|c| c[i]).sum::<f64>()),
            0.25,
        );
        let origin = plate_origin(group, p, kind, length_m, warnings)?;
        let cal = calibration(c3d, group, p, kind)?;
        let unit = |k: usize| c3d.analog_units.get(channels[k]);
        let factors = (0..channels.len())
            .map(|k| match (kind, k) {
                (1, 3 | 4) => position_factor(unit(k), length_m),
                (2 | 4, 3..=5) => moment_factor(unit(k), length_m),
                _ => 1.0,
            })
            .collect();
        Ok(Plate {
            number,
            kind,
            channels,
            corners,
            axes,
            centre,
            origin,
            cal,
            factors,
        })
    }

    /// The plate's load over every point frame of `c3d`.
    fn load(&self, c3d: &C3d) -> PlateLoad {
        let frames = c3d.frames();
        let means = frame_means(c3d, &self.channels);
        let mut force_n = Vec::with_capacity(frames);
        let mut cop_m = Vec::with_capacity(frames);
        for f in 0..frames {
            let ch: Vec<f64> = means.iter().map(|m| m[f]).collect();
            let (force, cop_local) = self.local_load(&ch);
            force_n.push(rotate(&self.axes, force));
            let cop = if force[2].abs() > 1e-9 && cop_local.iter().all(|v| v.is_finite()) {
                let r = rotate(&self.axes, [cop_local[0], cop_local[1], 0.0]);
                [
                    self.centre[0] + r[0],
                    self.centre[1] + r[1],
                    self.centre[2] + r[2],
                ]
            } else {
                [f64::NAN; 3]
            };
            cop_m.push(cop);
        }
        PlateLoad {
            number: self.number,
            force_n,
            cop_m,
            corners_m: self.corners,
        }
    }

    /// The force (plate axes, N) and the centre of pressure (plate x, y from the surface's
    /// centre, m) of one frame's channel means `ch`, by the plate's type.
    fn local_load(&self, ch: &[f64]) -> (V3, [f64; 2]) {
        let (k, origin) = (&self.factors, self.origin);
        match self.kind {
            1 => {
                let fl = [ch[0], ch[1], ch[2]];
                (fl, [ch[3] * k[3] - origin[0], ch[4] * k[4] - origin[1]])
            }
            2 | 4 => {
                let mut v = [ch[0], ch[1], ch[2], ch[3], ch[4], ch[5]];
                if let Some(m) = &self.cal {
                    let mut w = [0.0; 6];
                    for (r, wr) in w.iter_mut().enumerate() {
                        *wr = (0..6).map(|c| m[c * 6 + r] * v[c]).sum();
                    }
                    v = w;
                }
                let fl = [v[0], v[1], v[2]];
                let ml = [v[3] * k[3], v[4] * k[4], v[5] * k[5]];
                let [px, py] = cop_from_load(fl, ml, origin[2]);
                (fl, [px - origin[0], py - origin[1]])
            }
            _ => {
                let (a, b, az0) = (origin[0].abs(), origin[1].abs(), origin[2]);
                let fl = [ch[0] + ch[1], ch[2] + ch[3], ch[4] + ch[5] + ch[6] + ch[7]];
                let mx = b * (ch[4] + ch[5] - ch[6] - ch[7]);
                let my = a * (-ch[4] + ch[5] + ch[6] - ch[7]);
                (fl, cop_from_load(fl, [mx, my, 0.0], az0))
            }
        }
    }
}

/// Plate `p`'s type (1 to 4) and how many channels it has.
fn plate_kind(group: &PlateGroup, p: usize) -> Result<(i64, usize), C3dError> {
    let kind = group.types[p];
    let Some(need) = channels_of(kind as i64).filter(|_| kind.fract() == 0.0) else {
        return err(format!(
            "C3D parameter FORCE_PLATFORM:TYPE is malformed: plate {} has type {kind}; types 1, 2, 3 and 4 are read",
            p + 1
        ));
    };
    Ok((kind as i64, need))
}

/// Plate `p`'s `need` analog channels (0-based), each one the file has.
fn plate_channels(
    group: &PlateGroup,
    p: usize,
    kind: i64,
    need: usize,
    n_analog: usize,
) -> Result<Vec<usize>, C3dError> {
    let (number, per_plate) = (p + 1, group.per_plate);
    if per_plate < need {
        return err(format!(
            "C3D parameter FORCE_PLATFORM:CHANNEL is malformed: plate {number} (type {kind}) needs {need} channels, the parameter holds {per_plate} per plate"
        ));
    }
    let mut chans = Vec::with_capacity(need);
    for k in 0..need {
        let c = group
            .channel_numbers
            .get(p * per_plate + k)
            .copied()
            .unwrap_or(0.0);
        if !(c >= 1.0 && c.fract() == 0.0 && (c as usize) <= n_analog) {
            return err(format!(
                "C3D parameter FORCE_PLATFORM:CHANNEL is malformed: plate {number} names analog channel {c}, but ANALOG:USED is {n_analog}"
            ));
        }
        chans.push(c as usize - 1);
    }
    Ok(chans)
}

/// Plate `p`'s corners (lab frame, m) and the plate axes they span.
fn plate_corners(
    group: &PlateGroup,
    p: usize,
    length_m: f64,
) -> Result<([V3; 4], [V3; 3]), C3dError> {
    let cs: [V3; 4] = std::array::from_fn(|k| {
        std::array::from_fn(|i| group.corners[p * 12 + k * 3 + i] * length_m)
    });
    let Some(axes) = plate_axes(&cs) else {
        return err(format!(
            "C3D parameter FORCE_PLATFORM:CORNERS is malformed: the corners of plate {} do not span a plane",
            p + 1
        ));
    };
    Ok((cs, axes))
}

/// Plate `p`'s `ORIGIN` (m; zero for a type-1 plate without one), its z made negative with a
/// warning when a writer wrote it positive.
fn plate_origin(
    group: &PlateGroup,
    p: usize,
    kind: i64,
    length_m: f64,
    warnings: &mut Vec<String>,
) -> Result<V3, C3dError> {
    let number = p + 1;
    let origins = &group.origins;
    let mut origin = match origins.as_ref().filter(|o| o.len() >= 3 * group.used) {
        Some(o) => [o[3 * p], o[3 * p + 1], o[3 * p + 2]].map(|v| v * length_m),
        None if kind == 1 => [0.0; 3],
        None => {
            return err(format!(
                "C3D parameter FORCE_PLATFORM:ORIGIN is {} for plate {number} (type {kind}): the centre of pressure needs it",
                if origins.is_some() { "malformed (too few values)" } else { "missing" }
            ))
        }
    };
    if origin[2] > 0.0 {
        origin = origin.map(|v| -v);
        warnings.push(format!(
            "FORCE_PLATFORM:ORIGIN of plate {number} has a positive z (the origin lies below the surface, so z must be negative): all three components were negated"
        ));
    }
    Ok(origin)
}

/// A type-4 plate's calibration matrix, `None` for the other types.
fn calibration(
    c3d: &C3d,
    group: &PlateGroup,
    p: usize,
    kind: i64,
) -> Result<Option<Vec<f64>>, C3dError> {
    if kind != 4 {
        return Ok(None);
    }
    let m = c3d.numbers("FORCE_PLATFORM:CAL_MATRIX")?;
    if m.len() < 36 * group.used {
        return err(format!(
            "C3D parameter FORCE_PLATFORM:CAL_MATRIX is malformed: {} values, type-4 plates need 6 × 6 × {}",
            m.len(),
            group.used
        ));
    }
    Ok(Some(m[36 * p..36 * (p + 1)].to_vec()))
}

/// Each of `channels`' mean over the analog samples of every point frame (`NaN` past its
/// end).
fn frame_means(c3d: &C3d, channels: &[usize]) -> Vec<Vec<f64>> {
    let spf = c3d.analog_per_frame.max(1);
    channels
        .iter()
        .map(|&c| {
            (0..c3d.frames())
                .map(|f| {
                    let s = &c3d.analog[c];
                    let lo = (f * spf).min(s.len());
                    let hi = ((f + 1) * spf).min(s.len());
                    if hi > lo {
                        s[lo..hi].iter().sum::<f64>() / (hi - lo) as f64
                    } else {
                        f64::NAN
                    }
                })
                .collect()
        })
        .collect()
}

/// Centre of pressure (plate x, y relative to the measurement origin, m) of a force `f` (N)
/// and moment `m` (N·m) about the measurement origin, on the surface at plate z = `oz`:
/// from M = P × F + T ẑ with P = (px, py, oz).
pub fn cop_from_load(f: V3, m: V3, oz: f64) -> [f64; 2] {
    [(oz * f[0] - m[1]) / f[2], (m[0] + oz * f[1]) / f[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_centre_of_pressure_of_a_point_force_is_where_it_acts() {
        // A force F at P = (0.12, −0.07, −0.04) (surface 40 mm above the origin, z down):
        // M = P × F, computed independently here.
        let p = [0.12, -0.07, -0.04];
        let f = [30.0, -45.0, 800.0];
        let m = cross(p, f);
        let [px, py] = cop_from_load(f, m, p[2]);
        assert!((px - p[0]).abs() < 1e-12 && (py - p[1]).abs() < 1e-12);
    }

    #[test]
    fn plate_axes_follow_the_corner_quadrants() {
        // A plate with x along lab x, y along lab −y, so z points down (−z lab).
        let c = [
            [0.2, -0.3, 0.0],
            [-0.2, -0.3, 0.0],
            [-0.2, 0.3, 0.0],
            [0.2, 0.3, 0.0],
        ];
        let [x, y, z] = plate_axes(&c).expect("a plane");
        assert_eq!(x, [1.0, 0.0, 0.0]);
        assert!((y[1] + 1.0).abs() < 1e-12 && (z[2] + 1.0).abs() < 1e-12);
        assert!(plate_axes(&[[0.0; 3]; 4]).is_none());
    }

    #[test]
    fn moment_units_come_from_the_channel_or_the_point_units() {
        assert_eq!(moment_factor(Some(&"Nmm".to_string()), 1.0), 0.001);
        assert_eq!(moment_factor(Some(&"ntmm".to_string()), 1.0), 0.001);
        assert_eq!(moment_factor(Some(&"N.m".to_string()), 0.001), 1.0);
        assert_eq!(moment_factor(None, 0.001), 0.001);
    }
}
