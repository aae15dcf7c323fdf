//! An object of a frame as a view for the memory's ensemble, at the density the memory is
//! taught and asked at.
//!
//! A Kinect sees a tabletop object at about 1 m at full resolution: 5 000–30 000 points,
//! 1.5–2 mm apart, several times denser than the views lense's memories are taught from
//! (the restaurant views have at most 5 071 points). The descriptors' cost grows with the
//! points (GOOD and ESF linearly, the normals of VFH and GRSD with the points times their
//! neighbours), so `lense scene` spent seconds per frame describing objects. Every object
//! view — taught (`lense scene --teach`, the teaching views of `lense eval scenes`) or
//! asked about — is therefore reduced by one voxel grid of leaf [`DEFAULT_VOXEL_M`]
//! (PCL's `VoxelGrid`, [`crate::perturb::voxel_downsample`]) before it is described: the
//! same leaf at teach and at recognise time, so memory and question have the same density.
//! `--voxel` sets it (0 keeps every point).

use lense_core::Point;

use super::frame::Frame;
use super::segment::Object;
use crate::io::PointCloud;
use crate::perturb::{PerturbError, voxel_downsample};

/// The default voxel leaf of object views, metres. 6 mm: a 10 cm object keeps 300–600
/// points. Measured on five-object frames (`lense bench segmentation --teach`, one thread,
/// `SCENES.md`): 574 ms per frame at full density, 166 ms at 4 mm, 133 ms at 5 mm, 91 ms at
/// 6 mm; accuracy on 30 synthetic scenes (`lense eval scenes`) 0.852, 0.817, 0.870 and 0.870
/// (8 mm: 0.826), so the leaf that meets the 100 ms goal costs no accuracy there.
pub const DEFAULT_VOXEL_M: f32 = 0.006;

/// The points of `object` (coordinates and colour of its pixels), in pixel order.
pub fn object_points(frame: &Frame, object: &Object) -> Vec<Point> {
    object
        .pixels
        .iter()
        .filter_map(|&i| {
            let p = frame.points.get(i as usize)?;
            let c = frame.colours.get(i as usize)?;
            Some(Point::xyz_rgb(p[0], p[1], p[2], c[0], c[1], c[2]))
        })
        .collect()
}

/// `points` reduced by a voxel grid of leaf `voxel_m` metres (`0`: unchanged; an empty view
/// stays empty).
pub fn at_density(points: Vec<Point>, voxel_m: f32) -> Result<Vec<Point>, PerturbError> {
    if voxel_m == 0.0 || points.is_empty() {
        return Ok(points);
    }
    let cloud = PointCloud {
        points,
        ..PointCloud::default()
    };
    Ok(voxel_downsample(&cloud, voxel_m)?.points)
}

/// The view of `object` at the density of leaf `voxel_m`: [`object_points`] then
/// [`at_density`].
pub fn object_view(
    frame: &Frame,
    object: &Object,
    voxel_m: f32,
) -> Result<Vec<Point>, PerturbError> {
    at_density(object_points(frame, object), voxel_m)
}

/// Checks a voxel leaf given on the command line: finite, 0 (off) or in [0.5 mm, 10 cm].
pub fn check_voxel(voxel_m: f32) -> Result<(), String> {
    if voxel_m == 0.0 || (voxel_m.is_finite() && (0.0005..=0.1).contains(&voxel_m)) {
        Ok(())
    } else {
        Err(format!(
            "voxel leaf {voxel_m} m: must be 0 (keep every point) or in [0.0005, 0.1] m"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::tabletop::{Block, render};
    use crate::scene::{Params, segment};

    #[test]
    fn object_views_are_reduced_to_one_point_per_voxel() {
        let block = Block {
            x: (-0.05, 0.05),
            z: (0.5, 0.6),
            bottom: 0.0,
            top: 0.1,
            label: 1,
        };
        let (frame, _) = render(&[block], 640, 480, 525.0);
        let seg = segment(&frame, &Params::default()).unwrap();
        let object = &seg.objects[0];
        let full = object_view(&frame, object, 0.0).unwrap();
        assert_eq!(full.len(), object.pixels.len());
        let reduced = object_view(&frame, object, DEFAULT_VOXEL_M).unwrap();
        assert!(
            reduced.len() * 4 < full.len() && reduced.len() > 100,
            "{} of {}",
            reduced.len(),
            full.len()
        );
        // At most one point per voxel.
        let mut cells: Vec<[i64; 3]> = reduced
            .iter()
            .map(|p| p.position().map(|v| (v / DEFAULT_VOXEL_M).floor() as i64))
            .collect();
        cells.sort_unstable();
        cells.dedup();
        assert_eq!(cells.len(), reduced.len());
        assert!(at_density(Vec::new(), DEFAULT_VOXEL_M).unwrap().is_empty());
    }

    #[test]
    fn voxel_leaves_are_checked() {
        assert!(check_voxel(0.0).is_ok() && check_voxel(0.004).is_ok());
        for bad in [-0.004, 0.0001, 0.5, f32::NAN, f32::INFINITY] {
            assert!(
                check_voxel(bad).unwrap_err().contains("voxel leaf"),
                "{bad}"
            );
        }
    }
}
