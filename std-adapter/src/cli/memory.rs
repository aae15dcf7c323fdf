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
    },
}

/// Runs `lense memory ...`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.action {
        Action::Show { file } => {
            let bytes = memory_file::read_verified(&file)?;
            let state = lense_core::learning::persist::SavedState::parse(&bytes)?;
            println!("{}: {} bytes", file.display(), bytes.len());
            print!("{}", memory_file::summary_table(&state));
            Ok(())
        }
    }
}
