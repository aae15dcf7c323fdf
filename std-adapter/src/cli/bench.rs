//! `lense bench descriptors [--reps N] FILES...`: times lense's descriptors on each view and,
//! when the PCL 1.13 peer (`shared/peer/pcl_descriptors`, built into
//! `.cache/pcl_descriptors`) is available, runs it on the same file in the same run, reads its
//! `TIME_US` lines and prints the speed-up per descriptor and cloud.
//!
//! Times are per call, single-threaded: wall-clock min and mean over `--reps` calls after one
//! warm-up, and the mean thread CPU time, which is what the peer's `cpu_mean` reports and what
//! the ratios use; the machine may be shared, and CPU time is the
//! less noisy of the two. PCL's estimators build a kd-tree per call (even ESF, which never
//! uses it), so the ratio is also printed with the peer's `kdtree_build` time subtracted.
//!
//! ESF is timed at both of its scratch sizes: `esf` with `esf::FAST_SCRATCH_LEN` (one pass)
//! and `esf-32k` with `esf::SCRATCH_LEN` (the 32 KiB replay); both compare with the peer's ESF.
//! `--only` restricts the run to the named stages.
//!
//! Adding a descriptor: push a [`Stage`] in [`stages`] (its `peer` field names the peer's
//! `TIME_US` line to compare with, if the peer has one).

use anyhow::{Context, bail};
use clap::Subcommand;
use lense::io::{PointCloud, read_cloud};
use lense_core::Cloud;
use lense_core::descriptor::{esf, good, grsd, vfh};
use lense_core::geometry::normals::{self, Normal, NormalParams};
use lense_core::geometry::spatial::{self, Cell, Slot};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Benchmarks.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Debug, Subcommand)]
enum What {
    /// Time the global descriptors on each file, side by side with the PCL peer.
    Descriptors(DescriptorArgs),
    /// Time the tabletop segmentation per frame, side by side with the PCL tabletop peer.
    Segmentation(super::bench_segmentation::Args),
    /// The recognition service under load on loopback, beside the cost without it.
    #[cfg(feature = "serve")]
    Serve(super::bench_serve::Args),
}

#[derive(Debug, clap::Args)]
struct DescriptorArgs {
    /// Views to time (PCD files; the peer reads PCD only).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Timed calls per descriptor and file (after one untimed warm-up).
    #[arg(long, default_value_t = 20)]
    reps: usize,
    /// The peer binary; default `$LENSE_PCL_PEER`, else `.cache/pcl_descriptors`.
    #[arg(long)]
    peer: Option<PathBuf>,
    /// Do not run the peer even if it is there.
    #[arg(long)]
    no_peer: bool,
    /// GOOD bins per side.
    #[arg(long, default_value_t = 9)]
    bins: usize,
    /// Time only these stages (comma-separated names from the table, e.g. `esf`); all if empty.
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
}

/// Runs `lense bench ...`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.what {
        What::Descriptors(a) => descriptors(a),
        What::Segmentation(a) => super::bench_segmentation::run(a),
        #[cfg(feature = "serve")]
        What::Serve(a) => super::bench_serve::run(a),
    }
}

/// One timed computation on one view.
pub struct Stage<'a> {
    /// Name printed in the table.
    pub name: &'static str,
    /// The peer's `TIME_US` stage to compare with (and to request with `--only`), if any.
    pub peer: Option<&'static str>,
    /// One call.
    pub run: Box<dyn FnMut() -> anyhow::Result<()> + 'a>,
}

/// The stages timed on each view, in table order.
fn stages<'a>(args: &'a DescriptorArgs, _view: &'a PointCloud, cloud: Cloud<'a>) -> Vec<Stage<'a>> {
    let good_params = good::GoodParams {
        bins: args.bins,
        ..good::GoodParams::default()
    };
    let mut good_out = vec![0.0f32; good::len(args.bins)];
    // ESF at both scratch sizes (single pass, and the 32 KiB replay), same output.
    let mut esf_scratch = vec![0u32; esf::FAST_SCRATCH_LEN];
    let mut esf_out = [0.0f32; esf::LEN];
    let mut compact_scratch = vec![0u32; esf::SCRATCH_LEN];
    let mut compact_out = [0.0f32; esf::LEN];
    vec![
        Stage {
            name: "good",
            peer: None,
            run: Box::new(move || {
                Ok(good::describe(&cloud, &good_params, &mut good_out).map(|_| ())?)
            }),
        },
        Stage {
            name: "esf",
            peer: Some("esf"),
            run: Box::new(move || {
                Ok(esf::describe(
                    &cloud,
                    esf::REFERENCE_SEED,
                    &mut esf_scratch,
                    &mut esf_out,
                )?)
            }),
        },
        Stage {
            name: "esf-32k",
            peer: Some("esf"),
            run: Box::new(move || {
                Ok(esf::describe(
                    &cloud,
                    esf::REFERENCE_SEED,
                    &mut compact_scratch,
                    &mut compact_out,
                )?)
            }),
        },
    ]
    .into_iter()
    .chain(surface_stages(cloud))
    .collect()
}

/// Normals (r = 0.03 m, viewpoint at the origin, as the peer runs them), then VFH and GRSD
/// (r = 0.05 m) on normals estimated once beforehand: each compares with the peer's stage of
/// the same name (the peer's `grsd` is stock PCL GRSD, slightly cheaper than its sorted variant;
/// `grsd-stock`, lense in PCL's FLANN neighbour order with the kd-tree built per call, compares
/// with it like for like).
fn surface_stages(cloud: Cloud<'_>) -> Vec<Stage<'_>> {
    let normal_params = NormalParams {
        radius_m: 0.03,
        viewpoint: [0.0; 3],
    };
    let len = spatial::scratch_len(cloud.len());
    let (mut slots, mut cells) = (vec![Slot::default(); len], vec![Cell::default(); len]);
    let mut out = vec![Normal::INVALID; cloud.len()];
    let estimated = lense::surface::estimate_normals(&cloud, &normal_params).map(|(n, _)| n);
    let (vfh_normals, grsd_normals, stock_normals) =
        (estimated.clone(), estimated.clone(), estimated);
    let (mut g_slots, mut g_cells) = (vec![Slot::default(); len], vec![Cell::default(); len]);
    let (mut vfh_out, mut grsd_out) = ([0.0f32; vfh::LEN], [0.0f32; grsd::LEN]);
    vec![
        Stage {
            name: "normals",
            peer: Some("normals"),
            run: Box::new(move || {
                normals::estimate(&cloud, &normal_params, &mut slots, &mut cells, &mut out)?;
                Ok(())
            }),
        },
        Stage {
            name: "vfh",
            peer: Some("vfh"),
            run: Box::new(move || {
                let n = estimated_normals(&vfh_normals)?;
                vfh::describe(&cloud, n, &vfh::VfhParams::default(), &mut vfh_out)?;
                Ok(())
            }),
        },
        Stage {
            name: "grsd",
            peer: Some("grsd"),
            run: Box::new(move || {
                let n = estimated_normals(&grsd_normals)?;
                let params = grsd::GrsdParams::default();
                grsd::describe(
                    &cloud,
                    n,
                    &params,
                    &mut g_slots,
                    &mut g_cells,
                    &mut grsd_out,
                )?;
                Ok(())
            }),
        },
        Stage {
            name: "grsd-stock",
            peer: Some("grsd"),
            run: Box::new(move || {
                let n = estimated_normals(&stock_normals)?;
                let params = grsd::GrsdParams::default();
                // The FLANN kd-tree is built inside, per call, as PCL builds its own.
                lense::surface::grsd_ordered(&cloud, n, &params, grsd::NeighbourOrder::PclStock)?;
                Ok(())
            }),
        },
    ]
}

/// The normals the surface stages share, or why they could not be estimated.
fn estimated_normals<E: std::fmt::Display>(
    r: &Result<Vec<Normal>, E>,
) -> anyhow::Result<&[Normal]> {
    r.as_deref().map_err(|e| anyhow::anyhow!("normals: {e}"))
}

/// Per-call times in milliseconds.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Timing {
    wall_min: f64,
    wall_mean: f64,
    /// Mean thread CPU time, if the platform reports it.
    cpu_mean: Option<f64>,
}

impl Timing {
    /// The time the ratios use: CPU if known, else the wall-clock minimum.
    fn basis(&self) -> f64 {
        self.cpu_mean.unwrap_or(self.wall_min)
    }
}

fn time(reps: usize, run: &mut dyn FnMut() -> anyhow::Result<()>) -> anyhow::Result<Timing> {
    run()?; // warm-up
    let mut wall = Vec::with_capacity(reps);
    let mut cpu = Some(0.0f64);
    for _ in 0..reps {
        let c0 = cpu_time::ThreadTime::try_now().ok();
        let t0 = Instant::now();
        run()?;
        wall.push(t0.elapsed().as_secs_f64() * 1e3);
        cpu = match (cpu, c0.and_then(|c| c.try_elapsed().ok())) {
            (Some(sum), Some(d)) => Some(sum + d.as_secs_f64() * 1e3),
            _ => None,
        };
    }
    let n = wall.len().max(1) as f64;
    Ok(Timing {
        wall_min: wall.iter().copied().fold(f64::INFINITY, f64::min),
        wall_mean: wall.iter().sum::<f64>() / n,
        cpu_mean: cpu.map(|ms| ms / n),
    })
}

fn peer_path(args: &DescriptorArgs) -> Option<PathBuf> {
    if args.no_peer {
        return None;
    }
    let path = args
        .peer
        .clone()
        .or_else(|| std::env::var_os("LENSE_PCL_PEER").map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from(".cache/pcl_descriptors"));
    path.is_file().then_some(path)
}

/// Runs the peer on `file` for the `only` stages and parses its `TIME_US` lines
/// (`TIME_US <stage> mean=… min=… max=… cpu_mean=… reps=…`, microseconds).
fn run_peer(
    peer: &Path,
    file: &Path,
    reps: usize,
    only: &[&str],
) -> anyhow::Result<BTreeMap<String, Timing>> {
    let output = Command::new(peer)
        .arg(file)
        .args(["--reps", &reps.to_string(), "--only", &only.join(",")])
        .output()
        .with_context(|| format!("running {}", peer.display()))?;
    if !output.status.success() {
        bail!(
            "{} failed on {}: {}",
            peer.display(),
            file.display(),
            String::from_utf8_lossy(&output.stderr)
        );
    }
    parse_peer_times(&String::from_utf8_lossy(&output.stdout))
}

fn parse_peer_times(stdout: &str) -> anyhow::Result<BTreeMap<String, Timing>> {
    let mut times = BTreeMap::new();
    for line in stdout.lines().filter(|l| l.starts_with("TIME_US ")) {
        let mut fields = line.split_whitespace().skip(1);
        let stage = fields
            .next()
            .with_context(|| format!("peer line without stage: {line}"))?;
        let mut kv = BTreeMap::new();
        for f in fields {
            if let Some((k, v)) = f.split_once('=') {
                kv.insert(
                    k,
                    v.parse::<f64>()
                        .with_context(|| format!("peer line {line}: {k}"))?,
                );
            }
        }
        let get = |k: &str| {
            kv.get(k)
                .copied()
                .with_context(|| format!("peer line without {k}: {line}"))
        };
        times.insert(
            stage.to_string(),
            Timing {
                wall_min: get("min")? / 1e3,
                wall_mean: get("mean")? / 1e3,
                cpu_mean: Some(get("cpu_mean")? / 1e3),
            },
        );
    }
    Ok(times)
}

fn descriptors(args: DescriptorArgs) -> anyhow::Result<()> {
    let peer = peer_path(&args);
    match &peer {
        Some(p) => println!("# peer: {}", p.display()),
        None => println!(
            "# peer: not found (build it with shared/peer/pcl_descriptors/build.sh .cache/pcl_descriptors)"
        ),
    }
    println!(
        "# times per call in ms: lense and PCL 1.13 thread-CPU mean (wall min) over {} reps",
        args.reps
    );
    println!(
        "{:<18} {:>7} {:<8} {:>16} {:>16} {:>9} {:>12}",
        "cloud", "points", "stage", "lense", "pcl", "speedup", "excl.kdtree"
    );
    for file in &args.files {
        let view = read_cloud(file)?;
        let cloud = view
            .cloud()
            .with_context(|| format!("{}", file.display()))?;
        let mut mine = Vec::new();
        let chosen = stages(&args, &view, cloud)
            .into_iter()
            .filter(|s| selected(&args.only, s.name));
        for mut stage in chosen {
            let t = time(args.reps, stage.run.as_mut())
                .with_context(|| format!("{} on {}", stage.name, file.display()))?;
            mine.push((stage.name, stage.peer, t));
        }
        let mut only: Vec<&str> = mine.iter().filter_map(|(_, p, _)| *p).collect();
        only.sort_unstable();
        only.dedup();
        let theirs = match (&peer, only.is_empty()) {
            (Some(p), false) => run_peer(p, file, args.reps, &only)?,
            _ => BTreeMap::new(),
        };
        let kdtree = theirs.get("kdtree_build").map(Timing::basis);
        let name = file.file_name().map_or_else(
            || file.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        for (stage, peer_stage, t) in &mine {
            let show = |t: &Timing| format!("{:.3} ({:.3})", t.basis(), t.wall_min);
            let other = peer_stage.and_then(|p| theirs.get(p));
            let (pcl, speedup, excl) = match other {
                Some(o) => {
                    let excl = kdtree.map_or_else(
                        || "-".into(),
                        |k| format!("{:.2}x", (o.basis() - k) / t.basis()),
                    );
                    (show(o), format!("{:.2}x", o.basis() / t.basis()), excl)
                }
                None => ("-".into(), "-".into(), "-".into()),
            };
            println!(
                "{name:<18} {:>7} {stage:<8} {:>16} {pcl:>16} {speedup:>9} {excl:>12}",
                cloud.len(),
                show(t)
            );
        }
    }
    Ok(())
}

/// Whether `--only` keeps stage `name` (an empty list keeps every stage).
fn selected(only: &[String], name: &str) -> bool {
    only.is_empty() || only.iter().any(|o| o == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_peer_time_lines() {
        let out = "ESF 0.1 0.2\nTIME_US kdtree_build mean=2000.5 min=1500 max=3000 cpu_mean=1400 reps=10\n\
                   TIME_US esf mean=12000 min=11000.25 max=13000 cpu_mean=10000 reps=10\n";
        let t = parse_peer_times(out).unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(
            t["esf"],
            Timing {
                wall_min: 11.00025,
                wall_mean: 12.0,
                cpu_mean: Some(10.0)
            }
        );
        assert_eq!(t["kdtree_build"].basis(), 1.4);
        assert!(parse_peer_times("TIME_US esf mean=1 min=x cpu_mean=1").is_err());
        assert!(parse_peer_times("TIME_US esf mean=1").is_err());
    }

    #[test]
    fn only_keeps_the_named_stages() {
        let only = ["esf".to_string(), "vfh".to_string()];
        assert!(selected(&only, "esf") && selected(&only, "vfh"));
        assert!(!selected(&only, "good") && !selected(&only, "es"));
        assert!(selected(&[], "good"));
    }

    #[test]
    fn times_every_rep() {
        let mut calls = 0;
        let t = time(5, &mut || {
            calls += 1;
            Ok(())
        })
        .unwrap();
        assert_eq!(calls, 6); // warm-up + 5
        assert!(t.wall_min >= 0.0 && t.wall_min <= t.wall_mean);
        assert!(time(1, &mut || bail!("boom")).is_err());
    }
}
