//! The `lense` command line: a thin layer over the `lense` library. Each subcommand lives in
//! its own module under `cli/` with a clap `Args` struct and a `run` function.

mod cli;

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = cli::Cli::parse();
    match cli.run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("lense: error: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
