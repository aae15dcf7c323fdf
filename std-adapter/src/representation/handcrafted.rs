//! The four handcrafted global descriptors of the paper (§3.1) as registry kinds: GOOD,
//! ESF, VFH and GRSD, each with its parameters (`../shared/spec/descriptors.md`).
//! [`Handcrafted::describe`] is the one place the host computes them.

use super::{DefaultValue, Describe, Kind, Param, ParamType, RepresentationError};
use crate::surface;
use lense_core::{
    Cloud, Error, Point,
    descriptor::{esf, good, grsd, vfh},
    normals::NormalParams,
};

/// GOOD (Kasaei et al. 2016): `bins` per side of each of its three projections.
pub static GOOD: Kind = Kind {
    name: "good",
    about: "GOOD, 3·bins² values (paper's best: 9 bins)",
    params: &[Param {
        key: "bins",
        ty: ParamType::Count { min: 1, max: 64 },
        default: DefaultValue::Value("9"),
        legacy: Some("9"),
        about: "bins per side of each projection",
    }],
    build: |spec, _| {
        let bins = spec.count("bins")? as usize;
        Ok(Box::new(Handcrafted::Good { bins }))
    },
};

/// ESF (Wohlkinger & Vincze 2011): its triangle sampling seeded with `seed`.
pub static ESF: Kind = Kind {
    name: "esf",
    about: "ESF, 640 values",
    params: &[Param {
        key: "seed",
        ty: ParamType::Count {
            min: 0,
            max: u32::MAX as u64,
        },
        default: DefaultValue::Value("1704067200"),
        legacy: Some("1704067200"),
        about: "seed of the glibc-compatible rand() (the reference's frozen clock)",
    }],
    build: |spec, _| {
        let seed = u32::try_from(spec.count("seed")?).unwrap_or(esf::REFERENCE_SEED);
        Ok(Box::new(Handcrafted::Esf { seed }))
    },
};

/// The normal-estimation radius of VFH and GRSD.
const NORMAL_RADIUS: Param = Param {
    key: "radius",
    ty: ParamType::Metres,
    default: DefaultValue::Value("0.03"),
    legacy: Some("0.03"),
    about: "normal-estimation radius, metres (the authors' experiments: 0.03)",
};

/// VFH (Rusu et al. 2010) over normals estimated at `radius`, L1-normalised.
pub static VFH: Kind = Kind {
    name: "vfh",
    about: "VFH, 308 values, L1-normalised",
    params: &[NORMAL_RADIUS],
    build: |spec, _| {
        let normal_radius_m = spec.metres("radius")?;
        Ok(Box::new(Handcrafted::Vfh { normal_radius_m }))
    },
};

/// GRSD (Marton et al.) over normals estimated at `radius`, voxel and RSD radius
/// `grsd_radius`, L1-normalised.
pub static GRSD: Kind = Kind {
    name: "grsd",
    about: "GRSD, 21 values, L1-normalised",
    params: &[
        NORMAL_RADIUS,
        Param {
            key: "grsd_radius",
            ty: ParamType::Metres,
            default: DefaultValue::Value("0.05"),
            legacy: Some("0.05"),
            about: "GRSD voxel size and RSD radius, metres",
        },
    ],
    build: |spec, _| {
        Ok(Box::new(Handcrafted::Grsd {
            normal_radius_m: spec.metres("radius")?,
            grsd_radius_m: spec.metres("grsd_radius")?,
        }))
    },
};

/// A handcrafted descriptor with its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Handcrafted {
    Good {
        bins: usize,
    },
    Esf {
        seed: u32,
    },
    Vfh {
        normal_radius_m: f64,
    },
    Grsd {
        normal_radius_m: f64,
        grsd_radius_m: f64,
    },
}

impl Describe for Handcrafted {
    fn dim(&self) -> usize {
        match self {
            Handcrafted::Good { bins } => good::len(*bins),
            Handcrafted::Esf { .. } => esf::LEN,
            Handcrafted::Vfh { .. } => vfh::LEN,
            Handcrafted::Grsd { .. } => grsd::LEN,
        }
    }

    /// Every handcrafted descriptor the host computes, computed here.
    fn describe(
        &self,
        points: &[Point],
        viewpoint: [f32; 3],
        out: &mut [f32],
    ) -> Result<(), RepresentationError> {
        let cloud = Cloud::new(points)?;
        let normals = |radius_m| {
            let params = NormalParams {
                radius_m,
                viewpoint,
            };
            surface::estimate_normals(&cloud, &params).map(|(n, _)| n)
        };
        match *self {
            Handcrafted::Good { bins } => {
                let params = good::GoodParams {
                    bins,
                    ..good::GoodParams::default()
                };
                good::describe(&cloud, &params, out)?;
            }
            Handcrafted::Esf { seed } => {
                let mut scratch = vec![0u32; esf::scratch_len()];
                esf::describe(&cloud, seed, &mut scratch, fixed(out)?)?;
            }
            Handcrafted::Vfh { normal_radius_m } => {
                let normals = normals(normal_radius_m)?;
                let h = surface::vfh(&cloud, &normals, &vfh::VfhParams { viewpoint })?;
                out.copy_from_slice(&h);
                normalise(out)?;
            }
            Handcrafted::Grsd {
                normal_radius_m,
                grsd_radius_m,
            } => {
                let normals = normals(normal_radius_m)?;
                let params = grsd::GrsdParams {
                    radius_m: grsd_radius_m,
                };
                out.copy_from_slice(&surface::grsd(&cloud, &normals, &params)?);
                normalise(out)?;
            }
        }
        Ok(())
    }
}

/// How VFH and GRSD are made comparable across views for k-NN: each histogram is divided by
/// its L1 norm, so it sums to 1 whatever the number of points (PCL's raw VFH blocks sum to
/// 100 each, GRSD's bins count voxel pairs, which grow with the view's size). An all-zero
/// histogram stays zero.
fn normalise(h: &mut [f32]) -> Result<(), Error> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_histograms_stay_zero() {
        let mut zero = [0.0f32; 4];
        normalise(&mut zero).unwrap();
        assert_eq!(zero, [0.0; 4]);
        let mut h = [1.0f32, 3.0];
        normalise(&mut h).unwrap();
        assert_eq!(h, [0.25, 0.75]);
    }
}
