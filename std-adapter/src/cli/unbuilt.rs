//! A subcommand this build of lense left out (a cargo feature is off): it still parses, and
//! says which feature it needs instead of being missing from the command line.

use std::ffi::OsString;

/// Whatever was given to the left-out subcommand.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, hide = true)]
    _given: Vec<OsString>,
}

/// The error of running `lense COMMAND` without `feature`.
pub fn run(command: &str, feature: &str) -> anyhow::Result<()> {
    anyhow::bail!(
        "`lense {command}` needs lense built with `--features {feature}` \
         (for example `cargo run --release -p lense --features {feature} -- {command} ...`)"
    )
}
