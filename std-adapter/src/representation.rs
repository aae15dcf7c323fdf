//! Representations by name on a host (paper §3.1): `good`, `esf`, `vfh`, `grsd` with their
//! parameters, computed from a point slice with Vec-backed scratch, usable directly or as a
//! [`Representation`] member of a host ensemble. The CNN representation lives in
//! [`crate::deep`].

use lense_core::{
    Error, Esf, EsfParams, Good, GoodParams, Grsd, GrsdParams, NormalParams, Point, Representation,
    SurfaceScratch, Vfh,
    descriptor::{esf, good, grsd, vfh},
    geometry::{
        normals::Normal,
        spatial::{Cell, Slot},
    },
};
use serde::{Deserialize, Serialize};

/// A handcrafted global descriptor and its parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Descriptor {
    /// GOOD with `bins` per side (paper's best: 9).
    Good {
        /// Bins per side.
        bins: usize,
    },
    /// ESF, its triangle sampling seeded with `seed`.
    Esf {
        /// glibc `rand()` seed.
        seed: u32,
    },
    /// VFH over normals estimated with `normal_radius_m`, L1-normalised ([`lense_core::descriptor::normalize_l1`]).
    Vfh {
        /// Normal estimation radius, metres.
        normal_radius_m: f64,
    },
    /// GRSD over normals estimated with `normal_radius_m`, voxel/RSD radius
    /// `grsd_radius_m`, L1-normalised ([`lense_core::descriptor::normalize_l1`]).
    Grsd {
        /// Normal estimation radius, metres.
        normal_radius_m: f64,
        /// GRSD voxel size and RSD radius, metres.
        grsd_radius_m: f64,
    },
}

/// Default normal radius for VFH and GRSD: 0.03 m, the authors' experiment setting
/// (spec `descriptors.md` §1.11) and the reference outputs'.
pub const DEFAULT_NORMAL_RADIUS_M: f64 = 0.03;
/// Default GRSD radius: 0.05 m (the authors' experiments).
pub const DEFAULT_GRSD_RADIUS_M: f64 = 0.05;

impl Descriptor {
    /// The four handcrafted descriptors with their defaults, in the paper's order.
    pub const ALL: [Descriptor; 4] = [
        Descriptor::Good { bins: 9 },
        Descriptor::Esf {
            seed: esf::REFERENCE_SEED,
        },
        Descriptor::Vfh {
            normal_radius_m: DEFAULT_NORMAL_RADIUS_M,
        },
        Descriptor::Grsd {
            normal_radius_m: DEFAULT_NORMAL_RADIUS_M,
            grsd_radius_m: DEFAULT_GRSD_RADIUS_M,
        },
    ];

    /// The descriptor called `name` with default parameters.
    pub fn from_name(name: &str) -> Option<Descriptor> {
        Descriptor::ALL.into_iter().find(|d| d.name() == name)
    }

    /// `good`, `esf`, `vfh` or `grsd`.
    pub const fn name(&self) -> &'static str {
        match self {
            Descriptor::Good { .. } => "good",
            Descriptor::Esf { .. } => "esf",
            Descriptor::Vfh { .. } => "vfh",
            Descriptor::Grsd { .. } => "grsd",
        }
    }

    /// Length of the feature vector.
    pub const fn dim(&self) -> usize {
        match self {
            Descriptor::Good { bins } => good::len(*bins),
            Descriptor::Esf { .. } => esf::LEN,
            Descriptor::Vfh { .. } => vfh::LEN,
            Descriptor::Grsd { .. } => grsd::LEN,
        }
    }

    /// Describes the view `points` (sensor at `viewpoint`, metres) into `out`, with the
    /// core's representation of this descriptor ([`lense_core::descriptor`]) over scratch
    /// sized for the view.
    pub fn describe_into(
        &self,
        points: &[Point],
        viewpoint: [f32; 3],
        out: &mut [f32],
    ) -> Result<(), Error> {
        let n = points.len();
        let surface = |radius_m: f64| NormalParams {
            radius_m,
            viewpoint,
        };
        match *self {
            Descriptor::Good { bins } => {
                let params = GoodParams {
                    bins,
                    ..GoodParams::default()
                };
                Good::new(params)?.describe(points, out)
            }
            Descriptor::Esf { seed } => {
                let mut words = vec![0u32; esf::FAST_SCRATCH_LEN];
                Esf::new(EsfParams { seed }, &mut words)?.describe(points, out)
            }
            Descriptor::Vfh { normal_radius_m } => {
                let mut s = SurfaceBuffers::new(vfh::scratch_len(n));
                Vfh::new(surface(normal_radius_m), s.scratch()?)?.describe(points, out)
            }
            Descriptor::Grsd {
                normal_radius_m,
                grsd_radius_m,
            } => {
                let mut s = SurfaceBuffers::new(grsd::scratch_len(n));
                let params = GrsdParams {
                    radius_m: grsd_radius_m,
                };
                Grsd::new(surface(normal_radius_m), params, s.scratch()?)?.describe(points, out)
            }
        }
    }

    /// Describes the view `points` (sensor at `viewpoint`) into a new vector.
    pub fn describe(&self, points: &[Point], viewpoint: [f32; 3]) -> Result<Vec<f32>, Error> {
        let mut out = vec![0.0; self.dim()];
        self.describe_into(points, viewpoint, &mut out)?;
        Ok(out)
    }
}

/// Vec-backed [`SurfaceScratch`] slices for a view of `n` points.
struct SurfaceBuffers {
    normals: Vec<Normal>,
    slots: Vec<Slot>,
    cells: Vec<Cell>,
}

impl SurfaceBuffers {
    fn new(n: usize) -> Self {
        let n = n.max(1);
        SurfaceBuffers {
            normals: vec![Normal::INVALID; n],
            slots: vec![Slot::default(); n],
            cells: vec![Cell::default(); n],
        }
    }

    fn scratch(&mut self) -> Result<SurfaceScratch<'_>, Error> {
        SurfaceScratch::new(&mut self.normals, &mut self.slots, &mut self.cells)
    }
}

/// A [`Descriptor`] as an ensemble member's representation over point slices, with the
/// sensor at `viewpoint`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandcraftedRepresentation {
    /// The descriptor.
    pub descriptor: Descriptor,
    /// Sensor origin, metres.
    pub viewpoint: [f32; 3],
}

impl Representation<[Point]> for HandcraftedRepresentation {
    type Error = Error;
    fn name(&self) -> &str {
        self.descriptor.name()
    }
    fn dim(&self) -> usize {
        self.descriptor.dim()
    }
    fn describe(&mut self, view: &[Point], out: &mut [f32]) -> Result<(), Error> {
        self.descriptor.describe_into(view, self.viewpoint, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 6 cm × 4 cm box surface sampled every 5 mm, as a sensor 1 m away sees it.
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

    #[test]
    fn names_dims_and_agreement_with_the_core() {
        let pts = box_view();
        for d in Descriptor::ALL {
            assert_eq!(Descriptor::from_name(d.name()), Some(d));
            let v = d.describe(&pts, [0.0; 3]).unwrap();
            assert_eq!(v.len(), d.dim(), "{}", d.name());
            assert!(v.iter().all(|x| x.is_finite()), "{}", d.name());
        }
        assert_eq!(Descriptor::from_name("sift"), None);
        let mut direct = vec![0.0; 243];
        good::describe(
            &lense_core::Cloud::new(&pts).unwrap(),
            &good::GoodParams::default(),
            &mut direct,
        )
        .unwrap();
        assert_eq!(Descriptor::ALL[0].describe(&pts, [0.0; 3]).unwrap(), direct);
    }

    #[test]
    fn vfh_and_grsd_are_normalised() {
        let pts = box_view();
        for d in &Descriptor::ALL[2..] {
            let v = d.describe(&pts, [0.0; 3]).unwrap();
            let sum: f32 = v.iter().sum();
            assert!((sum - 1.0).abs() < 1e-4, "{}: {sum}", d.name());
        }
    }

    #[test]
    fn bad_views_are_errors_not_panics() {
        for d in Descriptor::ALL {
            assert!(d.describe(&[], [0.0; 3]).is_err(), "{}", d.name());
            let nan = [Point::xyz(f32::NAN, 0.0, 0.0)];
            assert!(d.describe(&nan, [0.0; 3]).is_err(), "{}", d.name());
            let mut short = [0.0f32; 3];
            assert!(d.describe_into(&box_view(), [0.0; 3], &mut short).is_err());
        }
    }
}
