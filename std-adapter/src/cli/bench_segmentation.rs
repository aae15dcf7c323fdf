//! `lense bench segmentation FRAMES... [--reps N] [--peer BIN]`: median time per frame of
//! lense's tabletop segmentation (segmentation only: the frame is read before timing, one
//! thread, one [`Segmenter`] reused from frame to frame as in a robot's loop), and in the same run the PCL peer's three pipelines (`../shared/peer/
//! pcl_tabletop`, which times its own segmentation and prints `median_ms=`) on the same
//! frames, interleaved frame by frame so machine load hits all alike. With `--teach DIR`
//! (category folders of object views, e.g. `lense synth --scenes`' `teach/`), also the whole
//! `lense scene` loop per frame: segmentation, every object's view at the memory's voxel leaf
//! and the handcrafted ensemble's answer for it (`lense::eval::scenes::name_objects`, the
//! code `lense eval scenes` runs), one thread.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, bail};
use lense::eval::{
    NoProgress,
    scenes::{self, ScenesConfig},
};
use lense::representation::Context as ModelContext;
use lense::scene::{Frame, Segmenter};
use lense_core::AgentConfig;

use super::segment::ParamArgs;

/// The peer's pipelines.
const PIPELINES: [&str; 3] = ["euclidean", "organized", "lccp"];

/// Arguments of `lense bench segmentation`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Organized PCD frames (the peer reads PCD).
    #[arg(required = true)]
    frames: Vec<PathBuf>,
    /// Timed runs per frame and pipeline (after one untimed warm-up for lense).
    #[arg(long, default_value_t = 5)]
    reps: usize,
    /// The peer binary (`pcl_tabletop`, built by its `build.sh`); default
    /// `$LENSE_PCL_TABLETOP`; without either, only lense is timed.
    #[arg(long)]
    peer: Option<PathBuf>,
    #[command(flatten)]
    params: ParamArgs,
    /// Also time segmentation + recognition of every object with an agent of the default
    /// ensemble (good+esf+vfh+grsd) taught these category folders of views.
    #[arg(long)]
    teach: Option<PathBuf>,
    /// Voxel leaf of the object views, metres, taught and asked (with --teach).
    #[arg(long, default_value_t = lense::scene::view::DEFAULT_VOXEL_M)]
    voxel: f32,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

/// Runs the peer once on `frame`; returns its `median_ms`.
fn peer_ms(peer: &Path, pipeline: &str, frame: &Path, reps: usize) -> anyhow::Result<f64> {
    let output = Command::new(peer)
        .args(["--pipeline", pipeline, "--reps", &reps.to_string()])
        .arg(frame)
        .output()
        .with_context(|| format!("running {}", peer.display()))?;
    let stderr = String::from_utf8_lossy(&output.stderr);
    if !output.status.success() {
        bail!(
            "{} --pipeline {pipeline} {}: {stderr}",
            peer.display(),
            frame.display()
        );
    }
    stderr
        .split_whitespace()
        .find_map(|t| t.strip_prefix("median_ms="))
        .and_then(|v| v.parse().ok())
        .with_context(|| format!("{}: no median_ms= in its output: {stderr}", peer.display()))
}

/// Runs `lense bench segmentation`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let params = args.params.params()?;
    let reps = args.reps.max(1);
    let peer = args
        .peer
        .clone()
        .or_else(|| std::env::var_os("LENSE_PCL_TABLETOP").map(PathBuf::from));
    let mut ours = Vec::new();
    let mut theirs: Vec<Vec<f64>> = vec![Vec::new(); PIPELINES.len()];
    lense::scene::view::check_voxel(args.voxel).map_err(|e| anyhow::anyhow!("--voxel: {e}"))?;
    let mut agent = match &args.teach {
        Some(dir) => {
            let config = ScenesConfig {
                members: lense::agent::default_members()?,
                agent: AgentConfig::default(),
                params: params.clone(),
                voxel_m: args.voxel,
            };
            let (agent, taught) =
                scenes::taught_agent(dir, &config, &ModelContext::default(), &NoProgress)?;
            eprintln!("taught {} categories from {}", taught.len(), dir.display());
            Some(agent)
        }
        None => None,
    };
    let mut scene_ms = Vec::new();
    let mut objects = Vec::new();
    let mut segmenter = Segmenter::new(params)?;
    for path in &args.frames {
        let frame = Frame::read(path)?;
        segmenter.run(&frame);
        let times: Vec<f64> = (0..reps)
            .map(|_| {
                let start = Instant::now();
                std::hint::black_box(segmenter.run(&frame));
                start.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        let m = median(times);
        ours.push(m);
        let mut line = format!("{}: lense {m:.1} ms", path.display());
        if let Some(agent) = agent.as_mut() {
            let mut times = Vec::with_capacity(reps);
            let mut found = 0;
            for _ in 0..reps {
                let start = Instant::now();
                let seg = segmenter.run(&frame);
                std::hint::black_box(scenes::name_objects(agent, &frame, &seg, args.voxel)?);
                times.push(start.elapsed().as_secs_f64() * 1e3);
                found = seg.objects.len();
            }
            let t = median(times);
            line.push_str(&format!(", lense scene {t:.1} ms ({found} objects)"));
            scene_ms.push(t);
            objects.push(found);
        }
        if let Some(peer) = &peer {
            for (k, pipeline) in PIPELINES.iter().enumerate() {
                let t = peer_ms(peer, pipeline, path, reps)?;
                theirs[k].push(t);
                line.push_str(&format!(", {pipeline} {t:.1} ms"));
            }
        }
        eprintln!("{line}");
    }
    let ours = median(ours);
    println!("| implementation | frames | median ms per frame | PCL time / lense time |");
    println!("|---|---:|---:|---:|");
    println!("| lense | {} | {ours:.1} | 1.0 |", args.frames.len());
    if !scene_ms.is_empty() {
        let (lo, hi) = (
            objects.iter().min().copied().unwrap_or(0),
            objects.iter().max().copied().unwrap_or(0),
        );
        println!(
            "| lense scene (segmentation + good+esf+vfh+grsd, {lo}-{hi} objects, voxel {} mm) | {} | {:.1} | |",
            args.voxel * 1000.0,
            scene_ms.len(),
            median(scene_ms)
        );
    }
    if peer.is_some() {
        for (pipeline, times) in PIPELINES.iter().zip(theirs) {
            let m = median(times);
            println!(
                "| PCL {pipeline} | {} | {m:.1} | {:.1} |",
                args.frames.len(),
                m / ours
            );
        }
    }
    Ok(())
}
