//! `lense eval open-ended` and `lense eval offline` end to end on a small dataset of PCD
//! views written here (three shapes × 10 views), checking the tables and the output folder.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;
use common::lense;

use lense::io::{PointCloud, pcd};
use lense_core::Point;
use std::path::Path;

/// A `<cat>/<cat>_<i>.pcd` dataset: boxes, half cylinders and tilted planes of varying size.
fn dataset(root: &Path) {
    for (c, cat) in ["box", "cylinder", "plane"].iter().enumerate() {
        std::fs::create_dir_all(root.join(cat)).unwrap();
        for v in 0..10 {
            let s = 0.05 + v as f32 * 0.003;
            let mut points = Vec::new();
            for i in 0..30 {
                for j in 0..20 {
                    let (u, w) = (i as f32 / 30.0, j as f32 / 20.0);
                    let p = match c {
                        0 if i % 2 == 0 => Point::xyz(u * s, w * s * 0.6, 0.8),
                        0 => Point::xyz(u * s, s * 0.6, 0.8 + w * s * 0.4),
                        1 => {
                            let a = u * std::f32::consts::PI;
                            Point::xyz(s * 0.5 * a.cos(), w * s * 1.5, 0.8 - s * 0.5 * a.sin())
                        }
                        _ => Point::xyz(u * s * 2.0, w * s * 0.3, 0.8 + u * s * 0.5),
                    };
                    points.push(p);
                }
            }
            let path = root.join(cat).join(format!("{cat}_{v}.pcd"));
            pcd::write(
                &path,
                &PointCloud::from_points(points),
                pcd::Encoding::Binary,
            )
            .unwrap();
        }
    }
}

#[test]
fn open_ended_writes_metrics_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    dataset(&data);
    let out = dir.path().join("out");
    let (ok, text) = lense(&[
        "eval",
        "open-ended",
        data.to_str().unwrap(),
        "--method",
        "good,esf",
        "--runs",
        "2",
        "--seed",
        "4",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{text}");
    for head in [
        "QCI",
        "ALC",
        "AIC",
        "GCA",
        "APA",
        "good:motyka:3",
        "esf:motyka:3",
    ] {
        assert!(text.contains(head), "table lacks {head}: {text}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let good = &json["methods"]["good:motyka:3"];
    for key in ["qci", "alc", "aic", "gca", "apa"] {
        assert!(good[key].is_number(), "{key}");
        assert!(good["runs"][1][key].is_number(), "runs[1].{key}");
    }
    assert_eq!(good["runs"].as_array().unwrap().len(), 2);
    // Self-describing: version, command, dataset identity, seed, names, methods as given.
    assert_eq!(json["lense_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(json["command"][1], "eval");
    assert_eq!(json["seed"], 4);
    assert_eq!(json["dataset"]["views"], 30);
    assert_eq!(json["dataset"]["sha256"].as_str().unwrap().len(), 64);
    assert_eq!(
        json["categories"],
        serde_json::json!(["box", "cylinder", "plane"])
    );
    let order: Vec<&String> = json["methods"].as_object().unwrap().keys().collect();
    assert_eq!(order, ["good:motyka:3", "esf:motyka:3"], "the order given");
    assert!(good["alc"].as_f64().unwrap() >= 2.0);
    for file in [
        "runs.csv",
        "iterations.csv",
        "protocol_good_motyka_3.png",
        "global_accuracy.png",
        "instances_per_category.png",
    ] {
        // Without the `plots` feature no plot is written (and the command says so).
        let expected = !file.ends_with(".png") || cfg!(feature = "plots");
        assert_eq!(out.join(file).is_file(), expected, "{file}");
    }
    if !cfg!(feature = "plots") {
        assert!(text.contains("--features plots"), "{text}");
    }
    // Same seed, same results.
    let again = dir.path().join("again");
    let (ok, _) = lense(&[
        "eval",
        "open-ended",
        data.to_str().unwrap(),
        "--method",
        "good,esf",
        "--runs",
        "2",
        "--seed",
        "4",
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(ok);
    assert_eq!(
        std::fs::read(out.join("runs.csv")).unwrap(),
        std::fs::read(again.join("runs.csv")).unwrap()
    );
}

/// Compares the library classifiers too: needs the `baselines` feature.
#[cfg(feature = "baselines")]
#[test]
fn offline_writes_accuracies_sweep_and_robustness() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    dataset(&data);
    let out = dir.path().join("out");
    let (ok, text) = lense(&[
        "eval",
        "offline",
        data.to_str().unwrap(),
        "--method",
        "good",
        "--method",
        "ensemble:good+esf",
        "--folds",
        "5",
        "--distance-sweep",
        "--category-subsets",
        "2,3",
        "--classifiers",
        "knn,gnb,qda,mlp,qda@0.1",
        "--noise",
        "1mm,0.005",
        "--downsample",
        "2mm",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{text}");
    for head in [
        "ACA",
        "Distance functions",
        "Scalability",
        "Classifiers",
        "Gaussian noise",
        "Downsampling",
    ] {
        assert!(text.contains(head), "output lacks {head}: {text}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let m = &json["methods"]["ensemble:good:motyka:3+esf:motyka:3"];
    for key in ["aca", "instance_accuracy", "seconds"] {
        assert!(m[key].is_number(), "{key}");
    }
    assert!(
        m["aca"].as_f64().unwrap() > 0.8,
        "three distinct shapes: {}",
        m["aca"]
    );
    assert_eq!(json["distance_sweep"].as_array().unwrap().len(), 20);
    let cells = json["classifiers"].as_array().unwrap();
    let names: Vec<&str> = cells
        .iter()
        .map(|c| c["classifier"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "knn", "gnb", "qda", "mlp", "qda@0.1", "knn", "gnb", "qda", "mlp", "qda@0.1"
        ],
        "every classifier on good, then on esf"
    );
    for c in cells {
        let aca = c["aca"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&aca), "{c}");
    }
    assert_eq!(
        json["noise"][0]["points"].as_array().unwrap().len(),
        3,
        "clean + 2 levels"
    );
    for file in [
        "methods.csv",
        "distance_sweep.png",
        "scalability.png",
        "classifiers.csv",
        "noise.png",
        "downsampling.png",
    ] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    let (ok, text) = lense(&[
        "eval",
        "offline",
        data.to_str().unwrap(),
        "--method",
        "good:nope",
    ]);
    assert!(!ok && text.contains("unknown distance"), "{text}");
    let (ok, text) = lense(&[
        "eval",
        "offline",
        data.to_str().unwrap(),
        "--method",
        "deep",
    ]);
    assert!(!ok && text.contains("--model"), "{text}");
}

/// The offline results name the categories: confusion CSVs headed by names, per-class
/// precision, recall and F1 as scikit-learn's classification report.
#[test]
fn offline_results_name_categories_and_report_per_class_scores() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    dataset(&data);
    let out = dir.path().join("out");
    let (ok, text) = lense(&[
        "eval",
        "offline",
        data.to_str().unwrap(),
        "--method",
        "good,esf",
        "--folds",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{text}");
    let csv = std::fs::read_to_string(out.join("confusion_good_motyka_3.csv")).unwrap();
    assert!(
        csv.starts_with("true\\predicted,box,cylinder,plane,unknown\nbox,"),
        "{csv}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let report = &json["methods"]["good:motyka:3"]["report"];
    for c in ["box", "cylinder", "plane", "macro avg", "weighted avg"] {
        for key in ["precision", "recall", "f1-score", "support"] {
            assert!(report[c][key].is_number(), "{c}.{key}");
        }
    }
    assert_eq!(report["box"]["support"], 10);
    let aca = json["methods"]["good:motyka:3"]["aca"].as_f64().unwrap();
    let macro_recall = report["macro avg"]["recall"].as_f64().unwrap();
    assert!(
        (aca - macro_recall).abs() < 1e-12,
        "ACA is the macro recall"
    );
    let per_class = std::fs::read_to_string(out.join("report_esf_motyka_3.csv")).unwrap();
    assert!(per_class.starts_with("category,precision,recall,f1-score,support\nbox,"));
    let order: Vec<&String> = json["methods"].as_object().unwrap().keys().collect();
    assert_eq!(order, ["good:motyka:3", "esf:motyka:3"]);
}

/// Parameter grids: one `--method` is one method per value (the GOOD-bins and radius
/// studies), each representation computed once, default values not written.
#[test]
fn a_parameter_grid_is_one_method_per_value() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    dataset(&data);
    let (ok, text) = lense(&[
        "eval",
        "offline",
        data.to_str().unwrap(),
        "--method",
        "good(bins=5|9),vfh(radius=0.02|0.006),ensemble:esf+good(bins=5|9)",
        "--folds",
        "2",
    ]);
    assert!(ok, "{text}");
    for method in [
        "good(bins=5):motyka:3",
        "good:motyka:3",
        "vfh(radius=0.02):motyka:3",
        "vfh:motyka:3",
        "ensemble:esf:motyka:3+good(bins=5):motyka:3",
        "ensemble:esf:motyka:3+good:motyka:3",
    ] {
        assert!(
            text.lines().any(|l| l.contains(method)),
            "{method} missing: {text}"
        );
    }
    assert!(
        text.contains("representations: good(bins=5), good, vfh(radius=0.02), vfh, esf"),
        "each representation once: {text}"
    );
    let (ok, text) = lense(&[
        "eval",
        "offline",
        data.to_str().unwrap(),
        "--method",
        "good(bins=5|x)",
    ]);
    assert!(
        !ok && text.contains("bins") && text.contains("whole number"),
        "{text}"
    );
}

/// `--quantize off,u8` runs every method once per setting, members that set their own
/// keep it, and the results name the setting; a bad value is refused.
#[test]
fn quantize_runs_each_method_once_per_setting() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    dataset(&data);
    let out = dir.path().join("out");
    let (ok, text) = lense(&[
        "eval",
        "offline",
        data.to_str().unwrap(),
        "--method",
        "esf,ensemble:good+esf:motyka:3:off:u16",
        "--quantize",
        "off,u8",
        "--folds",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{text}");
    for method in [
        "esf:motyka:3 ",
        "esf:motyka:3:off:u8",
        "ensemble:good:motyka:3+esf:motyka:3:off:u16 ",
        "ensemble:good:motyka:3:off:u8+esf:motyka:3:off:u16",
    ] {
        assert!(
            text.lines().any(|l| l.contains(method)),
            "{method} missing: {text}"
        );
    }
    let results = std::fs::read_to_string(out.join("results.json")).unwrap();
    assert!(results.contains("esf:motyka:3:off:u8"), "{results}");
    let (ok, text) = lense(&[
        "eval",
        "offline",
        data.to_str().unwrap(),
        "--method",
        "esf",
        "--quantize",
        "u4",
    ]);
    assert!(
        !ok && text.contains("the quantisation is `off`, `u16` or `u8`, got `u4`"),
        "{text}"
    );
}

/// Plots are drawn with the font embedded in the binary: with every system font hidden
/// (no fontconfig, no font folders, `LENSE_FONT` pointing nowhere) `eval` still exits 0 and
/// writes its PNG and SVG plots, the τ line labelled on the protocol plot only.
#[cfg(feature = "plots")]
#[test]
fn plots_need_no_system_font() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    dataset(&data);
    let out = dir.path().join("out");
    let empty = dir.path().join("no-fonts");
    std::fs::create_dir_all(&empty).unwrap();
    let result = std::process::Command::new(env!("CARGO_BIN_EXE_lense"))
        .args([
            "eval",
            "open-ended",
            data.to_str().unwrap(),
            "--method",
            "good",
        ])
        .args([
            "--runs",
            "1",
            "--plot-format",
            "both",
            "--out",
            out.to_str().unwrap(),
        ])
        .env("FONTCONFIG_FILE", "/dev/null")
        .env("FONTCONFIG_PATH", &empty)
        .env("XDG_DATA_DIRS", &empty)
        .env("XDG_DATA_HOME", &empty)
        .env("HOME", &empty)
        .env("LENSE_FONT", empty.join("none.ttf"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&result.stderr);
    assert!(result.status.success(), "{text}");
    for stem in [
        "protocol_good_motyka_3",
        "global_accuracy",
        "instances_per_category",
    ] {
        for ext in ["png", "svg"] {
            let file = out.join(format!("{stem}.{ext}"));
            assert!(file.is_file(), "{} missing", file.display());
        }
    }
    let protocol = std::fs::read_to_string(out.join("protocol_good_motyka_3.svg")).unwrap();
    let global = std::fs::read_to_string(out.join("global_accuracy.svg")).unwrap();
    assert!(protocol.contains("τ = 0.67"), "the τ line is labelled");
    assert!(!global.contains("τ"), "no τ line where it means nothing");
}
