//! Typed options: a bad value is refused when the command line is parsed, before anything is
//! read or written, and the error lists the valid values.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;
use common::lense;

use lense::io::{PointCloud, pcd};
use lense_core::Point;

/// A small box-shaped view written as PCD; returns its path.
fn view(dir: &std::path::Path) -> String {
    let mut points = Vec::new();
    for i in 0..20 {
        for j in 0..20 {
            points.push(Point::xyz(i as f32 * 0.005, j as f32 * 0.005, 0.8));
            points.push(Point::xyz(i as f32 * 0.005, 0.0, 0.8 + j as f32 * 0.005));
        }
    }
    let path = dir.join("view.pcd");
    pcd::write(
        &path,
        &PointCloud::from_points(points),
        pcd::Encoding::Binary,
    )
    .unwrap();
    path.to_string_lossy().into_owned()
}

#[test]
fn teach_refuses_k_outside_1_to_16_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let v = view(dir.path());
    let memory = dir.path().join("agent.lense");
    let m = memory.to_str().unwrap();
    for k in ["0", "17"] {
        let (ok, text) = lense(&["teach", "--memory", m, "--label", "box", "--k", k, &v]);
        assert!(!ok, "--k {k} accepted: {text}");
        assert!(text.contains("--k") && text.contains("1..=16"), "{text}");
        assert!(!memory.exists(), "--k {k} wrote a memory");
    }
    let (ok, text) = lense(&["teach", "--memory", m, "--label", "box", "--k", "16", &v]);
    assert!(ok, "{text}");
    assert!(memory.exists());
}

#[test]
fn bad_values_are_answered_with_the_valid_ones() {
    let dir = tempfile::tempdir().unwrap();
    let v = view(dir.path());
    let memory = dir.path().join("agent.lense");
    let m = memory.to_str().unwrap();
    let teach = |flag: &str, value: &str| {
        lense(&["teach", "--memory", m, "--label", "box", flag, value, &v])
    };
    let (ok, text) = teach("--distance", "foo");
    assert!(
        !ok && text.contains("motyka") && text.contains("euclidean"),
        "{text}"
    );
    let (ok, text) = teach("--representations", "esf+goood");
    assert!(
        !ok && text.contains("goood") && text.contains("good, esf"),
        "{text}"
    );
    assert!(!memory.exists());
    let (ok, text) = lense(&["eval", "offline", "/nonexistent", "--method", "goood"]);
    assert!(!ok && text.contains("good, esf, vfh, grsd"), "{text}");
    assert!(!text.contains("features"), "no internal names: {text}");
    let (ok, text) = lense(&[
        "eval",
        "offline",
        "/nonexistent",
        "--method",
        "good",
        "--noise",
        "5",
    ]);
    assert!(
        !ok && text.contains("metres") && text.contains("5mm"),
        "{text}"
    );
    let (ok, text) = lense(&[
        "eval",
        "offline",
        "/nonexistent",
        "--method",
        "good",
        "--classifiers",
        "lda",
    ]);
    assert!(!ok && text.contains("knn, gnb"), "{text}");
}

#[test]
fn help_says_what_lense_is_without_internal_documents() {
    let (ok, text) = lense(&["--help"]);
    assert!(ok, "{text}");
    let first = text.lines().next().unwrap();
    assert!(first.contains("3D object recognition"), "{first}");
    let mut all = text.clone();
    for command in [
        "demo",
        "teach",
        "recognize",
        "correct",
        "describe",
        "eval",
        "memory",
        "synth",
        "embed",
        "views",
        "dataset",
        "perturb",
        "scene",
        "segment",
        "bench",
        "bench-recognition",
        "bench-deep",
        "convert",
    ] {
        let (_, help) = lense(&[command, "--help"]);
        all.push_str(&help);
    }
    for sub in [
        ["eval", "offline"],
        ["eval", "open-ended"],
        ["memory", "show"],
        ["dataset", "info"],
    ] {
        let (_, help) = lense(&[sub[0], sub[1], "--help"]);
        all.push_str(&help);
    }
    for internal in [".md", "GRSD_SORTED", "spec ", "harness"] {
        assert!(!all.contains(internal), "help mentions `{internal}`");
    }
    let mm: Vec<&str> = all
        .lines()
        .filter(|l| l.contains(" mm") || l.contains("millimetre"))
        .collect();
    assert!(mm.is_empty(), "help gives lengths in millimetres: {mm:?}");
}

/// `--json` on `describe`, `dataset info` and `memory show`: one JSON object each, with the
/// same figures as the text output.
#[test]
fn describe_dataset_info_and_memory_show_speak_json() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    std::fs::create_dir_all(data.join("box")).unwrap();
    let v = view(&data.join("box"));
    let renamed = data.join("box").join("box_0.pcd");
    std::fs::rename(&v, &renamed).unwrap();
    let v = renamed.to_str().unwrap();
    let json = |args: &[&str]| -> serde_json::Value {
        let (ok, text) = lense(args);
        assert!(ok, "{text}");
        serde_json::from_str(text.lines().last().unwrap()).unwrap()
    };
    let d = json(&["describe", v, "--descriptor", "good(bins=5)", "--json"]);
    assert_eq!(d["dim"], 75);
    assert_eq!(d["values"].as_array().unwrap().len(), 75);
    assert!(
        d["descriptor"].as_str().unwrap().starts_with("good(bins=5"),
        "{d}"
    );
    let (_, line) = lense(&["describe", v, "--descriptor", "good(bins=5)"]);
    let first: f64 = line.split_whitespace().next().unwrap().parse().unwrap();
    assert!((d["values"][0].as_f64().unwrap() - first).abs() < 1e-6);

    let info = json(&["dataset", "info", data.to_str().unwrap(), "--json"]);
    assert_eq!(info["views"], 1);
    assert_eq!(info["categories"][0]["name"], "box");
    assert_eq!(info["categories"][0]["points"]["max"], 800);

    let memory = dir.path().join("m.lense");
    let m = memory.to_str().unwrap();
    let (ok, text) = lense(&[
        "teach",
        "--memory",
        m,
        "--label",
        "box",
        "--representations",
        "good+esf",
        v,
    ]);
    assert!(ok && text.contains("with 1 view;"), "{text}");
    let shown = json(&["memory", "show", m, "--json"]);
    assert_eq!(shown["members"].as_array().unwrap().len(), 2);
    assert_eq!(shown["members"][0]["k"], 3);
    assert_eq!(shown["members"][1]["distance"], "motyka");
    assert_eq!(shown["categories"][0]["name"], "box");
    assert_eq!(
        shown["categories"][0]["instances"],
        serde_json::json!([1, 1])
    );
}

/// Completions and manual pages come from the command-line definition: every subcommand is
/// in them.
#[test]
fn completions_and_man_pages_cover_every_command() {
    for shell in ["bash", "zsh", "fish"] {
        let (ok, text) = lense(&["completions", shell]);
        assert!(ok, "{text}");
        for command in ["teach", "recognize", "convert", "eval", "plot-format"] {
            assert!(text.contains(command), "{shell} completion lacks {command}");
        }
    }
    let (ok, text) = lense(&["completions", "tcsh"]);
    assert!(!ok && text.contains("bash"), "{text}");
    let (ok, page) = lense(&["man"]);
    assert!(ok, "{page}");
    assert!(
        page.starts_with(".ie") || page.contains(".TH lense"),
        "{}",
        &page[..200]
    );
    assert!(page.contains("3D object recognition") && page.contains("teach"));
    let dir = tempfile::tempdir().unwrap();
    let (ok, text) = lense(&["man", "--out", dir.path().to_str().unwrap()]);
    assert!(ok, "{text}");
    for page in ["lense.1", "lense-teach.1", "lense-eval-offline.1"] {
        assert!(dir.path().join(page).is_file(), "{page} missing");
    }
}
