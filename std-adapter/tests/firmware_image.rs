//! A memory taught on the host answers the same on the device: the firmware example
//! (firmware-example/) embeds `data/host_taught.lense` (and the C firmware and the C ABI's
//! host test `data/host_taught_f32.lense`, of full-precision members), the image `lense memory export`
//! writes of a memory `lense teach` built from the example's own views (restaurant set,
//! SIMULATED), and checks its answers for the held-out views against
//! `data/host_answers.txt`, what `lense recognize` answers here. This test rebuilds both
//! files through the CLI and fails when the committed ones are not what the host gives now;
//! with `LENSE_UPDATE_FIRMWARE_IMAGE=1` it rewrites them instead.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use common::lense;
use lense::io::{PointCloud, pcd};
use lense_core::Point;
use std::path::{Path, PathBuf};

const CATEGORIES: [&str; 3] = ["bowl", "milk", "mug"];
const PER_CATEGORY: usize = 7;
const TAUGHT: usize = 4;
/// The device's members, in the firmware's order, with the core's default parameters; they
/// store u8 codes, as the firmware's flash memories do.
const MEMBERS: &str = "esf+good+vfh(radius=0.03)";

fn firmware_data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../firmware-example/data")
}

/// Writes the embedded view `data/<name>.bin` (x, y, z f32 LE, then r, g, b) as a PCD.
fn view_as_pcd(name: &str, dir: &Path) -> String {
    let bytes = std::fs::read(firmware_data().join(format!("{name}.bin"))).unwrap();
    let f = |r: &[u8], k: usize| f32::from_le_bytes(r[k..k + 4].try_into().unwrap());
    let points = bytes
        .chunks_exact(15)
        .map(|r| Point::xyz_rgb(f(r, 0), f(r, 4), f(r, 8), r[12], r[13], r[14]))
        .collect();
    let path = dir.join(format!("{name}.pcd"));
    pcd::write(
        &path,
        &PointCloud::from_points(points),
        pcd::Encoding::Binary,
    )
    .unwrap();
    path.display().to_string()
}

/// Compares `got` with the committed file `name`, or rewrites it when asked to.
fn matches_committed(name: &str, got: &[u8]) {
    let path = firmware_data().join(name);
    if std::env::var_os("LENSE_UPDATE_FIRMWARE_IMAGE").is_some() {
        std::fs::write(&path, got).unwrap();
        return;
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == got,
        "{} is not what the host gives now: rerun this test with LENSE_UPDATE_FIRMWARE_IMAGE=1",
        path.display()
    );
}

/// Teaches the firmware's views into a memory whose members store `quantize` codes, exports
/// its device image and asks the held-out views; returns the image and the answers, one
/// `<index> <category>` line per held-out view in the firmware's view order.
fn taught_image_and_answers(quantize: &str) -> (Vec<u8>, String) {
    let dir = tempfile::tempdir().unwrap();
    let memory = dir.path().join("taught.lense").display().to_string();
    let mut held_out = Vec::new();
    for category in CATEGORIES {
        let mut taught = Vec::new();
        for i in 0..PER_CATEGORY {
            let pcd = view_as_pcd(&format!("{category}_{i}"), dir.path());
            if i < TAUGHT {
                taught.push(pcd);
            } else {
                held_out.push(pcd);
            }
        }
        let mut args = vec!["teach", "--memory", &memory, "--label", category];
        if category == CATEGORIES[0] {
            args.extend(["--representations", MEMBERS, "--quantize", quantize]);
        }
        args.extend(taught.iter().map(String::as_str));
        let (ok, text) = lense(&args);
        assert!(ok, "{text}");
    }
    let image = dir.path().join("image.bin").display().to_string();
    let (ok, text) = lense(&["memory", "export", &memory, "--out", &image]);
    assert!(ok && text.contains("members esf, good, vfh"), "{text}");

    let mut args = vec!["recognize", "--memory", &memory];
    args.extend(held_out.iter().map(String::as_str));
    let (ok, text) = lense(&args);
    assert!(ok, "{text}");
    let mut answers = String::new();
    let indices = (0..CATEGORIES.len() * PER_CATEGORY).filter(|i| i % PER_CATEGORY >= TAUGHT);
    for (line, index) in text.lines().zip(indices) {
        let label = line.split(": ").nth(1).and_then(|r| r.split(' ').next());
        answers += &format!("{index} {}\n", label.unwrap());
    }
    assert_eq!(answers.lines().count(), held_out.len(), "{text}");
    (std::fs::read(&image).unwrap(), answers)
}

/// The Rust firmware's image (u8 members, as its flash memories store them) and the C
/// firmware's (full precision, as the C ABI stores them) answer the same here, and both are
/// the committed ones.
#[test]
fn the_firmware_embeds_the_image_and_answers_the_host_gives() {
    let (image, answers) = taught_image_and_answers("u8");
    let (image_f32, answers_f32) = taught_image_and_answers("off");
    assert_eq!(answers, answers_f32, "u8 and f32 members answer alike here");
    assert!(
        image.len() < image_f32.len() / 3,
        "{} vs {}",
        image.len(),
        image_f32.len()
    );
    matches_committed("host_taught.lense", &image);
    matches_committed("host_taught_f32.lense", &image_f32);
    matches_committed("host_answers.txt", answers.as_bytes());
}

#[test]
fn export_refuses_a_member_the_device_describes_otherwise() {
    let dir = tempfile::tempdir().unwrap();
    let memory = dir.path().join("m.lense").display().to_string();
    let view = view_as_pcd("mug_0", dir.path());
    let (ok, text) = lense(&[
        "teach",
        "--memory",
        &memory,
        "--label",
        "mug",
        "--representations",
        "esf+vfh",
        &view,
    ]);
    assert!(ok, "{text}");
    let image = dir.path().join("image.bin");
    let (ok, text) = lense(&[
        "memory",
        "export",
        &memory,
        "--out",
        &image.display().to_string(),
    ]);
    assert!(!ok, "{text}");
    assert!(
        text.contains("member 1 `vfh(radius=0.006)` cannot run on the device")
            && text.contains("teach with `vfh(radius=0.03)`"),
        "{text}"
    );
    assert!(!image.exists(), "nothing written");
}
