//! Eigen decomposition of a symmetric 3×3 f32 matrix, a step-for-step port of the path Eigen
//! 3.4 takes for `SelfAdjointEigenSolver<Matrix3f>::compute` (`../shared/spec/descriptors.md` §1.4):
//!
//! 1. copy the lower triangle and divide it by its largest absolute entry (scale);
//! 2. Eigen's closed-form 3×3 Householder tridiagonalisation, which also yields the initial
//!    eigenvector matrix Q = [[1, 0, 0], [0, m₀₁, m₀₂], [0, m₀₂, −m₀₁]];
//! 3. implicit symmetric QR steps with a Wilkinson shift on the tridiagonal matrix, each
//!    Givens rotation applied to Q from the right (at most 30·3 iterations);
//! 4. a selection sort into ascending eigenvalues that swaps Q's columns along;
//! 5. eigenvalues multiplied back by the scale.
//!
//! Every operation and its evaluation order is Eigen's (including how Eigen reduces sums),
//! so the eigenvector **signs** are Eigen's. The GOOD descriptor depends on them (its sign
//! vote never fixes the sign of the third axis), which is why a generic solver (nalgebra,
//! LAPACK) does not reproduce the reference values.
//!
//! The sign rule, for the record: it is whatever this sequence of Householder and Givens
//! steps produces; there is no normalisation of signs afterwards. It is a deterministic
//! function of the nine matrix entries (same input, same signs, on every platform with IEEE
//! f32 and no fused multiply-add), but it is not covariant: rotating the input can flip any
//! eigenvector.

use crate::Error;

/// Maximum QR sweeps per eigenvalue (Eigen's `m_maxIterations`).
const MAX_ITERATIONS: usize = 30;

/// Eigenvalues in ascending order and the matching unit eigenvectors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SymmetricEigen3 {
    /// λ₀ ≤ λ₁ ≤ λ₂.
    pub values: [f32; 3],
    /// `vectors[i]` is the unit eigenvector of `values[i]` (Eigen's column `i`).
    pub vectors: [[f32; 3]; 3],
}

/// Decomposes the symmetric matrix `m` (row-major; only the lower triangle `m[i][j]`, i ≥ j,
/// is read, as Eigen does).
///
/// Fails with [`Error::NonFiniteValue`] if an entry of the lower triangle is NaN or
/// infinite (for a covariance: coordinates so large that their squares overflow), and with
/// [`Error::NoConvergence`] if the QR iteration does not converge (Eigen's `NoConvergence`;
/// not expected for finite input).
pub fn symmetric_eigen3(m: &[[f32; 3]; 3]) -> Result<SymmetricEigen3, Error> {
    let lower = [m[0][0], m[1][0], m[2][0], m[1][1], m[2][1], m[2][2]];
    if lower.iter().any(|v| !v.is_finite()) {
        return Err(Error::NonFiniteValue("symmetric 3x3 matrix entry"));
    }
    // 1. Scale into [-1, 1] to avoid over- and underflow.
    let mut scale = lower.iter().fold(0.0f32, |acc, v| {
        let a = v.abs();
        if a > acc { a } else { acc }
    });
    if scale == 0.0 {
        scale = 1.0;
    }
    let [m00, m10, m20, m11, m21, m22] = lower.map(|v| v / scale);

    // 2. Tridiagonalisation; `q` holds Q column-major (q[col][row]).
    let (mut diag, mut sub, mut q) = tridiagonalize(m00, m10, m20, m11, m21, m22);

    // 3. Implicit symmetric QR.
    if !qr_iterate(&mut diag, &mut sub, &mut q) {
        return Err(Error::NoConvergence("symmetric 3x3 eigen decomposition"));
    }

    // 4. Ascending selection sort with column swaps (first minimum wins).
    for i in 0..2 {
        let mut k = i;
        for j in (i + 1)..3 {
            if diag[j] < diag[k] {
                k = j;
            }
        }
        if k != i {
            diag.swap(i, k);
            q.swap(i, k);
        }
    }

    // 5. Undo the scaling.
    Ok(SymmetricEigen3 {
        values: diag.map(|v| v * scale),
        vectors: q,
    })
}

/// Eigen's closed-form tridiagonalisation of a 3×3 symmetric matrix given by its lower
/// triangle: returns (diagonal, sub-diagonal, Q column-major).
fn tridiagonalize(
    m00: f32,
    m10: f32,
    m20: f32,
    m11: f32,
    m21: f32,
    m22: f32,
) -> ([f32; 3], [f32; 2], [[f32; 3]; 3]) {
    let v1norm2 = m20 * m20;
    if v1norm2 <= f32::MIN_POSITIVE {
        let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        return ([m00, m11, m22], [m10, m21], identity);
    }
    let beta = libm::sqrtf(m10 * m10 + v1norm2);
    let inv_beta = 1.0 / beta;
    let m01 = m10 * inv_beta;
    let m02 = m20 * inv_beta;
    let q = 2.0 * m01 * m21 + m02 * (m22 - m11);
    let diag = [m00, m11 + m02 * q, m22 - m02 * q];
    let sub = [beta, m21 - m01 * q];
    // Symmetric, so rows and columns coincide.
    let householder = [[1.0, 0.0, 0.0], [0.0, m01, m02], [0.0, m02, -m01]];
    (diag, sub, householder)
}

/// Eigen's `computeFromTridiagonal_impl` for n = 3 without the sort: deflates negligible
/// sub-diagonal entries and runs QR steps on the largest unreduced trailing block. Returns
/// false if it needed more than 30·3 steps.
fn qr_iterate(diag: &mut [f32; 3], sub: &mut [f32; 2], q: &mut [[f32; 3]; 3]) -> bool {
    let consider_as_zero = f32::MIN_POSITIVE;
    let precision_inv = 1.0 / f32::EPSILON;
    let mut end = 2usize;
    let mut start = 0usize;
    let mut iter = 0usize;
    while end > 0 {
        for i in start..end {
            if sub[i].abs() < consider_as_zero {
                sub[i] = 0.0;
            } else {
                // |sub| <= eps·sqrt(|d_i| + |d_i+1|), scaled to avoid underflow.
                let scaled = precision_inv * sub[i];
                if scaled * scaled <= diag[i].abs() + diag[i + 1].abs() {
                    sub[i] = 0.0;
                }
            }
        }
        while end > 0 && sub[end - 1] == 0.0 {
            end -= 1;
        }
        if end == 0 {
            break;
        }
        iter += 1;
        if iter > MAX_ITERATIONS * 3 {
            return false;
        }
        start = end - 1;
        while start > 0 && sub[start - 1] != 0.0 {
            start -= 1;
        }
        qr_step(diag, sub, start, end, q);
    }
    true
}

/// A Givens rotation (c, s) as Eigen's `JacobiRotation<float>::makeGivens(p, q)` builds it.
fn make_givens(p: f32, q: f32) -> (f32, f32) {
    if q == 0.0 {
        (if p < 0.0 { -1.0 } else { 1.0 }, 0.0)
    } else if p == 0.0 {
        (0.0, if q < 0.0 { 1.0 } else { -1.0 })
    } else if p.abs() > q.abs() {
        let t = q / p;
        let mut u = libm::sqrtf(1.0 + t * t);
        if p < 0.0 {
            u = -u;
        }
        let c = 1.0 / u;
        (c, -t * c)
    } else {
        let t = p / q;
        let mut u = libm::sqrtf(1.0 + t * t);
        if q < 0.0 {
            u = -u;
        }
        let s = -1.0 / u;
        (-t * s, s)
    }
}

/// Eigen's `numext::hypot` for f32 (`positive_real_hypot` of the absolute values).
fn hypot(x: f32, y: f32) -> f32 {
    let (x, y) = (x.abs(), y.abs());
    let p = if x < y { y } else { x };
    if p == 0.0 {
        return 0.0;
    }
    let qp = (if x < y { x } else { y }) / p;
    p * libm::sqrtf(1.0 + qp * qp)
}

/// One Francis implicit QR step with Wilkinson shift on rows `start..=end`, accumulating the
/// rotations into `q` (Eigen's `tridiagonal_qr_step`).
fn qr_step(
    diag: &mut [f32; 3],
    sub: &mut [f32; 2],
    start: usize,
    end: usize,
    q: &mut [[f32; 3]; 3],
) {
    let td = (diag[end - 1] - diag[end]) * 0.5;
    let e = sub[end - 1];
    let mut mu = diag[end];
    if td == 0.0 {
        mu -= e.abs();
    } else if e != 0.0 {
        let e2 = e * e;
        let h = hypot(td, e);
        let signed_h = if td > 0.0 { h } else { -h };
        if e2 == 0.0 {
            mu -= e / ((td + signed_h) / e);
        } else {
            mu -= e2 / (td + signed_h);
        }
    }

    let mut x = diag[start] - mu;
    let mut z = sub[start];
    let mut k = start;
    while k < end && z != 0.0 {
        let (c, s) = make_givens(x, z);

        // T = Gᵀ T G
        let sdk = s * diag[k] + c * sub[k];
        let dkp1 = s * sub[k] + c * diag[k + 1];
        diag[k] = c * (c * diag[k] - s * sub[k]) - s * (c * sub[k] - s * diag[k + 1]);
        diag[k + 1] = s * sdk + c * dkp1;
        sub[k] = c * sdk - s * dkp1;
        if k > start {
            sub[k - 1] = c * sub[k - 1] - s * z;
        }

        // Chase the bulge.
        x = sub[k];
        if k + 1 < end {
            z = -s * sub[k + 1];
            sub[k + 1] *= c;
        }

        // Q = Q·G on columns k and k+1.
        let (left, right) = q.split_at_mut(k + 1);
        if let (Some(col_k), Some(col_k1)) = (left.last_mut(), right.first_mut()) {
            for (a, b) in col_k.iter_mut().zip(col_k1.iter_mut()) {
                let (xi, yi) = (*a, *b);
                *a = c * xi - s * yi;
                *b = s * xi + c * yi;
            }
        }
        k += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn residual(m: &[[f32; 3]; 3], e: &SymmetricEigen3) -> f32 {
        let mut worst = 0.0f32;
        for (lambda, v) in e.values.iter().zip(e.vectors.iter()) {
            for (row, vi) in m.iter().zip(v.iter()) {
                let mv = row[0] * v[0] + row[1] * v[1] + row[2] * v[2];
                worst = worst.max((mv - lambda * vi).abs());
            }
        }
        worst
    }

    #[test]
    fn decomposes_and_sorts() {
        let m = [[2.0, -1.0, 0.5], [-1.0, 3.0, 0.25], [0.5, 0.25, 1.0]];
        let e = symmetric_eigen3(&m).unwrap();
        assert!(e.values[0] <= e.values[1] && e.values[1] <= e.values[2]);
        assert!(residual(&m, &e) < 1e-5, "residual {}", residual(&m, &e));
        let trace: f32 = e.values.iter().sum();
        assert!((trace - 6.0).abs() < 1e-5);
        for (i, a) in e.vectors.iter().enumerate() {
            for (j, b) in e.vectors.iter().enumerate() {
                let d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((d - want).abs() < 1e-5);
            }
        }
    }

    /// Bit patterns printed by Eigen 3.4's `SelfAdjointEigenSolver<Matrix3f>` (g++ -O2,
    /// x86-64) for three matrices given by their lower triangles (m00 m10 m20 m11 m21 m22):
    /// eigenvalues, then eigenvector columns 0, 1, 2; `scripts/references/eigen3.cpp`
    /// prints them (`scripts/references/run.sh`). (A throw-away harness compared this port
    /// with Eigen bit for bit on 200 000 random matrices.)
    #[test]
    fn bit_identical_to_eigen() {
        let cases: [([u32; 6], [u32; 12]); 3] = [
            (
                [
                    0x40000000, 0xbf800000, 0x00000000, 0x40000000, 0xbf800000, 0x40400000,
                ],
                [
                    0x3f40c5f2, 0x401c7b91, 0x407352f0, 0x3f174c5e, 0x3f3caa79, 0x3ea7edae,
                    0x3f3caa77, 0xbea7edb2, 0xbf174c5f, 0xbea7edaf, 0x3f174c5e, 0xbf3caa7a,
                ],
            ),
            (
                // A covariance-sized matrix (entries ~1e-4 m²).
                [
                    0x39d1b717, 0x38d1b717, 0xb7a7c5ac, 0x399d4952, 0x3851b717, 0x38d1b717,
                ],
                [
                    0x38ab82e5, 0x39864e40, 0x39f23f40, 0xbe18bc20, 0x3e9210bd, 0xbf725f44,
                    0xbf029bc2, 0x3f4c489e, 0x3ea4438e, 0x3f58d6f8, 0x3f07e7f2, 0x3cd94c00,
                ],
            ),
            (
                [
                    0xbfc00000, 0x3e800000, 0x3f400000, 0x3f000000, 0xbe000000, 0x40000000,
                ],
                [
                    0xbfd7f96f, 0x3f07b99b, 0x400a0e52, 0xbf78c2cd, 0x3dfb141b, 0x3e4ea60c,
                    0x3e040825, 0x3f7dd19e, 0x3c97c688, 0xbe4a8fe0, 0x3d34521e, 0xbf7ab028,
                ],
            ),
        ];
        for (lower, want) in cases {
            let l = lower.map(f32::from_bits);
            let m = [[l[0], l[1], l[2]], [l[1], l[3], l[4]], [l[2], l[4], l[5]]];
            let e = symmetric_eigen3(&m).unwrap();
            let mut got = [0u32; 12];
            for (slot, v) in got.iter_mut().zip(
                e.values
                    .iter()
                    .chain(e.vectors.iter().flat_map(|c| c.iter())),
            ) {
                *slot = v.to_bits();
            }
            assert_eq!(got, want, "matrix {lower:08x?}");
            assert!(residual(&m, &e) < 1e-5 * e.values[2].abs().max(1e-3));
        }
    }

    #[test]
    fn zero_and_diagonal_matrices() {
        let e = symmetric_eigen3(&[[0.0; 3]; 3]).unwrap();
        assert_eq!(e.values, [0.0; 3]);
        assert_eq!(
            e.vectors,
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        );
        let e = symmetric_eigen3(&[[3.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]]).unwrap();
        assert_eq!(e.values, [1.0, 2.0, 3.0]);
        assert_eq!(
            e.vectors,
            [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]
        );
    }

    #[test]
    fn rejects_non_finite() {
        let m = [[f32::INFINITY, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(matches!(
            symmetric_eigen3(&m),
            Err(Error::NonFiniteValue(_))
        ));
        let m = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [f32::NAN, 0.0, 1.0]];
        assert!(matches!(
            symmetric_eigen3(&m),
            Err(Error::NonFiniteValue(_))
        ));
    }
}
