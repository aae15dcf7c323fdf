//! Subcommands of `lense`. Add one by writing `cli/<name>.rs` with `Args` and `run`, then a
//! variant here.

use clap::{Parser, Subcommand};

/// lense — lifelong ensemble learning for few-shot 3D object recognition.
#[derive(Debug, Parser)]
#[command(name = "lense", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
}

impl Cli {
    /// Runs the chosen subcommand.
    pub fn run(self) -> anyhow::Result<()> {
        match self.command {
        }
    }
}
