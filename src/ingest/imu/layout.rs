//! The column layouts of each app's CSV export (docs/trial-format.md#phone-recordings), and
//! the layouts that are refused by their names (gravity removed, a gyroscope alone): which
//! columns hold the time and the three axes, in what unit, and how a header line is
//! matched against them.
//!
//! Where each layout comes from:
//! - phyphox's experiments ("Acceleration with g", its own definition file) and the
//!   experiments a user builds on Android name the axes `Acceleration x (m/s^2)`; those built
//!   on iOS (phyphox's simple-experiment template) name them `X (m/s^2)` and the gyroscope's
//!   `X (rad/s)`. Its "Linear Acceleration" experiment writes `Linear Acceleration x (m/s^2)`;
//!   iOS writes the linear accelerometer with the same `X (m/s^2)` names as the accelerometer,
//!   so only its readings tell it apart ([`super::gravity_removed`]).
//! - Sensor Logger: `time,seconds_elapsed,z,y,x` in every sensor's file.
//! - Xsens DOT: device lines (`DeviceTag: …`), then a comma-separated column line;
//!   `SampleTimeFine` in µs (wrapping at 2³²), `Gyr_*` in deg/s.
//! - Xsens MT Manager's text export: `//` lines (`// Update Rate: 100.0Hz` among them), then
//!   tab-separated columns; `SampleTimeFine` in ticks of 10 kHz, often left empty, when the
//!   time is the 16-bit `PacketCounter` over the update rate; `Acc_*` in m/s², `Gyr_*` in
//!   rad/s (Xsens's calibrated rate of turn).

use super::ImuFormat;

/// The unit of a layout's time column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Clock {
    /// A time: this many seconds a unit, wrapping after `wrap` units when it is a counter.
    Time { scale: f64, wrap: Option<f64> },
    /// A count of readings, wrapping after `wrap`: the time is the count over the rate
    /// given in the header lines.
    Readings { wrap: f64 },
}

/// What a layout asks of the lines around its column line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Fits {
    Any,
    /// Xsens MT Manager: `//` lines before the columns, or tabs between them.
    MtManager,
    /// Xsens DOT: neither.
    NotMtManager,
}

/// One export's columns.
#[derive(Debug)]
pub(super) struct Layout {
    pub format: ImuFormat,
    pub time: &'static str,
    pub clock: Clock,
    pub axes: [&'static str; 3],
    /// The gyroscope's columns in the same file and the factor to rad/s.
    pub gyro: Option<([&'static str; 3], f64)>,
    pub fits: Fits,
}

const DEG: f64 = std::f64::consts::PI / 180.0;
/// A time column in seconds.
const SECONDS: Clock = Clock::Time {
    scale: 1.0,
    wrap: None,
};

/// A phyphox layout: `Time (s)` and the three `axes`.
const fn phyphox(axes: [&'static str; 3]) -> Layout {
    Layout {
        format: ImuFormat::Phyphox,
        time: "Time (s)",
        clock: SECONDS,
        axes,
        gyro: None,
        fits: Fits::Any,
    }
}

/// An Xsens MT Manager layout, timed by the column `time` on `clock`.
const fn mt_manager(time: &'static str, clock: Clock) -> Layout {
    Layout {
        format: ImuFormat::XsensMt,
        time,
        clock,
        axes: ["Acc_X", "Acc_Y", "Acc_Z"],
        gyro: Some((["Gyr_X", "Gyr_Y", "Gyr_Z"], 1.0)),
        fits: Fits::MtManager,
    }
}

/// Every layout read, in the order a header line is tried against them.
pub(super) const LAYOUTS: &[Layout] = &[
    phyphox([
        "Acceleration x (m/s^2)",
        "Acceleration y (m/s^2)",
        "Acceleration z (m/s^2)",
    ]),
    phyphox(["X (m/s^2)", "Y (m/s^2)", "Z (m/s^2)"]),
    Layout {
        format: ImuFormat::SensorLogger,
        time: "seconds_elapsed",
        clock: SECONDS,
        axes: ["x", "y", "z"],
        gyro: None,
        fits: Fits::Any,
    },
    mt_manager(
        "SampleTimeFine",
        Clock::Time {
            scale: 1e-4,
            wrap: Some(4_294_967_296.0),
        },
    ),
    mt_manager("PacketCounter", Clock::Readings { wrap: 65_536.0 }),
    Layout {
        format: ImuFormat::XsensDot,
        time: "SampleTimeFine",
        clock: Clock::Time {
            scale: 1e-6,
            wrap: Some(4_294_967_296.0),
        },
        axes: ["Acc_X", "Acc_Y", "Acc_Z"],
        gyro: Some((["Gyr_X", "Gyr_Y", "Gyr_Z"], DEG)),
        fits: Fits::NotMtManager,
    },
    Layout {
        format: ImuFormat::Plain,
        time: "time_s",
        clock: SECONDS,
        axes: ["acc_x_m_s2", "acc_y_m_s2", "acc_z_m_s2"],
        gyro: Some((["gyr_x_rad_s", "gyr_y_rad_s", "gyr_z_rad_s"], 1.0)),
        fits: Fits::Any,
    },
];

/// phyphox's gyroscope in a zip beside the acceleration (`Gyroscope.csv`, on its own time
/// base): iOS's names, then Android's, read into the readings' three axes, rad/s.
pub(super) const PHYPHOX_GYROSCOPE: &[Layout] = &[
    phyphox(["X (rad/s)", "Y (rad/s)", "Z (rad/s)"]),
    phyphox([
        "Gyroscope x (rad/s)",
        "Gyroscope y (rad/s)",
        "Gyroscope z (rad/s)",
    ]),
];

/// Columns that are refused wherever they are the only acceleration in a header, and why.
pub(super) struct Refused {
    pub columns: &'static [&'static str],
    pub message: &'static str,
}

/// Exports refused by their column names (a header with an accepted layout is read first).
pub(super) const REFUSED: &[Refused] = &[
    Refused {
        columns: &["Linear Acceleration x (m/s^2)", "Linear Acceleration y (m/s^2)", "Linear Acceleration z (m/s^2)"],
        message: "this export has gravity removed (phyphox's \"Linear Acceleration\"), and the measurement needs it: record with phyphox's \"Acceleration with g\" experiment instead and upload its export",
    },
    Refused {
        columns: &["FreeAcc_X", "FreeAcc_Y", "FreeAcc_Z"],
        message: "this export has gravity removed (Xsens's free acceleration, `FreeAcc_X`, `FreeAcc_Y`, `FreeAcc_Z`), and the measurement needs it: export the sensor's acceleration `Acc_X`, `Acc_Y`, `Acc_Z` instead",
    },
    Refused {
        columns: &["FreeAcc_E", "FreeAcc_N", "FreeAcc_U"],
        message: "this export has gravity removed (Xsens's free acceleration, `FreeAcc_E`, `FreeAcc_N`, `FreeAcc_U`), and the measurement needs it: export the sensor's acceleration `Acc_X`, `Acc_Y`, `Acc_Z` instead",
    },
    Refused {
        columns: &["Gyroscope x (rad/s)", "Gyroscope y (rad/s)", "Gyroscope z (rad/s)"],
        message: "this is phyphox's gyroscope alone, without the acceleration: record with \"Acceleration with g\" (or an experiment with the accelerometer) and upload that export, or the zip with both",
    },
    Refused {
        columns: &["X (rad/s)", "Y (rad/s)", "Z (rad/s)"],
        message: "this is phyphox's gyroscope alone, without the acceleration: upload the zip export, which holds `Accelerometer.csv` beside `Gyroscope.csv`, or `Accelerometer.csv` alone",
    },
];

/// What to choose instead when `format`'s readings show that gravity was removed.
pub(super) fn instead(format: ImuFormat) -> &'static str {
    match format {
        ImuFormat::Phyphox => "record with phyphox's \"Acceleration with g\" (or an experiment with the accelerometer, not the linear accelerometer) and upload that export",
        ImuFormat::SensorLogger => "upload Sensor Logger's `TotalAcceleration.csv`, or the zip of the whole recording with the gravity sensor on (its `Accelerometer.csv` is the acceleration without gravity)",
        ImuFormat::XsensDot | ImuFormat::XsensMt => "export the sensor's acceleration `Acc_X`, `Acc_Y`, `Acc_Z`, not the free acceleration",
        ImuFormat::Plain => "export the acceleration with gravity (a phone at rest reads about 9.81 m/s² or 1 g)",
    }
}

/// The rate an Xsens MT Manager header gives (`// Update Rate: 100.0Hz`, or
/// `Acquisition frequency: 100 Hz`), Hz, from the lines before the columns.
pub(super) fn header_rate_hz(lines: &[&str]) -> Option<f64> {
    lines.iter().find_map(|line| {
        let lower = line.to_ascii_lowercase();
        let named = [
            "update rate",
            "acquisition frequency",
            "sample rate",
            "sampling rate",
        ];
        if !named.iter().any(|n| lower.contains(n)) {
            return None;
        }
        let after = lower.split_once(':')?.1.trim_start();
        let end = after
            .find(|c: char| !(c.is_ascii_digit() || c == '.'))
            .unwrap_or(after.len());
        after[..end]
            .parse::<f64>()
            .ok()
            .filter(|hz| *hz > 0.0 && hz.is_finite())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rate_is_read_from_the_header_forms_the_apps_write() {
        // MT Manager 2019-2020 ("// Update Rate: 100.0Hz", as in OpenSim's OpenSense
        // example), 2022 (indented under "// Device settings:"), and a plain
        // "Acquisition frequency: 100 Hz" line.
        assert_eq!(
            header_rate_hz(&["// Start Time: Unknown", "// Update Rate: 100.0Hz"]),
            Some(100.0)
        );
        assert_eq!(
            header_rate_hz(&["// Device settings: ", "//  Update Rate: 60.0Hz"]),
            Some(60.0)
        );
        assert_eq!(
            header_rate_hz(&["Acquisition frequency: 100 Hz"]),
            Some(100.0)
        );
        assert_eq!(
            header_rate_hz(&[
                "// Filter Profile: human (46.1)",
                "// Firmware Version: 4.0.2"
            ]),
            None
        );
        assert_eq!(header_rate_hz(&["// Update Rate: unknown"]), None);
    }

    #[test]
    fn every_format_has_a_layout_and_every_layout_names_distinct_columns() {
        for format in ImuFormat::ALL {
            assert!(LAYOUTS.iter().any(|l| l.format == format), "{format:?}");
        }
        for l in LAYOUTS.iter().chain(PHYPHOX_GYROSCOPE) {
            let mut names = vec![l.time];
            names.extend(l.axes);
            names.extend(l.gyro.iter().flat_map(|g| g.0));
            let mut sorted = names.clone();
            sorted.sort();
            sorted.dedup();
            assert_eq!(sorted.len(), names.len(), "{l:?}");
        }
    }
}
