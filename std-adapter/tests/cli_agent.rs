//! `lense teach / recognize / correct / memory show` end to end on PCD files.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;
use common::lense;

use lense::io::{PointCloud, pcd};
use lense_core::Point;
use std::path::Path;

/// The visible half of a cylinder of `radius` and `height` (metres), 0.8 m in front of the
/// sensor, sampled on a 40 × 20 grid.
fn half_cylinder(dir: &Path, name: &str, radius: f32, height: f32) -> String {
    let mut points = Vec::new();
    for i in 0..40 {
        for j in 0..20 {
            let a = i as f32 * std::f32::consts::PI / 40.0;
            let z = j as f32 * height / 20.0;
            points.push(Point::xyz(
                radius * a.cos(),
                height / 2.0 - z,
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
    path.to_string_lossy().into_owned()
}

#[test]
fn teach_recognize_correct_and_show() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let memory = d.join("agent.lense").to_string_lossy().into_owned();
    let cans: Vec<String> = (0..3)
        .map(|i| half_cylinder(d, &format!("can{i}.pcd"), 0.03 + 0.002 * i as f32, 0.12))
        .collect();
    let plates: Vec<String> = (0..3)
        .map(|i| half_cylinder(d, &format!("plate{i}.pcd"), 0.12 + 0.005 * i as f32, 0.015))
        .collect();
    let mut args = vec![
        "teach",
        "--memory",
        &memory,
        "--label",
        "can",
        "--representations",
        "good+esf",
    ];
    args.extend(cans.iter().map(String::as_str));
    let (ok, text) = lense(&args);
    assert!(ok, "{text}");
    let mut args = vec!["teach", "--memory", &memory, "--label", "plate"];
    args.extend(plates.iter().map(String::as_str));
    let (ok, text) = lense(&args);
    assert!(ok, "{text}");

    let query_can = half_cylinder(d, "query_can.pcd", 0.031, 0.118);
    let query_plate = half_cylinder(d, "query_plate.pcd", 0.125, 0.014);
    let (ok, text) = lense(&["recognize", "--memory", &memory, &query_can, &query_plate]);
    assert!(ok, "{text}");
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].contains("query_can.pcd: can "), "{text}");
    assert!(lines[1].contains("query_plate.pcd: plate "), "{text}");
    assert!(
        lines[0].contains("good=can") && lines[0].contains("esf="),
        "{text}"
    );

    let odd = half_cylinder(d, "odd.pcd", 0.06, 0.06);
    let (ok, text) = lense(&["correct", "--memory", &memory, "--label", "bowl", &odd]);
    assert!(ok, "{text}");
    let (ok, text) = lense(&["memory", "show", &memory]);
    assert!(ok, "{text}");
    assert!(text.contains("3 categories, 2 members"), "{text}");
    let row = |name: &str| {
        text.lines()
            .find(|l| l.starts_with(name))
            .map(|l| l.split_whitespace().skip(1).collect::<Vec<_>>())
    };
    assert_eq!(row("can"), Some(vec!["3", "3"]), "{text}");
    assert_eq!(row("bowl"), Some(vec!["1", "1"]), "{text}");
}

#[test]
fn corrupt_memory_is_refused_not_overwritten() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let memory = d.join("agent.lense");
    std::fs::write(&memory, b"LNSE but not really an agent").unwrap();
    let view = half_cylinder(d, "v.pcd", 0.03, 0.1);
    let m = memory.to_string_lossy().into_owned();
    for args in [
        vec!["teach", "--memory", &m, "--label", "x", &view],
        vec!["recognize", "--memory", &m, &view],
        vec!["memory", "show", &m],
    ] {
        let (ok, text) = lense(&args);
        assert!(!ok, "{args:?} succeeded: {text}");
        assert!(
            text.contains("agent.lense"),
            "error does not name the file: {text}"
        );
    }
    assert_eq!(
        std::fs::read(&memory).unwrap(),
        b"LNSE but not really an agent"
    );
    let (ok, text) = lense(&[
        "recognize",
        "--memory",
        &m,
        &d.join("missing.pcd").to_string_lossy(),
    ]);
    assert!(!ok && text.contains("agent.lense"), "{text}");
}

#[test]
fn help_lists_the_agent_commands() {
    let (ok, text) = lense(&["--help"]);
    assert!(ok, "{text}");
    assert!(text.contains("Usage: lense"), "{text}");
    for command in ["memory", "teach", "recognize", "correct", "demo"] {
        assert!(
            text.lines()
                .any(|l| l.trim_start().starts_with(&format!("{command} "))),
            "`{command}` missing from --help: {text}"
        );
    }
    let (ok, text) = lense(&["memory", "--help"]);
    assert!(ok && text.contains("show"), "{text}");
    let (ok, text) = lense(&["memory", "show", "--help"]);
    assert!(ok && text.contains("<FILE>"), "{text}");
    // No subcommand, or an unknown one, is a usage error, not a silent success.
    let (ok, text) = lense(&[]);
    assert!(!ok && text.contains("Usage"), "{text}");
    let (ok, text) = lense(&["nonsense"]);
    assert!(!ok, "{text}");
}

/// `memory show` of a memory whose bytes were corrupted after it was written: refused with
/// the checksum error and the file's name, and the file stays as it is.
#[test]
fn memory_show_refuses_a_corrupted_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let memory = d.join("robot.lense");
    let m = memory.to_string_lossy().into_owned();
    let view = half_cylinder(d, "v.pcd", 0.03, 0.1);
    let (ok, text) = lense(&["teach", "--memory", &m, "--label", "can", &view]);
    assert!(ok, "{text}");
    let (ok, text) = lense(&["memory", "show", &m]);
    assert!(ok && text.contains("1 category, 4 members"), "{text}");
    let mut bytes = std::fs::read(&memory).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 0x10;
    std::fs::write(&memory, &bytes).unwrap();
    let (ok, text) = lense(&["memory", "show", &m]);
    assert!(!ok, "{text}");
    assert!(
        text.contains("robot.lense") && text.contains("checksum"),
        "{text}"
    );
    assert_eq!(
        text.matches("checksum").count(),
        1,
        "stated more than once: {text}"
    );
    let (ok, text) = lense(&["memory", "show", &d.join("absent.lense").to_string_lossy()]);
    assert!(!ok && text.contains("absent.lense"), "{text}");
    assert_eq!(
        text.matches("No such file").count(),
        1,
        "stated more than once: {text}"
    );
    assert_eq!(std::fs::read(&memory).unwrap(), bytes);
}
