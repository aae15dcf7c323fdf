//! PCL's A3 angle bin `round(acos(c) / (π/2) · 63)` of a |cos| c ∈ [0, 1] (spec
//! `../shared/spec/descriptors.md` §2.2) without evaluating `acos`: the bin falls as c grows, so it is fixed
//! by where c lies among 63 thresholds, found from a table of the bins at 2 049 evenly spaced
//! c and one comparison.
//!
//! The thresholds are the exact f32 edges of that step function as this crate evaluates it
//! (`libm::acosf`, f32 division and product, PCL's rounding); the tests recompute them by
//! bisection and compare every f32 in [0, 1] with the direct formula (exhaustively in the
//! ignored test, which takes about 7 s in release).

use super::BINS;
use wide::f32x4;

/// `EDGES[k]` (k = 1..=63) is the smallest f32 c ∈ [0, 1] whose bin is at most 63 − k, so
/// the bin of c is 63 minus the number of edges at or below c; `EDGES[0] = 0` is a sentinel
/// at or below every c. Strictly increasing.
const EDGES: [f32; BINS] = [
    f32::from_bits(0x00000000),
    f32::from_bits(0x3c4c3fb6),
    f32::from_bits(0x3d192781),
    f32::from_bits(0x3d7f26d4),
    f32::from_bits(0x3db27eb6),
    f32::from_bits(0x3de54daa),
    f32::from_bits(0x3e0bfc09),
    f32::from_bits(0x3e253afe),
    f32::from_bits(0x3e3e5f9e),
    f32::from_bits(0x3e5765fb),
    f32::from_bits(0x3e704a0a),
    f32::from_bits(0x3e8483f2),
    f32::from_bits(0x3e90cdc3),
    f32::from_bits(0x3e9d008d),
    f32::from_bits(0x3ea91a58),
    f32::from_bits(0x3eb5193d),
    f32::from_bits(0x3ec0fb4c),
    f32::from_bits(0x3eccbea6),
    f32::from_bits(0x3ed8616e),
    f32::from_bits(0x3ee3e1c2),
    f32::from_bits(0x3eef3dd7),
    f32::from_bits(0x3efa73d7),
    f32::from_bits(0x3f02c0ff),
    f32::from_bits(0x3f083342),
    f32::from_bits(0x3f0d8fd9),
    f32::from_bits(0x3f12d5e9),
    f32::from_bits(0x3f18049b),
    f32::from_bits(0x3f1d1b1b),
    f32::from_bits(0x3f22189b),
    f32::from_bits(0x3f26fc50),
    f32::from_bits(0x3f2bc571),
    f32::from_bits(0x3f30733c),
    f32::from_bits(0x3f3504f4),
    f32::from_bits(0x3f3979dc),
    f32::from_bits(0x3f3dd141),
    f32::from_bits(0x3f420a70),
    f32::from_bits(0x3f4624be),
    f32::from_bits(0x3f4a1f84),
    f32::from_bits(0x3f4dfa1f),
    f32::from_bits(0x3f51b3f3),
    f32::from_bits(0x3f554c68),
    f32::from_bits(0x3f58c2eb),
    f32::from_bits(0x3f5c16f0),
    f32::from_bits(0x3f5f47ee),
    f32::from_bits(0x3f625563),
    f32::from_bits(0x3f653ed4),
    f32::from_bits(0x3f6803ca),
    f32::from_bits(0x3f6aa3d3),
    f32::from_bits(0x3f6d1e86),
    f32::from_bits(0x3f6f737c),
    f32::from_bits(0x3f71a257),
    f32::from_bits(0x3f73aabe),
    f32::from_bits(0x3f758c5e),
    f32::from_bits(0x3f7746eb),
    f32::from_bits(0x3f78da1d),
    f32::from_bits(0x3f7a45b6),
    f32::from_bits(0x3f7b897a),
    f32::from_bits(0x3f7ca538),
    f32::from_bits(0x3f7d98c0),
    f32::from_bits(0x3f7e63ed),
    f32::from_bits(0x3f7f069e),
    f32::from_bits(0x3f7f80ba),
    f32::from_bits(0x3f7fd22c),
    f32::from_bits(0x3f7ffae9),
];

/// Cells of width 1/`CELLS` that split [0, 1]: no cell holds two edges (the closest, edges 62
/// and 63, are 6.3·10⁻⁴ apart, 1.3 cells; [`FIRST_BIN`]'s construction checks it).
const CELLS: usize = 2048;

/// `FIRST_BIN[j]` is the bin of j/`CELLS`, 63 minus the edges at or below it (j = 0..=`CELLS`).
const FIRST_BIN: [u8; CELLS + 1] = {
    let mut table = [0u8; CELLS + 1];
    let mut j = 0;
    let mut below = 0; // edges 1..=63 at or below j/CELLS
    while j <= CELLS {
        let start = j as f32 / CELLS as f32;
        while below < BINS - 1 && EDGES[below + 1] <= start {
            below += 1;
        }
        // The cell's end lies below the second edge above its start.
        assert!(below + 2 >= BINS || EDGES[below + 2] > (j + 1) as f32 / CELLS as f32);
        table[j] = (BINS - 1 - below) as u8;
        j += 1;
    }
    table
};

/// The A3 bins of the three |cos| `c` of angles, as PCL computes them from `acos(c)`; `None`
/// outside [0, 1] or for NaN (where `acos` is NaN or the angle is not folded). Each is the
/// bin at the start of its cell, one less if `c` is at or past the one edge the cell may hold;
/// the three cells in one f32x4 (c·2048 is exact, and its truncation the cell, 0..=2048 on
/// [0, 1]; elsewhere the cell is not used).
pub(super) fn bins(c: [f32; 3]) -> [Option<usize>; 3] {
    let lanes = f32x4::from([c[0], c[1], c[2], 0.0]);
    let cells = (lanes * f32x4::splat(CELLS as f32))
        .fast_trunc_int()
        .to_array();
    let bin = |c: f32, cell: i32| {
        if !(0.0..=1.0).contains(&c) {
            return None;
        }
        let first = usize::from(*FIRST_BIN.get(cell as usize)?);
        // The next edge, EDGES[64 − first]; none past edge 63.
        let past = EDGES.get(BINS - first).is_some_and(|&e| c >= e);
        Some(first - usize::from(past))
    };
    [
        bin(c[0], cells[0]),
        bin(c[1], cells[1]),
        bin(c[2], cells[2]),
    ]
}

#[cfg(test)]
mod tests {
    use super::super::bin_of;
    use super::*;

    /// [`bins`] of one |cos|, in each of the three lanes.
    fn bin(c: f32) -> Option<usize> {
        let [a, b, d] = bins([c, c, c]);
        assert!(a == b && b == d, "{c}");
        a
    }

    /// The bin straight from PCL's formula, which [`bin`] must equal on [0, 1].
    fn by_acos(c: f32) -> Option<usize> {
        bin_of(libm::acosf(c) / (core::f32::consts::PI / 2.0) * (BINS - 1) as f32)
    }

    /// Bisects the f32 bit patterns of [0, 1] (ordered like the values) for the smallest c
    /// whose bin by `acos` is at most 63 − k.
    fn edge(k: usize) -> f32 {
        let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if by_acos(f32::from_bits(mid)).is_some_and(|b| b + k < BINS) {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        f32::from_bits(lo)
    }

    #[test]
    fn edges_are_the_bisected_thresholds() {
        assert_eq!(EDGES[0], 0.0);
        for k in 1..BINS {
            assert_eq!(EDGES[k].to_bits(), edge(k).to_bits(), "edge {k}");
            assert!(EDGES[k] > EDGES[k - 1]);
        }
    }

    #[test]
    fn equals_acos_near_every_edge_and_on_a_sample() {
        for &e in &EDGES {
            let b = e.to_bits();
            for c in (b.saturating_sub(300)..b + 300).map(f32::from_bits) {
                if c <= 1.0 {
                    assert_eq!(bin(c), by_acos(c), "{c}");
                }
            }
        }
        for c in (0..=1.0f32.to_bits()).step_by(997).map(f32::from_bits) {
            assert_eq!(bin(c), by_acos(c), "{c}");
        }
        assert_eq!(bin(0.0), Some(63));
        assert_eq!(bin(-0.0), Some(63));
        assert_eq!(bin(1.0), Some(0));
        assert_eq!(bin(1.000_000_1), None);
        assert_eq!(bin(-1e-9), None);
        assert_eq!(bin(f32::NAN), None);
    }

    #[test]
    #[ignore = "exhaustive over the 1.07e9 f32 values in [0, 1]; run with --release"]
    fn equals_acos_on_every_f32_in_the_unit_interval() {
        for c in (0..=1.0f32.to_bits()).map(f32::from_bits) {
            assert_eq!(bin(c), by_acos(c), "{c}");
        }
    }
}
