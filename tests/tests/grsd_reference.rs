//! GRSD against the PCL 1.13 harness (spec `descriptors.md` §4). Our GRSD uses the
//! nearest-first RSD reference, so it must equal `GRSD_SORTED` exactly, with PCL's normals
//! and with our own. Stock PCL `GRSD` (unsorted FLANN order, §4.3) — which is what PCL's own
//! unit test asserts — is only compared statistically.

mod surface_support;

use lense::core::Cloud;
use lense::core::descriptor::grsd::GrsdParams;
use surface_support::{CLOUDS, fixture, harness, our_normals, reference_normals};

fn grsd(id: &str, normals: Option<f64>, radius: f64) -> Vec<f32> {
    let raw = fixture(id);
    let cloud = Cloud::new(&raw.points).unwrap();
    let n = match normals {
        Some(r) => our_normals(&cloud, r),
        None => reference_normals(id).1,
    };
    lense::surface::grsd(&cloud, &n, &GrsdParams { radius_m: radius })
        .unwrap()
        .to_vec()
}

#[test]
#[ignore = "needs ../shared"]
fn grsd_with_pcl_normals_equals_grsd_sorted() {
    for id in CLOUDS {
        assert_eq!(
            grsd(id, None, 0.05),
            harness(id, "defaults", "GRSD_SORTED"),
            "{id}"
        );
    }
}

#[test]
#[ignore = "needs ../shared"]
fn grsd_with_our_normals_equals_grsd_sorted() {
    for id in CLOUDS {
        assert_eq!(
            grsd(id, Some(0.03), 0.05),
            harness(id, "defaults", "GRSD_SORTED"),
            "{id}"
        );
    }
}

#[test]
#[ignore = "needs ../shared"]
fn bun0_with_pcl_unit_test_settings_equals_grsd_sorted() {
    // PCL test_grsd_estimation.cpp settings: normals 0.02 m, GRSD 0.03 m.
    let ours = grsd("bun0", Some(0.02), 0.03);
    assert_eq!(ours, harness("bun0", "--grsd-radius 0.03", "GRSD_SORTED"));
}

#[test]
#[ignore = "needs ../shared"]
fn stock_pcl_grsd_is_close_in_l1() {
    // Spec §4.3 measured L1/sum between stock and nearest-first GRSD of 0.00–0.12 on the
    // object clouds and 0.32 on bun0; ours must stay in that band.
    for id in CLOUDS {
        let ours = grsd(id, None, 0.05);
        let stock = harness(id, "defaults", "GRSD");
        let sum: f32 = stock.iter().sum();
        let d: f32 = ours.iter().zip(&stock).map(|(a, b)| (a - b).abs()).sum();
        let bound = if id == "bun0" { 0.35 } else { 0.13 };
        assert!(d / sum <= bound, "{id}: L1/sum {}", d / sum);
    }
}
