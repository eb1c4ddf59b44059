//! The reading of single CSV exports: formats, headers, separators, refusals and the
//! reading in parts; their time base in [`time_base`].

use super::rows::PARALLEL_BYTES;
use super::*;

mod time_base;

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
    let file =
        parse((lines.join("\n") + "\n").as_bytes(), None).expect("a repeated reading is left out");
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
    let mostly = format!("{head}0,0,0,9.8\n0.01,0,0,9.8\n0.02,0,0,9.8\n5,0,0,9.8\n5.01,0,0,9.8\n");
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
    // The first problem the file of `lines` is refused with is on `line`, in `column`.
    let assert_first_problem = |lines: &[String], line: usize, column: &str| {
        let e = read_rows((lines.join("\n") + "\n").as_bytes(), None)
            .err()
            .expect("refused");
        assert_eq!(
            (e.problems[0].line, e.problems[0].column.as_deref()),
            (Some(line as u64), Some(column)),
            "{e}"
        );
    };
    assert_first_problem(&lines, n / 3 + 1, "acc_x_m_s2");
    lines[n / 3] = "1,2,3,9.8,0,0,0".to_string();
    assert_first_problem(&lines, n - 10 + 1, "acc_y_m_s2");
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
fn an_mt_manager_export_without_times_or_a_rate_line_takes_its_rate_from_the_velocity_increments() {
    // As the Moving Reality exports are: `//` lines without a rate, `SampleTimeFine`
    // empty, the 16-bit counter, and `VelInc_*` = Acc · (1/60 s) at 60 Hz.
    let mut text = String::from(
        "// General information:\n//  MT Manager version: 2019.2.0\n// Coordinate system: ENU\n",
    );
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
    let free =
        "DeviceTag: horse\nPacketCounter,SampleTimeFine,FreeAcc_X,FreeAcc_Y,FreeAcc_Z\n0,0,0,0,0\n";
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
