//! The four handcrafted global descriptors of the paper (§3.1) as registry kinds: GOOD,
//! ESF, VFH and GRSD, each with its parameters (`../shared/spec/descriptors.md`).
//! [`Handcrafted::describe`] is the one place the host computes them.

use super::{DefaultValue, Describe, Kind, Param, ParamType, RepresentationError};
use lense_core::{
    Error, Esf, EsfParams, Good, GoodParams, Grsd, GrsdParams, NormalParams, Point, Representation,
    SurfaceScratch, Vfh,
    descriptor::{esf, good, grsd, vfh},
    geometry::{
        normals::Normal,
        spatial::{Cell, Slot},
    },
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
                let mut s = SurfaceBuffers::new(vfh::scratch_len(n));
                Vfh::new(normals(normal_radius_m), s.scratch()?)?.describe(points, out)?;
            }
            Handcrafted::Grsd {
                normal_radius_m,
                grsd_radius_m,
            } => {
                let mut s = SurfaceBuffers::new(grsd::scratch_len(n));
                let params = GrsdParams {
                    radius_m: grsd_radius_m,
                };
                Grsd::new(normals(normal_radius_m), params, s.scratch()?)?.describe(points, out)?;
            }
        }
        Ok(())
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
