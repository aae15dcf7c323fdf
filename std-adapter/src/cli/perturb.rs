//! `lense perturb IN OUT`: Gaussian noise or voxel-grid downsampling of one view (paper
//! §4.4), written as PCD.

use std::path::PathBuf;

use clap::{Args as ClapArgs, ValueEnum};

use lense::io::{self, pcd};
use lense::perturb;

/// Perturb one view (PCD or PLY) and write the result as PCD.
#[derive(Debug, ClapArgs)]
#[command(group(clap::ArgGroup::new("perturbation").required(true).args(["noise_sigma", "voxel"])))]
pub struct Args {
    /// The view to perturb (.pcd or .ply).
    input: PathBuf,
    /// Where to write the perturbed view (PCD).
    output: PathBuf,
    /// Add Gaussian noise of this standard deviation (metres) to x, y and z.
    #[arg(long)]
    noise_sigma: Option<f32>,
    /// Downsample with a voxel grid of this leaf size (metres).
    #[arg(long)]
    voxel: Option<f32>,
    /// Seed of the noise (the same seed gives the same file).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// PCD encoding of the output.
    #[arg(long, value_enum, default_value_t = EncodingArg::Binary)]
    encoding: EncodingArg,
}

/// The `--encoding` values.
#[derive(Debug, Clone, Copy, ValueEnum)]
enum EncodingArg {
    /// One text line per point.
    Ascii,
    /// Packed binary records.
    Binary,
    /// LZF-compressed binary.
    BinaryCompressed,
}

/// Runs `lense perturb`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let cloud = io::read_cloud(&args.input)?;
    let out = match (args.noise_sigma, args.voxel) {
        (Some(sigma), None) => perturb::gaussian_noise(&cloud, sigma, args.seed)?,
        (None, Some(leaf)) => perturb::voxel_downsample(&cloud, leaf)?,
        _ => anyhow::bail!("give exactly one of --noise-sigma and --voxel"),
    };
    let encoding = match args.encoding {
        EncodingArg::Ascii => pcd::Encoding::Ascii,
        EncodingArg::Binary => pcd::Encoding::Binary,
        EncodingArg::BinaryCompressed => pcd::Encoding::BinaryCompressed,
    };
    pcd::write(&args.output, &out, encoding)?;
    println!(
        "{}: {} points -> {}: {} points",
        args.input.display(),
        cloud.points.len(),
        args.output.display(),
        out.points.len()
    );
    Ok(())
}
