//! Representations by name on a host (paper §3.1): `good`, `esf`, `vfh`, `grsd` with their
//! parameters, computed from a point slice with Vec-backed scratch, usable directly or as a
//! [`Representation`] member of a host ensemble. The CNN representation lives in
//! [`crate::deep`].

use crate::surface;
use lense_core::{
    Cloud, Error, Point,
    descriptor::{esf, good, grsd, vfh},
    geometry::normals::NormalParams,
    learning::learner::Representation,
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
    /// VFH over normals estimated with `normal_radius_m`, L1-normalised (see [`normalise`]).
    Vfh {
        /// Normal estimation radius, metres.
        normal_radius_m: f64,
    },
    /// GRSD over normals estimated with `normal_radius_m`, voxel/RSD radius
    /// `grsd_radius_m`, L1-normalised (see [`normalise`]).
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

    /// Describes the view `points` (sensor at `viewpoint`, metres) into `out`.
    pub fn describe_into(
        &self,
        points: &[Point],
        viewpoint: [f32; 3],
        out: &mut [f32],
    ) -> Result<(), Error> {
        let cloud = Cloud::new(points)?;
        let got = out.len();
        if got != self.dim() {
            return Err(Error::DimensionMismatch {
                expected: self.dim(),
                got,
            });
        }
        match *self {
            Descriptor::Good { bins } => {
                let params = good::GoodParams {
                    bins,
                    ..good::GoodParams::default()
                };
                good::describe(&cloud, &params, out).map(|_| ())
            }
            Descriptor::Esf { seed } => {
                let mut scratch = vec![0u32; esf::scratch_len()];
                esf::describe(&cloud, seed, &mut scratch, fixed(out)?)
            }
            Descriptor::Vfh { normal_radius_m } => {
                let (normals, _) =
                    surface::estimate_normals(&cloud, &normal_params(normal_radius_m, viewpoint))?;
                out.copy_from_slice(&surface::vfh(
                    &cloud,
                    &normals,
                    &vfh::VfhParams { viewpoint },
                )?);
                normalise(out)
            }
            Descriptor::Grsd {
                normal_radius_m,
                grsd_radius_m,
            } => {
                let (normals, _) =
                    surface::estimate_normals(&cloud, &normal_params(normal_radius_m, viewpoint))?;
                let params = grsd::GrsdParams {
                    radius_m: grsd_radius_m,
                };
                out.copy_from_slice(&surface::grsd(&cloud, &normals, &params)?);
                normalise(out)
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

fn normal_params(radius_m: f64, viewpoint: [f32; 3]) -> NormalParams {
    NormalParams {
        radius_m,
        viewpoint,
    }
}

/// How VFH and GRSD are made comparable across views for k-NN: each histogram is divided by
/// its L1 norm, so it sums to 1 whatever the number of points (PCL's raw VFH blocks sum to
/// 100 each, GRSD's bins count voxel pairs, which grow with the view's size). An all-zero
/// histogram stays zero.
pub fn normalise(h: &mut [f32]) -> Result<(), Error> {
    match vfh::normalize_l1(h) {
        Ok(()) => Ok(()),
        Err(_) if h.iter().all(|v| *v == 0.0) => Ok(()),
        Err(e) => Err(e),
    }
}

fn fixed<const N: usize>(out: &mut [f32]) -> Result<&mut [f32; N], Error> {
    let got = out.len();
    out.try_into()
        .map_err(|_| Error::DimensionMismatch { expected: N, got })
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
            &Cloud::new(&pts).unwrap(),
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
        let mut zero = [0.0f32; 4];
        normalise(&mut zero).unwrap();
        assert_eq!(zero, [0.0; 4]);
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
