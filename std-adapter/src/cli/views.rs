//! `lense views FILE --out views.png`: renders an object's OrthographicNet views
//! ([`lense_core::geometry::views`]) and writes them side by side (grey views above RGB views) as a
//! PNG for a person to look at.

use anyhow::Context;
use lense::deep::RenderedViews;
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
