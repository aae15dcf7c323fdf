//! GOOD, the Global Orthographic Object Descriptor (Kasaei et al., PRL 2016; paper §3.1;
//! `../shared/spec/descriptors.md` §1), as the authors' standalone GOOD_descriptor repository computes
//! it (its sign placement §1.7 and its true-variance ordering §1.9).
//!
//! 1. The local reference frame [`LocalFrame::of`] (centroid origin, Eigen's eigenvectors,
//!    X = v0 × v1, Y = v1, Z = X × Y) and PCL's transform of every point into it.
//! 2. Sign vote (§1.5): Sx = −1 iff #{x < −t} − #{x > t} ≥ max(1, ⌊N/10⌋), Sy likewise on y;
//!    only s = Sx·Sy is used.
//! 3. Three n×n histograms of the projections YoZ (s·y, z), XoZ (s·x, z), XoY (s·x, s·y) on a
//!    square grid of side L = (largest extent of the LRF box) + 0.02 m centred on the
//!    centroid; bin k = trunc((u + L/2)/(L/n)), points outside the grid are dropped (§1.6).
//!    Cell (a, b) is stored at a·n + b.
//! 4. Each histogram divided by its own in-grid count (§1.8).
//! 5. Order (§1.9): the projection of largest entropy first (first one on ties), then the other
//!    two in [YoZ, XoZ, XoY] order unless the first of them has a larger variance of the bin
//!    index distribution.
//!
//! **Invariance.** The frame takes Eigen's eigenvector signs ([`crate::geometry::eigen`]): deterministic
//! but not covariant, so rotating or reordering a cloud can flip v0 and/or v1, and the sign
//! vote repairs only a half-turn about Z, and only when exactly one of Sx, Sy is decisive. The
//! descriptor of a moved or permuted cloud therefore equals the original's computed in one of
//! the four frames (±v0, ±v1) ([`describe_in_frame`] with [`LocalFrame::from_eigenvectors`]),
//! up to f32 rounding (order-dependent sums, rotated coordinates) that can move a point across
//! a bin edge. Matching the reference needs exactly these signs, so no other rule is imposed.
//!
//! Arithmetic follows the reference bit for bit where it moves bins: f32 centroid, covariance
//! and transform; the grid coordinate u + L/2 computed in f64 and stored as f32, divided by the
//! f64 bin width. Nothing allocates: the histograms are accumulated in `out` itself.

use crate::geometry::frame::LocalFrame;
use crate::representation::Representation;
use crate::{Cloud, Error, Point};

/// GOOD parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoodParams {
    /// Bins per side of each projection, n ≥ 1; the descriptor has 3·n² values. Default 9
    /// (the paper's best); the references use 5 and 15.
    pub bins: usize,
    /// Dead band of the sign vote in metres (default 0.0015 = 1.5 mm, both upstream variants).
    pub threshold_m: f32,
}

impl Default for GoodParams {
    fn default() -> Self {
        GoodParams {
            bins: 9,
            threshold_m: 0.0015,
        }
    }
}

/// Length of a GOOD descriptor with `bins` bins per side: 3·bins² (saturating).
pub const fn len(bins: usize) -> usize {
    bins.saturating_mul(bins).saturating_mul(3)
}

/// Scratch GOOD needs for a view of `n_points` points: none, the histograms are accumulated
/// in the output itself.
pub const fn scratch_len(_n_points: usize) -> usize {
    0
}

/// Hard-coded margin added to the largest side of the LRF box (§1.6), metres.
const MARGIN_M: f64 = 0.02;

/// One of GOOD's three orthographic projections.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Projection {
    /// Projection along X onto the YoZ plane (coordinates (s·y, z)).
    YoZ,
    /// Projection along Y onto the XoZ plane (coordinates (s·x, z)).
    XoZ,
    /// Projection along Z onto the XoY plane (coordinates (s·x, s·y)).
    XoY,
}

/// What [`describe`] decided on the way, for diagnostics and tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoodSummary {
    /// The sign s = Sx·Sy of the vote, +1 or −1.
    pub sign: i8,
    /// The projections in descriptor order.
    pub order: [Projection; 3],
    /// Side L of the square grid, metres (largest LRF extent + 0.02 m).
    pub grid_side_m: f64,
}

/// GOOD of `cloud` into `out` (length [`len`]`(params.bins)`), in the cloud's own
/// [`LocalFrame`].
///
/// Errors: [`Error::InvalidParameter`] for `bins == 0` or a negative or non-finite threshold;
/// [`Error::DimensionMismatch`] if `out` has the wrong length; [`Error::NonFiniteValue`] if
/// the coordinates are too large for f32 arithmetic; [`Error::DegenerateCloud`] if a
/// projection has no point inside its grid. One point, identical, collinear or flat clouds
/// give a valid descriptor.
pub fn describe(
    cloud: &Cloud<'_>,
    params: &GoodParams,
    out: &mut [f32],
) -> Result<GoodSummary, Error> {
    check(params, out)?;
    let frame = LocalFrame::of(cloud)?;
    describe_in_frame(cloud, &frame, params, out)
}

/// GOOD of `cloud` in a given frame (for example one with other eigenvector signs, see
/// [`LocalFrame::from_eigenvectors`]). Same contract as [`describe`].
pub fn describe_in_frame(
    cloud: &Cloud<'_>,
    frame: &LocalFrame,
    params: &GoodParams,
    out: &mut [f32],
) -> Result<GoodSummary, Error> {
    check(params, out)?;
    let n = params.bins;
    let cells = n * n;
    let transform = frame.transform();
    let t = params.threshold_m;

    // Pass 1: the LRF box and the sign vote.
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    let (mut x_pos, mut x_neg, mut y_pos, mut y_neg) = (0usize, 0usize, 0usize, 0usize);
    for p in cloud.points() {
        let q = transform.apply(p.position());
        for axis in 0..3 {
            lo[axis] = lo[axis].min(q[axis]);
            hi[axis] = hi[axis].max(q[axis]);
        }
        x_pos += usize::from(q[0] > t);
        x_neg += usize::from(q[0] < -t);
        y_pos += usize::from(q[1] > t);
        y_neg += usize::from(q[1] < -t);
    }
    let mut largest = f32::NEG_INFINITY;
    for axis in 0..3 {
        largest = largest.max(hi[axis] - lo[axis]);
    }
    if !largest.is_finite() {
        return Err(Error::NonFiniteValue("GOOD bounding box"));
    }
    let side = f64::from(largest) + MARGIN_M;
    let min_lead = (cloud.len() / 10).max(1);
    let flips = |pos: usize, neg: usize| neg > pos && neg - pos >= min_lead;
    let sign: f32 = if flips(x_pos, x_neg) != flips(y_pos, y_neg) {
        -1.0
    } else {
        1.0
    };

    // Pass 2: the three histograms, counted in `out` as integer bit patterns.
    out.fill(f32::from_bits(0));
    let half = side / 2.0;
    let width = side / n as f64;
    let bin = |u: f32| -> Option<usize> {
        let shifted = (f64::from(u) + half) as f32;
        let k = f64::from(shifted) / width;
        // The reference keeps trunc(k) in 0..n, i.e. k in (−1, n): trunc, not floor, so
        // (−1, 0) lands in bin 0. The cast truncates toward zero.
        if k > -1.0 && k < n as f64 {
            Some(k as usize)
        } else {
            None
        }
    };
    for p in cloud.points() {
        let q = transform.apply(p.position());
        let sx = bin(sign * q[0]);
        let sy = bin(sign * q[1]);
        let z = bin(q[2]);
        let planes = [(sy, z), (sx, z), (sx, sy)];
        for (block, (a, b)) in planes.into_iter().enumerate() {
            if let (Some(a), Some(b)) = (a, b)
                && let Some(cell) = out.get_mut(block * cells + a * n + b)
            {
                *cell = f32::from_bits(cell.to_bits().saturating_add(1));
            }
        }
    }

    // Normalise each projection by its own in-grid count; entropy and variance per block.
    let mut entropy = [0.0f32; 3];
    let mut variance = [0.0f32; 3];
    for (block, hist) in out.chunks_exact_mut(cells).enumerate() {
        let total: u64 = hist.iter().map(|c| u64::from(c.to_bits())).sum();
        if total == 0 {
            return Err(Error::DegenerateCloud);
        }
        let total = total as f32;
        for c in hist.iter_mut() {
            *c = c.to_bits() as f32 / total;
        }
        if let (Some(e), Some(v)) = (entropy.get_mut(block), variance.get_mut(block)) {
            *e = entropy_bits(hist);
            *v = index_variance(hist);
        }
    }

    let order = order_projections(&entropy, &variance);
    arrange_blocks(out, cells, order);
    let names = [Projection::YoZ, Projection::XoZ, Projection::XoY];
    Ok(GoodSummary {
        sign: if sign < 0.0 { -1 } else { 1 },
        order: order.map(|i| names[i]),
        grid_side_m: side,
    })
}

/// Validates parameters and the output length.
fn check(params: &GoodParams, out: &[f32]) -> Result<(), Error> {
    check_params(params)?;
    let expected = len(params.bins);
    if out.len() != expected {
        return Err(Error::DimensionMismatch {
            expected,
            got: out.len(),
        });
    }
    Ok(())
}

/// The parameters alone: at least one bin, a finite non-negative threshold.
fn check_params(params: &GoodParams) -> Result<(), Error> {
    if params.bins == 0 {
        return Err(Error::InvalidParameter("GOOD bins must be at least 1"));
    }
    if !(params.threshold_m >= 0.0 && params.threshold_m.is_finite()) {
        return Err(Error::InvalidParameter(
            "GOOD threshold must be finite and non-negative",
        ));
    }
    Ok(())
}

/// GOOD's projection order (§1.9): the index of the largest `entropy` first (the first one
/// on ties), then the other two by increasing `variance` (the earlier one on ties). Also the
/// OrthographicNet view order (`../shared/spec/protocol.md` §4.4, [`crate::geometry::views::ViewOrder`]).
pub(crate) fn order_projections(entropy: &[f32; 3], variance: &[f32; 3]) -> [usize; 3] {
    let mut first = 0usize;
    for (i, e) in entropy.iter().enumerate() {
        if *e > entropy[first] {
            first = i;
        }
    }
    let (a, b) = match first {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    };
    if variance[a] <= variance[b] {
        [first, a, b]
    } else {
        [first, b, a]
    }
}

/// −Σ p·log₂ p over the non-zero bins, accumulated in f32 as the reference does.
pub(crate) fn entropy_bits(hist: &[f32]) -> f32 {
    let mut sum = 0.0f32;
    for &p in hist {
        if p != 0.0 {
            sum += p * libm::log2f(p);
        }
    }
    -sum
}

/// The standalone variant's "variance": of the distribution of the 1-based bin index i with
/// probabilities h_i, μ = Σ i·h_i, σ² = Σ (i − μ)²·h_i (terms in f64, running sum in f32, as
/// the reference's `pow` on floats does).
pub(crate) fn index_variance(hist: &[f32]) -> f32 {
    let mut mean = 0.0f32;
    for (i, &h) in hist.iter().enumerate() {
        mean += (i + 1) as f32 * h;
    }
    let mut var = 0.0f32;
    for (i, &h) in hist.iter().enumerate() {
        let d = f64::from((i + 1) as f32 - mean);
        var = (f64::from(var) + d * d * f64::from(h)) as f32;
    }
    var
}

/// Rearranges the three `cells`-long blocks of `out` (currently YoZ, XoZ, XoY) into `order`.
fn arrange_blocks(out: &mut [f32], cells: usize, order: [usize; 3]) {
    // Every permutation of three blocks is at most two block swaps.
    let mut current = [0usize, 1, 2];
    for (target, want) in order.into_iter().enumerate() {
        if let Some(pos) = current.iter().position(|&b| b == want)
            && pos != target
        {
            swap_blocks(out, cells, target, pos);
            current.swap(target, pos);
        }
    }
}

/// Swaps blocks `i < j` of length `cells`.
fn swap_blocks(out: &mut [f32], cells: usize, i: usize, j: usize) {
    let (i, j) = if i < j { (i, j) } else { (j, i) };
    let (head, tail) = out.split_at_mut(j * cells);
    if let (Some(a), Some(b)) = (
        head.get_mut(i * cells..(i + 1) * cells),
        tail.get_mut(..cells),
    ) {
        a.swap_with_slice(b);
    }
}

/// GOOD as a representation (paper §3.1): 3·bins² values, each projection normalised to
/// sum 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Good {
    params: GoodParams,
}

impl Good {
    /// GOOD with `params`; fails on zero bins or a negative or non-finite threshold.
    pub fn new(params: GoodParams) -> Result<Self, Error> {
        check_params(&params).map(|()| Good { params })
    }

    /// The parameters.
    pub fn params(&self) -> &GoodParams {
        &self.params
    }
}

impl Representation<[Point]> for Good {
    type Error = Error;
    fn name(&self) -> &str {
        "good"
    }
    fn dim(&self) -> usize {
        len(self.params.bins)
    }
    fn describe(&mut self, view: &[Point], out: &mut [f32]) -> Result<(), Error> {
        describe(&Cloud::new(view)?, &self.params, out).map(|_| ())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Point;

    fn describe_vec(points: &[Point], bins: usize) -> Result<([f32; 3 * 25], GoodSummary), Error> {
        let cloud = Cloud::new(points)?;
        let mut out = [0.0f32; 75];
        let s = describe(
            &cloud,
            &GoodParams {
                bins,
                ..GoodParams::default()
            },
            &mut out,
        )?;
        Ok((out, s))
    }

    /// An elongated box-shaped cloud: 0.2 × 0.1 × 0.05 m grid of points.
    fn box_cloud() -> [Point; 60] {
        core::array::from_fn(|i| {
            let (a, b, c) = (i % 5, (i / 5) % 4, i / 20);
            Point::xyz(0.05 * a as f32, 0.033 * b as f32, 0.025 * c as f32 + 1.0)
        })
    }

    #[test]
    fn each_projection_sums_to_one() {
        let (out, s) = describe_vec(&box_cloud(), 5).unwrap();
        for block in out.chunks_exact(25) {
            let sum: f32 = block.iter().sum();
            assert!((sum - 1.0).abs() < 1e-5, "{sum}");
            assert!(block.iter().all(|v| (0.0..=1.0).contains(v)));
        }
        assert!(s.sign == 1 || s.sign == -1);
        // L = largest extent (0.2 m) + 0.02 m.
        assert!((s.grid_side_m - 0.22).abs() < 1e-6, "{}", s.grid_side_m);
    }

    #[test]
    fn validates_parameters_and_length() {
        let pts = box_cloud();
        let cloud = Cloud::new(&pts).unwrap();
        let mut out = [0.0f32; 75];
        let bad_bins = GoodParams {
            bins: 0,
            ..GoodParams::default()
        };
        assert!(matches!(
            describe(&cloud, &bad_bins, &mut out),
            Err(Error::InvalidParameter(_))
        ));
        let bad_t = GoodParams {
            bins: 5,
            threshold_m: f32::NAN,
        };
        assert!(matches!(
            describe(&cloud, &bad_t, &mut out),
            Err(Error::InvalidParameter(_))
        ));
        let nine = GoodParams::default();
        assert_eq!(
            describe(&cloud, &nine, &mut out),
            Err(Error::DimensionMismatch {
                expected: 243,
                got: 75
            })
        );
        assert_eq!(len(9), 243);
        assert_eq!(len(usize::MAX), usize::MAX);
    }

    #[test]
    fn a_single_point_fills_the_centre_cell() {
        let (out, _) = describe_vec(&[Point::xyz(0.3, 0.2, 0.9)], 5).unwrap();
        // L = 0.02 m, the point sits at the origin → coordinate L/2 → bin 2 of 5 on both axes.
        for block in out.chunks_exact(25) {
            assert_eq!(block[2 * 5 + 2], 1.0);
            assert_eq!(block.iter().sum::<f32>(), 1.0);
        }
    }

    #[test]
    fn arrange_blocks_permutes() {
        let base: [f32; 6] = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5];
        for order in [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ] {
            let mut out = base;
            arrange_blocks(&mut out, 2, order);
            for (k, &b) in order.iter().enumerate() {
                assert_eq!(out[2 * k], base[2 * b]);
                assert_eq!(out[2 * k + 1], base[2 * b + 1]);
            }
        }
    }

    #[test]
    fn variance_of_index_distribution() {
        // Mass 1/2 at index 1 and 1/2 at index 3: μ = 2, σ² = 1.
        assert_eq!(index_variance(&[0.5, 0.0, 0.5]), 1.0);
        assert_eq!(entropy_bits(&[0.5, 0.0, 0.5]), 1.0);
        assert_eq!(entropy_bits(&[1.0, 0.0]), 0.0);
    }

    /// The identity frame: X = v0 × v1 = x with v0 = −z, v1 = y.
    fn identity_frame() -> LocalFrame {
        LocalFrame::from_eigenvectors([0.0; 3], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [0.0; 3])
    }

    #[test]
    fn sign_vote_undoes_a_half_turn_about_z() {
        // Eight points at x = −1 cm and two at +1 cm: #neg − #pos = 6 ≥ max(1, ⌊10/10⌋), so
        // Sx = −1; y is inside the dead band, Sy = +1; s = −1 maps (x, y) to (−x, −y). The
        // cloud turned by 180° about Z votes s = +1 and so gets the same descriptor.
        let pts: [Point; 10] = core::array::from_fn(|i| {
            let x = if i < 8 { -0.01 } else { 0.01 };
            Point::xyz(x, 0.0001 * i as f32, 0.002 * (i % 3) as f32)
        });
        let turned = pts.map(|p| Point::xyz(-p.x, -p.y, p.z));
        let params = GoodParams {
            bins: 5,
            ..GoodParams::default()
        };
        let frame = identity_frame();
        let (mut a, mut b) = ([0.0f32; 75], [0.0f32; 75]);
        let cloud = Cloud::new(&pts).unwrap();
        let sa = describe_in_frame(&cloud, &frame, &params, &mut a).unwrap();
        let sb = describe_in_frame(&Cloud::new(&turned).unwrap(), &frame, &params, &mut b).unwrap();
        assert_eq!((sa.sign, sb.sign), (-1, 1));
        assert_eq!(a, b);
        // A dead band wider than the cloud silences the vote.
        let wide = GoodParams {
            bins: 5,
            threshold_m: 0.02,
        };
        let sw = describe_in_frame(&cloud, &frame, &wide, &mut a).unwrap();
        assert_eq!(sw.sign, 1);
    }
}
