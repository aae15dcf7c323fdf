//! An ONNX image model run by tract-onnx (`../shared/spec/cnn_model.md` §3.2–3.3): loads the file named
//! by a [`ModelConfig`], checks its sha256, and runs batches of RGB images through it. Each
//! image is resized to the model's input size (bilinear), put in the configured channel order
//! and layout and normalised as `(pixel − mean) / std`. One optimised plan is kept per (output,
//! batch size), since tract optimises for concrete shapes; its convolutions run channels-last
//! whatever the model's layout (tract's `conv_nhwc` rewrite, lense's own depthwise op in
//! [`super::depthwise`]), which is several times faster.

use super::config::{Channels, Layout, ModelConfig};
use super::{DeepError, cache::hex};
use image::RgbImage;
use image::imageops::{FilterType, resize};
use sha2::{Digest, Sha256};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use tract_onnx::prelude::*;

/// Which configured output to read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Head {
    /// The embedding output (`output` in the config).
    Features,
    /// The classification output (`logits` in the config).
    Logits,
}

type Plan = Arc<TypedRunnableModel>;

/// A loaded ONNX image model.
pub struct Model {
    config: ModelConfig,
    sha256: String,
    graph: InferenceModel,
    plans: Mutex<HashMap<(Head, usize), Plan>>,
    dim: usize,
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("config", &self.config)
            .field("dim", &self.dim)
            .finish()
    }
}

impl Model {
    /// Loads `config.path`, verifying `config.sha256` when given.
    pub fn load(config: ModelConfig) -> Result<Self, DeepError> {
        let path = config.path.clone();
        let bytes = std::fs::read(&path).map_err(|source| DeepError::Io {
            path: path.clone(),
            error: source,
        })?;
        let sha256 = hex(&Sha256::digest(&bytes));
        if let Some(expected) = &config.sha256
            && !expected.eq_ignore_ascii_case(&sha256)
        {
            return Err(DeepError::Checksum {
                path,
                expected: expected.clone(),
                actual: sha256,
            });
        }
        let fail = |e: TractError| DeepError::Model {
            path: path.clone(),
            msg: format!("{e:#}"),
        };
        drop(bytes);
        let graph = tract_onnx::onnx().model_for_path(&path).map_err(fail)?;
        let mut model = Model {
            config,
            sha256,
            graph,
            plans: Mutex::new(HashMap::new()),
            dim: 0,
        };
        model.dim = model.output_len(Head::Features)?;
        Ok(model)
    }

    /// The config the model was loaded from.
    pub fn config(&self) -> &ModelConfig {
        &self.config
    }

    /// sha256 of the ONNX file, lowercase hex.
    pub fn sha256(&self) -> &str {
        &self.sha256
    }

    /// Length of one image's embedding.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The embeddings of `images`, one vector of [`Model::dim`] values per image.
    pub fn embed(&self, images: &[RgbImage]) -> Result<Vec<Vec<f32>>, DeepError> {
        self.run(Head::Features, images)
    }

    /// The classification output of `images` (fails if the config names no `logits`).
    pub fn logits(&self, images: &[RgbImage]) -> Result<Vec<Vec<f32>>, DeepError> {
        self.run(Head::Logits, images)
    }

    /// Runs one batch and splits the chosen output per image.
    pub fn run(&self, head: Head, images: &[RgbImage]) -> Result<Vec<Vec<f32>>, DeepError> {
        if images.is_empty() {
            return Ok(Vec::new());
        }
        let input = self.input_tensor(images)?;
        self.run_tensor(head, input)
    }

    /// Runs one batch already preprocessed by [`Model::input_tensor`] (its first dimension is
    /// the batch size) and splits the chosen output per image.
    pub fn run_tensor(&self, head: Head, input: Tensor) -> Result<Vec<Vec<f32>>, DeepError> {
        let n = input.shape().first().copied().unwrap_or(0);
        if input.shape() != self.input_shape(n) {
            return Err(self.error(format!(
                "input tensor of shape {:?}, the model takes {:?}",
                input.shape(),
                self.input_shape(n)
            )));
        }
        if n == 0 {
            return Ok(Vec::new());
        }
        let plan = self.plan(head, n)?;
        let outputs = plan.run(tvec!(input.into())).map_err(|e| self.error(e))?;
        let first = outputs.first().ok_or_else(|| self.error("no output"))?;
        let view = first
            .to_plain_array_view::<f32>()
            .map_err(|e| self.error(e))?;
        let values: Vec<f32> = view.iter().copied().collect();
        let per = values.len() / n;
        Ok(values
            .chunks_exact(per.max(1))
            .map(<[f32]>::to_vec)
            .collect())
    }

    /// Runs one preprocessed batch as [`Model::run_tensor`] does and returns the wall time
    /// spent in each kind of operation of the optimised plan (by tract's op name, the
    /// largest first): where an inference's time goes.
    pub fn profile(
        &self,
        head: Head,
        input: Tensor,
    ) -> Result<Vec<(String, std::time::Duration)>, DeepError> {
        let n = input.shape().first().copied().unwrap_or(0);
        let plan = self.plan(head, n)?;
        let mut state = plan.spawn().map_err(|e| self.error(e))?;
        let mut spent: HashMap<String, std::time::Duration> = HashMap::new();
        state
            .run_plan_with_eval(tvec!(input.into()), |ctx, op_state, node, inputs| {
                let start = std::time::Instant::now();
                let out = tract_onnx::tract_core::plan::eval(ctx, op_state, node, inputs);
                *spent.entry(node.op().name().to_string()).or_default() += start.elapsed();
                out
            })
            .map_err(|e| self.error(e))?;
        let mut spent: Vec<_> = spent.into_iter().collect();
        spent.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
        Ok(spent)
    }

    /// The preprocessed input tensor of `images`.
    pub fn input_tensor(&self, images: &[RgbImage]) -> Result<Tensor, DeepError> {
        let s = self.config.input_size;
        let order = match self.config.channels {
            Channels::Rgb => [0, 1, 2],
            Channels::Bgr => [2, 1, 0],
        };
        let (mean, std) = (self.config.mean, self.config.std);
        let mut data = vec![0.0f32; images.len() * 3 * s * s];
        for (image, dst) in images.iter().zip(data.chunks_exact_mut(3 * s * s)) {
            let side = u32::try_from(s).map_err(|_| self.error(format!("input size {s}")))?;
            let resized;
            let image = if image.dimensions() == (side, side) {
                image
            } else {
                resized = resize(image, side, side, FilterType::Triangle);
                &resized
            };
            for (pixel_index, pixel) in image.pixels().enumerate() {
                for (c, &src) in order.iter().enumerate() {
                    let v = (f32::from(pixel.0[src]) - mean[c]) / std[c];
                    let at = match self.config.layout {
                        Layout::Nchw => c * s * s + pixel_index,
                        Layout::Nhwc => pixel_index * 3 + c,
                    };
                    if let Some(slot) = dst.get_mut(at) {
                        *slot = v;
                    }
                }
            }
        }
        Tensor::from_shape(&self.input_shape(images.len()), &data).map_err(|e| self.error(e))
    }

    fn input_shape(&self, n: usize) -> [usize; 4] {
        let s = self.config.input_size;
        match self.config.layout {
            Layout::Nchw => [n, 3, s, s],
            Layout::Nhwc => [n, s, s, 3],
        }
    }

    fn output_name(&self, head: Head) -> Result<&str, DeepError> {
        match head {
            Head::Features => Ok(&self.config.output),
            Head::Logits => self
                .config
                .logits
                .as_deref()
                .ok_or_else(|| DeepError::NoLogits {
                    path: self.config.path.clone(),
                }),
        }
    }

    /// The model with the input shape for batch `n` and only `head` as output.
    fn shaped(&self, head: Head, n: usize) -> Result<InferenceModel, DeepError> {
        let name = self.output_name(head)?;
        self.graph
            .clone()
            .with_input_fact(0, f32::fact(self.input_shape(n)).into())
            .and_then(|g| g.with_outputs_by_name([name]))
            .map_err(|e| self.error(e))
    }

    /// Values per image of `head`, from the typed (not yet optimised) graph.
    fn output_len(&self, head: Head) -> Result<usize, DeepError> {
        let typed = self
            .shaped(head, 1)?
            .into_typed()
            .map_err(|e| self.error(e))?;
        let fact = typed.output_fact(0).map_err(|e| self.error(e))?;
        let shape = fact.shape.as_concrete().ok_or_else(|| {
            self.error(format!(
                "output {:?} has no concrete shape",
                self.output_name(head)
            ))
        })?;
        Ok(shape.iter().product())
    }

    fn plan(&self, head: Head, n: usize) -> Result<Plan, DeepError> {
        let mut plans = self
            .plans
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(plan) = plans.get(&(head, n)) {
            return Ok(plan.clone());
        }
        let mut typed = self
            .shaped(head, n)?
            .into_typed()
            .map_err(|e| self.error(e))?;
        // Channels-last convolutions, rewritten before tract declutters the model: with the
        // model's NCHW layout tract moves the axes of the activations around every depthwise
        // convolution (MoveAxis took 25 % of an inference, `lense bench-deep --profile`).
        // Depthwise ones become lense's own op (`super::depthwise`: tract has no vectorised
        // channels-last kernel on x86-64), the others tract's `conv_nhwc`. Decluttering only
        // then turns the 1 × 1 convolutions into channels-last matrix products, so the moves
        // between layers cancel and the biases and residual sums fuse into the products
        // (decluttered first, each project convolution kept two moves and its bias apart).
        // Last, each depthwise op takes the ReLU6 that follows it (BENCHMARKS.md, "Deep
        // representation").
        super::depthwise::rewrite(&mut typed).map_err(|e| self.error(e))?;
        let nhwc = tract_onnx::tract_core::transform::get_transform("conv_nhwc")
            .map_err(|e| self.error(e))?
            .ok_or_else(|| self.error("tract has no conv_nhwc transform"))?;
        typed.transform(&*nhwc).map_err(|e| self.error(e))?;
        let mut typed = typed.into_decluttered().map_err(|e| self.error(e))?;
        super::depthwise::fuse_clamps(&mut typed).map_err(|e| self.error(e))?;
        let plan = typed
            .into_optimized()
            .and_then(|m| m.into_runnable())
            .map_err(|e| self.error(e))?;
        plans.insert((head, n), plan.clone());
        Ok(plan)
    }

    fn error(&self, e: impl std::fmt::Display) -> DeepError {
        DeepError::Model {
            path: self.config.path.clone(),
            msg: format!("{e:#}"),
        }
    }
}
