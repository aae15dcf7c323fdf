//! ESF, the Ensemble of Shape Functions (Wohlkinger & Vincze 2011; paper §3.1), with PCL
//! 1.13's exact semantics (`../shared/spec/descriptors.md` §2): ten 64-bin histograms of 20 000 random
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
//! * The A3 bin round(acos(|cos|)/(π/2)·63) is looked up among the formula's 63 exact f32
//!   thresholds instead of evaluating `acos` (`angle`, §2.2).
//! * Blocks A3-in/out/mix, D3-in/out/mix, D2-in/out/mix, D2-ratio with weights 0.5, 0.5, 0.5,
//!   0.5, 0.5, 1, 0.5, 2, 2, 1, then divided by their sum (§2.4).
//!
//! Working memory is caller-provided, in one of two sizes (a memory/speed trade-off, same
//! output bit for bit):
//! * [`SCRATCH_LEN`] words (32 KiB), the bit-packed grid alone. PCL keeps all 60 000 side
//!   lengths to scale the D2/D3 histograms by their maxima; this size instead replays the same
//!   random sequence twice (maxima first, histograms second) and needs no per-sample memory.
//! * [`FAST_SCRATCH_LEN`] words (≈ 643 KiB), the grid plus a record per triangle (its side
//!   lengths, √area, angle bins and its sides' voxel counts, [`RECORD`] words) and 64 KiB for
//!   a byte per voxel of the cloud's box: one pass draws the triangles and queues their sides
//!   by length, walked four at a time in the lanes of an `i32x4` (`walk::LaneWalks`), and a
//!   second loop over the records bins everything once the counts and the maxima are in. The
//!   walks read the byte box (`walk::ByteBox`) where the box of the cloud's voxels holds at
//!   most 64 Ki voxels (thin and small objects), the bit grid otherwise; without the last
//!   64 KiB they always read the bit grid.
//!
//! Clouds on which PCL would loop forever or keep only rounding artefacts (fewer than 3
//! distinct points, all collinear) are refused up front, and any cloud that still yields too
//! few valid triangles fails after [`MAX_DRAWS`] draws.

mod angle;
pub mod glibc_rand;
mod walk;

use crate::representation::Representation;
use crate::{Cloud, Error, Point};
use glibc_rand::{GlibcRand, Modulus};
use walk::{BOX_BYTES, ByteBox, Class, Grid, LaneWalks, Occupancy, Traced, dilate, trace_sides};
use wide::bytemuck::{cast, cast_slice_mut};
use wide::{f32x4, i32x4};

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
/// u32 words of scratch [`describe`] needs at least: one bit per voxel of the 64³ grid
/// (32 KiB).
pub const SCRATCH_LEN: usize = (GRID * GRID * GRID / 32) as usize;
/// u32 words per triangle record of the single-pass path: side lengths 1–2, 1–3, 2–3 and √area
/// (f32 bits), then the A3 bins of its angles and its sides' voxel counts, packed.
pub const RECORD: usize = 7;
/// u32 words of scratch with which [`describe`] takes the single-pass path at its fastest: the
/// grid, [`SAMPLES`] records and the byte box (164 576 words, ≈ 643 KiB). From the grid and
/// the records on (148 192 words) it takes the single pass with the walks on the bit grid.
pub const FAST_SCRATCH_LEN: usize = SCRATCH_LEN + RECORD * SAMPLES + BOX_WORDS;
/// u32 words of the byte-per-voxel copy of the cloud's box (`walk::ByteBox`, 64 KiB) after
/// the records.
const BOX_WORDS: usize = BOX_BYTES / 4;
/// Draws (accepted or rejected) after which [`describe`] gives up with
/// [`Error::DegenerateCloud`]: 50 per sample, far more than any cloud with area needs (a
/// cloud of 3 points accepts 2 draws in 9).
pub const MAX_DRAWS: usize = 50 * SAMPLES;

/// Scratch words [`describe`] needs for a view of any number of points: [`SCRATCH_LEN`],
/// the minimum. Where memory is not tight, give it [`FAST_SCRATCH_LEN`] (same output in
/// about 25–30 % less time on x86-64, BENCHMARKS.md).
pub const fn scratch_len(_n_points: usize) -> usize {
    SCRATCH_LEN
}

/// The seed PCL 1.13 used for `shared/reference` (its clock frozen at 2024-01-01 00:00:00 UTC).
pub const REFERENCE_SEED: u32 = 1_704_067_200;

/// ESF parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EsfParams {
    /// Seed of the glibc-compatible `rand()` that draws the point triples; every view is
    /// described with the same seed, so equal clouds give equal vectors.
    pub seed: u32,
}

impl Default for EsfParams {
    /// [`REFERENCE_SEED`], the seed of the reference outputs.
    fn default() -> Self {
        EsfParams {
            seed: REFERENCE_SEED,
        }
    }
}

/// ESF as a representation (paper §3.1): 640 values, PCL's normalisation, working in the
/// caller's scratch.
#[derive(Debug)]
pub struct Esf<'s> {
    params: EsfParams,
    scratch: &'s mut [u32],
}

impl<'s> Esf<'s> {
    /// ESF working in `scratch`: at least [`SCRATCH_LEN`] words (the 64³ occupancy grid,
    /// 32 KiB), [`FAST_SCRATCH_LEN`] for the single-pass path.
    pub fn new(params: EsfParams, scratch: &'s mut [u32]) -> Result<Self, Error> {
        if scratch.len() < SCRATCH_LEN {
            return Err(Error::BufferTooSmall {
                needed: SCRATCH_LEN,
                got: scratch.len(),
            });
        }
        Ok(Esf { params, scratch })
    }

    /// The parameters.
    pub fn params(&self) -> &EsfParams {
        &self.params
    }
}

impl Representation<[Point]> for Esf<'_> {
    type Error = Error;
    fn name(&self) -> &str {
        "esf"
    }
    fn dim(&self) -> usize {
        LEN
    }
    fn describe(&mut self, view: &[Point], out: &mut [f32]) -> Result<(), Error> {
        let out = super::fixed_out::<LEN>(out)?;
        describe(&Cloud::new(view)?, self.params.seed, self.scratch, out)
    }
}

/// ESF of `cloud` into `out`, drawing triangles from glibc's `rand()` seeded with `seed`.
///
/// With at least [`FAST_SCRATCH_LEN`] words of `scratch` the triangles are drawn once and
/// their D2/D3 data kept in the scratch; with [`SCRATCH_LEN`] up to that they are drawn twice
/// (see the module docs). Both give the same output.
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
    let (grid, rest) = scratch
        .split_at_mut_checked(SCRATCH_LEN)
        .ok_or(Error::BufferTooSmall {
            needed: SCRATCH_LEN,
            got,
        })?;
    let grid: &mut Grid = grid.try_into().map_err(|_| Error::BufferTooSmall {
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
    grid.fill(0);
    let (mut lo, mut hi) = ([GRID; 3], [-1; 3]);
    for p in points {
        let v = unit.voxel(p);
        dilate(grid, v);
        for k in 0..3 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    // The box of the points' voxels, cut to the grid: every in-grid vertex voxel is in it.
    let (lo, hi) = (lo.map(|c| c.max(0)), hi.map(|c| c.min(GRID - 1)));
    // One histogram set for either path: a second would cost the firmware's tight stack
    // another 2.5 KiB.
    let mut h = Histograms::default();
    let (records, byte_box) = rest.split_at_mut(rest.len().min(RECORD * SAMPLES));
    if records.len() == RECORD * SAMPLES {
        // Only where the lanes are vectors: elsewhere the lane walks are never taken.
        let byte_box = byte_box
            .get_mut(..BOX_WORDS)
            .filter(|_| crate::VECTOR)
            .and_then(|words| cast_slice_mut::<u32, u8>(words).try_into().ok())
            .and_then(|bytes| ByteBox::of(grid, lo, hi, bytes));
        match byte_box {
            Some(b) => single_pass(points, &unit, seed, grid, &b, records, &mut h)?,
            None => single_pass(points, &unit, seed, grid, &*grid, records, &mut h)?,
        }
    } else {
        // Pass 1: the maxima; pass 2: replay the same triangles against the grid.
        let mut max = Maxima::default();
        each_triangle(points, &unit, seed, |t| max.add(t))?;
        each_triangle(points, &unit, seed, |t| {
            let mut r = Record::of(t);
            r.lines = trace_sides(grid, t.voxels());
            h.add(&r, &max);
        })?;
    }
    h.write(out);
    Ok(())
}

/// The single-pass path: draws and records every triangle, its sides queued by length for
/// the lane walks, which read `lanes_read` (the sides are traced at once on `grid` where a
/// vertex voxel is off the grid, and on targets without SIMD registers, whose flash keeps one
/// walk); once all counts and the maxima are in, bins the records. Never inlined: the queue
/// (≈ 37 KB) then takes stack only on this path, not on the 32 KiB replay's (the firmware's,
/// whose stack is tight).
#[inline(never)]
fn single_pass<O: Occupancy>(
    points: &[Point],
    unit: &UnitSphere,
    seed: u32,
    grid: &Grid,
    lanes_read: &O,
    records: &mut [u32],
    h: &mut Histograms,
) -> Result<(), Error> {
    let mut max = Maxima::default();
    let mut lanes = LaneWalks::default();
    let mut triangle = 0u32;
    each_triangle(points, unit, seed, |t| {
        max.add(t);
        let mut r = Record::of(t);
        let vox = t.voxels();
        let first = Record::inside_slot(triangle);
        let inside = |slot, n| Record::set_inside(records, slot, n);
        let queued = crate::VECTOR
            .then(|| lanes.push_sides(lanes_read, vox, first, inside))
            .flatten();
        match queued {
            Some(visited) => {
                for (line, v) in r.lines.iter_mut().zip(visited) {
                    line.visited = v;
                }
            }
            None => {
                r.lines = trace_sides(grid, vox);
                for (slot, line) in (first..).zip(r.lines) {
                    Record::set_inside(records, slot, line.inside);
                }
            }
        }
        if let Some(words) = records.get_mut(RECORD * triangle as usize..) {
            r.store(words);
        }
        triangle += 1;
    })?;
    lanes.flush(lanes_read, |slot, n| Record::set_inside(records, slot, n));
    for r in records.chunks_exact(RECORD) {
        h.add(&Record::load(r), &max);
    }
    Ok(())
}

/// Calls `f` on PCL's [`SAMPLES`] triangles in order. Each triangle is drawn before `f` runs on
/// the previous one, so that its random point fetches overlap that work.
fn each_triangle(
    points: &[Point],
    unit: &UnitSphere,
    seed: u32,
    mut f: impl FnMut(&Triangle),
) -> Result<(), Error> {
    let mut sampler = Sampler::new(points, unit, seed)?;
    let mut pending = sampler.next_triangle()?;
    for _ in 1..SAMPLES {
        let next = sampler.next_triangle()?;
        f(&pending);
        pending = next;
    }
    f(&pending);
    Ok(())
}

/// The maxima of the side lengths (D2) and of √area (D3) over the samples, which scale the
/// D2/D3 histograms (§2.3).
#[derive(Default)]
struct Maxima {
    d2: f32,
    d3: f32,
}

impl Maxima {
    fn add(&mut self, t: &Triangle) {
        for d in t.sides {
            if d > self.d2 {
                self.d2 = d;
            }
        }
        if t.d3 > self.d3 {
            self.d3 = t.d3;
        }
    }
}

/// What the histograms need of a triangle: its side lengths and √area (D2, D3), the A3 bins
/// of its angles, and its sides' voxel counts (the classes).
#[derive(Clone, Copy, PartialEq, Debug)]
struct Record {
    sides: [f32; 3],
    d3: f32,
    angles: [Option<usize>; 3],
    lines: [Traced; 3],
}

/// The byte that stands for an angle outside the A3 bins in a stored record.
const NO_BIN: u32 = 0xff;

impl Record {
    /// The record of `t`, its sides not traced yet (zero counts).
    fn of(t: &Triangle) -> Self {
        let cos = t.edges.abs_cos();
        Record {
            sides: t.sides,
            d3: t.d3,
            angles: angle::bins(cos),
            lines: [Traced::default(); 3],
        }
    }

    /// Into the first `RECORD - 1` words of `r`: four f32 bit patterns, then the angle bins
    /// and the sides' visited voxels a byte each (a count is at most 65, the longest walk).
    /// The occupied counts go to the last word, a byte per side, by
    /// [`set_inside`](Self::set_inside).
    fn store(&self, r: &mut [u32]) {
        let [a, b, c] = self.sides;
        let bytes = |v: [u32; 3]| v[0] | v[1] << 8 | v[2] << 16;
        let words = [
            a.to_bits(),
            b.to_bits(),
            c.to_bits(),
            self.d3.to_bits(),
            bytes(self.angles.map(|bin| bin.map_or(NO_BIN, |b| b as u32))),
            bytes(self.lines.map(|l| l.visited)),
        ];
        for (w, v) in r.iter_mut().zip(words) {
            *w = v;
        }
    }

    /// The slot of the first side's occupied voxels in stored record `triangle`: the byte of
    /// the records that holds them (the second and third sides' follow), so that
    /// [`set_inside`](Self::set_inside) computes nothing.
    fn inside_slot(triangle: u32) -> u32 {
        4 * (RECORD as u32 * triangle + RECORD as u32 - 1)
    }

    /// Sets the occupied voxels in slot `slot` ([`inside_slot`](Self::inside_slot)) of the
    /// stored records.
    fn set_inside(records: &mut [u32], slot: u32, inside: u32) {
        if let Some(b) = cast_slice_mut::<u32, u8>(records).get_mut(slot as usize) {
            *b = inside as u8;
        }
    }

    /// Back from [`store`](Self::store)'s words (missing words read as 0).
    fn load(r: &[u32]) -> Self {
        let w = |k: usize| r.get(k).copied().unwrap_or(0);
        let f = |k: usize| f32::from_bits(w(k));
        let byte = |word: u32, k: usize| (word >> (8 * k)) & 0xff;
        let angle = |k: usize| {
            Some(byte(w(4), k))
                .filter(|&b| b != NO_BIN)
                .map(|b| b as usize)
        };
        let line = |k: usize| Traced {
            inside: byte(w(6), k),
            visited: byte(w(5), k),
        };
        Record {
            sides: [f(0), f(1), f(2)],
            d3: f(3),
            angles: [angle(0), angle(1), angle(2)],
            lines: [line(0), line(1), line(2)],
        }
    }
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
        let d = sub3(p.position(), self.centroid);
        [d[0] * self.scale, d[1] * self.scale, d[2] * self.scale]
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

/// PCL's voxel index of a scaled point: ⌊v⌋ + 32 below zero, ⌈v⌉ + 31 otherwise. With
/// t = trunc(v) and f = [v ∉ ℤ], ⌊v⌋ + 32 = t − f + 32 below zero and ⌈v⌉ + 31 = t + f + 31
/// otherwise: exact for the |v| ≲ 32 of a scaled cloud (the truncation saturates as `as`
/// does, and the sums go wrong only beyond ±2³¹ − 32, far outside the grid either way).
/// Branch-free (the sign of v is a coin toss): one f32x4 for the point where wide has SIMD
/// registers ([`crate::VECTOR`]), three scalar conversions elsewhere.
fn voxel_of(q: [f32; 3]) -> [i32; 3] {
    if crate::VECTOR {
        voxel_lanes(q)
    } else {
        q.map(voxel_index)
    }
}

/// [`voxel_of`] in one f32x4.
fn voxel_lanes(q: [f32; 3]) -> [i32; 3] {
    let v = f32x4::from([q[0], q[1], q[2], 0.0]);
    let t = v.trunc_int();
    // −1 in the lanes where v is not an integer, 0 elsewhere.
    let fractional: i32x4 = cast(t.round_float().simd_ne(v));
    let negative: i32x4 = cast(v.simd_lt(f32x4::ZERO));
    let below = t + fractional + i32x4::splat(GRID_HALF);
    let above = t - fractional + i32x4::splat(GRID_HALF - 1);
    let [x, y, z, _] = negative.select(below, above).to_array();
    [x, y, z]
}

/// [`voxel_of`] of one coordinate.
fn voxel_index(v: f32) -> i32 {
    let t = v as i32;
    let fractional = i32::from(t as f32 != v);
    let (offset, sign) = if v < 0.0 {
        (GRID_HALF, -1)
    } else {
        (GRID_HALF - 1, 1)
    };
    t.saturating_add(offset + sign * fractional)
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

/// The side vectors v21 = p2 − p1, v31 = p3 − p1, v23 = p2 − p3 of a triangle with their
/// squared norms and norms as Eigen's `Vector4f` computes them (w = 0): the norms serve both
/// Heron's formula and the normalisation of the angles, as they do in PCL.
#[derive(Clone, Copy)]
struct Edges {
    v: [[f32; 3]; 3],
    squared: [f32; 3],
    norm: [f32; 3],
}

impl Edges {
    fn of(p: [[f32; 3]; 3]) -> Self {
        let [p1, p2, p3] = p;
        let v = [sub3(p2, p1), sub3(p3, p1), sub3(p2, p3)];
        let squared = v.map(|x| dot4(x, x));
        Edges {
            v,
            squared,
            norm: squared.map(libm::sqrtf),
        }
    }

    /// Eigen's `Vector4f::normalize()` of side `k`: divided by its norm if that is positive.
    fn unit(&self, k: usize) -> [f32; 3] {
        let (v, z, n) = (self.v[k], self.squared[k], self.norm[k]);
        if z > 0.0 { v.map(|x| x / n) } else { v }
    }

    /// |cos| of the angles at p1, p3 and p2 (PCL's th1, th2, th3 before `acos`).
    fn abs_cos(&self) -> [f32; 3] {
        let (v21, v31, v23) = (self.unit(0), self.unit(1), self.unit(2));
        [
            dot4(v21, v31).abs(),
            dot4(v23, v31).abs(),
            dot4(v23, v21).abs(),
        ]
    }
}

/// `static_cast<int>(pcl_round(x))` as a bin index, `None` outside 0..64 or for NaN.
/// `pcl_round(float)` is ⌈x − ½⌉ below zero and ⌊x + ½⌋ otherwise, both in f32.
fn bin_of(x: f32) -> Option<usize> {
    if x < 0.0 {
        // ⌈x − ½⌉ is 0 (as −0) for x − ½ > −1, negative otherwise.
        return if x - 0.5 > -1.0 { Some(0) } else { None };
    }
    let y = x + 0.5;
    // y ≥ ½ here, so truncation is ⌊y⌋; comparing before the cast also rejects NaN. (Through
    // i32: below 64 it is the same number, and one conversion where f32 → usize takes two.)
    if y < BINS as f32 {
        Some(y as i32 as usize)
    } else {
        None
    }
}

/// One accepted triangle: what both passes need.
struct Triangle {
    /// Scaled vertices p1, p2, p3.
    p: [[f32; 3]; 3],
    /// Side lengths p1–p2, p1–p3, p2–p3 as PCL's `euclideanDistance` computes them.
    sides: [f32; 3],
    /// √area = (Heron's area²)^¼.
    d3: f32,
    edges: Edges,
}

impl Triangle {
    /// The voxels of the vertices (spec §2.3).
    fn voxels(&self) -> [[i32; 3]; 3] {
        self.p.map(voxel_of)
    }
}

/// The random triangle stream of PCL's sampling loop.
struct Sampler<'a> {
    points: &'a [Point],
    unit: &'a UnitSphere,
    /// rand() % N, prepared once.
    modulus: Modulus,
    rng: GlibcRand,
    draws: usize,
    /// The next draw (indices and points), fetched one draw early so that its random memory
    /// accesses overlap the work on the current one.
    ahead: ([usize; 3], [Point; 3]),
}

impl<'a> Sampler<'a> {
    fn new(points: &'a [Point], unit: &'a UnitSphere, seed: u32) -> Result<Self, Error> {
        let modulus = Modulus::new(points.len()).ok_or(Error::EmptyCloud)?;
        let mut sampler = Sampler {
            points,
            unit,
            modulus,
            rng: GlibcRand::new(seed),
            draws: 0,
            ahead: ([0; 3], [Point::default(); 3]),
        };
        sampler.ahead = sampler.draw();
        Ok(sampler)
    }

    /// Draws i1, i2, i3 = rand() % N (in that order) and fetches their points.
    fn draw(&mut self) -> ([usize; 3], [Point; 3]) {
        let i = [
            self.rng.below(&self.modulus),
            self.rng.below(&self.modulus),
            self.rng.below(&self.modulus),
        ];
        let at = |k: usize| self.points.get(k).copied().unwrap_or_default();
        (i, [at(i[0]), at(i[1]), at(i[2])])
    }

    /// The next accepted triangle, or [`Error::DegenerateCloud`] once [`MAX_DRAWS`] draws
    /// have been spent.
    fn next_triangle(&mut self) -> Result<Triangle, Error> {
        loop {
            if self.draws >= MAX_DRAWS {
                return Err(Error::DegenerateCloud);
            }
            self.draws += 1;
            let next = self.draw();
            let ([i1, i2, i3], [a, b, c]) = core::mem::replace(&mut self.ahead, next);
            if i1 == i2 || i1 == i3 || i2 == i3 {
                continue;
            }
            if let Some(t) = self.triangle([
                self.unit.scaled(&a),
                self.unit.scaled(&b),
                self.unit.scaled(&c),
            ]) {
                return Ok(t);
            }
        }
    }

    /// PCL's geometric rejection tests on scaled vertices; `None` if rejected.
    fn triangle(&self, p: [[f32; 3]; 3]) -> Option<Triangle> {
        let [p1, p2, p3] = p;
        let edges = Edges::of(p);
        let [a, b, c] = edges.norm;
        let s = (a + b + c) * 0.5;
        let heron = s * (s - a) * (s - b) * (s - c);
        if heron <= 0.001 {
            return None;
        }
        // acos is NaN exactly when |cos| > 1 (or NaN); PCL rejects the NaN bin index. That can
        // only happen for a nearly flat angle, so the normalised dot products are only needed
        // here when the triangle is not clearly well shaped.
        let [v21, v31, _] = edges.v;
        if !well_shaped(v21, v31, edges.squared) && !edges.abs_cos().iter().all(|&x| x <= 1.0) {
            return None;
        }
        let side = |x: [f32; 3], y: [f32; 3]| libm::sqrtf(norm2_3(sub3(x, y)));
        Some(Triangle {
            p,
            sides: [side(p1, p2), side(p1, p3), side(p2, p3)],
            d3: libm::sqrtf(libm::sqrtf(heron)),
            edges,
        })
    }
}

/// A sufficient condition for all three computed |cos| to be ≤ 1: every angle's sin² is at
/// least 10⁻⁴. The triangle's doubled area vector N = v21 × v31 gives sin²θ = |N|² / (product of
/// the squared adjacent sides), and the largest such product bounds all three. f32 rounding
/// moves the computed |N|² by a few 10⁻⁷ of that product and a normalised dot product by a few
/// 10⁻⁷, far inside the margin |cos| ≤ 1 − 5·10⁻⁵ that sin² ≥ 10⁻⁴ leaves.
fn well_shaped(v21: [f32; 3], v31: [f32; 3], sq: [f32; 3]) -> bool {
    let n = [
        v21[1] * v31[2] - v21[2] * v31[1],
        v21[2] * v31[0] - v21[0] * v31[2],
        v21[0] * v31[1] - v21[1] * v31[0],
    ];
    let largest = (sq[0] * sq[1]).max(sq[1] * sq[2]).max(sq[0] * sq[2]);
    norm2_3(n) >= 1e-4 * largest
}

/// The ten 64-bin histograms of PCL's `computeESF`, as integers: the A3 blocks in units of
/// 1/32 voxel, the others in counts. PCL accumulates the same values in f32, where every
/// partial sum is exact (below 2²⁴ units), so converting at the end gives identical floats.
struct Histograms {
    a3: [[u32; BINS]; 3],
    d3: [[u32; BINS]; 3],
    d2: [[u32; BINS]; 3],
    ratio: [u32; BINS],
}

impl Default for Histograms {
    fn default() -> Self {
        Histograms {
            a3: [[0; BINS]; 3],
            d3: [[0; BINS]; 3],
            d2: [[0; BINS]; 3],
            ratio: [0; BINS],
        }
    }
}

fn bump(h: &mut [u32; BINS], bin: Option<usize>, by: u32) {
    if let Some(cell) = bin.and_then(|b| h.get_mut(b)) {
        *cell = cell.saturating_add(by);
    }
}

impl Histograms {
    /// Bins triangle `r` (spec §2.3): its lines' classes and, for MIXED lines, their
    /// occupancy ratios; the triangle's class from the sums over its sides; A3 weighted by
    /// the visited voxels of the side opposite each angle; D2 and D3 scaled by the maxima.
    fn add(&mut self, r: &Record, max: &Maxima) {
        let top = (BINS - 1) as f32;
        let mut in_sum = 0u32;
        let mut count_sum = 0u32;
        for line in &r.lines {
            if line.class() == Class::Mixed {
                let ratio = line.inside as f32 / line.visited as f32;
                bump(&mut self.ratio, bin_of(ratio * top), 1);
            }
            in_sum += line.inside;
            count_sum += line.visited;
        }
        let triangle = if in_sum <= 21 {
            Class::Out
        } else if count_sum - in_sum < 4 {
            Class::In
        } else {
            Class::Mixed
        };
        // Each angle is weighted by the voxel length of its opposite side: th1 (at p1) by
        // line 2→3, th2 (at p3) by line 1→2, th3 (at p2) by line 1→3.
        let a3 = &mut self.a3[triangle.slot()];
        bump(a3, r.angles[0], r.lines[2].visited);
        bump(a3, r.angles[1], r.lines[0].visited);
        bump(a3, r.angles[2], r.lines[1].visited);
        for (line, &d) in r.lines.iter().zip(r.sides.iter()) {
            bump(
                &mut self.d2[line.class().slot()],
                bin_of(d / max.d2 * top),
                1,
            );
        }
        bump(
            &mut self.d3[triangle.slot()],
            bin_of(r.d3 / max.d3 * top),
            1,
        );
    }

    /// Weights, concatenation and normalisation to sum 1 (PCL's order of summation). The
    /// weights are PCL's (§2.4); for A3 they include the 1/32 of its units. Every product is
    /// a power-of-two scaling, exact in f32.
    fn write(&self, out: &mut [f32; LEN]) {
        let a3 = 0.5 / 32.0;
        let blocks: [(&[u32; BINS], f32); 10] = [
            (&self.a3[0], a3),
            (&self.a3[1], a3),
            (&self.a3[2], a3),
            (&self.d3[0], 0.5),
            (&self.d3[1], 0.5),
            (&self.d3[2], 1.0),
            (&self.d2[0], 0.5),
            (&self.d2[1], 2.0),
            (&self.d2[2], 2.0),
            (&self.ratio, 1.0),
        ];
        for (chunk, (h, w)) in out.chunks_exact_mut(BINS).zip(blocks) {
            for (o, &v) in chunk.iter_mut().zip(h.iter()) {
                *o = v as f32 * w;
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

    /// ⌊v⌋ + 32 below zero and ⌈v⌉ + 31 otherwise, as PCL writes it, for every coordinate of
    /// a sweep over the scaled range (integers, ±0, their f32 neighbours and values between),
    /// by the lanes and by the scalar path.
    #[test]
    fn voxel_indexing_equals_floor_and_ceil() {
        let pcl = |v: f32| {
            if v < 0.0 {
                libm::floorf(v) as i32 + GRID_HALF
            } else {
                libm::ceilf(v) as i32 + GRID_HALF - 1
            }
        };
        let mut values = [0.0f32, -0.0].to_vec();
        for k in -34i32..=34 {
            let i = k as f32;
            values.extend([
                i,
                i.next_up(),
                i.next_down(),
                i + 0.5,
                i + 0.25,
                i + 0.999_9,
            ]);
        }
        for (n, chunk) in values.chunks(3).enumerate() {
            let mut q = [0.0f32; 3];
            for (slot, &v) in q.iter_mut().zip(chunk.iter().cycle().skip(n % 3)) {
                *slot = v;
            }
            assert_eq!(voxel_lanes(q), q.map(pcl), "{q:?}");
            assert_eq!(q.map(voxel_index), q.map(pcl), "{q:?}");
        }
    }

    #[test]
    fn voxel_indexing_matches_pcl() {
        assert_eq!(voxel_of([0.0, 0.5, 1.0]), [31, 32, 32]);
        assert_eq!(voxel_of([-0.5, -1.0, -32.0]), [31, 31, 0]);
        assert_eq!(voxel_of([32.0, 1.5, -1.5]), [63, 33, 30]);
        assert_eq!(voxel_of([-0.0, 32.000004, -32.000004]), [31, 64, -1]);
    }

    #[test]
    fn rounding_is_pcls() {
        assert_eq!(bin_of(2.5), Some(3));
        assert_eq!(bin_of(2.4999998), Some(2));
        assert_eq!(bin_of(0.49999997), Some(1)); // x + 0.5f rounds up to 1.0 in f32
        assert_eq!(bin_of(-0.4), Some(0));
        assert_eq!(bin_of(-0.5), None);
        assert_eq!(bin_of(63.4), Some(63));
        assert_eq!(bin_of(63.5), None);
        assert_eq!(bin_of(f32::NAN), None);
        assert_eq!(bin_of(f32::INFINITY), None);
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

    /// A bumpy closed surface: points at radius 1 + 0.3·sin(3θ)·cos(2φ) around (0.1, −0.2, 1).
    fn blob_cloud() -> [Point; 900] {
        core::array::from_fn(|i| {
            let (t, f) = ((i % 30) as f32 * 0.105, (i / 30) as f32 * 0.209);
            let r = 1.0 + 0.3 * libm::sinf(3.0 * t) * libm::cosf(2.0 * f);
            let (st, ct) = (libm::sinf(t), libm::cosf(t));
            Point::xyz(
                0.1 + r * st * libm::cosf(f),
                -0.2 + r * st * libm::sinf(f),
                1.0 + r * ct,
            )
        })
    }

    /// A needle: 400 points along a thin helix, whose box of voxels (64 × 3 × 3) is small.
    fn needle_cloud() -> [Point; 400] {
        core::array::from_fn(|i| {
            let t = i as f32 * 0.05;
            Point::xyz(
                0.3 + t,
                0.01 * libm::sinf(7.0 * t),
                2.0 + 0.01 * libm::cosf(7.0 * t),
            )
        })
    }

    #[test]
    fn the_single_pass_equals_the_replay() {
        let (cube, blob, needle) = (cube_cloud(), blob_cloud(), needle_cloud());
        let mut compact = std::vec![0u32; SCRATCH_LEN];
        // Room for the records but not for the byte box: the lane walks read the bit grid.
        let mut records_only = std::vec![0u32; FAST_SCRATCH_LEN - BOX_WORDS];
        let mut fast = std::vec![0u32; FAST_SCRATCH_LEN + 7];
        let box_bytes = SCRATCH_LEN + RECORD * SAMPLES..FAST_SCRATCH_LEN;
        // The cube's box (37³ voxels) and the needle's fit in the byte box, the blob's not.
        for (points, seed, boxed) in [
            (&cube[..], 7, true),
            (&blob[..], 1, false),
            (&blob[..], REFERENCE_SEED, false),
            (&needle[..], 3, true),
        ] {
            let cloud = Cloud::new(points).unwrap();
            let (mut a, mut b, mut c) = ([0.0f32; LEN], [0.0f32; LEN], [0.0f32; LEN]);
            describe(&cloud, seed, &mut compact, &mut a).unwrap();
            describe(&cloud, seed, &mut records_only, &mut b).unwrap();
            fast[box_bytes.clone()].fill(0);
            describe(&cloud, seed, &mut fast, &mut c).unwrap();
            assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits));
            assert_eq!(a.map(f32::to_bits), c.map(f32::to_bits));
            // The records were written: the last triangle's √area is a positive float.
            assert!(f32::from_bits(fast[SCRATCH_LEN + RECORD * (SAMPLES - 1) + 3]) > 0.0);
            // The box was filled exactly where the walks could read it.
            let filled = fast[box_bytes.clone()].iter().any(|&w| w != 0);
            assert_eq!(filled, boxed, "{} points, seed {seed}", points.len());
        }
    }

    #[test]
    fn records_round_trip() {
        for k in 0..3u32 {
            let line = |j: u32| Traced {
                inside: (k + j * 20) % 66,
                visited: 65 - j - k,
            };
            let r = Record {
                sides: [1.5, 30.25, f32::MIN_POSITIVE],
                d3: 7.0 + k as f32,
                angles: [Some(0), None, Some(63 - k as usize)],
                lines: [line(0), line(1), line(2)],
            };
            // Two records, the counts set out of order, as the lane walks deliver them.
            let mut words = [u32::MAX; 2 * RECORD];
            for t in 0..2 {
                r.store(&mut words[RECORD * t..]);
            }
            for (t, side) in [(1, 2), (0, 1), (1, 0), (0, 2), (1, 1), (0, 0)] {
                let slot = Record::inside_slot(t) + side;
                Record::set_inside(&mut words, slot, r.lines[side as usize].inside);
            }
            for t in 0..2 {
                assert_eq!(Record::load(&words[RECORD * t..]), r);
            }
        }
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
