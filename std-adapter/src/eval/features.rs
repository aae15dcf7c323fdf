//! Features of point-cloud views for the evaluations: every representation is computed once
//! per view (in parallel, or batched for the CNN) into a [`FeatureSet`], which every method
//! and fold then shares. Representations come from the registry
//! ([`crate::representation`]), one per distinct specification; the CNN's embedding cache
//! also persists across commands.

use super::{EvalError, FeatureSet, FeatureView, Progress, method::Method, shard::Shard};
use crate::{
    deep::{CacheKey, EmbeddingCache},
    io::PointCloud,
    representation::{Context, MemberSpec, RepresentationError, ViewRepresentation},
};

/// `methods` with every member's representation resolved in the registry — parameters in
/// `defaults` (`("pooling", "max")`, say) set where a member's kind has them and does not
/// give them — and written canonically, and the distinct representations they use, each
/// built once in `context` (in order of first use). Two specifications that build the same
/// representation (`deep` and `deep(model=M)` when `M` is the context's model) are one, named
/// as first written.
pub fn prepare(
    methods: &[Method],
    defaults: &[(&str, String)],
    context: &Context,
) -> Result<(Vec<Method>, Vec<ViewRepresentation>), EvalError> {
    let mut resolved = Vec::new();
    let mut representations: Vec<ViewRepresentation> = Vec::new();
    for method in methods {
        let bad = |e: RepresentationError| EvalError::BadMethod {
            spec: method.name(),
            reason: e.to_string(),
        };
        let mut members = Vec::new();
        for member in &method.members {
            let mut spec = member.spec().map_err(bad)?;
            for (key, value) in defaults {
                spec = spec.or_default(key, value).map_err(bad)?;
            }
            let name = spec.to_string();
            let index = match representations
                .iter()
                .position(|r| r.spec().to_string() == name)
            {
                Some(i) => i,
                None => {
                    // `deep` and `deep(model=M)` with `--model M` are one representation.
                    let built = spec.build(context).map_err(bad)?;
                    let full = built.resolved().full();
                    match representations
                        .iter()
                        .position(|r| r.resolved().full() == full)
                    {
                        Some(i) => i,
                        None => {
                            representations.push(built);
                            representations.len() - 1
                        }
                    }
                }
            };
            let representation = representations
                .get(index)
                .map_or(name, |r| r.spec().to_string());
            members.push(MemberSpec {
                representation,
                ..member.clone()
            });
        }
        resolved.push(Method {
            members,
            fusion: method.fusion,
        });
    }
    Ok((resolved, representations))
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

/// Computes every representation on every cloud of every category; the set names each
/// representation by the specification it was built from. With a `cache` (a folder the
/// shards of an evaluation may share, [`EmbeddingCache`]), features found there are read,
/// the others computed and stored. `progress` advances once per view and representation.
pub fn compute(
    categories: &[String],
    clouds: &[Vec<PointCloud>],
    representations: &[ViewRepresentation],
    on_failure: OnFailure,
    cache: Option<&EmbeddingCache>,
    progress: &dyn Progress,
) -> Result<Computed, EvalError> {
    let flat: Vec<&PointCloud> = clouds.iter().flatten().collect();
    let per_representation: Vec<Vec<Result<Vec<f32>, RepresentationError>>> = representations
        .iter()
        .map(|r| describe_cached(r, &flat, cache, progress))
        .collect::<Result<_, _>>()?;
    let mut views: Vec<Vec<FeatureView>> = vec![Vec::new(); clouds.len()];
    let mut kept: Vec<Vec<usize>> = vec![Vec::new(); clouds.len()];
    let (mut failures, mut first_failure) = (0, None);
    let mut i = 0;
    for (c, list) in clouds.iter().enumerate() {
        for v in 0..list.len() {
            let results: Vec<&Result<Vec<f32>, RepresentationError>> =
                per_representation.iter().filter_map(|r| r.get(i)).collect();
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
                .zip(representations)
                .map(|(r, x)| r.as_ref().map_or_else(|_| vec![0.0; x.dim()], Clone::clone))
                .collect();
            views[c].push(FeatureView { features });
            kept[c].push(v);
        }
    }
    let names = representations
        .iter()
        .map(|r| r.spec().to_string())
        .collect();
    let set = FeatureSet::new(names, categories.to_vec(), views)?;
    Ok(Computed {
        set,
        kept,
        failures,
        first_failure,
    })
}

/// The cache key of `view`'s features under `representation`: the lense version, the
/// representation's full specification (a model's identity included) and the points.
fn key(representation: &ViewRepresentation, view: &PointCloud) -> Option<CacheKey> {
    let settings = format!(
        "lense {} features {}",
        env!("CARGO_PKG_VERSION"),
        representation.resolved().full()
    );
    let cloud = view.cloud().ok()?;
    Some(CacheKey::new("features", &settings, &cloud))
}

/// `representation` of every view of `views`, read from `cache` where it is there; the
/// others are computed (in one batch) and those that succeed stored.
fn describe_cached(
    representation: &ViewRepresentation,
    views: &[&PointCloud],
    cache: Option<&EmbeddingCache>,
    progress: &dyn Progress,
) -> Result<Vec<Result<Vec<f32>, RepresentationError>>, EvalError> {
    let Some(cache) = cache else {
        return Ok(representation.describe_all(views, &|| progress.advance(1)));
    };
    let failed = |e: crate::deep::DeepError| EvalError::Data(format!("feature cache: {e}"));
    let keys: Vec<Option<CacheKey>> = views.iter().map(|v| key(representation, v)).collect();
    let mut found: Vec<Option<Vec<f32>>> = Vec::with_capacity(views.len());
    for k in &keys {
        let hit = match k {
            Some(k) => cache.get(k, representation.dim()).map_err(failed)?,
            None => None,
        };
        if hit.is_some() {
            progress.advance(1);
        }
        found.push(hit);
    }
    let missing: Vec<usize> = (0..views.len()).filter(|&i| found[i].is_none()).collect();
    let todo: Vec<&PointCloud> = missing.iter().map(|&i| views[i]).collect();
    let computed = representation.describe_all(&todo, &|| progress.advance(1));
    for (result, &i) in computed.iter().zip(&missing) {
        if let (Ok(values), Some(k)) = (result, &keys[i]) {
            cache.put(k, values).map_err(failed)?;
        }
    }
    // `computed` holds one result per miss, in view order: fill the gaps with them.
    let mut computed = computed.into_iter();
    Ok(found
        .into_iter()
        .filter_map(|hit| match hit {
            Some(values) => Some(Ok(values)),
            None => computed.next(),
        })
        .collect())
}

/// Computes and stores in `cache` every representation of the views of `shard` (the views
/// `i` with `i mod N = I`, all categories' views in order): the pre-pass that lets the
/// shards of an evaluation share every view's features, each computed once. The number of
/// views whose features were not there yet.
pub fn fill_cache(
    clouds: &[Vec<PointCloud>],
    representations: &[ViewRepresentation],
    cache: &EmbeddingCache,
    shard: Shard,
    progress: &dyn Progress,
) -> Result<usize, EvalError> {
    let mine: Vec<&PointCloud> = clouds
        .iter()
        .flatten()
        .enumerate()
        .filter(|&(i, _)| shard.owns(i))
        .map(|(_, v)| v)
        .collect();
    progress.start((mine.len() * representations.len()) as u64);
    let mut missing = 0;
    for r in representations {
        let before = mine
            .iter()
            .filter_map(|v| key(r, v))
            .map(|k| cache.get(&k, r.dim()).map(|hit| usize::from(hit.is_none())))
            .sum::<Result<usize, _>>()
            .map_err(|e| EvalError::Data(format!("feature cache: {e}")))?;
        missing += before;
        describe_cached(r, &mine, Some(cache), progress)?;
    }
    Ok(missing)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::NoProgress;
    use crate::representation::{Context, Spec};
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
        let good = || {
            "good"
                .parse::<Spec>()
                .unwrap()
                .build(&Context::default())
                .unwrap()
        };
        let clouds = vec![
            vec![cloud(pts.clone()), cloud(Vec::new())],
            vec![cloud(pts)],
        ];
        let names = vec!["a".to_string(), "b".to_string()];
        let bar = crate::eval::ProgressBar::hidden();
        let skip = compute(&names, &clouds, &[good()], OnFailure::Skip, None, &bar).unwrap();
        assert_eq!((skip.set.len(), skip.failures), (2, 1));
        assert_eq!(skip.kept, vec![vec![0], vec![0]]);
        assert!(skip.first_failure.unwrap().contains("view 1 of `a`"));
        assert_eq!(bar.position(), 3);
        assert_eq!(skip.set.representations(), ["good"]);
        let zero = compute(
            &names,
            &clouds,
            &[good()],
            OnFailure::Zero,
            None,
            &NoProgress,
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
