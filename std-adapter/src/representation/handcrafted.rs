//! The four handcrafted global descriptors of the paper (§3.1) as registry kinds: GOOD,
//! ESF, VFH and GRSD, each with its parameters (`../shared/spec/descriptors.md`).
//! `Handcrafted` is the one place the host computes them: as ensemble members (the core's
//! representations, VFH and GRSD L1-normalised) and raw for `lense describe`
//! ([`describe_raw`]).

use std::borrow::Cow;

use super::{DefaultValue, Describe, Kind, Param, ParamType, RepresentationError, Spec};
use crate::surface::{self, SurfaceBuffers};
use lense_core::{
    Cloud, Error, Esf, EsfParams, Good, GoodParams, Grsd, GrsdParams, NormalParams, Point,
    Representation, Vfh,
    descriptor::{esf, good, grsd, vfh},
    geometry::normals::Normal,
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
    build: |spec, _| Ok(Box::new(Handcrafted::of(spec)?)),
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
    build: |spec, _| Ok(Box::new(Handcrafted::of(spec)?)),
};

/// VFH (Rusu et al. 2010) over normals estimated at `radius`, L1-normalised. The default
/// radius, 0.006 m, is the paper's best (§4.3) and ours on the simulated restaurant set
/// (REPRODUCTION.md, "Parameters": 0.7692 ACA against 0.7617 at 0.03 m, the radius of the
/// reference outputs and of memory files written before the radius was a parameter).
pub static VFH: Kind = Kind {
    name: "vfh",
    about: "VFH, 308 values, L1-normalised",
    params: &[Param {
        key: "radius",
        ty: ParamType::Metres,
        default: DefaultValue::Value("0.006"),
        legacy: Some("0.03"),
        about: "normal-estimation radius, metres (paper's best and ours: 0.006)",
    }],
    build: |spec, _| Ok(Box::new(Handcrafted::of(spec)?)),
};

/// GRSD (Marton et al.) over normals estimated at `radius`, voxel and RSD radius
/// `grsd_radius`, L1-normalised. The default normal radius stays 0.03 m: on the simulated
/// restaurant set it is GRSD's best (REPRODUCTION.md, "Parameters": 0.5233 ACA, 0.4400 at
/// the paper's 0.006 m).
pub static GRSD: Kind = Kind {
    name: "grsd",
    about: "GRSD, 21 values, L1-normalised",
    params: &[
        Param {
            key: "radius",
            ty: ParamType::Metres,
            default: DefaultValue::Value("0.03"),
            legacy: Some("0.03"),
            about: "normal-estimation radius, metres (our best for GRSD: 0.03)",
        },
        Param {
            key: "grsd_radius",
            ty: ParamType::Metres,
            default: DefaultValue::Value("0.05"),
            legacy: Some("0.05"),
            about: "GRSD voxel size and RSD radius, metres",
        },
    ],
    build: |spec, _| Ok(Box::new(Handcrafted::of(spec)?)),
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

/// Where `lense describe` takes VFH's and GRSD's normals from.
#[derive(Debug, Clone, Copy)]
pub enum Normals<'a> {
    /// Estimated at the representation's radius, with the sensor at the viewpoint.
    Estimated,
    /// Given (e.g. read from the file), one per point.
    Given(&'a [Normal]),
}

/// The raw values of the handcrafted descriptor `spec` of `points` (sensor at `viewpoint`),
/// as the reference outputs give them: VFH and GRSD not normalised, over `normals`, GRSD's
/// RSD reference neighbour in `order` (`../shared/spec/descriptors.md` §4.3). For `lense
/// describe`; GOOD and ESF are the same values a member computes.
pub fn describe_raw(
    spec: &Spec,
    points: &[Point],
    viewpoint: [f32; 3],
    normals: Normals<'_>,
    order: grsd::NeighbourOrder,
) -> Result<Vec<f32>, RepresentationError> {
    let h = Handcrafted::of(spec)?;
    let mut out = vec![0.0; h.dim()];
    let cloud = Cloud::new(points)?;
    let normals_at = |radius_m| -> Result<Cow<'_, [Normal]>, Error> {
        match normals {
            Normals::Given(n) => Ok(Cow::Borrowed(n)),
            Normals::Estimated => {
                let params = NormalParams {
                    radius_m,
                    viewpoint,
                };
                Ok(Cow::Owned(surface::estimate_normals(&cloud, &params)?.0))
            }
        }
    };
    match h {
        Handcrafted::Good { .. } | Handcrafted::Esf { .. } => {
            h.describe(points, viewpoint, &mut out)?
        }
        Handcrafted::Vfh { normal_radius_m } => {
            let normals = normals_at(normal_radius_m)?;
            let params = vfh::VfhParams { viewpoint };
            out.copy_from_slice(&surface::vfh(&cloud, &normals, &params)?);
        }
        Handcrafted::Grsd {
            normal_radius_m,
            grsd_radius_m,
        } => {
            let normals = normals_at(normal_radius_m)?;
            let params = GrsdParams {
                radius_m: grsd_radius_m,
            };
            out.copy_from_slice(&surface::grsd_ordered(&cloud, &normals, &params, order)?);
        }
    }
    Ok(out)
}

impl Handcrafted {
    /// The descriptor `spec` names (an error for a kind that is not handcrafted).
    fn of(spec: &Spec) -> Result<Handcrafted, RepresentationError> {
        let kind = spec.kind();
        if std::ptr::eq(kind, &GOOD) {
            Ok(Handcrafted::Good {
                bins: spec.count("bins")? as usize,
            })
        } else if std::ptr::eq(kind, &ESF) {
            let seed = spec.count("seed")?;
            Ok(Handcrafted::Esf {
                seed: u32::try_from(seed).unwrap_or(esf::REFERENCE_SEED),
            })
        } else if std::ptr::eq(kind, &VFH) {
            Ok(Handcrafted::Vfh {
                normal_radius_m: spec.metres("radius")?,
            })
        } else if std::ptr::eq(kind, &GRSD) {
            Ok(Handcrafted::Grsd {
                normal_radius_m: spec.metres("radius")?,
                grsd_radius_m: spec.metres("grsd_radius")?,
            })
        } else {
            Err(RepresentationError::Syntax {
                text: spec.to_string(),
                reason: "not a handcrafted descriptor".into(),
            })
        }
    }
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

    /// Every handcrafted descriptor the host computes, computed here: with the core's
    /// representation of the descriptor ([`lense_core::descriptor`]), over scratch sized
    /// for the view.
    fn describe(
        &self,
        points: &[Point],
        viewpoint: [f32; 3],
        out: &mut [f32],
    ) -> Result<(), RepresentationError> {
        let n = points.len();
        let normals = |radius_m: f64| NormalParams {
            radius_m,
            viewpoint,
        };
        match *self {
            Handcrafted::Good { bins } => {
                let params = GoodParams {
                    bins,
                    ..GoodParams::default()
                };
                Good::new(params)?.describe(points, out)?;
            }
            Handcrafted::Esf { seed } => {
                let mut words = vec![0u32; esf::FAST_SCRATCH_LEN];
                Esf::new(EsfParams { seed }, &mut words)?.describe(points, out)?;
            }
            Handcrafted::Vfh { normal_radius_m } => {
                let mut s = SurfaceBuffers::new(n);
                Vfh::new(normals(normal_radius_m), s.scratch()?)?.describe(points, out)?;
            }
            Handcrafted::Grsd {
                normal_radius_m,
                grsd_radius_m,
            } => {
                let mut s = SurfaceBuffers::new(n);
                let params = GrsdParams {
                    radius_m: grsd_radius_m,
                };
                Grsd::new(normals(normal_radius_m), params, s.scratch()?)?.describe(points, out)?;
            }
        }
        Ok(())
    }
}
