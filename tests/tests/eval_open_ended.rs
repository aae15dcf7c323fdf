//! The open-ended simulated-user protocol (`../shared/spec/protocol.md` §1) on small hand-made feature
//! sets whose every answer can be worked out by hand. All learners use k = 1 and Manhattan
//! distance, so each answer is the category of the nearest stored vector.

use lense::eval::{
    FeatureSet, FeatureView, ProgressBar,
    method::Method,
    open_ended::{self, OpenEndedConfig, Order, StopReason},
};

/// A set of one representation "f" from per-category lists of vectors.
fn set(categories: &[&[Vec<f32>]]) -> FeatureSet {
    let views = categories
        .iter()
        .map(|vs| {
            vs.iter()
                .map(|v| FeatureView {
                    features: vec![v.clone()],
                })
                .collect()
        })
        .collect();
    let names = ["A", "B", "C"]
        .iter()
        .take(categories.len())
        .map(|s| s.to_string())
        .collect();
    FeatureSet::new(vec!["f".into()], names, views).unwrap()
}

/// 1-d points on a line (plus a constant coordinate, which adds nothing to Manhattan).
fn line(xs: &[f32]) -> Vec<Vec<f32>> {
    xs.iter().map(|&x| vec![x, 1.0]).collect()
}

/// `scale` times the unit vector along axis `axis` plus `along0` on axis 0, in 8-d.
fn e(axis: usize, scale: f32, along0: f32) -> Vec<f32> {
    let mut v = vec![0.0; 8];
    v[axis] += scale;
    v[0] += along0;
    v
}

fn nn() -> Method {
    "f:manhattan:1".parse().unwrap()
}

fn close(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-9, "{a} != {b}");
}

/// Three categories, views used in the order given (teach 3, then tests).
///
/// Hand computation (τ = 0.67, window 3n):
/// * teach A {0, .1, .2}; teach B {5, 5.1, 5.2}; n = 2, tests A, B, A, B:
///   - i1 A 0.05 → A ✓ (PA 1/1, i < n: no decision)
///   - i2 B 0.30 → A ✗ (nearest A@.2), corrected: B@.3 stored. PA 1/2
///   - i3 A 0.22 → A ✓ (A@.2 at .02, B@.3 at .08). PA 2/3 = 0.667, not > 0.67
///   - i4 B 5.05 → B ✓. PA 3/4 = 0.75 > τ: learned, APA list [0.75]
/// * teach C {10, 10.1, 10.2}; n = 3, tests A, B, C:
///   - A 0.04 ✓, B 5.12 ✓ (i < 3), C 10.04 ✓ → PA 3/3 = 1 > τ: learned, list [0.75, 1]
/// * all learned. QCI = 7; ALC = 3; instances 9 taught + 1 correction → AIC = 10/3;
///   GCA = 6/7; APA = (0.75 + 1) / 2 = 0.875.
#[test]
fn hand_worked_run_learns_all_categories() {
    let s = set(&[
        &line(&[0.0, 0.1, 0.2, 0.05, 0.22, 0.04]),
        &line(&[5.0, 5.1, 5.2, 0.3, 5.05, 5.12]),
        &line(&[10.0, 10.1, 10.2, 10.04]),
    ]);
    let log =
        open_ended::simulate(&s, &nn(), &Order::identity(&s), &OpenEndedConfig::default()).unwrap();
    assert_eq!(log.stop, StopReason::AllLearned);
    let m = log.metrics;
    assert_eq!((m.qci, m.alc), (7.0, 3.0));
    close(m.aic, 10.0 / 3.0);
    close(m.gca, 6.0 / 7.0);
    close(m.apa, 0.875);
    let pa: Vec<f64> = log.iterations.iter().map(|i| i.protocol_accuracy).collect();
    let expected = [1.0, 0.5, 2.0 / 3.0, 0.75, 1.0, 1.0, 1.0];
    pa.iter().zip(expected).for_each(|(&a, b)| close(a, b));
    let wrong: Vec<_> = log
        .iterations
        .iter()
        .filter(|i| !i.correct)
        .map(|i| (i.category, i.predicted))
        .collect();
    assert_eq!(wrong, vec![(1, Some(0))]);
    let intro: Vec<(usize, usize)> = log
        .introductions
        .iter()
        .map(|i| (i.after, i.category))
        .collect();
    assert_eq!(intro, vec![(0, 0), (0, 1), (4, 2)]);
    assert_eq!(log.instances, vec![(0, 3), (1, 4), (2, 3)]);
    assert_eq!(log.gca_vs_learned.len(), 2);
    close(log.gca_vs_learned[0].1, 0.75);
}

/// The 3n window (default) against the lab code's 3n − 1 window.
///
/// 8-d vectors. A taught at 0, .01e0, .02e0; B at 10e1 (+ .01e0, + .02e0). Results for
/// tests A, B, A, B, ...: i1 A .005e0 ✓; i2 B .5e3 ✗ (nearest: A's origin, .5; corrected);
/// i3 A 10e1+.5e2 ✗ (nearest B 10e1 at .5; corrected); i4 B 10e1+.005e0 ✓; i5 A .004e0 ✓;
/// i6 B 10e1+.006e0 ✓; i7 A .006e0 ✓; i8 B 10e1+.007e0 ✓.
/// * PA: i2 1/2, i3 1/3, i4 2/4, i5 3/5, i6 4/6 = 0.667 (not > τ).
/// * i7 > 3n = 6. Default window 6 = results 2..7 (✗✗✓✓✓✓) = 0.667, fails; i8: results
///   3..8 = 5/6 = 0.833 passes. QCI 8, GCA 6/8, AIC (6 + 2)/2 = 4, APA 0.833.
/// * Lab window 5 at i7 = results 3..7 (✗✓✓✓✓) = 0.8 passes: QCI 7, GCA 5/7, APA 0.8.
#[test]
fn window_of_3n_and_the_lab_off_by_one() {
    let mut a_far = e(1, 10.0, 0.0);
    a_far[2] = 0.5;
    let a: Vec<Vec<f32>> = [0.0, 0.01, 0.02, 0.005]
        .iter()
        .map(|&d| e(0, 0.0, d))
        .chain([a_far, e(0, 0.0, 0.004), e(0, 0.0, 0.006)])
        .collect();
    let b: Vec<Vec<f32>> = [0.0, 0.01, 0.02]
        .iter()
        .map(|&d| e(1, 10.0, d))
        .chain([e(3, 0.5, 0.0)])
        .chain([0.005, 0.006, 0.007].iter().map(|&d| e(1, 10.0, d)))
        .collect();
    let s = set(&[&a, &b]);
    let order = Order::identity(&s);
    let fixed = open_ended::simulate(&s, &nn(), &order, &OpenEndedConfig::default()).unwrap();
    let m = fixed.metrics;
    assert_eq!(
        (m.qci, m.alc, m.aic, fixed.stop),
        (8.0, 2.0, 4.0, StopReason::AllLearned)
    );
    close(m.gca, 0.75);
    close(m.apa, 5.0 / 6.0);
    close(fixed.iterations[6].protocol_accuracy, 4.0 / 6.0);
    let lab = OpenEndedConfig {
        lab_window: true,
        ..OpenEndedConfig::default()
    };
    let l = open_ended::simulate(&s, &nn(), &order, &lab)
        .unwrap()
        .metrics;
    assert_eq!((l.qci, l.alc, l.aic), (7.0, 2.0, 4.0));
    close(l.gca, 5.0 / 7.0);
    close(l.apa, 0.8);
}

/// The breakpoint: B is never recognised (each B test lies on its own axis, 0.5 from A's
/// origin and 1.0 from every earlier correction), A always is. Tests alternate
/// A ✓, B ✗, ... With patience 2 the failing window checks at i = 7, 8, 9 exceed it, so the
/// run stops at i = 3n + patience + 1 = 9 and that PA is the only APA entry:
/// default window 6 (results 4..9, ✗✓✗✓✗✓) = 0.5; lab window 5 (5..9, ✓✗✓✗✓) = 0.6.
/// No earlier PA passes (1/2, 2/3, 2/4, 3/5, 3/6, then windows of 0.5 or 0.6/0.4).
/// QCI 9, ALC 2, AIC (6 + 4)/2 = 5, GCA 5/9.
#[test]
fn breakpoint_ends_the_run_and_counts_its_pa() {
    let a: Vec<Vec<f32>> = [0.0, 0.01, 0.02, 0.001, 0.002, 0.003, 0.004, 0.005]
        .iter()
        .map(|&d| e(0, 0.0, d))
        .collect();
    let b: Vec<Vec<f32>> = [0.0, 0.01, 0.02]
        .iter()
        .map(|&d| e(1, 10.0, d))
        .chain((3..7).map(|axis| e(axis, 0.5, 0.0)))
        .collect();
    let s = set(&[&a, &b]);
    let config = OpenEndedConfig {
        patience: 2,
        ..OpenEndedConfig::default()
    };
    let log = open_ended::simulate(&s, &nn(), &Order::identity(&s), &config).unwrap();
    assert_eq!(log.stop, StopReason::Breakpoint);
    let m = log.metrics;
    assert_eq!((m.qci, m.alc, m.aic), (9.0, 2.0, 5.0));
    close(m.gca, 5.0 / 9.0);
    close(m.apa, 0.5);
    assert_eq!(log.protocol_accuracies.len(), 1);
    let lab = OpenEndedConfig {
        lab_window: true,
        ..config
    };
    close(
        open_ended::simulate(&s, &nn(), &Order::identity(&s), &lab)
            .unwrap()
            .metrics
            .apa,
        0.6,
    );
}

/// Running out of data ends the run and adds nothing to APA (spec §1.5): C has only two
/// views, so it cannot be taught (first run); B has no test view (second run).
#[test]
fn data_exhaustion() {
    let a = line(&[0.0, 0.1, 0.2, 0.05, 0.22, 0.04]);
    let b = line(&[5.0, 5.1, 5.2, 0.3, 5.05]);
    let s = set(&[&a, &b, &line(&[10.0, 10.1])]);
    let log =
        open_ended::simulate(&s, &nn(), &Order::identity(&s), &OpenEndedConfig::default()).unwrap();
    assert_eq!(log.stop, StopReason::DataExhausted);
    let m = log.metrics;
    // Same first phase as the hand-worked run: 4 questions, 1 correction, APA [0.75].
    assert_eq!((m.qci, m.alc, m.aic), (4.0, 2.0, 3.5));
    close(m.gca, 0.75);
    close(m.apa, 0.75);
    let s = set(&[&a, &line(&[5.0, 5.1, 5.2])]);
    let log =
        open_ended::simulate(&s, &nn(), &Order::identity(&s), &OpenEndedConfig::default()).unwrap();
    assert_eq!(
        (log.stop, log.metrics.qci, log.metrics.apa),
        (StopReason::DataExhausted, 1.0, 0.0)
    );
    let one = set(&[&a]);
    assert!(
        open_ended::simulate(
            &one,
            &nn(),
            &Order::identity(&one),
            &OpenEndedConfig::default()
        )
        .is_err()
    );
}

/// `run` gives every method the same seeded orders, is deterministic, averages over runs,
/// and drives ensembles through the same agent.
#[test]
fn runs_are_seeded_and_shared_between_methods() {
    let cats: Vec<Vec<Vec<f32>>> = (0..4)
        .map(|c| {
            (0..12)
                .map(|v| {
                    vec![
                        c as f32 * 3.0 + (v as f32 * 0.37).sin(),
                        1.0 + (v as f32 * 0.11).cos(),
                    ]
                })
                .collect()
        })
        .collect();
    let views = cats
        .iter()
        .map(|vs| {
            vs.iter()
                .map(|v| FeatureView {
                    features: vec![v.clone(), v.iter().map(|x| x * 2.0).collect()],
                })
                .collect()
        })
        .collect();
    let names = (0..4).map(|c| format!("cat{c}")).collect();
    let s = FeatureSet::new(vec!["f".into(), "g".into()], names, views).unwrap();
    let methods = vec![
        nn(),
        "ensemble:f:manhattan:1+g:manhattan:1".parse().unwrap(),
    ];
    let config = OpenEndedConfig {
        runs: 4,
        seed: 11,
        ..OpenEndedConfig::default()
    };
    let bar = ProgressBar::hidden();
    let a = open_ended::run(&s, &methods, &config, &bar).unwrap();
    assert_eq!(bar.position(), 8);
    assert_eq!(
        a,
        open_ended::run(&s, &methods, &config, &ProgressBar::hidden()).unwrap()
    );
    // g = 2·f, so under Manhattan the ensemble answers exactly like f alone, run by run.
    for (x, y) in a[0].runs.iter().zip(&a[1].runs) {
        assert_eq!(x.iterations, y.iterations);
        assert_eq!(x.introductions, y.introductions);
    }
    let qci: Vec<f64> = a[0].runs.iter().map(|r| r.metrics.qci).collect();
    close(a[0].mean.qci, qci.iter().sum::<f64>() / 4.0);
    let orders = Order::random(&s, 4, 11);
    for (run, order) in a[0].runs.iter().zip(&orders) {
        assert_eq!(run.introductions[0].category, order.categories[0]);
    }
    let other = open_ended::run(
        &s,
        &methods[..1],
        &OpenEndedConfig { seed: 12, ..config },
        &bar,
    )
    .unwrap();
    assert_ne!(other[0].runs, a[0].runs);
}
