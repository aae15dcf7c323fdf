//! The classifier comparison of paper Table 1 (§4.3.1): k-NN against other classifiers with
//! their library defaults, each on one representation, in the same stratified k-fold.
//!
//! k-NN is the core's learner driven through the [`Agent`](lense_core::agent::Agent) (see
//! [`super::offline`]). The others come from maintained Rust machine-learning crates:
//! Gaussian naive Bayes from `linfa-bayes` (it has scikit-learn's variance smoothing, without
//! which descriptor bins that are constant within a category make the likelihood NaN;
//! smartcore's GNB has none), a CART decision tree from `smartcore`, and an RBF support vector
//! machine from `linfa-svm`, one-vs-all (smartcore's SVC truncates every sample to as many
//! features as there are samples, which breaks on 640-d ESF). No maintained Rust crate offers QDA or an MLP (neither smartcore nor linfa), so:
//! *QDA* is not run — its closest relative, a Gaussian classifier with per-class diagonal
//! covariances, is exactly the GNB row; *MLP* is replaced by smartcore's multinomial logistic
//! regression, a perceptron without hidden layer trained on the softmax loss.

use super::{
    EvalError, FeatureSet,
    method::{MemberSpec, Method},
    metrics::Confusion,
    offline::{self, OfflineConfig, stratified_folds},
};
use indicatif::ProgressBar;
use lense_core::distance::Distance;
use rayon::prelude::*;
use serde::Serialize;
use smartcore::{
    linalg::basic::matrix::DenseMatrix,
    linear::logistic_regression::{LogisticRegression, LogisticRegressionParameters},
    tree::decision_tree_classifier::{DecisionTreeClassifier, DecisionTreeClassifierParameters},
};
use std::{str::FromStr, time::Instant};

/// A classifier of the comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Classifier {
    /// The core's k-NN (k = 3, the given distance).
    Knn,
    /// linfa-bayes Gaussian naive Bayes (variance smoothing 1e-9, as scikit-learn).
    GaussianNb,
    /// smartcore CART decision tree (Gini, unlimited depth).
    DecisionTree,
    /// linfa-svm one-vs-all SVM, RBF kernel with γ = 1 / (d · var(X)) as scikit-learn's
    /// default, C = 1.
    Svm,
    /// smartcore multinomial logistic regression, standing in for the paper's MLP.
    LogisticRegression,
}

impl Classifier {
    /// Every classifier, k-NN first.
    pub const ALL: [Classifier; 5] = [
        Classifier::Knn,
        Classifier::GaussianNb,
        Classifier::DecisionTree,
        Classifier::Svm,
        Classifier::LogisticRegression,
    ];

    /// The command-line name.
    pub const fn name(self) -> &'static str {
        match self {
            Classifier::Knn => "knn",
            Classifier::GaussianNb => "gnb",
            Classifier::DecisionTree => "dt",
            Classifier::Svm => "svm",
            Classifier::LogisticRegression => "logreg",
        }
    }
}

impl FromStr for Classifier {
    type Err = EvalError;
    fn from_str(s: &str) -> Result<Self, EvalError> {
        Classifier::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| EvalError::BadMethod {
                spec: s.to_string(),
                reason: "classifiers are knn, gnb, dt, svm, logreg".into(),
            })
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
    progress: &ProgressBar,
) -> Result<Vec<ClassifierResult>, EvalError> {
    let mut out = Vec::new();
    for representation in representations {
        let r = set.representation_index(representation).ok_or_else(|| {
            EvalError::UnknownRepresentation {
                method: "classifier comparison".into(),
                name: representation.clone(),
                available: set.representations().join(", "),
            }
        })?;
        for &classifier in classifiers {
            let (confusion, seconds) = if classifier == Classifier::Knn {
                let member = MemberSpec {
                    representation: representation.clone(),
                    distance,
                    k: 3,
                };
                let result = offline::evaluate(
                    set,
                    None,
                    &Method {
                        members: vec![member],
                    },
                    config,
                    progress,
                )?;
                (result.confusion, result.seconds)
            } else {
                cross_validate(set, r, classifier, config, progress)?
            };
            out.push(ClassifierResult {
                classifier,
                representation: representation.clone(),
                aca: confusion.average_class_accuracy(),
                instance_accuracy: confusion.instance_accuracy(),
                seconds,
            });
        }
    }
    Ok(out)
}

fn cross_validate(
    set: &FeatureSet,
    r: usize,
    classifier: Classifier,
    config: &OfflineConfig,
    progress: &ProgressBar,
) -> Result<(Confusion, f64), EvalError> {
    let folds = stratified_folds(set, config.folds, config.seed)?;
    let items = set.items();
    let rows: Vec<Vec<f64>> = items
        .iter()
        .filter_map(|&item| set.view(item))
        .map(|v| {
            v.features
                .get(r)
                .map_or_else(Vec::new, |f| f.iter().map(|&x| f64::from(x)).collect())
        })
        .collect();
    let labels: Vec<u32> = items.iter().map(|&(c, _)| c as u32).collect();
    let fail = |message: String| EvalError::Classifier {
        classifier: classifier.name().into(),
        representation: set.representations().get(r).cloned().unwrap_or_default(),
        message,
    };
    let per_fold: Vec<(Confusion, f64)> = (0..config.folds)
        .into_par_iter()
        .map(|fold| {
            let start = Instant::now();
            let pick = |test: bool| -> (Vec<Vec<f64>>, Vec<u32>) {
                let keep = folds
                    .iter()
                    .zip(rows.iter().zip(&labels))
                    .filter(|(f, _)| (**f == fold) == test);
                keep.map(|(_, (x, &y))| (x.clone(), y)).unzip()
            };
            let (train_x, train_y) = pick(false);
            let (test_x, test_y) = pick(true);
            let mut confusion = Confusion::new(set.categories().len());
            if !test_x.is_empty() {
                let predicted =
                    fit_predict(classifier, &train_x, &train_y, &test_x).map_err(fail)?;
                for (&truth, &p) in test_y.iter().zip(&predicted) {
                    confusion.add(truth as usize, Some(p as usize));
                }
            }
            progress.inc(1);
            Ok((confusion, start.elapsed().as_secs_f64()))
        })
        .collect::<Result<_, EvalError>>()?;
    let mut confusion = Confusion::new(set.categories().len());
    let mut seconds = 0.0;
    for (c, s) in &per_fold {
        confusion.merge(c);
        seconds += s;
    }
    Ok((confusion, seconds))
}

/// Trains `classifier` with smartcore's defaults on (`x`, `y`) and predicts `test`.
fn fit_predict(
    classifier: Classifier,
    x: &[Vec<f64>],
    y: &[u32],
    test: &[Vec<f64>],
) -> Result<Vec<u32>, String> {
    let err = |e: smartcore::error::Failed| e.to_string();
    let xm = DenseMatrix::from_2d_vec(&x.to_vec()).map_err(err)?;
    let tm = DenseMatrix::from_2d_vec(&test.to_vec()).map_err(err)?;
    let y = y.to_vec();
    match classifier {
        Classifier::Knn => Err("k-NN runs through the agent".into()),
        Classifier::GaussianNb => gaussian_nb(x, &y, test),
        Classifier::DecisionTree => {
            let params = DecisionTreeClassifierParameters {
                seed: Some(0),
                ..Default::default()
            };
            let model = DecisionTreeClassifier::fit(&xm, &y, params).map_err(err)?;
            model.predict(&tm).map_err(err)
        }
        Classifier::LogisticRegression => {
            let params = LogisticRegressionParameters::default();
            let model = LogisticRegression::fit(&xm, &y, params).map_err(err)?;
            model.predict(&tm).map_err(err)
        }
        Classifier::Svm => svm(x, &y, test),
    }
}

fn matrix(rows: &[Vec<f64>]) -> Result<ndarray::Array2<f64>, String> {
    let d = rows.first().map_or(0, Vec::len);
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    ndarray::Array2::from_shape_vec((rows.len(), d), flat).map_err(|e| e.to_string())
}

fn dataset(x: &[Vec<f64>], y: &[u32]) -> Result<linfa::Dataset<f64, usize, ndarray::Ix1>, String> {
    let labels = ndarray::Array1::from_iter(y.iter().map(|&c| c as usize));
    Ok(linfa::Dataset::new(matrix(x)?, labels))
}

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
fn gaussian_nb(x: &[Vec<f64>], y: &[u32], test: &[Vec<f64>]) -> Result<Vec<u32>, String> {
    use linfa::prelude::{Fit, Predict};
    let data = dataset(x, y)?;
    let model = linfa_bayes::GaussianNb::params()
        .fit(&data)
        .map_err(|e| e.to_string())?;
    let predicted: ndarray::Array1<usize> = model.predict(&matrix(test)?);
    Ok(predicted.iter().map(|&c| c as u32).collect())
}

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

#[cfg(test)]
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
        for c in [
            Classifier::GaussianNb,
            Classifier::DecisionTree,
            Classifier::Svm,
            Classifier::LogisticRegression,
        ] {
            assert_eq!(
                fit_predict(c, &x, &y, &test).unwrap(),
                vec![2, 0, 1],
                "{c:?}"
            );
        }
        assert!(fit_predict(Classifier::Knn, &x, &y, &test).is_err());
        assert_eq!("svm".parse::<Classifier>().unwrap(), Classifier::Svm);
        assert!("qda".parse::<Classifier>().is_err());
    }
}
