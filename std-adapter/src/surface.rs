//! Vec-backed front ends of the core's normal estimation, VFH and GRSD
//! ([`lense_core::geometry::normals`], [`lense_core::descriptor::vfh`], [`lense_core::descriptor::grsd`],
//! with [`lense_core::geometry::flann_kdtree`] for GRSD's stock-PCL neighbour order):
//! they allocate the scratch the core asks for, so host code (the `describe` and `bench`
//! commands, tests) need not.

use lense_core::descriptor::grsd::NeighbourOrder;
use lense_core::descriptor::{grsd, vfh};
use lense_core::geometry::flann_kdtree::{self, Frame, KdTree, Node};
use lense_core::geometry::normals::{self, Normal, NormalParams};
use lense_core::geometry::spatial::{Cell, Slot};
use lense_core::{Cloud, SurfaceScratch};

use crate::io::PointCloud;

/// Vec-backed working memory of normal estimation and the surface descriptors for a view of
/// `n` points: one normal, one grid slot and one grid cell per point.
pub(crate) struct SurfaceBuffers {
    pub(crate) normals: Vec<Normal>,
    pub(crate) slots: Vec<Slot>,
    pub(crate) cells: Vec<Cell>,
}

impl SurfaceBuffers {
    /// Buffers for `n` points (at least one, so an empty view reaches the core's own error).
    pub(crate) fn new(n: usize) -> Self {
        let len = SurfaceScratch::len(n).max(1);
        SurfaceBuffers {
            normals: vec![Normal::INVALID; len],
            slots: vec![Slot::default(); len],
            cells: vec![Cell::default(); len],
        }
    }

    /// The buffers as the core's [`SurfaceScratch`].
    pub(crate) fn scratch(&mut self) -> Result<SurfaceScratch<'_>, lense_core::Error> {
        SurfaceScratch::new(&mut self.normals, &mut self.slots, &mut self.cells)
    }
}

/// Estimates the normals of `cloud` (spec §5); returns them and the count of valid ones.
pub fn estimate_normals(
    cloud: &Cloud<'_>,
    params: &NormalParams,
) -> Result<(Vec<Normal>, usize), lense_core::Error> {
    let mut b = SurfaceBuffers::new(cloud.len());
    let valid = normals::estimate(cloud, params, &mut b.slots, &mut b.cells, &mut b.normals)?;
    b.normals.truncate(cloud.len());
    Ok((b.normals, valid))
}

/// The normals stored in a file (`normal_x/y/z`, curvature if present), or `None` if the
/// file has none. Non-finite components make a normal invalid.
pub fn normals_from_file(cloud: &PointCloud) -> Option<Vec<Normal>> {
    let normals = cloud.normals.as_ref()?;
    let curvature = |i: usize| cloud.curvatures.as_ref().and_then(|c| c.get(i)).copied();
    Some(
        normals
            .iter()
            .enumerate()
            .map(|(i, &n)| {
                let normal = Normal {
                    n,
                    curvature: curvature(i).unwrap_or(f32::NAN),
                };
                if normal.is_valid() {
                    normal
                } else {
                    Normal::INVALID
                }
            })
            .collect(),
    )
}

/// VFH of `cloud` with `normals` (spec §3).
pub fn vfh(
    cloud: &Cloud<'_>,
    normals: &[Normal],
    params: &vfh::VfhParams,
) -> Result<[f32; vfh::LEN], lense_core::Error> {
    let mut out = [0.0; vfh::LEN];
    vfh::describe(cloud, normals, params, &mut out)?;
    Ok(out)
}

/// GRSD of `cloud` with `normals` (spec §4, nearest-first RSD reference, the default).
pub fn grsd(
    cloud: &Cloud<'_>,
    normals: &[Normal],
    params: &grsd::GrsdParams,
) -> Result<[f32; grsd::LEN], lense_core::Error> {
    grsd_ordered(cloud, normals, params, NeighbourOrder::NearestFirst)
}

/// GRSD of `cloud` with `normals` and the RSD reference rule `order` (spec §4.3):
/// [`NeighbourOrder::PclStock`] builds PCL's FLANN kd-tree over the cloud and reproduces
/// stock PCL `GRSDEstimation`.
pub fn grsd_ordered(
    cloud: &Cloud<'_>,
    normals: &[Normal],
    params: &grsd::GrsdParams,
    order: NeighbourOrder,
) -> Result<[f32; grsd::LEN], lense_core::Error> {
    let SurfaceBuffers {
        mut slots,
        mut cells,
        ..
    } = SurfaceBuffers::new(cloud.len());
    let mut out = [0.0; grsd::LEN];
    match order {
        NeighbourOrder::NearestFirst => {
            grsd::describe(cloud, normals, params, &mut slots, &mut cells, &mut out)?;
        }
        NeighbourOrder::PclStock => {
            let mut index = vec![0u32; cloud.len()];
            let mut nodes = vec![Node::default(); flann_kdtree::node_scratch_len(cloud.len())];
            let tree = KdTree::build(cloud, &mut index, &mut nodes)?;
            let mut stack = vec![Frame::default(); tree.depth()];
            grsd::describe_pcl_stock(
                &tree, normals, params, &mut slots, &mut cells, &mut stack, &mut out,
            )?;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use lense_core::Point;

    #[test]
    fn file_normals_keep_alignment_and_mark_nan_invalid() {
        let mut pc = PointCloud::from_points(vec![Point::xyz(0.0, 0.0, 1.0); 2]);
        assert!(normals_from_file(&pc).is_none());
        pc.normals = Some(vec![[0.0, 0.0, -1.0], [f32::NAN, 0.0, 0.0]]);
        pc.curvatures = Some(vec![0.25, 0.0]);
        let n = normals_from_file(&pc).unwrap();
        assert_eq!(
            n[0],
            Normal {
                n: [0.0, 0.0, -1.0],
                curvature: 0.25
            }
        );
        assert!(!n[1].is_valid());
    }

    #[test]
    fn wrappers_run_the_core_on_a_sheet() {
        let pts: Vec<Point> = (0..400)
            .map(|i| {
                Point::xyz(
                    0.005 + (i % 20) as f32 * 0.01,
                    0.005 + (i / 20) as f32 * 0.01,
                    1.0,
                )
            })
            .collect();
        let cloud = Cloud::new(&pts).unwrap();
        let (n, valid) = estimate_normals(&cloud, &NormalParams::default()).unwrap();
        assert_eq!(valid, 400);
        assert!(n.iter().all(|n| (n.n[2] + 1.0).abs() < 1e-5));
        let h = grsd(&cloud, &n, &grsd::GrsdParams::default()).unwrap();
        assert_eq!((h[6], h[10]), (168.0, 332.0));
        // Equal normals: the reference does not matter, the stock order agrees.
        let params = grsd::GrsdParams::default();
        let stock = grsd_ordered(&cloud, &n, &params, NeighbourOrder::PclStock).unwrap();
        assert_eq!(stock, h);
        let v = vfh(&cloud, &n, &vfh::VfhParams::default()).unwrap();
        assert!((v[180..].iter().sum::<f32>() - 100.0).abs() < 1e-3);
    }
}
