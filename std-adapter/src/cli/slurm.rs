//! `lense slurm --shards N --out DIR [--submit] -- eval offline DATASET --method M ...`: the
//! evaluation as a Slurm job array of N shards and a dependent merge job
//! ([`lense::slurm`]).

use clap::Parser;
use lense::slurm::{self, ArrayJob};
use std::path::{Path, PathBuf};

/// Arguments of `lense slurm`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Shards, one array task each.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    shards: usize,
    /// The job's folder: the scripts, `logs/`, `shard-I/` and the merged results in
    /// `merged/` (on a file system every node sees).
    #[arg(long)]
    out: PathBuf,
    /// Submit the array and the merge job (`sbatch --parsable`) after writing them.
    #[arg(long)]
    submit: bool,
    /// An `#SBATCH` option of both jobs, e.g. `--partition=short` (repeat for more).
    #[arg(long = "sbatch", allow_hyphen_values = true)]
    sbatch_options: Vec<String>,
    /// A feature cache the tasks share (on a file system every node sees): a first array
    /// computes each task's share of the views' features into it, and the evaluation waits
    /// for it, so every view is described once across the job.
    #[arg(long)]
    feature_cache: Option<PathBuf>,
    /// The lense binary the tasks run [default: this one].
    #[arg(long)]
    lense: Option<PathBuf>,
    /// The evaluation, as after `lense`: `eval offline|open-ended|open-set|segmentation|scenes
    /// DATASET ...`, without `--shard` and `--out`.
    #[arg(last = true, required = true)]
    command: Vec<String>,
}

fn absolute(p: &Path) -> anyhow::Result<PathBuf> {
    Ok(std::path::absolute(p)?)
}

/// Runs `lense slurm`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let eval = match args.command.split_first() {
        Some((first, rest)) if first == "eval" => rest.to_vec(),
        _ => anyhow::bail!("the command after `--` must be `eval EVALUATION DATASET ...`"),
    };
    match eval.first().map(String::as_str) {
        Some("offline" | "open-ended" | "open-set") => {}
        Some(scenes @ ("segmentation" | "scenes")) if args.feature_cache.is_some() => {
            anyhow::bail!("`eval {scenes}` has no feature cache: leave --feature-cache out")
        }
        Some("segmentation" | "scenes") => {}
        other => anyhow::bail!(
            "`eval {}` cannot be sharded (lense shards offline, open-ended, open-set, \
             segmentation and scenes)",
            other.unwrap_or("")
        ),
    }
    if let Some(flag) = eval.iter().find(|a| {
        ["--shard", "--out", "--cache-only"].contains(&a.split('=').next().unwrap_or_default())
    }) {
        anyhow::bail!("leave `{flag}` out: lense slurm gives every task its own");
    }
    // Check the evaluation's arguments here, not in every task.
    let probe = ["lense", "eval"]
        .into_iter()
        .map(String::from)
        .chain(eval.iter().cloned())
        .chain(["--shard", "0/1", "--out", "probe"].map(String::from));
    super::Cli::try_parse_from(probe).map_err(|e| {
        let text = e.to_string();
        let text = text.trim_start_matches("error: ").trim_end().to_string();
        anyhow::anyhow!("the evaluation after `--`: {text}")
    })?;
    let lense = match args.lense {
        Some(p) => absolute(&p)?,
        None => std::env::current_exe()?,
    };
    let job = ArrayJob {
        lense,
        eval,
        shards: args.shards,
        dir: absolute(&args.out)?,
        workdir: std::env::current_dir()?,
        sbatch_options: args.sbatch_options,
        feature_cache: args.feature_cache.as_deref().map(absolute).transpose()?,
    };
    let scripts = job.write()?;
    if let Some(cache) = &scripts.cache {
        println!("wrote {}", cache.display());
    }
    println!(
        "wrote {}, {} and {}",
        scripts.array.display(),
        scripts.merge.display(),
        scripts.submit.display()
    );
    if args.submit {
        let ids = slurm::submit(&scripts)?;
        if let Some(cache) = &ids.cache {
            println!(
                "submitted feature cache job {cache} ({} tasks)",
                args.shards
            );
        }
        println!(
            "submitted array job {} ({} tasks) and merge job {} (results: {})",
            ids.array,
            args.shards,
            ids.merge,
            job.merged_dir().display()
        );
    } else {
        println!("submit with: bash {}", scripts.submit.display());
    }
    Ok(())
}
