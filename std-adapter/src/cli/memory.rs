//! `lense memory show FILE`: what the agent of a memory file knows.

use clap::Subcommand;
use lense::agent::memory_file;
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
    }
}
