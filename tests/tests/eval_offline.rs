//! Offline k-fold evaluation (paper §4.3, `../shared/spec/protocol.md` §5): stratification, ACA and
//! instance accuracy on hand-made feature sets, the distance sweep, category subsets, the
//! classifier comparison and robustness curves.

use lense::eval::{
    FeatureSet, FeatureView, ProgressBar,
    classifiers::{self, Classifier},
    method::Method,
    offline::{self, OfflineConfig},
    report::OfflineReport,
    robustness,
};
use lense_core::learning::distance::Distance;

fn set(categories: &[Vec<f32>]) -> FeatureSet {
    let views = categories
        .iter()
        .map(|xs| {
            xs.iter()
                .map(|&x| FeatureView {
                    features: vec![vec![x, 1.0]],
                })
                .collect()
        })
        .collect();
    let names = (0..categories.len()).map(|c| format!("c{c}")).collect();
    FeatureSet::new(vec!["f".into()], names, views).unwrap()
}

fn close(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-9, "{a} != {b}");
}

/// Class sizes 5 and 3 in 2 folds. Class 0 is dealt to folds 0,1,0,1,0 (3 + 2); class 1
/// continues where class 0 stopped: folds 1,0,1 (1 in fold 0, 2 in fold 1). Fold sizes
/// 4 and 4. The seed only changes which views go where.
#[test]
fn stratified_folds_by_hand() {
    let s = set(&[vec![0.0; 5], vec![1.0; 3]]);
    for seed in [0, 1, 2] {
        let folds = offline::stratified_folds(&s, 2, seed).unwrap();
        let count = |class: std::ops::Range<usize>, f: usize| {
            folds[class].iter().filter(|&&x| x == f).count()
        };
        assert_eq!((count(0..5, 0), count(0..5, 1)), (3, 2));
        assert_eq!((count(5..8, 0), count(5..8, 1)), (1, 2));
    }
    let a = offline::stratified_folds(&s, 2, 0).unwrap();
    assert!((1..20).any(|seed| offline::stratified_folds(&s, 2, seed).unwrap() != a));
    // Ten views, ten folds: every fold gets exactly one view.
    let ten = set(&[vec![0.0; 4], vec![1.0; 6]]);
    let mut f = offline::stratified_folds(&ten, 10, 3).unwrap();
    f.sort_unstable();
    assert_eq!(f, (0..10).collect::<Vec<_>>());
    assert!(offline::stratified_folds(&ten, 1, 0).is_err());
    assert!(offline::stratified_folds(&ten, 11, 0).is_err());
}

/// 3-fold, k = 3, Manhattan. c0: 9 views near 0; c1: 5 views near 10 and one outlier at
/// 0.015. Whatever the folds, every fold trains on ≥ 6 c0 views and ≥ 3 normal c1 views:
/// each c0 test view has at most one c1 (the outlier) among its 3 neighbours → right; each
/// normal c1 view has 3 c1 neighbours → right; the outlier's 3 neighbours are c0 → wrong.
/// ACA = (9/9 + 5/6) / 2 = 0.91667; instance accuracy = 14/15.
#[test]
fn aca_and_instance_accuracy_by_hand() {
    let c0: Vec<f32> = (0..9).map(|i| i as f32 * 0.004).collect();
    let c1 = vec![10.0, 10.01, 10.02, 10.03, 10.04, 0.015];
    let s = set(&[c0, c1]);
    let method: Method = "f:manhattan:3".parse().unwrap();
    for seed in [0, 5] {
        let config = OfflineConfig { folds: 3, seed };
        let bar = ProgressBar::hidden();
        let r = offline::evaluate(&s, None, &method, &config, &bar).unwrap();
        assert_eq!(bar.position(), 3, "one tick per fold");
        close(r.aca, (1.0 + 5.0 / 6.0) / 2.0);
        close(r.instance_accuracy, 14.0 / 15.0);
        assert_eq!(r.confusion.rows(), vec![vec![9, 0], vec![1, 5]]);
        assert!(r.seconds > 0.0);
    }
}

/// Perturbed test views: testing on a copy whose c1 views all sit at 0 makes every c1
/// answer wrong (ACA 0.5) while training is untouched; the robustness curve starts with the
/// clean result at level 0.
#[test]
fn robustness_tests_perturbed_views_only() {
    let clean = set(&[vec![0.0, 0.01, 0.02, 0.03], vec![5.0, 5.01, 5.02, 5.03]]);
    let shifted = set(&[vec![0.0, 0.01, 0.02, 0.03], vec![0.005; 4]]);
    let method: Method = "f:manhattan:1".parse().unwrap();
    let config = OfflineConfig { folds: 2, seed: 1 };
    let curves = robustness::run(
        &clean,
        &[(3.0, shifted)],
        &[method],
        &config,
        &ProgressBar::hidden(),
    )
    .unwrap();
    let p = &curves[0].points;
    assert_eq!((p[0].level, p[1].level), (0.0, 3.0));
    close(p[0].aca, 1.0);
    close(p[1].aca, 0.5);
    let other_shape = set(&[vec![0.0; 4]]);
    let err = robustness::run(
        &clean,
        &[(1.0, other_shape)],
        &["f".parse().unwrap()],
        &config,
        &ProgressBar::hidden(),
    );
    assert!(err.is_err());
}

/// Distance sweep, category subsets, the classifier table and the report's JSON keys.
#[test]
fn sweep_subsets_classifiers_and_report() {
    let cats: Vec<Vec<f32>> = (0..4)
        .map(|c| (0..10).map(|v| c as f32 * 2.0 + v as f32 * 0.05).collect())
        .collect();
    let s = set(&cats);
    let methods = vec!["f:manhattan:3".parse::<Method>().unwrap()];
    let config = OfflineConfig { folds: 5, seed: 2 };
    let bar = ProgressBar::hidden();
    let sweep = offline::distance_sweep(&s, &methods, Distance::PAPER, &config, &bar).unwrap();
    assert_eq!(sweep.len(), 10);
    assert_eq!(sweep[2].distance, "motyka");
    assert_eq!(sweep[2].result.method, "f:motyka:3");
    let euclid = sweep.iter().find(|r| r.distance == "euclidean").unwrap();
    close(euclid.result.aca, 1.0);
    let subsets = offline::scalability(&s, &methods, &[2, 3], &config, &bar).unwrap();
    assert_eq!(subsets[0].names.len(), 2);
    assert!(
        subsets[1].names.starts_with(&subsets[0].names),
        "subsets are nested"
    );
    assert!(offline::scalability(&s, &methods, &[5], &config, &bar).is_err());
    let table = classifiers::compare(
        &s,
        &["f".into()],
        &Classifier::ALL,
        Distance::Manhattan,
        &config,
        &bar,
    )
    .unwrap();
    assert_eq!(table.len(), Classifier::ALL.len());
    for row in &table {
        assert!(
            row.aca > 0.9,
            "{:?} on well separated categories: {}",
            row.classifier,
            row.aca
        );
    }
    let report = OfflineReport {
        config,
        methods: offline::run(&s, &methods, &config, &bar).unwrap(),
        distance_sweep: sweep,
        scalability: subsets,
        classifiers: table,
        ..OfflineReport::default()
    };
    let json = report.json();
    let m = &json["methods"]["f:manhattan:3"];
    for key in ["aca", "instance_accuracy", "seconds"] {
        assert!(m[key].is_number(), "{key} missing");
    }
    let dir = tempfile::tempdir().unwrap();
    report.write(dir.path()).unwrap();
    for file in [
        "results.json",
        "methods.csv",
        "distance_sweep.csv",
        "distance_sweep.png",
        "scalability.png",
        "classifiers.csv",
    ] {
        assert!(dir.path().join(file).is_file(), "{file} not written");
    }
    assert!(report.tables().contains("Distance functions"));
}
