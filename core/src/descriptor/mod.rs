//! The handcrafted global descriptors of an object view (paper §3.1; their exact reference
//! behaviour is specified in the repository's companion data, `../shared/spec/descriptors.md`):
//! GOOD, ESF, VFH and GRSD.
//!
//! Every descriptor keeps one contract, so that adding one touches its own module and the
//! place that names it:
//!
//! | | GOOD | ESF | VFH | GRSD |
//! |---|---|---|---|---|
//! | parameters | [`GoodParams`](good::GoodParams) | [`EsfParams`](esf::EsfParams) | [`NormalParams`] | [`NormalParams`], [`GrsdParams`](grsd::GrsdParams) |
//! | output length | [`good::len`]`(bins)` | [`esf::LEN`] | [`vfh::LEN`] | [`grsd::LEN`] |
//! | scratch for n points | [`good::scratch_len`] (none) | [`esf::scratch_len`] (`u32` words) | [`vfh::scratch_len`] ([`SurfaceScratch`]) | [`grsd::scratch_len`] ([`SurfaceScratch`]) |
//! | representation | [`Good`] | [`Esf`] | [`Vfh`] | [`Grsd`] |
//!
//! A representation's `new` takes the parameters and the caller's scratch and checks both
//! once; its [`Representation::describe`](crate::Representation::describe) checks the view ([`Cloud::new`]: non-empty,
//! finite) and writes into the caller's buffer of length [`Representation::dim`](crate::Representation::dim); every
//! failure is an [`Error`]. VFH and GRSD are L1-normalised ([`normalize_l1`]), GOOD's
//! projections and ESF's blocks are normalised by construction. The raw functions of each
//! module (`describe`) give the reference outputs the specification defines.

pub mod esf;
pub mod good;
pub mod grsd;
pub mod vfh;

pub use esf::Esf;
pub use good::Good;
pub use grsd::Grsd;
pub use vfh::Vfh;

use crate::geometry::normals::{self, Normal, NormalParams};
use crate::geometry::spatial::{Cell, Slot};
use crate::{Cloud, Error};

/// Working memory of the surface descriptors (VFH, GRSD) for views of up to
/// [`SurfaceScratch::capacity`] points: one normal and one grid slot per point, and one grid
/// cell per occupied cell of the neighbour grid ([`SurfaceScratch::len`] cells are always
/// enough: every point in its own cell). On a host, about 170 bytes a point; sized once, it
/// never grows. A firmware that knows its views can lend far fewer cells than points (a
/// 2 600-point object view occupies about 60 cells of 3 cm, a cell is 128 bytes on a
/// Cortex-M): a view that occupies more cells than lent is refused with
/// [`Error::BufferTooSmall`].
#[derive(Debug)]
pub struct SurfaceScratch<'s> {
    normals: &'s mut [Normal],
    slots: &'s mut [Slot],
    cells: &'s mut [Cell],
}

impl<'s> SurfaceScratch<'s> {
    /// Length of each of the three slices for views of up to `max_points` points.
    pub const fn len(max_points: usize) -> usize {
        max_points
    }

    /// Scratch over the caller's slices; its capacity is the shorter of `normals` and
    /// `slots`. Fails when one of the three is empty.
    pub fn new(
        normals: &'s mut [Normal],
        slots: &'s mut [Slot],
        cells: &'s mut [Cell],
    ) -> Result<Self, Error> {
        let shortest = normals.len().min(slots.len()).min(cells.len());
        if shortest == 0 {
            return Err(Error::BufferTooSmall { needed: 1, got: 0 });
        }
        Ok(SurfaceScratch {
            normals,
            slots,
            cells,
        })
    }

    /// Most points a view may have (it must also occupy at most as many grid cells as
    /// were lent).
    pub fn capacity(&self) -> usize {
        self.normals.len().min(self.slots.len())
    }

    /// Estimates the normals of `cloud` into the scratch; returns them (one per point) and
    /// the grid buffers, free again for the descriptor. Fails with
    /// [`Error::CapacityExceeded`] for a view larger than the scratch.
    pub(crate) fn normals_of(
        &mut self,
        cloud: &Cloud<'_>,
        params: &NormalParams,
    ) -> Result<Estimated<'_>, Error> {
        let capacity = self.capacity();
        let n = cloud.len();
        if n > capacity {
            return Err(Error::CapacityExceeded { capacity });
        }
        let (normals, slots, cells) = (
            self.normals
                .get_mut(..n)
                .ok_or(Error::CapacityExceeded { capacity })?,
            self.slots
                .get_mut(..n)
                .ok_or(Error::CapacityExceeded { capacity })?,
            &mut *self.cells,
        );
        normals::estimate(cloud, params, slots, cells, normals)?;
        Ok(Estimated {
            normals,
            slots,
            cells,
        })
    }
}

/// A view's normals in a [`SurfaceScratch`], and its grid buffers free for the descriptor.
pub(crate) struct Estimated<'a> {
    pub(crate) normals: &'a [Normal],
    pub(crate) slots: &'a mut [Slot],
    pub(crate) cells: &'a mut [Cell],
}

/// Divides `h` by its L1 norm so it sums to 1 whatever the number of points: how VFH and
/// GRSD are made comparable across views for k-NN (PCL's raw VFH blocks sum to 100 each,
/// GRSD's bins count voxel pairs, which grow with the view's size; the authors' code used raw
/// counts, which weigh large views more). An all-zero histogram stays zero; a non-finite
/// one is an error and is left unchanged.
pub fn normalize_l1(h: &mut [f32]) -> Result<(), Error> {
    let total: f64 = h.iter().map(|v| f64::from(v.abs())).sum();
    if !total.is_finite() {
        return Err(Error::InvalidParameter("histogram has a non-finite value"));
    }
    if total == 0.0 {
        return Ok(());
    }
    for v in h.iter_mut() {
        *v = (f64::from(*v) / total) as f32;
    }
    Ok(())
}

/// `out` as an array of the descriptor's length, or [`Error::DimensionMismatch`].
pub(crate) fn fixed_out<const N: usize>(out: &mut [f32]) -> Result<&mut [f32; N], Error> {
    let got = out.len();
    out.try_into()
        .map_err(|_| Error::DimensionMismatch { expected: N, got })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Point;
    use crate::representation::Representation;
    use std::vec;
    use std::vec::Vec;

    /// Two faces of a 6 cm × 4 cm box sampled every 5 mm, as a sensor 1 m away sees them.
    fn box_view() -> Vec<Point> {
        let mut pts = Vec::new();
        for i in 0..=12 {
            for j in 0..=8 {
                let (x, y) = (i as f32 * 0.005 - 0.03, j as f32 * 0.005 - 0.02);
                pts.push(Point::xyz(x, y, 1.0));
                pts.push(Point::xyz(x, 0.02, 1.0 + j as f32 * 0.005));
            }
        }
        pts
    }

    /// The contract every descriptor keeps, checked the same way for all four.
    fn keeps_the_contract(rep: &mut dyn Representation<[Point], Error = Error>, name: &str) {
        let pts = box_view();
        assert_eq!(rep.name(), name);
        let mut out = vec![0.0f32; rep.dim()];
        rep.describe(&pts, &mut out).unwrap();
        assert!(out.iter().all(|v| v.is_finite() && *v >= 0.0), "{name}");
        let sum: f32 = out.iter().sum();
        let expected = if name == "good" { 3.0 } else { 1.0 };
        assert!((sum - expected).abs() < 1e-3, "{name}: sums to {sum}");
        // Deterministic.
        let mut again = vec![0.0f32; rep.dim()];
        rep.describe(&pts, &mut again).unwrap();
        assert_eq!(out, again, "{name}");
        // Errors, never panics.
        assert_eq!(
            rep.describe(&[], &mut out),
            Err(Error::EmptyCloud),
            "{name}"
        );
        let nan = [Point::xyz(f32::NAN, 0.0, 0.0)];
        assert!(rep.describe(&nan, &mut out).is_err(), "{name}");
        let mut short = vec![0.0f32; rep.dim() - 1];
        assert_eq!(
            rep.describe(&pts, &mut short),
            Err(Error::DimensionMismatch {
                expected: rep.dim(),
                got: rep.dim() - 1
            }),
            "{name}"
        );
    }

    #[test]
    fn every_descriptor_keeps_the_contract() {
        let n = box_view().len();
        keeps_the_contract(&mut Good::new(good::GoodParams::default()).unwrap(), "good");
        let mut words = vec![0u32; esf::scratch_len(n)];
        let mut esf = Esf::new(esf::EsfParams::default(), &mut words).unwrap();
        keeps_the_contract(&mut esf, "esf");
        let len = vfh::scratch_len(n);
        let (mut nv, mut sv, mut cv) = (
            vec![Normal::INVALID; len],
            vec![Slot::default(); len],
            vec![Cell::default(); len],
        );
        let scratch = SurfaceScratch::new(&mut nv, &mut sv, &mut cv).unwrap();
        let mut vfh = Vfh::new(NormalParams::default(), scratch).unwrap();
        keeps_the_contract(&mut vfh, "vfh");
        let len = grsd::scratch_len(n);
        let (mut ng, mut sg, mut cg) = (
            vec![Normal::INVALID; len],
            vec![Slot::default(); len],
            vec![Cell::default(); len],
        );
        let scratch = SurfaceScratch::new(&mut ng, &mut sg, &mut cg).unwrap();
        let mut grsd = Grsd::new(
            NormalParams::default(),
            grsd::GrsdParams::default(),
            scratch,
        )
        .unwrap();
        keeps_the_contract(&mut grsd, "grsd");
    }

    #[test]
    fn parameters_and_scratch_are_checked_at_construction() {
        let bad_bins = good::GoodParams {
            bins: 0,
            ..Default::default()
        };
        assert!(Good::new(bad_bins).is_err());
        let mut words = vec![0u32; esf::SCRATCH_LEN - 1];
        assert!(Esf::new(esf::EsfParams::default(), &mut words).is_err());
        let (mut n, mut s, mut c) = (vec![Normal::INVALID; 4], vec![Slot::default(); 4], vec![]);
        assert!(SurfaceScratch::new(&mut n, &mut s, &mut c).is_err());
        let mut c = vec![Cell::default(); 4];
        let bad_radius = NormalParams {
            radius_m: -1.0,
            ..Default::default()
        };
        let scratch = SurfaceScratch::new(&mut n, &mut s, &mut c).unwrap();
        assert!(Vfh::new(bad_radius, scratch).is_err());
    }

    #[test]
    fn a_view_larger_than_the_scratch_is_refused() {
        let pts = box_view();
        let len = pts.len() - 1;
        let (mut n, mut s, mut c) = (
            vec![Normal::INVALID; len],
            vec![Slot::default(); len],
            vec![Cell::default(); len],
        );
        let scratch = SurfaceScratch::new(&mut n, &mut s, &mut c).unwrap();
        assert_eq!(scratch.capacity(), len);
        let mut vfh = Vfh::new(NormalParams::default(), scratch).unwrap();
        let mut out = [0.0f32; vfh::LEN];
        assert_eq!(
            vfh.describe(&pts, &mut out),
            Err(Error::CapacityExceeded { capacity: len })
        );
    }

    #[test]
    fn fewer_cells_than_points_serve_a_view_that_occupies_fewer() {
        let pts = box_view();
        let n = pts.len();
        let mut full = [0.0f32; vfh::LEN];
        let (mut nv, mut sv, mut cv) = (
            vec![Normal::INVALID; n],
            vec![Slot::default(); n],
            vec![Cell::default(); n],
        );
        let scratch = SurfaceScratch::new(&mut nv, &mut sv, &mut cv).unwrap();
        Vfh::new(NormalParams::default(), scratch)
            .unwrap()
            .describe(&pts, &mut full)
            .unwrap();
        // The box (6 cm x 4 cm x 4 cm) spans 3 x 2 x 2 cells of 3 cm: at most 12 occupied.
        let mut few = vec![Cell::default(); 12];
        let scratch = SurfaceScratch::new(&mut nv, &mut sv, &mut few).unwrap();
        assert_eq!(scratch.capacity(), n);
        let mut out = [0.0f32; vfh::LEN];
        Vfh::new(NormalParams::default(), scratch)
            .unwrap()
            .describe(&pts, &mut out)
            .unwrap();
        assert_eq!(out, full);
        let mut one = vec![Cell::default(); 1];
        let scratch = SurfaceScratch::new(&mut nv, &mut sv, &mut one).unwrap();
        let got = Vfh::new(NormalParams::default(), scratch)
            .unwrap()
            .describe(&pts, &mut out);
        assert!(
            matches!(got, Err(Error::BufferTooSmall { got: 1, .. })),
            "{got:?}"
        );
    }

    #[test]
    fn normalize_l1_sums_to_one_keeps_zero_and_rejects_non_finite() {
        let mut h = [2.0f32, 0.0, 6.0];
        normalize_l1(&mut h).unwrap();
        assert_eq!(h, [0.25, 0.0, 0.75]);
        let mut z = [0.0f32; 4];
        normalize_l1(&mut z).unwrap();
        assert_eq!(z, [0.0; 4]);
        let mut nan = [f32::NAN, 1.0];
        assert!(normalize_l1(&mut nan).is_err());
        assert!(nan[1] == 1.0);
    }
}
