//! Finding an export's header: the line whose columns match one of the [`Layout`]s, its
//! delimiter, and the time column's unit (for an MT Manager file without times, the rate
//! from its header lines or its velocity increments).

use super::layout::{self, Clock, Fits, Layout};
use super::text::{cells, line_end, number, split, utf8};
use super::{problem, ImuFormat};
use crate::model::imu::Vec3;
use crate::problem::InvalidInput;

/// The header line (index), its delimiter, the layout it matched, the columns' positions
/// (time, then the three axes) and the gyroscope's, when the file has one, and the time
/// column's unit: seconds a unit, and the period after which it wraps, s.
pub(super) struct Header {
    pub(super) index: usize,
    pub(super) delimiter: char,
    pub(super) layout: &'static Layout,
    pub(super) positions: [usize; 4],
    pub(super) gyro: Option<[usize; 3]>,
    pub(super) time_scale: f64,
    pub(super) wrap_s: Option<f64>,
}

/// The acceleration layouts a file may be read with: `named`'s, or all of them.
pub(super) fn candidates(named: Option<ImuFormat>) -> Vec<&'static Layout> {
    layout::LAYOUTS
        .iter()
        .filter(|l| named.is_none_or(|n| n.admits(l.format)))
        .collect()
}

/// The header among the first lines: the first line that holds one of the `wanted`
/// layouts' columns. With `refuse`, a line that holds columns refused by name (gravity
/// removed, a gyroscope alone) is answered with the reason.
pub(super) fn find_header(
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
pub(super) fn matched(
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
pub(super) const XSENS_RATES_HZ: [f64; 14] = [
    1.0, 2.0, 4.0, 5.0, 10.0, 20.0, 25.0, 40.0, 50.0, 60.0, 80.0, 100.0, 120.0, 200.0,
];

/// The rate of an MT Manager export without times or a rate line, from its velocity
/// increments: `VelInc` is the specific force integrated over one sample's interval, so
/// `|VelInc| / |Acc|` is that interval (exactly, but for the motion within it). The median
/// over the data lines in the file's head, taken to the nearest rate an Xsens sensor
/// records at when within 2 % of it (as real exports are: 0.0100 s at 100 Hz).
pub(super) fn rate_from_velocity_increments(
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
pub(super) fn first_is_number(
    lines: &[&str],
    index: usize,
    delimiter: char,
    column: usize,
) -> bool {
    match lines[index + 1..].iter().find(|l| !l.trim().is_empty()) {
        Some(line) => split(line, delimiter)
            .nth(column)
            .and_then(|c| number(c, delimiter != ','))
            .is_some(),
        None => true,
    }
}

/// Lines a header is looked for in.
pub(super) const HEADER_LINES: usize = 64;

/// The header of an export in its first bytes (`head`: whole lines, at least the first
/// [`HEADER_LINES`] when the file has them), read as one of `wanted` ([`find_header`]),
/// and the offset where the data begin, after the header's line.
pub(super) fn head(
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
