//! `eval offline` as units and their aggregation: every cross-validation the command runs
//! (each method; with the distance sweep each method with each distance; each category
//! subset × method; each classifier × representation; each perturbation level × method) is
//! a *job*, and each fold of a job is one unit ([`super::shard`]). [`OfflinePlan::compute`]
//! computes the units of one shard, [`OfflinePlan::aggregate`] turns all of them into the
//! [`OfflineReport`] — the same code for a single run and a merge of shards.

use super::{
    EvalError, FeatureSet, Progress,
    classifiers::{self, Classifier, ClassifierResult},
    method::Method,
    offline::{self, FoldOutcome, OfflineConfig, SubsetResults, SweepResult, stratified_folds},
    plot::PlotFormat,
    report::{OfflineReport, Provenance},
    robustness::{Curve, CurvePoint, Perturbation},
    shard::{self, Outcomes, Shard},
};
use lense_core::learning::{distance::Distance, ensemble::Fusion, unknown::UnknownThreshold};
use serde::{Deserialize, Serialize};

/// Everything that defines the units of an offline evaluation; what its shards must agree
/// on, and all a merge needs besides the outcomes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OfflinePlan {
    /// Folds and seed.
    pub config: OfflineConfig,
    /// The category names of the evaluated set, in its order.
    pub categories: Vec<String>,
    /// The methods' canonical names, in the order given.
    pub methods: Vec<String>,
    /// Whether the methods are cross-validated as they are (the report's `methods`); the
    /// library's single experiments ([`offline::distance_sweep`], ...) leave it out.
    pub plain: bool,
    /// The distances of the distance sweep (none: no sweep).
    pub distances: Vec<String>,
    /// `methods × distances`, method-major: each method with its members' distances replaced.
    pub sweep: Vec<String>,
    /// Sizes of the category subsets (scalability).
    pub subsets: Vec<usize>,
    /// The representations the classifiers are compared on.
    pub representations: Vec<String>,
    /// The classifiers compared (none: no comparison).
    pub classifiers: Vec<Classifier>,
    /// The distance of the comparison's k-NN.
    pub knn_distance: String,
    /// Gaussian noise levels σ, mm (none: no noise curve).
    pub noise: Vec<f64>,
    /// Voxel sizes of the downsampling, mm (none: no downsampling curve).
    pub downsampling: Vec<f64>,
}

/// One cross-validation of the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Job {
    /// Method `m` on the set.
    Method(usize),
    /// Cell `i` of the sweep (`plan.sweep[i]`), distance `d`.
    Sweep(usize, usize),
    /// Subset `s`, method `m`.
    Subset(usize, usize),
    /// Representation `r`, classifier `c`.
    Classifier(usize, usize),
    /// Method `m` tested at level `l` of a perturbation (0: unperturbed, else level l − 1).
    Curve(Perturbation, usize, usize),
}

/// What the perturbed test views of a level are: `(kind, mm) -> features`, the views in the
/// clean set's order.
pub type Perturber<'a> = dyn Fn(Perturbation, f64) -> Result<FeatureSet, EvalError> + Sync + 'a;

impl OfflinePlan {
    /// The plain cross-validation of `methods` on the categories `categories`; the other
    /// experiments are added by setting the fields (see [`OfflinePlan::with_sweep`]).
    pub fn new(config: OfflineConfig, categories: Vec<String>, methods: &[Method]) -> Self {
        OfflinePlan {
            config,
            categories,
            methods: methods.iter().map(Method::name).collect(),
            plain: true,
            distances: Vec::new(),
            sweep: Vec::new(),
            subsets: Vec::new(),
            representations: Vec::new(),
            classifiers: Vec::new(),
            knn_distance: Distance::Motyka.name().into(),
            noise: Vec::new(),
            downsampling: Vec::new(),
        }
    }

    /// The plan with the distance sweep of `methods` (the plan's methods) over `distances`.
    pub fn with_sweep(mut self, methods: &[Method], distances: &[Distance]) -> Self {
        self.distances = distances.iter().map(|d| d.name().to_string()).collect();
        self.sweep = methods
            .iter()
            .flat_map(|m| distances.iter().map(|&d| m.with_distance(d).name()))
            .collect();
        self
    }

    fn jobs(&self) -> Vec<Job> {
        let m = self.methods.len();
        let plain = if self.plain { m } else { 0 };
        let mut jobs: Vec<Job> = (0..plain).map(Job::Method).collect();
        let d = self.distances.len();
        jobs.extend((0..m * d).map(|i| Job::Sweep(i, i % d.max(1))));
        for s in 0..self.subsets.len() {
            jobs.extend((0..m).map(|m| Job::Subset(s, m)));
        }
        for r in 0..self.representations.len() {
            jobs.extend((0..self.classifiers.len()).map(|c| Job::Classifier(r, c)));
        }
        for (kind, levels) in self.curves() {
            if !levels.is_empty() {
                for m in 0..m {
                    jobs.extend((0..=levels.len()).map(|l| Job::Curve(kind, l, m)));
                }
            }
        }
        jobs
    }

    fn curves(&self) -> [(Perturbation, &[f64]); 2] {
        [
            (Perturbation::Noise, &self.noise),
            (Perturbation::Downsampling, &self.downsampling),
        ]
    }

    /// Units of the whole evaluation: jobs × folds.
    pub fn units(&self) -> usize {
        self.jobs().len() * self.config.folds
    }

    /// Computes the units of `shard` on `set` with `methods` (the plan's methods, as
    /// parsed); `perturbed` gives the test views of a perturbation level, asked only for the
    /// levels the shard needs.
    pub fn compute(
        &self,
        set: &FeatureSet,
        methods: &[Method],
        perturbed: &Perturber<'_>,
        shard: Shard,
        progress: &dyn Progress,
    ) -> Result<Vec<(usize, serde_json::Value)>, EvalError> {
        let names: Vec<String> = methods.iter().map(Method::name).collect();
        if names != self.methods || set.categories() != self.categories {
            return Err(EvalError::Data(
                "the methods or categories differ from the plan's".into(),
            ));
        }
        let k = self.config.folds;
        let seed = self.config.seed;
        let jobs = self.jobs();
        let folds = stratified_folds(set, k, seed)?;
        let order = offline::subset_order(set.categories().len(), seed);
        let subsets = self
            .subsets
            .iter()
            .map(|&size| {
                if size < 2 || size > order.len() {
                    return Err(EvalError::Data(format!(
                        "a subset of {size} categories is impossible: the set has {}",
                        order.len()
                    )));
                }
                let subset = set.subset(&order[..size]);
                let folds = stratified_folds(&subset, k, seed)?;
                Ok((subset, folds))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let representations = self
            .representations
            .iter()
            .map(|name| {
                set.representation_index(name)
                    .ok_or_else(|| EvalError::UnknownRepresentation {
                        method: "classifier comparison".into(),
                        name: name.clone(),
                        available: set.representations().join(", "),
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let knn_distance = Distance::from_name(&self.knn_distance)
            .ok_or_else(|| EvalError::Data(format!("unknown distance `{}`", self.knn_distance)))?;
        let distances = self
            .distances
            .iter()
            .map(|d| {
                Distance::from_name(d)
                    .ok_or_else(|| EvalError::Data(format!("unknown distance `{d}`")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let owns_job = |j: usize| (0..k).any(|f| shard.owns(j * k + f));
        let mut levels: Vec<(Perturbation, usize, FeatureSet)> = Vec::new();
        for (kind, list) in self.curves() {
            for (i, &mm) in list.iter().enumerate() {
                let needed = jobs.iter().enumerate().any(|(j, job)| {
                    matches!(job, Job::Curve(kk, l, _) if *kk == kind && *l == i + 1) && owns_job(j)
                });
                if needed {
                    levels.push((kind, i + 1, perturbed(kind, mm)?));
                }
            }
        }
        shard::compute(jobs.len() * k, shard, progress, |unit| {
            let fold = unit % k;
            match jobs[unit / k] {
                Job::Method(m) => offline::fold_outcome(set, None, &methods[m], &folds, fold),
                Job::Sweep(i, d) => {
                    let method = methods[i / distances.len()].with_distance(distances[d]);
                    offline::fold_outcome(set, None, &method, &folds, fold)
                }
                Job::Subset(s, m) => {
                    let (subset, folds) = &subsets[s];
                    offline::fold_outcome(subset, None, &methods[m], folds, fold)
                }
                Job::Classifier(r, c) => match self.classifiers[c] {
                    Classifier::Knn => {
                        let method = knn(&self.representations[r], knn_distance);
                        offline::fold_outcome(set, None, &method, &folds, fold)
                    }
                    other => {
                        classifiers::fold_outcome(set, representations[r], other, &folds, fold)
                    }
                },
                Job::Curve(_, 0, m) => offline::fold_outcome(set, None, &methods[m], &folds, fold),
                Job::Curve(kind, l, m) => {
                    let test = levels
                        .iter()
                        .find(|(k, i, _)| *k == kind && *i == l)
                        .map(|(_, _, s)| s)
                        .ok_or_else(|| {
                            EvalError::Data(format!("{kind:?} level {l} was not computed"))
                        })?;
                    offline::fold_outcome(set, Some(test), &methods[m], &folds, fold)
                }
            }
        })
    }

    /// The report of all units' `outcomes`, with `provenance` and `plots`.
    pub fn aggregate(
        &self,
        outcomes: &Outcomes,
        provenance: Provenance,
        plots: PlotFormat,
    ) -> Result<OfflineReport, EvalError> {
        let k = self.config.folds;
        let n = self.categories.len();
        let order = offline::subset_order(n, self.config.seed);
        let mut report = OfflineReport {
            config: self.config,
            plots,
            provenance,
            categories: self.categories.clone(),
            ..OfflineReport::default()
        };
        let mut subsets: Vec<SubsetResults> = self
            .subsets
            .iter()
            .map(|&size| SubsetResults {
                categories: size,
                names: order
                    .iter()
                    .take(size)
                    .map(|&c| self.categories[c].clone())
                    .collect(),
                results: Vec::new(),
            })
            .collect();
        let mut curves: [Vec<Curve>; 2] = [Vec::new(), Vec::new()];
        for (j, job) in self.jobs().into_iter().enumerate() {
            let categories = match job {
                Job::Subset(s, _) => self.subsets[s],
                _ => n,
            };
            let folds = (0..k)
                .map(|f| outcomes.get::<FoldOutcome>(j * k + f))
                .collect::<Result<Vec<_>, _>>()?;
            let pooled = offline::pool(categories, &folds);
            match job {
                Job::Method(m) => report.methods.push(pooled.result(self.methods[m].clone())),
                Job::Sweep(i, d) => {
                    let distance = Distance::from_name(&self.distances[d]).ok_or_else(|| {
                        EvalError::Data(format!("unknown distance `{}`", self.distances[d]))
                    })?;
                    report.distance_sweep.push(SweepResult {
                        method: self.methods[i / self.distances.len()].clone(),
                        distance: distance.name(),
                        result: pooled.result(self.sweep[i].clone()),
                    });
                }
                Job::Subset(s, m) => subsets[s]
                    .results
                    .push(pooled.result(self.methods[m].clone())),
                Job::Classifier(r, c) => {
                    let result = pooled.result(String::new());
                    report.classifiers.push(ClassifierResult {
                        classifier: self.classifiers[c],
                        representation: self.representations[r].clone(),
                        aca: result.aca,
                        instance_accuracy: result.instance_accuracy,
                        seconds: result.seconds,
                    });
                }
                Job::Curve(kind, l, m) => {
                    let list = &mut curves[usize::from(kind == Perturbation::Downsampling)];
                    if l == 0 {
                        list.push(Curve {
                            method: self.methods[m].clone(),
                            points: Vec::new(),
                        });
                    }
                    let level = match kind {
                        Perturbation::Noise => &self.noise,
                        Perturbation::Downsampling => &self.downsampling,
                    };
                    let result = pooled.result(String::new());
                    if let Some(curve) = list.last_mut() {
                        curve.points.push(CurvePoint {
                            level: if l == 0 { 0.0 } else { level[l - 1] },
                            aca: result.aca,
                            instance_accuracy: result.instance_accuracy,
                        });
                    }
                }
            }
        }
        report.scalability = subsets;
        let [noise, downsampling] = curves;
        report.noise = noise;
        report.downsampling = downsampling;
        Ok(report)
    }
}

/// Computes every unit of `plan` on `set` and aggregates them: the plan run as one shard,
/// with `perturbed` giving the test views of its perturbation levels.
pub fn run_whole(
    plan: &OfflinePlan,
    set: &FeatureSet,
    methods: &[Method],
    perturbed: &Perturber<'_>,
    progress: &dyn Progress,
) -> Result<OfflineReport, EvalError> {
    let outcomes = plan.compute(set, methods, perturbed, Shard::WHOLE, progress)?;
    let outcomes = Outcomes::complete(plan.units(), outcomes)?;
    plan.aggregate(&outcomes, Provenance::default(), PlotFormat::default())
}

/// A [`Perturber`] for plans without perturbation levels.
pub fn unperturbed(kind: Perturbation, mm: f64) -> Result<FeatureSet, EvalError> {
    Err(EvalError::Data(format!(
        "no test views perturbed by {kind:?} at {mm} mm were given"
    )))
}

/// The comparison's k-NN on one representation: k = 3, no unknown threshold, full
/// precision.
fn knn(representation: &str, distance: Distance) -> Method {
    Method {
        members: vec![super::method::MemberSpec {
            representation: representation.to_string(),
            distance,
            k: 3,
            unknown: UnknownThreshold::Off,
            quantization: lense_core::Quantization::Off,
        }],
        fusion: Fusion::Vote,
    }
}
