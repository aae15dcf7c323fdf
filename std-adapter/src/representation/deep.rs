//! The CNN representation (paper §3.1, OrthographicNet; [`crate::deep`]) as a registry kind:
//! `deep(model=CONFIG,resolution=N,input=N,pooling=avg|max|concat,order=axes|occupancy|entropy)`.
//!
//! `input` is the side the views are resized to before inference, 100 by default: the
//! views' own size, no resize, the cheapest and on the restaurant set the most accurate of
//! 100/128/160/224 (REPRODUCTION.md, "The CNN's input size"); a model config's `input_size`
//! is its network's native size, not what `deep` feeds it. Memory files made before this
//! parameter recorded `input=224` (then derived from the config) and keep it.
//!
//! Built, it also records what identifies the model — the ONNX file's sha256 and every
//! config value that changes the embeddings (layout, channel order, mean, std, output) — so
//! a memory file says exactly which network filled it, and loading it with another one is
//! refused, naming both.

use super::{Context, DefaultValue, Describe, Kind, Param, ParamType, RepresentationError, Spec};
#[cfg(feature = "cnn")]
use crate::{
    deep::{
        DeepError, DeepRepresentation, EmbeddingCache, Model, ModelConfig, Pooling, cache::hex,
    },
    demo::DEFAULT_MODEL,
    io::PointCloud,
};
#[cfg(feature = "cnn")]
use lense_core::{
    Cloud, Point,
    geometry::views::{ViewOrder, ViewParams},
};
#[cfg(feature = "cnn")]
use sha2::{Digest, Sha256};
#[cfg(feature = "cnn")]
use std::{
    path::{Path, PathBuf},
    sync::Arc,
};

/// The pooling names, in [`Pooling`]'s order.
const POOLINGS: &[&str] = &["concat", "max", "avg"];
/// The view order names, in [`ViewOrder`]'s order.
const ORDERS: &[&str] = &["axes", "occupancy", "entropy"];
/// The keys that identify a model, derived from its config and ONNX file.
#[cfg(feature = "cnn")]
const IDENTITY: [&str; 6] = ["sha256", "layout", "channels", "mean", "std", "output"];

const fn derived(key: &'static str, about: &'static str) -> Param {
    Param {
        key,
        ty: ParamType::Text,
        default: DefaultValue::Derived,
        legacy: None,
        about,
    }
}

/// The CNN embedding of an object's orthographic views.
pub static DEEP: Kind = Kind {
    name: "deep",
    about: "CNN embedding of the three orthographic views (OrthographicNet); needs a model",
    params: &[
        Param {
            key: "model",
            ty: ParamType::Text,
            default: DefaultValue::Context,
            legacy: None,
            about: "model config (TOML); default: the command's --model, else models/efficientnet_lite0.toml",
        },
        Param {
            key: "resolution",
            ty: ParamType::Count { min: 4, max: 1024 },
            default: DefaultValue::Value("100"),
            legacy: None,
            about: "pixels per side of each orthographic view",
        },
        Param {
            key: "input",
            ty: ParamType::Count { min: 8, max: 1024 },
            default: DefaultValue::Value("100"),
            legacy: None,
            about: "pixels per side the views are resized to for the network (100: no resize)",
        },
        Param {
            key: "pooling",
            ty: ParamType::Choice(POOLINGS),
            default: DefaultValue::Value("avg"),
            legacy: None,
            about: "how the six view embeddings become one vector",
        },
        Param {
            key: "order",
            ty: ParamType::Choice(ORDERS),
            default: DefaultValue::Value("occupancy"),
            legacy: None,
            about: "concatenation order of the views (matters for pooling=concat)",
        },
        derived("sha256", "sha256 of the ONNX file (derived)"),
        derived("layout", "model input layout (derived)"),
        derived("channels", "model channel order (derived)"),
        derived("mean", "input mean per channel (derived)"),
        derived("std", "input divisor per channel (derived)"),
        derived("output", "embedding output (derived)"),
    ],
    build,
};

/// Without the `cnn` feature a `deep` member parses (a memory file's member is named in the
/// error) but cannot be built.
#[cfg(not(feature = "cnn"))]
fn build(spec: &Spec, _context: &Context) -> Result<Box<dyn Describe>, RepresentationError> {
    Err(RepresentationError::NeedsFeature {
        member: spec.full(),
        feature: "cnn",
    })
}

#[cfg(feature = "cnn")]
fn build(spec: &Spec, context: &Context) -> Result<Box<dyn Describe>, RepresentationError> {
    let config = choose_model(spec, context)?;
    let input = spec.count("input")? as usize;
    let model = context.model(&config, input).map_err(|cause| {
        if spec.is_given("model") || !context.models.is_empty() {
            RepresentationError::Deep(cause)
        } else {
            RepresentationError::NoModel {
                config: config.clone(),
                cause,
            }
        }
    })?;
    let views = ViewParams {
        resolution: spec.count("resolution")? as usize,
        ..ViewParams::default()
    };
    let pooling = match spec.value("pooling") {
        Some("concat") => Pooling::Concat,
        Some("max") => Pooling::Max,
        _ => Pooling::Avg,
    };
    let order = match spec.value("order") {
        Some("axes") => ViewOrder::Axes,
        Some("entropy") => ViewOrder::Entropy,
        _ => ViewOrder::Occupancy,
    };
    let mut deep = DeepRepresentation::new(model, views, pooling).with_order(order);
    if let Some(dir) = &context.embedding_cache {
        deep = deep.with_cache(EmbeddingCache::open(dir)?);
    }
    Ok(Box::new(DeepMember {
        config: config.display().to_string(),
        deep,
    }))
}

#[cfg(feature = "cnn")]
/// The model config a `deep` spec uses. A spec that records a model's identity (a memory
/// file's member) takes the command's `--model` whose identity matches, else the config it
/// names; a plain spec takes the config it names, else the first `--model`, else the
/// default.
fn choose_model(spec: &Spec, context: &Context) -> Result<PathBuf, RepresentationError> {
    let wanted: Vec<(&str, &str)> = IDENTITY
        .iter()
        .filter(|k| spec.is_given(k))
        .filter_map(|k| Some((*k, spec.value(k)?)))
        .collect();
    let named = spec.value("model").map(PathBuf::from);
    if wanted.is_empty() {
        return Ok(named
            .or_else(|| context.models.first().cloned())
            .unwrap_or_else(|| PathBuf::from(DEFAULT_MODEL)));
    }
    let candidates: Vec<PathBuf> = if context.models.is_empty() {
        named.into_iter().collect()
    } else {
        context.models.clone()
    };
    let mut found = Vec::new();
    for path in candidates {
        let identity = identity_of(&path)?;
        let differs: Vec<String> = wanted
            .iter()
            .filter_map(|(k, v)| {
                let has = identity.iter().find(|(key, _)| key == k)?.1.as_str();
                (has != *v).then(|| format!("{k}={has}"))
            })
            .collect();
        if differs.is_empty() {
            return Ok(path);
        }
        found.push(format!("{} has {}", path.display(), differs.join(",")));
    }
    Err(RepresentationError::Mismatch {
        wanted: spec.full(),
        found: if found.is_empty() {
            "no model config was given (--model CONFIG)".into()
        } else {
            found.join("; ")
        },
    })
}

#[cfg(feature = "cnn")]
/// The identity of the model that the config `path` names: its ONNX file's sha256 and the
/// config values that change embeddings, as `(key, canonical value)`.
fn identity_of(path: &Path) -> Result<Vec<(&'static str, String)>, DeepError> {
    let config = ModelConfig::load(path)?;
    let bytes = std::fs::read(&config.path).map_err(|error| DeepError::Io {
        path: config.path.clone(),
        error,
    })?;
    Ok(identity(&config, &hex(&Sha256::digest(&bytes))))
}

#[cfg(feature = "cnn")]
fn identity(config: &ModelConfig, sha256: &str) -> Vec<(&'static str, String)> {
    let triple = |v: [f32; 3]| format!("{}/{}/{}", v[0], v[1], v[2]);
    let lower = |s: String| s.to_lowercase();
    let values = [
        sha256.to_string(),
        lower(format!("{:?}", config.layout)),
        lower(format!("{:?}", config.channels)),
        triple(config.mean),
        triple(config.std),
        config.output.clone(),
    ];
    IDENTITY.into_iter().zip(values).collect()
}

#[cfg(feature = "cnn")]
impl Context {
    /// The model of config `path` fed `input`-pixel images, loaded once per context.
    fn model(&self, path: &Path, input: usize) -> Result<Arc<Model>, DeepError> {
        let mut loaded = self.loaded.lock().unwrap_or_else(|e| e.into_inner());
        let key = (path.to_path_buf(), input);
        if let Some(m) = loaded.get(&key) {
            return Ok(Arc::clone(m));
        }
        let config = ModelConfig {
            input_size: input,
            ..ModelConfig::load(path)?
        };
        let model = Arc::new(Model::load(config)?);
        loaded.insert(key, Arc::clone(&model));
        Ok(model)
    }
}

#[cfg(feature = "cnn")]
/// A deep representation and the config it was loaded from.
struct DeepMember {
    config: String,
    deep: DeepRepresentation,
}

#[cfg(feature = "cnn")]
impl Describe for DeepMember {
    fn dim(&self) -> usize {
        self.deep.dim()
    }

    fn derived(&self) -> Vec<(&'static str, String)> {
        let model = self.deep.model();
        let mut d = vec![("model", self.config.clone())];
        d.extend(identity(model.config(), model.sha256()));
        d
    }

    fn describe(
        &self,
        points: &[Point],
        _viewpoint: [f32; 3],
        out: &mut [f32],
    ) -> Result<(), RepresentationError> {
        Ok(self.deep.describe_into(&Cloud::new(points)?, out)?)
    }

    /// One batched inference per object, on two threads.
    fn describe_all(
        &self,
        views: &[&PointCloud],
        progress: &(dyn Fn() + Sync),
    ) -> Vec<Result<Vec<f32>, RepresentationError>> {
        let parsed: Vec<Result<Cloud<'_>, lense_core::Error>> =
            views.iter().map(|c| c.cloud()).collect();
        let valid: Vec<Cloud<'_>> = parsed.iter().filter_map(|c| (*c).ok()).collect();
        let mut batch: std::vec::IntoIter<Result<Vec<f32>, RepresentationError>> =
            match self.deep.describe_batch(&valid) {
                Ok(v) => v.into_iter().map(Ok).collect::<Vec<_>>().into_iter(),
                Err(e) => {
                    let message = e.to_string();
                    (0..valid.len())
                        .map(|_| Err(RepresentationError::Batch(message.clone())))
                        .collect::<Vec<_>>()
                        .into_iter()
                }
            };
        views.iter().for_each(|_| progress());
        parsed
            .into_iter()
            .map(|c| match c {
                Ok(_) => batch
                    .next()
                    .unwrap_or_else(|| Err(lense_core::Error::EmptyCloud.into())),
                Err(e) => Err(e.into()),
            })
            .collect()
    }
}
