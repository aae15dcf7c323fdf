//! VFH against PCL 1.13 `VFHEstimation` (`../shared/spec/descriptors.md` §3) on every fixture, raw
//! (unnormalised) output, viewpoint at the origin:
//! * with PCL's own normals every bin is within one count, 100/(N−1), of the harness value;
//! * with our normals (r = 0.03 m) the L1 distance is under 2 % of the reference total.

mod surface_support;

use lense_core::Cloud;
use lense_core::descriptor::vfh::{self, VfhParams};
use surface_support::{CLOUDS, fixture, harness, our_normals, reference_normals};

fn l1(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum()
}

#[test]
#[ignore = "needs ../shared"]
fn vfh_with_pcl_normals_is_within_one_count_per_bin() {
    for id in CLOUDS {
        let raw = fixture(id);
        let (_, normals) = reference_normals(id);
        let cloud = Cloud::new(&raw.points).unwrap();
        let ours = lense::surface::vfh(&cloud, &normals, &VfhParams::default()).unwrap();
        let reference = harness(id, "defaults", "VFH");
        assert_eq!(reference.len(), vfh::LEN);
        let count = 100.0 / (raw.points.len() - 1) as f32;
        let mut off_by_one = 0;
        for (bin, (o, r)) in ours.iter().zip(&reference).enumerate() {
            let diff = (o - r).abs();
            assert!(
                diff <= count * 1.001 + 1e-4,
                "{id} bin {bin}: {o} vs {r} (one count {count})"
            );
            if diff > 1e-3 {
                off_by_one += 1;
            }
        }
        println!(
            "{id}: {off_by_one} bins off by one count, L1 {:.4}",
            l1(&ours, &reference)
        );
    }
}

#[test]
#[ignore = "needs ../shared"]
fn vfh_with_our_normals_is_within_two_percent_l1() {
    for id in CLOUDS {
        let raw = fixture(id);
        let cloud = Cloud::new(&raw.points).unwrap();
        let ours =
            lense::surface::vfh(&cloud, &our_normals(&cloud, 0.03), &VfhParams::default()).unwrap();
        let reference = harness(id, "defaults", "VFH");
        let total: f32 = reference.iter().sum();
        let d = l1(&ours, &reference);
        println!("{id}: L1 {d:.4} of {total:.1} ({:.3} %)", 100.0 * d / total);
        assert!(d < 0.02 * total, "{id}: L1 {d} ≥ 2 % of {total}");
    }
}

#[test]
#[ignore = "needs ../shared"]
fn bun0_at_pcl_unit_test_radius() {
    // Harness section with --normal-radius 0.02: our own normals, one count per bin is
    // not guaranteed, the 2 % L1 bound is.
    let raw = fixture("bun0");
    let cloud = Cloud::new(&raw.points).unwrap();
    let ours =
        lense::surface::vfh(&cloud, &our_normals(&cloud, 0.02), &VfhParams::default()).unwrap();
    let reference = harness("bun0", "--normal-radius 0.02", "VFH");
    let total: f32 = reference.iter().sum();
    assert!(l1(&ours, &reference) < 0.02 * total);
}
