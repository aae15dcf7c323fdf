//! `lense dataset info PATH`: the layout found, the number of categories, views per category
//! and points per view (min / median / max).

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args as ClapArgs, Subcommand, ValueEnum};

use lense::dataset::{Dataset, Layout};

/// Inspect a dataset of object views.
#[derive(Debug, ClapArgs)]
pub struct Args {
    #[command(subcommand)]
    action: Action,
}

#[derive(Debug, Subcommand)]
enum Action {
    /// Print the layout, categories, views per category and points per view.
    Info {
        /// A folder of views, a folder of `<category>.tar.xz` archives, or one archive.
        path: PathBuf,
        /// Layout of the views (default: detected).
        #[arg(long, value_enum, default_value_t = LayoutArg::Auto)]
        layout: LayoutArg,
        /// Print the summary as one JSON object.
        #[arg(long)]
        json: bool,
    },
}

/// The `--layout` values.
#[derive(Debug, Clone, Copy, ValueEnum)]
enum LayoutArg {
    /// Detect from the file names.
    Auto,
    /// `<cat>/<cat>_<i>.pcd`, optionally under `categories/`.
    CategoryFolders,
    /// `<Category>/<Category>_Object<n>.pcd`.
    Restaurant,
    /// `<cat>/<cat>_<inst>/<cat>_<inst>_<video>_<frame>.pcd`.
    Washington,
}

impl From<LayoutArg> for Layout {
    fn from(arg: LayoutArg) -> Layout {
        match arg {
            LayoutArg::Auto => Layout::Auto,
            LayoutArg::CategoryFolders => Layout::CategoryFolders,
            LayoutArg::Restaurant => Layout::Restaurant,
            LayoutArg::Washington => Layout::Washington,
        }
    }
}

/// Runs `lense dataset ...`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.action {
        Action::Info { path, layout, json } => {
            let dataset = Dataset::open(&path, layout.into())?;
            let summary = dataset
                .summary()
                .with_context(|| format!("loading {}", path.display()))?;
            if json {
                let mut value = serde_json::to_value(&summary)?;
                value["path"] = serde_json::json!(path.display().to_string());
                println!("{value}");
            } else {
                print!("path: {}\n{summary}", path.display());
            }
            Ok(())
        }
    }
}
