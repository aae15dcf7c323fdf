//! `lense perturb IN OUT`: Gaussian noise or voxel-grid downsampling of one view (paper
//! §4.4), written as PCD or PLY by `OUT`'s extension.

use std::path::PathBuf;

use clap::Args as ClapArgs;

use super::options::EncodingArg;
use lense::io;
use lense::perturb;

/// Perturb one view (PCD or PLY) and write the result (PCD or PLY, by OUT's extension).
#[derive(Debug, ClapArgs)]
#[command(group(clap::ArgGroup::new("perturbation").required(true).args(["noise_sigma", "voxel"])))]
pub struct Args {
    /// The view to perturb (.pcd or .ply).
    input: PathBuf,
    /// Where to write the perturbed view (.pcd or .ply).
    output: PathBuf,
    /// Add Gaussian noise of this standard deviation to x, y and z: metres (0.003) or with
    /// a unit (3mm).
    #[arg(long, value_parser = super::options::positive_metres)]
    noise_sigma: Option<f32>,
    /// Downsample with a voxel grid of this leaf size: metres (0.005) or with a unit (5mm).
    #[arg(long, value_parser = super::options::positive_metres)]
    voxel: Option<f32>,
    /// Seed of the noise (the same seed gives the same file).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Encoding of the output (PLY: ascii or binary).
    #[arg(long, value_enum, default_value_t = EncodingArg::Binary)]
    encoding: EncodingArg,
}

/// Runs `lense perturb`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let cloud = io::read_cloud(&args.input)?;
    let out = match (args.noise_sigma, args.voxel) {
        (Some(sigma), None) => perturb::gaussian_noise(&cloud, sigma, args.seed)?,
        (None, Some(leaf)) => perturb::voxel_downsample(&cloud, leaf)?,
        _ => anyhow::bail!("give exactly one of --noise-sigma and --voxel"),
    };
    io::write_cloud(&args.output, &out, args.encoding.into())?;
    println!(
        "{}: {} points -> {}: {} points",
        args.input.display(),
        cloud.points.len(),
        args.output.display(),
        out.points.len()
    );
    Ok(())
}
