//! Perturbations of test views for the robustness experiments (paper §4.4).
//!
//! * [`gaussian_noise`]: zero-mean Gaussian noise of standard deviation σ added
//!   independently to x, y and z of every point (§4.4.1), from a seeded portable generator
//!   (Xoshiro256++), so a seed always gives the same cloud.
//! * [`voxel_downsample`]: PCL `VoxelGrid` with `downsample_all_data` (its default) (§4.4.2):
//!   cell per axis ⌊coord · (1/leaf)⌋ (the core's [`lense_core::geometry::spatial::Grid`] indexes
//!   exactly so), one output point per occupied cell in PCL's voxel order, at the f32 mean
//!   of the cell's points; colour is the mean of each channel truncated to an integer,
//!   normals are summed and re-normalised and curvature averaged, as PCL's `CentroidPoint`
//!   accumulators do.

use lense_core::Point;
use lense_core::geometry::spatial::{Cell, Grid, Slot};
use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use rand_distr::{Distribution, Normal};
use thiserror::Error;

use crate::io::PointCloud;

/// A perturbation's parameters do not fit the cloud.
#[derive(Debug, Error)]
pub enum PerturbError {
    /// σ is negative or not finite.
    #[error("noise sigma must be finite and at least 0, got {0}")]
    Sigma(f32),
    /// The voxel grid cannot be built (empty cloud, leaf not positive, leaf too small for the
    /// cloud's extent).
    #[error("voxel downsampling with leaf {leaf} m: {cause}")]
    Voxel {
        /// The leaf size asked for.
        leaf: f32,
        /// What the grid said.
        cause: lense_core::Error,
    },
}

/// `cloud` with N(0, σ²) noise (σ in metres) added to each coordinate, drawn x, y, z per
/// point in order from a generator seeded with `seed`. Normals and curvature are dropped:
/// they no longer describe the moved surface.
pub fn gaussian_noise(
    cloud: &PointCloud,
    sigma: f32,
    seed: u64,
) -> Result<PointCloud, PerturbError> {
    if !(sigma.is_finite() && sigma >= 0.0) {
        return Err(PerturbError::Sigma(sigma));
    }
    let normal = Normal::new(0.0f32, sigma).map_err(|_| PerturbError::Sigma(sigma))?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let points = cloud
        .points
        .iter()
        .map(|p| {
            let [dx, dy, dz] = [
                normal.sample(&mut rng),
                normal.sample(&mut rng),
                normal.sample(&mut rng),
            ];
            Point {
                x: p.x + dx,
                y: p.y + dy,
                z: p.z + dz,
                ..*p
            }
        })
        .collect();
    Ok(PointCloud {
        points,
        normals: None,
        curvatures: None,
        ..meta_of(cloud)
    })
}

/// `cloud` reduced to one point per occupied cubic leaf of side `leaf` metres (see the
/// module docs for how each field is combined).
pub fn voxel_downsample(cloud: &PointCloud, leaf: f32) -> Result<PointCloud, PerturbError> {
    let err = |cause| PerturbError::Voxel { leaf, cause };
    let n = cloud.points.len();
    let mut slots = vec![Slot::default(); lense_core::geometry::spatial::scratch_len(n)];
    let mut cells = vec![Cell::default(); lense_core::geometry::spatial::scratch_len(n)];
    let grid = Grid::build(&cloud.points, leaf, &mut slots, &mut cells).map_err(err)?;
    let mut out = PointCloud {
        points: Vec::with_capacity(grid.cells().len()),
        normals: cloud
            .normals
            .as_ref()
            .map(|_| Vec::with_capacity(grid.cells().len())),
        curvatures: cloud
            .curvatures
            .as_ref()
            .map(|_| Vec::with_capacity(grid.cells().len())),
        ..meta_of(cloud)
    };
    for cell in grid.cells() {
        let members = grid.points_of(cell);
        let count = members.len() as f32;
        let mut xyz = [0f32; 3];
        let mut rgb = [0f32; 3];
        let mut normal = [0f32; 3];
        let mut curvature = 0f32;
        for slot in members {
            let i = slot.index() as usize;
            let Some(p) = cloud.points.get(i) else {
                continue;
            };
            xyz.iter_mut().zip(p.position()).for_each(|(s, v)| *s += v);
            rgb.iter_mut()
                .zip([p.r, p.g, p.b])
                .for_each(|(s, v)| *s += f32::from(v));
            if let Some(nv) = cloud.normals.as_ref().and_then(|v| v.get(i)) {
                normal.iter_mut().zip(nv).for_each(|(s, v)| *s += v);
            }
            if let Some(c) = cloud.curvatures.as_ref().and_then(|v| v.get(i)) {
                curvature += c;
            }
        }
        let [x, y, z] = xyz.map(|s| s / count);
        let [r, g, b] = rgb.map(|s| (s / count) as u8);
        out.points.push(Point::xyz_rgb(x, y, z, r, g, b));
        if let Some(normals) = out.normals.as_mut() {
            let len = normal.iter().map(|v| v * v).sum::<f32>().sqrt();
            normals.push(if len > 0.0 {
                normal.map(|v| v / len)
            } else {
                normal
            });
        }
        if let Some(curvatures) = out.curvatures.as_mut() {
            curvatures.push(curvature / count);
        }
    }
    Ok(out)
}

/// An empty cloud with `cloud`'s viewpoint and drop count.
fn meta_of(cloud: &PointCloud) -> PointCloud {
    PointCloud {
        viewpoint: cloud.viewpoint,
        dropped_non_finite: cloud.dropped_non_finite,
        ..PointCloud::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_cloud() -> PointCloud {
        // 1000 points on a 10 × 10 × 10 lattice with 1 mm spacing, starting at 0.5 mm.
        let points = (0..1000)
            .map(|i| {
                let c = |k: i32| (k as f32 + 0.5) * 0.001;
                Point::xyz_rgb(
                    c(i % 10),
                    c(i / 10 % 10),
                    c(i / 100),
                    (i % 256) as u8,
                    10,
                    200,
                )
            })
            .collect();
        PointCloud {
            viewpoint: [0.1, 0.2, 0.3],
            ..PointCloud::from_points(points)
        }
    }

    #[test]
    fn noise_has_the_asked_sigma_and_is_reproducible() {
        let cloud = grid_cloud();
        let a = gaussian_noise(&cloud, 0.003, 7).unwrap();
        assert_eq!(a, gaussian_noise(&cloud, 0.003, 7).unwrap());
        assert_ne!(a.points, gaussian_noise(&cloud, 0.003, 8).unwrap().points);
        let d: Vec<f64> = a
            .points
            .iter()
            .zip(&cloud.points)
            .flat_map(|(p, q)| [p.x - q.x, p.y - q.y, p.z - q.z].map(f64::from))
            .collect();
        let (mean, sd) = crate::eval::metrics::mean_std(&d);
        assert!(
            mean.abs() < 3e-4 && (sd - 0.003).abs() < 2e-4,
            "mean {mean} sd {sd}"
        );
        assert_eq!(a.points[5].r, cloud.points[5].r);
        assert_eq!(a.viewpoint, cloud.viewpoint);
        assert_eq!(gaussian_noise(&cloud, 0.0, 1).unwrap().points, cloud.points);
        for bad in [-1.0, f32::NAN, f32::INFINITY] {
            assert!(
                matches!(gaussian_noise(&cloud, bad, 1), Err(PerturbError::Sigma(_))),
                "{bad}"
            );
        }
    }

    #[test]
    fn voxel_grid_keeps_one_mean_point_per_leaf_in_pcl_order() {
        let cloud = grid_cloud();
        let out = voxel_downsample(&cloud, 0.005).unwrap();
        // 2 × 2 × 2 leaves of 125 points each.
        assert_eq!(out.points.len(), 8);
        let first = out.points[0];
        assert!(
            (first.x - 0.0025).abs() < 1e-6
                && (first.y - 0.0025).abs() < 1e-6
                && (first.z - 0.0025).abs() < 1e-6
        );
        // PCL's voxel order: x fastest, then y, then z.
        let second = out.points[1];
        assert!((second.x - 0.0075).abs() < 1e-6 && (second.y - 0.0025).abs() < 1e-6);
        assert!((out.points[2].y - 0.0075).abs() < 1e-6 && (out.points[4].z - 0.0075).abs() < 1e-6);
        // Mean red of the first leaf, truncated: indices i with x, y, z < 5.
        let reds: Vec<u32> = (0..1000)
            .filter(|i| i % 10 < 5 && i / 10 % 10 < 5 && i / 100 < 5)
            .map(|i| (i % 256) as u32)
            .collect();
        assert_eq!(
            u32::from(first.r),
            reds.iter().sum::<u32>() / reds.len() as u32
        );
        assert_eq!((first.g, first.b), (10, 200));
        assert_eq!(out.viewpoint, cloud.viewpoint);
        // A leaf larger than the cloud gives its centroid.
        assert_eq!(voxel_downsample(&cloud, 1.0).unwrap().points.len(), 1);
    }

    #[test]
    fn voxel_grid_averages_normals_and_curvature() {
        let points = vec![
            Point::xyz(0.0001, 0.0, 0.0),
            Point::xyz(0.0002, 0.0, 0.0),
            Point::xyz(0.5, 0.0, 0.0),
        ];
        let cloud = PointCloud {
            normals: Some(vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
            curvatures: Some(vec![0.1, 0.3, 0.5]),
            ..PointCloud::from_points(points)
        };
        let out = voxel_downsample(&cloud, 0.01).unwrap();
        let h = std::f32::consts::FRAC_1_SQRT_2;
        assert_eq!(out.normals, Some(vec![[h, h, 0.0], [0.0, 0.0, 1.0]]));
        assert_eq!(out.curvatures, Some(vec![0.2, 0.5]));
    }

    #[test]
    fn voxel_grid_rejects_bad_leaves_and_empty_clouds() {
        let cloud = grid_cloud();
        for leaf in [0.0, -0.1, f32::NAN] {
            let err = voxel_downsample(&cloud, leaf).unwrap_err().to_string();
            assert!(
                err.starts_with(&format!("voxel downsampling with leaf {leaf} m: ")),
                "{err}"
            );
        }
        assert!(voxel_downsample(&PointCloud::default(), 0.01).is_err());
    }
}
