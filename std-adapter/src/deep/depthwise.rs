//! Channels-last depthwise convolutions for tract plans, run by a kernel that keeps its
//! accumulators in registers and, on x86-64 CPUs that have them, uses AVX2 and FMA.
//!
//! EfficientNet's inverted-residual blocks each hold one depthwise convolution (one 3 × 3 or
//! 5 × 5 filter per channel, `../shared/spec/cnn_model.md`). tract 0.23 runs a channels-last
//! depthwise convolution with a vectorised routine on aarch64 and wasm only; on x86-64 it falls
//! back to a generic loop compiled for the baseline SSE2, which loads and stores every output
//! channel once per tap. [`NhwcDepthwise`] replaces it: each output position's channels are
//! computed 32 at a time in registers, the bias first and then the taps in row-major order
//! (tract's order), and written once. With FMA the products are fused into the sums, so the
//! results differ from tract's in the last bits; the golden test against onnxruntime holds
//! the embeddings to 1e-4 either way.
//!
//! [`rewrite`] swaps it in for every f32 depthwise `Conv` of a typed model, wrapped in moves
//! of the channel axis last and back like tract's `conv_nhwc` rewrite, whose moves between
//! layers then cancel when tract declutters the model; [`fuse_clamps`] then folds the ReLU6
//! that follows each one into it, so that it is applied before the store rather than by one
//! more pass over the activations.

use tract_onnx::tract_core::internal::*;
use tract_onnx::tract_core::ops::binary::{BinMiniOp, TypedBinOp};
use tract_onnx::tract_core::ops::cnn::{Conv, KernelFormat};
use tract_onnx::tract_core::ops::math::{Max, Min};
use tract_onnx::tract_core::ops::nn::DataFormat;
use tract_onnx::tract_core::{as_op, op_as_typed_op};

/// The most taps a filter may have (9 × 9); [`rewrite`] leaves larger ones to tract.
const MAX_TAPS: usize = 81;

/// The shape of one depthwise convolution over an `[n, h, w, c]` input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct Geometry {
    n: usize,
    input: [usize; 2],
    output: [usize; 2],
    channels: usize,
    kernel: [usize; 2],
    strides: [usize; 2],
    /// Rows and columns of padding before the input (the output's first position reads the
    /// input from `-pad_before`).
    pad_before: [usize; 2],
}

/// A depthwise convolution on channels-last f32 data: input `[n, h, w, c]` and the bias
/// (`c` values, or one for every channel), output `[n, oh, ow, c]`; one `kh × kw` filter per
/// channel, held by the op.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct NhwcDepthwise {
    geometry: Geometry,
    /// The filters tap-major: `[kh · kw, c]`, so that a tap's channels are contiguous.
    taps: Arc<Tensor>,
    /// The bounds the outputs are clamped to, when [`fuse_clamps`] has folded the `Max` and
    /// `Min` that followed the op (ONNX `Clip`: EfficientNet's ReLU6) into it.
    clamp: Option<Clamp>,
}

/// Clamping bounds, kept as bits so that the op can be compared and hashed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct Clamp {
    low: u32,
    high: u32,
}

impl Clamp {
    fn new(low: f32, high: f32) -> Self {
        Clamp {
            low: low.to_bits(),
            high: high.to_bits(),
        }
    }

    fn bounds(self) -> [f32; 2] {
        [f32::from_bits(self.low), f32::from_bits(self.high)]
    }
}

impl Op for NhwcDepthwise {
    fn name(&self) -> StaticName {
        "NhwcDepthwise".into()
    }

    fn info(&self) -> TractResult<Vec<String>> {
        let g = &self.geometry;
        let clamp = match self.clamp.map(Clamp::bounds) {
            Some([low, high]) => format!(", clamped to [{low}, {high}]"),
            None => String::new(),
        };
        Ok(vec![format!(
            "{}×{} filters over {} channels, strides {:?}, {:?} → {:?}{clamp}",
            g.kernel[0], g.kernel[1], g.channels, g.strides, g.input, g.output
        )])
    }

    fn validation(&self) -> Validation {
        Validation::Rounding
    }

    op_as_typed_op!();
}

impl EvalOp for NhwcDepthwise {
    fn eval(&self, _ctx: &EvalContext, inputs: TVec<TValue>) -> TractResult<TVec<TValue>> {
        let (input, bias) = args_2!(inputs);
        let g = &self.geometry;
        let bias = match bias.try_as_plain_ram()?.as_slice::<f32>()? {
            [one] => Cow::Owned(vec![*one; g.channels]),
            all => Cow::Borrowed(all),
        };
        let output = convolve(
            g,
            input.try_as_plain_ram()?.as_slice::<f32>()?,
            self.taps.try_as_plain_ram()?.as_slice::<f32>()?,
            &bias,
            self.clamp.map(Clamp::bounds),
        )?;
        let shape = [g.n, g.output[0], g.output[1], g.channels];
        let output = tract_ndarray::Array4::from_shape_vec(shape, output)?;
        Ok(tvec!(output.into_tensor().into_tvalue()))
    }

    fn eval_out_of_plan(&self, inputs: TVec<TValue>) -> TractResult<Option<TVec<TValue>>> {
        Ok(Some(self.eval(&EvalContext::out_of_plan(), inputs)?))
    }
}

impl TypedOp for NhwcDepthwise {
    fn output_facts(&self, inputs: &[&TypedFact]) -> TractResult<TVec<TypedFact>> {
        let g = &self.geometry;
        let expected = [g.n, g.input[0], g.input[1], g.channels];
        anyhow::ensure!(
            inputs.len() == 2
                && inputs[0].shape.as_concrete() == Some(&expected[..])
                && inputs.iter().all(|i| i.datum_type == f32::datum_type())
                && [1.to_dim(), g.channels.to_dim()].contains(&inputs[1].shape.volume()),
            "NhwcDepthwise expects an f32 {expected:?} input and {} or 1 bias",
            g.channels
        );
        Ok(tvec!(f32::fact([
            g.n,
            g.output[0],
            g.output[1],
            g.channels
        ])))
    }

    as_op!();
}

/// Replaces every f32 depthwise `Conv` of `model` with concrete shapes and constant filters
/// by `Move(c, last) → NhwcDepthwise → Move(last, c)`; returns how many it replaced.
pub fn rewrite(model: &mut TypedModel) -> TractResult<usize> {
    let mut replaced = 0;
    for id in model.eval_order()? {
        let node = model.node(id);
        let Some(conv) = node.op_as::<Conv>() else {
            continue;
        };
        let Some((op, c_axis)) = lower(model, node, conv)? else {
            continue;
        };
        let rank = model.outlet_fact(node.inputs[0])?.rank();
        let name = node.name.clone();
        let mut patch = TypedModelPatch::default();
        let x = patch.tap_model(model, node.inputs[0])?;
        let bias = patch.tap_model(model, node.inputs[2])?;
        let moved = c_axis != rank - 1;
        let x = if moved {
            let last = AxisOp::Move(c_axis, rank - 1);
            patch.wire_node(format!("{name}.channels_last"), last, &[x])?[0]
        } else {
            x
        };
        let mut y = patch.wire_node(&name, op, &[x, bias])?[0];
        if moved {
            let back = AxisOp::Move(rank - 1, c_axis);
            y = patch.wire_node(format!("{name}.channels_back"), back, &[y])?[0];
        }
        patch.shunt_outside(model, id.into(), y)?;
        patch.apply(model)?;
        replaced += 1;
    }
    Ok(replaced)
}

/// Folds every `Max(·, low)` then `Min(·, high)` with constant bounds that alone follows an
/// [`NhwcDepthwise`] of the decluttered `model` (no other node or model output reading the
/// values between them) into it; returns how many it folded.
pub fn fuse_clamps(model: &mut TypedModel) -> TractResult<usize> {
    let mut fused = 0;
    for id in model.eval_order()? {
        let node = model.node(id);
        let Some(op) = node
            .op_as::<NhwcDepthwise>()
            .filter(|op| op.clamp.is_none())
        else {
            continue;
        };
        let Some(max) = model.single_succ(id)? else {
            continue;
        };
        let Some(min) = model.single_succ(max.id)? else {
            continue;
        };
        // Folding the clamp in is only a saving when nothing else reads the unclamped or
        // half-clamped values.
        let read_elsewhere = [id, max.id]
            .iter()
            .any(|&n| model.outputs.contains(&OutletId::new(n, 0)));
        if read_elsewhere {
            continue;
        }
        let (Some(low), Some(high)) = (
            bound::<Max>(model, max, id)?,
            bound::<Min>(model, min, max.id)?,
        ) else {
            continue;
        };
        let clamped = NhwcDepthwise {
            clamp: Some(Clamp::new(low, high)),
            ..op.clone()
        };
        let mut patch = TypedModelPatch::default();
        let inputs = patch.taps(model, &node.inputs)?;
        let y = patch.wire_node(&node.name, clamped, &inputs)?;
        patch.shunt_outside(model, min.id.into(), y[0])?;
        patch.apply(model)?;
        fused += 1;
    }
    Ok(fused)
}

/// The constant scalar that `node`, a binary `Op` of `from`'s output, combines it with.
fn bound<Op: BinMiniOp>(
    model: &TypedModel,
    node: &TypedNode,
    from: usize,
) -> TractResult<Option<f32>> {
    let [a, b] = node.inputs[..] else {
        return Ok(None);
    };
    if !node
        .op_as::<TypedBinOp>()
        .is_some_and(|bin| bin.0.is::<Op>())
    {
        return Ok(None);
    }
    let other = match (a.node == from, b.node == from) {
        (true, false) => b,
        (false, true) => a,
        _ => return Ok(None),
    };
    let bound = model.outlet_fact(other)?.konst.clone();
    Ok(bound
        .filter(|t| t.datum_type() == f32::datum_type() && t.len() == 1)
        .and_then(|t| {
            t.try_as_plain_ram()
                .ok()?
                .as_slice::<f32>()
                .ok()?
                .first()
                .copied()
        }))
}

/// The op that replaces `conv` at `node`, with the channel axis of its input, if it is a
/// depthwise convolution this op runs.
fn lower(
    model: &TypedModel,
    node: &TypedNode,
    conv: &Conv,
) -> TractResult<Option<(NhwcDepthwise, usize)>> {
    let spec = &conv.pool_spec;
    let channels = spec.input_channels;
    let fact = model.outlet_fact(node.inputs[0])?;
    let depthwise = conv.q_params.is_none()
        && node.inputs.len() == 3
        && fact.datum_type == f32::datum_type()
        && conv.group == channels
        && spec.output_channels == channels
        && channels > 1
        && spec.kernel_shape.len() == 2
        && spec.kernel_shape.iter().product::<usize>() <= MAX_TAPS
        && spec.dilations().iter().all(|&d| d == 1);
    let bias = model.outlet_fact(node.inputs[2])?;
    let bias_fits = bias.datum_type == f32::datum_type()
        && [1.to_dim(), channels.to_dim()].contains(&bias.shape.volume());
    let (Some(shape), Some(kernel), true) = (
        fact.shape.as_concrete(),
        model.outlet_fact(node.inputs[1])?.konst.clone(),
        depthwise && bias_fits,
    ) else {
        return Ok(None);
    };
    let &[n, d1, d2, d3] = shape else {
        return Ok(None);
    };
    let (c_axis, hw) = match spec.data_format {
        DataFormat::NCHW => (1, [d2, d3]),
        DataFormat::NHWC => (3, [d1, d2]),
        DataFormat::CHW | DataFormat::HWC => return Ok(None),
    };
    if shape[c_axis] != channels || kernel.datum_type() != f32::datum_type() {
        return Ok(None);
    }
    let padding = spec.computed_padding(&hw);
    let kernel_hw = [spec.kernel_shape[0], spec.kernel_shape[1]];
    let strides = [spec.stride(0), spec.stride(1)];
    let geometry = Geometry {
        n,
        input: hw,
        output: [padding[0].convoluted, padding[1].convoluted],
        channels,
        kernel: kernel_hw,
        strides,
        pad_before: [padding[0].pad_before, padding[1].pad_before],
    };
    let Some(taps) = tap_major(&kernel, conv.kernel_fmt, channels, kernel_hw)? else {
        return Ok(None);
    };
    Ok(Some((
        NhwcDepthwise {
            geometry,
            taps: taps.into_arc_tensor(),
            clamp: None,
        },
        c_axis,
    )))
}

/// The filters of a depthwise `kernel` in `format` laid out `[kh · kw, c]`, or `None` if its
/// shape is not one filter per channel.
fn tap_major(
    kernel: &Tensor,
    format: KernelFormat,
    channels: usize,
    [kh, kw]: [usize; 2],
) -> TractResult<Option<Tensor>> {
    let view = kernel.to_plain_array_view::<f32>()?;
    let expected: [usize; 4] = match format {
        KernelFormat::OIHW => [channels, 1, kh, kw],
        KernelFormat::HWIO => [kh, kw, 1, channels],
        KernelFormat::OHWI => [channels, kh, kw, 1],
    };
    if view.shape() != expected {
        return Ok(None);
    }
    let mut taps = vec![0f32; kh * kw * channels];
    for (tap, row) in taps.chunks_exact_mut(channels).enumerate() {
        let (y, x) = (tap / kw, tap % kw);
        for (c, value) in row.iter_mut().enumerate() {
            *value = match format {
                KernelFormat::OIHW => view[[c, 0, y, x]],
                KernelFormat::HWIO => view[[y, x, 0, c]],
                KernelFormat::OHWI => view[[c, y, x, 0]],
            };
        }
    }
    Ok(Some(Tensor::from_shape(&[kh * kw, channels], &taps)?))
}

/// Checks the buffers against `g`, then runs the kernel for this CPU; returns the output
/// `[n, oh, ow, c]`. It is written once, in order, so it is never zeroed first.
fn convolve(
    g: &Geometry,
    input: &[f32],
    taps: &[f32],
    bias: &[f32],
    clamp: Option<[f32; 2]>,
) -> TractResult<Vec<f32>> {
    let c = g.channels;
    let len = g.n * g.output[0] * g.output[1] * c;
    anyhow::ensure!(
        input.len() == g.n * g.input[0] * g.input[1] * c
            && taps.len() == g.kernel[0] * g.kernel[1] * c
            && g.kernel[0] * g.kernel[1] <= MAX_TAPS
            && bias.len() == c,
        "NhwcDepthwise: buffers do not match {g:?}"
    );
    let mut output = Vec::with_capacity(len);
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has AVX2 and FMA, the only requirement of `convolve_avx2_fma`.
        unsafe { convolve_avx2_fma(g, input, taps, bias, clamp, &mut output) };
    } else {
        convolve_with::<Baseline>(g, input, taps, bias, clamp, &mut output);
    }
    #[cfg(not(target_arch = "x86_64"))]
    convolve_with::<Baseline>(g, input, taps, bias, clamp, &mut output);
    anyhow::ensure!(
        output.len() == len,
        "NhwcDepthwise: {} outputs for {g:?}",
        output.len()
    );
    Ok(output)
}

/// [`convolve_with`] compiled for AVX2 and FMA.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn convolve_avx2_fma(
    g: &Geometry,
    input: &[f32],
    taps: &[f32],
    bias: &[f32],
    clamp: Option<[f32; 2]>,
    output: &mut Vec<f32>,
) {
    convolve_with::<Fused>(g, input, taps, bias, clamp, output);
}

/// How an accumulator takes one product.
trait MultiplyAdd {
    fn multiply_add(acc: f32, a: f32, b: f32) -> f32;
}

/// `acc + a · b`, rounded twice: the baseline x86-64 has no FMA instruction, and `mul_add`
/// without one is a library call.
struct Baseline;

impl MultiplyAdd for Baseline {
    #[inline(always)]
    fn multiply_add(acc: f32, a: f32, b: f32) -> f32 {
        acc + a * b
    }
}

/// `acc + a · b` rounded once, for code compiled with FMA.
#[cfg(target_arch = "x86_64")]
struct Fused;

#[cfg(target_arch = "x86_64")]
impl MultiplyAdd for Fused {
    #[inline(always)]
    fn multiply_add(acc: f32, a: f32, b: f32) -> f32 {
        a.mul_add(b, acc)
    }
}

/// Every output of `g`, appended to `output` position after position, the channels of each
/// 32, then 8, then 1 at a time.
#[inline(always)]
fn convolve_with<M: MultiplyAdd>(
    g: &Geometry,
    input: &[f32],
    taps: &[f32],
    bias: &[f32],
    clamp: Option<[f32; 2]>,
    output: &mut Vec<f32>,
) {
    let c = g.channels;
    let [h, w] = g.input;
    let [kh, kw] = g.kernel;
    // (tap, input) offsets of every tap relative to a window's first input position.
    let mut window = [(0usize, 0usize); MAX_TAPS];
    for (tap, read) in window.iter_mut().take(kh * kw).enumerate() {
        *read = (tap * c, ((tap / kw) * w + tap % kw) * c);
    }
    let window = window.get(..kh * kw).unwrap_or(&[]);
    let first = |o: usize, axis: usize| (o * g.strides[axis]).checked_sub(g.pad_before[axis]);
    let mut border = [(0usize, 0usize); MAX_TAPS];
    for image in input.chunks_exact(h * w * c) {
        for oy in 0..g.output[0] {
            let y0 = first(oy, 0).filter(|&y| y + kh <= h);
            for ox in 0..g.output[1] {
                // A window inside the input reads `window` from its first input position;
                // one over the padding reads the taps inside, from the image's start.
                let (reads, base) = match (y0, first(ox, 1).filter(|&x| x + kw <= w)) {
                    (Some(y0), Some(x0)) => (window, (y0 * w + x0) * c),
                    _ => {
                        let mut count = 0;
                        for (ky, iy) in inside(oy, g.strides[0], g.pad_before[0], kh, h) {
                            for (kx, ix) in inside(ox, g.strides[1], g.pad_before[1], kw, w) {
                                if let Some(read) = border.get_mut(count) {
                                    *read = ((ky * kw + kx) * c, (iy * w + ix) * c);
                                    count += 1;
                                }
                            }
                        }
                        (border.get(..count).unwrap_or(&[]), 0)
                    }
                };
                let mut c0 = 0;
                while c0 + 32 <= c {
                    output.extend(channels::<M, 32>(bias, taps, image, reads, base, c0, clamp));
                    c0 += 32;
                }
                while c0 + 8 <= c {
                    output.extend(channels::<M, 8>(bias, taps, image, reads, base, c0, clamp));
                    c0 += 8;
                }
                while c0 < c {
                    output.extend(channels::<M, 1>(bias, taps, image, reads, base, c0, clamp));
                    c0 += 1;
                }
            }
        }
    }
}

/// The taps `(k, i)` of one axis for output position `o`: `k` the tap, `i = o · stride + k −
/// pad` the input position, kept when inside `0..len`.
#[inline(always)]
fn inside(
    o: usize,
    stride: usize,
    pad: usize,
    taps: usize,
    len: usize,
) -> impl Iterator<Item = (usize, usize)> + Clone {
    let start = o * stride;
    (0..taps).filter_map(move |k| {
        (start + k)
            .checked_sub(pad)
            .filter(|&i| i < len)
            .map(|i| (k, i))
    })
}

/// Channels `c0 .. c0 + B` of one output position: the bias, then `tap · input` for every
/// `(tap, input)` offset pair of `reads` (the inputs from `base + c0`), accumulated in registers.
#[inline(always)]
fn channels<M: MultiplyAdd, const B: usize>(
    bias: &[f32],
    taps: &[f32],
    image: &[f32],
    reads: &[(usize, usize)],
    base: usize,
    c0: usize,
    clamp: Option<[f32; 2]>,
) -> [f32; B] {
    fn lanes<const B: usize>(buffer: &[f32], at: usize) -> Option<&[f32; B]> {
        buffer.get(at..).and_then(|s| s.first_chunk::<B>())
    }
    let mut acc = lanes::<B>(bias, c0).copied().unwrap_or([0.0; B]);
    for &(tap, at) in reads {
        if let (Some(k), Some(x)) = (
            lanes::<B>(taps, tap + c0),
            lanes::<B>(image, base + at + c0),
        ) {
            for i in 0..B {
                acc[i] = M::multiply_add(acc[i], k[i], x[i]);
            }
        }
    }
    if let Some([low, high]) = clamp {
        for a in &mut acc {
            *a = a.max(low).min(high);
        }
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;
    use Clip::{Off, Relu6, Shared};
    use DataFormat::{NCHW, NHWC};
    use PaddingSpec::{SameLower, SameUpper, Valid};
    use tract_onnx::tract_core::ops::cnn::{PaddingSpec, PoolSpec};
    use tract_onnx::tract_core::ops::math;

    /// One depthwise convolution: `[n, c, h, w]` input, `k × k` filters.
    struct Case {
        n: usize,
        c: usize,
        hw: [usize; 2],
        k: usize,
        stride: usize,
        padding: PaddingSpec,
        /// Followed by a ReLU6 (`Max` 0, `Min` 6); `Shared`: the `Max` feeds a second output.
        clip: Clip,
        /// `NCHW` (ONNX's layout) or `NHWC`.
        layout: DataFormat,
    }

    #[derive(PartialEq)]
    enum Clip {
        Off,
        Relu6,
        Shared,
    }

    /// The model of `case` and an input for it, with values in about [-1, 1].
    fn model(case: &Case) -> (TypedModel, Tensor) {
        let Case {
            n,
            c,
            hw: [h, w],
            k,
            stride,
            ..
        } = *case;
        let wave =
            |len: usize, f: f32| -> Vec<f32> { (0..len).map(|i| (i as f32 * f).sin()).collect() };
        let shape = match case.layout {
            NHWC => [n, h, w, c],
            _ => [n, c, h, w],
        };
        let mut model = TypedModel::default();
        let x = model.add_source("x", f32::fact(shape)).unwrap();
        let kernel = Tensor::from_shape(&[c, 1, k, k], &wave(c * k * k, 0.37)).unwrap();
        let kernel = model.add_const("kernel", kernel).unwrap();
        let bias = model.add_const("bias", Tensor::from_shape(&[c], &wave(c, 1.3)).unwrap());
        let conv = Conv {
            pool_spec: PoolSpec {
                data_format: case.layout,
                kernel_shape: tvec!(k, k),
                padding: case.padding.clone(),
                dilations: None,
                strides: Some(tvec!(stride, stride)),
                input_channels: c,
                output_channels: c,
            },
            kernel_fmt: KernelFormat::OIHW,
            group: c,
            q_params: None,
        };
        let y = model
            .wire_node("dw", conv, &[x, kernel, bias.unwrap()])
            .unwrap();
        let outputs = if case.clip == Off {
            y
        } else {
            let scalar = |v: f32| Tensor::from_shape(&[1, 1, 1, 1], &[v]).unwrap();
            let low = model.add_const("low", scalar(0.0)).unwrap();
            let high = model.add_const("high", scalar(6.0)).unwrap();
            let max = model.wire_node("max", math::max(), &[y[0], low]).unwrap();
            let min = model
                .wire_node("min", math::min(), &[max[0], high])
                .unwrap();
            if case.clip == Shared {
                tvec![min[0], max[0]]
            } else {
                min
            }
        };
        model.select_output_outlets(&outputs).unwrap();
        let input = Tensor::from_shape(&shape, &wave(n * c * h * w, 0.71)).unwrap();
        (model, input)
    }

    fn run(model: TypedModel, input: &Tensor) -> Vec<Tensor> {
        let plan = model.into_optimized().unwrap().into_runnable().unwrap();
        let outputs = plan.run(tvec!(input.clone().into())).unwrap();
        outputs.into_iter().map(|o| o.into_tensor()).collect()
    }

    /// `case` run by lense's op (rewritten, decluttered, clamps fused) equals tract's own
    /// depthwise convolution within float rounding, and the op took `fused` clamps.
    fn assert_matches_tract(case: Case, fused: usize) {
        let (model, input) = model(&case);
        let want = run(model.clone(), &input);
        let mut ours = model;
        assert_eq!(rewrite(&mut ours).unwrap(), 1);
        let mut ours = ours.into_decluttered().unwrap();
        assert_eq!(fuse_clamps(&mut ours).unwrap(), fused);
        assert!(ours.nodes.iter().any(|n| n.op_is::<NhwcDepthwise>()));
        let got = run(ours, &input);
        assert_eq!(got.len(), want.len());
        for (got, want) in got.iter().zip(&want) {
            assert_eq!(got.shape(), want.shape());
            let got = got.try_as_plain_ram().unwrap();
            let want = want.try_as_plain_ram().unwrap();
            let (got, want) = (
                got.as_slice::<f32>().unwrap(),
                want.as_slice::<f32>().unwrap(),
            );
            let worst = got
                .iter()
                .zip(want)
                .map(|(g, w)| (g - w).abs())
                .fold(0.0, f32::max);
            assert!(worst <= 1e-5, "max |lense − tract| = {worst}");
            assert!(want.iter().any(|&v| v != 0.0));
        }
    }

    /// The case of batch `n`, `c` channels, `hw`, `k × k` filters at `stride`.
    fn case(
        [n, c, k, stride]: [usize; 4],
        hw: [usize; 2],
        padding: PaddingSpec,
        clip: Clip,
        layout: DataFormat,
    ) -> Case {
        Case {
            n,
            c,
            hw,
            k,
            stride,
            padding,
            clip,
            layout,
        }
    }

    #[test]
    fn matches_tract_at_every_geometry_and_padding() {
        let mut cases = vec![
            // 3 × 3, same padding, channels-last: the ReLU6 is folded in.
            (case([2, 40, 3, 1], [9, 7], SameUpper, Relu6, NHWC), 1),
            // 5 × 5 at stride 2 over 77 channels: two blocks of 32, one of 8, five single.
            (case([3, 77, 5, 2], [11, 6], SameUpper, Off, NCHW), 0),
            // A ReLU6 whose `Max` is also a model output stays apart.
            (case([1, 16, 3, 1], [4, 4], SameUpper, Shared, NHWC), 0),
        ];
        // NCHW: the move back to the model's layout stands between the op and the clip,
        // which therefore stays apart.
        for padding in [
            PaddingSpec::Explicit(tvec!(1, 0), tvec!(0, 2)),
            Valid,
            SameLower,
        ] {
            cases.push((case([1, 8, 3, 2], [6, 5], padding, Relu6, NCHW), 0));
        }
        for (case, fused) in cases {
            assert_matches_tract(case, fused);
        }
    }

    #[test]
    fn a_grouped_convolution_is_left_to_tract() {
        let plain = case([1, 8, 3, 1], [4, 4], Valid, Off, NCHW);
        let (mut model, _) = model(&plain);
        let id = model.node_id_by_name("dw").unwrap();
        let mut conv = model.node(id).op_as::<Conv>().unwrap().clone();
        conv.group = 4;
        conv.pool_spec.input_channels = 8;
        let kernel = model.node(id).inputs[1];
        let grouped = Tensor::from_shape(&[8, 2, 3, 3], &[0.5f32; 144]).unwrap();
        model.node_mut(kernel.node).op = Box::new(
            tract_onnx::tract_core::ops::konst::Const::new(grouped.into_arc_tensor()).unwrap(),
        );
        model.node_mut(id).op = Box::new(conv);
        assert_eq!(rewrite(&mut model).unwrap(), 0);
    }

    #[test]
    fn the_baseline_kernel_matches_the_one_this_cpu_runs() {
        let g = Geometry {
            n: 2,
            input: [7, 6],
            output: [4, 3],
            channels: 45,
            kernel: [3, 3],
            strides: [2, 2],
            pad_before: [1, 1],
        };
        let wave =
            |len: usize, f: f32| -> Vec<f32> { (0..len).map(|i| (i as f32 * f).sin()).collect() };
        let input = wave(2 * 7 * 6 * 45, 0.3);
        let (taps, bias) = (wave(9 * 45, 0.7), wave(45, 1.1));
        let dispatched = convolve(&g, &input, &taps, &bias, Some([0.0, 6.0])).unwrap();
        let mut baseline = Vec::new();
        convolve_with::<Baseline>(&g, &input, &taps, &bias, Some([0.0, 6.0]), &mut baseline);
        assert_eq!(baseline.len(), 2 * 4 * 3 * 45);
        for (a, b) in baseline.iter().zip(&dispatched) {
            assert!((a - b).abs() <= 1e-5, "{a} against {b}");
        }
        assert!(baseline.iter().any(|&v| v > 0.0));
        let short = convolve(&g, &input[1..], &taps, &bias, None);
        assert!(short.is_err(), "an input of the wrong length is an error");
    }
}
