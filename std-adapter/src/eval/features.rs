//! Features of point-cloud views for the evaluations: every representation is computed once
//! per view (in parallel) into a [`FeatureSet`], which every method and fold then shares.
//! Handcrafted descriptors come from [`crate::representation`], the CNN embedding from
//! [`crate::deep`] (whose embedding cache also persists across commands).

use super::{EvalError, FeatureSet, FeatureView};
use crate::{deep::DeepRepresentation, io::PointCloud, representation::Descriptor};
use indicatif::ProgressBar;
use rayon::prelude::*;

/// One representation's feature extractor.
#[derive(Debug, Clone)]
pub enum Extractor {
    /// A handcrafted descriptor with its default parameters.
    Handcrafted(Descriptor),
    /// The CNN embedding of the orthographic views.
    Deep(Box<DeepRepresentation>),
}

impl Extractor {
    /// The extractor for representation `name` (`good`, `esf`, `vfh`, `grsd`, or `deep`
    /// when a deep representation is given).
    pub fn for_name(name: &str, deep: Option<&DeepRepresentation>) -> Result<Extractor, EvalError> {
        if let Some(d) = Descriptor::from_name(name) {
            return Ok(Extractor::Handcrafted(d));
        }
        match (name, deep) {
            ("deep", Some(deep)) => Ok(Extractor::Deep(Box::new(deep.clone()))),
            ("deep", None) => Err(EvalError::Data(
                "representation `deep` needs a model (--model CONFIG)".into(),
            )),
            _ => Err(EvalError::UnknownRepresentation {
                method: "features".into(),
                name: name.into(),
                available: "good, esf, vfh, grsd, deep".into(),
            }),
        }
    }

    /// The representation's name.
    pub fn name(&self) -> &str {
        match self {
            Extractor::Handcrafted(d) => d.name(),
            Extractor::Deep(_) => "deep",
        }
    }

    /// Features of every cloud (one result per cloud, in order); `progress` advances per cloud.
    fn describe_all(
        &self,
        clouds: &[&PointCloud],
        progress: &ProgressBar,
    ) -> Vec<Result<Vec<f32>, String>> {
        match self {
            Extractor::Handcrafted(d) => clouds
                .par_iter()
                .map(|c| {
                    let r = d
                        .describe(&c.points, c.viewpoint)
                        .map_err(|e| e.to_string());
                    progress.inc(1);
                    r
                })
                .collect(),
            Extractor::Deep(deep) => {
                let parsed: Vec<Result<lense_core::Cloud<'_>, String>> = clouds
                    .iter()
                    .map(|c| c.cloud().map_err(|e| e.to_string()))
                    .collect();
                let valid: Vec<lense_core::Cloud<'_>> =
                    parsed.iter().filter_map(|c| c.clone().ok()).collect();
                let mut batch = match deep.describe_batch(&valid) {
                    Ok(v) => v.into_iter().map(Ok).collect::<Vec<_>>(),
                    Err(e) => vec![Err(e.to_string()); valid.len()],
                }
                .into_iter();
                progress.inc(clouds.len() as u64);
                parsed
                    .into_iter()
                    .map(|c| {
                        c.and_then(|_| batch.next().unwrap_or_else(|| Err("no embedding".into())))
                    })
                    .collect()
            }
        }
    }
}

/// What to do with a view whose features cannot be computed (too few points, degenerate).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnFailure {
    /// Leave the view out of the set (for the views an experiment is built on).
    Skip,
    /// Keep the view with all-zero features of that representation (for perturbed test views,
    /// which must stay aligned with the clean ones; such a view is then almost surely
    /// misrecognised, as the robot would misrecognise it).
    Zero,
}

/// The computed set, and per category the indices (into the input clouds) of the views kept.
#[derive(Debug, Clone)]
pub struct Computed {
    /// The features.
    pub set: FeatureSet,
    /// `kept[c]`: input indices of the views of category `c` in the set.
    pub kept: Vec<Vec<usize>>,
    /// Views whose features failed (skipped or zero-filled), with the first error.
    pub failures: usize,
    /// The first failure's message, if any.
    pub first_failure: Option<String>,
}

/// Computes every extractor on every cloud of every category.
pub fn compute(
    categories: &[String],
    clouds: &[Vec<PointCloud>],
    extractors: &[Extractor],
    on_failure: OnFailure,
    progress: &ProgressBar,
) -> Result<Computed, EvalError> {
    let flat: Vec<&PointCloud> = clouds.iter().flatten().collect();
    let per_extractor: Vec<Vec<Result<Vec<f32>, String>>> = extractors
        .iter()
        .map(|e| e.describe_all(&flat, progress))
        .collect();
    let mut views: Vec<Vec<FeatureView>> = vec![Vec::new(); clouds.len()];
    let mut kept: Vec<Vec<usize>> = vec![Vec::new(); clouds.len()];
    let (mut failures, mut first_failure) = (0, None);
    let mut i = 0;
    for (c, list) in clouds.iter().enumerate() {
        for v in 0..list.len() {
            let results: Vec<&Result<Vec<f32>, String>> =
                per_extractor.iter().filter_map(|r| r.get(i)).collect();
            i += 1;
            let failed = results.iter().find_map(|r| r.as_ref().err());
            if let Some(e) = failed {
                failures += 1;
                first_failure
                    .get_or_insert_with(|| format!("view {v} of `{}`: {e}", categories[c]));
                if on_failure == OnFailure::Skip {
                    continue;
                }
            }
            let features = results
                .iter()
                .zip(extractors)
                .map(|(r, x)| {
                    r.as_ref()
                        .map_or_else(|_| vec![0.0; dim_of(x)], Clone::clone)
                })
                .collect();
            views[c].push(FeatureView { features });
            kept[c].push(v);
        }
    }
    let names = extractors.iter().map(|e| e.name().to_string()).collect();
    let set = FeatureSet::new(names, categories.to_vec(), views)?;
    Ok(Computed {
        set,
        kept,
        failures,
        first_failure,
    })
}

fn dim_of(extractor: &Extractor) -> usize {
    match extractor {
        Extractor::Handcrafted(d) => d.dim(),
        Extractor::Deep(deep) => deep.dim(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lense_core::Point;

    fn cloud(points: Vec<Point>) -> PointCloud {
        PointCloud::from_points(points)
    }

    /// A small curved patch (enough for GOOD), and an empty view (never describable).
    #[test]
    fn skips_or_zero_fills_failing_views() {
        let mut pts = Vec::new();
        for i in 0..20 {
            for j in 0..20 {
                pts.push(Point::xyz(
                    i as f32 * 0.003,
                    j as f32 * 0.002,
                    0.5 + (i * j) as f32 * 1e-4,
                ));
            }
        }
        let good = Extractor::for_name("good", None).unwrap();
        assert!(Extractor::for_name("deep", None).is_err());
        assert!(Extractor::for_name("nope", None).is_err());
        let clouds = vec![
            vec![cloud(pts.clone()), cloud(Vec::new())],
            vec![cloud(pts)],
        ];
        let names = vec!["a".to_string(), "b".to_string()];
        let bar = ProgressBar::hidden();
        let skip = compute(
            &names,
            &clouds,
            std::slice::from_ref(&good),
            OnFailure::Skip,
            &bar,
        )
        .unwrap();
        assert_eq!((skip.set.len(), skip.failures), (2, 1));
        assert_eq!(skip.kept, vec![vec![0], vec![0]]);
        assert!(skip.first_failure.unwrap().contains("view 1 of `a`"));
        assert_eq!(bar.position(), 3);
        let zero = compute(
            &names,
            &clouds,
            &[good],
            OnFailure::Zero,
            &ProgressBar::hidden(),
        )
        .unwrap();
        assert_eq!(zero.set.len(), 3);
        assert!(zero.set.views(0)[1].features[0].iter().all(|&x| x == 0.0));
        assert!(
            (zero.set.views(0)[0].features[0].iter().sum::<f32>() - 3.0).abs() < 1e-3,
            "GOOD sums to 3"
        );
    }
}
