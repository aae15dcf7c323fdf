//! Deep representations (paper §3.1, OrthographicNet): an object's three orthographic views
//! ([`lense_core::geometry::views`]: a depth or density image and an RGB image each) are embedded by a
//! pre-trained CNN run with tract-onnx, and the six embeddings are pooled into one vector.
//!
//! The default model is EfficientNet-Lite0 with ImageNet weights, installed by
//! `scripts/setup-model.sh` as `models/efficientnet_lite0.toml` (`../shared/spec/cnn_model.md`); any
//! other ONNX image model works through its own [`ModelConfig`].
//!
//! Pooling: the paper concatenates the embeddings ([`Pooling::Concat`]); the OrthographicNet
//! code pools element-wise with max or average. The default, average, is the one that scored
//! best on the Restaurant set ([`Pooling`]). Concatenation puts the three grey and the three
//! RGB embeddings each in a [`ViewOrder`] (GOOD's entropy order by default, spec
//! `../shared/spec/protocol.md` §4.4).

pub mod cache;
pub mod config;
pub mod model;
pub mod views;

pub use cache::{CacheKey, EmbeddingCache};
pub use config::{Channels, Layout, ModelConfig};
pub use model::{Head, Model};
pub use views::RenderedViews;

use lense_core::Cloud;
use lense_core::geometry::views::{self as core_views, PLANES, Plane, ViewOrder, ViewParams};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Images embedded per object: three grey views, then three RGB views.
pub const IMAGES_PER_OBJECT: usize = 6;

/// Everything that can go wrong on the deep side; each variant names the file or input.
#[derive(Debug, thiserror::Error)]
pub enum DeepError {
    /// Reading or writing a file failed.
    #[error("{}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error (in the message, so not also chained as a source).
        error: std::io::Error,
    },
    /// A model config is malformed.
    #[error("{}: bad model config: {msg}", path.display())]
    Config {
        /// The config file.
        path: PathBuf,
        /// What is wrong.
        msg: String,
    },
    /// The model file does not have the sha256 its config names.
    #[error("{}: sha256 is {actual}, the model config expects {expected}", path.display())]
    Checksum {
        /// The model file.
        path: PathBuf,
        /// sha256 in the config.
        expected: String,
        /// sha256 of the file.
        actual: String,
    },
    /// tract could not load, optimise or run the model.
    #[error("{}: {msg}", path.display())]
    Model {
        /// The model file.
        path: PathBuf,
        /// tract's message.
        msg: String,
    },
    /// Logits were asked for but the config names no logits output.
    #[error("{}: the model config names no logits output", path.display())]
    NoLogits {
        /// The model file.
        path: PathBuf,
    },
    /// The views could not be rendered.
    #[error("rendering the views: {0}")]
    Views(lense_core::Error),
    /// An output buffer has the wrong length.
    #[error("output has {got} values, the deep representation has {expected}")]
    Dimension {
        /// [`DeepRepresentation::dim`].
        expected: usize,
        /// Length given.
        got: usize,
    },
}

/// How the six image embeddings of an object become one vector.
///
/// The default, [`Pooling::Avg`], scored best in 10-fold k-NN on the Restaurant set (1 200
/// views, EfficientNet-Lite0): ACA 0.9150 against 0.9108 for concatenation and 0.9092 for
/// max with the Motyka distance, and at least as well as either with cosine and Euclidean
/// (REPRODUCTION.md, "Pooling of the six view embeddings"), on a vector 6 × shorter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Pooling {
    /// Concatenation in view order (the paper): 6 × the model dimension.
    Concat,
    /// Element-wise maximum (OrthographicNet code).
    Max,
    /// Element-wise average (OrthographicNet code).
    #[default]
    Avg,
}

impl Pooling {
    /// Length of the pooled vector for a model of dimension `dim`.
    pub const fn len(self, dim: usize) -> usize {
        match self {
            Pooling::Concat => dim * IMAGES_PER_OBJECT,
            Pooling::Max | Pooling::Avg => dim,
        }
    }

    /// Pools `embeddings` (image after image, `dim` values each) into `out`
    /// (length [`Pooling::len`]).
    pub fn pool(self, embeddings: &[f32], dim: usize, out: &mut [f32]) {
        match self {
            Pooling::Concat => {
                for (o, e) in out.iter_mut().zip(embeddings) {
                    *o = *e;
                }
            }
            Pooling::Max | Pooling::Avg => {
                let init = if self == Pooling::Max {
                    f32::NEG_INFINITY
                } else {
                    0.0
                };
                out.fill(init);
                let count = embeddings.len() / dim.max(1);
                for image in embeddings.chunks_exact(dim.max(1)) {
                    for (o, &e) in out.iter_mut().zip(image) {
                        *o = if self == Pooling::Max {
                            o.max(e)
                        } else {
                            *o + e
                        };
                    }
                }
                if self == Pooling::Avg {
                    out.iter_mut().for_each(|o| *o /= count.max(1) as f32);
                }
            }
        }
    }
}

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

/// Parses a [`ViewOrder`] for the command line: `axes`, `occupancy` or `entropy`.
pub fn parse_view_order(s: &str) -> Result<ViewOrder, String> {
    match s {
        "axes" => Ok(ViewOrder::Axes),
        "occupancy" => Ok(ViewOrder::Occupancy),
        "entropy" => Ok(ViewOrder::Entropy),
        _ => Err(format!(
            "unknown view order `{s}` (axes, occupancy or entropy)"
        )),
    }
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
    fn pooling_concat_max_avg() {
        let e = [1.0, -2.0, 3.0, 4.0, 0.0, -6.0];
        let mut cat = [0.0; 6];
        Pooling::Concat.pool(&e, 2, &mut cat);
        assert_eq!(cat, e);
        let mut max = [0.0; 2];
        Pooling::Max.pool(&e, 2, &mut max);
        assert_eq!(max, [3.0, 4.0]);
        let mut avg = [0.0; 2];
        Pooling::Avg.pool(&e, 2, &mut avg);
        assert_eq!(avg, [4.0 / 3.0, -4.0 / 3.0]);
        assert_eq!(
            Pooling::default(),
            Pooling::Avg,
            "the measured best (REPRODUCTION.md)"
        );
        assert_eq!(
            (Pooling::Concat.len(1280), Pooling::Max.len(1280)),
            (7680, 1280)
        );
    }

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
    fn view_orders_parse() {
        assert_eq!(parse_view_order("axes"), Ok(ViewOrder::Axes));
        assert_eq!(parse_view_order("occupancy"), Ok(ViewOrder::Occupancy));
        assert_eq!(parse_view_order("entropy"), Ok(ViewOrder::Entropy));
        assert!(parse_view_order("variance").is_err());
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
