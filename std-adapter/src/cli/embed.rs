//! `lense embed FILE --model CONFIG [--resolution N] [--pooling avg|max|concat]`: prints the
//! deep representation ([`lense::deep::DeepRepresentation`]) of one object as one line of
//! numbers.

use anyhow::Context;
use lense::deep::{DeepRepresentation, EmbeddingCache, Pooling};
use lense_core::geometry::views::{DEFAULT_RESOLUTION, Fill, Shading, ViewOrder, ViewParams};
use std::path::PathBuf;

/// Grey image content, for the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ShadingArg {
    /// Depth of the nearest point.
    Depth,
    /// Point count per pixel (the lab code's projections).
    Density,
}

/// View options shared by `lense views` and `lense embed`.
#[derive(Debug, clap::Args)]
pub struct ViewArgs {
    /// Pixels per view side.
    #[arg(long, default_value_t = DEFAULT_RESOLUTION)]
    pub resolution: usize,
    /// What the grey views show.
    #[arg(long, value_enum, default_value = "depth")]
    pub shading: ShadingArg,
    /// Splat radius in pixels (default: from the point spacing).
    #[arg(long)]
    pub splat: Option<u8>,
    /// Concatenation order of the views: `axes` (YoZ, XoZ, XoY), or GOOD's order by
    /// `occupancy` (most occupied pixels first, as the authors' OrthographicNet code does) or
    /// by Shannon `entropy` (GOOD's own rule) [default: occupancy].
    #[arg(long, value_parser = lense::deep::parse_view_order)]
    pub view_order: Option<ViewOrder>,
}

impl ViewArgs {
    /// The core view parameters.
    pub fn params(&self) -> ViewParams {
        ViewParams {
            resolution: self.resolution,
            shading: match self.shading {
                ShadingArg::Depth => Shading::Depth,
                ShadingArg::Density => Shading::Density,
            },
            fill: self.splat.map_or(Fill::Auto, Fill::Radius),
            ..ViewParams::default()
        }
    }

    /// The view order (default [`ViewOrder::default`]).
    pub fn order(&self) -> ViewOrder {
        self.view_order.unwrap_or_default()
    }
}

/// Arguments of `lense embed`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Point cloud (.pcd or .ply).
    pub file: PathBuf,
    /// Model config (for example models/efficientnet_lite0.toml from scripts/setup-model.sh).
    #[arg(long)]
    pub model: PathBuf,
    /// How the six view embeddings are combined.
    #[arg(long, value_enum, default_value_t)]
    pub pooling: Pooling,
    /// Override the model's input size (pixels per side).
    #[arg(long)]
    pub input_size: Option<usize>,
    /// Cache embeddings in this folder.
    #[arg(long)]
    pub cache: Option<PathBuf>,
    #[command(flatten)]
    pub view: ViewArgs,
}

/// Runs `lense embed`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let cloud = lense::io::read_cloud(&args.file)?;
    let points = cloud
        .cloud()
        .with_context(|| format!("{}", args.file.display()))?;
    let mut config = lense::deep::ModelConfig::load(&args.model)?;
    if let Some(size) = args.input_size {
        config.input_size = size;
    }
    let model = std::sync::Arc::new(lense::deep::Model::load(config)?);
    let mut deep = DeepRepresentation::new(model, args.view.params(), args.pooling)
        .with_order(args.view.order());
    if let Some(dir) = &args.cache {
        deep = deep.with_cache(EmbeddingCache::open(dir)?);
    }
    let mut out = vec![0.0; deep.dim()];
    deep.describe(&points, &mut out)
        .with_context(|| format!("{}", args.file.display()))?;
    let line: Vec<String> = out.iter().map(f32::to_string).collect();
    println!("{}", line.join(" "));
    Ok(())
}
