//! Normal estimation against PCL 1.13 `NormalEstimation` (`../shared/spec/descriptors.md` §5):
//! radius 0.03 m, viewpoint at the origin, on every fixture; each normal within 1e-3 rad of
//! PCL's (`shared/reference/normals/`) and the same points invalid.

mod surface_support;

use lense_core::Cloud;
use surface_support::{CLOUDS, fixture, our_normals, reference_normals};

#[test]
#[ignore = "needs ../shared"]
fn normals_match_pcl_within_a_milliradian() {
    for id in CLOUDS {
        let (pc, reference) = reference_normals(id);
        // The reference file holds the fixture's finite points, in order, printed with 8
        // significant digits; PCL computed on the fixture's exact values.
        let raw = fixture(id);
        assert_eq!(raw.points.len(), pc.points.len(), "{id}");
        for (a, b) in raw.points.iter().zip(&pc.points) {
            for (u, v) in a.position().into_iter().zip(b.position()) {
                assert!(
                    (u - v).abs() <= 1e-7 + 1e-7 * u.abs(),
                    "{id}: {a:?} vs {b:?}"
                );
            }
        }
        let cloud = Cloud::new(&raw.points).unwrap();
        let ours = our_normals(&cloud, 0.03);
        let mut worst = (0.0f64, 0usize);
        let mut worst_curv = 0.0f32;
        for (i, (o, r)) in ours.iter().zip(&reference).enumerate() {
            assert_eq!(o.is_valid(), r.is_valid(), "{id} point {i}");
            if !o.is_valid() {
                continue;
            }
            let dot: f64 = (0..3).map(|a| f64::from(o.n[a]) * f64::from(r.n[a])).sum();
            let angle = dot.clamp(-1.0, 1.0).acos();
            if angle > worst.0 {
                worst = (angle, i);
            }
            worst_curv = worst_curv.max((o.curvature - r.curvature).abs());
        }
        println!(
            "{id}: max angle {:.3e} rad at point {}, max |Δcurvature| {worst_curv:.2e}",
            worst.0, worst.1
        );
        assert!(
            worst.0 <= 1e-3,
            "{id}: normal {} is {:.3e} rad from PCL's",
            worst.1,
            worst.0
        );
        assert!(worst_curv <= 1e-4, "{id}: curvature off by {worst_curv}");
    }
}

#[test]
#[ignore = "needs ../shared"]
fn pcl_grsd_unit_test_normal_103() {
    // PCL test_grsd_estimation.cpp: bun0 at r = 0.02 m, normal[103] ≈ (0.694, −0.562, −0.448)
    // within 0.1 per component.
    let pc = fixture("bun0");
    let ours = our_normals(&Cloud::new(&pc.points).unwrap(), 0.02);
    let expected = [0.694f32, -0.562, -0.448];
    for (got, want) in ours[103].n.iter().zip(expected) {
        assert!((got - want).abs() < 0.1, "{:?}", ours[103]);
    }
}
