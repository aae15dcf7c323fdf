//! Tabletop segmentation of an organized [`Frame`]: the support plane, then every object on
//! it, touching and stacked ones separated at concave creases.
//!
//! The steps, each linear in the number of pixels and using only image neighbourhoods:
//!
//! 1. **Normals** from integral images of the points (PCL's "average 3D gradient" idea): the
//!    tangent along u is the mean of the `r` columns right of a pixel minus the mean of the
//!    `r` columns left of it, over `2r + 1` rows, likewise along v; the normal is their cross
//!    product, oriented towards the camera. A tangent longer than `max_slope` times the
//!    pixel spacing straddles a depth jump and leaves the pixel without a normal.
//! 2. **Support plane** by one-point RANSAC (a pixel and its normal are a plane hypothesis)
//!    on a sparse pixel grid, scored by inliers within `plane_distance` whose normals agree
//!    within `plane_angle_deg`, refined by least squares. Oriented so the camera is on the
//!    positive side, which makes flipped frames (z < 0) work unchanged.
//! 3. **Candidates**: pixels between `min_height` and `max_height` above the plane.
//! 4. **Concave creases**: a candidate is a crease pixel when the normals `crease_step`
//!    pixels before and after it, in any of four image directions, bend towards each other
//!    by more than `concave_angle_deg` (LCCP's convexity criterion, (n₂ − n₁)·(p₂ − p₁) < 0,
//!    evaluated on pixels instead of supervoxels). Stacked and touching objects meet at such
//!    creases; convex edges of one object (box corners, cylinders) do not break it.
//! 5. **Components**: 4-connected non-crease candidates whose neighbours lie within
//!    `connect_distance` × range of each other; components of at least `min_seed` pixels
//!    seed objects, and the crease and left-over pixels join the nearest seed by a
//!    breadth-first growth under the same distance rule.
//! 6. **Merges** of segments that belong together (LCCP's second stage, on segments): two
//!    touching segments merge when the normals `merge_depth` pixels inside each, on either
//!    side of their common edge, meet convex or flat (within `merge_flat_deg`) for a share
//!    `merge_convex_share` of the edge; and two neighbouring segments side by side in height
//!    merge when their footprints on the plane overlap (`nest_overlap`) or one lies within
//!    the circular wall of the other (radius up to `max_radius`): the inner and outer
//!    surfaces of a cup or bowl, which its rim separates in the image.
//! 7. **Objects**: at least `min_object_points` pixels, centroid over the support plane's
//!    extent (the convex hull of its inliers, widened by `hull_margin`), numbered by
//!    decreasing size.
//!
//! Colour is not used: on mOSD the geometric steps alone separate every group better than
//! the PCL peer (SCENES.md), so colour edges (box prints) would only add over-segmentation
//! risk without a measured gain.

use std::collections::{HashMap, VecDeque};

use nalgebra::{Matrix3, SymmetricEigen};
use thiserror::Error;

use super::frame::Frame;

/// Every setting of [`segment`]; the defaults work on all the shared frames (mOSD learn,
/// PCL's samples) and are the same for every scene group.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Params {
    /// Half-size in pixels of the normal-estimation boxes.
    pub normal_radius: usize,
    /// A tangent longer than this many pixel spacings is a depth jump (no normal there).
    pub max_slope: f32,
    /// Pixel step of the sparse grid the plane is searched on.
    pub plane_step: usize,
    /// RANSAC hypotheses.
    pub plane_iterations: usize,
    /// Largest distance of a plane inlier, metres.
    pub plane_distance: f32,
    /// Largest angle between an inlier's normal and the plane's, degrees.
    pub plane_angle_deg: f32,
    /// Fewest pixels (at full resolution) of a support plane; fewer: no plane, no objects.
    pub min_plane_pixels: usize,
    /// Lowest height of an object point above the plane, metres.
    pub min_height: f32,
    /// Highest height of an object point above the plane, metres.
    pub max_height: f32,
    /// Step in pixels between the two normals compared by the crease test.
    pub crease_step: usize,
    /// Concave bend beyond which a pixel is a crease, degrees.
    pub concave_angle_deg: f32,
    /// Neighbouring pixels connect when closer than this fraction of their range.
    pub connect_distance: f32,
    /// Fewest pixels of a component that seeds an object.
    pub min_seed: usize,
    /// How far (pixels) into each of two touching segments their normals are compared.
    pub merge_depth: usize,
    /// Bends up to this many degrees concave still count as flat when merging.
    pub merge_flat_deg: f32,
    /// Fewest boundary votes for two segments to merge.
    pub merge_min_votes: u32,
    /// Share of convex votes needed to merge, 0..=1.
    pub merge_convex_share: f32,
    /// Share of the smaller footprint two neighbouring segments must share to merge as one
    /// container, 0..=1.
    pub nest_overlap: f32,
    /// Largest radius of a container's circular wall, metres.
    pub max_radius: f32,
    /// Fewest pixels of an object.
    pub min_object_points: usize,
    /// How far outside the plane's convex hull an object's centroid may lie, metres.
    pub hull_margin: f32,
    /// Seed of the RANSAC sampler (results are deterministic).
    pub seed: u64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            normal_radius: 4,
            max_slope: 5.0,
            plane_step: 6,
            plane_iterations: 150,
            plane_distance: 0.01,
            plane_angle_deg: 20.0,
            min_plane_pixels: 5000,
            min_height: 0.008,
            max_height: 1.0,
            crease_step: 4,
            concave_angle_deg: 30.0,
            connect_distance: 0.01,
            min_seed: 50,
            merge_depth: 6,
            merge_flat_deg: 10.0,
            merge_min_votes: 5,
            merge_convex_share: 0.7,
            nest_overlap: 0.3,
            max_radius: 0.25,
            min_object_points: 200,
            hull_margin: 0.02,
            seed: 0x5eed,
        }
    }
}

/// A parameter is out of its range.
#[derive(Debug, Error, PartialEq)]
#[error("segmentation parameter {name} = {value}: {problem}")]
pub struct ParamError {
    /// The parameter.
    pub name: &'static str,
    /// Its value, printed.
    pub value: String,
    /// The allowed range.
    pub problem: &'static str,
}

impl Params {
    /// Sets one parameter from `name=value` (the names of the fields).
    pub fn set(&mut self, item: &str) -> Result<(), ParamError> {
        let bad = |problem| ParamError {
            name: "--set",
            value: item.to_string(),
            problem,
        };
        let (name, value) = item
            .split_once('=')
            .ok_or_else(|| bad("expected NAME=VALUE"))?;
        let value: f64 = value
            .trim()
            .parse()
            .map_err(|_| bad("the value is not a number"))?;
        let mut map = match serde_json::to_value(&*self) {
            Ok(serde_json::Value::Object(map)) => map,
            _ => return Err(bad("parameters are not a map")),
        };
        let slot = map
            .get_mut(name.trim())
            .ok_or_else(|| bad("no such parameter (see --help)"))?;
        *slot = if slot.is_u64() {
            if value < 0.0 || value.fract() != 0.0 {
                return Err(bad("this parameter is a whole number >= 0"));
            }
            serde_json::json!(value as u64)
        } else {
            serde_json::json!(value)
        };
        *self = serde_json::from_value(serde_json::Value::Object(map))
            .map_err(|_| bad("the value does not fit this parameter"))?;
        Ok(())
    }

    /// Checks every parameter's range.
    pub fn check(&self) -> Result<(), ParamError> {
        let int = |name, v: usize, lo: usize, hi: usize, problem| {
            if v < lo || v > hi {
                Err(ParamError {
                    name,
                    value: v.to_string(),
                    problem,
                })
            } else {
                Ok(())
            }
        };
        let real = |name, v: f32, lo: f32, hi: f32, problem| {
            if !(v.is_finite() && v >= lo && v <= hi) {
                Err(ParamError {
                    name,
                    value: v.to_string(),
                    problem,
                })
            } else {
                Ok(())
            }
        };
        int("normal_radius", self.normal_radius, 1, 50, "must be 1..=50")?;
        int("plane_step", self.plane_step, 1, 64, "must be 1..=64")?;
        int(
            "plane_iterations",
            self.plane_iterations,
            1,
            100_000,
            "must be 1..=100000",
        )?;
        int("crease_step", self.crease_step, 1, 50, "must be 1..=50")?;
        int("merge_depth", self.merge_depth, 1, 100, "must be 1..=100")?;
        real(
            "merge_flat_deg",
            self.merge_flat_deg,
            0.0,
            90.0,
            "must be in [0, 90]",
        )?;
        real(
            "merge_convex_share",
            self.merge_convex_share,
            0.0,
            1.0,
            "must be in [0, 1]",
        )?;
        real(
            "nest_overlap",
            self.nest_overlap,
            0.0,
            1.0,
            "must be in [0, 1]",
        )?;
        real(
            "max_radius",
            self.max_radius,
            0.0,
            100.0,
            "must be in [0, 100] m",
        )?;
        real(
            "max_slope",
            self.max_slope,
            1.0,
            1000.0,
            "must be in [1, 1000]",
        )?;
        real(
            "plane_distance",
            self.plane_distance,
            1e-4,
            1.0,
            "must be in [0.0001, 1] m",
        )?;
        real(
            "plane_angle_deg",
            self.plane_angle_deg,
            0.1,
            90.0,
            "must be in [0.1, 90]",
        )?;
        real(
            "min_height",
            self.min_height,
            0.0,
            1.0,
            "must be in [0, 1] m",
        )?;
        real(
            "max_height",
            self.max_height,
            self.min_height,
            100.0,
            "must be in [min_height, 100] m",
        )?;
        real(
            "concave_angle_deg",
            self.concave_angle_deg,
            0.1,
            180.0,
            "must be in [0.1, 180]",
        )?;
        real(
            "connect_distance",
            self.connect_distance,
            1e-4,
            1.0,
            "must be in [0.0001, 1]",
        )?;
        real(
            "hull_margin",
            self.hull_margin,
            0.0,
            100.0,
            "must be in [0, 100] m",
        )?;
        Ok(())
    }
}

/// The support plane: `normal · p + offset` is a point's height above it (the camera is on
/// the positive side).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Plane {
    /// Unit normal.
    pub normal: [f32; 3],
    /// Offset, metres (the camera's height above the plane).
    pub offset: f32,
    /// Inlier pixels (estimated from the sparse grid, × `plane_step²`).
    pub inliers: usize,
}

impl Plane {
    /// Height of `p` above the plane, metres.
    pub fn height(&self, p: [f32; 3]) -> f32 {
        dot(self.normal, p) + self.offset
    }
}

/// An oriented bounding box: `axes[2]` is the plane normal (objects stand on the table), the
/// other two the principal directions of the object's footprint.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Obb {
    /// Centre, metres.
    pub center: [f32; 3],
    /// Unit axes (rows).
    pub axes: [[f32; 3]; 3],
    /// Full lengths along the axes, metres.
    pub size: [f32; 3],
}

/// One segmented object.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    /// 1-based label, by decreasing size.
    pub index: u32,
    /// Its pixels, ascending.
    pub pixels: Vec<u32>,
    /// Mean of its points, metres.
    pub centroid: [f32; 3],
    /// Bounding box aligned with the support plane.
    pub obb: Obb,
}

/// The result of [`segment`].
#[derive(Debug, Clone, PartialEq)]
pub struct Segmentation {
    /// The support plane, if the frame has one.
    pub plane: Option<Plane>,
    /// Label of each pixel: 0 none, `k` object `k`.
    pub labels: Vec<u32>,
    /// The objects, `objects[k - 1]` labelled `k`.
    pub objects: Vec<Object>,
}

impl Segmentation {
    /// The label of every input point of `frame`, in input order (0 = not an object).
    pub fn point_labels(&self, frame: &Frame) -> Vec<u32> {
        frame
            .source
            .iter()
            .map(|&px| self.labels.get(px as usize).copied().unwrap_or(0))
            .collect()
    }
}

fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: [f32; 3]) -> f32 {
    dot(a, a).sqrt()
}

fn finite(p: [f32; 3]) -> bool {
    p[0].is_finite() && p[1].is_finite() && p[2].is_finite()
}

/// Integral images of the valid points' coordinates and counts: entry (v, u) of the
/// `(w + 1) × (h + 1)` tables sums the pixels above and left of (u, v).
#[derive(Debug, Default)]
struct Integral {
    w1: usize,
    sum: Vec<[f64; 3]>,
    count: Vec<u32>,
}

impl Integral {
    /// Fills the tables for `frame`, reusing their memory.
    fn fill(&mut self, frame: &Frame) {
        let (w, h) = (frame.width, frame.height);
        let w1 = w + 1;
        let (sum, count) = (&mut self.sum, &mut self.count);
        sum.clear();
        count.clear();
        sum.resize(w1 * (h + 1), [0.0; 3]);
        count.resize(w1 * (h + 1), 0);
        self.w1 = w1;
        for v in 0..h {
            let mut row = [0.0f64; 3];
            let mut row_count = 0u32;
            for u in 0..w {
                let p = frame.points[v * w + u];
                if finite(p) {
                    row[0] += f64::from(p[0]);
                    row[1] += f64::from(p[1]);
                    row[2] += f64::from(p[2]);
                    row_count += 1;
                }
                let above = sum[v * w1 + u + 1];
                let at = (v + 1) * w1 + u + 1;
                sum[at] = [above[0] + row[0], above[1] + row[1], above[2] + row[2]];
                count[at] = count[v * w1 + u + 1] + row_count;
            }
        }
    }

    /// Mean point and count of the pixels in columns `u0..u1`, rows `v0..v1`.
    fn mean(&self, u0: usize, u1: usize, v0: usize, v1: usize) -> ([f32; 3], u32) {
        let (a, b, c, d) = (
            v0 * self.w1 + u0,
            v0 * self.w1 + u1,
            v1 * self.w1 + u0,
            v1 * self.w1 + u1,
        );
        let n = self.count[d] + self.count[a] - self.count[b] - self.count[c];
        if n == 0 {
            return ([0.0; 3], 0);
        }
        let s = |k: usize| {
            ((self.sum[d][k] + self.sum[a][k] - self.sum[b][k] - self.sum[c][k]) / f64::from(n))
                as f32
        };
        ([s(0), s(1), s(2)], n)
    }
}

/// Normal of pixel (u, v) from the integral images, or `None` (invalid pixel, too few
/// valid neighbours, or a depth jump inside the boxes).
fn normal_at(
    frame: &Frame,
    integral: &Integral,
    params: &Params,
    u: usize,
    v: usize,
) -> Option<[f32; 3]> {
    let (w, h) = (frame.width, frame.height);
    let p = frame.points[v * w + u];
    if !finite(p) {
        return None;
    }
    let r = params.normal_radius;
    let (u0, u1) = (u.saturating_sub(r), (u + r + 1).min(w));
    let (v0, v1) = (v.saturating_sub(r), (v + r + 1).min(h));
    if u0 == u || u + 1 == u1 || v0 == v || v + 1 == v1 {
        return None;
    }
    let need = (r * (2 * r + 1) / 3).max(1) as u32;
    let (left, nl) = integral.mean(u0, u, v0, v1);
    let (right, nr) = integral.mean(u + 1, u1, v0, v1);
    let (top, nt) = integral.mean(u0, u1, v0, v);
    let (bottom, nb) = integral.mean(u0, u1, v + 1, v1);
    if nl < need || nr < need || nt < need || nb < need {
        return None;
    }
    let (tu, tv) = (sub(right, left), sub(bottom, top));
    let limit = params.max_slope * (r as f32 + 1.0) * norm(p) / frame.focal;
    if norm(tu) > limit || norm(tv) > limit {
        return None;
    }
    let n = cross(tu, tv);
    let len = norm(n);
    if !(len > 0.0 && len.is_finite()) {
        return None;
    }
    let s = if dot(n, p) > 0.0 {
        -1.0 / len
    } else {
        1.0 / len
    };
    Some([n[0] * s, n[1] * s, n[2] * s])
}

/// A small deterministic generator (xorshift64*) for RANSAC.
struct Rng(u64);

impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 33) as usize % n.max(1)
    }
}

/// Least-squares plane through `points` (normal = least-variance direction).
fn fit_plane(points: &[[f32; 3]]) -> Option<([f32; 3], f32)> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let mut c = [0.0f64; 3];
    for p in points {
        for k in 0..3 {
            c[k] += f64::from(p[k]) / n;
        }
    }
    let mut m = Matrix3::<f64>::zeros();
    for p in points {
        let d = [
            f64::from(p[0]) - c[0],
            f64::from(p[1]) - c[1],
            f64::from(p[2]) - c[2],
        ];
        for i in 0..3 {
            for j in 0..3 {
                m[(i, j)] += d[i] * d[j];
            }
        }
    }
    let eig = SymmetricEigen::new(m);
    let k = eig.eigenvalues.imin();
    let e = eig.eigenvectors.column(k);
    let normal = [e[0] as f32, e[1] as f32, e[2] as f32];
    let c = [c[0] as f32, c[1] as f32, c[2] as f32];
    (norm(normal) > 0.5).then(|| (normal, -dot(normal, c)))
}

/// Finds the support plane on the sparse grid; also returns the grid's inlier points.
fn find_plane(
    frame: &Frame,
    integral: &Integral,
    params: &Params,
) -> Option<(Plane, Vec<[f32; 3]>)> {
    let (w, h, step) = (frame.width, frame.height, params.plane_step);
    let mut grid: Vec<([f32; 3], [f32; 3])> = Vec::new();
    for v in (0..h).step_by(step) {
        for u in (0..w).step_by(step) {
            if let Some(n) = normal_at(frame, integral, params, u, v) {
                grid.push((frame.points[v * w + u], n));
            }
        }
    }
    if grid.is_empty() {
        return None;
    }
    let cos = params.plane_angle_deg.to_radians().cos();
    let inliers = |normal: [f32; 3], offset: f32| {
        grid.iter().filter(move |(p, n)| {
            (dot(normal, *p) + offset).abs() < params.plane_distance && dot(normal, *n).abs() > cos
        })
    };
    let mut rng = Rng(params.seed | 1);
    let mut best = (0usize, [0.0f32; 3], 0.0f32);
    // Hypotheses are scored on every third grid point, the winner refined on all of them.
    let sample: Vec<([f32; 3], [f32; 3])> = grid.iter().step_by(3).copied().collect();
    for _ in 0..params.plane_iterations {
        let (p, n) = grid[rng.below(grid.len())];
        let offset = -dot(n, p);
        let count = sample
            .iter()
            .filter(|(q, m)| {
                (dot(n, *q) + offset).abs() < params.plane_distance && dot(n, *m).abs() > cos
            })
            .count();
        if count > best.0 {
            best = (count, n, offset);
        }
    }
    let (mut normal, mut offset) = (best.1, best.2);
    for _ in 0..2 {
        let points: Vec<[f32; 3]> = inliers(normal, offset).map(|(p, _)| *p).collect();
        (normal, offset) = fit_plane(&points)?;
    }
    let points: Vec<[f32; 3]> = inliers(normal, offset).map(|(p, _)| *p).collect();
    let pixels = points.len() * step * step;
    if pixels < params.min_plane_pixels {
        return None;
    }
    if offset < 0.0 {
        normal = [-normal[0], -normal[1], -normal[2]];
        offset = -offset;
    }
    Some((
        Plane {
            normal,
            offset,
            inliers: pixels,
        },
        points,
    ))
}

/// Two unit vectors spanning the plane with normal `n`.
fn plane_basis(n: [f32; 3]) -> ([f32; 3], [f32; 3]) {
    let a = if n[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let e1 = cross(n, a);
    let l = norm(e1);
    let e1 = [e1[0] / l, e1[1] / l, e1[2] / l];
    (e1, cross(n, e1))
}

/// Convex hull (counter-clockwise, Andrew's monotone chain) of 2-D points.
fn convex_hull(mut pts: Vec<[f32; 2]>) -> Vec<[f32; 2]> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let turn = |o: [f32; 2], a: [f32; 2], b: [f32; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f32; 2]> = Vec::with_capacity(pts.len() + 1);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f32; 2]>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && turn(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Signed distance of `q` outside the convex polygon `hull` (≤ 0 inside), metres.
fn outside_hull(hull: &[[f32; 2]], q: [f32; 2]) -> f32 {
    if hull.len() < 3 {
        return f32::INFINITY;
    }
    let mut worst = f32::NEG_INFINITY;
    for (i, a) in hull.iter().enumerate() {
        let b = hull[(i + 1) % hull.len()];
        let e = [b[0] - a[0], b[1] - a[1]];
        let len = (e[0] * e[0] + e[1] * e[1]).sqrt().max(1e-9);
        // Outward normal of a counter-clockwise edge is (e.y, −e.x).
        let d = ((q[0] - a[0]) * e[1] - (q[1] - a[1]) * e[0]) / len;
        worst = worst.max(d);
    }
    worst
}

/// Segments `frame` into its support plane and the objects on it (a one-off
/// [`Segmenter`]).
pub fn segment(frame: &Frame, params: &Params) -> Result<Segmentation, ParamError> {
    Ok(Segmenter::new(params.clone())?.run(frame))
}

/// A segmenter that keeps its per-pixel scratch (integral images, normals, crease flags)
/// from frame to frame, as a robot's loop over a stream of frames would: after the first
/// frame of a size it allocates only its results.
#[derive(Debug)]
pub struct Segmenter {
    params: Params,
    integral: Integral,
    normals: Vec<[f32; 3]>,
    crease: Vec<bool>,
}

impl Segmenter {
    /// A segmenter with checked `params`.
    pub fn new(params: Params) -> Result<Self, ParamError> {
        params.check()?;
        Ok(Segmenter {
            params,
            integral: Integral::default(),
            normals: Vec::new(),
            crease: Vec::new(),
        })
    }

    /// Segments `frame`.
    pub fn run(&mut self, frame: &Frame) -> Segmentation {
        let Segmenter {
            params,
            integral,
            normals,
            crease,
        } = self;
        run(frame, params, integral, normals, crease)
    }
}

fn run(
    frame: &Frame,
    params: &Params,
    integral: &mut Integral,
    normals: &mut Vec<[f32; 3]>,
    crease: &mut Vec<bool>,
) -> Segmentation {
    let (w, h) = (frame.width, frame.height);
    let n = frame.len();
    let mut labels = vec![0u32; n];
    let empty = |plane, labels| Segmentation {
        plane,
        labels,
        objects: Vec::new(),
    };
    if n == 0 || w * h != n {
        return empty(None, labels);
    }
    integral.fill(frame);
    let integral = &*integral;
    let Some((plane, plane_points)) = find_plane(frame, integral, params) else {
        return empty(None, labels);
    };

    // Candidates and their normals.
    const CANDIDATE: u32 = u32::MAX;
    normals.clear();
    normals.resize(n, [f32::NAN; 3]);
    let mut any = false;
    for (i, p) in frame.points.iter().enumerate() {
        if !finite(*p) {
            continue;
        }
        let ht = plane.height(*p);
        if ht > params.min_height && ht < params.max_height {
            labels[i] = CANDIDATE;
            any = true;
            if let Some(nm) = normal_at(frame, integral, params, i % w, i / w) {
                normals[i] = nm;
            }
        }
    }
    if !any {
        return empty(Some(plane), vec![0; n]);
    }

    // Concave creases.
    let s = params.crease_step as isize;
    let tau = 2.0 * (params.concave_angle_deg.to_radians() / 2.0).sin();
    let dirs: [(isize, isize); 4] = [(1, 0), (0, 1), (1, 1), (1, -1)];
    let at = |u: isize, v: isize| -> Option<usize> {
        (u >= 0 && v >= 0 && (u as usize) < w && (v as usize) < h)
            .then(|| v as usize * w + u as usize)
    };
    crease.clear();
    crease.resize(n, false);
    for i in 0..n {
        if labels[i] != CANDIDATE {
            continue;
        }
        let (u, v) = ((i % w) as isize, (i / w) as isize);
        let range = norm(frame.points[i]);
        for (du, dv) in dirs {
            let (Some(a), Some(b)) = (at(u - s * du, v - s * dv), at(u + s * du, v + s * dv))
            else {
                continue;
            };
            if labels[a] != CANDIDATE || labels[b] != CANDIDATE {
                continue;
            }
            let (na, nb) = (normals[a], normals[b]);
            if !(finite(na) && finite(nb)) {
                continue;
            }
            let d = sub(frame.points[b], frame.points[a]);
            let len = norm(d);
            let pixels = (2 * s) as f32 * ((du * du + dv * dv) as f32).sqrt();
            if len <= 0.0 || len > params.max_slope * pixels * range / frame.focal {
                continue;
            }
            if -dot(sub(nb, na), d) / len > tau {
                crease[i] = true;
                break;
            }
        }
    }

    // Components of non-crease candidates, then growth into the rest.
    let connects = |a: usize, b: usize| {
        let (p, q) = (frame.points[a], frame.points[b]);
        norm(sub(p, q)) < params.connect_distance * norm(p)
    };
    let neighbours = |i: usize| {
        let (u, v) = (i % w, i / w);
        [
            (u > 0).then(|| i - 1),
            (u + 1 < w).then(|| i + 1),
            (v > 0).then(|| i - w),
            (v + 1 < h).then(|| i + w),
        ]
    };
    let mut next_label = 0u32;
    let mut stack: Vec<usize> = Vec::new();
    let mut members: Vec<usize> = Vec::new();
    for i in 0..n {
        if labels[i] != CANDIDATE || crease[i] {
            continue;
        }
        next_label += 1;
        labels[i] = next_label;
        stack.push(i);
        members.clear();
        while let Some(j) = stack.pop() {
            members.push(j);
            for k in neighbours(j).into_iter().flatten() {
                if labels[k] == CANDIDATE && !crease[k] && connects(j, k) {
                    labels[k] = next_label;
                    stack.push(k);
                }
            }
        }
        if members.len() < params.min_seed {
            for &j in &members {
                labels[j] = CANDIDATE;
                crease[j] = true; // left for the growth below
            }
            next_label -= 1;
        }
    }
    let mut queue: VecDeque<usize> = (0..n)
        .filter(|&i| labels[i] != CANDIDATE && labels[i] != 0)
        .collect();
    while let Some(j) = queue.pop_front() {
        for k in neighbours(j).into_iter().flatten() {
            if labels[k] == CANDIDATE && connects(j, k) {
                labels[k] = labels[j];
                queue.push_back(k);
            }
        }
    }
    for l in labels.iter_mut() {
        if *l == CANDIDATE {
            *l = 0;
        }
    }
    merge_segments(frame, params, &plane, normals, &mut labels, next_label);

    // Objects: size, footprint inside the plane's hull, numbered by decreasing size.
    let mut pixels: Vec<Vec<u32>> = vec![Vec::new(); next_label as usize + 1];
    for (i, &l) in labels.iter().enumerate() {
        if l != 0 {
            pixels[l as usize].push(i as u32);
        }
    }
    let (e1, e2) = plane_basis(plane.normal);
    let hull = convex_hull(
        plane_points
            .iter()
            .map(|p| [dot(*p, e1), dot(*p, e2)])
            .collect(),
    );
    let mut kept: Vec<(Vec<u32>, [f32; 3])> = Vec::new();
    for px in pixels.into_iter().skip(1) {
        if px.len() < params.min_object_points {
            continue;
        }
        let mut c = [0.0f64; 3];
        for &i in &px {
            let p = frame.points[i as usize];
            for k in 0..3 {
                c[k] += f64::from(p[k]);
            }
        }
        let m = px.len() as f64;
        let c = [(c[0] / m) as f32, (c[1] / m) as f32, (c[2] / m) as f32];
        if outside_hull(&hull, [dot(c, e1), dot(c, e2)]) > params.hull_margin {
            continue;
        }
        kept.push((px, c));
    }
    kept.sort_by(|a, b| b.0.len().cmp(&a.0.len()).then(a.0[0].cmp(&b.0[0])));
    labels.iter_mut().for_each(|l| *l = 0);
    let objects = kept
        .into_iter()
        .enumerate()
        .map(|(k, (px, centroid))| {
            let index = k as u32 + 1;
            for &i in &px {
                labels[i as usize] = index;
            }
            let obb = oriented_box(frame, &px, centroid, plane.normal);
            Object {
                index,
                pixels: px,
                centroid,
                obb,
            }
        })
        .collect();
    Segmentation {
        plane: Some(plane),
        labels,
        objects,
    }
}

/// Joins segments that meet at a convex or flat edge (step 6 of the module docs): for
/// every pair of 4-neighbours p ∈ A, q ∈ B that connect, the normals `merge_depth` pixels
/// further into A and into B are compared with LCCP's criterion; A and B merge when at least
/// `merge_min_votes` pairs voted and a share `merge_convex_share` of them found the edge
/// convex (within `merge_flat_deg` of flat). The inside and outside of a bowl or cup meet
/// at a convex rim; stacked and touching objects meet at concave edges.
///
/// Segments also merge when they are image neighbours whose footprints on the plane overlap
/// by at least `nest_overlap` of the smaller one while their height ranges overlap too (one
/// is not stacked on the other): the two surfaces of a container, whose rim hides the
/// inner wall's join with the outer one. Distinct objects cannot share a footprint unless one
/// stands on the other.
fn merge_segments(
    frame: &Frame,
    params: &Params,
    plane: &Plane,
    normals: &[[f32; 3]],
    labels: &mut [u32],
    count: u32,
) {
    let (w, h) = (frame.width, frame.height);
    let k = params.merge_depth;
    let flat = 2.0 * (params.merge_flat_deg.to_radians() / 2.0).sin();
    // (A, B) with A < B -> (convex, concave) votes.
    let mut votes: HashMap<(u32, u32), (u32, u32)> = HashMap::new();
    // (A, B) -> image-adjacent pixel pairs, connected or not.
    let mut touching: HashMap<(u32, u32), u32> = HashMap::new();
    for i in 0..labels.len() {
        let a = labels[i];
        if a == 0 {
            continue;
        }
        let (u, v) = (i % w, i / w);
        for (du, dv) in [(1usize, 0usize), (0, 1)] {
            let (qu, qv) = (u + du, v + dv);
            if qu >= w || qv >= h {
                continue;
            }
            let j = qv * w + qu;
            let b = labels[j];
            if b == 0 || b == a {
                continue;
            }
            let (p, q) = (frame.points[i], frame.points[j]);
            let key = (a.min(b), a.max(b));
            *touching.entry(key).or_default() += 1;
            if norm(sub(p, q)) >= params.connect_distance * norm(p) {
                continue;
            }
            // p' = p - k·dir (inside A), q' = q + k·dir (inside B).
            let (Some(pu), Some(pv)) = (u.checked_sub(k * du), v.checked_sub(k * dv)) else {
                continue;
            };
            let (eu, ev) = (qu + k * du, qv + k * dv);
            if eu >= w || ev >= h {
                continue;
            }
            let (pi, qi) = (pv * w + pu, ev * w + eu);
            if labels[pi] != a || labels[qi] != b {
                continue;
            }
            let (np, nq) = (normals[pi], normals[qi]);
            if !(finite(np) && finite(nq)) {
                continue;
            }
            let d = sub(frame.points[qi], frame.points[pi]);
            let len = norm(d);
            if len <= 0.0 {
                continue;
            }
            let entry = votes.entry(key).or_default();
            if dot(sub(nq, np), d) / len > -flat {
                entry.0 += 1;
            } else {
                entry.1 += 1;
            }
        }
    }
    let mut parent: Vec<u32> = (0..=count).collect();
    fn root(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            parent[x as usize] = parent[parent[x as usize] as usize];
            x = parent[x as usize];
        }
        x
    }
    let mut pairs: Vec<((u32, u32), u32)> = touching.into_iter().collect();
    pairs.sort_unstable();
    let shapes = Footprint::of_segments(frame, plane, labels, count);
    for ((a, b), adjacent) in pairs {
        let (convex, concave) = votes.get(&(a, b)).copied().unwrap_or_default();
        let total = convex + concave;
        let convex_edge = total >= params.merge_min_votes
            && convex as f32 >= params.merge_convex_share * total as f32;
        let nested = adjacent >= params.merge_min_votes
            && match (&shapes[a as usize], &shapes[b as usize]) {
                (Some(fa), Some(fb)) => {
                    fa.nested(fb, params.nest_overlap)
                        || (fa.side_by_side(fb)
                            && (fa.inside_wall(fb, params) || fb.inside_wall(fa, params)))
                }
                _ => false,
            };
        if convex_edge || nested {
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            if ra != rb {
                parent[ra.max(rb) as usize] = ra.min(rb);
            }
        }
    }
    for l in labels.iter_mut() {
        if *l != 0 {
            *l = root(&mut parent, *l);
        }
    }
}

/// A segment's footprint on the support plane (convex hull of its points' projections)
/// and its height range (5th to 95th percentile, robust to stray pixels).
struct Footprint {
    points: Vec<[f32; 2]>,
    hull: Vec<[f32; 2]>,
    area: f32,
    low: f32,
    high: f32,
    /// Centre and radius of a circle the footprint lies on, when it is an arc of one: the
    /// wall of an upright cup, bowl or can.
    circle: Option<([f32; 2], f32)>,
}

impl Footprint {
    /// The footprint of each label 1..=count (`None` for labels with under 3 points).
    fn of_segments(
        frame: &Frame,
        plane: &Plane,
        labels: &[u32],
        count: u32,
    ) -> Vec<Option<Footprint>> {
        let (e1, e2) = plane_basis(plane.normal);
        let mut flat: Vec<Vec<[f32; 2]>> = vec![Vec::new(); count as usize + 1];
        let mut heights: Vec<Vec<f32>> = vec![Vec::new(); count as usize + 1];
        // Every other pixel of every other row: a quarter of the points describe the
        // footprint as well.
        for (i, &l) in labels.iter().enumerate() {
            if l != 0 && l <= count && i.is_multiple_of(2) && (i / frame.width).is_multiple_of(2) {
                let p = frame.points[i];
                flat[l as usize].push([dot(p, e1), dot(p, e2)]);
                heights[l as usize].push(plane.height(p));
            }
        }
        flat.into_iter()
            .zip(heights)
            .map(|(pts, mut hs)| {
                if pts.len() < 3 {
                    return None;
                }
                let (len, tail) = (hs.len(), hs.len() / 20);
                let high = *hs.select_nth_unstable_by(len - 1 - tail, f32::total_cmp).1;
                let low = *hs.select_nth_unstable_by(tail, f32::total_cmp).1;
                let hull = convex_hull(pts.clone());
                let area = polygon_area(&hull);
                let circle = fit_circle(&pts);
                Some(Footprint {
                    points: pts,
                    hull,
                    area,
                    low,
                    high,
                    circle,
                })
            })
            .collect()
    }

    /// Whether the height ranges overlap by at least half of the shorter one (neither
    /// stands on the other).
    fn side_by_side(&self, other: &Footprint) -> bool {
        let overlap = self.high.min(other.high) - self.low.max(other.low);
        let shorter = (self.high - self.low).min(other.high - other.low);
        overlap >= 0.5 * shorter
    }

    /// Whether `other` lies within the circle of `self`'s wall (at most `params.max_radius`):
    /// 90 % of its points no farther from the centre than the radius plus 10 % and 5 mm.
    fn inside_wall(&self, other: &Footprint, params: &Params) -> bool {
        let Some((c, r)) = self.circle else {
            return false;
        };
        if r > params.max_radius {
            return false;
        }
        let limit = 1.1 * r + 0.005;
        let inside = other
            .points
            .iter()
            .filter(|p| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt() <= limit)
            .count();
        inside * 10 >= other.points.len() * 9
    }

    /// Whether `self` and `other` overlap on the plane by at least `share` of the smaller
    /// footprint and in height by at least half of the smaller height range.
    fn nested(&self, other: &Footprint, share: f32) -> bool {
        let smaller = self.area.min(other.area);
        if smaller <= 0.0 {
            return false;
        }
        let common = polygon_area(&clip_convex(&self.hull, &other.hull));
        common >= share * smaller && self.side_by_side(other)
    }
}

/// The circle the 2-D `points` lie on (Kåsa's algebraic least-squares fit), if they do:
/// RMS distance to it within 8 % of its radius plus 2 mm.
fn fit_circle(points: &[[f32; 2]]) -> Option<([f32; 2], f32)> {
    if points.len() < 10 {
        return None;
    }
    let n = points.len() as f64;
    let mean = points.iter().fold([0.0f64; 2], |m, p| {
        [m[0] + f64::from(p[0]) / n, m[1] + f64::from(p[1]) / n]
    });
    // Solve for x² + y² + D x + E y + F = 0 about the mean (better conditioned).
    let mut a = Matrix3::<f64>::zeros();
    let mut b = nalgebra::Vector3::<f64>::zeros();
    for p in points {
        let (x, y) = (f64::from(p[0]) - mean[0], f64::from(p[1]) - mean[1]);
        let row = nalgebra::Vector3::new(x, y, 1.0);
        a += row * row.transpose();
        b -= row * (x * x + y * y);
    }
    let sol = a.lu().solve(&b)?;
    let (cx, cy) = (-sol[0] / 2.0, -sol[1] / 2.0);
    let r2 = cx * cx + cy * cy - sol[2];
    if !(r2 > 0.0 && r2.is_finite()) {
        return None;
    }
    let r = r2.sqrt();
    let rms = (points
        .iter()
        .map(|p| {
            let d = ((f64::from(p[0]) - mean[0] - cx).powi(2)
                + (f64::from(p[1]) - mean[1] - cy).powi(2))
            .sqrt()
                - r;
            d * d
        })
        .sum::<f64>()
        / n)
        .sqrt();
    (rms <= 0.08 * r + 0.002).then(|| ([(cx + mean[0]) as f32, (cy + mean[1]) as f32], r as f32))
}

/// Area of a simple polygon (absolute value of the shoelace sum).
fn polygon_area(poly: &[[f32; 2]]) -> f32 {
    let n = poly.len();
    if n < 3 {
        return 0.0;
    }
    let twice: f32 = (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum();
    twice.abs() / 2.0
}

/// The intersection of two counter-clockwise convex polygons (Sutherland–Hodgman).
fn clip_convex(subject: &[[f32; 2]], clip: &[[f32; 2]]) -> Vec<[f32; 2]> {
    let mut out = subject.to_vec();
    let m = clip.len();
    for i in 0..m {
        if out.is_empty() {
            break;
        }
        let (a, b) = (clip[i], clip[(i + 1) % m]);
        let side = |p: [f32; 2]| (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
        let input = std::mem::take(&mut out);
        for (k, &p) in input.iter().enumerate() {
            let q = input[(k + 1) % input.len()];
            let (sp, sq) = (side(p), side(q));
            if sp >= 0.0 {
                out.push(p);
            }
            if (sp >= 0.0) != (sq >= 0.0) {
                let t = sp / (sp - sq);
                out.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
            }
        }
    }
    out
}

/// The box around `pixels` with one axis along `up` and the other two along the principal
/// directions of the footprint.
fn oriented_box(frame: &Frame, pixels: &[u32], centroid: [f32; 3], up: [f32; 3]) -> Obb {
    let (e1, e2) = plane_basis(up);
    let (mut sxx, mut sxy, mut syy) = (0.0f64, 0.0f64, 0.0f64);
    for &i in pixels {
        let d = sub(frame.points[i as usize], centroid);
        let (x, y) = (f64::from(dot(d, e1)), f64::from(dot(d, e2)));
        sxx += x * x;
        sxy += x * y;
        syy += y * y;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let (c, s) = (angle.cos() as f32, angle.sin() as f32);
    let a0 = [
        c * e1[0] + s * e2[0],
        c * e1[1] + s * e2[1],
        c * e1[2] + s * e2[2],
    ];
    let a1 = cross(up, a0);
    let axes = [a0, a1, up];
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for &i in pixels {
        let d = sub(frame.points[i as usize], centroid);
        for k in 0..3 {
            let t = dot(d, axes[k]);
            lo[k] = lo[k].min(t);
            hi[k] = hi[k].max(t);
        }
    }
    let mid = [
        (lo[0] + hi[0]) / 2.0,
        (lo[1] + hi[1]) / 2.0,
        (lo[2] + hi[2]) / 2.0,
    ];
    let center = [
        centroid[0] + mid[0] * a0[0] + mid[1] * a1[0] + mid[2] * up[0],
        centroid[1] + mid[0] * a0[1] + mid[1] * a1[1] + mid[2] * up[1],
        centroid[2] + mid[0] * a0[2] + mid[1] * a1[2] + mid[2] * up[2],
    ];
    Obb {
        center,
        axes,
        size: [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::tabletop::{Block, render};

    fn two_blocks() -> [Block; 2] {
        [
            Block {
                x: (-0.15, -0.03),
                z: (0.75, 0.87),
                bottom: 0.0,
                top: 0.10,
                label: 1,
            },
            Block {
                x: (0.03, 0.13),
                z: (0.70, 0.80),
                bottom: 0.0,
                top: 0.15,
                label: 2,
            },
        ]
    }

    #[test]
    fn finds_the_table_and_two_separate_boxes() {
        let (frame, truth) = render(&two_blocks(), 160, 120, 131.25);
        let seg = segment(&frame, &Params::default()).unwrap();
        let plane = seg.plane.unwrap();
        // Table: y = 0.5 in world; the camera is 0.5 m above it.
        assert!((plane.offset - 0.5).abs() < 0.01, "{plane:?}");
        assert_eq!(
            seg.objects.len(),
            2,
            "{:?}",
            seg.objects
                .iter()
                .map(|o| o.pixels.len())
                .collect::<Vec<_>>()
        );
        for o in &seg.objects {
            let mut votes = [0usize; 3];
            for &i in &o.pixels {
                votes[truth[i as usize].min(2) as usize] += 1;
            }
            assert!(
                votes[0] == 0 && (votes[1] == 0) != (votes[2] == 0),
                "{votes:?}"
            );
        }
    }

    #[test]
    fn rejects_bad_parameters_by_name() {
        let mut p = Params::default();
        p.set("concave_angle_deg=45").unwrap();
        assert_eq!(p.concave_angle_deg, 45.0);
        p.set("normal_radius=6").unwrap();
        assert_eq!(p.normal_radius, 6);
        assert!(
            p.set("normal_radius=2.5")
                .unwrap_err()
                .to_string()
                .contains("whole number")
        );
        assert!(
            p.set("nope=1")
                .unwrap_err()
                .to_string()
                .contains("no such parameter")
        );
        assert!(
            p.set("min_height")
                .unwrap_err()
                .to_string()
                .contains("NAME=VALUE")
        );
        p.plane_distance = f32::NAN;
        let err = segment(&render(&[], 160, 120, 131.25).0, &p).unwrap_err();
        assert_eq!(err.name, "plane_distance");
    }
}

#[cfg(test)]
mod geometry_tests {
    use super::*;

    #[test]
    fn hull_and_clipping_by_hand() {
        // A unit square with an inner point; and one shifted by (0.5, 0.5): overlap 0.25.
        let a = convex_hull(vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.5],
        ]);
        assert_eq!(a.len(), 4);
        assert!((polygon_area(&a) - 1.0).abs() < 1e-6);
        let b = convex_hull(vec![[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]]);
        assert!((polygon_area(&clip_convex(&a, &b)) - 0.25).abs() < 1e-6);
        let far = convex_hull(vec![[3.0, 3.0], [4.0, 3.0], [4.0, 4.0]]);
        assert_eq!(polygon_area(&clip_convex(&a, &far)), 0.0);
        assert!(outside_hull(&a, [0.5, 0.5]) < 0.0);
        assert!((outside_hull(&a, [2.0, 0.5]) - 1.0).abs() < 1e-6);
    }
}

#[cfg(test)]
mod bad_input_tests {
    use super::*;
    use crate::scene::tabletop::{Block, render};

    #[test]
    fn all_nan_frame_has_no_plane_and_no_objects() {
        let frame = Frame::organized(
            64,
            48,
            vec![[f32::NAN; 3]; 64 * 48],
            vec![[0; 3]; 64 * 48],
            None,
            None,
        )
        .unwrap();
        let seg = segment(&frame, &Params::default()).unwrap();
        assert!(seg.plane.is_none() && seg.objects.is_empty());
        assert!(seg.labels.iter().all(|&l| l == 0));
    }

    #[test]
    fn only_a_table_gives_a_plane_and_no_objects() {
        let (frame, _) = render(&[], 160, 120, 131.25);
        let seg = segment(&frame, &Params::default()).unwrap();
        assert!(seg.plane.is_some());
        assert!(seg.objects.is_empty());
    }

    #[test]
    fn scattered_points_have_no_plane() {
        // Every pixel at a pseudo-random depth: no surface at all.
        let mut rng = Rng(7);
        let (w, h) = (160, 120);
        let points = (0..w * h)
            .map(|i| {
                let z = 0.5 + rng.below(1000) as f32 / 1000.0;
                [
                    ((i % w) as f32 - 80.0) * z / 131.0,
                    ((i / w) as f32 - 60.0) * z / 131.0,
                    z,
                ]
            })
            .collect();
        let frame = Frame::organized(w, h, points, vec![[0; 3]; w * h], Some(131.0), None).unwrap();
        let seg = segment(&frame, &Params::default()).unwrap();
        assert!(seg.plane.is_none(), "{:?}", seg.plane);
        assert!(seg.objects.is_empty());
    }

    #[test]
    fn a_single_huge_object_ends_without_panic() {
        // A box filling most of the view: its top face is the largest plane.
        let huge = [Block {
            x: (-1.0, 1.0),
            z: (0.3, 3.0),
            bottom: 0.0,
            top: 0.3,
            label: 1,
        }];
        let (frame, _) = render(&huge, 160, 120, 131.25);
        let seg = segment(&frame, &Params::default()).unwrap();
        assert!(seg.plane.is_some());
        assert!(seg.objects.len() <= 1);
    }

    #[test]
    fn stacked_boxes_split_at_their_concave_edge() {
        // A small box on a large one (its own label), and a third box touching the large one.
        let blocks = [
            Block {
                x: (-0.12, 0.06),
                z: (0.72, 0.86),
                bottom: 0.0,
                top: 0.08,
                label: 1,
            },
            Block {
                x: (-0.08, 0.0),
                z: (0.76, 0.82),
                bottom: 0.08,
                top: 0.16,
                label: 2,
            },
            Block {
                x: (0.06, 0.14),
                z: (0.74, 0.84),
                bottom: 0.0,
                top: 0.12,
                label: 3,
            },
        ];
        let (frame, truth) = render(&blocks, 320, 240, 262.5);
        let seg = segment(&frame, &Params::default()).unwrap();
        assert_eq!(seg.objects.len(), 3);
        for o in &seg.objects {
            let mut votes = [0usize; 4];
            for &i in &o.pixels {
                votes[truth[i as usize] as usize] += 1;
            }
            let best = *votes.iter().max().unwrap();
            assert!(best as f64 >= 0.9 * o.pixels.len() as f64, "{votes:?}");
        }
    }
}
