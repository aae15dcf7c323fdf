//! `lense describe FILE --descriptor good|esf|vfh|grsd[(key=value,...)]`: one global
//! descriptor of one view (paper §3.1, `../shared/spec/descriptors.md`), as the registry
//! ([`lense::representation::describe_raw`]) computes it, printed as one line of
//! space-separated numbers, each the shortest decimal that reads back as the same f32 (the
//! reference harness's lines are the same numbers after their `NAME` field).
//!
//! VFH and GRSD need normals: estimated with PCL `NormalEstimation` semantics at
//! `--normal-radius` (viewpoint: `--viewpoint`, else the file's sensor origin), or read
//! from the file's `normal_x/y/z` with `--normals-from-file`. GRSD's RSD reference neighbour
//! is the point nearest to each voxel centroid unless `--grsd-order pcl-stock` asks for stock
//! PCL's FLANN order (spec §4.3; [`grsd::NeighbourOrder`]).

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::{Args as ClapArgs, ValueEnum};

use lense::io::{self, PointCloud};
use lense::representation::{self as registry, Normals, Spec};
use lense::{surface, view_limits};
use lense_core::descriptor::{grsd, normalize_l1};
use lense_core::geometry::normals::Normal;

/// Print one global descriptor of a point cloud.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// The view (.pcd or .ply).
    file: PathBuf,
    /// Which descriptor, with parameters if wanted: good, esf, vfh, grsd, `good(bins=5)`,
    /// `vfh(radius=0.02)`, `grsd(radius=0.03,grsd_radius=0.05)`.
    #[arg(long, value_parser = parse_spec)]
    descriptor: Spec,
    /// GOOD: bins per side of each projection (3·n² values) [default: 9].
    #[arg(long = "bins", alias = "good-bins")]
    good_bins: Option<usize>,
    /// ESF: seed of the glibc-compatible `rand()` [default: 1704067200, the reference's
    /// frozen clock].
    #[arg(long = "seed", alias = "esf-seed")]
    esf_seed: Option<u32>,
    /// VFH/GRSD: normal-estimation radius, metres [default: 0.03].
    #[arg(long)]
    normal_radius: Option<f64>,
    /// GRSD: voxel size and RSD radius, metres [default: 0.05].
    #[arg(long)]
    grsd_radius: Option<f64>,
    /// GRSD: which neighbour's normal is each cell's RSD reference.
    #[arg(long, value_enum, default_value_t = GrsdOrder::NearestFirst)]
    grsd_order: GrsdOrder,
    /// VFH/GRSD: use the normals stored in the file instead of estimating them.
    #[arg(long)]
    normals_from_file: bool,
    /// VFH/normals: viewpoint X Y Z in metres (default: the file's sensor origin).
    #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"], allow_negative_numbers = true)]
    viewpoint: Option<Vec<f32>>,
    /// Divide the output by its L1 norm (for k-NN; the reference values are raw).
    #[arg(long)]
    normalize: bool,
    /// Voxel-downsample (and say so) views of more points than this, bounding the time
    /// (0: describe every view as it is).
    #[arg(long, default_value_t = view_limits::DEFAULT_MAX_POINTS)]
    max_points: usize,
    /// Print one JSON object (file, descriptor with its parameters, length, values)
    /// instead of the line of numbers.
    #[arg(long)]
    json: bool,
}

fn parse_spec(text: &str) -> Result<Spec, String> {
    text.parse()
        .map_err(|e: registry::RepresentationError| e.to_string())
}

/// The `--grsd-order` values ([`grsd::NeighbourOrder`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum GrsdOrder {
    /// The surface point nearest to the voxel centroid (the default).
    NearestFirst,
    /// The first point of FLANN's unsorted radius search: stock PCL `GRSDEstimation`.
    PclStock,
}

impl From<GrsdOrder> for grsd::NeighbourOrder {
    fn from(order: GrsdOrder) -> Self {
        match order {
            GrsdOrder::NearestFirst => grsd::NeighbourOrder::NearestFirst,
            GrsdOrder::PclStock => grsd::NeighbourOrder::PclStock,
        }
    }
}

/// Runs `lense describe`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (_, values) = compute(&args)?;
    if args.json {
        let json = serde_json::json!({
            "file": args.file.display().to_string(),
            "descriptor": spec(&args)?.full(),
            "normalized": args.normalize,
            "dim": values.len(),
            "values": values,
        });
        println!("{json}");
        return Ok(());
    }
    let line: Vec<String> = values.iter().map(|v| format!("{v}")).collect();
    println!("{}", line.join(" "));
    Ok(())
}

/// `--descriptor` with the parameter flags given set where it does not say.
fn spec(args: &Args) -> anyhow::Result<Spec> {
    let flags = [
        ("bins", args.good_bins.map(|v| v.to_string())),
        ("seed", args.esf_seed.map(|v| v.to_string())),
        ("radius", args.normal_radius.map(|v| v.to_string())),
        ("grsd_radius", args.grsd_radius.map(|v| v.to_string())),
    ];
    let mut spec = args.descriptor.clone();
    for (key, value) in flags {
        if let Some(value) = value {
            spec = spec.or_default(key, &value)?;
        }
    }
    Ok(spec)
}

/// The descriptor's label (its name in capitals) and values for `args`.
fn compute(args: &Args) -> anyhow::Result<(String, Vec<f32>)> {
    let (pc, downsampled) =
        view_limits::bound_density(io::read_cloud(&args.file)?, args.max_points)
            .with_context(|| args.file.display().to_string())?;
    if let Some(d) = downsampled {
        eprintln!("lense: {}: {d}", args.file.display());
    }
    let spec = spec(args)?;
    let ctx = || {
        format!(
            "{}: {spec} ({})",
            args.file.display(),
            view_limits::diagnose(&pc)
        )
    };
    let file_normals;
    let normals = if args.normals_from_file {
        file_normals = normals_from_file(args, &pc)?;
        Normals::Given(&file_normals)
    } else {
        Normals::Estimated
    };
    let mut values = registry::describe_raw(
        &spec,
        &pc.points,
        viewpoint(args, &pc),
        normals,
        args.grsd_order.into(),
    )
    .with_context(ctx)?;
    if args.normalize {
        normalize_l1(&mut values).with_context(ctx)?;
    }
    Ok((spec.name().to_uppercase(), values))
}

fn viewpoint(args: &Args, pc: &PointCloud) -> [f32; 3] {
    match args.viewpoint.as_deref() {
        Some(&[x, y, z]) => [x, y, z],
        _ => pc.viewpoint,
    }
}

/// The normals stored in the file.
fn normals_from_file(args: &Args, pc: &PointCloud) -> anyhow::Result<Vec<Normal>> {
    match surface::normals_from_file(pc) {
        Some(n) => Ok(n),
        None => bail!(
            "{}: --normals-from-file, but the file has no normal_x/y/z",
            args.file.display()
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;
    use lense::io::pcd;
    use lense_core::Point;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: Args,
    }

    fn sheet(dir: &std::path::Path, with_normals: bool) -> PathBuf {
        let points: Vec<Point> = (0..400)
            .map(|i| {
                Point::xyz(
                    0.005 + (i % 20) as f32 * 0.01,
                    0.005 + (i / 20) as f32 * 0.01,
                    1.0,
                )
            })
            .collect();
        let mut pc = PointCloud::from_points(points);
        if with_normals {
            pc.normals = Some(vec![[0.0, 0.0, -1.0]; 400]);
        }
        let path = dir.join(if with_normals { "n.pcd" } else { "p.pcd" });
        pcd::write(&path, &pc, pcd::Encoding::Ascii).unwrap();
        path
    }

    fn parse(argv: &[&str]) -> Args {
        Cli::try_parse_from(std::iter::once("describe").chain(argv.iter().copied()))
            .unwrap()
            .args
    }

    #[test]
    fn vfh_and_grsd_of_a_sheet() {
        let dir = tempfile::tempdir().unwrap();
        let file = sheet(dir.path(), false);
        let f = file.to_str().unwrap();
        let (name, v) = compute(&parse(&[f, "--descriptor", "grsd"])).unwrap();
        assert_eq!(name, "GRSD");
        assert_eq!((v.len(), v[6], v[10]), (21, 168.0, 332.0));
        let (_, v) = compute(&parse(&[f, "--descriptor", "grsd", "--normalize"])).unwrap();
        assert!((v.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        // The viewpoint block (128 bins after the 4 × 45 angle bins) holds n·dv with PCL's
        // 4-D direction dv = (vp − c)/√(|vp − c|² + 1) (spec/descriptors.md §3.4), in bin
        // ⌊(n·dv + 1) · 64⌋; the sheet's centroid is c = (0.1, 0.1, 1). Default viewpoint,
        // the origin: normals −z, n·dv = 1/√2.02 = 0.7036 → bin 109. A viewpoint beside the
        // sheet at (2, 0.1, 1.1): normals +z, n·dv = 0.1/√4.62 = 0.0465 → bin 66.
        let peak = |args: &[&str]| {
            let (name, v) = compute(&parse(args)).unwrap();
            assert_eq!((name.as_str(), v.len()), ("VFH", 308));
            let block = &v[180..];
            assert!(block.iter().sum::<f32>() > 99.9);
            block.iter().position(|&b| b > 99.9).unwrap()
        };
        // The sheet is sampled every 1 cm: normals need a radius above VFH's default 6 mm.
        let vfh = "vfh(radius=0.03)";
        assert_eq!(peak(&[f, "--descriptor", vfh]), 109);
        let beside = ["--viewpoint", "2", "0.1", "1.1"];
        assert_eq!(peak(&[&[f, "--descriptor", vfh][..], &beside].concat()), 66);
    }

    #[test]
    fn grsd_order_flag_picks_the_rsd_reference() {
        // One voxel: point 0 is 14 mm from the centroid with its normal tilted 1 rad, point 1
        // is 1 mm away; the rest lie 10–11 mm away. All normals but point 0's are −z.
        let dir = tempfile::tempdir().unwrap();
        let xy = [
            (0.040, 0.025),
            (0.025, 0.025),
            (0.015, 0.025),
            (0.025, 0.015),
            (0.025, 0.035),
        ];
        let mut pc =
            PointCloud::from_points(xy.iter().map(|&(x, y)| Point::xyz(x, y, 1.0)).collect());
        let mut normals = vec![[0.0, 0.0, -1.0]; 5];
        normals[0] = [1.0f32.sin(), 0.0, -1.0f32.cos()];
        pc.normals = Some(normals);
        let path = dir.path().join("tilted.pcd");
        pcd::write(&path, &pc, pcd::Encoding::Ascii).unwrap();
        let f = path.to_str().unwrap();
        let base = [f, "--descriptor", "grsd", "--normals-from-file"];
        // Nearest-first (default): the −z point 1 is the reference → cylinder (class 2).
        let (_, nearest) = compute(&parse(&base)).unwrap();
        assert_eq!(nearest[14], 26.0);
        let explicit = [&base[..], &["--grsd-order", "nearest-first"]].concat();
        assert_eq!(compute(&parse(&explicit)).unwrap().1, nearest);
        // Stock PCL: the single FLANN leaf returns point 0 first → noise (class 0).
        let stock = [&base[..], &["--grsd-order", "pcl-stock"]].concat();
        let (_, v) = compute(&parse(&stock)).unwrap();
        assert_eq!(v[5], 26.0);
        assert_eq!(v.iter().sum::<f32>(), 26.0);
    }

    #[test]
    fn good_and_esf_options() {
        let dir = tempfile::tempdir().unwrap();
        let file = sheet(dir.path(), false);
        let f = file.to_str().unwrap();
        let (name, v) = compute(&parse(&[f, "--descriptor", "good", "--bins", "5"])).unwrap();
        assert_eq!((name.as_str(), v.len()), ("GOOD", 75));
        for block in v.chunks_exact(25) {
            assert!((block.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        }
        assert_eq!(
            compute(&parse(&[f, "--descriptor", "good"]))
                .unwrap()
                .1
                .len(),
            243
        );
        let (name, a) = compute(&parse(&[f, "--descriptor", "esf"])).unwrap();
        assert_eq!((name.as_str(), a.len()), ("ESF", 640));
        assert!((a.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        let (_, b) = compute(&parse(&[f, "--descriptor", "esf", "--seed", "7"])).unwrap();
        assert_ne!(a, b);
        // Parameters in the registry's syntax, the same as the flags; the spec wins.
        let (_, c) = compute(&parse(&[f, "--descriptor", "esf(seed=7)"])).unwrap();
        assert_eq!(b, c);
        let five = compute(&parse(&[f, "--descriptor", "good", "--bins", "5"])).unwrap();
        let spec = compute(&parse(&[f, "--descriptor", "good(bins=5)", "--bins", "7"])).unwrap();
        assert_eq!(five, spec);
        let err = Cli::try_parse_from(["describe", f, "--descriptor", "sift"])
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains("good, esf, vfh, grsd"), "{err}");
        let deep = compute(&parse(&[f, "--descriptor", "deep"])).unwrap_err();
        assert!(
            format!("{deep:#}").contains("not a handcrafted descriptor"),
            "{deep:#}"
        );
    }

    #[test]
    fn normals_from_file_and_its_absence() {
        let dir = tempfile::tempdir().unwrap();
        let with = sheet(dir.path(), true);
        let args = parse(&[
            with.to_str().unwrap(),
            "--descriptor",
            "vfh",
            "--normals-from-file",
        ]);
        assert_eq!(compute(&args).unwrap().1.len(), 308);
        let without = sheet(dir.path(), false);
        let args = parse(&[
            without.to_str().unwrap(),
            "--descriptor",
            "grsd",
            "--normals-from-file",
        ]);
        let err = compute(&args).unwrap_err().to_string();
        assert!(
            err.contains("p.pcd") && err.contains("no normal_x"),
            "{err}"
        );
    }
}
