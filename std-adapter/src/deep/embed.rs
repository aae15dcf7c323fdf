//! The deep representation itself (paper §3.1): an object's views rendered, embedded by the
//! CNN ([`Model`], tract-onnx) and pooled (built with the `cnn` feature).

use super::{
    CacheKey, DeepError, EmbeddingCache, IMAGES_PER_OBJECT, ModelConfig, Pooling, RenderedViews,
    model::Model,
};
use lense_core::Cloud;
use lense_core::geometry::views::{self as core_views, PLANES, Plane, ViewOrder, ViewParams};
use std::path::Path;
use std::sync::Arc;

/// A deep learner's representation: views → CNN → pooled vector, with an optional cache.
#[derive(Debug, Clone)]
pub struct DeepRepresentation {
    model: Arc<Model>,
    views: ViewParams,
    pooling: Pooling,
    order: ViewOrder,
    cache: Option<EmbeddingCache>,
}

impl DeepRepresentation {
    /// A representation over `model` with the given view parameters and pooling.
    pub fn new(model: Arc<Model>, views: ViewParams, pooling: Pooling) -> Self {
        DeepRepresentation {
            model,
            views,
            pooling,
            order: ViewOrder::default(),
            cache: None,
        }
    }

    /// Concatenates the views in `order` (`../shared/spec/protocol.md` §4.4; default
    /// [`ViewOrder::default`], GOOD's order as the lab's OrthographicNet code computes it).
    /// Only [`Pooling::Concat`] depends on it.
    pub fn with_order(mut self, order: ViewOrder) -> Self {
        self.order = order;
        self
    }

    /// Loads the model named by the config file `config`.
    pub fn from_config(
        config: &Path,
        views: ViewParams,
        pooling: Pooling,
    ) -> Result<Self, DeepError> {
        let model = Model::load(ModelConfig::load(config)?)?;
        Ok(Self::new(Arc::new(model), views, pooling))
    }

    /// Caches per-view embeddings in `cache`.
    pub fn with_cache(mut self, cache: EmbeddingCache) -> Self {
        self.cache = Some(cache);
        self
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Length of the representation.
    pub fn dim(&self) -> usize {
        self.pooling.len(self.model.dim())
    }

    /// The representation of `cloud` into `out` (length [`DeepRepresentation::dim`]).
    pub fn describe(&mut self, cloud: &Cloud<'_>, out: &mut [f32]) -> Result<(), DeepError> {
        self.describe_into(cloud, out)
    }

    /// The representations of `clouds`, computed on two threads (one batched inference of
    /// the six views per object).
    pub fn describe_batch(&self, clouds: &[Cloud<'_>]) -> Result<Vec<Vec<f32>>, DeepError> {
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(2);
        let mut results: Vec<Option<Result<Vec<f32>, DeepError>>> = Vec::new();
        results.resize_with(clouds.len(), || None);
        std::thread::scope(|scope| {
            for (t, slots) in (0..threads).zip(split_interleaved(&mut results, threads)) {
                scope.spawn(move || {
                    for (slot, cloud) in slots
                        .into_iter()
                        .zip(clouds.iter().skip(t).step_by(threads))
                    {
                        let mut out = vec![0.0; self.dim()];
                        *slot = Some(self.describe_into(cloud, &mut out).map(|()| out));
                    }
                });
            }
        });
        results
            .into_iter()
            .map(|r| r.unwrap_or_else(|| Ok(Vec::new())))
            .collect()
    }

    /// The six per-image embeddings of `cloud` (image after image) in the fixed order grey
    /// YoZ, XoZ, XoY, RGB YoZ, XoZ, XoY whatever the [`ViewOrder`] (so one cache entry serves
    /// every order), from the cache when possible.
    pub fn view_embeddings(&self, cloud: &Cloud<'_>) -> Result<Vec<f32>, DeepError> {
        let len = IMAGES_PER_OBJECT * self.model.dim();
        let key = self.cache.as_ref().map(|_| {
            let cfg = self.model.config();
            let settings = format!(
                "lense-deep-1|{}|{:?}|{:?}|{:?}|{:?}|{}|{:?}",
                cfg.input_size, cfg.layout, cfg.channels, cfg.mean, cfg.std, cfg.output, self.views
            );
            CacheKey::new(self.model.sha256(), &settings, cloud)
        });
        if let (Some(cache), Some(key)) = (&self.cache, &key)
            && let Some(hit) = cache.get(key, len)?
        {
            return Ok(hit);
        }
        let images = RenderedViews::render(cloud, &self.views)?.images();
        let embeddings: Vec<f32> = self.model.embed(&images)?.concat();
        if let (Some(cache), Some(key)) = (&self.cache, &key) {
            cache.put(key, &embeddings)?;
        }
        Ok(embeddings)
    }

    pub(crate) fn describe_into(
        &self,
        cloud: &Cloud<'_>,
        out: &mut [f32],
    ) -> Result<(), DeepError> {
        if out.len() != self.dim() {
            return Err(DeepError::Dimension {
                expected: self.dim(),
                got: out.len(),
            });
        }
        let embeddings = self.view_embeddings(cloud)?;
        let ordered = arrange_embeddings(&embeddings, self.model.dim(), self.planes(cloud)?);
        self.pooling.pool(&ordered, self.model.dim(), out);
        Ok(())
    }

    /// The views of `cloud` in concatenation order.
    fn planes(&self, cloud: &Cloud<'_>) -> Result<[Plane; 3], DeepError> {
        if self.order == ViewOrder::Axes {
            return Ok(PLANES);
        }
        let mut scratch = vec![0.0; self.views.scratch_len()];
        let stats = core_views::projection_stats(cloud, &self.views, &mut scratch)
            .map_err(DeepError::Views)?;
        Ok(self.order.arrange(&stats))
    }
}

/// The six embeddings (`dim` values each, in [`PLANES`] order, grey then RGB) with each
/// group of three put in the order `planes`.
fn arrange_embeddings(embeddings: &[f32], dim: usize, planes: [Plane; 3]) -> Vec<f32> {
    let mut out = Vec::with_capacity(embeddings.len());
    for group in [0, PLANES.len()] {
        for plane in planes {
            let start = (group + plane.index()) * dim;
            out.extend_from_slice(embeddings.get(start..start + dim).unwrap_or_default());
        }
    }
    out
}

/// Mutable references to the elements of `items`, dealt round-robin into `parts` lists.
fn split_interleaved<T>(items: &mut [T], parts: usize) -> Vec<Vec<&mut T>> {
    let mut lists: Vec<Vec<&mut T>> = (0..parts).map(|_| Vec::new()).collect();
    for (i, item) in items.iter_mut().enumerate() {
        if let Some(list) = lists.get_mut(i % parts.max(1)) {
            list.push(item);
        }
    }
    lists
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embeddings_are_arranged_per_group() {
        // Six one-value embeddings: grey YoZ, XoZ, XoY = 0, 1, 2; RGB = 3, 4, 5.
        let e = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let planes = [Plane::XoY, Plane::YoZ, Plane::XoZ];
        assert_eq!(
            arrange_embeddings(&e, 1, planes),
            [2.0, 0.0, 1.0, 5.0, 3.0, 4.0]
        );
        let e2: Vec<f32> = (0..12).map(|v| v as f32).collect();
        assert_eq!(
            arrange_embeddings(&e2, 2, planes),
            [4.0, 5.0, 0.0, 1.0, 2.0, 3.0, 10.0, 11.0, 6.0, 7.0, 8.0, 9.0]
        );
        assert_eq!(arrange_embeddings(&e, 1, PLANES), e);
    }

    #[test]
    fn split_interleaved_deals_round_robin() {
        let mut v = [0, 1, 2, 3, 4];
        let parts = split_interleaved(&mut v, 2);
        let got: Vec<Vec<i32>> = parts
            .iter()
            .map(|p| p.iter().map(|x| **x).collect())
            .collect();
        assert_eq!(got, vec![vec![0, 2, 4], vec![1, 3]]);
    }
}
