//! Every shared fixture cloud parses to the right point count and colours, the same cloud
//! stored in different encodings reads to the same coordinates, and our writer round-trips
//! each fixture in all three encodings.
//!
//! Expected counts are the headers' POINTS (and `shared/reference/README.md`); expected mean
//! colours come from an independent NumPy reader, `scripts/references/numpy_means.py`
//! (`scripts/references/run.sh` regenerates them).

use std::path::{Path, PathBuf};

use lense::io::{PointCloud, parse_cloud, pcd, ply, read_cloud};
use lense_tests::shared_dir;
use proptest::prelude::*;

fn fixture(name: &str) -> PathBuf {
    shared_dir().join("fixtures/clouds").join(name)
}

fn read(path: &Path) -> PointCloud {
    read_cloud(path).unwrap_or_else(|e| panic!("{e}"))
}

fn mean_rgb(cloud: &PointCloud) -> [f64; 3] {
    let n = cloud.points.len() as f64;
    let sum = cloud.points.iter().fold([0.0; 3], |s, p| {
        [
            s[0] + f64::from(p.r),
            s[1] + f64::from(p.g),
            s[2] + f64::from(p.b),
        ]
    });
    sum.map(|s| s / n)
}

/// Largest coordinate difference between two clouds of the same length.
fn max_abs_diff(a: &PointCloud, b: &PointCloud) -> f32 {
    assert_eq!(a.points.len(), b.points.len());
    let pairs = a.points.iter().zip(&b.points);
    pairs
        .flat_map(|(p, q)| [p.x - q.x, p.y - q.y, p.z - q.z])
        .fold(0.0, |m, d| m.max(d.abs()))
}

/// (file, points, mean r g b or None for files without colour).
const PCD_FIXTURES: &[(&str, usize, Option<[f64; 3]>)] = &[
    ("bun0.pcd", 397, None),
    (
        "good_bottle.pcd",
        4054,
        Some([183.4065, 162.6744, 190.0873]),
    ),
    ("good_bowl.pcd", 4158, Some([162.8692, 162.2035, 164.8677])),
    ("good_plate.pcd", 4947, Some([193.1676, 187.9808, 188.7882])),
    ("good_vase.pcd", 5383, Some([88.6495, 105.7773, 126.3816])),
    ("milk.pcd", 13704, None),
    ("milk_color.pcd", 13704, Some([91.4761, 92.7021, 94.8228])),
    ("slc_template.pcd", 1403, None),
    (
        "kinect_samples/Bottle_Object7.pcd",
        6679,
        Some([130.2322, 118.0820, 132.8787]),
    ),
    (
        "kinect_samples/Knife_Object0.pcd",
        1229,
        Some([122.2132, 101.3401, 93.8177]),
    ),
    (
        "kinect_samples/bottle_with_normal.pcd",
        6679,
        Some([130.2322, 118.0820, 132.8787]),
    ),
    (
        "kinect_samples/obj0.pcd",
        117,
        Some([149.6581, 97.9145, 72.3077]),
    ),
    (
        "kinect_samples/obj1.pcd",
        167,
        Some([65.3593, 50.6467, 44.2575]),
    ),
    (
        "kinect_samples/obj2.pcd",
        260,
        Some([85.1654, 69.6615, 116.1731]),
    ),
    (
        "kinect_samples/obj3.pcd",
        112,
        Some([154.9375, 103.2768, 73.0268]),
    ),
    (
        "kinect_samples/obj4.pcd",
        193,
        Some([70.3834, 54.2280, 47.5337]),
    ),
    (
        "kinect_samples/obj5.pcd",
        4167,
        Some([161.3614, 160.7413, 163.5776]),
    ),
    (
        "kinect_samples/obj6.pcd",
        5383,
        Some([88.6495, 105.7773, 126.3816]),
    ),
    (
        "kinect_samples/obj7.pcd",
        5344,
        Some([86.3572, 103.9579, 123.9164]),
    ),
    (
        "kinect_samples/obj8.pcd",
        4163,
        Some([195.0137, 187.4742, 197.2959]),
    ),
    (
        "kinect_samples/obj9.pcd",
        2962,
        Some([80.4673, 102.6040, 120.9254]),
    ),
    (
        "kinect_samples/unknown_2013-10-07-10-27-36.pcd",
        237,
        Some([101.1224, 118.4346, 159.3165]),
    ),
    (
        "kinect_samples/unknown_2013-10-07-10-27-40.pcd",
        242,
        Some([100.9091, 118.0455, 158.6033]),
    ),
    (
        "kinect_samples/unknown_2013-10-07-10-28-20.pcd",
        247,
        Some([101.0891, 118.1984, 157.4696]),
    ),
];

#[test]
#[ignore = "needs ../shared"]
fn every_pcd_fixture_parses_to_its_point_count_and_colours() {
    for &(name, points, rgb) in PCD_FIXTURES {
        let cloud = read(&fixture(name));
        assert_eq!(cloud.points.len(), points, "{name}");
        assert_eq!(cloud.dropped_non_finite, 0, "{name}");
        assert_eq!(cloud.viewpoint, [0.0; 3], "{name}");
        match rgb {
            Some(expected) => {
                let got = mean_rgb(&cloud);
                for (g, e) in got.iter().zip(expected) {
                    assert!(
                        (g - e).abs() < 1e-3,
                        "{name}: mean colour {got:?}, expected {expected:?}"
                    );
                }
            }
            None => assert!(
                cloud
                    .points
                    .iter()
                    .all(|p| (p.r, p.g, p.b) == (128, 128, 128)),
                "{name}"
            ),
        }
    }
    // The MATLAB-written file has normals; ours keeps them aligned with the points.
    let matlab = read(&fixture("kinect_samples/bottle_with_normal.pcd"));
    assert_eq!(matlab.normals.map(|n| n.len()), Some(6679));
}

#[test]
#[ignore = "needs ../shared"]
fn reference_normal_files_match_their_clouds_across_encodings() {
    // The normals are ASCII; the clouds are binary or binary_compressed.
    for (cloud, points) in [
        ("bun0", 397),
        ("good_bottle", 4054),
        ("good_bowl", 4158),
        ("good_plate", 4947),
        ("good_vase", 5383),
        ("milk", 13704),
    ] {
        let path = shared_dir().join(format!("reference/normals/{cloud}_normals_r0.03.pcd"));
        let normals = read(&path);
        let original = read(&fixture(&format!("{cloud}.pcd")));
        assert_eq!(normals.points.len(), points, "{cloud}");
        // PCL prints 8 significant digits, one short of an exact f32 round trip.
        let worst = max_abs_diff(&normals, &original);
        assert!(
            worst <= 1e-7,
            "{cloud}: ASCII and binary coordinates differ by {worst}"
        );
        let n = normals.normals.as_ref().unwrap();
        assert_eq!(n.len(), points);
        let unit = n
            .iter()
            .filter(|v| ((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() - 1.0).abs() < 1e-4);
        assert!(
            unit.count() > points * 9 / 10,
            "{cloud}: normals are not unit vectors"
        );
        assert_eq!(normals.curvatures.as_ref().map(Vec::len), Some(points));
    }
    // Same cloud, binary_compressed with and without colour; binary rgba and ASCII-float rgb.
    let milk = read(&fixture("milk.pcd"));
    let milk_color = read(&fixture("milk_color.pcd"));
    assert_eq!(max_abs_diff(&milk, &milk_color), 0.0);
    let rgba = read(&fixture("kinect_samples/Bottle_Object7.pcd"));
    let packed_float = read(&fixture("kinect_samples/bottle_with_normal.pcd"));
    let rgb = |c: &PointCloud| c.points.iter().map(|p| (p.r, p.g, p.b)).collect::<Vec<_>>();
    assert_eq!(rgb(&rgba), rgb(&packed_float));
    assert!(max_abs_diff(&rgba, &packed_float) < 1e-6);
}

#[test]
#[ignore = "needs ../shared"]
fn every_fixture_round_trips_through_the_writer_in_all_encodings() {
    for &(name, _, _) in PCD_FIXTURES {
        let cloud = read(&fixture(name));
        for encoding in [
            pcd::Encoding::Ascii,
            pcd::Encoding::Binary,
            pcd::Encoding::BinaryCompressed,
        ] {
            let back = pcd::parse(&pcd::to_bytes(&cloud, encoding).unwrap()).unwrap();
            assert_eq!(back.points, cloud.points, "{name} {encoding:?}");
            assert_eq!(back.curvatures, cloud.curvatures, "{name} {encoding:?}");
            let bits = |c: &PointCloud| {
                c.normals
                    .as_ref()
                    .map(|n| n.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>())
            };
            assert_eq!(bits(&back), bits(&cloud), "{name} {encoding:?}");
        }
    }
}

/// (file, vertices, triangles, mean vertex colour, has normals).
const PLY_FIXTURES: &[(&str, usize, usize, [f64; 3], bool)] = &[
    (
        "camera.ply",
        45383,
        89754,
        [68.3261, 76.1235, 114.8267],
        true,
    ),
    (
        "coffee_cup.ply",
        31521,
        61766,
        [141.5730, 139.9333, 142.5994],
        true,
    ),
    (
        "juice.ply",
        18056,
        35935,
        [77.3818, 76.4177, 154.6037],
        false,
    ),
    (
        "milk.ply",
        35960,
        71396,
        [174.4693, 181.3670, 209.1951],
        true,
    ),
];

#[test]
#[ignore = "needs ../shared"]
fn every_ply_fixture_parses_as_mesh_and_cloud() {
    for &(name, vertices, faces, rgb, has_normals) in PLY_FIXTURES {
        let mesh = ply::read_mesh(&fixture(name)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(mesh.vertices.len(), vertices, "{name}");
        assert_eq!(mesh.faces.len(), faces, "{name}");
        assert_eq!(mesh.colors.as_ref().map(Vec::len), Some(vertices), "{name}");
        let max_index = mesh.faces.iter().flatten().max().copied();
        assert_eq!(max_index, Some(vertices as u32 - 1), "{name}");
        let cloud = read(&fixture(name));
        assert_eq!(cloud.points.len(), vertices, "{name}");
        assert_eq!(cloud.normals.is_some(), has_normals, "{name}");
        let got = mean_rgb(&cloud);
        for (g, e) in got.iter().zip(rgb) {
            assert!(
                (g - e).abs() < 1e-3,
                "{name}: mean colour {got:?}, expected {rgb:?}"
            );
        }
    }
}

/// The tables above name every cloud file of `fixtures/clouds/` (and `kinect_samples/`), so
/// a fixture added to the folder cannot go unchecked.
#[test]
#[ignore = "needs ../shared"]
fn the_tables_cover_every_fixture_file() {
    let root = shared_dir().join("fixtures/clouds");
    let mut found = Vec::new();
    for dir in [root.clone(), root.join("kinect_samples")] {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let ext = path
                .extension()
                .and_then(|e| e.to_str())
                .unwrap_or_default();
            if path.is_file() && matches!(ext, "pcd" | "ply") {
                found.push(
                    path.strip_prefix(&root)
                        .unwrap()
                        .to_string_lossy()
                        .into_owned(),
                );
            }
        }
    }
    found.sort();
    let mut listed: Vec<String> = PCD_FIXTURES
        .iter()
        .map(|f| f.0)
        .chain(PLY_FIXTURES.iter().map(|f| f.0))
        .map(str::to_string)
        .collect();
    listed.sort();
    assert_eq!(found, listed);
}

/// The fuzzer's seeds: PCD in all three encodings (with and without colour and normals)
/// and a binary PLY mesh with colours and faces.
const FUZZ_SEEDS: [&str; 5] = [
    "milk_color.pcd",
    "bun0.pcd",
    "kinect_samples/Knife_Object0.pcd",
    "kinect_samples/obj0.pcd",
    "juice.ply",
];

/// The seeds' bytes, read once per test process.
fn fixture_bytes() -> &'static [Vec<u8>] {
    static SEEDS: std::sync::OnceLock<Vec<Vec<u8>>> = std::sync::OnceLock::new();
    SEEDS.get_or_init(|| {
        FUZZ_SEEDS
            .iter()
            .map(|name| std::fs::read(fixture(name)).unwrap())
            .collect()
    })
}

proptest! {
    /// Fuzzing by mutation: corrupting or cutting a real file (all three PCD encodings and a
    /// binary PLY among the seeds) gives a cloud or an error naming the file, never a panic,
    /// a hang or a huge allocation. `PROPTEST_CASES` sets the run length (256 by default).
    ///
    /// Campaign run for issue 3 (debug build, 2026-12-15, `PROPTEST_CASES=200000`): 200 000
    /// cases in 326 s, no failure.
    #[test]
    #[ignore = "needs ../shared"]
    fn mutated_fixtures_never_panic(
        seed in 0..FUZZ_SEEDS.len(),
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6),
        header_edit in any::<prop::sample::Index>(),
        cut in prop::option::of(any::<prop::sample::Index>()),
    ) {
        let name = FUZZ_SEEDS[seed];
        let mut bytes = fixture_bytes()[seed].clone();
        for (at, byte) in edits {
            let i = at.index(bytes.len());
            bytes[i] = byte;
        }
        // Aim one edit at the header, where the sizes and counts are.
        let i = header_edit.index(300.min(bytes.len()));
        bytes[i] = b'9';
        if let Some(cut) = cut {
            bytes.truncate(cut.index(bytes.len()));
        }
        if let Err(e) = parse_cloud(Path::new(name), &bytes) {
            prop_assert!(e.to_string().starts_with(&format!("{name}: ")), "{e}");
        }
    }
}
