//! OrthographicNet views (paper §3.1; `../shared/spec/protocol.md` §4): three virtual orthographic
//! cameras look along the axes of the object's local reference frame ([`LocalFrame::of`], the
//! frame GOOD uses) at the object, and each renders a grey image (depth, or the lab code's
//! point-count "density") and an RGB image of the nearest points.
//!
//! * Frame and sign: points are expressed in the LRF; one sign s (GOOD's vote, `../shared/spec/descriptors.md`
//!   §1.5: dead band 1.5 mm, lead ≥ max(1, ⌊N/10⌋) points) is applied to x and y (§4.3).
//! * Planes and pixel coordinates, as GOOD's histograms (§4.2): [`Plane::YoZ`] has
//!   (row, column) = (s·y, z), [`Plane::XoZ`] (s·x, z), [`Plane::XoY`] (s·x, s·y). Images are
//!   row-major, `row · n + column`.
//! * Grid: a square of side L = (largest side of the LRF box) + `margin_m` (the lab's
//!   adaptive support, default 0.02 m), centred on the box centre rather than the lab's centroid
//!   so that the whole object is always inside. n × n pixels, n = `resolution`
//!   (default 100, the paper's best).
//! * Depth: the YoZ camera sits on the −s·x side, XoZ on −s·y, XoY on +z (§4.7). Nearest point
//!   wins per pixel (ties: the smaller packed RGB, so the result does not depend on point
//!   order). Grey value 255 is the object's nearest depth, 1 its farthest, 0 empty.
//! * Density: per pixel the number of points (of their splats), scaled so the maximum is 255;
//!   occupied pixels are at least 1.
//! * Holes: the paper renders "regardless of how accurate/complete the point cloud is", so
//!   each point is drawn as a square splat of radius r pixels. [`Fill::Auto`] takes r from the
//!   point spacing s = √(box area in pixels / N): r = max(1, ⌈s − ½⌉) (splat side ≥ 2s), capped at n / 10,
//!   which closes the gaps of a randomly or regularly sampled surface.
//!
//! * Order: the buffers always hold the views in the fixed order YoZ, XoZ, XoY ([`PLANES`]).
//!   [`projection_stats`] computes, per view, the statistics of its point-count projection
//!   (one count per point, in the view's own n × n grid) that GOOD's ordering uses (§4.4,
//!   `../shared/spec/descriptors.md` §1.9), and [`ViewOrder::arrange`] turns them into the order a CNN
//!   input is concatenated in: the largest "entropy" first, then the other two by increasing
//!   variance of the bin index. The lab's OrthographicNet projection code takes the number
//!   of occupied cells as the entropy ([`ViewOrder::Occupancy`]), the official GOOD the
//!   Shannon entropy ([`ViewOrder::Entropy`]); the paper says nothing about an order
//!   ([`ViewOrder::Axes`]).
//!
//! No heap: the images and the per-pixel scratch come from the caller, sized by
//! [`ViewParams`].

use crate::descriptor::good::{entropy_bits, index_variance, order_projections};
use crate::geometry::frame::LocalFrame;
use crate::{Cloud, Error};

/// The paper's best view resolution, pixels per side.
pub const DEFAULT_RESOLUTION: usize = 100;

/// The three orthographic planes, in rendering order.
pub const PLANES: [Plane; 3] = [Plane::YoZ, Plane::XoZ, Plane::XoY];

/// Dead band of the sign vote, metres (GOOD, `../shared/spec/descriptors.md` §1.5).
const SIGN_DEAD_BAND_M: f32 = 0.0015;

/// One orthographic plane: the camera looks along the remaining axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plane {
    /// Camera along the X axis (largest variance); pixel (s·y, z).
    YoZ,
    /// Camera along the Y axis; pixel (s·x, z).
    XoZ,
    /// Camera along the Z axis (smallest variance); pixel (s·x, s·y).
    XoY,
}

impl Plane {
    /// The LRF axes of the image rows, the image columns and the viewing direction.
    const fn axes(self) -> (usize, usize, usize) {
        match self {
            Plane::YoZ => (1, 2, 0),
            Plane::XoZ => (0, 2, 1),
            Plane::XoY => (0, 1, 2),
        }
    }

    /// Distance from the camera along the viewing axis of coordinate `w` (grows away from the
    /// camera, which is on the negative side except for XoY's, above the object).
    fn distance(self, w: f32) -> f32 {
        if self == Plane::XoY { -w } else { w }
    }

    /// Position of the plane in [`PLANES`] (and of its images in the buffers).
    pub const fn index(self) -> usize {
        match self {
            Plane::YoZ => 0,
            Plane::XoZ => 1,
            Plane::XoY => 2,
        }
    }
}

/// Statistics of one view's point-count projection: every point counted once in its pixel,
/// the counts divided by the number of points (`../shared/spec/protocol.md` §4.4).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ProjectionStats {
    /// Pixels holding at least one point.
    pub occupied: usize,
    /// Shannon entropy −Σ p·log₂ p of the normalised projection, bits.
    pub entropy_bits: f32,
    /// Variance of the 1-based flattened pixel index i (row-major) under the normalised
    /// projection h: μ = Σ i·h_i, σ² = Σ (i − μ)²·h_i.
    pub variance: f32,
}

/// The order in which the three views are concatenated (`../shared/spec/protocol.md` §4.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ViewOrder {
    /// YoZ, XoZ, XoY: the frame's axis order (the paper names no order).
    Axes,
    /// GOOD's order with the lab's OrthographicNet "entropy" (#occupied / n²)·log₂ n², i.e.
    /// the view with the most occupied pixels first (`../shared/spec/protocol.md` §4.4, S5).
    #[default]
    Occupancy,
    /// GOOD's order with the Shannon entropy of the projection (the official GOOD,
    /// `../shared/spec/descriptors.md` §1.9).
    Entropy,
}

impl ViewOrder {
    /// The planes in concatenation order for the per-view statistics `stats` (in [`PLANES`]
    /// order): the largest entropy first (the earlier plane on ties), then the other two by
    /// increasing variance (the earlier plane on ties).
    pub fn arrange(self, stats: &[ProjectionStats; 3]) -> [Plane; 3] {
        let entropy = match self {
            ViewOrder::Axes => return PLANES,
            ViewOrder::Occupancy => stats.map(|s| s.occupied as f32),
            ViewOrder::Entropy => stats.map(|s| s.entropy_bits),
        };
        let variance = stats.map(|s| s.variance);
        order_projections(&entropy, &variance).map(|i| match i {
            0 => Plane::YoZ,
            1 => Plane::XoZ,
            _ => Plane::XoY,
        })
    }
}

/// What the grey image of each view shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shading {
    /// Distance to the camera of the nearest point (near = bright).
    Depth,
    /// Point count per pixel (the lab code's orthographic projections), max scaled to 255.
    Density,
}

/// How each point is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fill {
    /// Splat radius from the point spacing (see the module docs).
    Auto,
    /// A fixed splat radius in pixels; 0 draws one pixel per point.
    Radius(u8),
}

/// View rendering parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewParams {
    /// Pixels per image side, n ≥ 1.
    pub resolution: usize,
    /// Margin added to the largest LRF box side, metres, > 0 (the lab's 0.02).
    pub margin_m: f32,
    /// Grey image content.
    pub shading: Shading,
    /// Splat size.
    pub fill: Fill,
}

impl Default for ViewParams {
    fn default() -> Self {
        ViewParams {
            resolution: DEFAULT_RESOLUTION,
            margin_m: 0.02,
            shading: Shading::Depth,
            fill: Fill::Auto,
        }
    }
}

impl ViewParams {
    /// Pixels of one image, n².
    pub const fn pixels(&self) -> usize {
        self.resolution.saturating_mul(self.resolution)
    }

    /// Length of the grey buffer: three n × n images.
    pub const fn grey_len(&self) -> usize {
        self.pixels().saturating_mul(3)
    }

    /// Length of the RGB buffer: three n × n images of interleaved r, g, b.
    pub const fn rgb_len(&self) -> usize {
        self.pixels().saturating_mul(9)
    }

    /// Length of the f32 scratch: a depth and a count plane of n² each.
    pub const fn scratch_len(&self) -> usize {
        self.pixels().saturating_mul(2)
    }

    fn check(&self) -> Result<(), Error> {
        if self.resolution == 0 {
            return Err(Error::InvalidParameter(
                "view resolution must be at least 1",
            ));
        }
        if !(self.margin_m > 0.0 && self.margin_m.is_finite()) {
            return Err(Error::InvalidParameter(
                "view margin must be finite and positive",
            ));
        }
        Ok(())
    }
}

/// Caller-provided memory for [`render`].
#[derive(Debug)]
pub struct ViewBuffers<'a> {
    /// [`ViewParams::grey_len`] bytes: the grey images of YoZ, XoZ, XoY.
    pub grey: &'a mut [u8],
    /// [`ViewParams::rgb_len`] bytes: the RGB images of YoZ, XoZ, XoY (r, g, b per pixel,
    /// black where empty).
    pub rgb: &'a mut [u8],
    /// [`ViewParams::scratch_len`] values of working memory; its content on return is
    /// unspecified.
    pub scratch: &'a mut [f32],
}

/// What [`render`] decided, for diagnostics and tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewSummary {
    /// The local reference frame the views were rendered in.
    pub frame: LocalFrame,
    /// The sign s applied to x and y, +1 or −1.
    pub sign: i8,
    /// Side L of the square each image covers, metres.
    pub side_m: f32,
    /// Corner of the pixel grid in signed LRF coordinates (s·x, s·y, z), metres: pixel 0
    /// along an axis starts there.
    pub grid_min: [f32; 3],
    /// Pixels per image side.
    pub resolution: usize,
    /// Splat radius used per view, pixels.
    pub splat_radius: [u8; 3],
}

impl ViewSummary {
    /// Where the sensor-frame point `p` lands in the image of `plane`: (row, column,
    /// distance from the camera in metres). Rows and columns are clamped into the image.
    pub fn locate(&self, plane: Plane, p: [f32; 3]) -> (usize, usize, f32) {
        let local = self.frame.to_local(p);
        let s = f32::from(self.sign);
        let q = [s * local[0], s * local[1], local[2]];
        let (au, av, aw) = plane.axes();
        let cell = self.side_m / self.resolution as f32;
        let max = self.resolution.saturating_sub(1) as f32;
        // `as` saturates and maps NaN to 0; the clamp keeps the box's far edge inside.
        let index = |a: usize| ((q[a] - self.grid_min[a]) / cell).clamp(0.0, max) as usize;
        (index(au), index(av), plane.distance(q[aw]))
    }
}

/// Renders the three views of `cloud` into `buffers`.
///
/// Errors: [`Error::InvalidParameter`] for a zero resolution or a non-positive margin;
/// [`Error::DimensionMismatch`] when a buffer has the wrong length;
/// [`Error::NonFiniteValue`] if the coordinates are too large for f32 arithmetic. A single
/// point, or identical, collinear or flat points, give valid (small) images.
pub fn render(
    cloud: &Cloud<'_>,
    params: &ViewParams,
    buffers: ViewBuffers<'_>,
) -> Result<ViewSummary, Error> {
    params.check()?;
    let expect = |got: usize, expected: usize| {
        if got == expected {
            Ok(())
        } else {
            Err(Error::DimensionMismatch { expected, got })
        }
    };
    expect(buffers.grey.len(), params.grey_len())?;
    expect(buffers.rgb.len(), params.rgb_len())?;
    expect(buffers.scratch.len(), params.scratch_len())?;
    let (mut summary, lo, hi) = layout(cloud, params)?;
    let pixels = params.pixels();
    let cell = summary.side_m / summary.resolution as f32;
    let (depth, count) = buffers.scratch.split_at_mut(pixels);
    let planes = PLANES.iter().zip(buffers.grey.chunks_exact_mut(pixels));
    let planes = planes.zip(buffers.rgb.chunks_exact_mut(3 * pixels));
    for (i, ((&plane, grey), rgb)) in planes.enumerate() {
        let (au, av, aw) = plane.axes();
        let extent = |a: usize| (hi[a] - lo[a]) / cell;
        let (a, b) = (plane.distance(lo[aw]), plane.distance(hi[aw]));
        let (near, far) = (a.min(b), a.max(b));
        let radius = splat_radius(params, cloud.len(), extent(au), extent(av));
        if let Some(r) = summary.splat_radius.get_mut(i) {
            *r = radius;
        }
        draw(cloud, &summary, plane, radius, depth, count, rgb);
        shade(params.shading, near, far, depth, count, grey);
    }
    Ok(summary)
}

/// The point-count statistics of the three views of `cloud` (in [`PLANES`] order, for
/// [`ViewOrder::arrange`]), in the frame and grid [`render`] uses, without rendering;
/// `scratch` is [`ViewParams::scratch_len`] values (as for [`render`]). Errors as [`render`].
pub fn projection_stats(
    cloud: &Cloud<'_>,
    params: &ViewParams,
    scratch: &mut [f32],
) -> Result<[ProjectionStats; 3], Error> {
    params.check()?;
    if scratch.len() != params.scratch_len() {
        return Err(Error::DimensionMismatch {
            expected: params.scratch_len(),
            got: scratch.len(),
        });
    }
    let (summary, _, _) = layout(cloud, params)?;
    let count = scratch.get_mut(..params.pixels()).unwrap_or_default();
    Ok(PLANES.map(|plane| plane_stats(cloud, &summary, plane, count)))
}

/// Counts every point once in its pixel of `plane` (in `count`, n² values) and returns the
/// projection's statistics.
fn plane_stats(
    cloud: &Cloud<'_>,
    summary: &ViewSummary,
    plane: Plane,
    count: &mut [f32],
) -> ProjectionStats {
    count.fill(0.0);
    let n = summary.resolution;
    for p in cloud.points() {
        let (row, col, _) = summary.locate(plane, p.position());
        if let Some(c) = count.get_mut(row * n + col) {
            *c += 1.0;
        }
    }
    let occupied = count.iter().filter(|&&c| c > 0.0).count();
    let total = cloud.len().max(1) as f32;
    count.iter_mut().for_each(|c| *c /= total);
    ProjectionStats {
        occupied,
        entropy_bits: entropy_bits(count),
        variance: index_variance(count),
    }
}

/// The frame, sign and pixel grid of the views of `cloud`, and the LRF box `(lo, hi)` in
/// signed coordinates.
fn layout(
    cloud: &Cloud<'_>,
    params: &ViewParams,
) -> Result<(ViewSummary, [f32; 3], [f32; 3]), Error> {
    let frame = LocalFrame::of(cloud)?;
    let (sign, lo, hi) = sign_and_box(cloud, &frame)?;
    // The box in signed coordinates: a flipped axis maps [lo, hi] to [−hi, −lo].
    let (lo, hi) = if sign < 0.0 {
        ([-hi[0], -hi[1], lo[2]], [-lo[0], -lo[1], hi[2]])
    } else {
        (lo, hi)
    };
    let mut largest = 0.0f32;
    for axis in 0..3 {
        largest = largest.max(hi[axis] - lo[axis]);
    }
    let side = largest + params.margin_m;
    if !side.is_finite() {
        return Err(Error::NonFiniteValue("view coordinates"));
    }
    let centre = [0, 1, 2].map(|a| 0.5 * (lo[a] + hi[a]));
    let summary = ViewSummary {
        frame,
        sign: if sign < 0.0 { -1 } else { 1 },
        side_m: side,
        grid_min: centre.map(|c| c - 0.5 * side),
        resolution: params.resolution,
        splat_radius: [0; 3],
    };
    Ok((summary, lo, hi))
}

/// GOOD's sign vote and the LRF box `(sign, lo, hi)` of the unsigned local coordinates.
fn sign_and_box(cloud: &Cloud<'_>, frame: &LocalFrame) -> Result<(f32, [f32; 3], [f32; 3]), Error> {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    let (mut x_pos, mut x_neg, mut y_pos, mut y_neg) = (0usize, 0usize, 0usize, 0usize);
    for p in cloud.points() {
        let q = frame.to_local(p.position());
        if !q.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFiniteValue("view coordinates"));
        }
        for axis in 0..3 {
            lo[axis] = lo[axis].min(q[axis]);
            hi[axis] = hi[axis].max(q[axis]);
        }
        x_pos += usize::from(q[0] > SIGN_DEAD_BAND_M);
        x_neg += usize::from(q[0] < -SIGN_DEAD_BAND_M);
        y_pos += usize::from(q[1] > SIGN_DEAD_BAND_M);
        y_neg += usize::from(q[1] < -SIGN_DEAD_BAND_M);
    }
    let lead = (cloud.len() / 10).max(1);
    let flips = |pos: usize, neg: usize| neg > pos && neg - pos >= lead;
    let sign = if flips(x_pos, x_neg) != flips(y_pos, y_neg) {
        -1.0
    } else {
        1.0
    };
    Ok((sign, lo, hi))
}

/// Splat radius for a view whose object box spans `eu` × `ev` pixels.
fn splat_radius(params: &ViewParams, points: usize, eu: f32, ev: f32) -> u8 {
    match params.fill {
        Fill::Radius(r) => r,
        Fill::Auto => {
            let spacing = libm::sqrtf(eu.max(1.0) * ev.max(1.0) / points as f32);
            let cap = (params.resolution / 10).min(usize::from(u8::MAX)) as f32;
            // A (2r+1)² splat per point covers at least 4 × the spacing squared: ~98 % of
            // the box for randomly placed points, all of it for a regular sampling.
            // At least 1 (a 3 × 3 dilation, as the lab's 5 × 5 at 224 px): real clouds are
            // never sampled evenly enough for single pixels.
            libm::ceilf(spacing - 0.5).clamp(1.0, cap.max(1.0)) as u8
        }
    }
}

/// Draws one view: depth test with splats of `radius` into `depth`, splat counts into
/// `count`, winner colours into `rgb`. Order-independent: nearest wins, equal depths go to
/// the smaller packed colour.
fn draw(
    cloud: &Cloud<'_>,
    summary: &ViewSummary,
    plane: Plane,
    radius: u8,
    depth: &mut [f32],
    count: &mut [f32],
    rgb: &mut [u8],
) {
    depth.fill(f32::INFINITY);
    count.fill(0.0);
    rgb.fill(0);
    let n = summary.resolution;
    let r = usize::from(radius);
    for p in cloud.points() {
        let (row, col, d) = summary.locate(plane, p.position());
        let key = [p.r, p.g, p.b];
        let (j0, j1) = (col.saturating_sub(r), (col + r + 1).min(n));
        // One splat row at a time, as slices: no per-pixel bounds checks.
        for i in row.saturating_sub(r)..(row + r + 1).min(n) {
            let (a, b) = (i * n + j0, i * n + j1);
            let (Some(dz), Some(c), Some(colours)) = (
                depth.get_mut(a..b),
                count.get_mut(a..b),
                rgb.get_mut(3 * a..3 * b),
            ) else {
                continue;
            };
            for ((dz, c), colour) in dz.iter_mut().zip(c).zip(colours.chunks_exact_mut(3)) {
                *c += 1.0;
                if d < *dz || (d == *dz && key < [colour[0], colour[1], colour[2]]) {
                    *dz = d;
                    colour.copy_from_slice(&key);
                }
            }
        }
    }
}

/// Writes the grey image from the depth and count planes.
fn shade(shading: Shading, near: f32, far: f32, depth: &[f32], count: &[f32], grey: &mut [u8]) {
    match shading {
        Shading::Depth => {
            let extent = far - near;
            for (g, &d) in grey.iter_mut().zip(depth) {
                *g = if d.is_finite() {
                    let t = if extent > 0.0 {
                        ((d - near) / extent).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    255 - libm::roundf(254.0 * t) as u8
                } else {
                    0
                };
            }
        }
        Shading::Density => {
            let max = count.iter().fold(0.0f32, |m, &c| m.max(c));
            for (g, &c) in grey.iter_mut().zip(count) {
                *g = if c > 0.0 {
                    libm::roundf(255.0 * c / max).max(1.0) as u8
                } else {
                    0
                };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Point;

    /// Deterministic uniform numbers in [0, 1).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    /// Points filling a solid box of the given sides, centred at (1, 2, 3), coloured by octant.
    fn cuboid(n: usize, sides: [f32; 3], seed: u64) -> [Point; 4000] {
        let mut rng = Lcg(seed);
        let mut pts = [Point::default(); 4000];
        for p in pts.iter_mut().take(n) {
            let q = sides.map(|s| (rng.next() - 0.5) * s);
            let c = |v: f32| if v > 0.0 { 200 } else { 50 };
            *p = Point::xyz_rgb(
                1.0 + q[0],
                2.0 + q[1],
                3.0 + q[2],
                c(q[0]),
                c(q[1]),
                c(q[2]),
            );
        }
        pts
    }

    struct Out {
        grey: [u8; 3 * 2500],
        rgb: [u8; 9 * 2500],
        scratch: [f32; 2 * 2500],
    }

    fn render50(cloud: &Cloud<'_>, shading: Shading, fill: Fill) -> (Out, ViewSummary) {
        let params = ViewParams {
            resolution: 50,
            shading,
            fill,
            ..ViewParams::default()
        };
        let mut o = Out {
            grey: [0; 7500],
            rgb: [0; 22500],
            scratch: [0.0; 5000],
        };
        let buffers = ViewBuffers {
            grey: &mut o.grey,
            rgb: &mut o.rgb,
            scratch: &mut o.scratch,
        };
        let s = render(cloud, &params, buffers).unwrap();
        (o, s)
    }

    fn stats50(cloud: &Cloud<'_>) -> [ProjectionStats; 3] {
        let params = ViewParams {
            resolution: 50,
            ..ViewParams::default()
        };
        projection_stats(cloud, &params, &mut [0.0; 5000]).unwrap()
    }

    /// (rows, columns) spanned by the non-empty pixels of view `v`.
    fn span(grey: &[u8], v: usize) -> (usize, usize) {
        let img = &grey[v * 2500..(v + 1) * 2500];
        let (mut r0, mut r1, mut c0, mut c1) = (50, 0, 50, 0);
        for (i, &g) in img.iter().enumerate() {
            if g > 0 {
                let (r, c) = (i / 50, i % 50);
                (r0, r1, c0, c1) = (r0.min(r), r1.max(r), c0.min(c), c1.max(c));
            }
        }
        (r1 + 1 - r0, c1 + 1 - c0)
    }

    #[test]
    fn views_look_along_the_three_axes() {
        // Sensor axes y, x, z carry 0.20, 0.10, 0.04 m: the LRF X is the sensor y axis.
        let pts = cuboid(4000, [0.10, 0.20, 0.04], 1);
        let cloud = Cloud::new(&pts).unwrap();
        let (o, s) = render50(&cloud, Shading::Depth, Fill::Radius(0));
        assert!((s.side_m - 0.22).abs() < 0.002, "side {}", s.side_m);
        let px = |m: f32| m / s.side_m * 50.0;
        // YoZ: rows along Y (0.10 m), columns along Z (0.04 m); XoZ: X × Z; XoY: X × Y.
        let expected = [
            (px(0.10), px(0.04)),
            (px(0.20), px(0.04)),
            (px(0.20), px(0.10)),
        ];
        for (v, (rows, cols)) in expected.into_iter().enumerate() {
            let (r, c) = span(&o.grey, v);
            assert!(
                (r as f32 - rows).abs() <= 1.5,
                "view {v}: {r} rows, expected {rows}"
            );
            assert!(
                (c as f32 - cols).abs() <= 1.5,
                "view {v}: {c} columns, expected {cols}"
            );
        }
    }

    #[test]
    fn views_are_ordered_by_entropy_then_variance() {
        // LRF X, Y, Z carry 0.20, 0.10, 0.04 m. The XoY view (0.20 × 0.10) covers the most
        // pixels; of the other two, YoZ has rows along Y (0.10 m) and XoZ rows along X
        // (0.20 m), so the flattened row-major index varies less in YoZ.
        let pts = cuboid(4000, [0.10, 0.20, 0.04], 1);
        let cloud = Cloud::new(&pts).unwrap();
        let stats = stats50(&cloud);
        let [yoz, xoz, xoy] = stats;
        assert!(
            xoy.occupied > xoz.occupied && xoz.occupied > yoz.occupied,
            "{stats:?}"
        );
        assert!(xoy.entropy_bits > xoz.entropy_bits && xoz.entropy_bits > yoz.entropy_bits);
        assert!(yoz.variance < xoz.variance, "{stats:?}");
        let expected = [Plane::XoY, Plane::YoZ, Plane::XoZ];
        assert_eq!(ViewOrder::Occupancy.arrange(&stats), expected);
        assert_eq!(ViewOrder::Entropy.arrange(&stats), expected);
        assert_eq!(ViewOrder::Axes.arrange(&stats), PLANES);
        // Every point is counted once: a pixel holds at most all of them.
        assert!(xoy.occupied <= 4000 && xoy.entropy_bits <= libm::log2f(4000.0));
        let params = ViewParams {
            resolution: 50,
            ..ViewParams::default()
        };
        let mut scratch = [0.0f32; 5000];
        assert_eq!(
            projection_stats(&cloud, &params, &mut scratch[..4999]),
            Err(Error::DimensionMismatch {
                expected: 5000,
                got: 4999
            })
        );
    }

    #[test]
    fn projection_stats_of_points_in_known_pixels() {
        // Three points on the LRF X axis, two of them in one pixel of every view: two
        // occupied pixels per view with probabilities 2/3 and 1/3.
        let pts = [
            Point::xyz(-0.1, 0.0, 0.0),
            Point::xyz(-0.1, 0.0, 0.0),
            Point::xyz(0.1, 0.0, 0.0),
        ];
        let cloud = Cloud::new(&pts).unwrap();
        let stats = stats50(&cloud);
        let h = -(2.0 / 3.0 * libm::log2f(2.0 / 3.0) + 1.0 / 3.0 * libm::log2f(1.0 / 3.0));
        // YoZ sees all points in one pixel (they differ only in x).
        assert_eq!(stats[0].occupied, 1);
        assert_eq!(stats[0].entropy_bits, 0.0);
        assert_eq!(stats[0].variance, 0.0);
        for st in &stats[1..] {
            assert_eq!(st.occupied, 2);
            assert!((st.entropy_bits - h).abs() < 1e-6, "{st:?}");
        }
        // The two pixels of XoZ and of XoY are rows apart (rows along x) in one column:
        // the same spread, so the tie goes to XoZ.
        assert!(stats[1].variance > 0.0);
        assert_eq!(stats[1].variance, stats[2].variance);
        assert_eq!(ViewOrder::Entropy.arrange(&stats)[0], Plane::XoZ);
        assert_eq!(ViewOrder::Occupancy.arrange(&stats)[0], Plane::XoZ);
    }

    #[test]
    fn view_order_rules_and_ties() {
        let st = |occupied: usize, entropy_bits: f32, variance: f32| ProjectionStats {
            occupied,
            entropy_bits,
            variance,
        };
        // Occupancy and Shannon entropy disagree: YoZ has more pixels, XoY more entropy.
        let stats = [st(300, 5.0, 9.0), st(200, 4.0, 1.0), st(250, 6.0, 4.0)];
        assert_eq!(
            ViewOrder::Occupancy.arrange(&stats),
            [Plane::YoZ, Plane::XoZ, Plane::XoY]
        );
        assert_eq!(
            ViewOrder::Entropy.arrange(&stats),
            [Plane::XoY, Plane::XoZ, Plane::YoZ]
        );
        // Ties: the earlier plane first, for the entropy and for the variance.
        let ties = [st(100, 3.0, 2.0), st(100, 3.0, 2.0), st(100, 3.0, 2.0)];
        for order in [ViewOrder::Occupancy, ViewOrder::Entropy] {
            assert_eq!(order.arrange(&ties), PLANES);
        }
        assert_eq!(PLANES.map(Plane::index), [0, 1, 2]);
    }

    #[test]
    fn nearest_point_wins_and_depth_is_bright_near() {
        // A flat spread in x–y so the LRF is the sensor frame up to signs; two extra points
        // share one pixel of the XoY view at different heights.
        let mut pts = [Point::default(); 402];
        let mut rng = Lcg(7);
        for p in pts.iter_mut().take(400) {
            *p = Point::xyz((rng.next() - 0.5) * 0.3, (rng.next() - 0.5) * 0.1, 0.0);
        }
        pts[400] = Point::xyz_rgb(0.0, 0.0, 0.01, 255, 0, 0);
        pts[401] = Point::xyz_rgb(0.0, 0.0, -0.01, 0, 0, 255);
        let cloud = Cloud::new(&pts).unwrap();
        let (o, s) = render50(&cloud, Shading::Depth, Fill::Radius(0));
        let frame = s.frame;
        // The camera of XoY is on the +z side of the LRF: the winner is the point with the
        // larger local z.
        let z_red = frame.to_local(pts[400].position())[2];
        let winner = if z_red > 0.0 {
            [255, 0, 0]
        } else {
            [0, 0, 255]
        };
        let (row, col, _) = s.locate(Plane::XoY, pts[400].position());
        let (row2, col2, _) = s.locate(Plane::XoY, pts[401].position());
        assert_eq!(
            (row, col),
            (row2, col2),
            "both extra points share one pixel"
        );
        let px = 2 * 2500 + row * 50 + col;
        assert_eq!(o.rgb[3 * px..3 * px + 3], winner);
        // Both extra points are the extremes in local z: the winner is the nearest, 255.
        assert_eq!(o.grey[px], 255);
    }

    #[test]
    fn rendering_does_not_depend_on_point_order() {
        let pts = cuboid(3000, [0.12, 0.07, 0.03], 3);
        let mut rev = [Point::default(); 3000];
        for (r, p) in rev.iter_mut().zip(pts[..3000].iter().rev()) {
            *r = *p;
        }
        for shading in [Shading::Depth, Shading::Density] {
            let (a, _) = render50(&Cloud::new(&pts[..3000]).unwrap(), shading, Fill::Auto);
            let (b, _) = render50(&Cloud::new(&rev).unwrap(), shading, Fill::Auto);
            let grey_diff = a.grey.iter().zip(&b.grey).filter(|(x, y)| x != y).count();
            let rgb_diff = a.rgb.iter().zip(&b.rgb).filter(|(x, y)| x != y).count();
            // f32 centroid sums depend on the order by an ulp, which may move a boundary
            // point into a neighbouring pixel; allow at most 0.5 % of the pixels.
            assert!(
                grey_diff <= 37 && rgb_diff <= 3 * 37,
                "{shading:?}: {grey_diff} {rgb_diff}"
            );
        }
    }

    #[test]
    fn splats_close_the_holes_of_a_sparse_cloud() {
        let pts = cuboid(500, [0.2, 0.15, 0.0], 5);
        let cloud = Cloud::new(&pts[..500]).unwrap();
        // XoY sees the whole 0.20 × 0.15 plate; count the filled pixels inside the box that
        // the points themselves (one pixel each) span.
        let (sparse, _) = render50(&cloud, Shading::Depth, Fill::Radius(0));
        let (solid, s) = render50(&cloud, Shading::Depth, Fill::Auto);
        let img = |o: &Out| -> [u8; 2500] { o.grey[5000..].try_into().unwrap() };
        let (sparse, solid) = (img(&sparse), img(&solid));
        let occupied = |i: usize| {
            sparse[i / 50 * 50..i / 50 * 50 + 50].iter().any(|&g| g > 0)
                && (0..50).any(|r| sparse[r * 50 + i % 50] > 0)
        };
        let inside: [bool; 2500] = core::array::from_fn(occupied);
        let fill = |img: &[u8; 2500]| {
            let n = inside.iter().filter(|&&b| b).count() as f32;
            img.iter()
                .zip(&inside)
                .filter(|&(&g, &b)| b && g > 0)
                .count() as f32
                / n
        };
        assert!(s.splat_radius[2] >= 1, "{:?}", s.splat_radius);
        assert!(fill(&sparse) < 0.4, "{}", fill(&sparse));
        assert!(fill(&solid) > 0.98, "{}", fill(&solid));
    }

    #[test]
    fn density_counts_points_scaled_to_255() {
        // 30 copies of one point and 10 of another: counts 30 and 10 → 255 and 85.
        let mut pts = [Point::xyz(0.0, 0.0, 0.0); 40];
        for p in pts.iter_mut().skip(30) {
            *p = Point::xyz(0.1, 0.0, 0.0);
        }
        let (o, _) = render50(
            &Cloud::new(&pts).unwrap(),
            Shading::Density,
            Fill::Radius(0),
        );
        let mut values: [u8; 2500] = o.grey[2500..5000].try_into().unwrap();
        values.sort_unstable();
        assert_eq!(values[2499], 255);
        assert_eq!(values[2498], 85);
        assert_eq!(values[2497], 0);
    }

    #[test]
    fn rejects_bad_parameters_and_buffers() {
        let pts = [Point::xyz(0.0, 0.0, 0.0), Point::xyz(0.1, 0.0, 0.0)];
        let cloud = Cloud::new(&pts).unwrap();
        let (mut g, mut c, mut s) = ([0u8; 27], [0u8; 81], [0f32; 18]);
        let mut run = |params: ViewParams, gl: usize| {
            let b = ViewBuffers {
                grey: &mut g[..gl],
                rgb: &mut c,
                scratch: &mut s,
            };
            render(&cloud, &params, b).err()
        };
        let p3 = ViewParams {
            resolution: 3,
            ..ViewParams::default()
        };
        assert_eq!(run(p3, 27), None);
        assert_eq!(
            run(p3, 26),
            Some(Error::DimensionMismatch {
                expected: 27,
                got: 26
            })
        );
        let zero = ViewParams {
            resolution: 0,
            ..p3
        };
        assert!(matches!(run(zero, 0), Some(Error::InvalidParameter(_))));
        let no_margin = ViewParams {
            margin_m: 0.0,
            ..p3
        };
        assert!(matches!(
            run(no_margin, 27),
            Some(Error::InvalidParameter(_))
        ));
        let huge = [Point::xyz(-3e38, 0.0, 0.0), Point::xyz(3e38, 1e38, 0.0)];
        let huge = Cloud::new(&huge).unwrap();
        let b = ViewBuffers {
            grey: &mut g,
            rgb: &mut c,
            scratch: &mut s,
        };
        assert!(matches!(
            render(&huge, &p3, b),
            Err(Error::NonFiniteValue(_))
        ));
    }
}
