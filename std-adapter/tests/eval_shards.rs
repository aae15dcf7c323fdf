//! `lense eval … --shard I/N` and `lense eval merge` end to end: for every shardable command
//! the merged shards write the files of the single run, with the same `results.json` apart
//! from measured times (`seconds`) and the command line; a merge of shards that do not
//! belong together is refused, naming the file.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;
use common::lense;

use serde_json::Value;
use std::path::{Path, PathBuf};

/// A small synthetic dataset (4 categories × 2 instances × 5 views) in `dir/name`.
fn synth(dir: &Path, name: &str, seed: &str) -> String {
    let out = dir.join(name);
    let (ok, text) = lense(&[
        "synth",
        "--out",
        out.to_str().unwrap(),
        "--categories",
        "4",
        "--instances",
        "2",
        "--views",
        "5",
        "--seed",
        seed,
    ]);
    assert!(ok, "{text}");
    out.to_str().unwrap().to_string()
}

fn run(args: &[String], extra: &[&str]) -> String {
    let all: Vec<&str> = args
        .iter()
        .map(String::as_str)
        .chain(extra.iter().copied())
        .collect();
    let (ok, text) = lense(&all);
    assert!(ok, "lense {all:?}:\n{text}");
    text
}

/// `results.json` of `dir` without what legitimately differs: measured times (`seconds`,
/// `ms`, `median_scene_ms`) and the command line.
fn normalised(dir: &Path) -> Value {
    fn strip(v: &mut Value) {
        match v {
            Value::Object(map) => {
                for key in ["seconds", "ms", "median_scene_ms", "command"] {
                    map.remove(key);
                }
                map.values_mut().for_each(strip);
            }
            Value::Array(items) => items.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let text = std::fs::read_to_string(dir.join("results.json")).unwrap();
    let mut value: Value = serde_json::from_str(&text).unwrap();
    strip(&mut value);
    value
}

fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Runs `args` whole into `dir/whole` and as `shards` shards merged into `dir/merged`, and
/// checks both wrote the same files with the same results; CSV files without a `seconds`
/// column must be byte for byte the same.
fn shards_merge_to_the_single_run(dir: &Path, args: &[String], shards: usize) {
    let whole = dir.join("whole");
    run(args, &["--out", whole.to_str().unwrap()]);
    let mut merge: Vec<String> = vec!["eval".into(), "merge".into()];
    for i in 0..shards {
        let out = dir.join(format!("shard-{i}"));
        let shard = format!("{i}/{shards}");
        let text = run(args, &["--shard", &shard, "--out", out.to_str().unwrap()]);
        assert!(text.contains(&format!("shard {shard}:")), "{text}");
        merge.push(out.to_str().unwrap().into());
    }
    let merged = dir.join("merged");
    let text = run(&merge, &["--out", merged.to_str().unwrap()]);
    assert!(
        text.contains("total"),
        "the merge reports the shards' times:\n{text}"
    );
    assert_eq!(normalised(&whole), normalised(&merged));
    assert_eq!(files(&whole), files(&merged));
    for name in files(&whole).iter().filter(|n| n.ends_with(".csv")) {
        let a = std::fs::read_to_string(whole.join(name)).unwrap();
        if !a.lines().next().unwrap_or_default().contains("seconds") {
            let b = std::fs::read_to_string(merged.join(name)).unwrap();
            assert_eq!(a, b, "{name}");
        }
    }
}

fn args(parts: &[&str]) -> Vec<String> {
    parts.iter().map(|s| s.to_string()).collect()
}

#[test]
fn offline_with_every_experiment_merges_to_the_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let data = synth(dir.path(), "data", "0");
    let a = args(&[
        "eval",
        "offline",
        &data,
        "--method",
        "good,esf,ensemble:good+esf",
        "--folds",
        "3",
        "--distance-sweep",
        "--category-subsets",
        "2,3",
        "--classifiers",
        "knn",
        "--noise",
        "2mm",
        "--downsample",
        "3mm",
        "--seed",
        "5",
    ]);
    shards_merge_to_the_single_run(dir.path(), &a, 3);
}

#[test]
fn open_ended_merges_to_the_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let data = synth(dir.path(), "data", "0");
    let a = args(&[
        "eval",
        "open-ended",
        &data,
        "--method",
        "good,esf",
        "--runs",
        "3",
        "--seed",
        "2",
    ]);
    shards_merge_to_the_single_run(dir.path(), &a, 3);
}

#[test]
fn open_set_merges_to_the_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let data = synth(dir.path(), "data", "0");
    let a = args(&[
        "eval", "open-set", &data, "--method", "good,esf", "--known", "2", "--runs", "3",
    ]);
    shards_merge_to_the_single_run(dir.path(), &a, 3);
}

/// A small scene dataset (`lense synth --scenes 5`) in `dir/scenes`.
fn scenes(dir: &Path) -> String {
    let out = dir.join("scenes");
    let (ok, text) = lense(&[
        "synth",
        "--out",
        out.to_str().unwrap(),
        "--scenes",
        "5",
        "--categories",
        "3",
        "--teach-views",
        "2",
    ]);
    assert!(ok, "{text}");
    out.to_str().unwrap().to_string()
}

#[test]
fn segmentation_merges_to_the_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let data = scenes(dir.path()) + "/scenes";
    let a = args(&["eval", "segmentation", &data]);
    shards_merge_to_the_single_run(dir.path(), &a, 3);
}

#[test]
fn scenes_merge_to_the_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let data = scenes(dir.path());
    let a = args(&["eval", "scenes", &data, "--representations", "good+esf"]);
    shards_merge_to_the_single_run(dir.path(), &a, 2);
}

/// Shard `shard` of `eval offline DATA --method good` (plus `extra`) into `dir/name`.
fn shard(dir: &Path, name: &str, data: &str, shard: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let mut a = args(&["eval", "offline", data, "--method", "good", "--folds", "2"]);
    a.extend(extra.iter().map(|s| s.to_string()));
    run(&a, &["--shard", shard, "--out", out.to_str().unwrap()]);
    out
}

fn refused(dirs: &[&Path]) -> String {
    let mut a = vec!["eval", "merge"];
    a.extend(dirs.iter().map(|d| d.to_str().unwrap()));
    let out = dirs[0].parent().unwrap().join("refused");
    a.extend(["--out", out.to_str().unwrap()]);
    let (ok, text) = lense(&a);
    assert!(!ok, "merged: {text}");
    assert!(!out.join("results.json").exists());
    text
}

#[test]
fn merge_refuses_shards_that_do_not_belong_together() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let data = synth(d, "data", "0");
    let other = synth(d, "other", "1");
    let s0 = shard(d, "s0", &data, "0/2", &[]);
    let s1 = shard(d, "s1", &data, "1/2", &[]);
    let seed = shard(d, "seed", &data, "1/2", &["--seed", "9"]);
    let dataset = shard(d, "dataset", &other, "1/2", &[]);
    let methods = shard(d, "methods", &data, "1/2", &["--method", "esf"]);
    let three = shard(d, "three", &data, "1/3", &[]);
    let open_ended = d.join("oe");
    run(
        &args(&[
            "eval",
            "open-ended",
            &data,
            "--method",
            "good",
            "--runs",
            "2",
        ]),
        &["--shard", "1/2", "--out", open_ended.to_str().unwrap()],
    );
    let file = |p: &Path| p.join("results.json").display().to_string();
    for (bad, what) in [
        (&seed, "the seed differs"),
        (&dataset, "the dataset differs"),
        (&methods, "the settings differ"),
        (&three, "the shard count differs"),
        (&open_ended, "the command differs"),
    ] {
        let text = refused(&[&s0, bad]);
        assert!(text.contains(&file(bad)), "{text}");
        assert!(text.contains(what), "{what}: {text}");
    }
    let text = refused(&[&s0]);
    assert!(text.contains("shards 1 of 2 are missing"), "{text}");
    let text = refused(&[&s0, &s1, &s1]);
    assert!(
        text.contains(&format!("{}: shard 1/2 is also in", file(&s1))),
        "{text}"
    );
    let text = refused(&[&s0, &d.join("nowhere")]);
    assert!(text.contains("nowhere"), "{text}");
    // A single run's results are not a shard.
    let whole = d.join("whole");
    run(
        &args(&["eval", "offline", &data, "--method", "good", "--folds", "2"]),
        &["--out", whole.to_str().unwrap()],
    );
    let text = refused(&[&whole]);
    assert!(text.contains("not a partial result"), "{text}");
}

#[test]
fn bad_shards_are_refused_before_anything_runs() {
    for (shard, message) in [
        ("3/3", "index must be below the count"),
        ("a/2", "index `a` is not a whole number"),
        ("0/0", "count must be at least 1"),
        ("1", "write I/N"),
    ] {
        let (ok, text) = lense(&[
            "eval", "offline", "nowhere", "--method", "good", "--shard", shard, "--out", "x",
        ]);
        assert!(!ok && text.contains(message), "{shard}: {text}");
    }
    let (ok, text) = lense(&[
        "eval", "offline", "nowhere", "--method", "good", "--shard", "0/2",
    ]);
    assert!(!ok && text.contains("--out"), "a shard needs --out: {text}");
}

#[test]
fn a_feature_cache_filled_by_shards_gives_the_same_results() {
    let dir = tempfile::tempdir().unwrap();
    let data = synth(dir.path(), "data", "0");
    let cache = dir.path().join("cache");
    let cache = cache.to_str().unwrap();
    let a = args(&[
        "eval", "offline", &data, "--method", "good,esf", "--folds", "3",
    ]);
    for shard in ["0/2", "1/2"] {
        let text = run(
            &a,
            &["--feature-cache", cache, "--cache-only", "--shard", shard],
        );
        // 40 views, 20 per shard, two representations each.
        assert!(text.contains("40 feature vectors computed"), "{text}");
    }
    let entries = std::fs::read_dir(cache).unwrap().count();
    assert_eq!(entries, 80, "one entry per view and representation");
    let text = run(&a, &["--feature-cache", cache, "--cache-only"]);
    assert!(
        text.contains("0 feature vectors computed"),
        "all were cached: {text}"
    );
    let (plain, cached) = (dir.path().join("plain"), dir.path().join("cached"));
    run(&a, &["--out", plain.to_str().unwrap()]);
    run(
        &a,
        &["--feature-cache", cache, "--out", cached.to_str().unwrap()],
    );
    assert_eq!(normalised(&plain), normalised(&cached));
    let (ok, text) = lense(&[
        "eval",
        "offline",
        &data,
        "--method",
        "good",
        "--cache-only",
        "--shard",
        "0/2",
    ]);
    assert!(!ok && text.contains("--feature-cache"), "{text}");
}
