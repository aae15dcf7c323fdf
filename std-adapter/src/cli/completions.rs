//! `lense completions SHELL` and `lense man`: shell completions and manual pages generated
//! from the command-line definition itself, so they never drift from it.

use clap::CommandFactory;
use std::path::PathBuf;

/// Arguments of `lense completions`.
#[derive(Debug, clap::Args)]
pub struct CompletionsArgs {
    /// The shell (e.g. `lense completions bash > ~/.local/share/bash-completion/completions/lense`).
    #[arg(value_enum)]
    shell: clap_complete::Shell,
}

/// Arguments of `lense man`.
#[derive(Debug, clap::Args)]
pub struct ManArgs {
    /// Write one page per command into this folder (lense.1, lense-teach.1, ...) instead of
    /// printing lense.1 (e.g. `lense man | man -l -`).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Runs `lense completions`.
pub fn completions(args: CompletionsArgs) -> anyhow::Result<()> {
    let mut command = super::Cli::command();
    clap_complete::generate(args.shell, &mut command, "lense", &mut std::io::stdout());
    Ok(())
}

/// Runs `lense man`.
pub fn man(args: ManArgs) -> anyhow::Result<()> {
    let command = super::Cli::command();
    match args.out {
        Some(dir) => {
            std::fs::create_dir_all(&dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
            clap_mangen::generate_to(command, &dir)
                .map_err(|e| anyhow::anyhow!("writing the pages into {}: {e}", dir.display()))?;
            println!("manual pages written to {}", dir.display());
        }
        None => clap_mangen::Man::new(command).render(&mut std::io::stdout())?,
    }
    Ok(())
}
