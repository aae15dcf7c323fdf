//! PCD reader and writer tests: round trips, the header variants the reader accepts, and
//! malformed input (which must fail with a clear message, never panic).

use lense_core::Point;
use proptest::prelude::*;

use super::*;

const ENCODINGS: [Encoding; 3] = [
    Encoding::Ascii,
    Encoding::Binary,
    Encoding::BinaryCompressed,
];

fn sample(normals: bool, curvature: bool) -> PointCloud {
    let points: Vec<Point> = (0..50)
        .map(|i| {
            let t = i as f32;
            Point::xyz_rgb(
                t * 0.013 - 0.3,
                (t * 0.7).sin() * 1e-3,
                1.0 / (t + 1.0),
                i as u8 * 5,
                255 - i as u8,
                17,
            )
        })
        .collect();
    let n = points.len();
    PointCloud {
        normals: normals.then(|| {
            (0..n)
                .map(|i| {
                    if i == 3 {
                        [f32::NAN; 3]
                    } else {
                        [0.6, -0.8, i as f32 * 1e-7]
                    }
                })
                .collect()
        }),
        curvatures: curvature.then(|| (0..n).map(|i| i as f32 * 0.0031).collect()),
        viewpoint: [0.5, -1.25, 2.0],
        points,
        dropped_non_finite: 0,
    }
}

/// Equality that treats NaN normals as equal to NaN.
fn same(a: &PointCloud, b: &PointCloud) -> bool {
    let bits = |c: &PointCloud| {
        c.normals
            .as_ref()
            .map(|v| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>())
    };
    a.points == b.points
        && bits(a) == bits(b)
        && a.curvatures == b.curvatures
        && a.viewpoint == b.viewpoint
        && a.dropped_non_finite == b.dropped_non_finite
}

#[test]
fn round_trips_every_encoding_and_field_layout() {
    for encoding in ENCODINGS {
        for (normals, curvature) in [(false, false), (true, false), (false, true), (true, true)] {
            let cloud = sample(normals, curvature);
            let bytes = to_bytes(&cloud, encoding).unwrap();
            let back = parse(&bytes).unwrap();
            assert!(
                same(&cloud, &back),
                "{encoding:?} normals={normals} curvature={curvature}"
            );
        }
    }
}

#[test]
fn round_trips_an_empty_cloud_and_a_file_on_disk() {
    for encoding in ENCODINGS {
        let empty = PointCloud::default();
        assert!(same(
            &parse(&to_bytes(&empty, encoding).unwrap()).unwrap(),
            &empty
        ));
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.pcd");
    let cloud = sample(true, true);
    write(&path, &cloud, Encoding::BinaryCompressed).unwrap();
    assert!(same(&read(&path).unwrap(), &cloud));
}

#[test]
fn writer_rejects_misaligned_attributes() {
    let mut cloud = sample(true, false);
    cloud.normals.as_mut().unwrap().pop();
    let err = to_bytes(&cloud, Encoding::Binary).unwrap_err();
    assert_eq!(
        err.to_string(),
        "cannot write PCD: normals has 49 entries for 50 points"
    );
}

#[test]
fn compressed_output_is_field_major_and_smaller_than_binary() {
    let cloud = PointCloud::from_points(vec![Point::xyz(1.0, 2.0, 3.0); 400]);
    let binary = to_bytes(&cloud, Encoding::Binary).unwrap();
    let compressed = to_bytes(&cloud, Encoding::BinaryCompressed).unwrap();
    assert!(
        compressed.len() < binary.len() / 4,
        "{} vs {}",
        compressed.len(),
        binary.len()
    );
}

fn text(header: &str, data: &str) -> Vec<u8> {
    format!("{header}\n{data}").into_bytes()
}

#[test]
fn reads_a_v05_header_without_type_and_count() {
    let bytes = text(
        "VERSION .5\nFIELDS x y z\nSIZE 4 4 4\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii",
        "1 2 3\n4 5 6\n",
    );
    let cloud = parse(&bytes).unwrap();
    assert_eq!(
        cloud.points,
        vec![Point::xyz(1.0, 2.0, 3.0), Point::xyz(4.0, 5.0, 6.0)]
    );
    assert_eq!(cloud.viewpoint, [0.0; 3]);
}

#[test]
fn reads_a_header_with_points_but_no_width_and_columns_for_fields() {
    // Early (v0.5) writers: COLUMNS instead of FIELDS, POINTS without WIDTH or HEIGHT.
    let bytes = text(
        "VERSION .5\nCOLUMNS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 2\nDATA ascii",
        "1 2 3\n4 5 6\n",
    );
    let cloud = parse(&bytes).unwrap();
    assert_eq!(
        cloud.points,
        vec![Point::xyz(1.0, 2.0, 3.0), Point::xyz(4.0, 5.0, 6.0)]
    );
    // v0.6: no VIEWPOINT line, so the sensor sits at the origin.
    let bytes = text(
        "VERSION 0.6\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii",
        "1 2 3\n",
    );
    assert_eq!(parse(&bytes).unwrap().viewpoint, [0.0; 3]);
    assert_eq!(
        error(b"FIELDS x y z\nSIZE 4 4 4\nDATA ascii\n"),
        "PCD header line 3: no WIDTH line"
    );
}

#[test]
fn reads_every_colour_form_in_ascii() {
    let packed = f32::from_bits(0x00_11_22_33);
    for (field, kind, value) in [
        ("rgb", "F", format!("{packed:e}")),
        ("rgb", "U", format!("{}", 0x00_11_22_33u32)),
        ("rgba", "U", format!("{}", 0xff_11_22_33u32)),
        ("rgba", "I", format!("{}", 0xff_11_22_33u32 as i32)),
    ] {
        let header = format!(
            "FIELDS x y z {field}\nSIZE 4 4 4 4\nTYPE F F F {kind}\nCOUNT 1 1 1 1\nWIDTH 1\nDATA ascii"
        );
        let cloud = parse(&text(&header, &format!("0 0 1 {value}\n"))).unwrap();
        assert_eq!(
            cloud.points,
            vec![Point::xyz_rgb(0.0, 0.0, 1.0, 0x11, 0x22, 0x33)],
            "{field} {kind}"
        );
    }
}

/// Packs values little-endian.
fn le(parts: &[&[u8]]) -> Vec<u8> {
    parts.concat()
}

#[test]
fn reads_any_binary_layout_skipping_unused_fields() {
    // x as F8, y as I2, z as U1, a 3-element padding field, rgba as U4, curvature.
    let header = "FIELDS x _ y z rgba curvature\nSIZE 8 1 2 1 4 4\nTYPE F U I U U F\nCOUNT 1 3 1 1 1 1\n\
                  WIDTH 2\nHEIGHT 1\nVIEWPOINT 1 2 3 1 0 0 0\nPOINTS 2\nDATA binary\n";
    let point = |x: f64, y: i16, z: u8, rgba: u32, c: f32| {
        le(&[
            &x.to_le_bytes(),
            &[9, 9, 9],
            &y.to_le_bytes(),
            &[z],
            &rgba.to_le_bytes(),
            &c.to_le_bytes(),
        ])
    };
    let mut bytes = header.as_bytes().to_vec();
    bytes.extend(point(0.25, -3, 7, 0x80_01_02_03, 0.5));
    bytes.extend(point(-1.5, 300, 255, 0x00_ff_fe_fd, 0.25));
    let cloud = parse(&bytes).unwrap();
    assert_eq!(
        cloud.points,
        vec![
            Point::xyz_rgb(0.25, -3.0, 7.0, 1, 2, 3),
            Point::xyz_rgb(-1.5, 300.0, 255.0, 0xff, 0xfe, 0xfd)
        ]
    );
    assert_eq!(cloud.curvatures, Some(vec![0.5, 0.25]));
    assert_eq!(cloud.normals, None);
    assert_eq!(cloud.viewpoint, [1.0, 2.0, 3.0]);
}

#[test]
fn drops_and_counts_nan_points_of_an_organised_cloud() {
    let header = "FIELDS x y z normal_x normal_y normal_z\nSIZE 4 4 4 4 4 4\nTYPE F F F F F F\nCOUNT 1 1 1 1 1 1\n\
                  WIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA ascii";
    let data = "nan nan nan 0 0 0\n1 1 1 0 0 1\n\n2 2 2 0 1 0\nNaN 0 0 0 0 0\n";
    let cloud = parse(&text(header, data)).unwrap();
    assert_eq!(
        cloud.points,
        vec![Point::xyz(1.0, 1.0, 1.0), Point::xyz(2.0, 2.0, 2.0)]
    );
    assert_eq!(cloud.normals, Some(vec![[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]));
    assert_eq!(cloud.dropped_non_finite, 2);
}

fn error(bytes: &[u8]) -> String {
    parse(bytes).unwrap_err().to_string()
}

const XYZ: &str = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";

#[test]
fn malformed_headers_say_what_is_wrong() {
    let h = |rest: &str| error(format!("{XYZ}{rest}\n").as_bytes());
    assert_eq!(
        h("WIDTH 3\nPOINTS 2\nDATA ascii"),
        "PCD header line 7: POINTS 2 disagrees with WIDTH × HEIGHT = 3 × 1"
    );
    assert_eq!(h("WIDTH 1"), "PCD header line 6: no DATA line");
    assert_eq!(
        h("WIDTH 1\nDATA zip"),
        "PCD header line 6: unknown DATA encoding \"zip\""
    );
    assert_eq!(h("WIDTH x\nDATA ascii"), "PCD header line 5: bad WIDTH");
    assert_eq!(
        h("WIDTH 4000000000000\nHEIGHT 4000000000000\nDATA binary"),
        "PCD header line 7: WIDTH × HEIGHT overflows"
    );
    assert_eq!(
        error(b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F D\nWIDTH 1\nDATA ascii\n"),
        "PCD header line 3: unknown TYPE \"D\" (expected I, U or F)"
    );
    assert_eq!(
        error(b"FIELDS x y\nSIZE 4 4\nWIDTH 1\nDATA ascii\n"),
        "PCD header line 4: no z field"
    );
    assert_eq!(
        error(b"FIELDS x y z\nSIZE 4 4 3\nWIDTH 1\nDATA ascii\n"),
        "PCD header line 4: field \"z\": SIZE 3 is not valid for TYPE Float"
    );
    assert_eq!(
        error(b"FIELDS x y z\nSIZE 4 4\nWIDTH 1\nDATA ascii\n"),
        "PCD header line 4: 3 FIELDS but 2 SIZE, 3 TYPE and 3 COUNT entries"
    );
    assert_eq!(
        error(
            b"FIELDS x y z rgb\nSIZE 4 4 4 2\nTYPE F F F U\nWIDTH 1\nDATA binary\n12345678901234"
        ),
        "PCD field \"rgb\": colour must be 4 bytes, SIZE is 2"
    );
    assert_eq!(error(b"\xff\xfe\n"), "PCD header line 1: not text");
    assert_eq!(
        error(b"HELLO 1\n"),
        "PCD header line 1: unknown header key \"HELLO\""
    );
}

/// Issue 17: a 100 MB file of zero bytes named `.pcd` gave a 200 MB message (the header line
/// quoted whole, after scanning all of it); a long token is quoted as a short excerpt.
#[test]
fn errors_quote_a_short_excerpt_of_the_offending_input() {
    let zeros = error(&vec![0u8; 100 << 20]);
    assert!(zeros.len() < 300, "{} bytes", zeros.len());
    assert!(
        zeros.starts_with("PCD header line 1: longer than 65536 bytes (not a PCD header): \"\\x00")
            && zeros.ends_with("(104857600 bytes)"),
        "{zeros}"
    );
    let mut long = b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA ".to_vec();
    long.extend(vec![b'q'; 60_000]);
    long.push(b'\n');
    let message = error(&long);
    assert!(
        message.len() < 200 && message.contains("(60000 bytes)"),
        "{message}"
    );
    let escape = error(b"\x1b[2J\x1b[31mEVIL 1\n");
    assert!(!escape.contains('\x1b'), "{escape}");
}

#[test]
fn malformed_data_says_what_is_wrong() {
    let with = |rest: &str, data: &[u8]| {
        let mut bytes = format!("{XYZ}{rest}\n").into_bytes();
        bytes.extend_from_slice(data);
        error(&bytes)
    };
    assert_eq!(
        with("WIDTH 2\nDATA binary", &[0; 20]),
        "PCD data truncated: 2 points × 12 bytes need 24 bytes, 20 present"
    );
    // An absurd point count that fits usize must fail before any allocation.
    assert_eq!(
        with("WIDTH 4000000000\nHEIGHT 4000000000\nDATA binary", &[0; 12]),
        "PCD data truncated: 16000000000000000000 points × 12 bytes need 18446744073709551615 bytes, 12 present"
    );
    assert_eq!(
        with("WIDTH 2\nDATA ascii", b"1 2 3\n"),
        "PCD header announces 2 points, the ASCII data has 1 lines"
    );
    // 10^12 announced ASCII points: reserving them (16 TB) would abort; the reader reserves
    // what the data can hold and reports the disagreement.
    assert_eq!(
        with("WIDTH 1000000\nHEIGHT 1000000\nDATA ascii", b"1 2 3\n"),
        "PCD header announces 1000000000000 points, the ASCII data has 1 lines"
    );
    assert_eq!(
        with("WIDTH 1\nDATA ascii", b"1 2 3\n4 5 6\n"),
        "PCD header announces 1 points, the ASCII data has 2 lines"
    );
    assert_eq!(
        with("WIDTH 1\nDATA ascii", b"1 2\n"),
        "PCD data line 7: 2 values, 3 expected"
    );
    assert_eq!(
        with("WIDTH 1\nDATA ascii", b"1 2 zz\n"),
        "PCD data line 7: \"zz\" is not a Float number"
    );
    let sizes = |c: u32, u: u32| le(&[&c.to_le_bytes(), &u.to_le_bytes()]);
    assert_eq!(
        with("WIDTH 1\nDATA binary_compressed", &[1, 2]),
        "PCD compressed data: the two size words are missing"
    );
    assert_eq!(
        with("WIDTH 1\nDATA binary_compressed", &sizes(4, 13)),
        "PCD compressed data: uncompressed size 13 differs from 1 points × 12 bytes"
    );
    assert_eq!(
        with("WIDTH 1\nDATA binary_compressed", &sizes(40, 12)),
        "PCD compressed data: compressed size 40 exceeds the 0 bytes present"
    );
    assert_eq!(
        with(
            "WIDTH 100000\nDATA binary_compressed",
            &le(&[&sizes(2, 1_200_000), &[0, 0]])
        ),
        "PCD compressed data: 2 compressed bytes cannot hold 1200000 bytes"
    );
    assert_eq!(
        with(
            "WIDTH 1\nDATA binary_compressed",
            &le(&[&sizes(2, 12), &[5, 0]])
        ),
        "PCD compressed data: LZF stream truncated at byte 0"
    );
}

/// Cases per property: `$PROPTEST_CASES` for a long fuzzing run, else `default`.
///
/// Campaign run for issue 3 (debug build, 2026-12-15, `PROPTEST_CASES=500000`): 500 000
/// cases of each property below and of the PLY reader's, 119 s in all, no failure.
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(2000)))]

    /// Mutating any bytes of a valid file gives a cloud or an error, never a panic, and the
    /// error quotes no more than a short excerpt of the input.
    #[test]
    fn mutated_files_never_panic(
        encoding in prop::sample::select(ENCODINGS.to_vec()),
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in any::<prop::sample::Index>(),
        truncate in any::<bool>(),
    ) {
        let mut bytes = to_bytes(&sample(true, true), encoding).unwrap();
        for (at, byte) in edits {
            let i = at.index(bytes.len());
            bytes[i] = byte;
        }
        if truncate {
            bytes.truncate(cut.index(bytes.len()));
        }
        if let Err(e) = parse(&bytes) {
            let message = e.to_string();
            prop_assert!(message.len() < 400, "{} bytes: {message}", message.len());
        }
    }

    /// Arbitrary numbers in the size-bearing header lines never panic or over-allocate.
    #[test]
    fn arbitrary_header_numbers_never_panic(
        width in any::<u64>(), height in any::<u64>(), size in 0u64..20, count in any::<u32>(),
        encoding in prop::sample::select(vec!["ascii", "binary", "binary_compressed"]),
        tail in prop::collection::vec(any::<u8>(), 0..64),
    ) {
        let mut bytes = format!(
            "FIELDS x y z\nSIZE 4 4 {size}\nTYPE F F F\nCOUNT 1 {count} 1\nWIDTH {width}\nHEIGHT {height}\nDATA {encoding}\n"
        ).into_bytes();
        bytes.extend(tail);
        let _ = parse(&bytes);
    }
}
