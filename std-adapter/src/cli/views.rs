//! `lense views FILE --out views.png`: renders an object's OrthographicNet views
//! ([`lense_core::geometry::views`]) and writes them side by side (grey views above RGB views) as a
//! PNG for a person to look at.

use super::embed::ViewArgs;
use anyhow::Context;
use lense::deep::RenderedViews;
use std::path::PathBuf;

/// Arguments of `lense views`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Point cloud (.pcd or .ply).
    pub file: PathBuf,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
    /// Scale each pixel up by this factor in the PNG.
    #[arg(long, default_value_t = 1)]
    pub zoom: u32,
    #[command(flatten)]
    pub view: ViewArgs,
}

/// Runs `lense views`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let cloud = lense::io::read_cloud(&args.file)?;
    let points = cloud
        .cloud()
        .with_context(|| format!("{}", args.file.display()))?;
    let views = RenderedViews::render(&points, &args.view.params())
        .with_context(|| format!("{}", args.file.display()))?;
    let mut scratch = vec![0.0; args.view.params().scratch_len()];
    let stats =
        lense_core::geometry::views::projection_stats(&points, &args.view.params(), &mut scratch)
            .with_context(|| format!("{}", args.file.display()))?;
    let mosaic = views.mosaic(2);
    let zoom = args.zoom.max(1);
    let (w, h) = mosaic.dimensions();
    let scaled = image::imageops::resize(
        &mosaic,
        w * zoom,
        h * zoom,
        image::imageops::FilterType::Nearest,
    );
    scaled
        .save(&args.out)
        .with_context(|| format!("writing {}", args.out.display()))?;
    let s = views.summary;
    eprintln!(
        "{}: {} points, side {:.3} m, sign {}, splat radius {:?}, order {:?} -> {}",
        args.file.display(),
        points.len(),
        s.side_m,
        s.sign,
        s.splat_radius,
        args.view.order().arrange(&stats),
        args.out.display()
    );
    Ok(())
}
