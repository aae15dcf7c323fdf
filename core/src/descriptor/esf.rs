//! ESF, the Ensemble of Shape Functions (Wohlkinger & Vincze 2011; paper §3.1), with PCL
//! 1.13's exact semantics (spec `descriptors.md` §2): ten 64-bin histograms of 20 000 random
//! triangles, classified by tracing their sides through a dilated 64³ occupancy grid.
//!
//! * Points are centred on the f32 centroid and scaled so the farthest lies on a sphere of
//!   radius 32 voxels (§2.1); every point marks its voxel and the 26 around it (§2.1).
//! * Triangles are drawn with glibc's `rand()` seeded explicitly (PCL seeds it with the Unix
//!   time), indices i1, i2, i3 = rand() % N in that order; a draw is rejected (and redrawn)
//!   if two indices coincide, if Heron's area² ≤ 0.001 voxel⁴, or if an angle is NaN (§2.2).
//! * Each side is traced with PCL's 3-D Bresenham walk (start voxel plus L − 1 more, the end
//!   voxel excluded) and classed IN / OUT / MIXED from its occupied-voxel count; the triangle
//!   is classed from the sums over its sides (§2.3).
//! * Blocks A3-in/out/mix, D3-in/out/mix, D2-in/out/mix, D2-ratio with weights 0.5, 0.5, 0.5,
//!   0.5, 0.5, 1, 0.5, 2, 2, 1, then divided by their sum (§2.4).
//!
//! Working memory is a caller-provided bit-packed grid of [`SCRATCH_LEN`] words (32 KiB).
//! PCL keeps all 60 000 side lengths to scale the D2/D3 histograms by their maxima; this
//! implementation instead replays the same random sequence twice (maxima first, histograms
//! second), which needs no per-sample memory. Clouds on which PCL would loop forever or keep
//! only rounding artefacts (fewer than 3 distinct points, all collinear) are refused up front,
//! and any cloud that still yields too few valid triangles fails after [`MAX_DRAWS`] draws.

use crate::glibc_rand::GlibcRand;
use crate::{Cloud, Error, Point};

/// Length of the descriptor: 10 blocks × 64 bins.
pub const LEN: usize = 640;
/// Bins per block.
const BINS: usize = 64;
/// Triangles per descriptor (PCL's `sample_size`).
pub const SAMPLES: usize = 20_000;
/// Side of the occupancy grid in voxels (PCL's `GRIDSIZE`).
const GRID: i32 = 64;
/// Half the grid side: the radius of the scaled cloud in voxels (PCL's `GRIDSIZE_H`).
const GRID_HALF: i32 = 32;
/// u32 words of scratch [`describe`] needs: one bit per voxel of the 64³ grid (32 KiB).
pub const SCRATCH_LEN: usize = (GRID * GRID * GRID / 32) as usize;
/// Draws (accepted or rejected) after which [`describe`] gives up with
/// [`Error::DegenerateCloud`]: 50 per sample, far more than any cloud with area needs (a
/// cloud of 3 points accepts 2 draws in 9).
pub const MAX_DRAWS: usize = 50 * SAMPLES;

/// Scratch words [`describe`] needs (same as [`SCRATCH_LEN`]).
pub const fn scratch_len() -> usize {
    SCRATCH_LEN
}

/// The seed PCL 1.13 used for `shared/reference` (its clock frozen at 2024-01-01 00:00:00 UTC).
pub const REFERENCE_SEED: u32 = 1_704_067_200;

/// ESF of `cloud` into `out`, drawing triangles from glibc's `rand()` seeded with `seed`.
///
/// Errors: [`Error::BufferTooSmall`] if `scratch` has fewer than [`SCRATCH_LEN`] words;
/// [`Error::TooFewPoints`] below 3 points; [`Error::DegenerateCloud`] if all points coincide,
/// lie on one line (which covers fewer than 3 distinct points), or no 20 000 valid triangles
/// are found within [`MAX_DRAWS`] draws; [`Error::NonFiniteValue`] if the coordinates overflow
/// f32.
pub fn describe(
    cloud: &Cloud<'_>,
    seed: u32,
    scratch: &mut [u32],
    out: &mut [f32; LEN],
) -> Result<(), Error> {
    let got = scratch.len();
    let grid = scratch
        .get_mut(..SCRATCH_LEN)
        .ok_or(Error::BufferTooSmall {
            needed: SCRATCH_LEN,
            got,
        })?;
    let points = cloud.points();
    if points.len() < 3 {
        return Err(Error::TooFewPoints {
            needed: 3,
            got: points.len(),
        });
    }
    let unit = UnitSphere::of(cloud)?;
    if unit.collinear(points) {
        return Err(Error::DegenerateCloud);
    }

    // Pass 1: the maxima of the side lengths (D2) and of √area (D3) over the samples.
    let mut max_d2 = 0.0f32;
    let mut max_d3 = 0.0f32;
    let mut sampler = Sampler::new(points, &unit, seed);
    for _ in 0..SAMPLES {
        let t = sampler.next_triangle()?;
        for d in t.sides {
            if d > max_d2 {
                max_d2 = d;
            }
        }
        if t.d3 > max_d3 {
            max_d3 = t.d3;
        }
    }

    // Pass 2: replay the same triangles against the occupancy grid.
    grid.fill(0);
    for p in points {
        dilate(grid, unit.voxel(p));
    }
    let mut h = Histograms::default();
    let mut sampler = Sampler::new(points, &unit, seed);
    for _ in 0..SAMPLES {
        let t = sampler.next_triangle()?;
        h.add(grid, &t, max_d2, max_d3);
    }
    h.write(out);
    Ok(())
}

/// The centring and scaling into the 32-voxel sphere (PCL `scale_points_unit_sphere`).
struct UnitSphere {
    centroid: [f32; 3],
    scale: f32,
}

impl UnitSphere {
    fn of(cloud: &Cloud<'_>) -> Result<Self, Error> {
        let centroid = cloud.centroid();
        let mut max_distance = 0.0f32;
        for p in cloud.points() {
            let d = sub3(p.position(), centroid);
            let r = libm::sqrtf(norm2_3(d));
            if r > max_distance {
                max_distance = r;
            }
        }
        if !max_distance.is_finite() || centroid.iter().any(|c| !c.is_finite()) {
            return Err(Error::NonFiniteValue("ESF point radius"));
        }
        if max_distance == 0.0 {
            return Err(Error::DegenerateCloud);
        }
        let scale = 1.0 / max_distance * GRID_HALF as f32;
        Ok(UnitSphere { centroid, scale })
    }

    /// A point in voxel units (PCL multiplies by the scale; the other terms of its affine
    /// transform are zeros that cannot change the product).
    fn scaled(&self, p: &Point) -> [f32; 3] {
        sub3(p.position(), self.centroid).map(|v| v * self.scale)
    }

    fn voxel(&self, p: &Point) -> [i32; 3] {
        voxel_of(self.scaled(p))
    }

    /// True when every point lies within [`COLLINEAR_VOXELS`] of the line through the point
    /// farthest from the centroid and the point farthest from that one. Every triangle of
    /// such a cloud has a true area² below PCL's 0.001 voxel⁴, so the only triangles PCL
    /// would ever accept are artefacts of f32 rounding in Heron's formula.
    fn collinear(&self, points: &[Point]) -> bool {
        let farthest_from = |origin: [f32; 3]| {
            let mut best = (origin, 0.0f32);
            for p in points {
                let q = self.scaled(p);
                let d = norm2_3(sub3(q, origin));
                if d > best.1 {
                    best = (q, d);
                }
            }
            best
        };
        let (a, _) = farthest_from([0.0; 3]);
        let (b, ab2) = farthest_from(a);
        if ab2 == 0.0 {
            return true;
        }
        let ab = libm::sqrtf(ab2);
        let u = sub3(b, a).map(|v| v / ab);
        let limit = COLLINEAR_VOXELS * COLLINEAR_VOXELS;
        points.iter().all(|p| {
            let w = sub3(self.scaled(p), a);
            let c = [
                w[1] * u[2] - w[2] * u[1],
                w[2] * u[0] - w[0] * u[2],
                w[0] * u[1] - w[1] * u[0],
            ];
            norm2_3(c) <= limit
        })
    }
}

/// Distance from a line, in voxels (1/32 of the cloud's radius), within which a cloud counts
/// as collinear: 1e-4 voxel, 3·10⁻⁶ of the radius, well above f32 rounding of the scaled
/// coordinates (~4·10⁻⁶ voxel) and far below any real object's thickness.
const COLLINEAR_VOXELS: f32 = 1e-4;

/// PCL's voxel index of a scaled point: ⌊v⌋ + 32 below zero, ⌈v⌉ + 31 otherwise.
fn voxel_of(q: [f32; 3]) -> [i32; 3] {
    q.map(|v| {
        if v < 0.0 {
            (libm::floorf(v) + GRID_HALF as f32) as i32
        } else {
            (libm::ceilf(v) + (GRID_HALF - 1) as f32) as i32
        }
    })
}

fn sub3(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// |v|² of a 3-vector as Eigen reduces three terms: x² + (y² + z²).
fn norm2_3(v: [f32; 3]) -> f32 {
    v[0] * v[0] + (v[1] * v[1] + v[2] * v[2])
}

/// a·b of two `Vector4f`s whose 4th component is 0, as Eigen's SSE reduction adds the four
/// lanes: (a₀b₀ + a₂b₂) + (a₁b₁ + 0).
fn dot4(a: [f32; 3], b: [f32; 3]) -> f32 {
    (a[0] * b[0] + a[2] * b[2]) + (a[1] * b[1] + 0.0)
}

/// Eigen's `Vector4f::normalize()` (w = 0): divide by the norm if it is positive.
fn normalize4(v: [f32; 3]) -> [f32; 3] {
    let z = dot4(v, v);
    if z > 0.0 {
        let n = libm::sqrtf(z);
        v.map(|c| c / n)
    } else {
        v
    }
}

/// PCL's `pcl_round(float)`: ⌈x − ½⌉ below zero, ⌊x + ½⌋ otherwise.
fn pcl_round(x: f32) -> f32 {
    if x < 0.0 {
        libm::ceilf(x - 0.5)
    } else {
        libm::floorf(x + 0.5)
    }
}

/// `static_cast<int>(pcl_round(x))` as a bin index, `None` outside 0..64 (or for NaN).
fn bin_of(x: f32) -> Option<usize> {
    let r = pcl_round(x);
    if r >= 0.0 && r < BINS as f32 {
        Some(r as usize)
    } else {
        None
    }
}

/// Marks the voxel `v` and its 26 neighbours (clipped to the grid) in the bit grid.
/// Bit index = (x·64 + y)·64 + z, so each (x, y) row of 64 z-voxels is two words.
fn dilate(grid: &mut [u32], v: [i32; 3]) {
    let z_lo = (v[2] - 1).max(0);
    let z_hi = (v[2] + 1).min(GRID - 1);
    if z_lo > z_hi {
        return;
    }
    let run: u64 = ((1u64 << (z_hi - z_lo + 1)) - 1) << z_lo;
    for x in (v[0] - 1).max(0)..=(v[0] + 1).min(GRID - 1) {
        for y in (v[1] - 1).max(0)..=(v[1] + 1).min(GRID - 1) {
            let row = ((x * GRID + y) * 2) as usize;
            if let Some(words) = grid.get_mut(row..row + 2) {
                words[0] |= run as u32;
                words[1] |= (run >> 32) as u32;
            }
        }
    }
}

/// Whether voxel (x, y, z) is occupied; voxels outside the grid are empty.
fn occupied(grid: &[u32], x: i32, y: i32, z: i32) -> bool {
    if !(0..GRID).contains(&x) || !(0..GRID).contains(&y) || !(0..GRID).contains(&z) {
        return false;
    }
    let bit = ((x * GRID + y) * GRID + z) as usize;
    grid.get(bit >> 5)
        .is_some_and(|w| (w >> (bit & 31)) & 1 == 1)
}

/// One accepted triangle: what both passes need.
struct Triangle {
    /// Scaled vertices p1, p2, p3.
    p: [[f32; 3]; 3],
    /// |cos| of the angles at p1, p3, p2 (PCL's th1, th2, th3 before `acos`).
    abs_cos: [f32; 3],
    /// Side lengths p1–p2, p1–p3, p2–p3 as PCL's `euclideanDistance` computes them.
    sides: [f32; 3],
    /// √area = (Heron's area²)^¼.
    d3: f32,
}

/// The random triangle stream of PCL's sampling loop.
struct Sampler<'a> {
    points: &'a [Point],
    unit: &'a UnitSphere,
    rng: GlibcRand,
    draws: usize,
}

impl<'a> Sampler<'a> {
    fn new(points: &'a [Point], unit: &'a UnitSphere, seed: u32) -> Self {
        Sampler {
            points,
            unit,
            rng: GlibcRand::new(seed),
            draws: 0,
        }
    }

    /// The next accepted triangle, or [`Error::DegenerateCloud`] once [`MAX_DRAWS`] draws
    /// have been spent.
    fn next_triangle(&mut self) -> Result<Triangle, Error> {
        let n = self.points.len();
        loop {
            if self.draws >= MAX_DRAWS {
                return Err(Error::DegenerateCloud);
            }
            self.draws += 1;
            let i1 = self.rng.below(n).unwrap_or(0);
            let i2 = self.rng.below(n).unwrap_or(0);
            let i3 = self.rng.below(n).unwrap_or(0);
            if i1 == i2 || i1 == i3 || i2 == i3 {
                continue;
            }
            let (Some(a), Some(b), Some(c)) = (
                self.points.get(i1),
                self.points.get(i2),
                self.points.get(i3),
            ) else {
                continue;
            };
            if let Some(t) = self.triangle([
                self.unit.scaled(a),
                self.unit.scaled(b),
                self.unit.scaled(c),
            ]) {
                return Ok(t);
            }
        }
    }

    /// PCL's geometric rejection tests on scaled vertices; `None` if rejected.
    fn triangle(&self, p: [[f32; 3]; 3]) -> Option<Triangle> {
        let [p1, p2, p3] = p;
        let v21 = sub3(p2, p1);
        let v31 = sub3(p3, p1);
        let v23 = sub3(p2, p3);
        let a = libm::sqrtf(dot4(v21, v21));
        let b = libm::sqrtf(dot4(v31, v31));
        let c = libm::sqrtf(dot4(v23, v23));
        let s = (a + b + c) * 0.5;
        let heron = s * (s - a) * (s - b) * (s - c);
        if heron <= 0.001 {
            return None;
        }
        let (v21, v31, v23) = (normalize4(v21), normalize4(v31), normalize4(v23));
        let abs_cos = [
            dot4(v21, v31).abs(),
            dot4(v23, v31).abs(),
            dot4(v23, v21).abs(),
        ];
        // acos is NaN exactly when |cos| > 1 (or NaN); PCL rejects the NaN bin index.
        if !abs_cos.iter().all(|&x| x <= 1.0) {
            return None;
        }
        let side = |x: [f32; 3], y: [f32; 3]| libm::sqrtf(norm2_3(sub3(x, y)));
        Some(Triangle {
            p,
            abs_cos,
            sides: [side(p1, p2), side(p1, p3), side(p2, p3)],
            d3: libm::sqrtf(libm::sqrtf(heron)),
        })
    }
}

/// Class of a traced line or a triangle.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Class {
    In,
    Out,
    Mixed,
}

/// PCL's `lci`: walks the 3-D Bresenham line from voxel `s` towards `t` (start voxel and
/// L − 1 more, where L is the largest |Δ|; the end voxel itself is not visited) and returns
/// (class, occupied voxels, visited voxels).
fn trace(grid: &[u32], s: [i32; 3], t: [i32; 3]) -> (Class, u32, u32) {
    let d = [t[0] - s[0], t[1] - s[1], t[2] - s[2]];
    let inc = d.map(|v| if v < 0 { -1 } else { 1 });
    let len = d.map(i32::abs);
    // The major axis and the two minor ones, in PCL's order of tests and updates.
    let (major, minor) = if len[0] >= len[1] && len[0] >= len[2] {
        (0, [1, 2])
    } else if len[1] >= len[0] && len[1] >= len[2] {
        (1, [0, 2])
    } else {
        (2, [1, 0])
    };
    let steps = len[major];
    let twice = len.map(|v| 2 * v);
    let mut err = [twice[minor[0]] - steps, twice[minor[1]] - steps];
    let mut v = s;
    let mut visited = 0u32;
    let mut inside = 0u32;
    for _ in 1..steps {
        visited += 1;
        inside += u32::from(occupied(grid, v[0], v[1], v[2]));
        for (e, &axis) in err.iter_mut().zip(minor.iter()) {
            if *e > 0 {
                v[axis] += inc[axis];
                *e -= twice[major];
            }
            *e += twice[axis];
        }
        v[major] += inc[major];
    }
    visited += 1;
    inside += u32::from(occupied(grid, v[0], v[1], v[2]));
    let class = if inside + 1 >= visited {
        Class::In
    } else if inside <= 7 {
        Class::Out
    } else {
        Class::Mixed
    };
    (class, inside, visited)
}

/// The ten 64-bin histograms of PCL's `computeESF`.
struct Histograms {
    a3: [[f32; BINS]; 3],
    d3: [[f32; BINS]; 3],
    d2: [[f32; BINS]; 3],
    ratio: [f32; BINS],
}

impl Default for Histograms {
    fn default() -> Self {
        Histograms {
            a3: [[0.0; BINS]; 3],
            d3: [[0.0; BINS]; 3],
            d2: [[0.0; BINS]; 3],
            ratio: [0.0; BINS],
        }
    }
}

/// Index of a class in the in/out/mixed histogram triples.
fn slot(c: Class) -> usize {
    match c {
        Class::In => 0,
        Class::Out => 1,
        Class::Mixed => 2,
    }
}

fn bump(h: &mut [f32; BINS], bin: Option<usize>, by: f32) {
    if let Some(cell) = bin.and_then(|b| h.get_mut(b)) {
        *cell += by;
    }
}

impl Histograms {
    fn add(&mut self, grid: &[u32], t: &Triangle, max_d2: f32, max_d3: f32) {
        let half_pi = core::f32::consts::PI / 2.0;
        let top = (BINS - 1) as f32;
        let th = t.abs_cos.map(|x| bin_of(libm::acosf(x) / half_pi * top));
        let vox = t.p.map(voxel_of);
        // Sides 1→2, 1→3, 2→3, as PCL traces them.
        let lines = [(0, 1), (0, 2), (1, 2)].map(|(i, j)| trace(grid, vox[i], vox[j]));
        let mut in_sum = 0u32;
        let mut count_sum = 0u32;
        for (&(class, inside, visited), &d) in lines.iter().zip(t.sides.iter()) {
            if class == Class::Mixed {
                bump(
                    &mut self.ratio,
                    bin_of(inside as f32 / visited as f32 * top),
                    1.0,
                );
            }
            bump(&mut self.d2[slot(class)], bin_of(d / max_d2 * top), 1.0);
            in_sum += inside;
            count_sum += visited;
        }
        let class = if in_sum <= 21 {
            Class::Out
        } else if count_sum - in_sum < 4 {
            Class::In
        } else {
            Class::Mixed
        };
        // Each angle is weighted by the voxel length of its opposite side: th1 (at p1) by
        // line 2→3, th2 (at p3) by line 1→2, th3 (at p2) by line 1→3.
        let a3 = &mut self.a3[slot(class)];
        bump(a3, th[0], lines[2].2 as f32 / 32.0);
        bump(a3, th[1], lines[0].2 as f32 / 32.0);
        bump(a3, th[2], lines[1].2 as f32 / 32.0);
        bump(&mut self.d3[slot(class)], bin_of(t.d3 / max_d3 * top), 1.0);
    }

    /// Weights, concatenation and normalisation to sum 1 (PCL's order of summation).
    fn write(&self, out: &mut [f32; LEN]) {
        let blocks: [(&[f32; BINS], f32); 10] = [
            (&self.a3[0], 0.5),
            (&self.a3[1], 0.5),
            (&self.a3[2], 0.5),
            (&self.d3[0], 0.5),
            (&self.d3[1], 0.5),
            (&self.d3[2], 1.0),
            (&self.d2[0], 0.5),
            (&self.d2[1], 2.0),
            (&self.d2[2], 2.0),
            (&self.ratio, 1.0),
        ];
        for (chunk, (h, w)) in out.chunks_exact_mut(BINS).zip(blocks) {
            for (o, v) in chunk.iter_mut().zip(h.iter()) {
                *o = v * w;
            }
        }
        let mut total = 0.0f32;
        for v in out.iter() {
            total += *v;
        }
        for v in out.iter_mut() {
            *v /= total;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn voxel_indexing_matches_pcl() {
        assert_eq!(voxel_of([0.0, 0.5, 1.0]), [31, 32, 32]);
        assert_eq!(voxel_of([-0.5, -1.0, -32.0]), [31, 31, 0]);
        assert_eq!(voxel_of([32.0, 1.5, -1.5]), [63, 33, 30]);
    }

    #[test]
    fn rounding_is_pcls() {
        assert_eq!(pcl_round(2.5), 3.0);
        assert_eq!(pcl_round(-2.5), -3.0);
        assert_eq!(pcl_round(0.49999997), 1.0); // floor(x + 0.5f) rounds up in f32
        assert_eq!(bin_of(63.4), Some(63));
        assert_eq!(bin_of(63.5), None);
        assert_eq!(bin_of(f32::NAN), None);
    }

    #[test]
    fn dilation_marks_the_clipped_block() {
        let mut grid = [0u32; SCRATCH_LEN];
        dilate(&mut grid, [0, 31, 63]);
        let count: u32 = grid.iter().map(|w| w.count_ones()).sum();
        assert_eq!(count, 2 * 3 * 2);
        assert!(occupied(&grid, 0, 30, 62) && occupied(&grid, 1, 32, 63));
        assert!(!occupied(&grid, 2, 31, 63) && !occupied(&grid, 0, 31, 61));
        assert!(!occupied(&grid, -1, 31, 63) && !occupied(&grid, 0, 31, 64));
        // A run straddling the two words of a row.
        dilate(&mut grid, [10, 10, 31]);
        assert!(occupied(&grid, 10, 10, 30) && occupied(&grid, 10, 10, 32));
    }

    #[test]
    fn traces_like_pcl() {
        let mut grid = [0u32; SCRATCH_LEN];
        // Empty grid: a line of major length 10 visits 10 voxels, none occupied → OUT.
        assert!(trace(&grid, [0, 0, 0], [10, 3, -2]) == (Class::Out, 0, 10));
        // Zero-length line visits its one voxel.
        dilate(&mut grid, [5, 5, 5]);
        assert!(trace(&grid, [5, 5, 5], [5, 5, 5]) == (Class::In, 1, 1));
        // Along x through the dilated block (x = 4..6): voxels 0..9 visited, 3 occupied.
        assert!(trace(&grid, [0, 5, 5], [10, 5, 5]) == (Class::Out, 3, 10));
        for x in 0..20 {
            dilate(&mut grid, [x, 5, 5]);
        }
        assert!(trace(&grid, [0, 5, 5], [20, 5, 5]) == (Class::In, 20, 20));
        assert!(trace(&grid, [0, 5, 5], [40, 5, 5]) == (Class::Mixed, 21, 40));
    }

    fn cube_cloud() -> [Point; 216] {
        core::array::from_fn(|i| {
            let (a, b, c) = (i % 6, (i / 6) % 6, i / 36);
            Point::xyz(0.02 * a as f32, 0.02 * b as f32, 0.5 + 0.02 * c as f32)
        })
    }

    #[test]
    fn sums_to_one_and_is_seed_deterministic() {
        let pts = cube_cloud();
        let cloud = Cloud::new(&pts).unwrap();
        let mut scratch = [0u32; SCRATCH_LEN];
        let (mut a, mut b, mut c) = ([0.0f32; LEN], [0.0f32; LEN], [0.0f32; LEN]);
        describe(&cloud, 7, &mut scratch, &mut a).unwrap();
        describe(&cloud, 7, &mut scratch, &mut b).unwrap();
        describe(&cloud, 8, &mut scratch, &mut c).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        let sum: f32 = a.iter().sum();
        assert!((sum - 1.0).abs() < 1e-5);
        assert!(a.iter().all(|v| *v >= 0.0));
    }

    #[test]
    fn bad_inputs_are_errors() {
        let pts = cube_cloud();
        let cloud = Cloud::new(&pts).unwrap();
        let mut out = [0.0f32; LEN];
        let mut small = [0u32; 10];
        assert_eq!(
            describe(&cloud, 1, &mut small, &mut out),
            Err(Error::BufferTooSmall {
                needed: SCRATCH_LEN,
                got: 10
            })
        );
        let mut scratch = [0u32; SCRATCH_LEN];
        let two = [Point::xyz(0.0, 0.0, 0.0), Point::xyz(1.0, 0.0, 0.0)];
        assert_eq!(
            describe(&Cloud::new(&two).unwrap(), 1, &mut scratch, &mut out),
            Err(Error::TooFewPoints { needed: 3, got: 2 })
        );
        let same = [Point::xyz(0.1, 0.2, 0.3); 5];
        assert_eq!(
            describe(&Cloud::new(&same).unwrap(), 1, &mut scratch, &mut out),
            Err(Error::DegenerateCloud)
        );
        let line: [Point; 50] = core::array::from_fn(|i| Point::xyz(0.01 * i as f32, 0.0, 1.0));
        assert_eq!(
            describe(&Cloud::new(&line).unwrap(), 1, &mut scratch, &mut out),
            Err(Error::DegenerateCloud)
        );
    }

    #[test]
    fn three_points_are_enough() {
        let tri = [
            Point::xyz(0.0, 0.0, 1.0),
            Point::xyz(0.1, 0.0, 1.0),
            Point::xyz(0.0, 0.1, 1.0),
        ];
        let mut scratch = [0u32; SCRATCH_LEN];
        let mut out = [0.0f32; LEN];
        describe(&Cloud::new(&tri).unwrap(), 3, &mut scratch, &mut out).unwrap();
        assert!((out.iter().sum::<f32>() - 1.0).abs() < 1e-5);
    }
}
