//! `lense memory show FILE`: what the agent of a memory file knows; `lense memory export FILE
//! --out IMAGE`: its image for a device.

use clap::Subcommand;
use lense::agent::{self, memory_file};
use std::path::PathBuf;

/// Inspect memory files.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    action: Action,
}

#[derive(Debug, Subcommand)]
enum Action {
    /// Print the members and categories of a memory file with instance counts per member.
    Show {
        /// The memory file (written by `lense teach` or any lense agent).
        file: PathBuf,
        /// Print one JSON object (file, bytes, members, categories with their counts).
        #[arg(long)]
        json: bool,
    },
    /// Write the memory as the core's memory image for a device (the format the firmware
    /// saves and loads), members named as the core names them. Refused, naming the member,
    /// when one cannot run on a device (the CNN, or parameters other than the core's
    /// defaults, e.g. `vfh(radius=0.006)`: teach with `vfh(radius=0.03)`).
    Export {
        /// The memory file.
        file: PathBuf,
        /// Where to write the image.
        #[arg(long)]
        out: PathBuf,
    },
}

/// Runs `lense memory ...`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.action {
        Action::Show { file, json } => {
            let bytes = memory_file::read_verified(&file)?;
            let state = lense_core::learning::persist::SavedState::parse(&bytes)?;
            if json {
                let mut value = serde_json::to_value(memory_file::MemorySummary::of(&state))?;
                value["file"] = serde_json::json!(file.display().to_string());
                value["bytes"] = serde_json::json!(bytes.len());
                println!("{value}");
                return Ok(());
            }
            println!("{}: {} bytes", file.display(), bytes.len());
            print!("{}", memory_file::summary_table(&state));
            Ok(())
        }
        Action::Export { file, out } => {
            let image = agent::device::device_image(&file)?;
            agent::memory_file::write_atomic(&out, &image)?;
            let state = lense_core::learning::persist::SavedState::parse(&image)?;
            let names: Vec<&str> = state.members().map(|m| m.header.name).collect();
            println!(
                "{}: device image of {}, {} bytes, members {}",
                out.display(),
                file.display(),
                image.len(),
                names.join(", ")
            );
            Ok(())
        }
    }
}
