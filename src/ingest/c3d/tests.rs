//! Unit tests of the C3D reader and import, on files written by the small writer below
//! (Intel format; the numbers in the tests are chosen by hand, not taken from the code).

use super::hooves::contacts;
use super::markers::map_markers;
use super::*;
use proptest::prelude::*;

/// A parameter value for the test writer.
#[derive(Clone)]
pub(super) enum P {
    Int(Vec<i16>, Vec<u8>),
    Float(Vec<f32>, Vec<u8>),
    Chars(Vec<String>, u8),
}

/// A numeric parameter's record after its name: the bytes per value, the dimensions, and
/// the values' little-endian `bytes`.
fn numbers(rec: &mut Vec<u8>, size: u8, dims: &[u8], bytes: impl Iterator<Item = u8>) {
    rec.push(size);
    rec.push(dims.len() as u8);
    rec.extend_from_slice(dims);
    rec.extend(bytes);
}

/// A minimal C3D writer: groups POINT, ANALOG, FORCE_PLATFORM with the given parameters,
/// and the frames (points then analog, float when `scale < 0`).
pub(super) struct Writer {
    pub params: Vec<(&'static str, &'static str, P)>,
    pub scale: f32,
    pub frames: Vec<(Vec<[f32; 4]>, Vec<f32>)>,
}

impl Writer {
    pub fn bytes(&self) -> Vec<u8> {
        let groups = ["POINT", "ANALOG", "FORCE_PLATFORM"];
        let mut section = vec![0x01, 0x50, 0, 84];
        for (g, name) in groups.iter().enumerate() {
            let id = -((g + 1) as i8);
            section.push(name.len() as u8);
            section.push(id as u8);
            section.extend_from_slice(name.as_bytes());
            section.extend_from_slice(&3i16.to_le_bytes());
            section.push(0);
        }
        for (group, name, value) in &self.params {
            let id = groups.iter().position(|g| g == group).expect("known group") as i8 + 1;
            let mut rec = Vec::new();
            match value {
                P::Int(v, dims) => {
                    numbers(&mut rec, 2, dims, v.iter().flat_map(|x| x.to_le_bytes()));
                }
                P::Float(v, dims) => {
                    numbers(&mut rec, 4, dims, v.iter().flat_map(|x| x.to_le_bytes()));
                }
                P::Chars(v, len) => {
                    rec.push(-1i8 as u8);
                    rec.push(2);
                    rec.push(*len);
                    rec.push(v.len() as u8);
                    for s in v {
                        let mut b = s.as_bytes().to_vec();
                        b.resize(*len as usize, b' ');
                        rec.extend_from_slice(&b);
                    }
                }
            }
            rec.push(0); // description length
            section.push(name.len() as u8);
            section.push(id as u8);
            section.extend_from_slice(name.as_bytes());
            section.extend_from_slice(&((rec.len() + 2) as i16).to_le_bytes());
            section.extend_from_slice(&rec);
        }
        section.extend_from_slice(&[0, 0]);
        let blocks = section.len().div_ceil(512);
        section[2] = blocks as u8;
        section.resize(blocks * 512, 0);
        let data_start = 2 + blocks;
        let mut header = vec![0u8; 512];
        header[0] = 2;
        header[1] = 0x50;
        let n = self.frames.len() as u16;
        header[6..8].copy_from_slice(&1u16.to_le_bytes());
        header[8..10].copy_from_slice(&n.to_le_bytes());
        header[16..18].copy_from_slice(&(data_start as u16).to_le_bytes());
        let mut out = header;
        out.extend_from_slice(&section);
        for (points, analog) in &self.frames {
            for v in points.iter().flatten().chain(analog) {
                if self.scale < 0.0 {
                    out.extend_from_slice(&v.to_le_bytes());
                } else {
                    out.extend_from_slice(&(*v as i16).to_le_bytes());
                }
            }
        }
        out.resize(out.len().div_ceil(512) * 512, 0);
        out
    }
}

/// One marker `label` moving along x at 1 m/s (mm), no analog, `frames` frames at 100 Hz.
fn one_marker(scale: f32, frames: usize) -> Writer {
    Writer {
        params: vec![
            ("POINT", "USED", P::Int(vec![1], vec![])),
            ("POINT", "SCALE", P::Float(vec![scale], vec![])),
            ("POINT", "RATE", P::Float(vec![100.0], vec![])),
            ("POINT", "UNITS", P::Chars(vec!["mm".into()], 2)),
            (
                "POINT",
                "LABELS",
                P::Chars(vec!["Horse:Withers".into()], 13),
            ),
        ],
        scale,
        frames: (0..frames)
            .map(|i| {
                // Integer files hold coordinates / scale.
                let k = if scale > 0.0 { 1.0 / scale } else { 1.0 };
                (
                    vec![[(10 * i) as f32 * k, 20.0 * k, 1500.0 * k, 0.0]],
                    vec![],
                )
            })
            .collect(),
    }
}

#[test]
fn integer_points_are_multiplied_by_point_scale() {
    let c = read(&one_marker(0.5, 3).bytes()).expect("reads");
    assert_eq!(c.processor, reader::Processor::Intel);
    assert_eq!(c.point_labels, vec!["Horse:Withers"]);
    assert_eq!(c.points[0][2], [20.0, 20.0, 1500.0]);
    assert_eq!(c.frames(), 3);
}

#[test]
fn float_points_are_read_as_stored_and_a_negative_residual_is_a_gap() {
    let mut w = one_marker(-0.1, 4);
    w.frames[1].0[0][3] = -1.0;
    let c = read(&w.bytes()).expect("reads");
    assert_eq!(c.points[0][2], [20.0, 20.0, 1500.0]);
    assert!(c.points[0][1].iter().all(|v| v.is_nan()));
}

#[test]
fn a_missing_rate_is_named() {
    let mut w = one_marker(-0.1, 3);
    w.params.retain(|p| p.1 != "RATE");
    let e = read(&w.bytes()).unwrap_err();
    assert_eq!(e.0, "C3D parameter POINT:RATE is missing");
}

#[test]
fn a_truncated_file_is_an_error_naming_the_data_section() {
    let bytes = one_marker(-0.1, 400).bytes();
    let e = read(&bytes[..bytes.len() - 1024]).unwrap_err();
    assert!(e.0.contains("truncated"), "{}", e.0);
    let e = read(&bytes[..700]).unwrap_err();
    assert!(
        e.0.contains("truncated") || e.0.contains("parameter"),
        "{}",
        e.0
    );
    assert!(read(&bytes[..100])
        .unwrap_err()
        .0
        .contains("not a C3D file"));
}

#[test]
fn axes_and_travel_are_read_and_removed_from_the_metadata() {
    let mut p = Problems::default();
    let mut f: BTreeMap<String, String> = [("axes", "-y,Z"), ("Travel", "-"), ("side", "left")]
        .into_iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    let a = take_axes(&mut f, &mut p);
    assert_eq!(p.len(), 0);
    assert_eq!(
        a.craniocaudal,
        Axis {
            index: 1,
            sign: -1.0
        }
    );
    assert_eq!(
        a.vertical,
        Axis {
            index: 2,
            sign: 1.0
        }
    );
    assert_eq!(a.travel, Some(-1.0));
    assert_eq!(f.keys().collect::<Vec<_>>(), vec!["side"]);
    let mut f: BTreeMap<String, String> = [("axes".to_string(), "x,x".to_string())].into();
    take_axes(&mut f, &mut p);
    assert_eq!(p.len(), 1);
}

#[test]
fn labels_map_case_insensitively_without_the_subject_prefix() {
    let labels: Vec<String> = ["Horse:WITHERS", "LF_hoof", "LASI"]
        .map(String::from)
        .to_vec();
    let options = IngestOptions {
        marker_map: [("lf_HOOF".to_string(), "fore_coffin".to_string())].into(),
    };
    let (mut p, mut w, mut ignored) = (Problems::default(), Vec::new(), Vec::new());
    let m = map_markers(&labels, &options, &mut p, &mut w, &mut ignored);
    assert_eq!(
        m,
        vec![(0, "withers".to_string()), (1, "fore_coffin".to_string())]
    );
    assert_eq!(ignored, vec!["C3D point `LASI`"]);
    assert!(w.is_empty());
}

#[test]
fn a_contact_is_the_positive_run_around_a_threshold_crossing() {
    let fz = [0.0, 10.0, 60.0, 80.0, 5.0, 0.0, 20.0, 0.0, -3.0, 70.0];
    assert_eq!(contacts(&fz, 50.0), vec![(1, 5), (9, 10)]);
}

#[test]
fn a_file_without_plates_is_refused_with_the_reason() {
    let e = parse(
        &one_marker(-0.1, 30).bytes(),
        &BTreeMap::new(),
        &IngestOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("FORCE_PLATFORM:USED"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Random bytes after a plausible header, and random cuts and flips of a valid file,
    /// never panic: they read or are rejected.
    #[test]
    fn the_reader_never_panics(
        cut in 0usize..3000,
        flips in proptest::collection::vec((0usize..3000, any::<u8>()), 0..8),
        noise in proptest::collection::vec(any::<u8>(), 0..2048),
    ) {
        let mut bytes = one_marker(-0.1, 40).bytes();
        for (at, b) in flips {
            let n = bytes.len();
            bytes[at % n] = b;
        }
        bytes.truncate(cut.max(1));
        let _ = read(&bytes);
        let _ = parse(&bytes, &BTreeMap::new(), &IngestOptions::default());
        let mut junk = vec![2u8, 0x50];
        junk.extend(noise);
        let _ = read(&junk);
    }
}
