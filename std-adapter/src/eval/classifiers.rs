//! The classifier comparison of paper Table 1 (§4.3.1): k-NN against Gaussian naive Bayes, a
//! decision tree, QDA, an MLP and an SVM, each with its library defaults (the paper used
//! scikit-learn's), each on one representation, in the same stratified k-fold.
//!
//! k-NN is the core's learner driven through the [`Agent`](lense_core::learning::agent::Agent) (see
//! [`super::offline`]). The others come from Rust machine-learning crates, none hand-written:
//!
//! * *GNB*: `linfa-bayes` (it has scikit-learn's variance smoothing, without which descriptor
//!   bins that are constant within a category make the likelihood NaN; smartcore's GNB has
//!   none).
//! * *DT*: `smartcore`'s CART tree (Gini, unlimited depth).
//! * *QDA*: `anofox-ml-discriminant` (per-class full covariance, Cholesky log-determinant).
//!   With 54 training views per category in 75–640 dimensions every class covariance is
//!   singular (rank ≤ 53), so the crate's ridge `Σₖ + λI` is required; we use
//!   λ = [`QDA_REG_PARAM`] · tr(Σ)/d, Σ the covariance of the whole training fold, i.e. a
//!   shrinkage toward the identity scaled to the data (scikit-learn's `reg_param` is the same
//!   idea on an absolute scale; its default 0 leaves the covariances singular, which is why the
//!   paper's QDA row is low; `qda@REG` sets another fraction, for a sweep). The crate keeps
//!   d × d matrices per class, so QDA refuses representations where they would exceed
//!   [`QDA_MAX_BYTES`] (the 7 680-d deep one).
//! * *MLP*: `anofox-ml-neural-networks`' `MlpClassifier`, whose defaults are scikit-learn's
//!   `MLPClassifier`'s: one hidden layer of 100 ReLU units, softmax output, Adam with learning
//!   rate 10⁻³, mini-batches of 200, L2 penalty α = 10⁻⁴, at most 200 epochs, stopping when the
//!   epoch loss changes by less than 10⁻⁴.
//! * *SVM*: `linfa-svm`, one RBF machine per category against the rest, γ = 1 / (d · var(X))
//!   as scikit-learn's `gamma="scale"`, C = 1 (smartcore's SVC truncates every sample to as
//!   many features as there are samples, which breaks on 640-d ESF).
//! * *logreg*: `smartcore`'s multinomial logistic regression, kept as an extra row (a
//!   perceptron without hidden layer).
//!
//! Crate choice (December 2026): `ferrolearn` ports scikit-learn's QDA and MLP line by line
//! but its core forces an OpenBLAS source build; `sklears` pulls tokio and the scirs2 stack;
//! `candle-nn` (≥ 0.10) pulls `tokenizers` and would leave the MLP's training loop to us;
//! linfa and smartcore have neither QDA nor an MLP. The two anofox-ml crates are MIT/Apache,
//! mirror scikit-learn's estimators and add only `faer` to the tree.

use super::{
    EvalError, FeatureSet, Progress,
    metrics::Confusion,
    offline::{FoldOutcome, OfflineConfig},
    offline_plan::{OfflinePlan, run_whole, unperturbed},
};
use lense_core::learning::distance::Distance;
use serde::{Deserialize, Serialize};
#[cfg(feature = "baselines")]
use smartcore::{
    linalg::basic::matrix::DenseMatrix,
    linear::logistic_regression::{LogisticRegression, LogisticRegressionParameters},
    tree::decision_tree_classifier::{DecisionTreeClassifier, DecisionTreeClassifierParameters},
};
use std::{str::FromStr, time::Instant};

/// A classifier of the comparison. It serialises as its command-line name
/// ([`Classifier::label`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(into = "String", try_from = "String")]
pub enum Classifier {
    /// The core's k-NN (k = 3, the given distance).
    Knn,
    /// linfa-bayes Gaussian naive Bayes (variance smoothing 1e-9, as scikit-learn).
    GaussianNb,
    /// smartcore CART decision tree (Gini, unlimited depth).
    DecisionTree,
    /// anofox-ml-discriminant QDA with the ridge λ = `reg` · tr(Σ)/d ([`QDA_REG_PARAM`] by
    /// default; `qda@REG` on the command line sets another, e.g. for a sweep).
    Qda {
        /// The ridge as a fraction of the mean per-feature variance; ≥ 0 and finite.
        reg: f64,
    },
    /// anofox-ml-neural-networks MLP with scikit-learn's `MLPClassifier` defaults (one
    /// hidden layer of 100 ReLU units, Adam).
    Mlp,
    /// linfa-svm one-vs-all SVM, RBF kernel with γ = 1 / (d · var(X)) as scikit-learn's
    /// default, C = 1.
    Svm,
    /// smartcore multinomial logistic regression (not in the paper; an MLP without hidden
    /// layer).
    LogisticRegression,
}

impl Classifier {
    /// Every classifier, k-NN first, then the paper's order.
    pub const ALL: [Classifier; 7] = [
        Classifier::Knn,
        Classifier::GaussianNb,
        Classifier::DecisionTree,
        Classifier::Qda { reg: QDA_REG_PARAM },
        Classifier::Mlp,
        Classifier::Svm,
        Classifier::LogisticRegression,
    ];

    /// The command-line name of the kind, without QDA's ridge.
    pub const fn name(self) -> &'static str {
        match self {
            Classifier::Knn => "knn",
            Classifier::GaussianNb => "gnb",
            Classifier::DecisionTree => "dt",
            Classifier::Qda { .. } => "qda",
            Classifier::Mlp => "mlp",
            Classifier::Svm => "svm",
            Classifier::LogisticRegression => "logreg",
        }
    }

    /// The command-line name that parses back to this classifier: the kind's name, and for a
    /// QDA with another ridge than the default `qda@REG`.
    pub fn label(self) -> String {
        match self {
            Classifier::Qda { reg } if reg != QDA_REG_PARAM => format!("qda@{reg}"),
            other => other.name().into(),
        }
    }
}

impl From<Classifier> for String {
    fn from(c: Classifier) -> String {
        c.label()
    }
}

impl TryFrom<String> for Classifier {
    type Error = String;
    fn try_from(label: String) -> Result<Classifier, String> {
        label.parse().map_err(|e: EvalError| e.to_string())
    }
}

impl FromStr for Classifier {
    type Err = EvalError;
    fn from_str(s: &str) -> Result<Self, EvalError> {
        let bad = |reason: &str| EvalError::BadMethod {
            spec: s.to_string(),
            reason: reason.into(),
        };
        if let Some(reg) = s.strip_prefix("qda@") {
            return match reg.parse::<f64>() {
                Ok(reg) if reg.is_finite() && reg >= 0.0 => Ok(Classifier::Qda { reg }),
                _ => Err(bad("QDA's ridge (qda@REG) must be a finite number ≥ 0")),
            };
        }
        let found = Classifier::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| bad("classifiers are knn, gnb, dt, qda[@REG], mlp, svm, logreg"))?;
        if found != Classifier::Knn && !cfg!(feature = "baselines") {
            return Err(bad(NEEDS_BASELINES));
        }
        Ok(found)
    }
}

/// One cell of the comparison table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassifierResult {
    /// The classifier.
    pub classifier: Classifier,
    /// The representation.
    pub representation: String,
    /// Average class accuracy.
    pub aca: f64,
    /// Instance accuracy.
    pub instance_accuracy: f64,
    /// Training and testing time summed over folds.
    pub seconds: f64,
}

/// Runs each classifier on each representation with `config`'s folds; k-NN uses k = 3 and
/// `distance`.
pub fn compare(
    set: &FeatureSet,
    representations: &[String],
    classifiers: &[Classifier],
    distance: Distance,
    config: &OfflineConfig,
    progress: &dyn Progress,
) -> Result<Vec<ClassifierResult>, EvalError> {
    let mut plan = OfflinePlan::new(*config, set.categories().to_vec(), &[]);
    plan.plain = false;
    plan.representations = representations.to_vec();
    plan.classifiers = classifiers.to_vec();
    plan.knn_distance = distance.name().into();
    Ok(run_whole(&plan, set, &[], &unperturbed, progress)?.classifiers)
}

/// Fold `fold` of `classifier`'s cross-validation on representation `r` of `set` with the
/// fold assignment `folds` ([`super::offline::stratified_folds`]); no member votes.
pub fn fold_outcome(
    set: &FeatureSet,
    r: usize,
    classifier: Classifier,
    folds: &[usize],
    fold: usize,
) -> Result<FoldOutcome, EvalError> {
    let start = Instant::now();
    let items = set.items();
    let row = |item| {
        set.view(item).map(|v| {
            v.features
                .get(r)
                .map_or_else(Vec::new, |f| f.iter().map(|&x| f64::from(x)).collect())
        })
    };
    let fail = |message: String| EvalError::Classifier {
        classifier: classifier.label(),
        representation: set.representations().get(r).cloned().unwrap_or_default(),
        message,
    };
    let pick = |test: bool| -> (Vec<Vec<f64>>, Vec<u32>) {
        let keep = folds
            .iter()
            .zip(&items)
            .filter(|&(&f, _)| (f == fold) == test);
        keep.filter_map(|(_, &item)| Some((row(item)?, item.0 as u32)))
            .unzip()
    };
    let (train_x, train_y) = pick(false);
    let (test_x, test_y) = pick(true);
    let mut confusion = Confusion::new(set.categories().len());
    if !test_x.is_empty() {
        let predicted = fit_predict(classifier, &train_x, &train_y, &test_x).map_err(fail)?;
        for (&truth, &p) in test_y.iter().zip(&predicted) {
            confusion.add(truth as usize, Some(p as usize));
        }
    }
    Ok(FoldOutcome {
        confusion,
        votes: Default::default(),
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// QDA's shrinkage: the ridge added to every class covariance, as a fraction of the mean
/// per-feature variance of the training fold (see the module documentation).
pub const QDA_REG_PARAM: f64 = 1e-2;

/// QDA keeps one d × d covariance per category; above this many bytes in total it refuses.
pub const QDA_MAX_BYTES: usize = 1 << 30;

/// Why a library classifier is refused by a build without the `baselines` feature.
const NEEDS_BASELINES: &str =
    "the library classifiers need lense built with `--features baselines` (knn is built in)";

/// Without the `baselines` feature only k-NN (through the agent) exists.
#[cfg(not(feature = "baselines"))]
fn fit_predict(
    _: Classifier,
    _: &[Vec<f64>],
    _: &[u32],
    _: &[Vec<f64>],
) -> Result<Vec<u32>, String> {
    Err(NEEDS_BASELINES.into())
}

/// Trains `classifier` with its library's defaults on (`x`, `y`) and predicts `test`.
/// Non-finite feature values are refused first: some of the libraries compare floats with
/// `partial_cmp(..).unwrap()` and would panic on a NaN.
#[cfg(feature = "baselines")]
fn fit_predict(
    classifier: Classifier,
    x: &[Vec<f64>],
    y: &[u32],
    test: &[Vec<f64>],
) -> Result<Vec<u32>, String> {
    for (what, rows) in [("training", x), ("test", test)] {
        if let Some(row) = rows.iter().position(|r| r.iter().any(|v| !v.is_finite())) {
            return Err(format!("{what} view {row} has a non-finite feature value"));
        }
    }
    let err = |e: smartcore::error::Failed| e.to_string();
    let smartcore_input = || -> Result<_, String> {
        let xm = DenseMatrix::from_2d_vec(&x.to_vec()).map_err(err)?;
        let tm = DenseMatrix::from_2d_vec(&test.to_vec()).map_err(err)?;
        Ok((xm, tm))
    };
    match classifier {
        Classifier::Knn => Err("k-NN runs through the agent".into()),
        Classifier::GaussianNb => gaussian_nb(x, y, test),
        Classifier::DecisionTree => {
            let (xm, tm) = smartcore_input()?;
            let params = DecisionTreeClassifierParameters {
                seed: Some(0),
                ..Default::default()
            };
            let model = DecisionTreeClassifier::fit(&xm, &y.to_vec(), params).map_err(err)?;
            model.predict(&tm).map_err(err)
        }
        Classifier::Qda { reg } => qda(x, y, test, reg),
        Classifier::Mlp => {
            let model = anofox_ml_neural_networks::MlpClassifier::default();
            anofox(&model, x, y, test)
        }
        Classifier::LogisticRegression => {
            let (xm, tm) = smartcore_input()?;
            let params = LogisticRegressionParameters::default();
            let model = LogisticRegression::fit(&xm, &y.to_vec(), params).map_err(err)?;
            model.predict(&tm).map_err(err)
        }
        Classifier::Svm => svm(x, y, test),
    }
}

/// anofox-ml-discriminant QDA with the ridge λ = `reg` · tr(Σ)/d.
#[cfg(feature = "baselines")]
fn qda(x: &[Vec<f64>], y: &[u32], test: &[Vec<f64>], reg: f64) -> Result<Vec<u32>, String> {
    let d = x.first().map_or(0, Vec::len);
    let mut classes = y.to_vec();
    classes.sort_unstable();
    classes.dedup();
    let bytes = classes
        .len()
        .saturating_mul(d)
        .saturating_mul(d)
        .saturating_mul(size_of::<f64>());
    if bytes > QDA_MAX_BYTES {
        return Err(format!(
            "{} class covariances of {d} × {d} need {} MiB (limit {} MiB)",
            classes.len(),
            bytes >> 20,
            QDA_MAX_BYTES >> 20
        ));
    }
    let model = anofox_ml_discriminant::QuadraticDiscriminantAnalysis::new()
        .with_reg(reg * mean_variance(x));
    anofox(&model, x, y, test)
}

#[cfg(feature = "baselines")]
/// Fits an anofox-ml estimator (labels as `f64`, its convention) and predicts `test`.
fn anofox<M>(model: &M, x: &[Vec<f64>], y: &[u32], test: &[Vec<f64>]) -> Result<Vec<u32>, String>
where
    M: anofox_ml_core::Fit<f64>,
    M::Fitted: anofox_ml_core::Predict<f64>,
{
    use anofox_ml_core::Predict;
    let labels = ndarray::Array1::from_iter(y.iter().map(|&c| f64::from(c)));
    let fitted = model.fit(&matrix(x)?, &labels).map_err(|e| e.to_string())?;
    let predicted = fitted.predict(&matrix(test)?).map_err(|e| e.to_string())?;
    predicted
        .iter()
        .map(|&p| {
            y.iter()
                .copied()
                .find(|&c| f64::from(c) == p)
                .ok_or_else(|| format!("predicted {p}, which is no training label"))
        })
        .collect()
}

#[cfg(feature = "baselines")]
/// Mean over features of the per-feature variance of `x` (tr(Σ)/d).
fn mean_variance(x: &[Vec<f64>]) -> f64 {
    let d = x.first().map_or(0, Vec::len);
    if d == 0 {
        return 0.0;
    }
    let total: f64 = (0..d)
        .map(|j| {
            let column: Vec<f64> = x.iter().filter_map(|row| row.get(j).copied()).collect();
            let (_, std) = super::metrics::mean_std(&column);
            std * std
        })
        .sum();
    total / d as f64
}

#[cfg(feature = "baselines")]
fn matrix(rows: &[Vec<f64>]) -> Result<ndarray::Array2<f64>, String> {
    let d = rows.first().map_or(0, Vec::len);
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    ndarray::Array2::from_shape_vec((rows.len(), d), flat).map_err(|e| e.to_string())
}

#[cfg(feature = "baselines")]
fn dataset(x: &[Vec<f64>], y: &[u32]) -> Result<linfa::Dataset<f64, usize, ndarray::Ix1>, String> {
    let labels = ndarray::Array1::from_iter(y.iter().map(|&c| c as usize));
    Ok(linfa::Dataset::new(matrix(x)?, labels))
}

#[cfg(feature = "baselines")]
/// linfa-svm: one binary RBF machine per category against the rest; the most confident
/// machine's category wins.
fn svm(x: &[Vec<f64>], y: &[u32], test: &[Vec<f64>]) -> Result<Vec<u32>, String> {
    use linfa::prelude::{Fit, Pr, Predict};
    let data = dataset(x, y)?;
    let params = linfa_svm::Svm::<f64, Pr>::params().gaussian_kernel(1.0 / scale_gamma(x));
    let machines = data.one_vs_all().map_err(|e| e.to_string())?;
    let fitted = machines
        .into_iter()
        .map(|(label, binary)| {
            params
                .fit(&binary)
                .map(|m| (label, m))
                .map_err(|e| e.to_string())
        })
        .collect::<Result<Vec<_>, _>>()?;
    let model: linfa::composing::MultiClassModel<ndarray::Array2<f64>, usize> =
        fitted.into_iter().collect();
    let predicted: ndarray::Array1<usize> = model.predict(&matrix(test)?);
    Ok(predicted.iter().map(|&c| c as u32).collect())
}

/// linfa-bayes Gaussian naive Bayes with its defaults.
#[cfg(feature = "baselines")]
fn gaussian_nb(x: &[Vec<f64>], y: &[u32], test: &[Vec<f64>]) -> Result<Vec<u32>, String> {
    use linfa::prelude::{Fit, Predict};
    let data = dataset(x, y)?;
    let model = linfa_bayes::GaussianNb::params()
        .fit(&data)
        .map_err(|e| e.to_string())?;
    let predicted: ndarray::Array1<usize> = model.predict(&matrix(test)?);
    Ok(predicted.iter().map(|&c| c as u32).collect())
}

#[cfg(feature = "baselines")]
/// scikit-learn's `gamma = "scale"`: 1 / (number of features · variance of all values).
fn scale_gamma(x: &[Vec<f64>]) -> f64 {
    let values: Vec<f64> = x.iter().flatten().copied().collect();
    let (_, std) = super::metrics::mean_std(&values);
    let d = x.first().map_or(1, Vec::len).max(1) as f64;
    if std > 0.0 {
        1.0 / (d * std * std)
    } else {
        1.0
    }
}

#[cfg(all(test, not(feature = "baselines")))]
mod without_baselines {
    use super::*;

    #[test]
    fn library_classifiers_name_the_feature_they_need() {
        assert_eq!("knn".parse::<Classifier>().unwrap(), Classifier::Knn);
        let e = "svm".parse::<Classifier>().unwrap_err().to_string();
        assert!(e.contains("--features baselines"), "{e}");
    }
}

#[cfg(all(test, feature = "baselines"))]
mod tests {
    use super::*;

    /// Three well separated blobs in 16-d, 4 samples each (more features than samples, as
    /// with ESF on small folds), 3 test rows: every library classifier must get them right.
    #[test]
    fn library_classifiers_separate_blobs() {
        let point = |class: usize, t: f64| -> Vec<f64> {
            (0..16)
                .map(|d| {
                    if d % 3 == class {
                        5.0 + t * (d as f64 + 1.0)
                    } else {
                        t
                    }
                })
                .collect()
        };
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for class in 0..3 {
            for i in 0..4 {
                x.push(point(class, f64::from(i) * 0.01));
                y.push(class as u32);
            }
        }
        let test = vec![point(2, 0.015), point(0, 0.005), point(1, 0.025)];
        for c in Classifier::ALL.into_iter().skip(1) {
            assert_eq!(
                fit_predict(c, &x, &y, &test).unwrap(),
                vec![2, 0, 1],
                "{c:?}"
            );
        }
        assert!(fit_predict(Classifier::Knn, &x, &y, &test).is_err());
        for c in Classifier::ALL {
            assert_eq!(c.label().parse::<Classifier>().unwrap(), c);
        }
        assert!("lda".parse::<Classifier>().is_err());
        let swept = Classifier::Qda { reg: 1e-4 };
        assert_eq!(swept.label(), "qda@0.0001");
        assert_eq!("qda@1e-4".parse::<Classifier>().unwrap(), swept);
        assert_eq!(
            "qda@0.01".parse::<Classifier>().unwrap().label(),
            "qda",
            "the default ridge is plain qda"
        );
        for bad in ["qda@", "qda@-1", "qda@nan", "qda@inf", "qda@x"] {
            let e = bad.parse::<Classifier>().unwrap_err().to_string();
            assert!(e.contains("ridge"), "{bad}: {e}");
        }
    }

    /// The labels need not be 0..k: every library gets them as given and must hand them back.
    #[test]
    fn non_finite_features_are_refused_not_passed_on() {
        let x = vec![vec![0.0, 1.0], vec![1.0, 0.0]];
        let bad = vec![vec![0.0, f64::NAN]];
        for c in [
            Classifier::Mlp,
            Classifier::Qda { reg: QDA_REG_PARAM },
            Classifier::Svm,
        ] {
            let e = fit_predict(c, &x, &[0, 1], &bad).unwrap_err();
            assert!(e.contains("test view 0"), "{e}");
            let e = fit_predict(c, &bad, &[0], &x).unwrap_err();
            assert!(e.contains("training view 0"), "{e}");
        }
    }

    #[test]
    fn labels_come_back_as_given() {
        let x: Vec<Vec<f64>> = (0..8)
            .map(|i| vec![f64::from(i / 4) * 10.0 + f64::from(i % 4) * 0.1, 1.0])
            .collect();
        let y = [7, 7, 7, 7, 3, 3, 3, 3];
        let test = vec![vec![10.05, 1.0], vec![0.05, 1.0]];
        for c in [Classifier::Qda { reg: QDA_REG_PARAM }, Classifier::Mlp] {
            assert_eq!(fit_predict(c, &x, &y, &test).unwrap(), vec![3, 7], "{c:?}");
        }
    }

    /// The ridge of `qda@REG` reaches the model: a wide category at (0, 0) and a tight one at
    /// (3, 0). At the default ridge (1.8, 0) is 0.8 σ from the wide one and ≈ 5.5 σ from the
    /// tight one, so QDA says wide; a ridge 1 000× the feature variance makes both
    /// covariances ≈ λI, and QDA says the nearer mean, tight.
    #[test]
    fn qda_ridge_reaches_the_model() {
        let mut x = Vec::new();
        for (sx, sy) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
            x.push(vec![2.0 * sx, 2.0 * sy]);
            x.push(vec![3.0 + 0.1 * sx, 0.1 * sy]);
        }
        let y = [0, 1, 0, 1, 0, 1, 0, 1];
        let test = [vec![1.8, 0.0]];
        let predict = |reg| fit_predict(Classifier::Qda { reg }, &x, &y, &test).unwrap();
        assert_eq!(predict(QDA_REG_PARAM), vec![0]);
        assert_eq!(predict(1000.0), vec![1]);
    }

    /// QDA's ridge is relative to the data, and it refuses covariances beyond its memory cap.
    #[test]
    fn qda_ridge_and_memory_cap() {
        assert!((mean_variance(&[vec![0.0, 10.0], vec![2.0, 10.0]]) - 0.5).abs() < 1e-12);
        let d = ((QDA_MAX_BYTES / 16) as f64).sqrt() as usize + 1;
        let wide = vec![vec![0.0; d], vec![1.0; d]];
        let message = qda(&wide, &[0, 1], &wide[..1], QDA_REG_PARAM).unwrap_err();
        assert!(message.contains("MiB"), "{message}");
    }
}
