//! `lense embed FILE --model CONFIG [--resolution N] [--pooling avg|max|concat]`: prints the
//! deep representation ([`lense::deep::DeepRepresentation`]) of one object as one line of
//! numbers.

use super::views::ViewArgs;
use anyhow::Context;
use lense::deep::{DeepRepresentation, EmbeddingCache, Pooling};
use std::path::PathBuf;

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
