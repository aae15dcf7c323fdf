//! The `lense` command line: a thin layer over the `lense` library. Each subcommand lives in
//! its own module under `cli/` with a clap `Args` struct and a `run` function.

mod cli;

use clap::Parser;
use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    let outcome = output_guard(|| cli.run());
    let flushed = std::io::stdout().flush();
    match outcome.and_then(|()| flushed.map_err(output_error)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            // Standard error may be closed too: then there is no one left to tell.
            let _ = writeln!(std::io::stderr(), "lense: error: {err:#}");
            ExitCode::FAILURE
        }
    }
}

fn output_error(cause: std::io::Error) -> anyhow::Error {
    anyhow::anyhow!("cannot write the output: {cause}")
}

/// Runs `run`, turning a failed write to standard output (a closed pipe such as
/// `lense memory show F | head -1`, a full disk) into an error: `print!` reports those by
/// panicking, which would otherwise end the command with a panic message and exit code 101.
/// Every other panic keeps its message and unwinds on.
fn output_guard(run: impl FnOnce() -> anyhow::Result<()>) -> anyhow::Result<()> {
    fn output_failure(payload: &(dyn std::any::Any + Send)) -> Option<&str> {
        let text = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())?;
        text.strip_prefix("failed printing to stdout: ")
    }
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if output_failure(info.payload()).is_none() {
            default_hook(info);
        }
    }));
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)) {
        Ok(result) => result,
        Err(payload) => match output_failure(&*payload) {
            Some(cause) => Err(anyhow::anyhow!("cannot write the output: {cause}")),
            None => std::panic::resume_unwind(payload),
        },
    }
}
