//! Shared by the normals / VFH / GRSD reference tests: the fixture list, PCL's exported
//! normals (`shared/reference/normals/`) and the harness output lines
//! (`shared/reference/pcl113_harness_outputs.txt`).
#![allow(dead_code)] // each test crate uses a different part

use lense::io::PointCloud;
use lense_core::Cloud;
use lense_core::geometry::normals::{Normal, NormalParams};

/// The fixture clouds with PCL reference outputs.
pub const CLOUDS: [&str; 6] = [
    "milk",
    "bun0",
    "good_bottle",
    "good_bowl",
    "good_plate",
    "good_vase",
];

/// PCL's normals at r = 0.03 m with the points they belong to (8 significant digits).
pub fn reference_normals(id: &str) -> (PointCloud, Vec<Normal>) {
    let path = lense_tests::shared_dir().join(format!("reference/normals/{id}_normals_r0.03.pcd"));
    let pc = lense::io::read_cloud(&path).unwrap_or_else(|e| panic!("{e}"));
    let normals = lense::surface::normals_from_file(&pc).expect("reference file has normals");
    (pc, normals)
}

/// The finite points of the fixture cloud itself.
pub fn fixture(id: &str) -> PointCloud {
    let path = lense_tests::shared_dir().join(format!("fixtures/clouds/{id}.pcd"));
    lense::io::read_cloud(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Our normals of `cloud` at `radius` m, viewpoint at the origin (as the harness ran).
pub fn our_normals(cloud: &Cloud<'_>, radius: f64) -> Vec<Normal> {
    let params = NormalParams {
        radius_m: radius,
        viewpoint: [0.0; 3],
    };
    lense::surface::estimate_normals(cloud, &params).unwrap().0
}

/// The values of the line labelled `label` (VFH, GRSD, GRSD_SORTED) in the harness section
/// of `cloud`; `flags` picks the section by a substring of its `flags:` text
/// ("defaults" for the default run).
pub fn harness(cloud: &str, flags: &str, label: &str) -> Vec<f32> {
    let path = lense_tests::shared_dir().join("reference/pcl113_harness_outputs.txt");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header = format!("## cloud={cloud} flags: ");
    let mut in_section = false;
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("## ") {
            in_section = line.starts_with(&header) && rest.contains(flags);
            continue;
        }
        let mut words = line.split_whitespace();
        if in_section && words.next() == Some(label) {
            return words.map(|w| w.parse().unwrap()).collect();
        }
    }
    panic!(
        "no {label} line for cloud={cloud} flags~{flags} in {}",
        path.display()
    )
}
