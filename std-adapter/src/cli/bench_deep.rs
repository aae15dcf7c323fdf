//! `lense bench-deep CLOUDS... --model CONFIG`: times the deep representation's stages
//! (issue 5, `../shared/spec/cnn_model.md` §3.2) so that each can be compared on its own:
//!
//! * rendering the six views of an object (core renderer, reused buffers), and the view-order
//!   statistics ([`lense_core::geometry::views::projection_stats`]);
//! * preprocessing an object's six images into the model's input tensor (resize, channel
//!   order, normalisation), at each input size;
//! * inference alone on those tensors, in batches of `--batch` images (default six, one
//!   object's): on one thread, and with two batches at a time on two threads;
//! * the whole pipeline ([`DeepRepresentation::describe_batch`], two threads across objects).
//!
//! CPU times are what this thread (one thread) or this process (two threads) used, so they
//! hold on a loaded machine; wall times are given beside them. With `--json` the numbers are
//! also printed as one JSON line that `scripts/bench_ort.py` puts beside onnxruntime's.

use anyhow::Context;
use cpu_time::{ProcessTime, ThreadTime};
use lense::deep::{DeepRepresentation, Head, Model, ModelConfig, Pooling, RenderedViews};
use lense_core::Cloud;
use lense_core::geometry::views::{self, ViewBuffers, ViewParams};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;
use tract_onnx::prelude::Tensor;

/// Arguments of `lense bench-deep`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Point clouds (.pcd or .ply) to render and embed.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Model config.
    #[arg(long)]
    pub model: PathBuf,
    /// Model input sizes to time.
    #[arg(long, value_delimiter = ',', default_value = "100,224")]
    pub sizes: Vec<usize>,
    /// Objects embedded per measurement (the files, cycled).
    #[arg(long, default_value_t = 40)]
    pub objects: usize,
    /// Images per inference for the inference-alone times (6 = one object's views, as the
    /// deep representation runs them).
    #[arg(long, default_value_t = lense::deep::IMAGES_PER_OBJECT)]
    pub batch: usize,
    /// Renders per file for the rendering time.
    #[arg(long, default_value_t = 200)]
    pub renders: usize,
    /// Also print, per input size, the share of inference time of each kind of tract
    /// operation, summed over the objects' batches.
    #[arg(long)]
    pub profile: bool,
    /// Also print the results as one JSON line.
    #[arg(long)]
    pub json: bool,
}

/// Wall and CPU time of `f`, milliseconds; CPU of this thread, or of the whole process.
fn timed<R>(process: bool, f: impl FnOnce() -> R) -> (R, f64, f64) {
    let cpu = || {
        if process {
            ProcessTime::try_now().map(|t| t.as_duration().as_secs_f64())
        } else {
            ThreadTime::try_now().map(|t| t.as_duration().as_secs_f64())
        }
        .unwrap_or(f64::NAN)
    };
    let (c0, w0) = (cpu(), Instant::now());
    let r = f();
    let wall = w0.elapsed().as_secs_f64() * 1e3;
    (r, wall, (cpu() - c0) * 1e3)
}

/// Runs `lense bench-deep`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let clouds: Vec<_> = args
        .files
        .iter()
        .map(|f| lense::io::read_cloud(f).with_context(|| f.display().to_string()))
        .collect::<Result<_, _>>()?;
    let points: Vec<Cloud<'_>> = clouds.iter().map(|c| c.cloud()).collect::<Result<_, _>>()?;
    let params = ViewParams::default();
    let mut grey = vec![0u8; params.grey_len()];
    let mut rgb = vec![0u8; params.rgb_len()];
    let mut scratch = vec![0f32; params.scratch_len()];
    let renders = args.renders.max(1);
    let mut render_rows = Vec::new();
    println!(
        "render ({0}×{0}, six images), {1} times   points  median wall µs  mean CPU µs  \
         order stats CPU µs",
        params.resolution, renders
    );
    for (file, cloud) in args.files.iter().zip(&points) {
        let mut walls = Vec::with_capacity(renders);
        let (ok, _, cpu) = timed(false, || {
            (0..renders).all(|_| {
                let start = Instant::now();
                let buffers = ViewBuffers {
                    grey: &mut grey,
                    rgb: &mut rgb,
                    scratch: &mut scratch,
                };
                let ok = views::render(cloud, &params, buffers).is_ok();
                walls.push(start.elapsed().as_secs_f64() * 1e6);
                ok
            })
        });
        anyhow::ensure!(ok, "{}: the views cannot be rendered", file.display());
        let (_, _, stats_cpu) = timed(false, || {
            (0..renders).all(|_| views::projection_stats(cloud, &params, &mut scratch).is_ok())
        });
        walls.sort_by(f64::total_cmp);
        let median = walls.get(walls.len() / 2).copied().unwrap_or(f64::NAN);
        let (cpu, stats_cpu) = (cpu * 1e3 / renders as f64, stats_cpu * 1e3 / renders as f64);
        println!(
            "  {:<44} {:>7} {median:>14.1} {cpu:>12.1} {stats_cpu:>19.1}",
            file.display(),
            cloud.len(),
        );
        render_rows.push(serde_json::json!({"file": file.display().to_string(),
            "points": cloud.len(), "us": median, "cpu_us": cpu, "order_stats_cpu_us": stats_cpu}));
    }
    let objects: Vec<Cloud<'_>> = points
        .iter()
        .copied()
        .cycle()
        .take(args.objects.max(1))
        .collect();
    let per = |ms: f64| ms / objects.len() as f64;
    let mut embed_rows = Vec::new();
    println!(
        "ms per object (six views, one batch)  size  preprocess CPU  inference 1 thread CPU \
         (wall)  2 threads wall (CPU)  pipeline 2 threads wall"
    );
    for &size in &args.sizes {
        let mut config = ModelConfig::load(&args.model)?;
        config.input_size = size;
        let model = Arc::new(Model::load(config)?);
        let (tensors, _, prep_cpu) = timed(false, || {
            let mut images = Vec::new();
            for c in &objects {
                images.extend(RenderedViews::render(c, &params)?.images());
            }
            images
                .chunks(args.batch.max(1))
                .map(|batch| model.input_tensor(batch))
                .collect::<Result<Vec<Tensor>, _>>()
        });
        let tensors = tensors?;
        // Warm-up: optimises the plan of the batch size once.
        if let Some(t) = tensors.first() {
            model.run_tensor(Head::Features, t.clone())?;
        }
        let (ok, one_wall, one_cpu) = timed(false, || {
            tensors
                .iter()
                .try_for_each(|t| model.run_tensor(Head::Features, t.clone()).map(drop))
        });
        ok?;
        let (ok, two_wall, two_cpu) = timed(true, || {
            std::thread::scope(|scope| {
                let halves: Vec<_> = (0..2)
                    .map(|h| {
                        let model = &model;
                        let mine: Vec<&Tensor> = tensors.iter().skip(h).step_by(2).collect();
                        scope.spawn(move || {
                            mine.into_iter().try_for_each(|t| {
                                model.run_tensor(Head::Features, t.clone()).map(drop)
                            })
                        })
                    })
                    .collect();
                halves.into_iter().try_for_each(|h| match h.join() {
                    Ok(r) => r.map_err(anyhow::Error::from),
                    Err(_) => Err(anyhow::anyhow!("a benchmark thread panicked")),
                })
            })
        });
        ok?;
        if args.profile {
            print_profile(&model, &tensors)?;
        }
        let deep = DeepRepresentation::new(model, params, Pooling::Concat);
        let (ok, pipe_wall, _) = timed(true, || deep.describe_batch(&objects));
        ok?;
        let row = [prep_cpu, one_cpu, one_wall, two_wall, two_cpu, pipe_wall].map(per);
        println!(
            "  {size:>42} {:>15.2} {:>23.2} ({:.2}) {:>15.2} ({:.2}) {:>24.2}",
            row[0], row[1], row[2], row[3], row[4], row[5]
        );
        embed_rows.push(
            serde_json::json!({"size": size, "objects": objects.len(), "batch": args.batch,
            "preprocess_cpu_ms": row[0], "infer_1t_cpu_ms": row[1], "infer_1t_wall_ms": row[2],
            "infer_2t_wall_ms": row[3], "infer_2t_cpu_ms": row[4], "pipeline_2t_wall_ms": row[5]}),
        );
    }
    if args.json {
        println!(
            "{}",
            serde_json::json!({"render": render_rows, "embed": embed_rows})
        );
    }
    Ok(())
}

/// Prints the share of inference time per tract op over one run of each tensor.
fn print_profile(model: &Model, tensors: &[Tensor]) -> anyhow::Result<()> {
    let mut total: Vec<(String, f64)> = Vec::new();
    for t in tensors {
        for (op, spent) in model.profile(Head::Features, t.clone())? {
            match total.iter_mut().find(|(name, _)| *name == op) {
                Some((_, sum)) => *sum += spent.as_secs_f64(),
                None => total.push((op, spent.as_secs_f64())),
            }
        }
    }
    total.sort_by(|a, b| b.1.total_cmp(&a.1));
    let all: f64 = total.iter().map(|(_, s)| s).sum();
    println!("    tract op (wall, one thread)      share   ms/object");
    for (op, s) in total.iter().take(12) {
        println!(
            "    {op:<32} {:>5.1} % {:>10.2}",
            100.0 * s / all,
            s * 1e3 / tensors.len().max(1) as f64
        );
    }
    Ok(())
}
