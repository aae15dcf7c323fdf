//! Helpers shared by the CLI tests of this crate.

use std::process::Command;

/// Runs the `lense` binary with `args`; returns whether it succeeded and what it printed
/// (standard output, then standard error).
pub fn lense(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_lense"))
        .args(args)
        .output()
        .expect("the lense binary starts");
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status.success(), text)
}
