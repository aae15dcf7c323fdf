//! `lense perturb` and `lense dataset info` end to end on files written to a temporary folder.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;
use common::{lense, lense_within};

use std::path::Path;

use lense::io::{PointCloud, pcd, read_cloud};
use lense::perturb::voxel_downsample;
use lense_core::Point;

/// A 20 × 20 × 5 lattice with 2 mm spacing, as a binary PCD of `path`.
fn write_lattice(path: &Path) -> PointCloud {
    let points = (0..2000)
        .map(|i| {
            Point::xyz_rgb(
                (i % 20) as f32 * 0.002,
                (i / 20 % 20) as f32 * 0.002,
                (i / 400) as f32 * 0.002 + 0.5,
                200,
                100,
                (i % 7) as u8,
            )
        })
        .collect();
    let cloud = PointCloud::from_points(points);
    std::fs::create_dir_all(path.parent().expect("parent")).expect("mkdir");
    pcd::write(path, &cloud, pcd::Encoding::Binary).expect("write pcd");
    cloud
}

fn s(path: &Path) -> &str {
    path.to_str().expect("utf-8 temp path")
}

#[test]
fn perturb_downsamples_and_adds_reproducible_noise() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.pcd");
    let cloud = write_lattice(&input);
    let voxel = dir.path().join("voxel.pcd");
    let (ok, text) = lense(&[
        "perturb",
        s(&input),
        s(&voxel),
        "--voxel",
        "0.005",
        "--encoding",
        "ascii",
    ]);
    assert!(ok, "{text}");
    let expected = voxel_downsample(&cloud, 0.005).unwrap();
    assert_eq!(read_cloud(&voxel).unwrap().points, expected.points);
    assert!(
        text.contains("2000 points") && text.contains(&format!("{} points", expected.points.len())),
        "{text}"
    );

    let noisy = |name: &str, seed: &str| {
        let out = dir.path().join(name);
        let (ok, text) = lense(&[
            "perturb",
            s(&input),
            s(&out),
            "--noise-sigma",
            "0.003",
            "--seed",
            seed,
        ]);
        assert!(ok, "{text}");
        std::fs::read(out).unwrap()
    };
    let (a, b, c) = (
        noisy("a.pcd", "5"),
        noisy("b.pcd", "5"),
        noisy("c.pcd", "6"),
    );
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert_eq!(pcd::parse(&a).unwrap().points.len(), 2000);
}

/// `perturb` and `convert` write the format of the output's extension: a `.ply` output is
/// PLY, read back to the same points.
#[test]
fn perturb_and_convert_write_the_format_of_the_extension() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.pcd");
    let cloud = write_lattice(&input);
    let ply = dir.path().join("out.ply");
    let (ok, text) = lense(&["perturb", s(&input), s(&ply), "--voxel", "5mm"]);
    assert!(ok, "{text}");
    assert!(
        std::fs::read(&ply)
            .unwrap()
            .starts_with(b"ply\nformat binary_little_endian")
    );
    let expected = voxel_downsample(&cloud, 0.005).unwrap();
    assert_eq!(read_cloud(&ply).unwrap().points, expected.points);
    for (out, encoding, magic) in [
        ("a.ply", "ascii", &b"ply\nformat ascii 1.0"[..]),
        ("b.pcd", "ascii", b"# .PCD"),
        ("c.pcd", "binary", b"# .PCD"),
        ("d.pcd", "binary-compressed", b"# .PCD"),
    ] {
        let out = dir.path().join(out);
        let (ok, text) = lense(&["convert", s(&input), s(&out), "--encoding", encoding]);
        assert!(ok, "{text}");
        assert!(
            std::fs::read(&out).unwrap().starts_with(magic),
            "{}",
            out.display()
        );
        let back = dir.path().join("back.pcd");
        let (ok, text) = lense(&["convert", s(&out), s(&back)]);
        assert!(ok, "{text}");
        assert_eq!(
            read_cloud(&back).unwrap().points,
            cloud.points,
            "{}",
            out.display()
        );
    }
    let (ok, text) = lense(&[
        "convert",
        s(&input),
        s(&dir.path().join("x.ply")),
        "--encoding",
        "binary-compressed",
    ]);
    assert!(
        !ok && text.contains("PLY has no compressed encoding"),
        "{text}"
    );
    let (ok, text) = lense(&["convert", s(&input), s(&dir.path().join("x.xyz"))]);
    assert!(!ok && text.contains("unknown point-cloud format"), "{text}");
}

#[test]
fn perturb_refuses_bad_arguments_and_names_bad_files() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.pcd");
    write_lattice(&input);
    let out = dir.path().join("out.pcd");
    let (ok, text) = lense(&["perturb", s(&input), s(&out)]);
    assert!(!ok && text.contains("--noise-sigma"), "{text}");
    let (ok, text) = lense(&[
        "perturb",
        s(&input),
        s(&out),
        "--noise-sigma",
        "0.1",
        "--voxel",
        "0.1",
    ]);
    assert!(!ok && text.contains("cannot be used with"), "{text}");
    let (ok, text) = lense(&["perturb", s(&input), s(&out), "--voxel=-1"]);
    assert!(
        !ok && text.contains("--voxel") && text.contains("not a length"),
        "{text}"
    );
    let broken = dir.path().join("broken.pcd");
    std::fs::write(&broken, "VERSION 0.7\nFIELDS x y\n").unwrap();
    let (ok, text) = lense(&["perturb", s(&broken), s(&out), "--voxel", "0.01"]);
    assert!(
        !ok && text.contains(&format!("{}: PCD header", broken.display())),
        "{text}"
    );
}

#[test]
fn dataset_info_reports_layout_views_and_points() {
    let dir = tempfile::tempdir().unwrap();
    write_lattice(&dir.path().join("mug/mug_0.pcd"));
    write_lattice(&dir.path().join("mug/mug_1.pcd"));
    write_lattice(&dir.path().join("bowl/bowl_0.pcd"));
    let (ok, text) = lense(&["dataset", "info", s(dir.path())]);
    assert!(ok, "{text}");
    for line in [
        "layout: category folders\n",
        "categories: 2\n",
        "views: 3 (0 other cloud files ignored)\n",
        "views per category: min 1 / median 1 / max 2\n",
        "points per view: min 2000 / median 2000 / max 2000\n",
    ] {
        assert!(text.contains(line), "missing {line:?} in\n{text}");
    }
    let (ok, text) = lense(&["dataset", "info", s(dir.path()), "--layout", "washington"]);
    assert!(
        !ok && text.contains("no views in the Washington RGB-D layout found"),
        "{text}"
    );
}

/// Issue 3's malformed inputs, end to end: each file is refused with exit code 1 (an error,
/// not a panic's 101) and a message naming the file and stating the problem once, quickly
/// and without reserving what the header announces.
#[test]
fn malformed_point_clouds_are_refused_naming_the_file_and_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    const XYZ: &str = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
    let sizes = |c: u32, u: u32| [c.to_le_bytes(), u.to_le_bytes()].concat();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "truncated.pcd",
            [format!("{XYZ}WIDTH 10\nDATA binary\n").as_bytes(), &[0; 50]].concat(),
            "PCD data truncated: 10 points × 12 bytes need 120 bytes, 50 present",
        ),
        (
            "points_vs_width.pcd",
            format!("{XYZ}WIDTH 3\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n").into_bytes(),
            "PCD header line 9: POINTS 2 disagrees with WIDTH × HEIGHT = 3 × 1",
        ),
        (
            "count_vs_lines.pcd",
            format!("{XYZ}WIDTH 3\nDATA ascii\n1 2 3\n4 5 6\n").into_bytes(),
            "PCD header announces 3 points, the ASCII data has 2 lines",
        ),
        (
            "unknown_type.pcd",
            b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F D\nWIDTH 1\nDATA ascii\n1 2 3\n".to_vec(),
            "PCD header line 3: unknown TYPE \"D\" (expected I, U or F)",
        ),
        (
            "bad_raw_size.pcd",
            [
                format!("{XYZ}WIDTH 1\nDATA binary_compressed\n").as_bytes(),
                &sizes(4, 13),
                &[0; 4],
            ]
            .concat(),
            "PCD compressed data: uncompressed size 13 differs from 1 points × 12 bytes",
        ),
        (
            "bad_compressed_size.pcd",
            [
                format!("{XYZ}WIDTH 1\nDATA binary_compressed\n").as_bytes(),
                &sizes(400, 12),
                &[0; 4],
            ]
            .concat(),
            "PCD compressed data: compressed size 400 exceeds the 4 bytes present",
        ),
        (
            "absurd_binary.pcd",
            [
                format!("{XYZ}WIDTH 4000000000\nHEIGHT 4000000000\nDATA binary\n").as_bytes(),
                &[0; 12],
            ]
            .concat(),
            "PCD data truncated: 16000000000000000000 points × 12 bytes need",
        ),
        (
            "absurd_ascii.pcd",
            format!("{XYZ}WIDTH 1000000\nHEIGHT 1000000\nDATA ascii\n1 2 3\n").into_bytes(),
            "PCD header announces 1000000000000 points, the ASCII data has 1 lines",
        ),
        (
            "absurd_compressed.pcd",
            [
                format!("{XYZ}WIDTH 300000000\nDATA binary_compressed\n").as_bytes(),
                &sizes(4, 3_600_000_000),
                &[3, 0, 0, 0],
            ]
            .concat(),
            "PCD compressed data: 4 compressed bytes cannot hold 3600000000 bytes",
        ),
        (
            "truncated.ply",
            b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n\0\0\0\0".to_vec(),
            "PLY data, element \"vertex\" #0: data ends early",
        ),
    ];
    let out = dir.path().join("out.pcd");
    for (name, bytes, problem) in &cases {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        let (ok, code, text) = lense_within(30, &["perturb", s(&path), s(&out), "--voxel", "0.01"]);
        assert!(!ok && code == Some(1), "{name}: exit {code:?}\n{text}");
        let expected = format!("{}: {problem}", path.display());
        assert!(
            text.contains(&expected),
            "{name}: expected {expected:?} in\n{text}"
        );
        assert_eq!(
            text.matches(problem).count(),
            1,
            "{name}: said twice\n{text}"
        );
        assert!(!out.exists(), "{name}: an output was written");
    }
    // A PLY element of 2^64 − 1 empty instances once hung the reader: now it reads.
    let hang = dir.path().join("empty_elements.ply");
    std::fs::write(
        &hang,
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
         property float z\nelement junk 18446744073709551615\nend_header\n1 2 3\n",
    )
    .unwrap();
    let (ok, _, text) = lense_within(30, &["perturb", s(&hang), s(&out), "--voxel", "0.01"]);
    assert!(ok && text.contains("1 points ->"), "{text}");
}

/// A view's PCD `VIEWPOINT` is the sensor origin VFH's normals are oriented towards and its
/// viewpoint component measured from: describing the file equals describing the same points
/// without a VIEWPOINT line at `--viewpoint` that origin, and differs from the default origin.
#[test]
fn the_files_viewpoint_is_the_sensor_origin_of_vfh() {
    let dir = tempfile::tempdir().unwrap();
    // A bent 20 × 20 sheet (a shallow half cylinder) in front of the origin.
    let points: Vec<Point> = (0..400)
        .map(|i| {
            let (u, v) = ((i % 20) as f32 * 0.01, (i / 20) as f32 * 0.01);
            let a = u * 10.0;
            Point::xyz(0.1 * a.cos(), v, 1.0 - 0.1 * a.sin())
        })
        .collect();
    let plain = dir.path().join("plain.pcd");
    pcd::write(
        &plain,
        &PointCloud::from_points(points.clone()),
        pcd::Encoding::Binary,
    )
    .unwrap();
    let with_viewpoint = dir.path().join("viewpoint.pcd");
    let cloud = PointCloud {
        viewpoint: [0.8, 0.05, 1.2],
        ..PointCloud::from_points(points)
    };
    pcd::write(&with_viewpoint, &cloud, pcd::Encoding::Binary).unwrap();
    assert!(
        String::from_utf8_lossy(&std::fs::read(&with_viewpoint).unwrap())
            .contains("\nVIEWPOINT 0.8 0.05 1.2 1 0 0 0\n")
    );
    let vfh = |file: &Path, extra: &[&str]| {
        // Points 1 cm apart: a normal radius above VFH's default 6 mm.
        let args = [
            &["describe", s(file), "--descriptor", "vfh(radius=0.03)"][..],
            extra,
        ]
        .concat();
        let (ok, text) = lense(&args);
        assert!(ok, "{text}");
        text
    };
    let from_file = vfh(&with_viewpoint, &[]);
    let from_flag = vfh(&plain, &["--viewpoint", "0.8", "0.05", "1.2"]);
    let at_origin = vfh(&plain, &[]);
    assert_eq!(from_file, from_flag);
    assert_ne!(from_file, at_origin);
}
