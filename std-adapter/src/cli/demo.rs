//! `lense demo`: the main job on the built-in synthetic data (see `lense::demo`).

use indicatif::{ProgressBar, ProgressStyle};
use lense::demo::{self, DemoConfig};
use std::{path::PathBuf, time::Instant};

/// Run the whole pipeline on generated household objects: open-ended and offline evaluation.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Folder for results.json, CSV files and plots.
    #[arg(long, default_value = "lense-demo")]
    out: PathBuf,
    /// Seed of the data, orders and folds.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Synthetic categories.
    #[arg(long, default_value_t = 12)]
    categories: usize,
    /// Views per object instance.
    #[arg(long, default_value_t = 10)]
    views: usize,
    /// Open-ended runs.
    #[arg(long, default_value_t = 3)]
    runs: usize,
    /// CNN model config for the deep and mixed learners [default: models/efficientnet_lite0.toml
    /// when scripts/setup-model.sh has installed it; otherwise the handcrafted learners only].
    #[arg(long)]
    model: Option<PathBuf>,
    /// The files each plot is written as.
    #[arg(long, value_enum, default_value_t)]
    plot_format: super::options::PlotFormatArg,
}

/// Runs `lense demo`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let config = DemoConfig {
        categories: args.categories,
        views: args.views,
        runs: args.runs,
        seed: args.seed,
        out: args.out,
        model: args.model.or_else(|| {
            let default = PathBuf::from(demo::DEFAULT_MODEL);
            let installed = default.is_file();
            if installed && !cfg!(feature = "cnn") {
                eprintln!(
                    "lense: {} is installed, but this lense was built without `--features cnn`: \
                     handcrafted learners only",
                    default.display()
                );
            }
            (installed && cfg!(feature = "cnn")).then_some(default)
        }),
        plots: args.plot_format.into(),
        ..DemoConfig::default()
    };
    let start = Instant::now();
    let progress = ProgressBar::new(0);
    progress.set_style(ProgressStyle::with_template(
        "{msg} [{bar:40}] {pos}/{len} {elapsed}",
    )?);
    progress.set_message("synthetic views, descriptors, evaluations");
    let report = demo::run(&config, &progress)?;
    progress.finish_and_clear();
    let deep = config.model.as_ref().map_or(
        "no CNN model (run scripts/setup-model.sh for the mixed ensemble)".to_owned(),
        |m| format!("CNN model {}", m.display()),
    );
    println!(
        "{} synthetic views of {} categories; {deep}\n",
        report.views, config.categories
    );
    print!("{}", report.tables());
    println!("\n({:.1} s)", start.elapsed().as_secs_f64());
    super::eval::written(&config.out);
    Ok(())
}
