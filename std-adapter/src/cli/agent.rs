//! `lense teach`, `lense recognize`, `lense correct`: everyday use of an agent kept in a
//! memory file (paper §3.2: teach, ask, correct; no retraining).

use anyhow::{Context as _, bail};
use lense::{
    agent::{self, RecognitionReport, ViewAgent},
    file_guard::{DEFAULT_LOCK_TIMEOUT, MemoryFileLock},
    io::{self, PointCloud},
    label_check::check_label,
    representation::{Context, MemberDefaults, MemberSpec},
    view_limits,
};
use lense_core::{AgentConfig, Distance, Fusion, Member, Quantization, UnknownThreshold};
use std::{
    path::{Path, PathBuf},
    time::Duration,
};

/// Arguments shared by the three commands.
#[derive(Debug, clap::Args)]
pub struct MemoryArg {
    /// The agent's memory file (created by the first `teach`).
    #[arg(long)]
    memory: PathBuf,
    /// Model config of the memory's `deep` members (repeat for several models; each deep
    /// member takes the one its memory file recorded). Default: the config the memory
    /// file names, for a new memory models/efficientnet_lite0.toml.
    #[arg(long)]
    model: Vec<PathBuf>,
    /// Cache CNN embeddings in this folder.
    #[arg(long)]
    embedding_cache: Option<PathBuf>,
    /// Seconds to wait for another program that is changing the same memory file (a
    /// `lense teach` or the service) before giving up with its name.
    #[arg(long, default_value_t = DEFAULT_LOCK_TIMEOUT.as_secs_f64())]
    lock_timeout: f64,
}

impl MemoryArg {
    /// Holds the memory file for one read–modify–write: no other writer changes it until
    /// the returned lock is dropped.
    fn lock(&self) -> anyhow::Result<MemoryFileLock> {
        let timeout = Duration::try_from_secs_f64(self.lock_timeout).map_err(|_| {
            anyhow::anyhow!(
                "--lock-timeout: {} is not a duration in seconds",
                self.lock_timeout
            )
        })?;
        Ok(MemoryFileLock::acquire(&self.memory, timeout)?)
    }

    fn context(&self) -> Context {
        Context::new(self.model.clone(), self.embedding_cache.clone())
    }

    /// Loads the memory file.
    fn load(&self) -> anyhow::Result<ViewAgent> {
        let agent = agent::load(&self.memory, &self.context())?;
        self.check_model(&agent)?;
        Ok(agent)
    }

    /// `--model` or `--embedding-cache` given for an agent without a member that uses a
    /// model is an error (it would be ignored).
    fn check_model(&self, agent: &ViewAgent) -> anyhow::Result<()> {
        let uses_model = agent.members().0.iter().any(|l| {
            let params = l.representation.spec().kind().params;
            params.iter().any(|p| p.key == "model")
        });
        for (flag, given) in [
            ("--model", !self.model.is_empty()),
            ("--embedding-cache", self.embedding_cache.is_some()),
        ] {
            if given && !uses_model {
                bail!(
                    "{}: {flag} given, but no member of the memory uses a model",
                    self.memory.display()
                );
            }
        }
        Ok(())
    }
}

/// `--representations`' long help: the syntax, then every representation with its defaults.
fn representations_help() -> String {
    format!(
        "Members of a new memory, `+`-separated, each \
         `representation[(key=value,...)][:distance[:k[:unknown[:quantization]]]]`, e.g. `esf+good(bins=15)+deep` \
         [default: {}]. Refused for an existing memory. \
         Representations and their defaults:\n{}",
        agent::DEFAULT_MEMBERS,
        lense::representation::catalogue()
    )
}

/// `lense teach`: store views as instances of a category.
#[derive(Debug, clap::Args)]
pub struct TeachArgs {
    #[command(flatten)]
    memory: MemoryArg,
    /// The category's name.
    #[arg(long)]
    label: String,
    /// Members of a new memory, `+`-separated, each
    /// `representation[(key=value,...)][:distance[:k[:unknown[:quantization]]]]`, e.g. `esf+good(bins=15)+deep`
    /// [default: good+esf+vfh+grsd]. Refused for an existing memory.
    #[arg(long, long_help = representations_help(), value_parser = super::options::members)]
    representations: Option<String>,
    /// Distance function of a new memory's members that do not name one [default: motyka].
    #[arg(long, value_parser = super::options::distance())]
    distance: Option<Distance>,
    /// k of a new memory's members that do not give one, 1..=16 [default: 3].
    #[arg(long, value_parser = super::options::k())]
    k: Option<usize>,
    /// When a member answers unknown: `auto` (beyond the 95th percentile of its own
    /// within-category distances, calibrated from its memory), `midpoint` (calibrated, midway
    /// to its across-category distances: more unknown answers, known views among them), `off`
    /// (never, as in the paper's protocols) or a distance. For a new memory: members
    /// that do not set one (`esf:motyka:3:0.7`) [default: auto]; for an existing memory:
    /// every member, saved.
    #[arg(long, value_parser = super::options::unknown)]
    unknown: Option<UnknownThreshold>,
    /// How the members' answers are combined: `vote` (the paper's majority), `accuracy`
    /// (each member weighted by how often it named a taught view's category before storing
    /// it) or `distance` (members' log distances weighted by how well each separates the
    /// categories of its memory) [default for a new memory: vote]; saved.
    #[arg(long, value_parser = super::options::fusion())]
    fusion: Option<Fusion>,
    /// How a new memory's members that do not say (`esf:motyka:3:auto:u8`) store their
    /// instances: `off` (4 bytes a bin), `u16` or `u8` (2 or 1 byte a bin and 8 bytes of
    /// scale per instance; lense_core::learning::quantize) [default: off].
    #[arg(long, value_parser = super::options::quantization)]
    quantize: Option<Quantization>,
    /// Views (PCD or PLY).
    #[arg(required = true)]
    views: Vec<PathBuf>,
}

/// `lense recognize`: name the category of each view.
#[derive(Debug, clap::Args)]
pub struct RecognizeArgs {
    #[command(flatten)]
    memory: MemoryArg,
    /// Overrides every member's saved unknown threshold for this call: `auto`, `midpoint`,
    /// `off` or a distance.
    #[arg(long, value_parser = super::options::unknown)]
    unknown: Option<UnknownThreshold>,
    /// Overrides the saved fusion rule for this call: `vote`, `accuracy` or `distance`.
    #[arg(long, value_parser = super::options::fusion())]
    fusion: Option<Fusion>,
    /// Print one JSON object per view (`view` and the recognition: `label`, null for
    /// unknown, `votes`, `distance`, `members`), the shape the service answers with.
    #[arg(long)]
    json: bool,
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

/// Reads a view, bounding its density for the descriptors' time ([`view_limits`], reported).
fn read_view(path: &Path) -> anyhow::Result<PointCloud> {
    let (cloud, downsampled) =
        view_limits::bound_density(io::read_cloud(path)?, view_limits::DEFAULT_MAX_POINTS)
            .with_context(|| path.display().to_string())?;
    if let Some(d) = downsampled {
        eprintln!("lense: {}: {d}", path.display());
    }
    Ok(cloud)
}

/// The first of `views` (with its file) that a member cannot describe, and why, as a
/// message naming the file and saying what looks wrong with the view.
fn failing_view(agent: &mut ViewAgent, views: &[(&PathBuf, PointCloud)]) -> Option<String> {
    for (path, cloud) in views {
        for member in agent.members_mut().0.iter_mut() {
            if let Err(e) = member.describe(&cloud.points) {
                return Some(format!(
                    "{}: {e} ({})",
                    path.display(),
                    view_limits::diagnose(cloud)
                ));
            }
        }
    }
    None
}

/// The members `args` asks for a new memory.
fn new_members(args: &TeachArgs) -> anyhow::Result<Vec<MemberSpec>> {
    let defaults = MemberDefaults {
        distance: args
            .distance
            .unwrap_or(lense::representation::DEFAULT_DISTANCE),
        k: args.k.unwrap_or(lense::representation::DEFAULT_K),
        unknown: args.unknown.unwrap_or(UnknownThreshold::Auto),
        quantization: args.quantize.unwrap_or_default(),
    };
    let text = args
        .representations
        .as_deref()
        .unwrap_or(agent::DEFAULT_MEMBERS);
    MemberSpec::parse_members(text, &defaults).context("--representations")
}

/// Runs `lense teach`.
pub fn teach(args: TeachArgs) -> anyhow::Result<()> {
    check_label(&args.label)?;
    let path = &args.memory.memory;
    let views = args
        .views
        .iter()
        .map(|v| Ok((v, read_view(v)?)))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let _lock = args.memory.lock()?;
    let mut agent = if path.exists() {
        let ignored: Vec<&str> = [
            ("--representations", args.representations.is_some()),
            ("--distance", args.distance.is_some()),
            ("--k", args.k.is_some()),
            ("--quantize", args.quantize.is_some()),
        ]
        .iter()
        .filter_map(|(flag, given)| given.then_some(*flag))
        .collect();
        if !ignored.is_empty() {
            bail!(
                "{}: the memory exists and keeps its members (see them with `lense memory \
                 show`); {} {} only to a new memory",
                path.display(),
                ignored.join(", "),
                if ignored.len() == 1 {
                    "applies"
                } else {
                    "apply"
                }
            );
        }
        let mut agent = args.memory.load()?;
        set_unknown_and_fusion(&mut agent, args.unknown, args.fusion);
        agent
    } else {
        let members = new_members(&args)?;
        let config = AgentConfig {
            fusion: args.fusion.unwrap_or_default(),
            ..AgentConfig::default()
        };
        let agent = agent::new_agent(&members, config, &args.memory.context())?;
        args.memory.check_model(&agent)?;
        agent
    };
    let refs: Vec<&[_]> = views.iter().map(|(_, c)| c.points.as_slice()).collect();
    if let Err(e) = agent.teach(&args.label, &refs) {
        // Nothing was stored; name the view that failed.
        let which = failing_view(&mut agent, &views);
        return Err(anyhow::Error::new(e).context(match which {
            Some(view) => format!("teaching `{}`: {view}", args.label),
            None => format!(
                "teaching `{}` from {}",
                args.label,
                super::count(refs.len(), "view", "views")
            ),
        }));
    }
    agent::save(path, &agent)?;
    println!(
        "taught `{}` with {}; memory {}",
        args.label,
        super::count(refs.len(), "view", "views"),
        path.display()
    );
    Ok(())
}

/// Gives every member the unknown threshold `unknown` and the agent the fusion rule
/// `fusion`, where given, and calibrates what they use.
fn set_unknown_and_fusion(
    agent: &mut ViewAgent,
    unknown: Option<UnknownThreshold>,
    fusion: Option<Fusion>,
) {
    if let Some(unknown) = unknown {
        for member in agent.members_mut().0.iter_mut() {
            member.params.unknown = unknown;
        }
    }
    if let Some(fusion) = fusion {
        agent.set_fusion(fusion);
    }
    // Loading calibrated what the saved settings use; a memory taught with thresholds off
    // has no calibration yet for the ones given here.
    if unknown.is_some() || fusion.is_some() {
        agent.recalibrate(false);
    }
}

/// Runs `lense recognize`.
pub fn recognize(args: RecognizeArgs) -> anyhow::Result<()> {
    let mut agent = args.memory.load()?;
    set_unknown_and_fusion(&mut agent, args.unknown, args.fusion);
    for view in &args.views {
        let cloud = read_view(view)?;
        let r = agent.ask(&cloud.points).with_context(|| {
            format!(
                "{}: recognising ({})",
                view.display(),
                view_limits::diagnose(&cloud)
            )
        })?;
        let report = RecognitionReport::new(&agent, &r);
        if args.json {
            let mut line = serde_json::to_value(&report)?;
            line["view"] = serde_json::json!(view);
            println!("{line}");
        } else {
            println!("{}: {}", view.display(), report.line());
        }
    }
    Ok(())
}

/// Runs `lense correct`.
pub fn correct(args: CorrectArgs) -> anyhow::Result<()> {
    check_label(&args.label)?;
    let path = &args.memory.memory;
    let cloud = read_view(&args.view)?;
    let _lock = args.memory.lock()?;
    let mut agent = args.memory.load()?;
    agent.correct(&cloud.points, &args.label).with_context(|| {
        format!(
            "{}: storing as `{}` ({})",
            args.view.display(),
            args.label,
            view_limits::diagnose(&cloud)
        )
    })?;
    agent::save(path, &agent)?;
    println!("stored {} as `{}`", args.view.display(), args.label);
    Ok(())
}
