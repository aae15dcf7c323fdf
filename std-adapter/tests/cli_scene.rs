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
        Block {
            x: (-0.15, -0.03),
            z: (0.75, 0.87),
            bottom: 0.0,
            top: 0.10,
            label: 2,
        },
        Block {
            x: (0.03, 0.13),
            z: (0.70, 0.80),
            bottom: 0.0,
            top: 0.15,
            label: 3,
        },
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
        assert!(
            first != 0 && mine.iter().all(|&t| t == first),
            "object {index}"
        );
        let size = truth.iter().filter(|&&t| t == first).count();
        assert!(
            mine.len() as f64 > 0.9 * size as f64,
            "object {index}: {} of {size}",
            mine.len()
        );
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
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("results.json")).unwrap())
            .unwrap();
    let scene = &json["report"]["scenes"][0];
    assert_eq!(scene["scene"], "scene7");
    assert_eq!(scene["n_gt"], 2);
    assert_eq!(scene["n_pred"], 2);
    assert_eq!(scene["tp"], 2);
    assert!(
        out.contains("| ALL | 1 | 2 | 2 | 1.000 | 1.000 | 1.000 |"),
        "{out}"
    );
}

#[test]
fn scene_answers_unknown_then_what_it_was_taught() {
    let dir = tempfile::tempdir().unwrap();
    let (frame, _) = two_box_frame(dir.path());
    let frame = frame.to_str().unwrap();
    let memory = dir.path().join("robot.lense");
    let memory = memory.to_str().unwrap();
    let out_dir = dir.path().join("out");
    // A robot that knows nothing: every object unknown; scene.json and the preview written.
    let (ok, out) = lense(&[
        "scene",
        frame,
        "--memory",
        memory,
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(ok, "{out}");
    assert_eq!(
        out.lines().filter(|l| l.contains(": unknown (")).count(),
        2,
        "{out}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("scene.json")).unwrap())
            .unwrap();
    assert_eq!(json["objects"].as_array().unwrap().len(), 2);
    assert!(json["objects"][0]["recognition"]["label"].is_null());
    assert!(image::open(out_dir.join("preview.png")).is_ok());
    // A bad index changes nothing.
    let (ok, out) = lense(&["scene", frame, "--memory", memory, "--teach", "3=cup"]);
    assert!(!ok && out.contains("objects 1..=2"), "{out}");
    assert!(!Path::new(memory).exists());
    // Teach both from the frame, in one update; then both are recognised.
    let (ok, out) = lense(&[
        "scene", frame, "--memory", memory, "--teach", "1=tall", "--teach", "2=short",
    ]);
    assert!(ok, "{out}");
    let (ok, out) = lense(&["scene", frame, "--memory", memory]);
    assert!(ok, "{out}");
    assert!(out.contains("1: tall (votes"), "{out}");
    assert!(out.contains("2: short (votes"), "{out}");
}

#[test]
fn scene_on_frames_without_a_table_answers_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let memory = dir.path().join("robot.lense");
    // All NaN, and a box alone in space (no plane below it).
    let (empty, _) = render(&[], 64, 48, 52.5);
    let empty = lense::scene::Frame {
        points: vec![[f32::NAN; 3]; empty.len()],
        source: vec![u32::MAX; empty.len()],
        ..empty
    };
    let path = dir.path().join("nan.pcd");
    std::fs::write(&path, empty.to_pcd_bytes(None).unwrap()).unwrap();
    let (ok, out) = lense(&[
        "scene",
        path.to_str().unwrap(),
        "--memory",
        memory.to_str().unwrap(),
    ]);
    assert!(
        ok && out.contains("no support plane found, no objects"),
        "{out}"
    );
    assert!(!out.contains("unknown ("), "{out}");
    let (ok, out) = lense(&[
        "scene",
        path.to_str().unwrap(),
        "--memory",
        memory.to_str().unwrap(),
        "--teach",
        "1=cup",
    ]);
    assert!(!ok && out.contains("the frame has objects 1..=0"), "{out}");
    assert!(!memory.exists());
    let (ok, out) = lense(&[
        "scene",
        path.to_str().unwrap(),
        "--memory",
        memory.to_str().unwrap(),
        "--voxel=-1",
    ]);
    assert!(!ok && out.contains("--voxel: voxel leaf -1 m"), "{out}");
}

#[test]
fn eval_scenes_teaches_segments_and_recognises_synthetic_scenes() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let data = data.to_str().unwrap();
    let (ok, out) = lense(&[
        "synth",
        "--scenes",
        "3",
        "--categories",
        "3",
        "--teach-views",
        "2",
        "--min-objects",
        "2",
        "--max-objects",
        "3",
        "--out",
        data,
    ]);
    assert!(ok, "{out}");
    let results = dir.path().join("results");
    let (ok, out) = lense(&[
        "eval",
        "scenes",
        data,
        "--representations",
        "good+esf",
        "--out",
        results.to_str().unwrap(),
    ]);
    assert!(ok, "{out}");
    assert!(
        out.contains("taught 3 categories from 6 isolated views; 3 scenes"),
        "{out}"
    );
    for layout in ["separate", "touching", "stacked", "ALL"] {
        assert!(
            out.lines().any(|l| l.starts_with(layout)),
            "{layout}: {out}"
        );
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(results.join("results.json")).unwrap())
            .unwrap();
    let objects = json["report"]["objects"].as_array().unwrap();
    let truth: usize = (0..3)
        .map(|k| {
            let path = Path::new(data).join(format!("scenes/scene_{k:03}.pcd"));
            let t = lense::synth::scene::read_truth(&path).unwrap();
            t.objects.iter().filter(|o| o.points > 0).count()
        })
        .sum();
    assert_eq!(objects.len(), truth);
    let all = &json["report"]["groups"].as_array().unwrap().last().unwrap()[1];
    let n = |k: &str| all[k].as_u64().unwrap();
    assert_eq!(n("objects") as usize, truth);
    assert_eq!(
        n("correct") + n("wrong") + n("unknown") + n("over") + n("under") + n("missed"),
        n("objects")
    );
    // The segmenter finds most objects of these scenes and the ensemble names some.
    assert!(n("segmented") * 2 >= n("objects"), "{all}");
    assert!(n("correct") >= 1, "{all}");
}

/// The shared data folder (`$LENSE_SHARED`, else `../shared` beside the repository).
fn shared() -> PathBuf {
    let dir = std::env::var_os("LENSE_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared"));
    assert!(
        dir.join("README.md").is_file(),
        "shared data not found at {} (set LENSE_SHARED)",
        dir.display()
    );
    dir
}

#[test]
#[ignore = "needs ../shared (the mOSD learn scenes)"]
fn mosd_learn_beats_the_pcl_peer_in_every_group() {
    let data = shared().join("datasets/scenes/mosd_learn");
    let dir = tempfile::tempdir().unwrap();
    let (ok, out) = lense(&[
        "eval",
        "segmentation",
        data.to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(ok, "{out}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("results.json")).unwrap())
            .unwrap();
    assert_eq!(json["report"]["scenes"].as_array().unwrap().len(), 45);
    // The peer's best F1 per group (../shared/peer/pcl_tabletop/README.md); ALL must be above
    // Euclidean clustering's 0.838.
    let goals = [
        ("boxes", 1.0),
        ("stacked", 0.9),
        ("occluded", 0.703),
        ("cylindric", 0.857),
        ("ALL", 0.839),
    ];
    let groups = json["report"]["groups"].as_array().unwrap();
    for (name, goal) in goals {
        let g = groups.iter().find(|g| g[0] == name).unwrap();
        let f1 = g[1]["f1"].as_f64().unwrap();
        assert!(f1 >= goal - 1e-9, "{name}: F1 {f1} < {goal}\n{out}");
    }
}

#[test]
#[ignore = "needs ../shared (PCL's grabber frames)"]
fn depth_and_rgb_tiffs_segment_like_their_pcd() {
    let g = shared().join("datasets/scenes/pcl/grabber_sequences");
    let f = "frame_20121214T142255.814212";
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.txt"), dir.path().join("b.txt"));
    let pcd = g.join(format!("pcd/{f}.pcd"));
    let (ok, out) = lense(&[
        "segment",
        pcd.to_str().unwrap(),
        "--labels",
        a.to_str().unwrap(),
    ]);
    assert!(ok, "{out}");
    let depth = g.join(format!("tiff/{f}_depth.tiff"));
    let rgb = g.join(format!("tiff/{f}_rgb.tiff"));
    let intrinsics = dir.path().join("kinect.toml");
    std::fs::write(
        &intrinsics,
        "fx = 525\nfy = 525\ncx = 320\ncy = 240\ndepth_scale = 0.001\n",
    )
    .unwrap();
    let (ok, out2) = lense(&[
        "segment",
        depth.to_str().unwrap(),
        "--rgb",
        rgb.to_str().unwrap(),
        "--intrinsics",
        intrinsics.to_str().unwrap(),
        "--labels",
        b.to_str().unwrap(),
    ]);
    assert!(ok, "{out2}");
    let (la, lb) = (
        std::fs::read_to_string(a).unwrap(),
        std::fs::read_to_string(b).unwrap(),
    );
    assert_eq!(la.lines().count(), 640 * 480);
    let same = la.lines().zip(lb.lines()).filter(|(x, y)| x == y).count();
    assert!(same as f64 > 0.99 * 640.0 * 480.0, "{same} labels agree");
    assert!(
        out.lines().filter(|l| l.starts_with('{')).count() >= 2,
        "{out}"
    );
    // Without intrinsics a depth image is refused, naming the file and what is missing.
    let (ok, out) = lense(&["segment", depth.to_str().unwrap()]);
    assert!(
        !ok && out.contains("needs intrinsics") && out.contains(f),
        "{out}"
    );
}

#[test]
#[ignore = "needs ../shared (PCL's flipped floor scene and its unorganized model cloud)"]
fn flipped_floor_scene_and_unorganized_cloud() {
    let p = shared().join("datasets/scenes/pcl");
    let floor = p.join("milk_cartoon_all_small_clorox.pcd");
    let (ok, out) = lense(&["segment", floor.to_str().unwrap()]);
    assert!(ok, "{out}");
    // Four household objects on the carpet (and parts of a chair at the back).
    assert!(
        out.lines().filter(|l| l.starts_with('{')).count() >= 4,
        "{out}"
    );
    assert!(out.contains("support plane"), "{out}");
    // The milk carton's model cloud alone: rasterised, no table under it.
    let milk = p.join("milk.pcd");
    let labels = tempfile::NamedTempFile::new().unwrap();
    let (ok, out) = lense(&[
        "segment",
        milk.to_str().unwrap(),
        "--labels",
        labels.path().to_str().unwrap(),
    ]);
    assert!(ok, "{out}");
    assert_eq!(
        std::fs::read_to_string(labels.path())
            .unwrap()
            .lines()
            .count(),
        12_575
    );
}
