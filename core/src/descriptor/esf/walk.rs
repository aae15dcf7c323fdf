//! The occupancy grid of ESF and PCL's line classification through it (spec
//! `../shared/spec/descriptors.md` §2.1 dilation, §2.3 voxel traversal): a bit-packed 64³ grid and 3-D
//! Bresenham walks along a triangle's three sides.

use super::{GRID, SCRATCH_LEN};
use core::hint::select_unpredictable;
use wide::{bytemuck::cast, i16x8, i32x4};

/// The bit-packed 64³ occupancy grid.
pub(super) type Grid = [u32; SCRATCH_LEN];

/// Bit-index strides of x, y, z in the grid: bit = x·4096 + y·64 + z.
const STRIDE: [i32; 3] = [GRID * GRID, GRID, 1];

/// Whether voxel `v` lies in the 64³ grid (one test: negative numbers have high bits set).
fn in_grid(v: [i32; 3]) -> bool {
    ((v[0] | v[1] | v[2]) as u32) < GRID as u32
}

/// Bit `bit` (x·4096 + y·64 + z, in 0..2¹⁸) of the grid. The word index is masked to the
/// grid, which is the identity for every in-grid bit and lets the compiler drop the bounds
/// check from the walks' inner loop.
#[inline(always)]
fn bit_at(grid: &Grid, bit: u32) -> u32 {
    (grid[(bit >> 5) as usize & (SCRATCH_LEN - 1)] >> (bit & 31)) & 1
}

/// What the lane walks look voxels up in: a voxel `v` is at index v · strides − base, and
/// `read` gives the occupancy (0 or 1) at four such indices.
pub(super) trait Occupancy {
    /// Index moves of a unit step along x, y, z.
    fn strides(&self) -> [i32; 3];
    /// What is taken off v · strides.
    fn base(&self) -> i32;
    /// The occupancy at the four indices.
    fn read(&self, index: i32x4) -> [u32; LANES];
}

impl Occupancy for Grid {
    fn strides(&self) -> [i32; 3] {
        STRIDE
    }

    fn base(&self) -> i32 {
        0
    }

    #[inline(always)]
    fn read(&self, index: i32x4) -> [u32; LANES] {
        index.to_array().map(|b| bit_at(self, b as u32))
    }
}

/// Bytes a [`ByteBox`] holds at most: 64 KiB, so that an index is its lane's low 16 bits.
pub(super) const BOX_BYTES: usize = 1 << 16;

/// The grid's voxels in the box spanned by the cloud's voxels, a byte each (0 or 1), x
/// slowest and z fastest. Every side of an in-grid triangle stays in the box of its vertex
/// voxels, so its walk reads the box only. A read is a 16-bit lane move and a byte load,
/// where the bit grid takes a lane move, a shift and a mask for the word, a load and a bit
/// test; the box of a thin object (the cutlery views: 3–6 KiB) stays in L1, where the whole
/// 64³ bytes (256 KiB) would not.
pub(super) struct ByteBox<'a> {
    bytes: &'a [u8; BOX_BYTES],
    strides: [i32; 3],
    base: i32,
}

impl<'a> ByteBox<'a> {
    /// The voxels of `grid` in the box from `lo` to `hi` (inclusive, in the grid) copied into
    /// `bytes`, or `None` if the box holds more than [`BOX_BYTES`] voxels or is empty.
    pub(super) fn of(
        grid: &Grid,
        lo: [i32; 3],
        hi: [i32; 3],
        bytes: &'a mut [u8; BOX_BYTES],
    ) -> Option<Self> {
        if !in_grid(lo) || !in_grid(hi) {
            return None;
        }
        let d = [0, 1, 2].map(|k| hi[k] - lo[k] + 1);
        if d.iter().any(|&n| n < 1) || (d[0] * d[1] * d[2]) as usize > BOX_BYTES {
            return None;
        }
        let strides = [d[1] * d[2], d[2], 1];
        let mut rows = bytes.chunks_exact_mut(d[2] as usize);
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                let word = ((x * GRID + y) * 2) as usize;
                let row = match grid.get(word..word + 2) {
                    Some(&[low, high]) => u64::from(low) | u64::from(high) << 32,
                    _ => 0,
                } >> lo[2];
                if let Some(out) = rows.next() {
                    for (z, b) in out.iter_mut().enumerate() {
                        *b = ((row >> z) & 1) as u8;
                    }
                }
            }
        }
        let base = lo[0] * strides[0] + lo[1] * strides[1] + lo[2];
        Some(ByteBox {
            bytes,
            strides,
            base,
        })
    }
}

impl Occupancy for ByteBox<'_> {
    fn strides(&self) -> [i32; 3] {
        self.strides
    }

    fn base(&self) -> i32 {
        self.base
    }

    #[inline(always)]
    fn read(&self, index: i32x4) -> [u32; LANES] {
        let low: [u16; 8] = cast(index);
        [low[0], low[2], low[4], low[6]].map(|i| u32::from(self.bytes[usize::from(i)]))
    }
}

/// Marks the voxel `v` and its 26 neighbours (clipped to the grid) in the bit grid.
/// Bit index = (x·64 + y)·64 + z, so each (x, y) row of 64 z-voxels is two words.
pub(super) fn dilate(grid: &mut Grid, v: [i32; 3]) {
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

/// Class of a traced line or a triangle.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(super) enum Class {
    In,
    Out,
    Mixed,
}

impl Class {
    /// Index of the class in the in/out/mixed histogram triples.
    pub(super) fn slot(self) -> usize {
        match self {
            Class::In => 0,
            Class::Out => 1,
            Class::Mixed => 2,
        }
    }
}

/// PCL's `lci` for the three sides 1→2, 1→3, 2→3 of a triangle with vertex voxels `vox`:
/// each side is walked with 3-D Bresenham from its first voxel towards its second (the start
/// voxel and L − 1 more, where L is the largest |Δ|; the end voxel itself is not visited),
/// giving its occupied and visited voxels. The three walks are interleaved so that their
/// dependency chains overlap; [`LaneWalks`] walks the sides of in-grid triangles faster,
/// when their counts can wait.
pub(super) fn trace_sides(grid: &Grid, vox: [[i32; 3]; 3]) -> [Traced; 3] {
    // All vertex voxels in the grid ⇒ every walked voxel is (a walk stays in its ends' box).
    let (inside, steps) = if all_in_grid(vox) {
        walk_all::<false>(grid, vox)
    } else {
        walk_all::<true>(grid, vox)
    };
    let side = |k: usize| Traced {
        inside: inside[k],
        visited: steps[k].max(1) as u32,
    };
    [side(0), side(1), side(2)]
}

/// Whether all three vertex voxels lie in the grid, and with them every voxel of the walks
/// between them.
fn all_in_grid(vox: [[i32; 3]; 3]) -> bool {
    vox.iter().all(|&v| in_grid(v))
}

/// What a traced line is: its occupied and visited voxel counts.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub(super) struct Traced {
    pub(super) inside: u32,
    pub(super) visited: u32,
}

impl Traced {
    /// PCL's line class from the counts.
    pub(super) fn class(&self) -> Class {
        if self.inside + 1 >= self.visited {
            Class::In
        } else if self.inside <= 7 {
            Class::Out
        } else {
            Class::Mixed
        }
    }
}

/// PCL's 3-D Bresenham set-up of the line from voxel `start` towards `end` (spec §2.3), in
/// walk order: the major axis first, then the two minor ones.
struct Line {
    /// L, the major axis's |Δ|: the walk looks at the start voxel and L − 1 more, at least
    /// the start.
    len: i32,
    /// The minor axes' errors at the start, 2·|Δ minor| − L (PCL's e₁, e₂).
    error: [i32; 2],
    /// What every step adds to the errors, 2·|Δ minor|.
    grow: [i32; 2],
    /// Bit-index moves of a step along the major axis and of a minor step of each minor axis.
    moves: [i32; 3],
    /// Bit index of the start voxel.
    bit: i32,
    /// The start voxel and the unit steps in walk order (for the bounds-checked walk).
    start: [i32; 3],
    inc: [i32; 3],
}

impl Line {
    /// Branch-free: which axis is major is a coin toss for random triangles.
    #[inline(always)]
    fn new(start: [i32; 3], end: [i32; 3]) -> Self {
        let d = [end[0] - start[0], end[1] - start[1], end[2] - start[2]];
        let len = d.map(i32::abs);
        // The major axis and the two minor ones, in PCL's order of tests and updates: x if
        // it is longest, else y if it is at least z (then it is also at least x), else z;
        // the minor axes (y, z), (x, z) and (y, x).
        let x_major = (len[0] >= len[1]) & (len[0] >= len[2]);
        let y_major = !x_major & (len[1] >= len[2]);
        let z_major = !x_major & !y_major;
        // Into walk order by selects (an index into the array would go through memory).
        let walk = |[x, y, z]: [i32; 3]| {
            [
                select_unpredictable(x_major, x, select_unpredictable(y_major, y, z)),
                select_unpredictable(y_major, x, y),
                select_unpredictable(z_major, x, z),
            ]
        };
        let inc = d.map(|v| select_unpredictable(v < 0, -1, 1));
        let [l0, l1, l2] = walk(len);
        Line {
            len: l0,
            error: [2 * l1 - l0, 2 * l2 - l0],
            grow: [2 * l1, 2 * l2],
            moves: walk([0, 1, 2].map(|k| inc[k] * STRIDE[k])),
            bit: start[0] * STRIDE[0] + start[1] * STRIDE[1] + start[2] * STRIDE[2],
            start: walk(start),
            inc: walk(inc),
        }
    }
}

/// The longest line between in-grid voxels (coordinates 0..64 differ by at most 63).
const MAX_LEN: usize = (GRID - 1) as usize;

/// Lines walked side by side in [`LaneWalks`].
const LANES: usize = 4;

/// Lines of one length queued before they are walked, [`LANES`] at a time: the four walks of
/// one length then follow each other, so that the branch predictor, having seen the step
/// loop run `len` times, predicts its exit in the next three (where a walk of four lines
/// was a mispredicted exit each time). This took 1–6 % off ESF's time on the views
/// measured (`BENCHMARKS.md`); the queue is ≈ 37 KB of stack.
const QUEUE: usize = 4 * LANES;

/// Lines gathered by their length L and walked [`LANES`] at a time: the bit indices in the
/// lanes of an `i32x4`, both errors e₁, e₂ of all four in one `i16x8`, the grid reads scalar.
/// Lines of one length look at the same number of voxels, so the lanes start and end
/// together: no tail in which one walk's dependency chain sets the pace, and no loop exit per
/// line. A line's count arrives when its length has gathered [`QUEUE`] lines, or at
/// [`flush`](Self::flush).
pub(super) struct LaneWalks {
    by_len: [Gathered; MAX_LEN + 1],
}

impl Default for LaneWalks {
    fn default() -> Self {
        LaneWalks {
            by_len: [Gathered::default(); MAX_LEN + 1],
        }
    }
}

/// Up to [`QUEUE`] lines of one length, each as two vectors `[e₁, e₂, 2·l₁, 2·l₂]` and
/// `[major move, minor move 1, minor move 2, bit]`, with the slot each count goes to.
#[derive(Clone, Copy, Default)]
struct Gathered {
    count: usize,
    lines: [[i32x4; 2]; QUEUE],
    slot: [u32; QUEUE],
}

impl LaneWalks {
    /// Queues the sides 1→2, 1→3, 2→3 of the triangle with vertex voxels `vox`, as slots
    /// `first`, `first + 1`, `first + 2`, if all three voxels lie in the grid (and with them
    /// every voxel of the walks), and returns their visited voxels; returns `None` and queues
    /// nothing otherwise. `done(slot, inside)` gets each side's occupied voxels, now or later.
    ///
    /// The three set-ups are [`Line::new`]'s, computed side by side in the lanes of `i32x4`s
    /// (lane k: side k; lane 3 repeats side 0 and is dropped).
    pub(super) fn push_sides<O: Occupancy>(
        &mut self,
        grid: &O,
        vox: [[i32; 3]; 3],
        first: u32,
        mut done: impl FnMut(u32, u32),
    ) -> Option<[u32; 3]> {
        if !all_in_grid(vox) {
            return None;
        }
        let [a, b, c] = vox;
        let axis = |k: usize| {
            let start = i32x4::from([a[k], a[k], b[k], a[k]]);
            (start, i32x4::from([b[k], c[k], c[k], b[k]]) - start)
        };
        let [(sx, dx), (sy, dy), (sz, dz)] = [axis(0), axis(1), axis(2)];
        let (lx, ly, lz) = (dx.abs(), dy.abs(), dz.abs());
        // Line::new's major axis: x if longest, else y if at least z, else z.
        let x_major = !(ly.simd_gt(lx) | lz.simd_gt(lx));
        let y_major = !x_major & !lz.simd_gt(ly);
        let z_major = !(x_major | y_major);
        let walk = |x: i32x4, y: i32x4, z: i32x4| {
            [
                x_major.select(x, y_major.select(y, z)),
                y_major.select(x, y),
                z_major.select(x, z),
            ]
        };
        let [l0, l1, l2] = walk(lx, ly, lz);
        let moves = |d: i32x4, stride: i32| {
            d.simd_lt(i32x4::ZERO)
                .select(i32x4::splat(-stride), i32x4::splat(stride))
        };
        let strides = grid.strides();
        let [m0, m1, m2] = walk(
            moves(dx, strides[0]),
            moves(dy, strides[1]),
            moves(dz, strides[2]),
        );
        let (g1, g2) = (l1 + l1, l2 + l2);
        let stride = |k: usize| i32x4::splat(strides[k]);
        let bit = sx * stride(0) + sy * stride(1) + sz * stride(2) - i32x4::splat(grid.base());
        let counters = i32x4::transpose([g1 - l0, g2 - l0, g1, g2]);
        let walkers = i32x4::transpose([m0, m1, m2, bit]);
        let len = l0.to_array();
        for k in 0..3 {
            // Always some: an in-grid line is at most MAX_LEN long.
            if let Some(gathered) = self.by_len.get_mut(len[k] as usize) {
                gathered.push([counters[k], walkers[k]], first + k as u32);
                if gathered.count == QUEUE {
                    gathered.walk(grid, len[k], &mut done);
                    gathered.count = 0;
                }
            }
        }
        Some([0, 1, 2].map(|k| len[k].max(1) as u32))
    }

    /// Walks the lines still waiting (their empty lanes repeat the first line) and empties
    /// the queue.
    pub(super) fn flush<O: Occupancy>(&mut self, grid: &O, mut done: impl FnMut(u32, u32)) {
        for (len, gathered) in (0i32..).zip(self.by_len.iter_mut()) {
            if gathered.count > 0 {
                gathered.walk(grid, len, &mut done);
                gathered.count = 0;
            }
        }
    }
}

impl Gathered {
    /// Puts `line` in the next free place.
    fn push(&mut self, line: [i32x4; 2], slot: u32) {
        let k = self.count % QUEUE;
        self.lines[k] = line;
        self.slot[k] = slot;
        self.count = k + 1;
    }

    /// Walks the first `count` lines (all of them if full), all of length `len`,
    /// [`LANES`] at a time, and reports each to `done`.
    fn walk<O: Occupancy>(&mut self, grid: &O, len: i32, done: &mut impl FnMut(u32, u32)) {
        let real = self.count;
        let first = self.lines[0];
        for (k, (lines, slots)) in self
            .lines
            .chunks_exact(LANES)
            .zip(self.slot.chunks_exact(LANES))
            .enumerate()
        {
            let start = k * LANES;
            if start >= real {
                break;
            }
            // Lanes past the last line repeat the first.
            let four: [[i32x4; 2]; LANES] = core::array::from_fn(|j| {
                if start + j < real {
                    lines.get(j).copied().unwrap_or(first)
                } else {
                    first
                }
            });
            let inside = walk_four(grid, len, four);
            for (&slot, &inside) in slots.iter().zip(inside.iter()).take(real - start) {
                done(slot, inside);
            }
        }
    }
}

/// The occupied voxels of four lines of length `len` walked side by side.
#[inline(always)]
fn walk_four<O: Occupancy>(grid: &O, len: i32, lines: [[i32x4; 2]; LANES]) -> [u32; LANES] {
    let [e1, e2, g1, g2] = i32x4::transpose(lines.map(|l| l[0]));
    let [m0, m1, m2, mut bit] = i32x4::transpose(lines.map(|l| l[1]));
    // Both errors of the four lines in one i16x8 (|e| ≤ 3·63), so one compare, mask and
    // pair of adds serve both; each half widens back into a lane mask for the bit.
    let halves = |a: i32x4, b: i32x4| i16x8::from_i32x8_saturate(cast([a, b]));
    let (mut error, grow) = (halves(e1, e2), halves(g1, g2));
    let drop = i16x8::splat((-2 * len) as i16);
    let mut inside = [0u32; LANES];
    for _ in 0..len.max(1) {
        for (n, b) in inside.iter_mut().zip(grid.read(bit)) {
            *n += b;
        }
        let up = error.simd_gt(i16x8::ZERO);
        let (up1, up2): (i32x4, i32x4) =
            (cast(up.interleave_low(up)), cast(up.interleave_high(up)));
        bit = bit + m0 + (up1 & m1) + (up2 & m2);
        error = error + grow + (up & drop);
    }
    inside
}

/// Occupied-voxel counts and major-axis lengths L of the three sides' walks, stepped in
/// lockstep while all are running.
fn walk_all<const CHECKED: bool>(grid: &Grid, vox: [[i32; 3]; 3]) -> ([u32; 3], [i32; 3]) {
    let (mut a, la) = Walk::<CHECKED>::new(&Line::new(vox[0], vox[1]));
    let (mut b, lb) = Walk::new(&Line::new(vox[0], vox[2]));
    let (mut c, lc) = Walk::new(&Line::new(vox[1], vox[2]));
    let steps = [la, lb, lc];
    // Each walk looks at L − 1 voxels in its loop and one more at the end.
    let common = la.min(lb).min(lc) - 1;
    for _ in 0..common.max(0) {
        a.step(grid);
        b.step(grid);
        c.step(grid);
    }
    let mut inside = [0u32; 3];
    for ((walk, &n), out) in [a, b, c]
        .iter_mut()
        .zip(steps.iter())
        .zip(inside.iter_mut())
    {
        for _ in common.max(0)..n - 1 {
            walk.step(grid);
        }
        *out = walk.finish(grid);
    }
    (inside, steps)
}

/// The running state of one Bresenham walk. `CHECKED` also tracks the coordinates and tests
/// each voxel against the grid bounds (needed only when a vertex voxel is outside the grid).
///
/// The whole state is one word, `a = (e₁ − 1)·2⁴⁰ + 2³⁹ + (e₂ − 1)·2²⁰ + 2¹⁹ + bit`, where
/// e₁, e₂ are the minor axes' Bresenham errors and bit is the current voxel's bit index, so
/// that PCL's tests e₁ > 0 and e₂ > 0 are the signs of `a` and of its low 32 bits, and a
/// step updates errors and voxel with two adds. |e| ≤ 2·65 and bit stays within a voxel of
/// the grid (−2¹³ < bit < 2¹⁸ + 2¹³), so the low 32 bits are (e₂ − 1)·2²⁰ + a positive
/// number below 2²⁰ and the rest is far below 2³⁹. The biases are multiples of 2¹⁹, so the
/// low 18 bits of `a` are the bit index of every in-grid voxel. The selects are branch-free
/// (Bresenham's error tests are unpredictable); one word per walk keeps three interleaved
/// walks in registers, their constants as memory operands.
struct Walk<const CHECKED: bool> {
    a: u64,
    /// What a step adds without and with a minor step of axis 1: both errors' increments
    /// and the major move, then also −2L to e₁ and axis 1's move.
    first: [u64; 2],
    /// What a minor step of axis 2 adds besides: −2L to e₂ and its move.
    second: u64,
    inside: u32,
    v: [i32; 3],
    inc: [i32; 3],
}

/// Bit positions of the two error fields of [`Walk::a`].
const E1: u32 = 40;
const E2: u32 = 20;

impl<const CHECKED: bool> Walk<CHECKED> {
    /// The walk along `line`, and its major-axis length L.
    #[inline(always)]
    fn new(line: &Line) -> (Self, i32) {
        let [l0, t1, t2] = [line.len, line.grow[0], line.grow[1]].map(i64::from);
        let [s0, s1, s2] = line.moves.map(i64::from);
        let t0 = 2 * l0;
        let word = |e1: i64, e2: i64, offset: i64| ((e1 << E1) + (e2 << E2) + offset) as u64;
        let bias = (1 << (E1 - 1)) + (1 << (E2 - 1));
        let [e1, e2] = line.error.map(i64::from);
        let walk_state = Walk {
            a: word(e1 - 1, e2 - 1, bias + i64::from(line.bit)),
            first: [word(t1, t2, s0), word(t1 - t0, t2, s0 + s1)],
            second: word(0, -t0, s2),
            inside: 0,
            v: if CHECKED { line.start } else { [0; 3] },
            inc: if CHECKED { line.inc } else { [0; 3] },
        };
        (walk_state, line.len)
    }

    #[inline(always)]
    fn look(&self, grid: &Grid) -> u32 {
        if !CHECKED || in_grid(self.v) {
            bit_at(grid, self.a as u32)
        } else {
            0
        }
    }

    #[inline(always)]
    fn step(&mut self, grid: &Grid) {
        self.inside += self.look(grid);
        let up = [self.a as i64 >= 0, self.a as i32 >= 0];
        self.a = self
            .a
            .wrapping_add(select_unpredictable(up[0], self.first[1], self.first[0]))
            .wrapping_add(select_unpredictable(up[1], self.second, 0));
        if CHECKED {
            self.v[0] += self.inc[0];
            self.v[1] += select_unpredictable(up[0], self.inc[1], 0);
            self.v[2] += select_unpredictable(up[1], self.inc[2], 0);
        }
    }

    fn finish(&self, grid: &Grid) -> u32 {
        self.inside + self.look(grid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::descriptor::esf::glibc_rand::GlibcRand;

    /// 1 if voxel `v` is occupied, 0 if not or outside the grid.
    fn occupancy(grid: &Grid, v: [i32; 3]) -> u32 {
        if in_grid(v) {
            bit_at(
                grid,
                (v[0] * STRIDE[0] + v[1] * STRIDE[1] + v[2] * STRIDE[2]) as u32,
            )
        } else {
            0
        }
    }

    #[test]
    fn dilation_marks_the_clipped_block() {
        let mut grid = [0u32; SCRATCH_LEN];
        dilate(&mut grid, [0, 31, 63]);
        let count: u32 = grid.iter().map(|w| w.count_ones()).sum();
        assert_eq!(count, 2 * 3 * 2);
        let occupied = |x, y, z| occupancy(&grid, [x, y, z]) == 1;
        assert!(occupied(0, 30, 62) && occupied(1, 32, 63));
        assert!(!occupied(2, 31, 63) && !occupied(0, 31, 61));
        assert!(!occupied(-1, 31, 63) && !occupied(0, 31, 64));
        // A run straddling the two words of a row.
        dilate(&mut grid, [10, 10, 31]);
        let occupied = |x, y, z| occupancy(&grid, [x, y, z]) == 1;
        assert!(occupied(10, 10, 30) && occupied(10, 10, 32));
    }

    /// One side: the first of the three sides of the triangle (s, t, t), its class and counts.
    fn trace(grid: &Grid, s: [i32; 3], t: [i32; 3]) -> (Class, u32, u32) {
        let line = trace_sides(grid, [s, t, t])[0];
        (line.class(), line.inside, line.visited)
    }

    /// PCL's `lci` written plainly (branches, per-voxel bounds checks), to check the
    /// interleaved branch-free walk against.
    fn lci_plain(grid: &Grid, s: [i32; 3], t: [i32; 3]) -> (u32, u32) {
        let d = [t[0] - s[0], t[1] - s[1], t[2] - s[2]];
        let inc = d.map(|v| if v < 0 { -1 } else { 1 });
        let (l, m, n) = (d[0].abs(), d[1].abs(), d[2].abs());
        let mut v = s;
        let (mut visited, mut inside) = (0u32, 0u32);
        let (major, a, b) = if l >= m && l >= n {
            (0, 1, 2)
        } else if m >= l && m >= n {
            (1, 0, 2)
        } else {
            (2, 1, 0)
        };
        let len = [l, m, n];
        let (mut e1, mut e2) = (2 * len[a] - len[major], 2 * len[b] - len[major]);
        for _ in 1..len[major] {
            visited += 1;
            inside += occupancy(grid, v);
            if e1 > 0 {
                v[a] += inc[a];
                e1 -= 2 * len[major];
            }
            if e2 > 0 {
                v[b] += inc[b];
                e2 -= 2 * len[major];
            }
            e1 += 2 * len[a];
            e2 += 2 * len[b];
            v[major] += inc[major];
        }
        (visited + 1, inside + occupancy(grid, v))
    }

    /// A grid with 400 random dilated voxels, and the generator that drew them (for more
    /// coordinates).
    fn random_grid() -> (Grid, GlibcRand) {
        let mut grid = [0u32; SCRATCH_LEN];
        let mut rng = GlibcRand::new(11);
        for _ in 0..400 {
            let v = core::array::from_fn(|_| coord(&mut rng, 0, 63));
            dilate(&mut grid, v);
        }
        (grid, rng)
    }

    fn coord(rng: &mut GlibcRand, lo: i32, hi: i32) -> i32 {
        lo + (rng.rand() % (hi - lo + 1) as u32) as i32
    }

    /// Vertex voxels, mostly in the grid, some one voxel outside.
    fn random_triangle(rng: &mut GlibcRand) -> [[i32; 3]; 3] {
        core::array::from_fn(|_| core::array::from_fn(|_| coord(rng, -1, 64)))
    }

    /// The sides' counts as plain `lci` gives them.
    fn plain_sides(grid: &Grid, vox: [[i32; 3]; 3]) -> [Traced; 3] {
        [(0, 1), (0, 2), (1, 2)].map(|(i, j)| {
            let (visited, inside) = lci_plain(grid, vox[i], vox[j]);
            Traced { inside, visited }
        })
    }

    #[test]
    fn interleaved_walks_equal_plain_lci() {
        let (grid, mut rng) = random_grid();
        for _ in 0..3000 {
            // In-grid vertices take the unchecked walks, the others the checked ones.
            let vox = random_triangle(&mut rng);
            assert_eq!(trace_sides(&grid, vox), plain_sides(&grid, vox), "{vox:?}");
        }
    }

    /// Runs the lane walks over `triangles` reading `occupancy` and checks every side
    /// against plain `lci` on `grid`; returns how many triangles were queued.
    fn lane_walks_match(
        grid: &Grid,
        occupancy: &impl Occupancy,
        triangles: &[[[i32; 3]; 3]],
    ) -> usize {
        let mut lanes = LaneWalks::default();
        // What arrives per slot (4 per triangle): occupied voxels, and how often.
        let mut got = [(0u32, 0u32); 4 * 3300];
        let mut visited = [None; 3300];
        let mut record = |slot: u32, inside: u32| {
            let cell = &mut got[slot as usize];
            *cell = (inside, cell.1 + 1);
        };
        for (t, &vox) in triangles.iter().enumerate() {
            visited[t] = lanes.push_sides(occupancy, vox, 4 * t as u32, &mut record);
        }
        lanes.flush(occupancy, &mut record);
        let mut queued = 0;
        for (t, &vox) in triangles.iter().enumerate() {
            let want = plain_sides(grid, vox);
            match visited[t] {
                None => {
                    // Refused exactly when a vertex voxel is off the grid; nothing arrives.
                    assert!(!all_in_grid(vox), "{vox:?}");
                    assert!((0..3).all(|k| got[4 * t + k].1 == 0));
                }
                Some(v) => {
                    queued += 1;
                    for k in 0..3 {
                        assert_eq!(v[k], want[k].visited, "{vox:?} side {k}");
                        assert_eq!(got[4 * t + k], (want[k].inside, 1), "{vox:?} side {k}");
                    }
                }
            }
            assert_eq!(got[4 * t + 3].1, 0);
        }
        // The flush left nothing queued.
        lanes.flush(occupancy, |_, _| panic!("flushed twice"));
        queued
    }

    /// Short lines too: triangles inside one small box, down to a single voxel.
    fn small_triangles(rng: &mut GlibcRand) -> [[[i32; 3]; 3]; 300] {
        core::array::from_fn(|_| {
            core::array::from_fn(|_| core::array::from_fn(|_| coord(rng, 30, 32)))
        })
    }

    #[test]
    fn lane_walks_equal_plain_lci() {
        let (grid, mut rng) = random_grid();
        let mut all = [[[0; 3]; 3]; 3300];
        all[..3000].fill_with(|| random_triangle(&mut rng));
        all[3000..].copy_from_slice(&small_triangles(&mut rng));
        let queued = lane_walks_match(&grid, &grid, &all);
        // Both kinds were met.
        assert!(queued > 1000 && queued < 3300);
    }

    #[test]
    fn lane_walks_in_a_byte_box_equal_plain_lci() {
        let (grid, mut rng) = random_grid();
        // The largest box that fits (38 × 41 × 42 = 65 436 bytes), off every face of the grid.
        let (lo, hi) = ([3, 10, 20], [40, 50, 61]);
        let mut bytes = [7u8; BOX_BYTES];
        let occupancy = ByteBox::of(&grid, lo, hi, &mut bytes).expect("the box fits");
        let mut all = [[[0; 3]; 3]; 3300];
        all[..3000].fill_with(|| {
            core::array::from_fn(|_| core::array::from_fn(|k| coord(&mut rng, lo[k], hi[k])))
        });
        all[3000..].copy_from_slice(&small_triangles(&mut rng));
        // Also the box's corners, so that its first and last bytes are read.
        all[0] = [lo, hi, [lo[0], hi[1], lo[2]]];
        all[1] = [hi, lo, [hi[0], lo[1], hi[2]]];
        assert_eq!(lane_walks_match(&grid, &occupancy, &all), 3300);
    }

    #[test]
    fn a_byte_box_copies_the_grid_and_refuses_what_it_cannot_hold() {
        let (grid, _) = random_grid();
        let mut bytes = [9u8; BOX_BYTES];
        let (lo, hi) = ([5, 0, 1], [9, 63, 62]);
        let b = ByteBox::of(&grid, lo, hi, &mut bytes).expect("5 × 64 × 62 voxels fit");
        assert_eq!((b.strides, b.base), ([64 * 62, 62, 1], 5 * 64 * 62 + 1));
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    let i = x * 64 * 62 + y * 62 + z - b.base;
                    let at = b.read(i32x4::splat(i))[0];
                    assert_eq!(at, occupancy(&grid, [x, y, z]), "{x} {y} {z}");
                }
            }
        }
        // 17 × 64 × 61 = 66 368 voxels are too many; an empty box, one off the grid neither.
        for (lo, hi) in [
            ([0, 0, 0], [16, 63, 60]),
            ([4, 4, 4], [4, 3, 4]),
            ([-1, 0, 0], [3, 3, 3]),
            ([0, 0, 0], [3, 64, 3]),
        ] {
            assert!(
                ByteBox::of(&grid, lo, hi, &mut bytes).is_none(),
                "{lo:?} {hi:?}"
            );
        }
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
}
