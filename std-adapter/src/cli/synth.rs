//! `lense synth`: renders the synthetic RGB-D dataset (procedural household objects, or the
//! user's OBJ/PLY meshes with `--meshes`) into `<out>/<cat>/<cat>_<i>.pcd`, optionally with a
//! preview picture; with `--scenes N`, tabletop scenes of several objects with per-point
//! ground truth and isolated teaching views ([`synth::scene`]).

use std::path::PathBuf;

use anyhow::Context;
use clap::Args as ClapArgs;
use indicatif::{ProgressBar, ProgressStyle};

use lense::synth::{self, SynthConfig, scene::SceneConfig};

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
    /// Render N tabletop scenes instead (`<out>/scenes/scene_NNN.pcd`, organized 640 x 480
    /// with a mOSD `label` field, and `scene_NNN.json` naming each object's category), and
    /// isolated teaching views (`<out>/teach/<category>/`); `--categories` then counts the
    /// scene categories (can, bottle, mug, bowl, cereal_box, ball, cup, cone, banana, apple).
    #[arg(long, conflicts_with_all = ["meshes", "preview"])]
    scenes: Option<usize>,
    /// Fewest objects per scene (with --scenes).
    #[arg(long, default_value_t = 3, requires = "scenes")]
    min_objects: usize,
    /// Most objects per scene (with --scenes).
    #[arg(long, default_value_t = 5, requires = "scenes")]
    max_objects: usize,
    /// Isolated teaching views per category (with --scenes).
    #[arg(long, default_value_t = 5, requires = "scenes")]
    teach_views: usize,
}

/// Runs `lense synth --scenes`.
fn scenes(args: &Args, count: usize) -> anyhow::Result<()> {
    let all = synth::scene::SCENE_CATEGORIES;
    let n = args.categories.unwrap_or(all.len());
    if n == 0 || n > all.len() {
        anyhow::bail!(
            "--categories {n}: scenes have 1 to {} categories",
            all.len()
        );
    }
    let config = SceneConfig {
        scenes: count,
        objects: (args.min_objects, args.max_objects),
        categories: all.iter().take(n).map(|c| c.to_string()).collect(),
        teach_views: args.teach_views,
        seed: args.seed,
        noise: !args.no_noise,
        ..SceneConfig::default()
    };
    let progress = ProgressBar::new(0).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} scenes and views {elapsed}")
            .context("progress bar template")?,
    );
    let (scenes, views) = synth::scene::generate_scenes_to_dir(&config, &args.out, &progress)?;
    progress.finish_and_clear();
    println!(
        "wrote {scenes} scenes to {} and {views} teaching views to {} in {:.1} s",
        args.out.join(synth::scene::SCENES_DIR).display(),
        args.out.join(synth::scene::TEACH_DIR).display(),
        progress.elapsed().as_secs_f64(),
    );
    Ok(())
}

/// Runs `lense synth`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(count) = args.scenes {
        return scenes(&args, count);
    }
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
    fn cli_writes_scenes_with_ground_truth_and_teaching_views() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("scenes");
        let cli = Cli::try_parse_from([
            "synth".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
            "--scenes".as_ref(),
            "2".as_ref(),
            "--categories".as_ref(),
            "3".as_ref(),
            "--teach-views".as_ref(),
            "1".as_ref(),
        ] as [&std::ffi::OsStr; 9])
        .unwrap();
        run(cli.args).unwrap();
        for name in [
            "scenes/scene_000.pcd",
            "scenes/scene_001.json",
            "teach/can/can_0.pcd",
            "teach/mug/mug_0.pcd",
        ] {
            assert!(out.join(name).is_file(), "{name} missing");
        }
        assert!(!out.join("teach/bowl").exists());
        let truth = synth::scene::read_truth(&out.join("scenes/scene_001.pcd")).unwrap();
        assert!(
            truth
                .objects
                .iter()
                .all(|o| ["can", "bottle", "mug"].contains(&o.category.as_str()))
        );
        let bad = Cli::try_parse_from(["synth", "--scenes", "2", "--categories", "11"]).unwrap();
        assert!(
            run(bad.args)
                .unwrap_err()
                .to_string()
                .contains("--categories 11")
        );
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
