//! `lense segment`, `lense scene` and `lense eval segmentation` end to end: on a hand-made
//! frame in the plain suite, on the shared frames with `--include-ignored`.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;
use common::lense;

use lense::scene::tabletop::{Block, render};
use std::path::{Path, PathBuf};

/// Two boxes on a table, 0.06 m apart, as an organized PCD with a `label` field in the mOSD
/// convention (table 1, object k as 10 k); returns its path and the per-pixel truth.
fn two_box_frame(dir: &Path) -> (PathBuf, Vec<u32>) {
    let blocks = [
        Block { x: (-0.15, -0.03), z: (0.75, 0.87), bottom: 0.0, top: 0.10, label: 2 },
        Block { x: (0.03, 0.13), z: (0.70, 0.80), bottom: 0.0, top: 0.15, label: 3 },
    ];
    let (frame, truth) = render(&blocks, 320, 240, 262.5);
    let mosd: Vec<u32> = truth
        .iter()
        .zip(&frame.points)
        .map(|(&t, p)| match t {
            _ if !p[0].is_finite() => 0,
            0 => 1,
            k => 10 * k,
        })
        .collect();
    let path = dir.join("scene7.pcd");
    std::fs::write(&path, frame.to_pcd_bytes(Some(&mosd)).unwrap()).unwrap();
    (path, truth)
}

#[test]
fn segment_prints_two_objects_and_writes_per_point_labels() {
    let dir = tempfile::tempdir().unwrap();
    let (frame, truth) = two_box_frame(dir.path());
    let labels = dir.path().join("labels.txt");
    let preview = dir.path().join("preview.png");
    let (ok, out) = lense(&[
        "segment",
        frame.to_str().unwrap(),
        "--labels",
        labels.to_str().unwrap(),
        "--preview",
        preview.to_str().unwrap(),
    ]);
    assert!(ok, "{out}");
    let objects: Vec<serde_json::Value> = out
        .lines()
        .filter(|l| l.starts_with('{'))
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(objects.len(), 2, "{out}");
    let labels: Vec<u32> = std::fs::read_to_string(&labels)
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    assert_eq!(labels.len(), 320 * 240);
    // Each predicted object is one true box, never table; each box is at least 90 % found.
    for object in &objects {
        let index = object["index"].as_u64().unwrap() as u32;
        let mine: Vec<u32> = (0..labels.len())
            .filter(|&i| labels[i] == index)
            .map(|i| truth[i])
            .collect();
        assert_eq!(mine.len() as u64, object["points"].as_u64().unwrap());
        let first = mine[0];
        assert!(first != 0 && mine.iter().all(|&t| t == first), "object {index}");
        let size = truth.iter().filter(|&&t| t == first).count();
        assert!(mine.len() as f64 > 0.9 * size as f64, "object {index}: {} of {size}", mine.len());
    }
    assert!(image::open(&preview).is_ok());
}

#[test]
fn eval_segmentation_scores_the_hand_made_frame() {
    let dir = tempfile::tempdir().unwrap();
    two_box_frame(dir.path());
    let out_dir = dir.path().join("out");
    let (ok, out) = lense(&[
        "eval",
        "segmentation",
        dir.path().to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(ok, "{out}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("results.json")).unwrap()).unwrap();
    let scene = &json["report"]["scenes"][0];
    assert_eq!(scene["scene"], "scene7");
    assert_eq!(scene["n_gt"], 2);
    assert_eq!(scene["n_pred"], 2);
    assert_eq!(scene["tp"], 2);
    assert!(out.contains("| ALL | 1 | 2 | 2 | 1.000 | 1.000 | 1.000 |"), "{out}");
}
