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
        // Near-identical synthetic views: the calibrated thresholds would be very tight.
        "--unknown",
        "off",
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

/// A new memory calibrates its thresholds (`auto`) and says *unknown* to a shape far from
/// everything taught; `--unknown` overrides the saved setting for one call, `--fusion` and
/// `--unknown` on `teach` are saved.
#[test]
fn unknown_by_default_overridable_per_call_and_saved() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let memory = d.join("agent.lense").to_string_lossy().into_owned();
    for (label, radius, height) in [("can", 0.03, 0.12), ("plate", 0.12, 0.015)] {
        let views: Vec<String> = (0..3)
            .map(|i| {
                let r = radius * (1.0 + 0.05 * i as f32);
                half_cylinder(d, &format!("{label}{i}.pcd"), r, height)
            })
            .collect();
        let mut args = vec!["teach", "--memory", &memory, "--label", label];
        args.extend(
            ["--representations", "good+esf"]
                .iter()
                .filter(|_| label == "can"),
        );
        args.extend(views.iter().map(String::as_str));
        let (ok, text) = lense(&args);
        assert!(ok, "{text}");
    }
    let (ok, text) = lense(&["memory", "show", &memory]);
    assert!(ok, "{text}");
    assert!(text.contains("fusion: vote"), "{text}");
    assert!(
        text.contains("unknown threshold auto (calibrated: 0."),
        "{text}"
    );

    let can = half_cylinder(d, "query_can.pcd", 0.031, 0.118);
    let rod = half_cylinder(d, "rod.pcd", 0.004, 0.4);
    let (ok, text) = lense(&["recognize", "--memory", &memory, &can, &rod]);
    assert!(ok, "{text}");
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].contains("query_can.pcd: can ("), "{text}");
    assert!(lines[1].contains("rod.pcd: unknown (nearest: "), "{text}");
    assert!(lines[1].contains("novelty "), "{text}");
    // Off for this call: the rod gets the nearest category; a threshold of 0 makes
    // everything unknown (Motyka's distances are at least 0.5).
    let (ok, text) = lense(&["recognize", "--memory", &memory, "--unknown", "off", &rod]);
    assert!(ok && !text.contains("unknown"), "{text}");
    let (ok, text) = lense(&["recognize", "--memory", &memory, "--unknown", "0", &can]);
    assert!(
        ok && text.contains("query_can.pcd: unknown (nearest: can)"),
        "{text}"
    );
    // Nothing of that was saved; `teach` saves both settings.
    let (_, text) = lense(&["memory", "show", &memory]);
    assert!(text.contains("unknown threshold auto"), "{text}");
    let more = half_cylinder(d, "can3.pcd", 0.033, 0.12);
    let args = [
        "teach",
        "--memory",
        &memory,
        "--label",
        "can",
        "--unknown",
        "0.7",
        "--fusion",
        "distance",
        &more,
    ];
    let (ok, text) = lense(&args);
    assert!(ok, "{text}");
    let (_, text) = lense(&["memory", "show", &memory]);
    assert!(text.contains("fusion: distance"), "{text}");
    assert!(text.contains("unknown threshold 0.7 "), "{text}");
    let (ok, text) = lense(&[
        "recognize",
        "--memory",
        &memory,
        "--fusion",
        "majority",
        &can,
    ]);
    assert!(
        !ok && text.contains("possible values: vote, accuracy, distance"),
        "{text}"
    );
    let (ok, text) = lense(&[
        "recognize",
        "--memory",
        &memory,
        "--unknown",
        "sometimes",
        &can,
    ]);
    assert!(
        !ok && text.contains("`off`, `auto`, `midpoint` or a distance"),
        "{text}"
    );
    // The midpoint rule (the first `auto`) for one call; not saved.
    let (ok, text) = lense(&[
        "recognize",
        "--memory",
        &memory,
        "--unknown",
        "midpoint",
        &can,
        &rod,
    ]);
    assert!(ok && text.contains("rod.pcd: unknown (nearest: "), "{text}");
    let (_, text) = lense(&["memory", "show", &memory]);
    assert!(text.contains("unknown threshold 0.7 "), "{text}");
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
    let (ok, text) = lense(&["teach", "--help"]);
    assert!(
        ok && text.contains("good(bins=9): GOOD") && text.contains("deep(model=…,resolution=100"),
        "the registry's catalogue: {text}"
    );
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

/// Members with parameters, and options an existing memory would ignore, refused.
#[test]
fn members_with_parameters_and_ignored_options_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let m = d.join("p.lense").to_string_lossy().into_owned();
    let can = half_cylinder(d, "can.pcd", 0.03, 0.12);
    let plate = half_cylinder(d, "plate.pcd", 0.12, 0.015);
    let members = "good(bins=5)+vfh(radius=0.02):manhattan:1";
    let (ok, text) = lense(&[
        "teach",
        "--memory",
        &m,
        "--label",
        "can",
        "--representations",
        members,
        &can,
    ]);
    assert!(ok, "{text}");
    let (ok, text) = lense(&["memory", "show", &m]);
    assert!(ok, "{text}");
    assert!(
        text.contains("member good(bins=5) = good(bins=5): dim 75, k 3, distance motyka")
            && text.contains(
                "member vfh(radius=0.02) = vfh(radius=0.02): dim 308, k 1, distance manhattan"
            ),
        "{text}"
    );
    for (flag, value) in [
        ("--representations", "good"),
        ("--k", "5"),
        ("--distance", "chi2"),
    ] {
        let (ok, text) = lense(&[
            "teach", "--memory", &m, "--label", "plate", flag, value, &plate,
        ]);
        assert!(
            !ok && text.contains(flag) && text.contains("p.lense"),
            "{text}"
        );
    }
    let (ok, text) = lense(&[
        "recognize",
        "--memory",
        &m,
        "--model",
        "models/x.toml",
        &can,
    ]);
    assert!(
        !ok && text.contains("no member of the memory uses a model"),
        "{text}"
    );
    let (ok, text) = lense(&["teach", "--memory", &m, "--label", "plate", &plate]);
    assert!(ok, "{text}");
    let (ok, text) = lense(&["recognize", "--memory", &m, &can]);
    assert!(
        ok && text.contains(": can ") && text.contains("good(bins=5)=can"),
        "{text}"
    );
    let other = d.join("q.lense").to_string_lossy().into_owned();
    for (bad, says) in [
        ("sift", "good, esf, vfh, grsd, deep"),
        ("good(bins=0)", "1..=64"),
        ("good(radius=1)", "its parameters: bins"),
        ("good(bins=5|9)", "grid"),
    ] {
        let (ok, text) = lense(&[
            "teach",
            "--memory",
            &other,
            "--label",
            "x",
            "--representations",
            bad,
            &can,
        ]);
        assert!(!ok && text.contains(says), "{bad}: {text}");
    }
    assert!(!d.join("q.lense").exists());
}

/// A memory whose members store u8 codes: `--quantize` for the members that do not say,
/// a member's own fifth part, shown with sizes by `memory show`, recognised from, and refused
/// for an existing memory.
#[test]
fn quantised_members_are_taught_shown_and_recognised() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let m = d.join("q.lense").to_string_lossy().into_owned();
    let can = half_cylinder(d, "can.pcd", 0.03, 0.12);
    let plate = half_cylinder(d, "plate.pcd", 0.12, 0.015);
    let (ok, text) = lense(&[
        "teach",
        "--memory",
        &m,
        "--label",
        "can",
        "--representations",
        "esf+good:motyka:3:auto:u16",
        "--quantize",
        "u8",
        &can,
    ]);
    assert!(ok, "{text}");
    let (ok, text) = lense(&["teach", "--memory", &m, "--label", "plate", &plate]);
    assert!(ok, "{text}");
    let (ok, text) = lense(&["memory", "show", &m]);
    assert!(ok, "{text}");
    // ESF: 640 bins, 1 byte each + 8 bytes of scale, 2 instances; GOOD (bins 9): 243 bins,
    // 2 bytes each + 8.
    assert!(
        text.contains("2 instances, stored u8 (1296 bytes)")
            && text.contains("2 instances, stored u16 (988 bytes)"),
        "{text}"
    );
    let (ok, text) = lense(&["memory", "show", "--json", &m]);
    assert!(
        ok && text.contains("\"quantization\":\"u8\"") && text.contains("\"instance_bytes\":1296"),
        "{text}"
    );
    let (ok, text) = lense(&[
        "recognize",
        "--memory",
        &m,
        "--unknown",
        "off",
        &can,
        &plate,
    ]);
    assert!(
        ok && text.contains("can.pcd: can") && text.contains("plate.pcd: plate"),
        "{text}"
    );
    let (ok, text) = lense(&[
        "teach",
        "--memory",
        &m,
        "--label",
        "can",
        "--quantize",
        "u16",
        &can,
    ]);
    assert!(
        !ok && text.contains("--quantize") && text.contains("q.lense"),
        "{text}"
    );
    let (ok, text) = lense(&[
        "teach",
        "--memory",
        &d.join("r.lense").to_string_lossy(),
        "--label",
        "can",
        "--quantize",
        "u4",
        &can,
    ]);
    assert!(!ok && text.contains("got `u4`"), "{text}");
}

/// The paper's mixed ensemble in everyday use, on restaurant views (SIMULATED data) with the
/// real EfficientNet-Lite0: teach, recognise, correct and show a memory of esf + good + deep,
/// and a memory made with this model refuses another.
#[test]
#[ignore = "needs ../shared and the real model (scripts/setup-model.sh)"]
fn mixed_ensemble_esf_good_deep_end_to_end_on_restaurant_views() {
    use lense::dataset::{Dataset, Layout};
    let shared = lense_tests::shared_dir();
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let model = std::env::var("LENSE_MODEL").unwrap_or_else(|_| {
        repo.join("models/efficientnet_lite0.toml")
            .to_string_lossy()
            .into_owned()
    });
    assert!(
        Path::new(&model).is_file(),
        "{model} missing: run scripts/setup-model.sh"
    );
    let dataset = Dataset::open(&shared.join("datasets/restaurant"), Layout::Auto).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let categories = ["cup", "bowl", "fork"];
    // Views 0..3 of each category taught, views 30 and 31 asked.
    let mut files: std::collections::HashMap<(&str, usize), String> = Default::default();
    for category in categories {
        let views: Vec<_> = dataset
            .views()
            .iter()
            .filter(|v| v.category == category)
            .collect();
        for i in [0, 1, 2, 30, 31] {
            let path = d.join(format!("{category}_{i}.pcd"));
            std::fs::write(&path, dataset.read_bytes(views[i]).unwrap()).unwrap();
            files.insert((category, i), path.to_string_lossy().into_owned());
        }
    }
    let m = d.join("mixed.lense").to_string_lossy().into_owned();
    for (n, category) in categories.iter().enumerate() {
        let mut args = vec![
            "teach", "--memory", &m, "--label", category, "--model", &model,
        ];
        if n == 0 {
            args.extend(["--representations", "esf+good+deep"]);
        }
        let views: Vec<&str> = (0..3).map(|i| files[&(*category, i)].as_str()).collect();
        args.extend(views);
        let (ok, text) = lense(&args);
        assert!(ok, "{text}");
    }
    // Recognised with the model the memory file names (no --model), and with it given.
    let queries: Vec<&str> = categories
        .iter()
        .map(|c| files[&(*c, 30)].as_str())
        .collect();
    let mut first = String::new();
    for with_model in [false, true] {
        let mut args = vec!["recognize", "--memory", &m];
        if with_model {
            args.extend(["--model", &model]);
        }
        args.extend(&queries);
        let (ok, text) = lense(&args);
        assert!(ok, "{text}");
        let right = categories
            .iter()
            .zip(text.lines())
            .filter(|(c, line)| line.contains(&format!("_30.pcd: {c} ")))
            .count();
        assert!(right >= 2, "{text}");
        for member in ["esf=", "good=", "deep="] {
            assert!(text.contains(member), "{text}");
        }
        if with_model {
            assert_eq!(text, first, "the same answers either way");
        }
        first = text;
    }
    let (ok, text) = lense(&[
        "correct",
        "--memory",
        &m,
        "--label",
        "fork",
        "--model",
        &model,
        &files[&("fork", 31)],
    ]);
    assert!(ok, "{text}");
    let (ok, text) = lense(&["memory", "show", &m]);
    assert!(ok, "{text}");
    assert!(text.contains("3 categories, 3 members"), "{text}");
    assert!(
        text.contains("deep(model=") && text.contains("sha256="),
        "{text}"
    );
    let row = |name: &str| {
        text.lines()
            .find(|l| l.starts_with(name))
            .map(|l| l.split_whitespace().skip(1).collect::<Vec<_>>())
    };
    assert_eq!(row("fork"), Some(vec!["4", "4", "4"]), "{text}");
    // Another model (the same network with another normalisation) is refused, naming both.
    let other = d.join("other.toml");
    let config = std::fs::read_to_string(&model).unwrap();
    let onnx = Path::new(&model).with_extension("onnx");
    let moved = config
        .lines()
        .map(|l| {
            if l.starts_with("path") {
                format!("path = {:?}", onnx.to_string_lossy())
            } else if l.starts_with("mean") {
                "mean = [0.0, 0.0, 0.0]".into()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&other, moved).unwrap();
    let o = other.to_string_lossy().into_owned();
    for args in [
        vec!["recognize", "--memory", &m, "--model", &o, queries[0]],
        vec![
            "teach", "--memory", &m, "--label", "cup", "--model", &o, queries[0],
        ],
    ] {
        let (ok, text) = lense(&args);
        assert!(!ok, "{text}");
        assert!(
            text.contains("mixed.lense") && text.contains("other.toml has mean=0/0/0"),
            "{text}"
        );
    }
}

/// A label the agent would echo raw, or could confuse with its own answer, is refused before
/// anything is read or written; the view a member cannot describe is named in the error.
#[test]
fn bad_labels_are_refused_and_the_failing_view_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let memory = d.join("agent.lense");
    let m = memory.to_string_lossy().into_owned();
    let can = half_cylinder(d, "can.pcd", 0.03, 0.12);
    for label in ["unknown", "mug\nbowl", "red\u{1b}[31m", ""] {
        let (ok, text) = lense(&["teach", "--memory", &m, "--label", label, &can]);
        assert!(!ok, "label {label:?} was accepted: {text}");
        assert!(!memory.exists(), "a refused label wrote the memory file");
    }
    // Three points in a line: GOOD and ESF cannot describe it.
    let line = d.join("line.pcd");
    let points = (0..3)
        .map(|i| Point::xyz(i as f32 * 0.01, 0.0, 0.8))
        .collect();
    pcd::write(
        &line,
        &PointCloud::from_points(points),
        pcd::Encoding::Ascii,
    )
    .unwrap();
    let l = line.to_string_lossy().into_owned();
    let (ok, text) = lense(&[
        "teach",
        "--memory",
        &m,
        "--label",
        "can",
        "--representations",
        "good+esf",
        &can,
        &l,
    ]);
    assert!(!ok, "{text}");
    assert!(
        text.contains("line.pcd") && text.contains("3 points"),
        "{text}"
    );
    assert!(!memory.exists(), "a failed teach wrote the memory file");
}
