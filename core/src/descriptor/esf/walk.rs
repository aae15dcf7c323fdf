//! The occupancy grid of ESF and PCL's line classification through it (spec
//! `../shared/spec/descriptors.md` §2.1 dilation, §2.3 voxel traversal): a bit-packed 64³ grid and 3-D
//! Bresenham walks along a triangle's three sides.

use super::{GRID, SCRATCH_LEN};
use core::hint::select_unpredictable;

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

    /// The class at [`slot`](Self::slot) `k` (MIXED for anything above 1).
    pub(super) fn from_slot(k: usize) -> Self {
        match k {
            0 => Class::In,
            1 => Class::Out,
            _ => Class::Mixed,
        }
    }
}

/// PCL's `lci` for the three sides 1→2, 1→3, 2→3 of a triangle with vertex voxels `vox`:
/// each side is walked with 3-D Bresenham from its first voxel towards its second (the start
/// voxel and L − 1 more, where L is the largest |Δ|; the end voxel itself is not visited),
/// giving (class, occupied voxels, visited voxels). The three walks are interleaved so that
/// their dependency chains overlap; these walks are the largest part of ESF's cost (2.0 of
/// 4.6 ms per call on the build machine, BENCHMARKS.md).
pub(super) fn trace_sides(grid: &Grid, vox: [[i32; 3]; 3]) -> [(Class, u32, u32); 3] {
    // All vertex voxels in the grid ⇒ every walked voxel is (a walk stays in its ends' box).
    let (inside, steps) = if vox.iter().all(|&v| in_grid(v)) {
        walk_all::<false>(grid, vox)
    } else {
        walk_all::<true>(grid, vox)
    };
    let side = |k: usize| {
        let visited = steps[k].max(1) as u32;
        (classify(inside[k], visited), inside[k], visited)
    };
    [side(0), side(1), side(2)]
}

/// PCL's line class from occupied and visited voxel counts.
fn classify(inside: u32, visited: u32) -> Class {
    if inside + 1 >= visited {
        Class::In
    } else if inside <= 7 {
        Class::Out
    } else {
        Class::Mixed
    }
}

/// Occupied-voxel counts and major-axis lengths L of the three sides' walks, stepped in
/// lockstep while all are running.
fn walk_all<const CHECKED: bool>(grid: &Grid, vox: [[i32; 3]; 3]) -> ([u32; 3], [i32; 3]) {
    let bit = |v: [i32; 3]| v[0] * STRIDE[0] + v[1] * STRIDE[1] + v[2] * STRIDE[2];
    let (b0, b1) = (bit(vox[0]), bit(vox[1]));
    let (mut a, la) = Walk::<CHECKED>::new(vox[0], b0, vox[1]);
    let (mut b, lb) = Walk::new(vox[0], b0, vox[2]);
    let (mut c, lc) = Walk::new(vox[1], b1, vox[2]);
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
    /// The walk from voxel `s` (bit index `bit`) towards `t`, and its major-axis length L.
    /// Branch-free: which axis is major is a coin toss for random triangles.
    #[inline(always)]
    fn new(s: [i32; 3], bit: i32, t: [i32; 3]) -> (Self, i32) {
        let d = [t[0] - s[0], t[1] - s[1], t[2] - s[2]];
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
        let [l0, l1, l2] = walk(len).map(i64::from);
        let [s0, s1, s2] = walk([0, 1, 2].map(|k| inc[k] * STRIDE[k])).map(i64::from);
        let (t0, t1, t2) = (2 * l0, 2 * l1, 2 * l2);
        let word = |e1: i64, e2: i64, offset: i64| ((e1 << E1) + (e2 << E2) + offset) as u64;
        let bias = (1 << (E1 - 1)) + (1 << (E2 - 1));
        let walk_state = Walk {
            a: word(t1 - l0 - 1, t2 - l0 - 1, bias + i64::from(bit)),
            first: [word(t1, t2, s0), word(t1 - t0, t2, s0 + s1)],
            second: word(0, -t0, s2),
            inside: 0,
            v: if CHECKED { walk(s) } else { [0; 3] },
            inc: if CHECKED { walk(inc) } else { [0; 3] },
        };
        (walk_state, l0 as i32)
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

    /// One side: the first of the three sides of the triangle (s, t, t).
    fn trace(grid: &Grid, s: [i32; 3], t: [i32; 3]) -> (Class, u32, u32) {
        trace_sides(grid, [s, t, t])[0]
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

    #[test]
    fn interleaved_walks_equal_plain_lci() {
        let mut grid = [0u32; SCRATCH_LEN];
        let mut rng = GlibcRand::new(11);
        let mut coord = |lo: i32, hi: i32| lo + (rng.rand() % (hi - lo + 1) as u32) as i32;
        for _ in 0..400 {
            let v = [coord(0, 63), coord(0, 63), coord(0, 63)];
            dilate(&mut grid, v);
        }
        for _ in 0..3000 {
            // Mostly in-grid vertices, some one voxel outside (the unchecked and checked paths).
            let vox: [[i32; 3]; 3] =
                core::array::from_fn(|_| core::array::from_fn(|_| coord(-1, 64)));
            let got = trace_sides(&grid, vox);
            for (k, (i, j)) in [(0, 1), (0, 2), (1, 2)].into_iter().enumerate() {
                let (visited, inside) = lci_plain(&grid, vox[i], vox[j]);
                assert!(
                    got[k] == (classify(inside, visited), inside, visited),
                    "{vox:?} side {k}"
                );
            }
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
