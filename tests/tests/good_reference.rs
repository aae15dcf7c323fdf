//! GOOD against the upstream reference outputs in
//! `../shared/reference/good_reference_outputs.txt` (`../shared/spec/descriptors.md` §1): the standalone
//! GOOD_descriptor code at n = 15 and n = 5 on five clouds, per bin within 1e-5, with our own
//! (Eigen-identical) eigenvector signs — no sign alignment. Also the LRF transform and the
//! sign and projection order the reference reports.

use lense::io::{PointCloud, read_cloud};
use lense_core::Cloud;
use lense_core::descriptor::good::{self, GoodParams, Projection};
use lense_core::geometry::frame::LocalFrame;
use lense_tests::shared_dir;

/// One `GOOD_*` line of the reference file.
struct Reference {
    variant: String,
    cloud: String,
    bins: usize,
    threshold: f32,
    sign: i8,
    order: [Projection; 3],
    values: Vec<f32>,
}

fn field<'a>(token: &'a str, key: &str) -> &'a str {
    token
        .strip_prefix(key)
        .and_then(|t| t.strip_prefix('='))
        .unwrap_or_else(|| panic!("expected {key}=…, got {token}"))
}

fn projection(name: &str) -> Projection {
    match name {
        "YoZ" => Projection::YoZ,
        "XoZ" => Projection::XoZ,
        "XoY" => Projection::XoY,
        other => panic!("unknown projection {other}"),
    }
}

fn reference_text() -> String {
    let path = shared_dir().join("reference/good_reference_outputs.txt");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn references() -> Vec<Reference> {
    let mut out = Vec::new();
    for line in reference_text().lines().filter(|l| l.starts_with("GOOD_")) {
        let t: Vec<&str> = line.split_whitespace().collect();
        let order: Vec<Projection> = field(t[5], "order").split(',').map(projection).collect();
        out.push(Reference {
            variant: t[0].to_string(),
            cloud: field(t[1], "cloud").to_string(),
            bins: field(t[2], "n").parse().unwrap(),
            threshold: field(t[3], "threshold").parse().unwrap(),
            sign: field(t[4], "sign").parse().unwrap(),
            order: [order[0], order[1], order[2]],
            values: t[6..].iter().map(|v| v.parse().unwrap()).collect(),
        });
    }
    out
}

fn load(cloud: &str) -> PointCloud {
    let path = shared_dir()
        .join("fixtures/clouds")
        .join(format!("{cloud}.pcd"));
    read_cloud(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Compares every reference line of `variant` whose sign satisfies `use_line`; returns how
/// many were checked.
fn check_variant(variant: &str, use_line: impl Fn(&Reference) -> bool) -> usize {
    let mut checked = 0;
    for r in references()
        .iter()
        .filter(|r| r.variant == variant && use_line(r))
    {
        let pc = load(&r.cloud);
        let cloud: Cloud<'_> = pc.cloud().unwrap();
        let params = GoodParams {
            bins: r.bins,
            threshold_m: r.threshold,
        };
        let mut out = vec![0.0f32; good::len(r.bins)];
        let summary = good::describe(&cloud, &params, &mut out).unwrap();
        assert_eq!(out.len(), r.values.len(), "{} n={}", r.cloud, r.bins);
        assert_eq!(summary.sign, r.sign, "{} n={}: sign", r.cloud, r.bins);
        assert_eq!(summary.order, r.order, "{} n={}: order", r.cloud, r.bins);
        let (worst_bin, worst) = lense_tests::worst_bin(&out[..], &r.values[..]);
        assert!(
            worst <= 1e-5,
            "{} {variant} n={}: bin {worst_bin} differs by {worst}",
            r.cloud,
            r.bins
        );
        checked += 1;
    }
    checked
}

#[test]
#[ignore = "needs ../shared"]
fn standalone_variant_matches_reference_at_n15_and_n5() {
    assert_eq!(
        check_variant("GOOD_STANDALONE", |_| true),
        10,
        "5 clouds × (n = 15, n = 5)"
    );
}

#[test]
#[ignore = "needs ../shared"]
fn pr1907_agrees_wherever_the_variants_coincide() {
    // The PR #1907 variant places the sign differently (spec §1.7); with s = +1 both are the
    // same computation, so every such line must match too (milk is PR #1907's golden test).
    assert_eq!(check_variant("GOOD_PR1907", |r| r.sign == 1), 4);
}

#[test]
#[ignore = "needs ../shared"]
fn local_reference_frame_matches_reference() {
    let mut checked = 0;
    for line in reference_text().lines().filter(|l| l.starts_with("LRF ")) {
        let t: Vec<&str> = line.split_whitespace().collect();
        let name = field(t[1], "cloud");
        let want: Vec<f32> = t[2..].iter().map(|v| v.parse().unwrap()).collect();
        assert_eq!(want.len(), 12);
        let pc = load(name);
        let frame = LocalFrame::of(&pc.cloud().unwrap()).unwrap();
        let got: Vec<f32> = frame.transform().rows.iter().flatten().copied().collect();
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            assert!((g - w).abs() <= 1e-5, "{name}: [R|t] entry {i}: {g} vs {w}");
        }
        checked += 1;
    }
    assert_eq!(checked, 5);
}
