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

/// Runs `lense args`, failing the test if it has not finished within `secs` seconds (a hung
/// reader must fail, not stall the suite); returns success, the exit code and the output.
#[allow(dead_code)] // not every test file needs it
pub fn lense_within(secs: u64, args: &[&str]) -> (bool, Option<i32>, String) {
    let mut command = Command::new(env!("CARGO_BIN_EXE_lense"));
    command.args(args).stdout(std::process::Stdio::piped());
    finish_within(secs, command, args)
}

/// Runs `command` (stdout and stderr captured unless set) as [`lense_within`] does.
#[allow(dead_code)] // not every test file needs it
pub fn finish_within(
    secs: u64,
    mut command: Command,
    what: &[&str],
) -> (bool, Option<i32>, String) {
    use std::io::Read as _;
    use std::process::Stdio;
    let mut child = command
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the lense binary starts");
    let mut stderr = child.stderr.take().expect("stderr is piped");
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        stderr.read_to_string(&mut text).ok();
        text
    });
    let mut stdout = child.stdout.take();
    let out_reader = std::thread::spawn(move || {
        let mut text = String::new();
        if let Some(s) = stdout.as_mut() {
            s.read_to_string(&mut text).ok();
        }
        text
    });
    let started = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for lense") {
            break status;
        }
        if started.elapsed().as_secs() >= secs {
            let _ = child.kill();
            let _ = child.wait();
            panic!("lense {what:?} still running after {secs} s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    let text = out_reader.join().expect("stdout reader") + &reader.join().expect("stderr reader");
    (status.success(), status.code(), text)
}
