//! OrthographicNet views (`lense_core::geometry::views`) of the real fixture clouds: every point's pixel
//! is drawn, each view spans the object's extent along the right LRF axes, and the images do
//! not depend on the order of the points.

use lense::deep::RenderedViews;
use lense_core::geometry::views::{PLANES, Plane, ViewParams};
use lense_core::{Cloud, Point};

const FIXTURES: [&str; 7] = [
    "bun0.pcd",
    "camera.ply",
    "coffee_cup.ply",
    "good_bottle.pcd",
    "good_bowl.pcd",
    "good_plate.pcd",
    "good_vase.pcd",
];

fn load(name: &str) -> Vec<Point> {
    let path = lense_tests::shared_dir().join("fixtures/clouds").join(name);
    lense::io::read_cloud(&path).unwrap().points
}

fn render(points: &[Point]) -> RenderedViews {
    RenderedViews::render(&Cloud::new(points).unwrap(), &ViewParams::default()).unwrap()
}

#[test]
#[ignore = "needs ../shared"]
fn every_point_is_drawn_in_all_six_images() {
    for name in FIXTURES {
        let points = load(name);
        let v = render(&points);
        let n = v.resolution;
        let colours: std::collections::HashSet<[u8; 3]> =
            points.iter().map(|q| [q.r, q.g, q.b]).collect();
        for (i, plane) in PLANES.into_iter().enumerate() {
            for p in &points {
                let (row, col, _) = v.summary.locate(plane, p.position());
                let px = i * n * n + row * n + col;
                assert!(
                    v.grey[px] > 0,
                    "{name} {plane:?}: pixel ({row}, {col}) empty"
                );
                // RGB: black points are indistinguishable from the background, so only
                // check that some point of the view wins the pixel.
                let colour = &v.rgb[3 * px..3 * px + 3];
                assert!(colours.contains(colour), "{name} {plane:?}");
            }
        }
    }
}

#[test]
#[ignore = "needs ../shared"]
fn each_view_spans_the_object_along_its_two_axes() {
    for name in FIXTURES {
        let points = load(name);
        let v = render(&points);
        let s = v.summary;
        let n = v.resolution;
        let cell = s.side_m / n as f32;
        let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
        for p in &points {
            let q = s.frame.to_local(p.position());
            for a in 0..3 {
                lo[a] = lo[a].min(q[a]);
                hi[a] = hi[a].max(q[a]);
            }
        }
        // The frame orders the axes by decreasing spread, so views see X, Y, Z as documented.
        let axes = [(Plane::YoZ, 1, 2), (Plane::XoZ, 0, 2), (Plane::XoY, 0, 1)];
        for (i, (plane, au, av)) in axes.into_iter().enumerate() {
            let img = &v.grey[i * n * n..(i + 1) * n * n];
            let rows: Vec<usize> = (0..n)
                .filter(|r| img[r * n..r * n + n].iter().any(|&g| g > 0))
                .collect();
            let cols: Vec<usize> = (0..n)
                .filter(|c| (0..n).any(|r| img[r * n + c] > 0))
                .collect();
            let span = |idx: &[usize]| (idx[idx.len() - 1] + 1 - idx[0]) as f32;
            let r = 2.0 * f32::from(s.splat_radius[i]) + 1.0;
            for (got, axis) in [(span(&rows), au), (span(&cols), av)] {
                let want = (hi[axis] - lo[axis]) / cell;
                assert!(
                    got >= want - 1.0 && got <= want + r + 1.0,
                    "{name} {plane:?} axis {axis}: {got} pixels, extent {want}"
                );
            }
        }
    }
}

#[test]
#[ignore = "needs ../shared"]
fn images_do_not_depend_on_point_order() {
    for name in FIXTURES {
        let points = load(name);
        let mut shuffled = points.clone();
        shuffled.reverse();
        let len = shuffled.len();
        for i in 0..len {
            shuffled.swap(i, (i * 7919 + 13) % len);
        }
        let (a, b) = (render(&points), render(&shuffled));
        let differ = |x: &[u8], y: &[u8]| x.iter().zip(y).filter(|(p, q)| p != q).count();
        // The f32 centroid of the frame may move by an ulp with the order, which can move a
        // point across a pixel border: allow 0.2 % of the values.
        let (g, c) = (differ(&a.grey, &b.grey), differ(&a.rgb, &b.rgb));
        assert!(
            g * 500 <= a.grey.len() && c * 500 <= a.rgb.len(),
            "{name}: {g} grey, {c} rgb values differ"
        );
    }
}
