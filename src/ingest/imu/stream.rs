//! An export read as it is unpacked from a zip: its text arrives in chunks, each cut at its
//! last line end and read into readings before the next is unpacked, so no more than a
//! chunk of the file's text is held at once, whatever it unpacks to. The rows are the same
//! as [`super::read_rows`] gives for the whole text, and their problems name the same lines.

use super::{head, Assembly, Layout, RowSpec, Rows, HEADER_LINES};
use crate::problem::InvalidInput;

/// Bytes unpacked at a time.
const CHUNK_BYTES: usize = 1 << 20;
/// The header is looked for in at most this many first bytes (64 lines of an app's
/// header come to a few KiB).
const HEAD_BYTES: usize = 1 << 20;
/// A longer line is no row of readings (as a lab trial's CSV line).
pub(super) const MAX_LINE_BYTES: usize = crate::ingest::MAX_LINE_BYTES;
/// The most readings one file of a zip may hold: 33 minutes at 500 Hz. It bounds what the
/// readings take in memory (56 bytes each with a gyroscope) when the text is small per row.
pub(super) const MAX_ROWS: usize = crate::ingest::MAX_ROWS;

/// A source of the file's bytes: fills the buffer's start and says how many it gave (0 at
/// the end), or why it will not give more.
pub(super) type Fill<'a> = dyn FnMut(&mut [u8]) -> Result<usize, InvalidInput> + 'a;

/// The rows of the export `fill` gives, read as one of `wanted` (and `refuse` as
/// [`super::header::find_header`]'s).
pub(super) fn read_rows_from(
    fill: &mut Fill<'_>,
    wanted: &[&'static Layout],
    refuse: bool,
) -> Result<Rows, InvalidInput> {
    let mut buf: Vec<u8> = Vec::with_capacity(CHUNK_BYTES);
    let mut end = top_up(fill, &mut buf, HEAD_BYTES, true)?;
    let whole = if end {
        buf.len()
    } else {
        after_last_line(&buf)
    };
    let (header, data_start) = head(&buf[..whole], wanted, refuse)?;
    let spec = RowSpec::of(&header);
    let mut all = Assembly::new(&header, 0);
    buf.drain(..data_start);
    // The offset in the file of `buf[0]`, for a problem's byte offset.
    let mut offset = data_start;
    loop {
        if !end {
            end = top_up(fill, &mut buf, CHUNK_BYTES, false)?;
        }
        let cut = if end {
            buf.len()
        } else {
            after_last_line(&buf)
        };
        all.push(spec.read_part(&buf[..cut], offset))?;
        if all.t.len() > MAX_ROWS {
            return Err(super::problem(None, None, format!(
                "the file holds more than {MAX_ROWS} readings (over half an hour at 500 Hz): upload a recording of a few minutes"
            )));
        }
        offset += cut;
        buf.drain(..cut);
        if end {
            break;
        }
        if buf.len() > MAX_LINE_BYTES {
            return Err(super::problem(Some(all.before as u64 + 1), None, format!(
                "the line is longer than {} KiB: this is not a file of readings; upload the app's export as it is",
                MAX_LINE_BYTES >> 10
            )));
        }
    }
    Ok(all.rows(&header))
}

/// Unpack into `buf` until it holds `to` bytes (or, with `lines`, the first
/// [`HEADER_LINES`] whole lines) or the file ends; whether it ended.
fn top_up(
    fill: &mut Fill<'_>,
    buf: &mut Vec<u8>,
    to: usize,
    lines: bool,
) -> Result<bool, InvalidInput> {
    // Line ends among the bytes this call added (the head is looked for in an empty buffer).
    let mut line_ends = 0;
    while buf.len() < to {
        if lines && line_ends >= HEADER_LINES {
            return Ok(false);
        }
        let had = buf.len();
        buf.resize(to, 0);
        let n = match fill(&mut buf[had..]) {
            Ok(n) => n,
            Err(e) => {
                buf.truncate(had);
                return Err(e);
            }
        };
        buf.truncate(had + n);
        if n == 0 {
            return Ok(true);
        }
        line_ends += buf[had..].iter().filter(|&&b| b == b'\n').count();
    }
    Ok(false)
}

/// The length of `bytes` up to and with its last line end (0 without one).
fn after_last_line(bytes: &[u8]) -> usize {
    bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1)
}

#[cfg(test)]
mod tests {
    use super::super::{candidates, read_rows};
    use super::*;

    /// A source giving `text` at most `step` bytes a call, as a decompressor may.
    fn source(
        text: &[u8],
        step: usize,
    ) -> impl FnMut(&mut [u8]) -> Result<usize, InvalidInput> + '_ {
        let mut at = 0;
        move |buf: &mut [u8]| {
            let n = step.min(buf.len()).min(text.len() - at);
            buf[..n].copy_from_slice(&text[at..at + n]);
            at += n;
            Ok(n)
        }
    }

    fn plain(n: usize, bad: Option<usize>) -> String {
        let mut text =
            "time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s\n"
                .to_string();
        for i in 0..n {
            let x = if Some(i) == bad {
                "x".to_string()
            } else {
                i.to_string()
            };
            text.push_str(&format!(
                "{},{x},{},9.8,{},0,0\n",
                i as f64 / 100.0,
                2 * i,
                0.5 * i as f64
            ));
        }
        text
    }

    #[test]
    fn an_export_read_in_chunks_is_the_export_read_whole() {
        // Over three chunks of text, so lines are cut at chunk ends; handed over in odd
        // steps. The whole text read at once is the reference.
        let n = 3 * CHUNK_BYTES / 30;
        let text = plain(n, None);
        assert!(text.len() > 2 * CHUNK_BYTES);
        let want = read_rows(text.as_bytes(), None).expect("read whole");
        for step in [7_777, CHUNK_BYTES] {
            let got = read_rows_from(&mut source(text.as_bytes(), step), &candidates(None), true)
                .expect("read in chunks");
            assert_eq!(
                (got.t.len(), &got.t, &got.acc, &got.gyro),
                (n, &want.t, &want.acc, &want.gyro),
                "step {step}"
            );
        }
        // A bad cell after the first chunk is named by its line in the file (the header is
        // line 1), as when read whole.
        let bad = plain(n, Some(n - 5));
        let e = read_rows_from(&mut source(bad.as_bytes(), 10_000), &candidates(None), true)
            .err()
            .expect("refused");
        assert_eq!(
            (e.problems[0].line, e.problems[0].column.as_deref()),
            (Some(n as u64 - 5 + 2), Some("acc_x_m_s2")),
            "{e}"
        );
    }

    #[test]
    fn a_file_without_line_ends_is_refused_after_its_first_chunk() {
        // A zip bomb of zeros: nothing but one endless line. It is refused after the head
        // is read, without unpacking the rest.
        let zeros = vec![b'0'; 50 * CHUNK_BYTES];
        let mut given = 0;
        let mut fill = |buf: &mut [u8]| -> Result<usize, InvalidInput> {
            let n = buf.len().min(zeros.len() - given);
            buf[..n].copy_from_slice(&zeros[given..given + n]);
            given += n;
            Ok(n)
        };
        let e = read_rows_from(&mut fill, &candidates(None), true)
            .err()
            .expect("refused");
        assert!(e.to_string().contains("no header"), "{e}");
        assert!(given <= HEAD_BYTES, "{given} bytes unpacked");
        // A header, then one endless line.
        let mut long = plain(10, None).into_bytes();
        long.extend(std::iter::repeat_n(b'1', 4 * CHUNK_BYTES));
        let e = read_rows_from(&mut source(&long, CHUNK_BYTES), &candidates(None), true)
            .err()
            .expect("refused");
        assert!(
            e.to_string().contains("longer than 64 KiB") && e.problems[0].line == Some(12),
            "{e}"
        );
    }

    #[test]
    fn a_file_of_more_readings_than_the_bound_is_refused() {
        // Short lines: a million readings in a few MiB of text.
        let mut text = "time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2\n".to_string();
        for i in 0..MAX_ROWS + 10 {
            text.push_str(&format!("{i},0,0,9\n"));
        }
        let e = read_rows_from(
            &mut source(text.as_bytes(), CHUNK_BYTES),
            &candidates(None),
            true,
        )
        .err()
        .expect("refused");
        assert!(e.to_string().contains("more than 1000000 readings"), "{e}");
    }
}
