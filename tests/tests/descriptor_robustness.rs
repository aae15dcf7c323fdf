//! Bad and extreme input for GOOD and ESF: each gives a clear error or a correct result, never
//! a panic or a hang; and GOOD's invariances as property tests.
//!
//! What GOOD is invariant to (spec §1.4, §1.5, documented in `descriptor::good`): its frame
//! takes Eigen's eigenvector signs, which are deterministic but not covariant — rotating or
//! reordering a cloud can flip v0 and/or v1 — and its sign vote only repairs a half-turn
//! about Z. So the descriptor of a moved or permuted cloud equals the original cloud's
//! descriptor in one of the four frames (±v0, ±v1), up to f32 rounding that may move a point
//! across a bin edge (order-dependent f32 sums, rotated coordinates). The properties check
//! exactly that, allowing two points per projection to change bins.

use lense_core::descriptor::esf;
use lense_core::descriptor::good::{self, GoodParams};
use lense_core::geometry::frame::LocalFrame;
use lense_core::{Cloud, Error, Point};
use proptest::prelude::*;
use std::time::{Duration, Instant};

fn good_of(points: &[Point], bins: usize) -> Result<Vec<f32>, Error> {
    let mut out = vec![0.0; good::len(bins)];
    good::describe(
        &Cloud::new(points)?,
        &GoodParams {
            bins,
            ..GoodParams::default()
        },
        &mut out,
    )?;
    Ok(out)
}

fn esf_of(points: &[Point]) -> Result<[f32; esf::LEN], Error> {
    let mut scratch = vec![0u32; esf::FAST_SCRATCH_LEN];
    let mut out = [0.0; esf::LEN];
    esf::describe(
        &Cloud::new(points)?,
        esf::REFERENCE_SEED,
        &mut scratch,
        &mut out,
    )?;
    Ok(out)
}

fn lcg(seed: u64) -> impl FnMut() -> f32 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (s >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// A noisy box surface-ish cloud of `n` points, 0.2 × 0.1 × 0.05 m, 1 m from the sensor.
fn box_cloud(n: usize, seed: u64) -> Vec<Point> {
    let mut r = lcg(seed);
    (0..n)
        .map(|_| Point::xyz(0.2 * r() - 0.1, 0.1 * r() - 0.05, 1.0 + 0.05 * r()))
        .collect()
}

fn each_block_sums_to_one(d: &[f32], bins: usize) {
    for block in d.chunks_exact(bins * bins) {
        let sum: f32 = block.iter().sum();
        assert!((sum - 1.0).abs() < 1e-4, "block sums to {sum}");
    }
}

#[test]
fn empty_and_non_finite_clouds_are_refused_by_cloud() {
    assert_eq!(Cloud::new(&[]).err(), Some(Error::EmptyCloud));
    let nan = [Point::xyz(0.0, f32::NAN, 0.0)];
    assert_eq!(
        good_of(&nan, 9).err(),
        Some(Error::NonFinitePoint { index: 0 })
    );
    assert_eq!(esf_of(&nan).err(), Some(Error::NonFinitePoint { index: 0 }));
}

#[test]
fn one_point_and_identical_points() {
    let one = [Point::xyz(0.1, 0.2, 0.9)];
    each_block_sums_to_one(&good_of(&one, 9).unwrap(), 9);
    assert_eq!(
        esf_of(&one).err(),
        Some(Error::TooFewPoints { needed: 3, got: 1 })
    );
    let same = vec![Point::xyz(0.1, 0.2, 0.9); 500];
    let d = good_of(&same, 9).unwrap();
    each_block_sums_to_one(&d, 9);
    // Everything in the centre cell (4, 4) of each 9 × 9 projection.
    for block in d.chunks_exact(81) {
        assert_eq!(block[4 * 9 + 4], 1.0);
    }
    assert_eq!(esf_of(&same).err(), Some(Error::DegenerateCloud));
}

#[test]
fn flat_clouds_are_described() {
    let flat: Vec<Point> = box_cloud(2000, 3)
        .into_iter()
        .map(|p| Point::xyz(p.x, p.y, 1.0))
        .collect();
    each_block_sums_to_one(&good_of(&flat, 9).unwrap(), 9);
    let e = esf_of(&flat).unwrap();
    assert!((e.iter().sum::<f32>() - 1.0).abs() < 1e-4);
}

#[test]
fn collinear_clouds() {
    let mut r = lcg(5);
    let line: Vec<Point> = (0..1000)
        .map(|_| {
            let t = r();
            Point::xyz(0.3 * t, 0.2 * t - 0.1, 1.0 + 0.1 * t)
        })
        .collect();
    each_block_sums_to_one(&good_of(&line, 9).unwrap(), 9);
    let start = Instant::now();
    assert_eq!(esf_of(&line).err(), Some(Error::DegenerateCloud));
    // Refused up front, not after a million draws.
    assert!(start.elapsed() < Duration::from_secs(2));
    // Two distinct points, many copies: also a line.
    let two: Vec<Point> = (0..300)
        .map(|i| Point::xyz((i % 2) as f32, 0.0, 1.0))
        .collect();
    assert_eq!(esf_of(&two).err(), Some(Error::DegenerateCloud));
}

#[test]
fn esf_gives_up_after_a_bounded_number_of_draws() {
    // Three distinct points, but one of them 3000 times: a draw hits all three with
    // probability ~1e-6, so PCL would spend billions of draws; lense stops at MAX_DRAWS.
    let mut pts = vec![Point::xyz(0.0, 0.0, 1.0); 3000];
    pts.push(Point::xyz(0.1, 0.0, 1.0));
    pts.push(Point::xyz(0.0, 0.1, 1.0));
    let start = Instant::now();
    assert_eq!(esf_of(&pts).err(), Some(Error::DegenerateCloud));
    assert!(start.elapsed() < Duration::from_secs(30));
    // Three distinct points alone are fine.
    assert!(esf_of(&pts[2998..]).is_ok());
}

#[test]
fn huge_coordinates_are_errors() {
    let huge = [
        Point::xyz(3e38, 0.0, 0.0),
        Point::xyz(-3e38, 1.0, 0.0),
        Point::xyz(0.0, 0.0, 3e38),
    ];
    assert!(matches!(good_of(&huge, 9), Err(Error::NonFiniteValue(_))));
    assert!(matches!(esf_of(&huge), Err(Error::NonFiniteValue(_))));
}

#[test]
fn a_million_points() {
    let pts = box_cloud(1_000_000, 9);
    each_block_sums_to_one(&good_of(&pts, 9).unwrap(), 9);
    let e = esf_of(&pts).unwrap();
    assert!((e.iter().sum::<f32>() - 1.0).abs() < 1e-4);
}

/// L1 distance of `d` to the nearest of GOOD's four sign variants of `points`' own frame.
fn distance_to_sign_variants(points: &[Point], d: &[f32], bins: usize) -> f32 {
    let cloud = Cloud::new(points).unwrap();
    let f = LocalFrame::of(&cloud).unwrap();
    // Recover v0, v1 from the axes: Y = v1, Z = X × Y = −v0.
    let (v1, v0) = (f.axes[1], f.axes[2].map(|c| -c));
    let params = GoodParams {
        bins,
        ..GoodParams::default()
    };
    let mut best = f32::INFINITY;
    for (s0, s1) in [(1.0f32, 1.0f32), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
        let frame = LocalFrame::from_eigenvectors(
            f.origin,
            v0.map(|c| s0 * c),
            v1.map(|c| s1 * c),
            f.eigenvalues,
        );
        let mut out = vec![0.0; good::len(bins)];
        good::describe_in_frame(&cloud, &frame, &params, &mut out).unwrap();
        best = best.min(out.iter().zip(d).map(|(a, b)| (a - b).abs()).sum());
    }
    best
}

/// Anisotropic random clouds (distinct spreads, so the frame is well defined).
fn clouds() -> impl Strategy<Value = Vec<Point>> {
    prop::collection::vec((-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0), 40..300).prop_map(|v| {
        v.into_iter()
            .map(|(a, b, c)| Point::xyz(0.12 * a, 0.06 * b * b * b + 0.03 * b, 0.8 + 0.02 * c * c))
            .collect()
    })
}

/// A rotation matrix from a (not necessarily unit) quaternion.
fn rotation(q: [f32; 4]) -> [[f32; 3]; 3] {
    let n = (q.iter().map(|v| v * v).sum::<f32>()).sqrt();
    let [w, x, y, z] = q.map(|v| v / n);
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn good_is_invariant_to_point_order(points in clouds(), seed in any::<u64>()) {
        let mut shuffled = points.clone();
        let mut r = lcg(seed);
        for i in (1..shuffled.len()).rev() {
            let j = ((r() * (i + 1) as f32) as usize).min(i);
            shuffled.swap(i, j);
        }
        let d = good_of(&shuffled, 9).unwrap();
        let dist = distance_to_sign_variants(&points, &d, 9);
        // Two points per projection may cross a bin edge: 3 × 2 × 2/N.
        prop_assert!(dist <= 12.0 / points.len() as f32 + 1e-5, "L1 {dist}");
    }

    #[test]
    fn good_is_invariant_to_rigid_motions_up_to_eigenvector_signs(
        points in clouds(),
        q in prop::array::uniform4(-1.0f32..1.0),
        t in prop::array::uniform3(-0.5f32..0.5),
    ) {
        prop_assume!(q.iter().map(|v| v * v).sum::<f32>() > 0.01);
        let r = rotation(q);
        let moved: Vec<Point> = points
            .iter()
            .map(|p| {
                let v = [p.x, p.y, p.z];
                let row = |i: usize| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2] + t[i];
                Point::xyz(row(0), row(1), row(2))
            })
            .collect();
        let d = good_of(&moved, 9).unwrap();
        let dist = distance_to_sign_variants(&points, &d, 9);
        prop_assert!(dist <= 12.0 / points.len() as f32 + 1e-5, "L1 {dist}");
    }
}
