//! `lense convert IN OUT [--encoding ascii|binary|binary_compressed]`: one point cloud from
//! PCD or PLY into PCD or PLY, the formats chosen by the files' extensions.

use super::options::EncodingArg;
use lense::io;
use std::path::PathBuf;

/// Convert a point cloud between PCD encodings and PLY (formats by the extensions).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The cloud to read (.pcd or .ply).
    input: PathBuf,
    /// Where to write it (.pcd or .ply).
    output: PathBuf,
    /// Encoding of the output (PLY: ascii or binary).
    #[arg(long, value_enum, default_value_t = EncodingArg::Binary)]
    encoding: EncodingArg,
}

/// Runs `lense convert`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let cloud = io::read_cloud(&args.input)?;
    if io::Format::of(&args.output)? == io::Format::Ply {
        let mut lost = Vec::new();
        if cloud.viewpoint != [0.0; 3] {
            lost.push(format!("the sensor origin {:?}", cloud.viewpoint));
        }
        if cloud.curvatures.is_some() {
            lost.push("the curvatures".to_owned());
        }
        if !lost.is_empty() {
            eprintln!(
                "lense: {}: PLY has no field for {}; not kept",
                args.output.display(),
                lost.join(" or ")
            );
        }
    }
    io::write_cloud(&args.output, &cloud, args.encoding.into())?;
    println!(
        "{} -> {}: {}",
        args.input.display(),
        args.output.display(),
        super::count(cloud.points.len(), "point", "points")
    );
    Ok(())
}
