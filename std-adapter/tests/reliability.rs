//! Issue 17's adversarial cases, end to end through the `lense` binary: output to a closed
//! pipe or a full device, special files as views and memories, inputs that decompress or
//! declare far more than they hold, trailing bytes after a memory, `eval`'s quiet successes,
//! kill -9 during `teach` and concurrent teaches. `RELIABILITY.md` has the figures.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;
use common::{finish_within, lense, lense_within};

use lense::io::{PointCloud, pcd};
use lense_core::Point;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// A half cylinder of `radius` 0.8 m in front of the sensor (800 points), as a binary PCD.
fn view(dir: &Path, name: &str, radius: f32) -> PathBuf {
    let mut points = Vec::new();
    for i in 0..40 {
        for j in 0..20 {
            let a = i as f32 * std::f32::consts::PI / 40.0;
            points.push(Point::xyz(
                radius * a.cos(),
                0.06 - j as f32 * 0.006,
                0.8 - radius * a.sin(),
            ));
        }
    }
    let path = dir.join(name);
    pcd::write(
        &path,
        &PointCloud::from_points(points),
        pcd::Encoding::Binary,
    )
    .unwrap();
    path
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A memory file taught `label` from one view (GOOD only, so teaching is fast).
fn memory(dir: &Path, label: &str) -> PathBuf {
    let memory = dir.join("agent.lense");
    let v = view(dir, "seed.pcd", 0.03);
    let (ok, text) = lense(&[
        "teach",
        "--memory",
        s(&memory),
        "--label",
        label,
        "--representations",
        "good",
        s(&v),
    ]);
    assert!(ok, "{text}");
    memory
}

fn labels_of(memory: &Path) -> Vec<String> {
    let bytes = lense::agent::memory_file::read_verified(memory).unwrap();
    let state = lense_core::learning::persist::SavedState::parse(&bytes).unwrap();
    let mut labels: Vec<String> = state.labels().flatten().map(str::to_owned).collect();
    labels.sort();
    labels
}

fn mkfifo(path: &Path) {
    let made = Command::new("mkfifo").arg(path).status().unwrap();
    assert!(made.success());
}

#[test]
fn output_into_a_closed_pipe_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let memory = memory(dir.path(), "mug");
    // `lense memory show F | head -0`: the reading end is gone before lense writes.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let mut command = Command::new(env!("CARGO_BIN_EXE_lense"));
    command.args(["memory", "show", s(&memory)]).stdout(writer);
    let (ok, code, text) = finish_within(30, command, &["memory", "show"]);
    assert!(!ok);
    assert_eq!(code, Some(1), "{text}");
    assert!(
        text.contains("lense: error: cannot write the output") && text.contains("pipe"),
        "{text}"
    );
    assert!(!text.contains("panicked"), "{text}");
}

#[test]
fn output_to_a_full_device_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let memory = memory(dir.path(), "mug");
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let mut command = Command::new(env!("CARGO_BIN_EXE_lense"));
    command
        .args(["memory", "show", s(&memory)])
        .stdout(Stdio::from(full));
    let (ok, code, text) = finish_within(30, command, &["memory", "show"]);
    assert!(!ok);
    assert_eq!(code, Some(1), "{text}");
    assert!(text.contains("No space left on device"), "{text}");
    assert!(!text.contains("panicked"), "{text}");
}

#[test]
fn special_files_as_views_or_memories_are_refused_without_hanging() {
    let dir = tempfile::tempdir().unwrap();
    let memory = memory(dir.path(), "mug");
    let fifo_view = dir.path().join("view.pcd");
    mkfifo(&fifo_view);
    let fifo_memory = dir.path().join("pipe.lense");
    mkfifo(&fifo_memory);
    let cases: [Vec<&str>; 4] = [
        vec!["recognize", "--memory", s(&memory), s(&fifo_view)],
        vec!["describe", s(&fifo_view), "--descriptor", "good"],
        vec!["memory", "show", s(&fifo_memory)],
        vec!["recognize", "--memory", s(&fifo_memory), s(&fifo_view)],
    ];
    for args in &cases {
        let (ok, code, text) = lense_within(10, args);
        assert!(!ok && code == Some(1), "{args:?}: {text}");
        assert!(text.contains("FIFO"), "{args:?}: {text}");
    }
    for args in [
        vec!["memory", "show", "/dev/zero"],
        vec!["recognize", "--memory", "/dev/zero", s(&fifo_view)],
    ] {
        let (ok, code, text) = lense_within(10, &args);
        assert!(!ok && code == Some(1), "{args:?}: {text}");
        assert!(text.contains("character device"), "{args:?}: {text}");
    }
}

#[test]
fn a_file_of_zero_bytes_named_pcd_gives_a_short_error() {
    let dir = tempfile::tempdir().unwrap();
    let zeros = dir.path().join("zeros.pcd");
    std::fs::write(&zeros, vec![0u8; 20 << 20]).unwrap();
    let (ok, code, text) = lense_within(30, &["describe", s(&zeros), "--descriptor", "good"]);
    assert!(!ok && code == Some(1), "{text}");
    assert!(
        text.len() < 400,
        "{} bytes of error: {}",
        text.len(),
        &text[..400]
    );
    assert!(
        text.contains("zeros.pcd") && text.contains("20971520 bytes"),
        "{text}"
    );
}

/// `lense` with `LENSE_MAX_INPUT` set, within `secs` seconds.
fn lense_capped(cap: &str, secs: u64, args: &[&str]) -> (bool, Option<i32>, String) {
    let mut command = Command::new(env!("CARGO_BIN_EXE_lense"));
    command
        .args(args)
        .env("LENSE_MAX_INPUT", cap)
        .stdout(Stdio::piped());
    finish_within(secs, command, args)
}

#[test]
fn an_archive_member_above_the_cap_is_refused_before_it_is_decompressed() {
    let dir = tempfile::tempdir().unwrap();
    let archive = dir.path().join("bowl.tar.xz");
    {
        let file = std::fs::File::create(&archive).unwrap();
        let xz = liblzma::write::XzEncoder::new(file, 6);
        let mut tar = tar::Builder::new(xz);
        let add = |tar: &mut tar::Builder<_>, name: &str, bytes: &[u8]| {
            let mut header = tar::Header::new_gnu();
            header.set_size(bytes.len() as u64);
            header.set_mode(0o644);
            header.set_cksum();
            tar.append_data(&mut header, name, bytes).unwrap();
        };
        let small = std::fs::read(view(dir.path(), "small.pcd", 0.03)).unwrap();
        add(&mut tar, "bowl/bowl_1/bowl_1_1_1.pcd", &small);
        // 16 MiB that compress to a few KiB: the bomb, scaled down under a 1 MiB cap.
        add(&mut tar, "bowl/bowl_1/bowl_1_1_2.pcd", &vec![0u8; 16 << 20]);
        tar.into_inner().unwrap().finish().unwrap();
    }
    assert!(std::fs::metadata(&archive).unwrap().len() < 100_000);
    let (ok, code, text) = lense_capped("1M", 30, &["dataset", "info", s(&archive)]);
    assert!(!ok && code == Some(1), "{text}");
    assert!(
        text.contains("bowl_1_1_2.pcd")
            && text.contains("16777216 bytes")
            && text.contains("read limit"),
        "{text}"
    );
    assert!(text.len() < 600, "{text}");
}

#[test]
fn a_compressed_pcd_declaring_more_than_the_cap_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let points: Vec<Point> = (0..200_000)
        .map(|i| Point::xyz((i % 500) as f32 * 1e-4, (i / 500) as f32 * 1e-4, 0.8))
        .collect();
    let path = dir.path().join("dense.pcd");
    pcd::write(
        &path,
        &PointCloud::from_points(points),
        pcd::Encoding::BinaryCompressed,
    )
    .unwrap();
    let size = std::fs::metadata(&path).unwrap().len();
    assert!(size < 1 << 20, "{size}");
    let (ok, code, text) = lense_capped("1M", 30, &["describe", s(&path), "--descriptor", "good"]);
    assert!(!ok && code == Some(1), "{text}");
    assert!(
        text.contains("dense.pcd")
            && text.contains("decompressed data")
            && text.contains("read limit"),
        "{text}"
    );
    // The same file reads under the default cap.
    let (ok, text) = lense(&["describe", s(&path), "--descriptor", "good"]);
    assert!(ok, "{text}");
}

#[test]
fn a_memory_with_trailing_bytes_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let memory = memory(dir.path(), "mug");
    let mut bytes = std::fs::read(&memory).unwrap();
    bytes.extend_from_slice(b"appended");
    std::fs::write(&memory, &bytes).unwrap();
    let (ok, text) = lense(&["memory", "show", s(&memory)]);
    assert!(!ok, "{text}");
    assert!(
        text.contains("agent.lense") && text.contains("8 trailing bytes"),
        "{text}"
    );
}

/// `root/<cat>/<cat>_<i>.pcd` for each `(cat, views)`.
fn small_dataset(root: &Path, categories: &[(&str, usize)]) {
    for &(cat, views) in categories {
        std::fs::create_dir_all(root.join(cat)).unwrap();
        for v in 0..views {
            view(
                &root.join(cat),
                &format!("{cat}_{v}.pcd"),
                0.03 + 0.004 * v as f32,
            );
        }
    }
}

#[test]
fn eval_refuses_zero_runs_and_warns_about_misleading_data() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    small_dataset(&data, &[("mug", 4)]);
    std::fs::write(data.join("mug").join("stray.pcd"), b"").unwrap();
    let (ok, text) = lense(&[
        "eval",
        "open-ended",
        s(&data),
        "--method",
        "good",
        "--runs",
        "0",
    ]);
    assert!(!ok, "{text}");
    assert!(text.contains("--runs"), "{text}");
    let (_, text) = lense(&[
        "eval",
        "offline",
        s(&data),
        "--method",
        "good",
        "--folds",
        "2",
    ]);
    assert!(
        text.contains("warning: only one category (`mug`)"),
        "{text}"
    );
    assert!(
        text.contains("warning: 1 point-cloud file outside"),
        "{text}"
    );
    let two = dir.path().join("two");
    small_dataset(&two, &[("mug", 3), ("plate", 1)]);
    let (_, text) = lense(&[
        "eval",
        "offline",
        s(&two),
        "--method",
        "good",
        "--folds",
        "2",
    ]);
    assert!(
        text.contains("warning: 1 category has a single view (plate)"),
        "{text}"
    );
}

/// A small deterministic generator for the kill points.
struct XorShift(u64);
impl XorShift {
    fn below(&mut self, n: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % n.max(1)
    }
}

/// Names in `dir` other than the memory, its lock file and the views.
fn strays(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "agent.lense" && n != ".agent.lense.lock" && !n.ends_with(".pcd"))
        .collect()
}

/// kill -9 at random points of `lense teach` on a memory of several MB, many times: the
/// memory is always the old or the new valid version, and once a teach has succeeded no
/// temporary file is left. (`RELIABILITY.md` records a run.)
#[test]
#[ignore = "long: about a minute of teaching and killing"]
fn kill_9_during_teach_leaves_the_old_or_the_new_memory_and_no_temporary() {
    const KILLS: usize = 60;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let memory = d.join("agent.lense");
    // A large memory, taught through the library: 6 000 GOOD instances (~6 MB).
    {
        use lense::representation::{Context, MemberSpec};
        use lense_core::AgentConfig;
        let good: MemberSpec = "good".parse().unwrap();
        let mut agent =
            lense::agent::new_agent(&[good], AgentConfig::default(), &Context::default()).unwrap();
        let cloud = lense::io::read_cloud(&view(d, "base.pcd", 0.05)).unwrap();
        let refs: Vec<&[Point]> = (0..6000).map(|_| cloud.points.as_slice()).collect();
        agent.teach("base", &refs).unwrap();
        lense::agent::save(&memory, &agent).unwrap();
    }
    assert!(std::fs::metadata(&memory).unwrap().len() > 5 << 20);
    let v = view(d, "new.pcd", 0.02);
    let teach = |label: &str| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_lense"));
        c.args(["teach", "--memory", s(&memory), "--label", label, s(&v)])
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        c
    };
    // How long one teach takes here: the kills fall uniformly within it.
    let started = std::time::Instant::now();
    assert!(teach("warmup").status().unwrap().success());
    let span = started.elapsed().as_micros() as u64;
    let mut rng = XorShift(0x17);
    let mut labels = labels_of(&memory);
    let (mut old, mut new) = (0, 0);
    for i in 0..KILLS {
        let label = format!("kill{i}");
        let mut child = teach(&label).spawn().unwrap();
        std::thread::sleep(std::time::Duration::from_micros(rng.below(span * 12 / 10)));
        child.kill().ok(); // SIGKILL
        child.wait().unwrap();
        let now = labels_of(&memory);
        if now == labels {
            old += 1;
        } else {
            let mut expected = labels.clone();
            expected.push(label);
            expected.sort();
            assert_eq!(
                now, expected,
                "kill {i}: neither the old nor the new memory"
            );
            new += 1;
            labels = now;
        }
    }
    eprintln!("{KILLS} kills: {old} left the old memory, {new} the new; one teach {span} µs");
    assert!(old > 0, "no kill landed before the replace");
    assert!(teach("after").status().unwrap().success());
    assert!(labels_of(&memory).contains(&"after".to_owned()));
    assert_eq!(strays(d), Vec::<String>::new(), "temporaries left");
}

/// Concurrent `lense teach` processes on one memory: every one that exits 0 has its label in
/// the file (before the lock, one of two was lost 20 times out of 20).
#[test]
fn concurrent_teaches_keep_every_acknowledged_label() {
    const WRITERS: usize = 8;
    let dir = tempfile::tempdir().unwrap();
    let memory = memory(dir.path(), "first");
    let v = view(dir.path(), "v.pcd", 0.025);
    let children: Vec<_> = (0..WRITERS)
        .map(|i| {
            Command::new(env!("CARGO_BIN_EXE_lense"))
                .args([
                    "teach",
                    "--memory",
                    s(&memory),
                    "--label",
                    &format!("writer{i}"),
                    s(&v),
                ])
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let mut acknowledged = vec!["first".to_owned()];
    for (i, child) in children.into_iter().enumerate() {
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        acknowledged.push(format!("writer{i}"));
    }
    acknowledged.sort();
    assert_eq!(labels_of(&memory), acknowledged);
    assert_eq!(strays(dir.path()), Vec::<String>::new());
}

/// A view far denser than any sensor gives is downsampled before description, and the
/// command says so; `--max-points 0` describes it as it is.
#[test]
fn a_dense_view_is_downsampled_and_reported() {
    let dir = tempfile::tempdir().unwrap();
    // 4 900 points 0.2 mm apart: all in one 3 cm cube.
    let points: Vec<Point> = (0..4900)
        .map(|i| Point::xyz((i % 70) as f32 * 2e-4, (i / 70) as f32 * 2e-4, 0.8))
        .collect();
    let path = dir.path().join("dense.pcd");
    pcd::write(
        &path,
        &PointCloud::from_points(points),
        pcd::Encoding::Binary,
    )
    .unwrap();
    let (ok, text) = lense(&["describe", s(&path), "--descriptor", "good"]);
    assert!(ok, "{text}");
    assert!(
        text.contains("dense.pcd: 4900 points, 4900 in the densest 3 cm cube")
            && text.contains("voxel-downsampled with a 1 mm grid to 196 points"),
        "{text}"
    );
    let (ok, text) = lense(&[
        "describe",
        s(&path),
        "--descriptor",
        "good",
        "--max-points",
        "0",
    ]);
    assert!(ok && !text.contains("downsampled"), "{text}");
}
