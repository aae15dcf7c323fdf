//! `lense synth`: renders the synthetic RGB-D dataset (procedural household objects, or the
//! user's OBJ/PLY meshes with `--meshes`) into `<out>/<cat>/<cat>_<i>.pcd`, optionally with a
//! preview picture.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args as ClapArgs;
use indicatif::{ProgressBar, ProgressStyle};

use lense::synth::{self, SynthConfig};

/// Render partial RGB-D views of objects moving along a rose trajectory into PCD files.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Output folder (category folders of binary PCD views).
    #[arg(long, default_value = "synth_dataset")]
    out: PathBuf,
    /// Folder of mesh categories (one sub-folder of .obj/.ply files per category) instead of the
    /// built-in procedural library, e.g. ../shared/meshes/ycb.
    #[arg(long)]
    meshes: Option<PathBuf>,
    /// Use only the first N categories (default: all).
    #[arg(long)]
    categories: Option<usize>,
    /// Instances per category.
    #[arg(long, default_value_t = 3)]
    instances: usize,
    /// Views per instance along the trajectory (the paper used 300).
    #[arg(long, default_value_t = 20)]
    views: usize,
    /// Seed of every random choice: the same seed gives identical files.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Render exact depths, without Kinect depth noise.
    #[arg(long)]
    no_noise: bool,
    /// Also write a PNG of a few views per category (colour and depth).
    #[arg(long)]
    preview: Option<PathBuf>,
    /// Views per category in the preview.
    #[arg(long, default_value_t = 4)]
    preview_views: usize,
}

/// Runs `lense synth`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let library = match &args.meshes {
        Some(dir) => synth::mesh_library(dir)?,
        None => synth::procedural_library(),
    };
    let config = SynthConfig {
        library,
        categories: args.categories,
        instances: args.instances,
        views: args.views,
        seed: args.seed,
        noise: !args.no_noise,
        ..SynthConfig::default()
    };
    let progress = ProgressBar::new(0).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} objects {elapsed}")
            .context("progress bar template")?,
    );
    let written = synth::generate_to_dir_with_progress(&config, &args.out, &progress)?;
    progress.finish_and_clear();
    println!(
        "wrote {written} views to {} in {:.1} s (index: {})",
        args.out.display(),
        progress.elapsed().as_secs_f64(),
        synth::MANIFEST
    );
    if let Some(path) = &args.preview {
        synth::preview::write_preview(&config, path, args.preview_views)?;
        println!("wrote preview {}", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[derive(Debug, Parser)]
    struct Cli {
        #[command(flatten)]
        args: Args,
    }

    #[test]
    fn cli_writes_the_dataset_and_a_preview() {
        let dir = tempfile::tempdir().unwrap();
        let (out, png) = (dir.path().join("data"), dir.path().join("p.png"));
        let cli = Cli::try_parse_from([
            "synth".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
            "--categories".as_ref(),
            "2".as_ref(),
            "--instances".as_ref(),
            "1".as_ref(),
            "--views".as_ref(),
            "3".as_ref(),
            "--preview".as_ref(),
            png.as_os_str(),
            "--preview-views".as_ref(),
            "2".as_ref(),
        ] as [&std::ffi::OsStr; 13])
        .unwrap();
        run(cli.args).unwrap();
        for name in [
            "can/can_0.pcd",
            "can/can_2.pcd",
            "bottle/bottle_2.pcd",
            synth::MANIFEST,
        ] {
            assert!(out.join(name).is_file(), "{name} missing");
        }
        assert!(!out.join("can/can_3.pcd").exists());
        // Two categories × two views, each a colour and a depth tile.
        let preview = image::open(&png).unwrap();
        assert_eq!(preview.width(), 2 * preview.height());
    }

    #[test]
    fn cli_rejects_a_mesh_folder_without_meshes() {
        let dir = tempfile::tempdir().unwrap();
        let cli = Cli::try_parse_from([
            "synth".as_ref(),
            "--meshes".as_ref(),
            dir.path().as_os_str(),
        ] as [&std::ffi::OsStr; 3])
        .unwrap();
        let err = run(cli.args).unwrap_err().to_string();
        assert!(
            err.contains("no category folders with .obj or .ply meshes"),
            "{err}"
        );
    }
}
