//! `lense scene FRAME --memory FILE [--out DIR] [--teach INDEX=LABEL ...]`: the paper's
//! robot loop on one frame (§ "Robotic demonstrations"): segment the table, ask the memory's
//! ensemble about every object (`unknown` until taught), and teach objects by their index.
//!
//! Every call into the agent is in [`Agent`] below, so the agent's API is used in one place.

use std::path::{Path, PathBuf};

use anyhow::Context;
use lense::agent::{self, RecognitionReport, ViewAgent};
use lense::file_guard::{DEFAULT_LOCK_TIMEOUT, MemoryFileLock};
use lense::label_check::check_label;
use lense::representation::Context as ModelContext;
use lense::scene::{self, Frame, Segmentation};
use lense_core::{AgentConfig, Point};

use super::segment::{FrameArgs, ParamArgs, report_plane};

/// Arguments of `lense scene`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    frame: FrameArgs,
    #[command(flatten)]
    params: ParamArgs,
    /// The agent's memory file. When it does not exist yet every object is `unknown`, and
    /// `--teach` creates it with `lense teach`'s default ensemble (good+esf+vfh+grsd,
    /// Motyka, k = 3).
    #[arg(long)]
    memory: PathBuf,
    /// Write `scene.json` and `preview.png` (objects outlined and named) into this folder.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Teach object INDEX (as printed) as LABEL, e.g. `--teach 2=mug` (repeatable); all
    /// are stored in one atomic update of the memory file.
    #[arg(long = "teach", value_name = "INDEX=LABEL")]
    teach: Vec<String>,
    /// Voxel leaf, metres, every object view is reduced to before it is described, when
    /// taught and when asked about (0: every point; see `lense::scene::view`). Teach and
    /// ask a memory with the same leaf.
    #[arg(long, default_value_t = scene::view::DEFAULT_VOXEL_M)]
    voxel: f32,
}

/// The memory's agent, or none yet; the only code here that calls the agent API.
struct Agent(Option<ViewAgent>);

impl Agent {
    fn load(path: &Path) -> anyhow::Result<Self> {
        Ok(Agent(if path.exists() {
            Some(agent::load(path, &ModelContext::default())?)
        } else {
            None
        }))
    }

    fn ask(&mut self, view: &[Point]) -> anyhow::Result<RecognitionReport> {
        Ok(match self.0.as_mut() {
            Some(agent) => {
                let r = agent.ask(view)?;
                RecognitionReport::new(agent, &r)
            }
            None => RecognitionReport::nothing_known(),
        })
    }

    /// Teaches every `(label, view)` and saves once, atomically, holding the memory file's
    /// lock across the read–modify–write (the file is read again under the lock, so a
    /// change another program made since the objects were asked about is kept).
    fn teach_and_save(
        &mut self,
        path: &Path,
        lessons: &[(String, Vec<Point>)],
    ) -> anyhow::Result<()> {
        for (label, _) in lessons {
            check_label(label)?;
        }
        let _lock = MemoryFileLock::acquire(path, DEFAULT_LOCK_TIMEOUT)?;
        let context = ModelContext::default();
        let mut agent = if path.exists() {
            agent::load(path, &context)?
        } else {
            agent::new_agent(&agent::default_members()?, AgentConfig::default(), &context)?
        };
        for (label, view) in lessons {
            agent
                .teach(label, &[view.as_slice()])
                .with_context(|| format!("teaching `{label}`"))?;
        }
        agent::save(path, &agent)?;
        self.0 = Some(agent);
        Ok(())
    }
}

/// The view of every object, at the density of leaf `voxel_m` ([`scene::view`]).
fn object_views(
    frame: &Frame,
    seg: &Segmentation,
    voxel_m: f32,
) -> anyhow::Result<Vec<Vec<Point>>> {
    seg.objects
        .iter()
        .map(|o| {
            scene::view::object_view(frame, o, voxel_m)
                .with_context(|| format!("object {}", o.index))
        })
        .collect()
}

/// Parses `--teach INDEX=LABEL` items against the objects found.
fn lessons(items: &[String], objects: usize) -> anyhow::Result<Vec<(usize, String)>> {
    items
        .iter()
        .map(|item| {
            let (index, label) = item
                .split_once('=')
                .with_context(|| format!("--teach {item}: expected INDEX=LABEL, e.g. 2=mug"))?;
            let index: usize = index
                .trim()
                .parse()
                .with_context(|| format!("--teach {item}: `{index}` is not an object index"))?;
            if index == 0 || index > objects {
                anyhow::bail!("--teach {item}: the frame has objects 1..={objects}");
            }
            let label = label.trim();
            if label.is_empty() {
                anyhow::bail!("--teach {item}: empty label");
            }
            Ok((index, label.to_string()))
        })
        .collect()
}

/// Runs `lense scene`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let params = args.params.params()?;
    scene::view::check_voxel(args.voxel).map_err(|e| anyhow::anyhow!("--voxel: {e}"))?;
    let frame = args.frame.read()?;
    let seg = scene::segment(&frame, &params)?;
    report_plane(&args.frame.frame, &seg);
    let lessons = lessons(&args.teach, seg.objects.len())?;
    let mut agent = Agent::load(&args.memory)?;
    let views = object_views(&frame, &seg, args.voxel)?;
    let mut answers = Vec::with_capacity(seg.objects.len());
    for (object, view) in seg.objects.iter().zip(&views) {
        let answer = agent
            .ask(view)
            .with_context(|| format!("{}: object {}", args.frame.frame.display(), object.index))?;
        println!(
            "{}: {} (votes {}, distance {:.4}; {} points)",
            object.index,
            answer.label_or_unknown(),
            answer.votes,
            answer.distance,
            object.pixels.len()
        );
        answers.push(answer);
    }
    if !lessons.is_empty() {
        let views: Vec<(String, Vec<Point>)> = lessons
            .iter()
            .map(|(index, label)| {
                (
                    label.clone(),
                    views.get(index - 1).cloned().unwrap_or_default(),
                )
            })
            .collect();
        agent.teach_and_save(&args.memory, &views)?;
        for (index, label) in &lessons {
            println!("taught object {index} as `{label}`");
        }
        eprintln!("memory {}", args.memory.display());
    }
    if let Some(out) = &args.out {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        let objects: Vec<serde_json::Value> = seg
            .objects
            .iter()
            .zip(&answers)
            .map(|(o, a)| {
                let mut v = scene::object_json(o);
                v["recognition"] = serde_json::to_value(a).unwrap_or_default();
                v
            })
            .collect();
        let json = serde_json::json!({
            "frame": args.frame.frame,
            "plane": seg.plane,
            "voxel_m": args.voxel,
            "objects": objects,
        });
        let path = out.join("scene.json");
        std::fs::write(&path, serde_json::to_string_pretty(&json)?)
            .with_context(|| format!("writing {}", path.display()))?;
        let names: Vec<String> = answers
            .iter()
            .map(|a| a.label_or_unknown().to_owned())
            .collect();
        scene::preview::write(&out.join("preview.png"), &frame, &seg, &names)?;
        eprintln!("wrote {} and preview.png", path.display());
    }
    Ok(())
}

/// Arguments of `lense eval scenes`.
#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// A scene dataset as `lense synth --scenes` writes it: `scenes/*.pcd` frames with their
    /// `.json` ground truth, and `teach/<category>/*.pcd` isolated teaching views.
    dataset: PathBuf,
    #[command(flatten)]
    params: ParamArgs,
    /// The ensemble's members, `+`-separated, each
    /// `representation[(key=value,...)][:distance[:k[:unknown]]]`.
    #[arg(long, default_value = "good+esf+vfh+grsd")]
    representations: String,
    /// Unknown threshold of members that set none: `auto` (calibrated from the memory, as
    /// `lense teach` makes them), `midpoint`, `off` or a distance.
    #[arg(long, default_value = "auto", value_parser = super::options::unknown)]
    unknown: lense_core::UnknownThreshold,
    /// Voxel leaf, metres, of every object view, taught and asked (0: every point).
    #[arg(long, default_value_t = scene::view::DEFAULT_VOXEL_M)]
    voxel: f32,
    /// Write results.json (every object's outcome and the summaries) into this folder.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Compute only part I of N of the scenes (0 ≤ I < N; every part teaches the same
    /// agent) and write its partial results.json into `--out`, for `lense eval merge`.
    #[arg(long, requires = "out")]
    shard: Option<lense::eval::shard::Shard>,
}

/// Runs `lense eval scenes`.
pub fn eval(args: EvalArgs) -> anyhow::Result<()> {
    use lense::eval::{
        merge::Report,
        report::{DatasetIdentity, Provenance},
        scenes::{self, ScenesConfig},
        shard::{self, Shard},
    };
    let started = std::time::Instant::now();
    let shard = args.shard.unwrap_or(Shard::WHOLE);
    use lense::representation::{MemberDefaults, MemberSpec, split_outside_parentheses};
    let params = args.params.params()?;
    scene::view::check_voxel(args.voxel).map_err(|e| anyhow::anyhow!("--voxel: {e}"))?;
    let defaults = MemberDefaults {
        unknown: args.unknown,
        ..MemberDefaults::PAPER
    };
    let mut members = Vec::new();
    for m in split_outside_parentheses(&args.representations, '+') {
        let grid = MemberSpec::parse_grid(m, &defaults)
            .with_context(|| format!("--representations: `{m}`"))?;
        if grid.len() != 1 {
            anyhow::bail!(
                "--representations: `{m}` is a grid; a scene evaluation needs one value each"
            );
        }
        members.extend(grid);
    }
    let config = ScenesConfig {
        members,
        agent: AgentConfig::default(),
        params,
        voxel_m: args.voxel,
    };
    let style = indicatif::ProgressStyle::with_template(
        "{msg:>12} [{bar:40}] {pos}/{len} {elapsed_precise} (eta {eta})",
    )
    .map(|s| s.progress_chars("=> "))
    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
    let bar = indicatif::ProgressBar::new(0)
        .with_style(style)
        .with_message("teach, scenes");
    let scene_files = scenes::scene_files(&args.dataset)?;
    let teach_dir = args.dataset.join(lense::synth::scene::TEACH_DIR);
    let (mut agent, taught) =
        scenes::taught_agent(&teach_dir, &config, &ModelContext::default(), &bar)?;
    let stem = |p: &PathBuf| {
        let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned());
        stem.unwrap_or_default()
    };
    let plan = scenes::ScenesPlan {
        dataset: args.dataset.display().to_string(),
        representations: args.representations.clone(),
        voxel_m: args.voxel,
        params: config.params.clone(),
        taught,
        scenes: scene_files.iter().map(stem).collect(),
    };
    let mut segmenter = scene::Segmenter::new(config.params.clone())?;
    let outcomes = shard::compute_in_order(plan.units(), shard, &bar, |u| {
        scenes::evaluate_scene(&scene_files[u], &mut agent, &mut segmenter, config.voxel_m)
            .map_err(|e| lense::eval::EvalError::Data(format!("{e:#}")))
    })?;
    bar.finish_and_clear();
    let views: usize = plan.taught.iter().map(|t| t.1).sum();
    println!(
        "taught {} categories from {views} isolated views; {} scenes",
        plan.taught.len(),
        plan.units(),
    );
    let mut files = scene_files.clone();
    for (category, _) in &plan.taught {
        files.extend(scenes::teaching_files(&teach_dir.join(category))?);
    }
    let identity = DatasetIdentity::of_files(plan.dataset.clone(), plan.taught.len(), &files)?;
    let report = super::eval::Computed {
        out: args.out.as_deref(),
        plots: Default::default(),
        shard,
        evaluation: "scenes",
        settings: shard::settings(&plan)?,
        provenance: Provenance::new(std::env::args().collect(), Some(identity), 0),
        units: plan.units(),
        outcomes,
        started,
    }
    .finish()?;
    if let Some(Report::Scenes { report, .. }) = report {
        println!(
            "median {:.0} ms per scene (segmentation + recognition)",
            report.median_scene_ms
        );
        if report.undescribed > 0 {
            eprintln!(
                "lense: {} segments could not be described and were answered unknown",
                report.undescribed
            );
        }
    }
    Ok(())
}
