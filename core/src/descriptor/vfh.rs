//! VFH — Viewpoint Feature Histogram (Rusu et al. 2010; paper §3.1), as PCL 1.13
//! `VFHEstimation` computes it with its defaults (`../shared/spec/descriptors.md` §3).
//!
//! Layout (308 values): f1 | f2 | f3 | f4 | viewpoint = 45 | 45 | 45 | 45 | 128. With PCL's
//! defaults the size component is off, so the f4 block (135..180) is zero.
//!
//! * Reference pair: the f32 centroid c of the points and the **mean normal n̄, not
//!   re-normalised** (its length scales f2 and f3 whenever it plays the target role).
//! * Angle blocks: PCL's `computePairFeatures` between (c, n̄) and every (pᵢ, nᵢ), each of
//!   f1 ∈ [−π, π], f2, f3 ∈ [−1, 1] binned with the *angle* formula
//!   clamp(⌊45·(f + π)/(2π)⌋, 0, 44) (so f2, f3 use bins ≈ 15..29 only), each accepted pair
//!   adding 100/(N−1).
//! * Viewpoint block: dv = (vp − c, −1) normalised as a **4-D** vector, then for every point
//!   clamp(⌊128·(nᵢ·dv + 1)/2⌋, 0, 127) += 100/N.
//!
//! Points whose normal is invalid (NaN) are dropped before anything is computed, N counts
//! the rest (PCL would bin them into f1/f2 bin 0 and viewpoint bin 127, spec §3.4). Dot
//! products and norms add lanes in the order Eigen's SSE reduction does,
//! (x·x' + z·z') + (y·y' + w·w'), so with PCL's normals the bins agree to the last count.
//!
//! The raw output sums to ≈ 400 (three angle blocks of ≈ 100·N/(N−1), viewpoint 100); for
//! k-NN the [`Vfh`] representation normalises it with [`super::normalize_l1`].

use super::{SurfaceScratch, fixed_out, normalize_l1};
use crate::geometry::normals::{Normal, NormalParams};
use crate::representation::Representation;
use crate::{Cloud, Error, Point};

/// Length of a VFH signature.
pub const LEN: usize = 308;
/// Bins of each of the f1, f2, f3 and f4 blocks.
pub const BINS_F: usize = 45;
/// Bins of the viewpoint block.
pub const BINS_VP: usize = 128;

/// Length of each [`SurfaceScratch`] slice [`Vfh`] needs for a view of `n_points` points.
pub const fn scratch_len(n_points: usize) -> usize {
    SurfaceScratch::len(n_points)
}

/// VFH parameters (PCL defaults otherwise: normalised bins, no size component).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VfhParams {
    /// The viewpoint, metres (PCL default: the origin).
    pub viewpoint: [f32; 3],
}

/// Computes the VFH of `cloud` with per-point `normals` (same length as the cloud) into
/// `out`. Returns N, the number of points used (those with a valid normal). Fails when
/// the lengths differ or fewer than 2 points have a valid normal.
pub fn describe(
    cloud: &Cloud<'_>,
    normals: &[Normal],
    params: &VfhParams,
    out: &mut [f32; LEN],
) -> Result<usize, Error> {
    if normals.len() != cloud.len() {
        return Err(Error::DimensionMismatch {
            expected: cloud.len(),
            got: normals.len(),
        });
    }
    let valid = || {
        cloud
            .points()
            .iter()
            .zip(normals)
            .filter(|(_, n)| n.is_valid())
            .map(|(p, n)| (p.position(), n.n))
    };
    let n = valid().count();
    if n < 2 {
        return Err(Error::TooFewPoints { needed: 2, got: n });
    }
    let mut c = [0.0f32; 3];
    let mut mean_n = [0.0f32; 3];
    for (p, nv) in valid() {
        for a in 0..3 {
            c[a] += p[a];
            mean_n[a] += nv[a];
        }
    }
    let count = n as f32;
    c = c.map(|v| v / count);
    mean_n = mean_n.map(|v| v / count);

    *out = [0.0; LEN];
    let incr = 100.0f32 / (n - 1) as f32;
    for (p, nv) in valid() {
        if let Some(f) = pair_features(c, mean_n, p, nv) {
            for (block, value) in f.into_iter().enumerate() {
                if let Some(bin) = out.get_mut(block * BINS_F + angle_bin(value)) {
                    *bin += incr;
                }
            }
        }
    }

    let vp = params.viewpoint;
    let d4 = [vp[0] - c[0], vp[1] - c[1], vp[2] - c[2], -1.0f32];
    let norm = libm::sqrtf((d4[0] * d4[0] + d4[2] * d4[2]) + (d4[1] * d4[1] + d4[3] * d4[3]));
    let dv = [d4[0] / norm, d4[1] / norm, d4[2] / norm];
    let vp_incr = 100.0f32 / count;
    for (_, nv) in valid() {
        let alpha = (f64::from(dot(nv, dv)) + 1.0) * 0.5;
        let bin = libm::floor(alpha * BINS_VP as f64).clamp(0.0, (BINS_VP - 1) as f64) as usize;
        if let Some(b) = out.get_mut(4 * BINS_F + bin) {
            *b += vp_incr;
        }
    }
    Ok(n)
}

/// PCL's bin of an f1/f2/f3 value: ⌊45·((f + π)·(1/(2π) in f32))⌋ in f64, clamped.
fn angle_bin(f: f32) -> usize {
    let d_pi = f64::from(1.0f32 / (2.0f32 * core::f32::consts::PI));
    let raw = libm::floor(BINS_F as f64 * ((f64::from(f) + core::f64::consts::PI) * d_pi));
    if raw.is_nan() {
        0
    } else {
        raw.clamp(0.0, (BINS_F - 1) as f64) as usize
    }
}

/// Eigen's SSE dot product of two Vector4f with zero 4th lanes: (x·x' + z·z') + y·y'.
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    (a[0] * b[0] + a[2] * b[2]) + a[1] * b[1]
}

fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// PCL `computePairFeatures(p1, n1, p2, n2)` → (f1, f2, f3), or `None` where PCL returns
/// false (coincident points, or d × u = 0).
fn pair_features(p1: [f32; 3], n1: [f32; 3], p2: [f32; 3], n2: [f32; 3]) -> Option<[f32; 3]> {
    let mut d = [p2[0] - p1[0], p2[1] - p1[1], p2[2] - p1[2]];
    let f4 = libm::sqrtf(dot(d, d));
    if f4 == 0.0 {
        return None;
    }
    let angle1 = dot(n1, d) / f4;
    let angle2 = dot(n2, d) / f4;
    let (u, target, f3) = if libm::acosf(angle1.abs()) > libm::acosf(angle2.abs()) {
        d = d.map(|x| -x);
        (n2, n1, -angle2)
    } else {
        (n1, n2, angle1)
    };
    let v = cross(d, u);
    let v_norm = libm::sqrtf(dot(v, v));
    if v_norm == 0.0 {
        return None;
    }
    let v = v.map(|x| x / v_norm);
    let w = cross(u, v);
    let f2 = dot(v, target);
    let f1 = libm::atan2f(dot(w, target), dot(u, target));
    Some([f1, f2, f3])
}

/// VFH as a representation (paper §3.1): normals estimated with `normals` (its viewpoint is
/// VFH's too) in the caller's [`SurfaceScratch`], then [`describe`], then
/// [`normalize_l1`] so that views of any size compare under k-NN.
#[derive(Debug)]
pub struct Vfh<'s> {
    normals: NormalParams,
    scratch: SurfaceScratch<'s>,
}

impl<'s> Vfh<'s> {
    /// VFH over normals of radius `normals.radius_m` for views of up to
    /// [`SurfaceScratch::capacity`] points. Fails on a radius that is not finite and positive.
    pub fn new(normals: NormalParams, scratch: SurfaceScratch<'s>) -> Result<Self, Error> {
        crate::geometry::normals::radius_sq_f32(normals.radius_m)?;
        Ok(Vfh { normals, scratch })
    }

    /// The normal estimation settings.
    pub fn normals(&self) -> &NormalParams {
        &self.normals
    }
}

impl Representation<[Point]> for Vfh<'_> {
    type Error = Error;
    fn name(&self) -> &str {
        "vfh"
    }
    fn dim(&self) -> usize {
        LEN
    }
    fn describe(&mut self, view: &[Point], out: &mut [f32]) -> Result<(), Error> {
        let out = fixed_out::<LEN>(out)?;
        let cloud = Cloud::new(view)?;
        let normals = self.scratch.normals_of(&cloud, &self.normals)?.normals;
        let params = VfhParams {
            viewpoint: self.normals.viewpoint,
        };
        describe(&cloud, normals, &params, out)?;
        normalize_l1(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Point;

    fn bowl() -> ([Point; 64], [Normal; 64]) {
        // A spherical cap of radius 0.1 m seen from the origin, with its exact normals.
        let mut pts = [Point::default(); 64];
        let mut nrm = [Normal::INVALID; 64];
        for i in 0..64 {
            let (a, b) = ((i % 8) as f32 * 0.08 - 0.28, (i / 8) as f32 * 0.08 - 0.28);
            let dir = [
                libm::sinf(a),
                libm::sinf(b),
                -libm::sqrtf(1.0 - libm::sinf(a).powi(2) - libm::sinf(b).powi(2)),
            ];
            pts[i] = Point::xyz(0.1 * dir[0], 0.1 * dir[1], 0.8 + 0.1 * dir[2]);
            nrm[i] = Normal {
                n: dir,
                curvature: 0.0,
            };
        }
        (pts, nrm)
    }

    #[test]
    fn block_sums_follow_pcl_increments() {
        let (pts, nrm) = bowl();
        let cloud = Cloud::new(&pts).unwrap();
        let mut out = [0.0; LEN];
        assert_eq!(
            describe(&cloud, &nrm, &VfhParams::default(), &mut out),
            Ok(64)
        );
        let block = |b: usize, len: usize| out[b..b + len].iter().sum::<f32>();
        // Every pair is accepted here (no point at the centroid), so each angle block holds
        // N·100/(N−1).
        for b in 0..3 {
            assert!(
                (block(b * 45, 45) - 6400.0 / 63.0).abs() < 1e-3,
                "block {b}"
            );
        }
        assert_eq!(block(135, 45), 0.0);
        assert!((block(180, 128) - 100.0).abs() < 1e-3);
        // f2 and f3 only reach the middle bins of their blocks.
        for b in 1..3 {
            assert!(out[b * 45..b * 45 + 14].iter().all(|&v| v == 0.0));
            assert!(out[b * 45 + 30..b * 45 + 45].iter().all(|&v| v == 0.0));
        }
    }

    #[test]
    fn viewpoint_direction_is_normalised_in_4d() {
        // One normal pointing at the viewpoint: with a unit 3-D direction α would be 1
        // (bin 127); the 4-D direction scales the cosine by |vp−c|/√(|vp−c|²+1).
        let pts = [Point::xyz(0.0, 0.0, 1.0), Point::xyz(0.0, 0.0, 1.0)];
        let nrm = [Normal {
            n: [0.0, 0.0, -1.0],
            curvature: 0.0,
        }; 2];
        let mut out = [0.0; LEN];
        describe(
            &Cloud::new(&pts).unwrap(),
            &nrm,
            &VfhParams::default(),
            &mut out,
        )
        .unwrap();
        let cos = 1.0 / 2.0f64.sqrt();
        let bin = ((cos + 1.0) * 0.5 * 128.0).floor() as usize;
        assert_eq!(out[180 + bin], 100.0);
        // Both points coincide with the centroid: no pair is accepted.
        assert!(out[..180].iter().all(|&v| v == 0.0));
    }

    #[test]
    fn invalid_normals_are_dropped_and_too_few_is_an_error() {
        let (pts, mut nrm) = bowl();
        let cloud = Cloud::new(&pts).unwrap();
        let mut out = [0.0; LEN];
        nrm[3] = Normal::INVALID;
        assert_eq!(
            describe(&cloud, &nrm, &VfhParams::default(), &mut out),
            Ok(63)
        );
        for n in nrm.iter_mut().skip(1) {
            *n = Normal::INVALID;
        }
        assert_eq!(
            describe(&cloud, &nrm, &VfhParams::default(), &mut out),
            Err(Error::TooFewPoints { needed: 2, got: 1 })
        );
        assert_eq!(
            describe(&cloud, &nrm[..5], &VfhParams::default(), &mut out),
            Err(Error::DimensionMismatch {
                expected: 64,
                got: 5
            })
        );
    }

    #[test]
    fn mean_normal_is_not_renormalised() {
        // d = (0.6, 0, 0.8), source normal s·ẑ, target normal ŷ: |a1| = 0.8·s > |a2| = 0,
        // so no swap and f3 = a1 keeps the source normal's length s.
        for s in [1.0f32, 0.5] {
            let f =
                pair_features([0.0; 3], [0.0, 0.0, s], [0.6, 0.0, 0.8], [0.0, 1.0, 0.0]).unwrap();
            assert!((f[2] - 0.8 * s).abs() < 1e-6, "s = {s}: {f:?}");
        }
        // Two normals tilted ±0.6 rad about y average to a mean of length cos 0.6, and
        // describe uses that shorter mean: f3 of the pair (c, n̄)–(p₀, n₀) is n̄·d/|d|.
        let t = 0.6f32;
        let pts = [Point::xyz(-0.01, 0.0, 0.99), Point::xyz(0.01, 0.0, 1.01)];
        let nrm = [
            Normal {
                n: [libm::sinf(t), 0.0, -libm::cosf(t)],
                curvature: 0.0,
            },
            Normal {
                n: [-libm::sinf(t), 0.0, -libm::cosf(t)],
                curvature: 0.0,
            },
        ];
        let mut out = [0.0; LEN];
        describe(
            &Cloud::new(&pts).unwrap(),
            &nrm,
            &VfhParams::default(),
            &mut out,
        )
        .unwrap();
        let mean = [0.0, 0.0, -libm::cosf(t)];
        let c = [0.0, 0.0, 1.0];
        let expected = pair_features(c, mean, pts[0].position(), nrm[0].n).unwrap();
        let unit = pair_features(c, [0.0, 0.0, -1.0], pts[0].position(), nrm[0].n).unwrap();
        assert_ne!(angle_bin(expected[2]), angle_bin(unit[2]));
        assert!(out[2 * BINS_F + angle_bin(expected[2])] > 0.0);
    }
}
