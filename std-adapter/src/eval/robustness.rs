//! Robustness (paper §4.4): the same k-fold cross-validation, with the training views as
//! they are and the test views perturbed (Gaussian noise σ = 1…10 mm, or voxel downsampling
//! 1…10 mm). The caller computes the perturbed views' features, one [`FeatureSet`] per level;
//! this module gives one accuracy curve per method.

use super::{
    EvalError, FeatureSet, Progress,
    method::Method,
    offline::{self, OfflineConfig},
};
use serde::Serialize;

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
    methods
        .iter()
        .map(|method| {
            let tests =
                std::iter::once((0.0, None)).chain(levels.iter().map(|(l, s)| (*l, Some(s))));
            let points = tests
                .map(|(level, test)| {
                    let r = offline::evaluate(clean, test, method, config, progress)?;
                    Ok(CurvePoint {
                        level,
                        aca: r.aca,
                        instance_accuracy: r.instance_accuracy,
                    })
                })
                .collect::<Result<_, EvalError>>()?;
            Ok(Curve {
                method: method.name(),
                points,
            })
        })
        .collect()
}
