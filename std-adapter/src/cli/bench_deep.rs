//! `lense bench-deep CLOUDS... --model CONFIG`: times the deep representation's two stages
//! (issue 5): rendering the six views of an object (core renderer, reused buffers), and
//! embedding an object (one batched inference of its six views) at each input size, on one
//! thread and on two threads across objects. Prints a table and, with `--json`, one JSON line
//! that `scripts/bench_ort.py` puts beside onnxruntime's numbers.

use anyhow::Context;
use lense::core::Cloud;
use lense::core::views::{self, ViewBuffers, ViewParams};
use lense::deep::{DeepRepresentation, Model, ModelConfig, Pooling};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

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
    /// Renders per file for the rendering time.
    #[arg(long, default_value_t = 200)]
    pub renders: usize,
    /// Also print the results as one JSON line.
    #[arg(long)]
    pub json: bool,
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
    let mut render_rows = Vec::new();
    println!(
        "render ({0}×{0}, six images)  points  µs/object (median of {1})",
        params.resolution, args.renders
    );
    for (file, cloud) in args.files.iter().zip(&points) {
        let mut times: Vec<f64> = (0..args.renders.max(1))
            .map(|_| {
                let start = Instant::now();
                let buffers = ViewBuffers {
                    grey: &mut grey,
                    rgb: &mut rgb,
                    scratch: &mut scratch,
                };
                let ok = views::render(cloud, &params, buffers).is_ok();
                (start.elapsed().as_secs_f64() * 1e6, ok)
            })
            .filter_map(|(t, ok)| ok.then_some(t))
            .collect();
        times.sort_by(f64::total_cmp);
        let median = times.get(times.len() / 2).copied().unwrap_or(f64::NAN);
        println!(
            "  {:<40} {:>7} {:>10.1}",
            file.display(),
            cloud.len(),
            median
        );
        render_rows.push(serde_json::json!({"file": file.display().to_string(), "points": cloud.len(), "us": median}));
    }
    let objects: Vec<Cloud<'_>> = points
        .iter()
        .copied()
        .cycle()
        .take(args.objects.max(1))
        .collect();
    let mut embed_rows = Vec::new();
    println!("embed (six views, one batch per object)  size  threads  ms/object");
    for &size in &args.sizes {
        let mut config = ModelConfig::load(&args.model)?;
        config.input_size = size;
        let model = Arc::new(Model::load(config)?);
        let deep = DeepRepresentation::new(model, params, Pooling::Concat);
        // Warm-up: optimises the batch-6 plan once.
        deep.describe_batch(&objects[..1])?;
        let start = Instant::now();
        for cloud in &objects {
            deep.describe_batch(std::slice::from_ref(cloud))?;
        }
        let one = start.elapsed().as_secs_f64() * 1e3 / objects.len() as f64;
        let start = Instant::now();
        deep.describe_batch(&objects)?;
        let two = start.elapsed().as_secs_f64() * 1e3 / objects.len() as f64;
        println!(
            "  {size:>42} {:>8} {one:>10.2}\n  {size:>42} {:>8} {two:>10.2}",
            1, 2
        );
        embed_rows.push(serde_json::json!({"size": size, "threads": 1, "ms_per_object": one}));
        embed_rows.push(serde_json::json!({"size": size, "threads": 2, "ms_per_object": two}));
    }
    if args.json {
        println!(
            "{}",
            serde_json::json!({"render": render_rows, "embed": embed_rows})
        );
    }
    Ok(())
}
