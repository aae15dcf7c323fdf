//! Robustness (paper §4.4): the same k-fold cross-validation, with the training views as
//! they are and the test views perturbed (Gaussian noise σ = 1…10 mm, or voxel downsampling
//! 1…10 mm). The caller computes the perturbed views' features, one [`FeatureSet`] per level;
//! this module gives one accuracy curve per method.

use super::{
    EvalError, FeatureSet, NoProgress, Progress,
    data::EvalData,
    features::{self, OnFailure},
    method::Method,
    offline::OfflineConfig,
    offline_plan::{OfflinePlan, run_whole},
};
use crate::{deep::EmbeddingCache, io::PointCloud, perturb};
use serde::Serialize;

/// How the test views are perturbed (paper §4.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Perturbation {
    /// Gaussian noise of standard deviation σ on every coordinate.
    Noise,
    /// PCL `VoxelGrid` downsampling with a cubic leaf.
    Downsampling,
}

impl Perturbation {
    /// `cloud` perturbed at `metres` (σ or leaf); `seed` draws the noise.
    pub fn apply(
        self,
        cloud: &PointCloud,
        metres: f32,
        seed: u64,
    ) -> Result<PointCloud, EvalError> {
        let result = match self {
            Perturbation::Noise => perturb::gaussian_noise(cloud, metres, seed),
            Perturbation::Downsampling => perturb::voxel_downsample(cloud, metres),
        };
        result.map_err(|e| EvalError::Data(e.to_string()))
    }
}

/// The views of `clean` (the ones kept of `data`) perturbed at `mm` millimetres, with their
/// features, and how many of them have no features: those are zero-filled, so that the set
/// stays aligned with the clean one (such a view is then almost surely misrecognised, as the
/// robot would misrecognise it). View `v` of category `c` is perturbed with a seed derived
/// from `seed`, `c`, `v` and `mm`, so every level and method sees the same noise. With a
/// `cache`, features computed before (by any shard) are read from it.
pub fn perturbed_set(
    data: &EvalData,
    clean: &features::Computed,
    kind: Perturbation,
    mm: f64,
    seed: u64,
    cache: Option<&EmbeddingCache>,
) -> Result<(FeatureSet, usize), EvalError> {
    let metres = (mm / 1000.0) as f32;
    let mut clouds: Vec<Vec<PointCloud>> = Vec::new();
    for (c, kept) in clean.kept.iter().enumerate() {
        let mut list = Vec::new();
        for &v in kept {
            let cloud = data
                .clouds
                .get(c)
                .and_then(|views| views.get(v))
                .ok_or_else(|| EvalError::Data(format!("view {v} of category {c} is missing")))?;
            let view_seed = seed ^ ((c as u64) << 40) ^ ((v as u64) << 20) ^ mm.to_bits();
            list.push(kind.apply(cloud, metres, view_seed)?);
        }
        clouds.push(list);
    }
    let computed = features::compute(
        &data.categories,
        &clouds,
        &data.representations,
        OnFailure::Zero,
        cache,
        &NoProgress,
    )?;
    Ok((computed.set, computed.failures))
}

/// One point of a curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurvePoint {
    /// Perturbation level (e.g. σ or voxel size in mm; 0 = unperturbed).
    pub level: f64,
    /// Average class accuracy.
    pub aca: f64,
    /// Instance accuracy.
    pub instance_accuracy: f64,
}

/// The accuracy of one method against the perturbation level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Curve {
    /// The method's canonical name.
    pub method: String,
    /// Points in the order of the levels given, the unperturbed one first.
    pub points: Vec<CurvePoint>,
}

/// Cross-validates every method on `clean` (level 0) and on each `(level, test views)`;
/// each perturbed set must hold the same views as `clean`, in the same order.
pub fn run(
    clean: &FeatureSet,
    levels: &[(f64, FeatureSet)],
    methods: &[Method],
    config: &OfflineConfig,
    progress: &dyn Progress,
) -> Result<Vec<Curve>, EvalError> {
    let mut plan = OfflinePlan::new(*config, clean.categories().to_vec(), methods);
    plan.plain = false;
    plan.noise = levels.iter().map(|(level, _)| *level).collect();
    let given = |_: Perturbation, level: f64| {
        levels
            .iter()
            .find(|(l, _)| *l == level)
            .map(|(_, set)| set.clone())
            .ok_or_else(|| EvalError::Data(format!("no test views at level {level}")))
    };
    Ok(run_whole(&plan, clean, methods, &given, progress)?.noise)
}
