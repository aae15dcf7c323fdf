//! Surface normals by radius search with PCL 1.13 `NormalEstimation`'s semantics (spec
//! `../shared/spec/descriptors.md` §5), the input of VFH and GRSD.
//!
//! For every point p: the neighbours are the points whose f32 squared distance to p is
//! strictly below (r²) rounded to f32 (p itself included); fewer than 3 → invalid normal.
//! Otherwise the covariance of the neighbourhood is accumulated shifted by p (PCL shifts
//! by the first, i.e. nearest, neighbour: p itself) — here in f64, so the sums are at least
//! as accurate as PCL's f32 ones — then rounded to f32 and solved with a port of PCL's
//! closed-form `eigen33`: the normal is the eigenvector of the smallest eigenvalue λ0,
//! the curvature |λ0 / trace|, and the normal is flipped if (viewpoint − p)·n < 0.
//! A neighbourhood with no defined direction (all neighbours identical) gives an invalid
//! normal where PCL would produce NaN components.
//!
//! The neighbours come from a [`Grid`] with cells of side r; cells
//! that lie wholly inside the ball contribute their precomputed moments at once, so dense
//! clusters (many identical points) cost one step per cell rather than per point. The
//! points are queried in grid order through one [`Grid::queries`] run, which gathers each
//! cell's neighbourhood once for all the cell's points (the same neighbours in the same
//! order as one query at a time, so the same normals to the bit).

use crate::geometry::spatial::{Cell, Grid, Hit, Slot};
use crate::{Cloud, Error};

/// Normal-estimation parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalParams {
    /// Search radius in metres. A double, like PCL's `setRadiusSearch`: the neighbour test
    /// uses (r·r in f64) rounded to f32, which for r = 0.05 differs from an f32 square.
    pub radius_m: f64,
    /// The viewpoint normals are flipped towards (the PCD `VIEWPOINT` origin), metres.
    pub viewpoint: [f32; 3],
}

impl Default for NormalParams {
    /// 0.03 m radius (the authors' experiments, spec §1.11), viewpoint at the origin.
    fn default() -> Self {
        NormalParams {
            radius_m: 0.03,
            viewpoint: [0.0; 3],
        }
    }
}

/// A unit surface normal and the surface variation ("curvature") λ0/(λ0+λ1+λ2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normal {
    /// Unit normal, or NaN components when invalid.
    pub n: [f32; 3],
    /// Curvature in [0, 1/3], NaN when invalid.
    pub curvature: f32,
}

impl Normal {
    /// The invalid normal (too few neighbours or no defined direction), as PCL writes it.
    pub const INVALID: Normal = Normal {
        n: [f32::NAN; 3],
        curvature: f32::NAN,
    };

    /// True when all three components are finite.
    pub fn is_valid(&self) -> bool {
        self.n.iter().all(|v| v.is_finite())
    }
}

impl Default for Normal {
    fn default() -> Self {
        Normal::INVALID
    }
}

/// Length of each of the two scratch slices ([`Slot`]s and [`Cell`]s) [`estimate`] needs
/// for a cloud of `n_points` points.
pub const fn scratch_len(n_points: usize) -> usize {
    crate::geometry::spatial::scratch_len(n_points)
}

/// PCL's squared search radius: r·r in f64, rounded to f32.
pub(crate) fn radius_sq_f32(radius_m: f64) -> Result<f32, Error> {
    let sq = (radius_m * radius_m) as f32;
    if radius_m.is_finite() && radius_m > 0.0 && sq.is_finite() && sq > 0.0 {
        Ok(sq)
    } else {
        Err(Error::InvalidParameter(
            "search radius must be finite and positive",
        ))
    }
}

/// Estimates one normal per point of `cloud` into `out` (at least `cloud.len()` long),
/// using `slots` and `cells` (each [`scratch_len`]`(n)` long) as working memory. Returns
/// the number of valid normals; invalid ones are [`Normal::INVALID`].
pub fn estimate(
    cloud: &Cloud<'_>,
    params: &NormalParams,
    slots: &mut [Slot],
    cells: &mut [Cell],
    out: &mut [Normal],
) -> Result<usize, Error> {
    let radius_sq = radius_sq_f32(params.radius_m)?;
    let n = cloud.len();
    if out.len() < n {
        return Err(Error::BufferTooSmall {
            needed: n,
            got: out.len(),
        });
    }
    let grid = Grid::build(cloud.points(), params.radius_m as f32, slots, cells)?;
    // The points in grid order, so that consecutive queries share their rows of cells.
    let mut queries = grid.queries();
    let mut valid = 0;
    for point in grid.slots() {
        let q = point.pos();
        let mut acc = Moments::default();
        queries.for_each_within(q, radius_sq, true, |hit| match hit {
            Hit::Point { pos, .. } => acc.add_point(pos, q),
            Hit::Cell(c) => acc.add_cell(c, q),
        });
        let normal = acc.normal(q, params.viewpoint);
        valid += usize::from(normal.is_valid());
        if let Some(slot) = out.get_mut(point.index() as usize) {
            *slot = normal;
        }
    }
    Ok(valid)
}

/// Neighbourhood sums shifted by the query point: count, Σd, Σddᵀ (xx xy xz yy yz zz).
#[derive(Debug, Default)]
struct Moments {
    count: u64,
    sum: [f64; 3],
    sq: [f64; 6],
}

impl Moments {
    fn add_point(&mut self, p: [f32; 3], k: [f32; 3]) {
        let d: [f64; 3] = core::array::from_fn(|a| f64::from(p[a]) - f64::from(k[a]));
        self.count += 1;
        for (acc, v) in self.sum.iter_mut().zip(d) {
            *acc += v;
        }
        for (acc, v) in self
            .sq
            .iter_mut()
            .zip(crate::geometry::spatial::upper_outer(d))
        {
            *acc += v;
        }
    }

    /// Adds a whole cell: its moments about its origin o, moved to the shift k with
    /// Σ(p−k)(p−k)ᵀ = Σ(p−o)(p−o)ᵀ + e·Σ(p−o)ᵀ + Σ(p−o)·eᵀ + m·e·eᵀ, e = o − k.
    fn add_cell(&mut self, c: &Cell, k: [f32; 3]) {
        let o = c.origin();
        let e: [f64; 3] = core::array::from_fn(|a| f64::from(o[a]) - f64::from(k[a]));
        let m = c.len() as f64;
        let s = c.sum();
        let q = c.second_moments();
        self.count += c.len() as u64;
        for a in 0..3 {
            self.sum[a] += s[a] + m * e[a];
        }
        let pairs = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
        for ((acc, (i, j)), qv) in self.sq.iter_mut().zip(pairs).zip(q) {
            *acc += qv + e[i] * s[j] + s[i] * e[j] + m * e[i] * e[j];
        }
    }

    /// PCL `computePointNormal` + `flipNormalTowardsViewpoint` for query point `p`.
    fn normal(&self, p: [f32; 3], viewpoint: [f32; 3]) -> Normal {
        if self.count < 3 {
            return Normal::INVALID;
        }
        let inv = 1.0 / self.count as f64;
        let mean: [f64; 3] = core::array::from_fn(|a| self.sum[a] * inv);
        let c = |idx: usize, i: usize, j: usize| (self.sq[idx] * inv - mean[i] * mean[j]) as f32;
        let (xx, xy, xz, yy, yz, zz) = (
            c(0, 0, 0),
            c(1, 0, 1),
            c(2, 0, 2),
            c(3, 1, 1),
            c(4, 1, 2),
            c(5, 2, 2),
        );
        let cov = [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]];
        let (lambda0, mut n) = eigen33_smallest(&cov);
        if !n.iter().all(|v| v.is_finite()) {
            return Normal::INVALID;
        }
        let trace = xx + yy + zz;
        let curvature = if trace != 0.0 {
            (lambda0 / trace).abs()
        } else {
            0.0
        };
        let v = [
            viewpoint[0] - p[0],
            viewpoint[1] - p[1],
            viewpoint[2] - p[2],
        ];
        if v[0] * n[0] + v[1] * n[1] + v[2] * n[2] < 0.0 {
            n = n.map(|x| -x);
        }
        Normal { n, curvature }
    }
}

/// PCL `eigen33(mat, eigenvalue, eigenvector)` in f32: the smallest eigenvalue and its
/// unit eigenvector of a symmetric 3×3 matrix (closed-form roots on the matrix scaled to
/// [−1, 1], eigenvector as the longest cross product of two rows of M − λ0·I). The
/// eigenvector has NaN components when M − λ0·I is zero.
pub(crate) fn eigen33_smallest(mat: &[[f32; 3]; 3]) -> (f32, [f32; 3]) {
    let mut scale = mat.iter().flatten().fold(0.0f32, |m, v| m.max(v.abs()));
    if scale <= f32::MIN_POSITIVE {
        scale = 1.0;
    }
    let mut m = mat.map(|row| row.map(|v| v / scale));
    let roots = compute_roots(&m);
    let eigenvalue = roots[0] * scale;
    for (i, row) in m.iter_mut().enumerate() {
        if let Some(v) = row.get_mut(i) {
            *v -= roots[0];
        }
    }
    let [r0, r1, r2] = m;
    let candidates = [cross(r0, r1), cross(r0, r2), cross(r1, r2)];
    let len = candidates.map(|v| v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    let pick = if len[0] >= len[1] && len[0] >= len[2] {
        0
    } else if len[1] >= len[0] && len[1] >= len[2] {
        1
    } else {
        2
    };
    let (v, l) = match pick {
        0 => (candidates[0], len[0]),
        1 => (candidates[1], len[1]),
        _ => (candidates[2], len[2]),
    };
    let norm = libm::sqrtf(l);
    (eigenvalue, v.map(|x| x / norm))
}

fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// PCL `computeRoots`: eigenvalues of a symmetric 3×3 matrix, ascending, f32.
fn compute_roots(m: &[[f32; 3]; 3]) -> [f32; 3] {
    let [[m00, m01, m02], [_, m11, m12], [_, _, m22]] = *m;
    let c0 = m00 * m11 * m22 + 2.0 * m01 * m02 * m12
        - m00 * m12 * m12
        - m11 * m02 * m02
        - m22 * m01 * m01;
    let c1 = m00 * m11 - m01 * m01 + m00 * m22 - m02 * m02 + m11 * m22 - m12 * m12;
    let c2 = m00 + m11 + m22;
    if c0.abs() < f32::EPSILON {
        return compute_roots2(c2, c1);
    }
    let s_inv3 = (1.0f64 / 3.0) as f32;
    let s_sqrt3 = libm::sqrtf(3.0);
    let c2_over_3 = c2 * s_inv3;
    let a_over_3 = ((c1 - c2 * c2_over_3) * s_inv3).min(0.0);
    let half_b = 0.5 * (c0 + c2_over_3 * (2.0 * c2_over_3 * c2_over_3 - c1));
    let q = (half_b * half_b + a_over_3 * a_over_3 * a_over_3).min(0.0);
    let rho = libm::sqrtf(-a_over_3);
    let theta = libm::atan2f(libm::sqrtf(-q), half_b) * s_inv3;
    let (sin_theta, cos_theta) = (libm::sinf(theta), libm::cosf(theta));
    let mut r = [
        c2_over_3 + 2.0 * rho * cos_theta,
        c2_over_3 - rho * (cos_theta + s_sqrt3 * sin_theta),
        c2_over_3 - rho * (cos_theta - s_sqrt3 * sin_theta),
    ];
    if r[0] >= r[1] {
        r.swap(0, 1);
    }
    if r[1] >= r[2] {
        r.swap(1, 2);
        if r[0] >= r[1] {
            r.swap(0, 1);
        }
    }
    if r[0] <= 0.0 {
        return compute_roots2(c2, c1);
    }
    r
}

/// PCL `computeRoots2`: roots of x² − b·x + c with a zero third root; the discriminant is
/// formed in f64 as PCL's `b*b - 4.0*c` is.
fn compute_roots2(b: f32, c: f32) -> [f32; 3] {
    let d = (f64::from(b * b) - 4.0 * f64::from(c)) as f32;
    let sd = libm::sqrtf(d.max(0.0));
    [0.0, 0.5 * (b - sd), 0.5 * (b + sd)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Point;
    use crate::geometry::spatial::{Cell, Slot};

    fn run(points: &[Point], params: &NormalParams, out: &mut [Normal]) -> Result<usize, Error> {
        let cloud = Cloud::new(points)?;
        let mut slots = [Slot::default(); 64];
        let mut cells = [Cell::default(); 64];
        estimate(&cloud, params, &mut slots, &mut cells, out)
    }

    fn tilted_plane() -> [Point; 49] {
        // z = 0.5 + 0.2·x − 0.1·y on a 7×7 grid of 5 mm.
        core::array::from_fn(|i| {
            let (x, y) = ((i % 7) as f32 * 0.005, (i / 7) as f32 * 0.005);
            Point::xyz(x, y, 0.5 + 0.2 * x - 0.1 * y)
        })
    }

    #[test]
    fn plane_normal_points_to_viewpoint_with_zero_curvature() {
        let pts = tilted_plane();
        let mut out = [Normal::INVALID; 49];
        let params = NormalParams {
            radius_m: 0.012,
            viewpoint: [0.0; 3],
        };
        assert_eq!(run(&pts, &params, &mut out), Ok(49));
        let len = libm::sqrtf(0.2 * 0.2 + 0.1 * 0.1 + 1.0);
        let expected = [0.2 / len, -0.1 / len, -1.0 / len];
        for n in &out {
            for (got, want) in n.n.iter().zip(expected) {
                assert!((got - want).abs() < 1e-4, "{n:?}");
            }
            assert!(n.curvature < 1e-4);
        }
        // A viewpoint on the other side flips every normal.
        let params = NormalParams {
            radius_m: 0.012,
            viewpoint: [0.0, 0.0, 2.0],
        };
        run(&pts, &params, &mut out).unwrap();
        assert!(out.iter().all(|n| n.n[2] > 0.99 * (1.0 / len)));
    }

    #[test]
    fn fewer_than_three_neighbours_is_invalid() {
        let pts = [
            Point::xyz(0.0, 0.0, 0.0),
            Point::xyz(0.001, 0.0, 0.0),
            Point::xyz(1.0, 0.0, 0.0),
        ];
        let mut out = [Normal {
            n: [0.0; 3],
            curvature: 0.0,
        }; 3];
        assert_eq!(run(&pts, &NormalParams::default(), &mut out), Ok(0));
        assert!(out.iter().all(|n| !n.is_valid() && n.curvature.is_nan()));
    }

    #[test]
    fn identical_points_give_invalid_normals_not_a_panic() {
        let pts = [Point::xyz(0.1, 0.2, 0.3); 10];
        let mut out = [Normal::INVALID; 10];
        assert_eq!(run(&pts, &NormalParams::default(), &mut out), Ok(0));
    }

    #[test]
    fn collinear_points_have_a_normal_perpendicular_to_the_line() {
        let pts: [Point; 10] = core::array::from_fn(|i| Point::xyz(i as f32 * 0.002, 0.0, 1.0));
        let mut out = [Normal::INVALID; 10];
        run(&pts, &NormalParams::default(), &mut out).unwrap();
        for n in out.iter().filter(|n| n.is_valid()) {
            assert!(n.n[0].abs() < 1e-3, "{n:?}");
        }
    }

    #[test]
    fn curvature_of_an_isotropic_blob_is_a_third() {
        // The 8 corners of a cube plus its centre: covariance ∝ identity.
        let mut pts = [Point::xyz(0.0, 0.0, 1.0); 9];
        for (i, p) in pts.iter_mut().take(8).enumerate() {
            let s = |b: usize| if i & b != 0 { 0.004 } else { -0.004 };
            *p = Point::xyz(s(1), s(2), 1.0 + s(4));
        }
        let mut out = [Normal::INVALID; 9];
        run(&pts, &NormalParams::default(), &mut out).unwrap();
        assert!((out[8].curvature - 1.0 / 3.0).abs() < 1e-4, "{:?}", out[8]);
    }

    #[test]
    fn bad_parameters_and_buffers() {
        let pts = tilted_plane();
        let mut out = [Normal::INVALID; 49];
        for r in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let params = NormalParams {
                radius_m: r,
                viewpoint: [0.0; 3],
            };
            assert!(matches!(
                run(&pts, &params, &mut out),
                Err(Error::InvalidParameter(_))
            ));
        }
        let mut short = [Normal::INVALID; 3];
        assert_eq!(
            run(&pts, &NormalParams::default(), &mut short),
            Err(Error::BufferTooSmall { needed: 49, got: 3 })
        );
    }

    #[test]
    fn eigen33_matches_a_diagonal_matrix() {
        let (l, v) = eigen33_smallest(&[[3.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]]);
        assert!((l - 1.0).abs() < 1e-5);
        assert!((v[1].abs() - 1.0).abs() < 1e-5);
    }
}
