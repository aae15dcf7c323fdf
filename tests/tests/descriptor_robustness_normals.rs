//! Bad and extreme input for normal estimation, VFH and GRSD: each gives a clear error or a
//! correct result, never a panic or a hang; and point-order invariance (property tests).
//!
//! Order invariance: VFH's centroid and mean normal are f32 sums, so a permutation can move
//! a pair feature across a bin edge; VFH is compared within one count (100/(N−1)) per bin.
//! GRSD's RSD reference is the point nearest to the voxel centroid with exact ties broken
//! by the lower index, as PCL's sorted search does. A voxel holding exactly two points has
//! its centroid midway between them — a genuine tie — so on sparse clouds the reference
//! (and the class) can depend on the order, in PCL too. GRSD is therefore compared exactly
//! on dense clouds (tens of points per voxel), and on sparse ones only through what cannot
//! tie: the number of transitions, 26 per occupied voxel.

use lense::surface::{estimate_normals, grsd as grsd_of, vfh as vfh_of};
use lense_core::descriptor::grsd::{self, GrsdParams};
use lense_core::descriptor::vfh::VfhParams;
use lense_core::geometry::normals::{Normal, NormalParams};
use lense_core::{Cloud, Error, Point};
use proptest::prelude::*;

fn normals(points: &[Point]) -> (Vec<Normal>, usize) {
    estimate_normals(&Cloud::new(points).unwrap(), &NormalParams::default()).unwrap()
}

fn lcg(seed: u64) -> impl FnMut() -> f32 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// Σ T[i][j] over the transition matrix behind a GRSD signature: the off-diagonal bins
/// hold T[i][j] + T[j][i], the diagonal ones 2·T[i][i]. Equals 26 × occupied cells.
fn transitions(g: &[f32; grsd::LEN]) -> f32 {
    let mut total = 0.0;
    let mut k = 0;
    for i in 0..6 {
        for j in i..6 {
            total += if i == j { g[k] / 2.0 } else { g[k] };
            k += 1;
        }
    }
    total
}

#[test]
fn empty_cloud_is_an_error() {
    assert_eq!(Cloud::new(&[]).err(), Some(Error::EmptyCloud));
}

#[test]
fn one_point() {
    let pts = [Point::xyz(0.1, 0.0, 0.8)];
    let (n, valid) = normals(&pts);
    assert_eq!(valid, 0);
    let cloud = Cloud::new(&pts).unwrap();
    assert_eq!(
        vfh_of(&cloud, &n, &VfhParams::default()).err(),
        Some(Error::TooFewPoints { needed: 2, got: 0 })
    );
    // One voxel of class 0 (fewer than 2 RSD neighbours) surrounded by 26 empty cells.
    let g = grsd_of(&cloud, &n, &GrsdParams::default()).unwrap();
    assert_eq!((g[5], g.iter().sum::<f32>()), (26.0, 26.0));
}

#[test]
fn identical_points_million() {
    let pts = vec![Point::xyz(0.1, -0.2, 0.9); 1_000_000];
    let (n, valid) = normals(&pts);
    assert_eq!(valid, 0, "no direction is defined");
    let cloud = Cloud::new(&pts).unwrap();
    assert!(matches!(
        vfh_of(&cloud, &n, &VfhParams::default()),
        Err(Error::TooFewPoints { .. })
    ));
    // One voxel, class 0. Its f32 centroid (PCL's `CentroidPoint` sums) drifts from the
    // point over 10⁶ additions and may fall in a neighbouring voxel, which then sees the
    // occupied voxel as one of its 26 neighbours, exactly as PCL would.
    let g = grsd_of(&cloud, &n, &GrsdParams::default()).unwrap();
    assert_eq!(transitions(&g), 26.0);
    assert_eq!(g[0] / 2.0 + g[5], 26.0, "{g:?}");
}

#[test]
fn flat_cloud_gives_plane_normals_and_plane_cells() {
    let pts: Vec<Point> = (0..2500)
        .map(|i| {
            Point::xyz(
                0.002 + (i % 50) as f32 * 0.004,
                0.002 + (i / 50) as f32 * 0.004,
                1.0,
            )
        })
        .collect();
    let (n, valid) = normals(&pts);
    assert_eq!(valid, 2500);
    assert!(n.iter().all(|n| n.n[2] < -0.9999 && n.curvature < 1e-6));
    let cloud = Cloud::new(&pts).unwrap();
    let v = vfh_of(&cloud, &n, &VfhParams::default()).unwrap();
    assert!((v[180..].iter().sum::<f32>() - 100.0).abs() < 1e-2);
    let g = grsd_of(&cloud, &n, &GrsdParams::default()).unwrap();
    // Only plane cells (class 1) and their empty neighbours: bins (1,1) and (1,5).
    assert!(
        g.iter()
            .enumerate()
            .all(|(i, &x)| x == 0.0 || i == 6 || i == 10),
        "{g:?}"
    );
}

#[test]
fn collinear_cloud_is_handled() {
    let pts: Vec<Point> = (0..500)
        .map(|i| Point::xyz(i as f32 * 0.001, 0.0, 1.0))
        .collect();
    let (n, _) = normals(&pts);
    for nv in n.iter().filter(|n| n.is_valid()) {
        assert!(nv.n[0].abs() < 1e-3, "normal along the line: {nv:?}");
    }
    let cloud = Cloud::new(&pts).unwrap();
    match vfh_of(&cloud, &n, &VfhParams::default()) {
        Ok(v) => assert!(v.iter().all(|x| x.is_finite())),
        Err(e) => assert!(matches!(e, Error::TooFewPoints { .. })),
    }
    let g = grsd_of(&cloud, &n, &GrsdParams::default()).unwrap();
    assert!(g.iter().all(|x| x.is_finite()));
}

#[test]
fn million_scattered_points() {
    let mut r = lcg(3);
    let pts: Vec<Point> = (0..1_000_000)
        .map(|_| Point::xyz(2.0 * r() - 1.0, 2.0 * r() - 1.0, 1.0 + 2.0 * r()))
        .collect();
    let (n, valid) = normals(&pts);
    assert!(valid > 900_000, "{valid}");
    let cloud = Cloud::new(&pts).unwrap();
    let v = vfh_of(&cloud, &n, &VfhParams::default()).unwrap();
    assert!((v[180..].iter().sum::<f32>() - 100.0).abs() < 0.5);
    let g = grsd_of(&cloud, &n, &GrsdParams::default()).unwrap();
    // 26 transitions per occupied voxel (≈ 40³ of them, PCL's ⌊coord·(1/r)⌋ indexing).
    let inv = 1.0f32 / 0.05;
    let voxels: std::collections::HashSet<[i64; 3]> = pts
        .iter()
        .map(|p| p.position().map(|v| (v * inv).floor() as i64))
        .collect();
    assert!(voxels.len() >= 64_000);
    assert_eq!(transitions(&g), 26.0 * voxels.len() as f32);
}

#[test]
fn dense_cluster_million() {
    // A million points inside 1 cm: each query covers the cluster's cell wholesale.
    let mut r = lcg(5);
    let pts: Vec<Point> = (0..1_000_000)
        .map(|_| Point::xyz(0.01 * r(), 0.01 * r(), 1.0 + 0.01 * r()))
        .collect();
    let (_, valid) = normals(&pts);
    assert_eq!(valid, 1_000_000);
}

#[test]
fn radius_too_small_for_extent_is_an_error() {
    let pts = [
        Point::xyz(-500.0, 0.0, 0.0),
        Point::xyz(500.0, 300.0, 200.0),
        Point::xyz(0.0, 1.0, 2.0),
    ];
    let cloud = Cloud::new(&pts).unwrap();
    let n = [Normal {
        n: [0.0, 0.0, -1.0],
        curvature: 0.0,
    }; 3];
    assert!(matches!(
        grsd_of(&cloud, &n, &GrsdParams { radius_m: 1e-4 }),
        Err(Error::InvalidParameter(_))
    ));
    let tiny = NormalParams {
        radius_m: 1e-12,
        viewpoint: [0.0; 3],
    };
    assert!(matches!(
        estimate_normals(&cloud, &tiny),
        Err(Error::InvalidParameter(_))
    ));
}

#[test]
fn normalised_descriptors_sum_to_one() {
    let pts: Vec<Point> = (0..2500)
        .map(|i| {
            let (x, y) = ((i % 50) as f32 * 0.004, (i / 50) as f32 * 0.004);
            Point::xyz(x, y, 1.0 + 2.0 * (x - 0.1) * (x - 0.1))
        })
        .collect();
    let (n, _) = normals(&pts);
    let cloud = Cloud::new(&pts).unwrap();
    let mut v = vfh_of(&cloud, &n, &VfhParams::default()).unwrap();
    let mut g = grsd_of(&cloud, &n, &GrsdParams::default()).unwrap();
    lense_core::descriptor::normalize_l1(&mut v).unwrap();
    lense_core::descriptor::normalize_l1(&mut g).unwrap();
    assert!((v.iter().sum::<f32>() - 1.0).abs() < 1e-5);
    assert!((g.iter().sum::<f32>() - 1.0).abs() < 1e-5);
}

/// A random cloud of `n` points in a box of side `side` m with random unit normals, and
/// a permutation. Coordinates come from a seeded generator rather than from proptest's
/// float shrinking, which would collapse points onto each other (exact ties, see above).
fn cloud_with_normals(
    n: std::ops::Range<usize>,
    side: f32,
) -> impl Strategy<Value = (Vec<Point>, Vec<Normal>, Vec<usize>)> {
    (n, any::<u64>()).prop_flat_map(move |(n, seed)| {
        let mut r = lcg(seed);
        let points: Vec<Point> = (0..n)
            .map(|_| Point::xyz(side * (r() - 0.5), side * (r() - 0.5), 0.7 + side * r()))
            .collect();
        let normals: Vec<Normal> = (0..n)
            .map(|_| {
                let (x, y, z) = (2.0 * r() - 1.0, 2.0 * r() - 1.0, -0.1 - 0.9 * r());
                let l = (x * x + y * y + z * z).sqrt();
                Normal {
                    n: [x / l, y / l, z / l],
                    curvature: 0.0,
                }
            })
            .collect();
        let perm = Just((0..n).collect::<Vec<usize>>()).prop_shuffle();
        (Just(points), Just(normals), perm)
    })
}

fn permuted<T: Copy>(v: &[T], perm: &[usize]) -> Vec<T> {
    perm.iter().map(|&i| v[i]).collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn vfh_is_invariant_to_point_order((pts, nrm, perm) in cloud_with_normals(3..120, 0.2)) {
        let a = vfh_of(&Cloud::new(&pts).unwrap(), &nrm, &VfhParams::default()).unwrap();
        let (pp, pn) = (permuted(&pts, &perm), permuted(&nrm, &perm));
        let b = vfh_of(&Cloud::new(&pp).unwrap(), &pn, &VfhParams::default()).unwrap();
        let count = 100.0 / (pts.len() - 1) as f32;
        for (x, y) in a.iter().zip(&b) {
            prop_assert!((x - y).abs() <= count * 1.001 + 1e-3, "{x} vs {y}");
        }
    }

    #[test]
    fn grsd_is_invariant_to_point_order_on_dense_clouds(
        (pts, nrm, perm) in cloud_with_normals(300..600, 0.06)
    ) {
        let params = GrsdParams { radius_m: 0.03 };
        let a = grsd_of(&Cloud::new(&pts).unwrap(), &nrm, &params).unwrap();
        let (pp, pn) = (permuted(&pts, &perm), permuted(&nrm, &perm));
        let b = grsd_of(&Cloud::new(&pp).unwrap(), &pn, &params).unwrap();
        prop_assert_eq!(a, b);
    }

    #[test]
    fn grsd_transition_count_is_invariant_on_sparse_clouds(
        (pts, nrm, perm) in cloud_with_normals(3..120, 0.2)
    ) {
        let params = GrsdParams { radius_m: 0.03 };
        let a = grsd_of(&Cloud::new(&pts).unwrap(), &nrm, &params).unwrap();
        let (pp, pn) = (permuted(&pts, &perm), permuted(&nrm, &perm));
        let b = grsd_of(&Cloud::new(&pp).unwrap(), &pn, &params).unwrap();
        prop_assert_eq!(transitions(&a), transitions(&b));
    }

    #[test]
    fn normals_are_invariant_to_point_order((pts, _nrm, perm) in cloud_with_normals(3..120, 0.1)) {
        let (a, va) = normals(&pts);
        let (b, vb) = normals(&permuted(&pts, &perm));
        prop_assert_eq!(va, vb);
        for (j, &i) in perm.iter().enumerate() {
            prop_assert_eq!(a[i].is_valid(), b[j].is_valid());
            if a[i].is_valid() {
                let dot: f32 = (0..3).map(|k| a[i].n[k] * b[j].n[k]).sum();
                prop_assert!(dot > 1.0 - 1e-4, "{:?} vs {:?}", a[i], b[j]);
            }
        }
    }
}
