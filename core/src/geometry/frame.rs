//! The local reference frame of an object view by PCA, as GOOD defines it
//! (`../shared/spec/descriptors.md` §1.2): origin at the f32 centroid, axes X = v0 × v1, Y = v1,
//! Z = X × Y (= −v0) from the covariance eigenvectors v0, v1, v2 (eigenvalues ascending).
//!
//! The eigenvectors come from [`crate::geometry::eigen`], a port of Eigen's 3×3 solver, so their signs
//! are Eigen's and the frame equals the one the GOOD reference code builds (§1.4). The frame
//! is a deterministic function of the points in their given order; it is not covariant under
//! rotations of the cloud because each eigenvector's sign is whatever the solver returns
//! (see [`crate::geometry::eigen`] for that rule). [`LocalFrame::from_eigenvectors`] builds the frame
//! for any other choice of signs.

use crate::geometry::eigen::symmetric_eigen3;
use crate::{Cloud, Error};

/// A right-handed orthonormal frame: `axes[0..3]` are X, Y, Z as unit vectors in the
/// sensor frame (metres), `origin` the centroid. `to_local(p) = R·(p − origin)` with the
/// rows of R being the axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    /// Origin (the cloud's centroid), metres, sensor frame.
    pub origin: [f32; 3],
    /// X, Y, Z axes (rows of the rotation), unit length.
    pub axes: [[f32; 3]; 3],
    /// Covariance eigenvalues ascending λ0 ≤ λ1 ≤ λ2, m².
    pub eigenvalues: [f32; 3],
}

/// The sensor → local transform `[R | t]` as three rows of four, with t = −R·origin, and the
/// point mapping PCL's `transformPointCloud` performs with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalTransform {
    /// Rows `[Rᵢ₀, Rᵢ₁, Rᵢ₂, tᵢ]`.
    pub rows: [[f32; 4]; 3],
}

impl LocalTransform {
    /// `R·p + t`, each coordinate summed as PCL's SSE transform does:
    /// Rᵢ₀x + (Rᵢ₁y + (Rᵢ₂z + tᵢ)). (Equal to R·(p − origin) up to f32 rounding; the GOOD
    /// reference values depend on this exact rounding.)
    pub fn apply(&self, p: [f32; 3]) -> [f32; 3] {
        self.rows
            .map(|r| r[0] * p[0] + (r[1] * p[1] + (r[2] * p[2] + r[3])))
    }
}

/// a × b with Eigen's component formula.
fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// a · b summed as Eigen sums three products: a₀b₀ + (a₁b₁ + a₂b₂).
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + (a[1] * b[1] + a[2] * b[2])
}

impl LocalFrame {
    /// The GOOD frame of `cloud`: centroid and covariance in f32 (PCL's sequential sums),
    /// Eigen's eigenvectors, GOOD's axis rule.
    ///
    /// Fails with [`Error::NonFiniteValue`] if the covariance overflows f32 (coordinates
    /// beyond ~1e19 m). Degenerate clouds (one point, identical, collinear or flat points) get
    /// a valid frame: the solver's eigenvectors of a singular covariance.
    pub fn of(cloud: &Cloud<'_>) -> Result<Self, Error> {
        let origin = cloud.centroid();
        if origin.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFiniteValue("centroid"));
        }
        let eig = symmetric_eigen3(&cloud.covariance(origin))?;
        Ok(Self::from_eigenvectors(
            origin,
            eig.vectors[0],
            eig.vectors[1],
            eig.values,
        ))
    }

    /// GOOD's axis rule applied to given eigenvectors: X = v0 × v1, Y = v1, Z = X × Y.
    /// `v0`, `v1` are the unit eigenvectors of the smallest and middle eigenvalue; pass
    /// negated vectors to get the frame another solver's signs would give.
    pub fn from_eigenvectors(
        origin: [f32; 3],
        v0: [f32; 3],
        v1: [f32; 3],
        eigenvalues: [f32; 3],
    ) -> Self {
        let x = cross(v0, v1);
        let z = cross(x, v1);
        LocalFrame {
            origin,
            axes: [x, v1, z],
            eigenvalues,
        }
    }

    /// The 3×4 transform `[R | t]` GOOD builds: R's rows are the axes and
    /// t = −R·origin (f32, Eigen's summation order).
    pub fn transform(&self) -> LocalTransform {
        let row = |i: usize| {
            let a = self.axes[i];
            [a[0], a[1], a[2], -dot(a, self.origin)]
        };
        LocalTransform {
            rows: [row(0), row(1), row(2)],
        }
    }

    /// `p` expressed in this frame, metres (see [`LocalTransform::apply`]).
    pub fn to_local(&self, p: [f32; 3]) -> [f32; 3] {
        self.transform().apply(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Point;

    fn cloud_of(points: &[Point]) -> Cloud<'_> {
        Cloud::new(points).unwrap()
    }

    #[test]
    fn axes_follow_the_spread_and_are_right_handed() {
        // Spread 4 along x, 2 along z, 1 along y (sensor frame).
        let mut pts = [Point::default(); 8];
        for (i, p) in pts.iter_mut().enumerate() {
            let sx = if i & 1 == 0 { 2.0 } else { -2.0 };
            let sy = if i & 2 == 0 { 0.5 } else { -0.5 };
            let sz = if i & 4 == 0 { 1.0 } else { -1.0 };
            *p = Point::xyz(1.0 + sx, 2.0 + sy, 3.0 + sz);
        }
        let f = LocalFrame::of(&cloud_of(&pts)).unwrap();
        assert_eq!(f.origin, [1.0, 2.0, 3.0]);
        assert!(f.eigenvalues[0] <= f.eigenvalues[1] && f.eigenvalues[1] <= f.eigenvalues[2]);
        // X is the largest spread (±x), Y the middle (±z), Z the smallest (±y).
        assert!((f.axes[0][0].abs() - 1.0).abs() < 1e-6);
        assert!((f.axes[1][2].abs() - 1.0).abs() < 1e-6);
        assert!((f.axes[2][1].abs() - 1.0).abs() < 1e-6);
        let handed = dot(cross(f.axes[0], f.axes[1]), f.axes[2]);
        assert!((handed - 1.0).abs() < 1e-6);
        assert_eq!(f.to_local([1.0, 2.0, 3.0]), [0.0, 0.0, 0.0]);
        let q = f.to_local([3.0, 2.0, 3.0]);
        assert!((q[0].abs() - 2.0).abs() < 1e-6 && q[1].abs() < 1e-6 && q[2].abs() < 1e-6);
    }

    #[test]
    fn from_eigenvectors_applies_the_axis_rule() {
        let f = LocalFrame::from_eigenvectors(
            [0.0; 3],
            [0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0],
            [1.0, 2.0, 3.0],
        );
        // X = v0 × v1 = z × y = −x; Y = y; Z = X × Y = −z = −v0.
        assert_eq!(
            f.axes,
            [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]
        );
        let t = LocalFrame {
            origin: [1.0, 2.0, 3.0],
            ..f
        }
        .transform();
        assert_eq!(t.rows[0][3], 1.0);
        assert_eq!(t.rows[1][3], -2.0);
        assert_eq!(t.rows[2][3], 3.0);
    }

    /// The eigenvector signs are Eigen's (see [`crate::geometry::eigen`]): pinned here on one cloud so
    /// that a change of the sign rule fails, and identical on every call.
    #[test]
    fn sign_rule_is_pinned_and_deterministic() {
        let pts = [
            Point::xyz(0.0, 0.0, 0.0),
            Point::xyz(0.3, 0.1, 0.0),
            Point::xyz(0.1, 0.2, 0.05),
            Point::xyz(-0.2, 0.05, 0.02),
            Point::xyz(0.05, -0.1, -0.03),
        ];
        let f = LocalFrame::of(&cloud_of(&pts)).unwrap();
        let want = [
            [0.9671893, 0.2540124, 0.004759036],
            [-0.24596636, 0.93153447, 0.26785102],
            [0.06360427, -0.26023322, 0.96344864],
        ];
        for (got, want) in f.axes.iter().flatten().zip(want.iter().flatten()) {
            assert!((got - want).abs() < 1e-6, "{:?}", f.axes);
        }
        let again = LocalFrame::of(&cloud_of(&pts)).unwrap();
        assert_eq!(
            f.axes.map(|a| a.map(f32::to_bits)),
            again.axes.map(|a| a.map(f32::to_bits))
        );
        // The same points, copied elsewhere in memory: the same frame, bit for bit.
        let copy = pts;
        assert_eq!(LocalFrame::of(&cloud_of(&copy)).unwrap(), f);
    }

    #[test]
    fn degenerate_clouds_get_a_frame() {
        let one = [Point::xyz(0.5, -0.25, 1.0)];
        let f = LocalFrame::of(&cloud_of(&one)).unwrap();
        assert_eq!(f.eigenvalues, [0.0; 3]);
        assert_eq!(f.to_local([0.5, -0.25, 1.0]), [0.0; 3]);
        let line: [Point; 3] = core::array::from_fn(|i| Point::xyz(i as f32, 0.0, 0.0));
        assert!(LocalFrame::of(&cloud_of(&line)).is_ok());
        let huge = [Point::xyz(3e38, 0.0, 0.0), Point::xyz(-3e38, 0.0, 0.0)];
        assert!(LocalFrame::of(&cloud_of(&huge)).is_err());
    }
}
