//! Points and borrowed point clouds (metres, 8-bit colour), the finite-coordinate check and
//! filter, and the f32 sequential centroid and covariance the reference descriptors use
//! (`../shared/spec/descriptors.md` §1.2, §1.10).

use crate::Error;

/// One point of an object view: position in metres, colour as 8-bit RGB.
///
/// `repr(C)` (16 bytes: x, y, z, r, g, b, one byte of padding) so that C passes views to
/// lense-ffi as arrays of its `lense_point` in place, without a copy into RAM.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[repr(C)]
pub struct Point {
    /// x coordinate in metres.
    pub x: f32,
    /// y coordinate in metres.
    pub y: f32,
    /// z coordinate in metres.
    pub z: f32,
    /// Red, 0–255.
    pub r: u8,
    /// Green, 0–255.
    pub g: u8,
    /// Blue, 0–255.
    pub b: u8,
}

impl Point {
    /// A grey point at (x, y, z) metres.
    pub const fn xyz(x: f32, y: f32, z: f32) -> Self {
        Point {
            x,
            y,
            z,
            r: 128,
            g: 128,
            b: 128,
        }
    }

    /// A coloured point.
    pub const fn xyz_rgb(x: f32, y: f32, z: f32, r: u8, g: u8, b: u8) -> Self {
        Point { x, y, z, r, g, b }
    }

    /// The position as an array `[x, y, z]` in metres.
    pub const fn position(&self) -> [f32; 3] {
        [self.x, self.y, self.z]
    }

    /// True when all three coordinates are finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
}

/// A borrowed, non-empty point cloud whose coordinates are all finite.
///
/// Construct it with [`Cloud::new`], which checks both; every descriptor can then rely on
/// finite input.
#[derive(Debug, Clone, Copy)]
pub struct Cloud<'a> {
    points: &'a [Point],
}

impl<'a> Cloud<'a> {
    /// Wraps `points`, rejecting an empty slice ([`Error::EmptyCloud`]) and the first point
    /// with a non-finite coordinate ([`Error::NonFinitePoint`]).
    pub fn new(points: &'a [Point]) -> Result<Self, Error> {
        if points.is_empty() {
            return Err(Error::EmptyCloud);
        }
        if let Some(index) = points.iter().position(|p| !p.is_finite()) {
            return Err(Error::NonFinitePoint { index });
        }
        Ok(Cloud { points })
    }

    /// The points, in their original order.
    pub fn points(&self) -> &'a [Point] {
        self.points
    }

    /// Number of points (at least 1).
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Always false: a `Cloud` is never empty. Present for API symmetry with slices.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Centroid in metres: x, y and z summed in f32, sequentially in point order, then divided
    /// by the count, exactly as PCL's `compute3DCentroid` does (the GOOD reference values
    /// depend on this rounding).
    pub fn centroid(&self) -> [f32; 3] {
        let mut sum = [0.0f32; 3];
        for p in self.points {
            sum[0] += p.x;
            sum[1] += p.y;
            sum[2] += p.z;
        }
        let n = self.points.len() as f32;
        [sum[0] / n, sum[1] / n, sum[2] / n]
    }

    /// Normalised covariance (1/N)·Σ(p−c)(p−c)ᵀ about `centroid`, in m², accumulated in f32
    /// sequentially as PCL's `computeCovarianceMatrixNormalized` does. Row-major 3×3.
    pub fn covariance(&self, centroid: [f32; 3]) -> [[f32; 3]; 3] {
        let mut c = [[0.0f32; 3]; 3];
        for p in self.points {
            let d = [p.x - centroid[0], p.y - centroid[1], p.z - centroid[2]];
            c[0][0] += d[0] * d[0];
            c[0][1] += d[0] * d[1];
            c[0][2] += d[0] * d[2];
            c[1][1] += d[1] * d[1];
            c[1][2] += d[1] * d[2];
            c[2][2] += d[2] * d[2];
        }
        let n = self.points.len() as f32;
        for row in c.iter_mut() {
            for v in row.iter_mut() {
                *v /= n;
            }
        }
        c[1][0] = c[0][1];
        c[2][0] = c[0][2];
        c[2][1] = c[1][2];
        c
    }

    /// Axis-aligned bounds `(min, max)` in metres.
    pub fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for p in self.points {
            for (axis, v) in p.position().into_iter().enumerate() {
                lo[axis] = lo[axis].min(v);
                hi[axis] = hi[axis].max(v);
            }
        }
        (lo, hi)
    }
}

/// Copies the finite points of `src` into `dst` in order and returns
/// `(kept, dropped)`. Fails with [`Error::BufferTooSmall`] (and writes nothing) when `dst`
/// cannot hold every finite point.
pub fn filter_finite(src: &[Point], dst: &mut [Point]) -> Result<(usize, usize), Error> {
    let kept = src.iter().filter(|p| p.is_finite()).count();
    if kept > dst.len() {
        return Err(Error::BufferTooSmall {
            needed: kept,
            got: dst.len(),
        });
    }
    for (slot, p) in dst.iter_mut().zip(src.iter().filter(|p| p.is_finite())) {
        *slot = *p;
    }
    Ok((kept, src.len() - kept))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_empty_and_non_finite() {
        assert_eq!(Cloud::new(&[]).err(), Some(Error::EmptyCloud));
        let pts = [Point::xyz(0.0, 0.0, 0.0), Point::xyz(f32::NAN, 0.0, 0.0)];
        assert_eq!(
            Cloud::new(&pts).err(),
            Some(Error::NonFinitePoint { index: 1 })
        );
        let pts = [Point::xyz(0.0, f32::INFINITY, 0.0)];
        assert_eq!(
            Cloud::new(&pts).err(),
            Some(Error::NonFinitePoint { index: 0 })
        );
    }

    #[test]
    fn filter_reports_dropped_and_keeps_order() {
        let src = [
            Point::xyz(1.0, 0.0, 0.0),
            Point::xyz(f32::NAN, 0.0, 0.0),
            Point::xyz(2.0, 0.0, f32::NEG_INFINITY),
            Point::xyz(3.0, 0.0, 0.0),
        ];
        let mut dst = [Point::default(); 4];
        assert_eq!(filter_finite(&src, &mut dst), Ok((2, 2)));
        assert_eq!(dst[0].x, 1.0);
        assert_eq!(dst[1].x, 3.0);
        let mut small = [Point::default(); 1];
        assert_eq!(
            filter_finite(&src, &mut small),
            Err(Error::BufferTooSmall { needed: 2, got: 1 })
        );
        assert_eq!(small[0], Point::default());
    }

    #[test]
    fn centroid_covariance_bounds_by_hand() {
        // Four points on a 2 m × 4 m rectangle in z = 1.
        let pts = [
            Point::xyz(0.0, 0.0, 1.0),
            Point::xyz(2.0, 0.0, 1.0),
            Point::xyz(0.0, 4.0, 1.0),
            Point::xyz(2.0, 4.0, 1.0),
        ];
        let cloud = Cloud::new(&pts).unwrap_or_else(|_| unreachable!());
        let c = cloud.centroid();
        assert_eq!(c, [1.0, 2.0, 1.0]);
        let cov = cloud.covariance(c);
        // var x = 1, var y = 4, no covariance, no z spread.
        assert_eq!(cov, [[1.0, 0.0, 0.0], [0.0, 4.0, 0.0], [0.0, 0.0, 0.0]]);
        assert_eq!(cloud.bounds(), ([0.0, 0.0, 1.0], [2.0, 4.0, 1.0]));
    }
}
