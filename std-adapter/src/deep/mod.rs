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
#[cfg(feature = "cnn")]
mod depthwise;
#[cfg(feature = "cnn")]
mod embed;
#[cfg(feature = "cnn")]
pub mod model;
pub mod views;

pub use cache::{CacheKey, EmbeddingCache};
pub use config::{Channels, Layout, ModelConfig};
#[cfg(feature = "cnn")]
pub use embed::DeepRepresentation;
#[cfg(feature = "cnn")]
pub use model::{Head, Model};
pub use views::RenderedViews;

use lense_core::geometry::views::ViewOrder;
use std::path::PathBuf;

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
    fn view_orders_parse() {
        assert_eq!(parse_view_order("axes"), Ok(ViewOrder::Axes));
        assert_eq!(parse_view_order("occupancy"), Ok(ViewOrder::Occupancy));
        assert_eq!(parse_view_order("entropy"), Ok(ViewOrder::Entropy));
        assert!(parse_view_order("variance").is_err());
    }
}
