//! GRSD against the PCL 1.13 harness (`../shared/spec/descriptors.md` §4). With the default
//! nearest-first RSD reference our GRSD must equal `GRSD_SORTED` exactly, with PCL's normals
//! and with our own; with the stock-PCL neighbour order (FLANN's unsorted radius search,
//! §4.3) it must equal stock `GRSD`, and so PCL's own GRSD unit test on bun0.

mod surface_support;

use lense_core::Cloud;
use lense_core::descriptor::grsd::{GrsdParams, NeighbourOrder};
use surface_support::{CLOUDS, fixture, harness, our_normals, reference_normals};

fn grsd(id: &str, normals: Option<f64>, radius: f64, order: NeighbourOrder) -> Vec<f32> {
    let raw = fixture(id);
    let cloud = Cloud::new(&raw.points).unwrap();
    let n = match normals {
        Some(r) => our_normals(&cloud, r),
        None => reference_normals(id).1,
    };
    lense::surface::grsd_ordered(&cloud, &n, &GrsdParams { radius_m: radius }, order)
        .unwrap()
        .to_vec()
}

/// Our GRSD (normals from PCL when `normal_radius_m` is `None`, else ours at that radius;
/// GRSD radius 0.05 m) equals the harness line `line` on every fixture.
fn every_cloud_equals(normal_radius_m: Option<f64>, order: NeighbourOrder, line: &str) {
    for id in CLOUDS {
        assert_eq!(
            grsd(id, normal_radius_m, 0.05, order),
            harness(id, "defaults", line),
            "{id}"
        );
    }
}

#[test]
#[ignore = "needs ../shared"]
fn grsd_with_pcl_normals_equals_grsd_sorted() {
    every_cloud_equals(None, NeighbourOrder::NearestFirst, "GRSD_SORTED");
}

#[test]
#[ignore = "needs ../shared"]
fn grsd_with_our_normals_equals_grsd_sorted() {
    every_cloud_equals(Some(0.03), NeighbourOrder::NearestFirst, "GRSD_SORTED");
}

#[test]
#[ignore = "needs ../shared"]
fn bun0_with_pcl_unit_test_settings_equals_grsd_sorted() {
    // PCL test_grsd_estimation.cpp settings: normals 0.02 m, GRSD 0.03 m.
    let ours = grsd("bun0", Some(0.02), 0.03, NeighbourOrder::NearestFirst);
    assert_eq!(ours, harness("bun0", "--grsd-radius 0.03", "GRSD_SORTED"));
}

#[test]
#[ignore = "needs ../shared"]
fn stock_order_with_pcl_normals_equals_stock_grsd() {
    every_cloud_equals(None, NeighbourOrder::PclStock, "GRSD");
}

#[test]
#[ignore = "needs ../shared"]
fn stock_order_with_our_normals_equals_stock_grsd() {
    every_cloud_equals(Some(0.03), NeighbourOrder::PclStock, "GRSD");
}

#[test]
#[ignore = "needs ../shared"]
fn stock_order_passes_pcl_grsd_unit_test_on_bun0() {
    // test/features/test_grsd_estimation.cpp: normals 0.02 m, GRSD 0.03 m, then bins
    // 2, 4, …, 20 of the signature.
    let ours = grsd("bun0", Some(0.02), 0.03, NeighbourOrder::PclStock);
    let even: Vec<f32> = ours.iter().skip(2).step_by(2).copied().collect();
    assert_eq!(
        even,
        [12.0, 104.0, 0.0, 0.0, 0.0, 34.0, 167.0, 68.0, 204.0, 0.0]
    );
    assert_eq!(ours, harness("bun0", "--grsd-radius 0.03", "GRSD"));
}

#[test]
#[ignore = "needs ../shared"]
fn the_two_orders_differ_where_spec_says() {
    // Spec §4.3: the orders agree on good_bottle and differ most on bun0 (L1/sum 0.32).
    let l1 = |id: &str| {
        let a = grsd(id, None, 0.05, NeighbourOrder::NearestFirst);
        let b = grsd(id, None, 0.05, NeighbourOrder::PclStock);
        let d: f32 = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).sum();
        d / b.iter().sum::<f32>()
    };
    assert_eq!(l1("good_bottle"), 0.0);
    assert!(l1("bun0") > 0.3, "bun0: {}", l1("bun0"));
}
