//! `lense teach`, `lense recognize`, `lense correct`: everyday use of an agent kept in a
//! memory file (paper §3.2: teach, ask, correct; no retraining).

use anyhow::Context;
use lense::{
    agent_file::{self, ViewAgent},
    io,
    representation::Descriptor,
};
use lense_core::{AgentConfig, Distance, KnnParams};
use std::path::{Path, PathBuf};

/// Arguments shared by the three commands.
#[derive(Debug, clap::Args)]
pub struct MemoryArg {
    /// The agent's memory file (created by the first `teach`).
    #[arg(long)]
    memory: PathBuf,
}

/// `lense teach`: store views as instances of a category.
#[derive(Debug, clap::Args)]
pub struct TeachArgs {
    #[command(flatten)]
    memory: MemoryArg,
    /// The category's name.
    #[arg(long)]
    label: String,
    /// Representations of a new memory, `+`-separated (ignored when the memory exists).
    #[arg(long, default_value = "good+esf+vfh+grsd")]
    representations: String,
    /// Distance function of a new memory's learners.
    #[arg(long, default_value = "motyka")]
    distance: String,
    /// k of a new memory's learners.
    #[arg(long, default_value_t = 3)]
    k: usize,
    /// Views (PCD or PLY).
    #[arg(required = true)]
    views: Vec<PathBuf>,
}

/// `lense recognize`: name the category of each view.
#[derive(Debug, clap::Args)]
pub struct RecognizeArgs {
    #[command(flatten)]
    memory: MemoryArg,
    /// Views (PCD or PLY).
    #[arg(required = true)]
    views: Vec<PathBuf>,
}

/// `lense correct`: store a view under its true category after a wrong answer.
#[derive(Debug, clap::Args)]
pub struct CorrectArgs {
    #[command(flatten)]
    memory: MemoryArg,
    /// The true category.
    #[arg(long)]
    label: String,
    /// The view (PCD or PLY).
    view: PathBuf,
}

fn read_view(path: &Path) -> anyhow::Result<Vec<lense_core::Point>> {
    Ok(io::read_cloud(path)?.points)
}

fn new_memory(args: &TeachArgs) -> anyhow::Result<ViewAgent> {
    let distance = Distance::from_name(&args.distance)
        .with_context(|| format!("unknown distance `{}`", args.distance))?;
    let knn = KnnParams {
        k: args.k,
        distance,
        unknown_threshold: None,
    };
    let members = args
        .representations
        .split('+')
        .map(|name| {
            Descriptor::from_name(name)
                .map(|d| (d, knn))
                .with_context(|| format!("unknown representation `{name}` (good, esf, vfh, grsd)"))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    Ok(agent_file::new_agent(&members, AgentConfig::default())?)
}

/// Runs `lense teach`.
pub fn teach(args: TeachArgs) -> anyhow::Result<()> {
    let path = &args.memory.memory;
    let mut agent = if path.exists() {
        agent_file::load(path)?
    } else {
        new_memory(&args)?
    };
    let views = args
        .views
        .iter()
        .map(|v| read_view(v))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let refs: Vec<&[_]> = views.iter().map(Vec::as_slice).collect();
    agent
        .teach(&args.label, &refs)
        .with_context(|| format!("teaching `{}` from {} views", args.label, refs.len()))?;
    agent_file::save(path, &agent)?;
    println!(
        "taught `{}` with {} views; memory {}",
        args.label,
        refs.len(),
        path.display()
    );
    Ok(())
}

/// Runs `lense recognize`.
pub fn recognize(args: RecognizeArgs) -> anyhow::Result<()> {
    let mut agent = agent_file::load(&args.memory.memory)?;
    for view in &args.views {
        let points = read_view(view)?;
        let r = agent
            .ask(&points)
            .with_context(|| format!("{}: recognising", view.display()))?;
        let name = r
            .verdict
            .label
            .and_then(|id| agent.labels().name(id))
            .unwrap_or("unknown");
        let members: Vec<String> = r
            .answers
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let member = lense_core::learning::agent::Members::get(agent.members(), i)
                    .map_or("?", |m| m.name());
                let label = a
                    .label
                    .and_then(|id| agent.labels().name(id))
                    .unwrap_or("unknown");
                format!("{member}={label} ({} votes, d={:.4})", a.votes, a.distance)
            })
            .collect();
        println!(
            "{}: {name} (votes {}, distance {:.4}) [{}]",
            view.display(),
            r.verdict.votes,
            r.verdict.distance,
            members.join(", ")
        );
    }
    Ok(())
}

/// Runs `lense correct`.
pub fn correct(args: CorrectArgs) -> anyhow::Result<()> {
    let path = &args.memory.memory;
    let mut agent = agent_file::load(path)?;
    let points = read_view(&args.view)?;
    agent.correct(&points, &args.label)?;
    agent_file::save(path, &agent)?;
    println!("stored {} as `{}`", args.view.display(), args.label);
    Ok(())
}
