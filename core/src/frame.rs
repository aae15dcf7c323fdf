//! The local reference frame of an object view by PCA, as GOOD defines it
//! (spec `descriptors.md` §1.2): origin at the f32 centroid, axes X = v0 × v1, Y = v1,
//! Z = X × Y from the covariance eigenvectors v0, v1, v2 (eigenvalues ascending).

use crate::{Cloud, Error};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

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

impl LocalFrame {
    /// The GOOD frame of `cloud`.
    pub fn of(cloud: &Cloud<'_>) -> Result<Self, Error> {
        let origin = cloud.centroid();
        let c = cloud.covariance(origin);
        let m = Matrix3::from_fn(|i, j| c[i][j]);
        let eig = SymmetricEigen::new(m);
        let mut order = [0usize, 1, 2];
        order.sort_unstable_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let v0: Vector3<f32> = eig.eigenvectors.column(order[0]).into();
        let v1: Vector3<f32> = eig.eigenvectors.column(order[1]).into();
        let x = v0.cross(&v1);
        let y = v1;
        let z = x.cross(&y);
        Ok(LocalFrame {
            origin,
            axes: [[x[0], x[1], x[2]], [y[0], y[1], y[2]], [z[0], z[1], z[2]]],
            eigenvalues: [
                eig.eigenvalues[order[0]],
                eig.eigenvalues[order[1]],
                eig.eigenvalues[order[2]],
            ],
        })
    }

    /// `p` expressed in this frame, metres.
    pub fn to_local(&self, p: [f32; 3]) -> [f32; 3] {
        let d = [p[0] - self.origin[0], p[1] - self.origin[1], p[2] - self.origin[2]];
        let row = |a: &[f32; 3]| a[0] * d[0] + a[1] * d[1] + a[2] * d[2];
        [row(&self.axes[0]), row(&self.axes[1]), row(&self.axes[2])]
    }
}
