//! Offline evaluation (paper §4.3, `../shared/spec/protocol.md` §5): stratified k-fold
//! cross-validation; in each fold the agent is taught every training view and asked every
//! test view, giving a confusion matrix, average class accuracy and instance accuracy. Also
//! the paper's distance-function comparison and its scalability experiment (§4.3.3).

use super::{
    EvalError, FeatureSet, Progress, build_agent,
    method::Method,
    metrics::Confusion,
    offline_plan::{OfflinePlan, run_whole, unperturbed},
    vote_analysis::VoteAnalysis,
};
use lense_core::learning::distance::Distance;
use rand::seq::SliceRandom;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Cross-validation settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct OfflineConfig {
    /// Number of folds (paper: 10).
    pub folds: usize,
    /// Seed of the fold assignment.
    pub seed: u64,
}

impl Default for OfflineConfig {
    fn default() -> Self {
        OfflineConfig { folds: 10, seed: 0 }
    }
}

/// The result of one method's cross-validation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OfflineResult {
    /// The method's canonical name.
    pub method: String,
    /// Average class accuracy over the pooled test predictions of all folds.
    pub aca: f64,
    /// Instance accuracy over the same predictions.
    pub instance_accuracy: f64,
    /// Time to teach and test all folds, summed over folds (seconds of one core).
    pub seconds: f64,
    /// Pooled confusion matrix (rows: true category, in the set's order).
    pub confusion: Confusion,
    /// What the members said (one member: the method itself).
    pub votes: VoteAnalysis,
}

/// The fold (0..k) of every view of `set`, in [`FeatureSet::items`] order. Stratified: each
/// category's views are shuffled and dealt to the folds in turn, each category starting
/// where the previous one stopped, so that every fold holds about 1/k of every category and
/// the fold sizes differ by at most one.
pub fn stratified_folds(set: &FeatureSet, k: usize, seed: u64) -> Result<Vec<usize>, EvalError> {
    if k < 2 || k > set.len() {
        return Err(EvalError::Data(format!(
            "{k}-fold cross-validation needs 2 ≤ k ≤ {} (the number of views)",
            set.len()
        )));
    }
    let mut rng = super::rng(seed);
    let mut folds = Vec::with_capacity(set.len());
    let mut next = 0usize;
    for c in 0..set.categories().len() {
        let count = set.views(c).len();
        let mut slots: Vec<usize> = (0..count).map(|j| (next + j) % k).collect();
        slots.shuffle(&mut rng);
        next = (next + count) % k;
        folds.extend(slots);
    }
    Ok(folds)
}

/// What one fold of one cross-validation gave: the unit of a sharded offline evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FoldOutcome {
    /// The fold's test predictions.
    pub confusion: Confusion,
    /// What the members said (empty for the library classifiers).
    pub votes: VoteAnalysis,
    /// Seconds to teach and test the fold (one core).
    pub seconds: f64,
}

/// The folds' outcomes pooled: the confusion matrices and vote counts added, the seconds
/// summed. `categories` sizes the matrix when there is no fold.
pub fn pool(categories: usize, folds: &[FoldOutcome]) -> FoldOutcome {
    let mut pooled = FoldOutcome {
        confusion: Confusion::new(categories),
        votes: folds.first().map_or_else(VoteAnalysis::default, |f| {
            VoteAnalysis::new(f.votes.member_right.len())
        }),
        seconds: 0.0,
    };
    for f in folds {
        pooled.confusion.merge(&f.confusion);
        pooled.votes.merge(&f.votes);
        pooled.seconds += f.seconds;
    }
    pooled
}

impl FoldOutcome {
    /// The cross-validation result of `method` (its canonical name) from its pooled folds.
    pub fn result(self, method: String) -> OfflineResult {
        OfflineResult {
            method,
            aca: self.confusion.average_class_accuracy(),
            instance_accuracy: self.confusion.instance_accuracy(),
            seconds: self.seconds,
            confusion: self.confusion,
            votes: self.votes,
        }
    }
}

/// Cross-validates `method`: trained on `train`'s views outside each fold, tested on the
/// fold's views taken from `test` (the same views perturbed, for robustness) or from `train`.
pub fn evaluate(
    train: &FeatureSet,
    test: Option<&FeatureSet>,
    method: &Method,
    config: &OfflineConfig,
    progress: &dyn Progress,
) -> Result<OfflineResult, EvalError> {
    let folds = stratified_folds(train, config.folds, config.seed)?;
    let per_fold: Vec<FoldOutcome> = (0..config.folds)
        .into_par_iter()
        .map(|fold| {
            let result = fold_outcome(train, test, method, &folds, fold);
            progress.advance(1);
            result
        })
        .collect::<Result<_, _>>()?;
    Ok(pool(train.categories().len(), &per_fold).result(method.name()))
}

/// Fold `fold` of the cross-validation of `method` with the fold assignment `folds`
/// ([`stratified_folds`] of `train`): taught `train`'s views outside the fold, asked the
/// fold's views of `test` (default `train`).
pub fn fold_outcome(
    train: &FeatureSet,
    test: Option<&FeatureSet>,
    method: &Method,
    folds: &[usize],
    fold: usize,
) -> Result<FoldOutcome, EvalError> {
    let test = test.unwrap_or(train);
    if !train.same_shape(test) {
        return Err(EvalError::Data(
            "test features do not match the training views".into(),
        ));
    }
    let items = train.items();
    let start = Instant::now();
    let core = |cause| EvalError::Core {
        context: format!("{method}, fold {fold}"),
        cause,
    };
    let mut agent = build_agent(train, method)?;
    let mut to_category = Vec::new();
    for (c, name) in train.categories().iter().enumerate() {
        let views: Vec<_> = items
            .iter()
            .zip(folds)
            .filter(|&(&(ic, _), &f)| ic == c && f != fold)
            .filter_map(|(&item, _)| train.view(item))
            .collect();
        if !views.is_empty() {
            let id = agent.teach(name, &views).map_err(core)?;
            to_category.resize(to_category.len().max(usize::from(id.0) + 1), None);
            to_category[usize::from(id.0)] = Some(c);
        }
    }
    let mut confusion = Confusion::new(train.categories().len());
    let mut votes = VoteAnalysis::new(method.members.len());
    let category =
        |id: lense_core::CategoryId| to_category.get(usize::from(id.0)).copied().flatten();
    for (&item, _) in items.iter().zip(folds).filter(|&(_, &f)| f == fold) {
        let Some(view) = test.view(item) else {
            continue;
        };
        let recognition = agent.ask(view).map_err(core)?;
        let predicted = recognition.verdict.label.and_then(category);
        confusion.add(item.0, predicted);
        let members_right: Vec<bool> = recognition
            .answers
            .iter()
            .map(|a| a.candidate.and_then(category) == Some(item.0))
            .collect();
        votes.add(predicted == Some(item.0), &members_right);
    }
    Ok(FoldOutcome {
        confusion,
        votes,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Cross-validates every method on `set`.
pub fn run(
    set: &FeatureSet,
    methods: &[Method],
    config: &OfflineConfig,
    progress: &dyn Progress,
) -> Result<Vec<OfflineResult>, EvalError> {
    let plan = OfflinePlan::new(*config, set.categories().to_vec(), methods);
    let report = run_whole(&plan, set, methods, &unperturbed, progress)?;
    Ok(report.methods)
}

/// One cell of the distance sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepResult {
    /// The method as given (its members' distances replaced).
    pub method: String,
    /// The distance every member used.
    pub distance: &'static str,
    /// The cross-validation result.
    pub result: OfflineResult,
}

/// The paper's distance-function comparison (Fig. "different distance functions"): every
/// method with every member using each of `distances` in turn.
pub fn distance_sweep(
    set: &FeatureSet,
    methods: &[Method],
    distances: &[Distance],
    config: &OfflineConfig,
    progress: &dyn Progress,
) -> Result<Vec<SweepResult>, EvalError> {
    let mut plan = OfflinePlan::new(*config, set.categories().to_vec(), methods)
        .with_sweep(methods, distances);
    plan.plain = false;
    let report = run_whole(&plan, set, methods, &unperturbed, progress)?;
    Ok(report.distance_sweep)
}

/// The results on one subset of categories.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SubsetResults {
    /// Number of categories in the subset.
    pub categories: usize,
    /// Their names.
    pub names: Vec<String>,
    /// One result per method.
    pub results: Vec<OfflineResult>,
}

/// The order in which [`scalability`] takes the `categories` categories: shuffled once with
/// `seed`, each subset of size s is the first s.
pub fn subset_order(categories: usize, seed: u64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..categories).collect();
    order.shuffle(&mut super::rng(seed));
    order
}

/// Scalability (paper §4.3.3): cross-validation on random subsets of `sizes` categories.
/// The categories are shuffled once with the seed ([`subset_order`]) and each subset takes
/// the first `size`, so smaller subsets are nested in larger ones.
pub fn scalability(
    set: &FeatureSet,
    methods: &[Method],
    sizes: &[usize],
    config: &OfflineConfig,
    progress: &dyn Progress,
) -> Result<Vec<SubsetResults>, EvalError> {
    let mut plan = OfflinePlan::new(*config, set.categories().to_vec(), methods);
    plan.plain = false;
    plan.subsets = sizes.to_vec();
    let report = run_whole(&plan, set, methods, &unperturbed, progress)?;
    Ok(report.scalability)
}
