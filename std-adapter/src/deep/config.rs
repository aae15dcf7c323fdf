//! The model config: everything lense needs to run an ONNX image model (`../shared/spec/cnn_model.md`
//! §2.1, §3.3), read from a small TOML file such as the one `scripts/setup-model.sh` writes:
//!
//! ```toml
//! path = "efficientnet_lite0.onnx"   # relative to the config file
//! sha256 = "…"                        # optional; checked when the model is loaded
//! input_size = 224                    # square input, pixels
//! layout = "nchw"                     # or "nhwc"
//! channels = "rgb"                    # or "bgr"
//! mean = [127.0, 127.0, 127.0]        # input = (pixel − mean) / std, pixels in 0..255
//! std = [128.0, 128.0, 128.0]
//! output = "features"                 # embedding output (tensor, node or "node:ix" name)
//! logits = "logits"                   # optional classification output
//! ```

use super::DeepError;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Tensor layout of the model input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Layout {
    /// [N, 3, H, W].
    Nchw,
    /// [N, H, W, 3].
    Nhwc,
}

/// Channel order the model expects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Channels {
    /// Red, green, blue.
    Rgb,
    /// Blue, green, red (OpenCV/Caffe models).
    Bgr,
}

/// A parsed model config. `path` is absolute (resolved against the config's folder).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// The ONNX file.
    pub path: PathBuf,
    /// Expected sha256 of the ONNX file, lowercase hex.
    #[serde(default)]
    pub sha256: Option<String>,
    /// Side of the square input image, pixels (views are resized to it).
    pub input_size: usize,
    /// Input tensor layout.
    pub layout: Layout,
    /// Input channel order.
    pub channels: Channels,
    /// Per-channel mean subtracted from 0..255 pixel values, in the model's channel order.
    pub mean: [f32; 3],
    /// Per-channel divisor applied after the mean, in the model's channel order.
    pub std: [f32; 3],
    /// Name of the embedding output.
    pub output: String,
    /// Name of the classification output, if the model has one.
    #[serde(default)]
    pub logits: Option<String>,
}

impl ModelConfig {
    /// Reads and validates a config file.
    pub fn load(path: &Path) -> Result<Self, DeepError> {
        let text = std::fs::read_to_string(path).map_err(|source| DeepError::Io {
            path: path.to_path_buf(),
            error: source,
        })?;
        let dir = path.parent().unwrap_or_else(|| Path::new("."));
        Self::parse(&text, dir).map_err(|msg| DeepError::Config {
            path: path.to_path_buf(),
            msg,
        })
    }

    /// Parses config text whose relative model path is resolved against `dir`.
    pub fn parse(text: &str, dir: &Path) -> Result<Self, String> {
        let mut cfg: ModelConfig = toml::from_str(text).map_err(|e| e.to_string())?;
        if cfg.path.is_relative() {
            cfg.path = dir.join(&cfg.path);
        }
        if cfg.input_size == 0 {
            return Err("input_size must be at least 1".into());
        }
        if cfg.std.iter().any(|s| !s.is_finite() || *s == 0.0)
            || cfg.mean.iter().any(|m| !m.is_finite())
        {
            return Err("mean must be finite and std finite and non-zero".into());
        }
        Ok(cfg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"
path = "m.onnx"
input_size = 32
layout = "nhwc"
channels = "bgr"
mean = [1.0, 2.0, 3.0]
std = [4.0, 5.0, 6.0]
output = "feat"
"#;

    #[test]
    fn parses_and_resolves_the_model_path() {
        let cfg = ModelConfig::parse(TEXT, Path::new("/models")).unwrap();
        assert_eq!(cfg.path, Path::new("/models/m.onnx"));
        assert_eq!(
            (cfg.layout, cfg.channels, cfg.input_size),
            (Layout::Nhwc, Channels::Bgr, 32)
        );
        assert_eq!((cfg.logits, cfg.sha256), (None, None));
    }

    #[test]
    fn rejects_bad_values_and_unknown_keys() {
        let dir = Path::new("/m");
        assert!(ModelConfig::parse(&TEXT.replace("32", "0"), dir).is_err());
        assert!(ModelConfig::parse(&TEXT.replace("4.0", "0.0"), dir).is_err());
        assert!(ModelConfig::parse(&TEXT.replace("nhwc", "chw"), dir).is_err());
        assert!(ModelConfig::parse(&format!("{TEXT}colour = 1\n"), dir).is_err());
        let err = ModelConfig::load(Path::new("/nonexistent/m.toml")).unwrap_err();
        assert!(err.to_string().contains("/nonexistent/m.toml"), "{err}");
    }
}
