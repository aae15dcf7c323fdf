//! `lense segment FRAME` and `lense eval segmentation DATASET`: the tabletop segmentation
//! of [`lense::scene`] on one frame, or scored on a folder of frames with ground truth.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use lense::scene::{self, Frame, Intrinsics, Params, Segmentation, evaluate};

/// How to read a frame: a PCD/PLY file, or a depth image with its RGB image and intrinsics.
#[derive(Debug, clap::Args)]
pub struct FrameArgs {
    /// The frame: an organized or unorganized `.pcd`, a `.ply`, or a 16-bit depth image
    /// (`.png`, `.tif`, `.tiff`; then give `--intrinsics` or `--fx --fy --cx --cy`).
    pub frame: PathBuf,
    /// 8-bit RGB image (PNG or TIFF) of the same size as a depth-image frame.
    #[arg(long)]
    pub rgb: Option<PathBuf>,
    /// TOML file with `fx`, `fy`, `cx`, `cy` (pixels) and `depth_scale` (metres per unit).
    #[arg(long)]
    pub intrinsics: Option<PathBuf>,
    /// Focal length along u, pixels.
    #[arg(long)]
    pub fx: Option<f32>,
    /// Focal length along v, pixels.
    #[arg(long)]
    pub fy: Option<f32>,
    /// Principal point u, pixels.
    #[arg(long)]
    pub cx: Option<f32>,
    /// Principal point v, pixels.
    #[arg(long)]
    pub cy: Option<f32>,
    /// Metres per depth unit [default: 0.001, or the intrinsics file's].
    #[arg(long)]
    pub depth_scale: Option<f32>,
}

impl FrameArgs {
    /// Reads the frame.
    pub fn read(&self) -> anyhow::Result<Frame> {
        let ext = self
            .frame
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        if matches!(ext.as_str(), "png" | "tif" | "tiff") {
            let intrinsics = self.intrinsics()?;
            Ok(Frame::from_depth_image(
                &self.frame,
                self.rgb.as_deref(),
                &intrinsics,
            )?)
        } else {
            if self.rgb.is_some() {
                anyhow::bail!(
                    "{}: --rgb goes with a depth image, not a point cloud",
                    self.frame.display()
                );
            }
            Ok(Frame::read(&self.frame)?)
        }
    }

    fn intrinsics(&self) -> anyhow::Result<Intrinsics> {
        let mut k = match &self.intrinsics {
            Some(path) => Intrinsics::read(path)?,
            None => {
                let need = |v: Option<f32>, name: &str| {
                    v.with_context(|| {
                        format!(
                            "{}: a depth image needs intrinsics: --intrinsics FILE or --fx, --fy, --cx, --cy ({name} missing)",
                            self.frame.display()
                        )
                    })
                };
                Intrinsics {
                    fx: need(self.fx, "--fx")?,
                    fy: need(self.fy, "--fy")?,
                    cx: need(self.cx, "--cx")?,
                    cy: need(self.cy, "--cy")?,
                    depth_scale: 0.001,
                }
            }
        };
        for (slot, value) in [
            (&mut k.fx, self.fx),
            (&mut k.fy, self.fy),
            (&mut k.cx, self.cx),
            (&mut k.cy, self.cy),
            (&mut k.depth_scale, self.depth_scale),
        ] {
            if let Some(v) = value {
                *slot = v;
            }
        }
        Ok(k)
    }
}

/// Segmentation settings on the command line.
#[derive(Debug, clap::Args)]
pub struct ParamArgs {
    /// TOML file of segmentation parameters (any subset; see `lense segment --help`).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// One parameter, `name=value` (repeatable; after `--params`): normal_radius, max_slope,
    /// plane_step, plane_iterations, plane_distance, plane_angle_deg, min_plane_pixels,
    /// min_height, max_height, crease_step, concave_angle_deg, connect_distance, min_seed,
    /// min_object_points, hull_margin, seed.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
}

impl ParamArgs {
    /// The parameters: defaults, then the file, then each `--set`.
    pub fn params(&self) -> anyhow::Result<Params> {
        let mut params = match &self.params {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("reading {}", path.display()))?;
                toml::from_str(&text)
                    .with_context(|| format!("{}: segmentation parameters", path.display()))?
            }
            None => Params::default(),
        };
        for item in &self.set {
            params.set(item)?;
        }
        params.check()?;
        Ok(params)
    }
}

/// Arguments of `lense segment`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    frame: FrameArgs,
    #[command(flatten)]
    params: ParamArgs,
    /// Write one label per input point, in the file's point order (0 = not an object).
    #[arg(long)]
    labels: Option<PathBuf>,
    /// Write a PNG of the frame with each object tinted and outlined.
    #[arg(long)]
    preview: Option<PathBuf>,
}

/// Runs `lense segment`: one JSON object per object on stdout.
pub fn run(args: Args) -> anyhow::Result<()> {
    let params = args.params.params()?;
    let frame = args.frame.read()?;
    let seg = scene::segment(&frame, &params)?;
    report_plane(&args.frame.frame, &seg);
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for object in &seg.objects {
        writeln!(
            out,
            "{}",
            serde_json::to_string(&scene::object_json(object))?
        )?;
    }
    if let Some(path) = &args.labels {
        write_labels(path, &seg.point_labels(&frame))?;
    }
    if let Some(path) = &args.preview {
        scene::preview::write(path, &frame, &seg, &[])?;
    }
    Ok(())
}

/// Says on stderr what was found (plane or its absence).
pub fn report_plane(path: &Path, seg: &Segmentation) {
    match &seg.plane {
        Some(p) => eprintln!(
            "{}: support plane n = ({:.3}, {:.3}, {:.3}), camera {:.3} m above it, {} objects",
            path.display(),
            p.normal[0],
            p.normal[1],
            p.normal[2],
            p.offset,
            seg.objects.len()
        ),
        None => eprintln!("{}: no support plane found, no objects", path.display()),
    }
}

/// Writes one integer per line.
fn write_labels(path: &Path, labels: &[u32]) -> anyhow::Result<()> {
    let mut text = String::with_capacity(labels.len() * 2);
    for l in labels {
        text.push_str(&l.to_string());
        text.push('\n');
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

/// Arguments of `lense eval segmentation`.
#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// Folder of organized `.pcd` frames with a per-point `label` field (mOSD format).
    dataset: PathBuf,
    #[command(flatten)]
    params: ParamArgs,
    /// Write results.json (per scene and per group) into this folder.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write each scene's labels as `<out>/labels/<scene>.txt` (the peer's format).
    #[arg(long, requires = "out")]
    write_labels: bool,
    /// Compute only part I of N of the scenes (0 ≤ I < N) and write its partial
    /// results.json into `--out`, for `lense eval merge`.
    #[arg(long, requires = "out")]
    shard: Option<lense::eval::shard::Shard>,
}

/// Runs `lense eval segmentation`.
pub fn eval(args: EvalArgs) -> anyhow::Result<()> {
    use lense::eval::{
        report::{DatasetIdentity, Provenance},
        shard::{self, Shard},
    };
    let started = std::time::Instant::now();
    let params = args.params.params()?;
    let shard = args.shard.unwrap_or(Shard::WHOLE);
    if !shard.is_whole() && args.write_labels {
        anyhow::bail!("--write-labels writes the labels of a whole run: leave it out with --shard");
    }
    let style = ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} {elapsed_precise}")
        .map(|s| s.progress_chars("=> "))
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    let bar = ProgressBar::new(0)
        .with_style(style)
        .with_message("segmenting");
    let labels_dir = match (&args.out, args.write_labels) {
        (Some(out), true) => Some(out.join("labels")),
        _ => None,
    };
    if let Some(dir) = &labels_dir {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let files = evaluate::frames(&args.dataset)?;
    let stem = |p: &PathBuf| {
        let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned());
        stem.unwrap_or_default()
    };
    let plan = evaluate::SegmentationPlan {
        params,
        scenes: files.iter().map(stem).collect(),
    };
    let outcomes = shard::compute_in_order(plan.units(), shard, &bar, |u| {
        let (outcome, labels) = evaluate::evaluate_scene(&files[u], &plan.params)
            .map_err(|e| lense::eval::EvalError::Data(format!("{e:#}")))?;
        if let Some(dir) = &labels_dir {
            let path = dir.join(format!("{}.txt", outcome.scene));
            if let Err(e) = write_labels(&path, &labels) {
                bar.println(format!("{e:#}"));
            }
        }
        Ok(outcome)
    })?;
    bar.finish_and_clear();
    let identity = DatasetIdentity::of_files(args.dataset.display().to_string(), 0, &files)?;
    super::eval::Computed {
        out: args.out.as_deref(),
        plots: Default::default(),
        shard,
        evaluation: "segmentation",
        settings: shard::settings(&plan)?,
        provenance: Provenance::new(std::env::args().collect(), Some(identity), 0),
        units: plan.units(),
        outcomes,
        started,
    }
    .finish()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn depth_args(frame: PathBuf) -> FrameArgs {
        FrameArgs {
            frame,
            rgb: None,
            intrinsics: None,
            fx: Some(525.0),
            fy: Some(525.0),
            cx: Some(4.0),
            cy: Some(3.0),
            depth_scale: None,
        }
    }

    #[test]
    fn depth_images_need_sane_intrinsics() {
        let dir = tempfile::tempdir().unwrap();
        let depth = dir.path().join("d.png");
        let mut d = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::new(8, 6);
        d.put_pixel(2, 3, image::Luma([1000]));
        d.save(&depth).unwrap();
        assert_eq!(depth_args(depth.clone()).read().unwrap().width, 8);
        // Missing: the flag is named.
        let err = FrameArgs {
            fy: None,
            ..depth_args(depth.clone())
        }
        .read()
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("needs intrinsics") && err.contains("--fy missing"),
            "{err}"
        );
        // Absurd: refused with the value at fault.
        for (args, what) in [
            (
                FrameArgs {
                    fx: Some(0.0),
                    ..depth_args(depth.clone())
                },
                "focal lengths",
            ),
            (
                FrameArgs {
                    cx: Some(f32::INFINITY),
                    ..depth_args(depth.clone())
                },
                "principal point",
            ),
            (
                FrameArgs {
                    depth_scale: Some(1000.0),
                    ..depth_args(depth.clone())
                },
                "depth scale",
            ),
        ] {
            let err = args.read().unwrap_err().to_string();
            assert!(err.contains(what), "{err}");
        }
        // An intrinsics file that is not one names the file.
        let bad = dir.path().join("k.toml");
        std::fs::write(&bad, "fx = 'wide'\n").unwrap();
        let err = FrameArgs {
            intrinsics: Some(bad),
            ..depth_args(depth)
        }
        .read()
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("k.toml") && err.contains("not an intrinsics file"),
            "{err}"
        );
    }
}
