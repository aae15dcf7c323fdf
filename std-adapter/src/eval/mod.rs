//! The paper's evaluations (Kasaei & Xiong, §4): offline stratified k-fold cross-validation
//! with average class accuracy (§4.3), the classifier comparison of Table 1, scalability over
//! growing category subsets (§4.3.3), robustness to noise and downsampling (§4.4), and the
//! open-ended simulated-user protocol with QCI/ALC/AIC/GCA/APA (§4.6, `../shared/spec/protocol.md` §1).
//!
//! Every evaluation works on views whose features were computed once ([`FeatureSet`]); the
//! learners are the core's [`Agent`](lense_core::learning::agent::Agent) with the host's
//! [`VecMemory`], so the k-NN and the ensemble vote evaluated here are exactly the code the
//! firmware runs.

pub mod classifiers;
pub mod data;
pub mod features;
pub mod merge;
pub mod method;
pub mod metrics;
pub mod offline;
pub mod offline_plan;
pub mod open_ended;
pub mod open_set;
pub mod plot;
pub mod report;
pub mod robustness;
pub mod runs_plan;
pub mod scenes;
pub mod shard;
pub mod vote_analysis;

pub use indicatif::ProgressBar;

/// How an evaluation reports progress: told how many steps lie ahead, then each step done.
/// The command line shows a bar ([`ProgressBar`] implements it); [`NoProgress`] ignores it.
pub trait Progress: Sync {
    /// `total` steps lie ahead (the count restarts at zero).
    fn start(&self, total: u64);
    /// `n` more steps are done.
    fn advance(&self, n: u64);
}

/// Progress nobody watches.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _total: u64) {}
    fn advance(&self, _n: u64) {}
}

impl Progress for ProgressBar {
    fn start(&self, total: u64) {
        self.set_position(0);
        self.set_length(total);
    }
    fn advance(&self, n: u64) {
        self.inc(n);
    }
}

use crate::agent::{HostAgent, HostLearner, HostMembers, VecMemory};
use lense_core::{AgentConfig, Representation};
use method::Method;

/// Why an evaluation could not run.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// A method names a representation the feature set does not have.
    #[error(
        "method `{method}` uses representation `{name}`, but the features hold only: {available}"
    )]
    UnknownRepresentation {
        /// The method.
        method: String,
        /// The missing representation.
        name: String,
        /// The representations that exist, comma-separated.
        available: String,
    },
    /// A method specification does not parse.
    #[error("bad method `{spec}`: {reason}")]
    BadMethod {
        /// The text given.
        spec: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The data do not fit the evaluation (too few categories or views, ragged features...).
    #[error("{0}")]
    Data(String),
    /// The learning core refused an operation.
    #[error("{context}: {cause}")]
    Core {
        /// What was being done.
        context: String,
        /// The core's error.
        cause: lense_core::Error,
    },
    /// A classifier of the comparison failed to train or predict.
    #[error("classifier {classifier} on {representation}: {message}")]
    Classifier {
        /// The classifier.
        classifier: String,
        /// The representation.
        representation: String,
        /// The library's message.
        message: String,
    },
    /// A representation could not be built or used.
    #[error(transparent)]
    Representation(#[from] crate::representation::RepresentationError),
    /// Writing a result file failed.
    #[error("{path}: {message}")]
    Output {
        /// The file.
        path: std::path::PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// One object view as the evaluations see it: its feature vector for each representation of
/// the [`FeatureSet`], in the set's representation order.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureView {
    /// One vector per representation.
    pub features: Vec<Vec<f32>>,
}

/// Labelled views with precomputed features: the input of every evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureSet {
    representations: Vec<String>,
    categories: Vec<String>,
    views: Vec<Vec<FeatureView>>,
}

impl FeatureSet {
    /// A set of `views[c]` for each category `categories[c]`, each view holding one vector per
    /// name in `representations`. Fails when the lengths disagree, or when a representation's
    /// vectors do not all have the same, non-zero dimension.
    pub fn new(
        representations: Vec<String>,
        categories: Vec<String>,
        views: Vec<Vec<FeatureView>>,
    ) -> Result<Self, EvalError> {
        if categories.len() != views.len() {
            return Err(EvalError::Data(format!(
                "{} category names for {} view lists",
                categories.len(),
                views.len()
            )));
        }
        let mut dims: Vec<Option<usize>> = vec![None; representations.len()];
        for (c, list) in views.iter().enumerate() {
            for (v, view) in list.iter().enumerate() {
                if view.features.len() != representations.len() {
                    return Err(EvalError::Data(format!(
                        "view {v} of `{}` has {} feature vectors, expected {}",
                        categories[c],
                        view.features.len(),
                        representations.len()
                    )));
                }
                for (r, f) in view.features.iter().enumerate() {
                    let dim = *dims[r].get_or_insert(f.len());
                    if f.len() != dim || dim == 0 {
                        return Err(EvalError::Data(format!(
                            "view {v} of `{}`: {} vector of length {}, expected {dim} (non-zero)",
                            categories[c],
                            representations[r],
                            f.len()
                        )));
                    }
                }
            }
        }
        Ok(FeatureSet {
            representations,
            categories,
            views,
        })
    }

    /// Representation names, in feature order.
    pub fn representations(&self) -> &[String] {
        &self.representations
    }

    /// Category names.
    pub fn categories(&self) -> &[String] {
        &self.categories
    }

    /// The views of category `c`.
    pub fn views(&self, c: usize) -> &[FeatureView] {
        self.views.get(c).map_or(&[], Vec::as_slice)
    }

    /// Number of views over all categories.
    pub fn len(&self) -> usize {
        self.views.iter().map(Vec::len).sum()
    }

    /// True when there is no view at all.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every view as (category, index within the category), category by category.
    pub fn items(&self) -> Vec<(usize, usize)> {
        let per = self.views.iter().enumerate();
        per.flat_map(|(c, list)| (0..list.len()).map(move |v| (c, v)))
            .collect()
    }

    /// The view (category `c`, index `v`).
    pub fn view(&self, (c, v): (usize, usize)) -> Option<&FeatureView> {
        self.views.get(c)?.get(v)
    }

    /// The index of representation `name`.
    pub fn representation_index(&self, name: &str) -> Option<usize> {
        self.representations.iter().position(|r| r == name)
    }

    /// Dimension of representation `r` (0 when the set has no view).
    pub fn dim(&self, r: usize) -> usize {
        let first = self.views.iter().flatten().next();
        first.and_then(|v| v.features.get(r)).map_or(0, Vec::len)
    }

    /// The set restricted to the categories `keep` (in that order).
    pub fn subset(&self, keep: &[usize]) -> FeatureSet {
        let pick = |c: &usize| {
            (
                self.categories.get(*c).cloned(),
                self.views.get(*c).cloned(),
            )
        };
        let (categories, views) = keep
            .iter()
            .map(pick)
            .filter_map(|(n, v)| Some((n?, v?)))
            .unzip();
        FeatureSet {
            representations: self.representations.clone(),
            categories,
            views,
        }
    }

    /// True when `other` has the same categories, representations and view counts, so that
    /// its views can stand in for this set's views (e.g. perturbed test views).
    pub fn same_shape(&self, other: &FeatureSet) -> bool {
        self.representations == other.representations
            && self.categories == other.categories
            && self
                .views
                .iter()
                .map(Vec::len)
                .eq(other.views.iter().map(Vec::len))
    }
}

/// A [`Representation`] over [`FeatureView`]s that hands out the precomputed vector of one
/// representation: the agent "describes" a view by copying its cached features.
#[derive(Debug, Clone)]
pub struct CachedFeatures {
    name: String,
    index: usize,
    dim: usize,
}

impl Representation<FeatureView> for CachedFeatures {
    type Error = lense_core::Error;
    fn name(&self) -> &str {
        &self.name
    }
    fn dim(&self) -> usize {
        self.dim
    }
    fn describe(&mut self, view: &FeatureView, out: &mut [f32]) -> Result<(), lense_core::Error> {
        let features = view
            .features
            .get(self.index)
            .ok_or(lense_core::Error::InvalidParameter(
                "view lacks this representation",
            ))?;
        if features.len() != out.len() {
            return Err(lense_core::Error::DimensionMismatch {
                expected: out.len(),
                got: features.len(),
            });
        }
        out.copy_from_slice(features);
        Ok(())
    }
}

/// A learner of the evaluations: precomputed features over a Vec memory.
pub type FeatureLearner = HostLearner<CachedFeatures>;

/// An empty agent for `method` over the representations of `set`: one learner per member,
/// each with its own distance and k.
pub fn build_agent(
    set: &FeatureSet,
    method: &Method,
) -> Result<HostAgent<FeatureView, FeatureLearner>, EvalError> {
    let mut members: Vec<FeatureLearner> = Vec::new();
    for member in &method.members {
        let index = set
            .representation_index(&member.representation)
            .ok_or_else(|| EvalError::UnknownRepresentation {
                method: method.name(),
                name: member.representation.clone(),
                available: set.representations.join(", "),
            })?;
        let dim = set.dim(index);
        let repr = CachedFeatures {
            name: member.representation.clone(),
            index,
            dim,
        };
        let core = |cause| EvalError::Core {
            context: format!("method {}", method.name()),
            cause,
        };
        let memory = VecMemory::quantized(dim, member.quantization);
        let learner = HostLearner::new(repr, memory, member.knn(), vec![0.0; dim]).map_err(core)?;
        members.push(learner);
    }
    let config = AgentConfig {
        fusion: method.fusion,
        ..AgentConfig::default()
    };
    HostAgent::new(HostMembers(members), config).map_err(|cause| EvalError::Core {
        context: format!("method {}", method.name()),
        cause,
    })
}

/// What makes an evaluation's figures misleading without failing it, one sentence each:
/// a single category (every answer is right, ACA 1.0 says nothing), categories with a
/// single view (no fold can both teach and test them), and cloud files the dataset layout
/// skipped (`ignored_files`, e.g. misnamed views). `views[c]` counts the views of
/// `categories[c]` that will be evaluated.
pub fn data_warnings(categories: &[String], views: &[usize], ignored_files: usize) -> Vec<String> {
    let mut warnings = Vec::new();
    if let [only] = categories {
        warnings.push(format!(
            "only one category (`{only}`): every answer is right, so accuracies of 1.0 say \
             nothing about recognition"
        ));
    }
    let single: Vec<&str> = categories
        .iter()
        .zip(views)
        .filter(|&(_, &n)| n == 1)
        .map(|(c, _)| c.as_str())
        .collect();
    if !single.is_empty() {
        let shown: Vec<&str> = single.iter().take(5).copied().collect();
        let more = single.len() - shown.len();
        warnings.push(format!(
            "{} {} a single view ({}{}): it cannot be both taught and tested",
            single.len(),
            if single.len() == 1 {
                "category has"
            } else {
                "categories have"
            },
            shown.join(", "),
            if more > 0 {
                format!(", and {more} more")
            } else {
                String::new()
            }
        ));
    }
    if ignored_files > 0 {
        warnings.push(format!(
            "{ignored_files} point-cloud {} the dataset layout were skipped \
             (`lense dataset info` lists the layout)",
            if ignored_files == 1 {
                "file outside"
            } else {
                "files outside"
            }
        ));
    }
    warnings
}

/// A seeded random generator for the evaluations (one seed, one sequence, on every platform).
pub(crate) fn rng(seed: u64) -> rand::rngs::Xoshiro256PlusPlus {
    rand::SeedableRng::seed_from_u64(seed)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn misleading_data_are_warned_about() {
        let names = |n: &[&str]| n.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert!(data_warnings(&names(&["a", "b"]), &[3, 4], 0).is_empty());
        let one = data_warnings(&names(&["mug"]), &[5], 0);
        assert_eq!(one.len(), 1);
        assert!(one[0].contains("only one category (`mug`)"), "{one:?}");
        let single = data_warnings(&names(&["a", "b", "c"]), &[1, 4, 1], 2);
        assert_eq!(single.len(), 2, "{single:?}");
        assert!(
            single[0].starts_with("2 categories have a single view (a, c)"),
            "{single:?}"
        );
        assert!(
            single[1].starts_with("2 point-cloud files outside"),
            "{single:?}"
        );
    }

    /// A set of 1-d "features" `value` per view: categories far apart on a line.
    pub(crate) fn line_set(per_category: &[&[f32]]) -> FeatureSet {
        let views = per_category
            .iter()
            .map(|vs| {
                vs.iter()
                    .map(|&x| FeatureView {
                        features: vec![vec![x, 1.0]],
                    })
                    .collect()
            })
            .collect();
        let names = (0..per_category.len()).map(|c| format!("c{c}")).collect();
        FeatureSet::new(vec!["line".into()], names, views).unwrap()
    }

    #[test]
    fn feature_set_checks_shape() {
        let ok = line_set(&[&[0.0, 0.1], &[5.0]]);
        assert_eq!(
            (ok.len(), ok.dim(0), ok.items()),
            (3, 2, vec![(0, 0), (0, 1), (1, 0)])
        );
        let ragged = vec![vec![
            FeatureView {
                features: vec![vec![1.0, 2.0]],
            },
            FeatureView {
                features: vec![vec![1.0]],
            },
        ]];
        assert!(FeatureSet::new(vec!["r".into()], vec!["a".into()], ragged).is_err());
        let missing = vec![vec![FeatureView { features: vec![] }]];
        assert!(FeatureSet::new(vec!["r".into()], vec!["a".into()], missing).is_err());
        assert!(FeatureSet::new(vec!["r".into()], vec![], vec![vec![]]).is_err());
        let sub = ok.subset(&[1]);
        assert_eq!((sub.categories(), sub.len()), (&["c1".to_string()][..], 1));
        assert!(!ok.same_shape(&sub));
    }

    #[test]
    fn agent_uses_cached_features() {
        let set = line_set(&[&[0.0, 0.1, 0.2], &[5.0, 5.1, 5.2]]);
        let method: Method = "line:manhattan:3".parse().unwrap();
        let mut agent = build_agent(&set, &method).unwrap();
        let refs = |c: usize| set.views(c).iter().collect::<Vec<_>>();
        agent.teach("c0", &refs(0)).unwrap();
        agent.teach("c1", &refs(1)).unwrap();
        let query = FeatureView {
            features: vec![vec![4.0, 1.0]],
        };
        let label = agent.ask(&query).unwrap().verdict.label.unwrap();
        assert_eq!(agent.labels().name(label), Some("c1"));
        let wrong: Method = "good".parse().unwrap();
        assert!(matches!(
            build_agent(&set, &wrong),
            Err(EvalError::UnknownRepresentation { .. })
        ));
    }
}
