//! ESF against PCL 1.13 (`shared/peer/pcl_descriptors` under a frozen clock, seed 1704067200)
//! on every fixture of `../shared/reference/pcl113_harness_outputs.txt`: per bin within 1e-6
//! (`../shared/spec/descriptors.md` §2.5).

use std::collections::BTreeMap;

use lense::io::read_cloud;
use lense_core::descriptor::esf::{self, REFERENCE_SEED};
use lense_tests::shared_dir;

/// cloud id → the reference ESF (the file repeats bun0 with other normal settings; ESF does
/// not use normals, so the repeats must agree).
fn references() -> BTreeMap<String, Vec<f32>> {
    let path = shared_dir().join("reference/pcl113_harness_outputs.txt");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut out = BTreeMap::new();
    let mut cloud: Option<String> = None;
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("## cloud=") {
            cloud = rest.split_whitespace().next().map(str::to_string);
        } else if let Some(values) = line.strip_prefix("ESF ") {
            let name = cloud.clone().expect("ESF line before any ## cloud= line");
            let v: Vec<f32> = values
                .split_whitespace()
                .map(|t| t.parse().unwrap())
                .collect();
            if let Some(previous) = out.insert(name.clone(), v.clone()) {
                assert_eq!(previous, v, "{name}: repeated ESF lines differ");
            }
        }
    }
    out
}

#[test]
#[ignore = "needs ../shared"]
fn matches_pcl_with_the_frozen_seed_on_every_fixture() {
    let refs = references();
    assert_eq!(refs.len(), 6, "{:?}", refs.keys().collect::<Vec<_>>());
    let mut scratch = vec![0u32; esf::FAST_SCRATCH_LEN];
    for (name, want) in &refs {
        let path = shared_dir()
            .join("fixtures/clouds")
            .join(format!("{name}.pcd"));
        let pc = read_cloud(&path).unwrap_or_else(|e| panic!("{e}"));
        let mut out = [0.0f32; esf::LEN];
        esf::describe(&pc.cloud().unwrap(), REFERENCE_SEED, &mut scratch, &mut out).unwrap();
        assert_eq!(want.len(), esf::LEN);
        let (bin, worst) = lense_tests::worst_bin(&out[..], &want[..]);
        assert!(
            worst <= 1e-6,
            "{name}: bin {bin} differs by {worst} ({} vs {})",
            out[bin],
            want[bin]
        );
    }
}

#[test]
#[ignore = "needs ../shared"]
fn another_seed_differs_statistically_only() {
    // Spec §2.5: two seeds differ by L1 ≈ 0.06–0.07 on milk; the descriptor is a distribution,
    // so a different seed must stay close but not be identical.
    let refs = references();
    let path = shared_dir().join("fixtures/clouds/milk.pcd");
    let pc = read_cloud(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut scratch = vec![0u32; esf::FAST_SCRATCH_LEN];
    let mut out = [0.0f32; esf::LEN];
    esf::describe(
        &pc.cloud().unwrap(),
        REFERENCE_SEED + 1,
        &mut scratch,
        &mut out,
    )
    .unwrap();
    let l1: f32 = out
        .iter()
        .zip(&refs["milk"])
        .map(|(a, b)| (a - b).abs())
        .sum();
    assert!(
        l1 > 0.01 && l1 < 0.15,
        "L1 to the seed-1704067200 reference: {l1}"
    );
}
