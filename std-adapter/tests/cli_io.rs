//! `lense perturb` and `lense dataset info` end to end on files written to a temporary folder.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;
use common::lense;

use std::path::Path;

use lense::core::Point;
use lense::io::{PointCloud, pcd, read_cloud};
use lense::perturb::voxel_downsample;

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
        !ok && text.contains("voxel downsampling with leaf -1 m"),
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
