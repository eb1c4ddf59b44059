//! A file of the wrong kind told by its first bytes, before any text is parsed: a picture,
//! a PDF, an Excel or Word file, an old Excel file, or a zip where none is read. The
//! message names what the file is and what to upload instead.

/// What to do instead, for every kind refused.
const INSTEAD: &str = "export the recording as CSV (comma-separated text) and upload that";

/// How far into a zip its entry names are looked for (the first entry's name is near the
/// start; the central directory, at the end, names them all).
const ZIP_LOOK_BYTES: usize = 64 << 10;

/// What the bytes are, in words, when they are a kind of file no upload is: `None` for
/// anything else (text, a C3D file, and a zip when `zip_expected`: a phone app's export).
pub fn wrong_kind(bytes: &[u8], zip_expected: bool) -> Option<&'static str> {
    const KINDS: &[(&[u8], &str)] = &[
        (b"\x89PNG\r\n\x1a\n", "a picture (PNG)"),
        (b"\xFF\xD8\xFF", "a picture (JPEG)"),
        (b"GIF87a", "a picture (GIF)"),
        (b"GIF89a", "a picture (GIF)"),
        (b"%PDF-", "a PDF document"),
        (
            b"\xD0\xCF\x11\xE0\xA1\xB1\x1A\xE1",
            "an Excel or Word file in the old format (.xls or .doc)",
        ),
    ];
    if let Some((_, what)) = KINDS.iter().find(|(magic, _)| bytes.starts_with(magic)) {
        return Some(what);
    }
    if !crate::ingest::imu::archive::is_zip(bytes) {
        return None;
    }
    let has = |name: &[u8]| {
        let head = &bytes[..bytes.len().min(ZIP_LOOK_BYTES)];
        let tail = &bytes[bytes.len().saturating_sub(ZIP_LOOK_BYTES)..];
        [head, tail]
            .iter()
            .any(|part| part.windows(name.len()).any(|w| w == name))
    };
    if has(b"[Content_Types].xml") {
        return Some(if has(b"xl/") {
            "an Excel workbook (.xlsx)"
        } else if has(b"word/") {
            "a Word document (.docx)"
        } else {
            "an Office document (.xlsx, .docx or .pptx)"
        });
    }
    (!zip_expected).then_some("a zip archive")
}

/// The sentence for a file of the wrong kind: "This is a picture (PNG), not a trial file:
/// export …". `None` when [`wrong_kind`] finds nothing.
pub fn wrong_kind_message(bytes: &[u8], zip_expected: bool) -> Option<String> {
    wrong_kind(bytes, zip_expected)
        .map(|what| format!("This is {what}, not a trial file: {INSTEAD}."))
}

/// The problem with `bytes` as an upload's `file`, when they are of the wrong kind.
pub fn check(bytes: &[u8], zip_expected: bool) -> Result<(), crate::problem::InvalidInput> {
    match wrong_kind_message(bytes, zip_expected) {
        Some(m) => Err(crate::problem::InvalidInput::field("file", m)),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zip_with(names: &[&str]) -> Vec<u8> {
        let mut out = b"PK\x03\x04".to_vec();
        out.extend_from_slice(&[0; 26]);
        for n in names {
            out.extend_from_slice(n.as_bytes());
            out.extend_from_slice(b"....");
        }
        out
    }

    #[test]
    fn pictures_and_documents_are_named_by_their_first_bytes() {
        let cases: &[(&[u8], &str)] = &[
            (b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR", "a picture (PNG)"),
            (b"\xFF\xD8\xFF\xE0\0\x10JFIF", "a picture (JPEG)"),
            (b"GIF89a\x01\0", "a picture (GIF)"),
            (b"GIF87a\x01\0", "a picture (GIF)"),
            (b"%PDF-1.7\n", "a PDF document"),
            (
                b"\xD0\xCF\x11\xE0\xA1\xB1\x1A\xE1\0\0",
                "an Excel or Word file in the old format (.xls or .doc)",
            ),
        ];
        for (bytes, what) in cases {
            assert_eq!(wrong_kind(bytes, false), Some(*what));
            assert_eq!(wrong_kind(bytes, true), Some(*what), "a zip expected");
        }
        assert_eq!(
            wrong_kind_message(b"\x89PNG\r\n\x1a\n", false).as_deref(),
            Some("This is a picture (PNG), not a trial file: export the recording as CSV (comma-separated text) and upload that.")
        );
    }

    #[test]
    fn office_files_are_told_from_other_zips() {
        let xlsx = zip_with(&["[Content_Types].xml", "xl/workbook.xml"]);
        assert_eq!(wrong_kind(&xlsx, true), Some("an Excel workbook (.xlsx)"));
        let docx = zip_with(&["[Content_Types].xml", "word/document.xml"]);
        assert_eq!(wrong_kind(&docx, false), Some("a Word document (.docx)"));
        let export = zip_with(&["Accelerometer.csv", "meta/device.csv"]);
        assert_eq!(wrong_kind(&export, true), None, "a phone app's export");
        assert_eq!(wrong_kind(&export, false), Some("a zip archive"));
    }

    #[test]
    fn text_and_c3d_pass() {
        assert_eq!(wrong_kind(b"time_s,grf_y_n,grf_z_n\n0,0,0\n", false), None);
        assert_eq!(wrong_kind(b"{\"columns\": {}}", false), None);
        assert_eq!(wrong_kind(b"", false), None);
        let mut c3d = vec![0u8; 512];
        c3d[0] = 2;
        c3d[1] = 0x50;
        assert_eq!(wrong_kind(&c3d, false), None);
    }
}
