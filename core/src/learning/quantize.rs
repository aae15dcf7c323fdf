//! Quantised instances: a stored feature vector kept as one `u8` or `u16` code per bin with
//! a per-vector affine scale, a quarter or half of its `f32` size (issue 14; the paper keeps
//! every instance in full precision, §3.2).
//!
//! A vector `v` of dimension `d` is stored as `min = minᵢ vᵢ`, `step = (maxᵢ vᵢ − min) / M`
//! (`M` = 255 or 65 535) and codes `cᵢ = round((vᵢ − min) / step)`; it reads back as
//! `min + step · cᵢ`. The smallest bin comes back exactly, so a histogram's empty bins stay
//! exactly zero (the χ² and KL distances skip or floor zero bins); every other bin is within
//! `step / 2` of its value. A constant vector has `step = 0` and reads back exactly.
//! Non-finite bins (which no descriptor produces) are stored as `min`.
//!
//! [`Features`] is what a memory hands the k-NN: a borrowed vector in whichever form it is
//! stored; [`crate::learning::distance::Distance::between`] compares two of them without
//! decoding into a buffer. [`Code`] is the element type a memory stores (`f32`, `u16`, `u8`),
//! so the type of a memory says what each instance costs.

use crate::Error;
use serde::{Deserialize, Serialize};

/// How a memory stores its feature vectors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum Quantization {
    /// Full precision: 4 bytes a bin.
    #[default]
    Off,
    /// 2 bytes a bin plus 8 bytes of scale per vector.
    U16,
    /// 1 byte a bin plus 8 bytes of scale per vector.
    U8,
}

impl Quantization {
    /// Every setting, full precision first.
    pub const ALL: [Quantization; 3] = [Quantization::Off, Quantization::U16, Quantization::U8];

    /// The name used on the command line and in summaries.
    pub const fn name(self) -> &'static str {
        match self {
            Quantization::Off => "off",
            Quantization::U16 => "u16",
            Quantization::U8 => "u8",
        }
    }

    /// The setting called `name` (see [`Quantization::name`]).
    pub fn from_name(name: &str) -> Option<Quantization> {
        Quantization::ALL.into_iter().find(|q| q.name() == name)
    }

    /// Bytes of one stored bin.
    pub const fn code_bytes(self) -> usize {
        match self {
            Quantization::Off => 4,
            Quantization::U16 => 2,
            Quantization::U8 => 1,
        }
    }

    /// Bytes of the per-vector scale (`min`, `step` as f32).
    pub const fn scale_bytes(self) -> usize {
        match self {
            Quantization::Off => 0,
            _ => 8,
        }
    }

    /// Bytes of one saved record of dimension `dim`: the scale, then the codes, little
    /// endian (`learning::persist`); `None` on overflow.
    pub const fn record_len(self, dim: usize) -> Option<usize> {
        match dim.checked_mul(self.code_bytes()) {
            Some(codes) => codes.checked_add(self.scale_bytes()),
            None => None,
        }
    }
}

/// The affine map of a quantised vector: bin `i` is `min + step · codeᵢ`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Affine {
    /// The vector's smallest bin, exactly.
    pub min: f32,
    /// Value of one code unit.
    pub step: f32,
}

impl Affine {
    /// The value of `code`.
    #[inline]
    pub fn value(self, code: f32) -> f32 {
        self.min + self.step * code
    }

    /// The scale as saved: `min` then `step`, f32 little endian.
    pub fn to_le_bytes(self) -> [u8; 8] {
        let mut out = [0u8; 8];
        let (a, b) = out.split_at_mut(4);
        a.copy_from_slice(&self.min.to_le_bytes());
        b.copy_from_slice(&self.step.to_le_bytes());
        out
    }

    /// The scale [`Affine::to_le_bytes`] wrote; `None` unless `bytes` has 8 bytes.
    pub fn from_le_bytes(bytes: &[u8]) -> Option<Affine> {
        let min: [u8; 4] = bytes.get(..4)?.try_into().ok()?;
        let step: [u8; 4] = bytes.get(4..8)?.try_into().ok()?;
        (bytes.len() == 8).then(|| Affine {
            min: f32::from_le_bytes(min),
            step: f32::from_le_bytes(step),
        })
    }

    /// The scale that maps `values` onto codes `0..=max_code`.
    fn fit(values: &[f32], max_code: f32) -> Affine {
        let finite = values.iter().copied().filter(|v| v.is_finite());
        let (lo, hi) = finite.fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        if lo > hi {
            return Affine::default();
        }
        let step = (hi - lo) / max_code;
        Affine {
            min: lo,
            step: if step.is_finite() && step > 0.0 {
                step
            } else {
                0.0
            },
        }
    }

    /// The code of `value`, in `0..=max_code`.
    fn code(self, value: f32, max_code: f32) -> f32 {
        if self.step > 0.0 && value.is_finite() {
            libm::roundf((value - self.min) / self.step).clamp(0.0, max_code)
        } else {
            0.0
        }
    }
}

/// A stored feature vector, borrowed in the form its memory keeps it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Features<'a> {
    /// Full precision.
    F32(&'a [f32]),
    /// 16-bit codes and their scale.
    U16(&'a [u16], Affine),
    /// 8-bit codes and their scale.
    U8(&'a [u8], Affine),
}

impl<'a> Features<'a> {
    /// The bins' values, in order.
    pub fn bins(&self) -> Bins<'a> {
        match *self {
            Features::F32(v) => Bins::F32(v.iter()),
            Features::U16(c, a) => Bins::U16(c.iter(), a),
            Features::U8(c, a) => Bins::U8(c.iter(), a),
        }
    }

    /// Writes the saved record (scale, then codes, little endian; [`Quantization::record_len`]
    /// bytes) through `out`, a few bytes at a time.
    pub fn write_le<E>(&self, mut out: impl FnMut(&[u8]) -> Result<(), E>) -> Result<(), E> {
        match self {
            Features::F32(v) => v.iter().try_for_each(|x| out(&x.to_le_bytes())),
            Features::U16(c, a) => {
                out(&a.to_le_bytes())?;
                c.iter().try_for_each(|x| out(&x.to_le_bytes()))
            }
            Features::U8(c, a) => {
                out(&a.to_le_bytes())?;
                out(c)
            }
        }
    }
}

/// The values of a [`Features`]' bins.
#[derive(Debug, Clone)]
pub enum Bins<'a> {
    /// Full-precision bins.
    F32(core::slice::Iter<'a, f32>),
    /// 16-bit codes and their scale.
    U16(core::slice::Iter<'a, u16>, Affine),
    /// 8-bit codes and their scale.
    U8(core::slice::Iter<'a, u8>, Affine),
}

impl Iterator for Bins<'_> {
    type Item = f32;
    #[inline]
    fn next(&mut self) -> Option<f32> {
        match self {
            Bins::F32(it) => it.next().copied(),
            Bins::U16(it, a) => it.next().map(|&c| a.value(f32::from(c))),
            Bins::U8(it, a) => it.next().map(|&c| a.value(f32::from(c))),
        }
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        match self {
            Bins::F32(it) => it.size_hint(),
            Bins::U16(it, _) => it.size_hint(),
            Bins::U8(it, _) => it.size_hint(),
        }
    }
}

/// Exact: the bins are a slice's.
impl ExactSizeIterator for Bins<'_> {}

/// The element type a memory stores per bin: `f32` (full precision), `u16` or `u8`.
pub trait Code: Copy + Default + core::fmt::Debug + 'static {
    /// The quantisation this code implements.
    const QUANTIZATION: Quantization;
    /// The per-vector scale: nothing for `f32`, an [`Affine`] for the integer codes.
    type Scale: Copy + Default + core::fmt::Debug + PartialEq;
    /// The scale that encodes `values`.
    fn fit(values: &[f32]) -> Self::Scale;
    /// Encodes `values` into `codes` (as many as the shorter has) with `scale`, which
    /// [`Code::fit`] computed from the whole vector, so a vector can be encoded in pieces.
    fn encode_with(values: &[f32], scale: Self::Scale, codes: &mut [Self]);
    /// Encodes `values` into `codes` (same length, checked by the caller) and returns the
    /// scale.
    fn encode(values: &[f32], codes: &mut [Self]) -> Self::Scale {
        let scale = Self::fit(values);
        Self::encode_with(values, scale, codes);
        scale
    }
    /// The stored vector `codes` with its `scale`.
    fn features(codes: &[Self], scale: Self::Scale) -> Features<'_>;
    /// Decodes one little-endian code ([`Quantization::code_bytes`] bytes).
    fn from_le(bytes: &[u8]) -> Option<Self>;
    /// Reads the scale from the start of a saved record (its first
    /// [`Quantization::scale_bytes`] bytes).
    fn scale_from_le(bytes: &[u8]) -> Option<Self::Scale>;
    /// Words of type `Self` a scale takes where a memory keeps it next to the codes
    /// (a flash region of such words, [`crate::learning::flash`]): its 8 bytes, or none.
    const SCALE_WORDS: usize;
    /// Writes `scale` as [`Code::SCALE_WORDS`] words (little endian, as saved) into `out`.
    fn scale_to_words(scale: Self::Scale, out: &mut [Self]);
    /// The scale [`Code::scale_to_words`] wrote into `words`.
    fn scale_from_words(words: &[Self]) -> Option<Self::Scale>;
}

impl Code for f32 {
    const QUANTIZATION: Quantization = Quantization::Off;
    type Scale = ();
    fn fit(_: &[f32]) {}
    fn encode_with(values: &[f32], _: (), codes: &mut [f32]) {
        for (c, v) in codes.iter_mut().zip(values) {
            *c = *v;
        }
    }
    fn features(codes: &[f32], _: ()) -> Features<'_> {
        Features::F32(codes)
    }
    fn from_le(bytes: &[u8]) -> Option<f32> {
        Some(f32::from_le_bytes(bytes.try_into().ok()?))
    }
    fn scale_from_le(bytes: &[u8]) -> Option<()> {
        bytes.is_empty().then_some(())
    }
    const SCALE_WORDS: usize = 0;
    fn scale_to_words(_: (), _: &mut [f32]) {}
    fn scale_from_words(words: &[f32]) -> Option<()> {
        words.is_empty().then_some(())
    }
}

impl Code for u16 {
    const QUANTIZATION: Quantization = Quantization::U16;
    type Scale = Affine;
    fn fit(values: &[f32]) -> Affine {
        Affine::fit(values, f32::from(u16::MAX))
    }
    fn encode_with(values: &[f32], scale: Affine, codes: &mut [u16]) {
        for (c, &v) in codes.iter_mut().zip(values) {
            // In 0..=65 535 by construction: the cast cannot truncate.
            *c = scale.code(v, f32::from(u16::MAX)) as u16;
        }
    }
    fn features(codes: &[u16], scale: Affine) -> Features<'_> {
        Features::U16(codes, scale)
    }
    fn from_le(bytes: &[u8]) -> Option<u16> {
        Some(u16::from_le_bytes(bytes.try_into().ok()?))
    }
    fn scale_from_le(bytes: &[u8]) -> Option<Affine> {
        Affine::from_le_bytes(bytes)
    }
    const SCALE_WORDS: usize = 4;
    fn scale_to_words(scale: Affine, out: &mut [u16]) {
        for (w, b) in out.iter_mut().zip(scale.to_le_bytes().chunks_exact(2)) {
            *w = u16::from_le_bytes([b[0], b[1]]);
        }
    }
    fn scale_from_words(words: &[u16]) -> Option<Affine> {
        let mut bytes = [0u8; 8];
        if words.len() != 4 {
            return None;
        }
        for (b, w) in bytes.chunks_exact_mut(2).zip(words) {
            b.copy_from_slice(&w.to_le_bytes());
        }
        Affine::from_le_bytes(&bytes)
    }
}

impl Code for u8 {
    const QUANTIZATION: Quantization = Quantization::U8;
    type Scale = Affine;
    fn fit(values: &[f32]) -> Affine {
        Affine::fit(values, f32::from(u8::MAX))
    }
    fn encode_with(values: &[f32], scale: Affine, codes: &mut [u8]) {
        for (c, &v) in codes.iter_mut().zip(values) {
            // In 0..=255 by construction: the cast cannot truncate.
            *c = scale.code(v, f32::from(u8::MAX)) as u8;
        }
    }
    fn features(codes: &[u8], scale: Affine) -> Features<'_> {
        Features::U8(codes, scale)
    }
    fn from_le(bytes: &[u8]) -> Option<u8> {
        match bytes {
            [b] => Some(*b),
            _ => None,
        }
    }
    fn scale_from_le(bytes: &[u8]) -> Option<Affine> {
        Affine::from_le_bytes(bytes)
    }
    const SCALE_WORDS: usize = 8;
    fn scale_to_words(scale: Affine, out: &mut [u8]) {
        for (w, b) in out.iter_mut().zip(scale.to_le_bytes()) {
            *w = b;
        }
    }
    fn scale_from_words(words: &[u8]) -> Option<Affine> {
        Affine::from_le_bytes(words)
    }
}

/// Splits a saved record of `codes.len()` bins in the layout of `C` into its scale, decoding
/// the codes into `codes`. Fails with [`Error::DimensionMismatch`] on a wrong length.
pub fn decode_record<C: Code>(record: &[u8], codes: &mut [C]) -> Result<C::Scale, Error> {
    let q = C::QUANTIZATION;
    let dim = codes.len();
    if Some(record.len()) != q.record_len(dim) {
        return Err(Error::DimensionMismatch {
            expected: dim,
            got: record.len().saturating_sub(q.scale_bytes()) / q.code_bytes(),
        });
    }
    let (scale, body) = record.split_at(q.scale_bytes());
    let scale = C::scale_from_le(scale).ok_or(Error::Malformed("record scale"))?;
    for (c, b) in codes.iter_mut().zip(body.chunks_exact(q.code_bytes())) {
        *c = C::from_le(b).ok_or(Error::Malformed("record code"))?;
    }
    Ok(scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip<C: Code, const D: usize>(values: [f32; D]) -> [f32; D] {
        let mut codes = [C::default(); D];
        let scale = C::encode(&values, &mut codes);
        let mut out = [0.0; D];
        for (o, v) in out.iter_mut().zip(C::features(&codes, scale).bins()) {
            *o = v;
        }
        out
    }

    #[test]
    fn u8_codes_by_hand() {
        // min 0, max 1: step 1/255; 0.6 → 153, 0.25 → round(63.75) = 64.
        let values = [0.0, 0.6, 1.0, 0.25];
        let mut codes = [0u8; 4];
        let scale = u8::encode(&values, &mut codes);
        assert_eq!(scale.min, 0.0);
        assert_eq!(scale.step, 1.0 / 255.0);
        assert_eq!(codes, [0, 153, 255, 64]);
        let back = round_trip::<u8, 4>(values);
        assert_eq!(back[0], 0.0, "the smallest bin is exact");
        for (b, v) in back.iter().zip(values) {
            assert!((b - v).abs() <= 0.5 / 255.0 + 1e-7, "{b} vs {v}");
        }
    }

    #[test]
    fn u16_error_is_half_a_step() {
        let values = [0.1, 0.37, 0.0, 0.9, 0.42];
        let back = round_trip::<u16, 5>(values);
        let step = 0.9 / 65535.0;
        for (b, v) in back.iter().zip(values) {
            assert!((b - v).abs() <= step / 2.0 + 1e-7, "{b} vs {v}");
        }
        assert_eq!(back[2], 0.0);
    }

    #[test]
    fn constant_negative_and_non_finite_vectors() {
        assert_eq!(round_trip::<u8, 3>([0.3; 3]), [0.3; 3]);
        assert_eq!(round_trip::<u8, 3>([0.0; 3]), [0.0; 3]);
        // Negative values: min −2, max 2.
        let back = round_trip::<u8, 3>([-2.0, 0.0, 2.0]);
        assert_eq!(back[0], -2.0);
        assert!((back[2] - 2.0).abs() < 1e-6);
        // NaN and infinities are stored as min; the finite bins keep their scale.
        let back = round_trip::<u8, 4>([f32::NAN, 1.0, f32::INFINITY, 0.5]);
        assert_eq!(back, [0.5, 1.0, 0.5, 0.5]);
        assert_eq!(round_trip::<u16, 2>([f32::NAN; 2]), [0.0; 2]);
        // The f32 "code" is the value itself.
        assert_eq!(round_trip::<f32, 2>([0.1, f32::MAX]), [0.1, f32::MAX]);
    }

    #[test]
    fn records_round_trip_and_wrong_lengths_are_refused() {
        let values = [0.25, 0.5, 0.125];
        let mut codes = [0u16; 3];
        let scale = u16::encode(&values, &mut codes);
        let mut record = [0u8; 14];
        let mut at = 0;
        Features::U16(&codes, scale)
            .write_le(|b: &[u8]| {
                record[at..at + b.len()].copy_from_slice(b);
                at += b.len();
                Ok::<(), ()>(())
            })
            .unwrap();
        assert_eq!(Some(at), Quantization::U16.record_len(3));
        let mut back = [0u16; 3];
        assert_eq!(decode_record(&record, &mut back), Ok(scale));
        assert_eq!(back, codes);
        assert!(matches!(
            decode_record(&record[..13], &mut back),
            Err(Error::DimensionMismatch { expected: 3, .. })
        ));
        let mut f = [0.0f32; 2];
        assert_eq!(decode_record(&[0, 0, 128, 63, 0, 0, 0, 64], &mut f), Ok(()));
        assert_eq!(f, [1.0, 2.0]);
    }

    #[test]
    fn scales_round_trip_through_region_words() {
        let scale = Affine {
            min: -0.25,
            step: 3.5e-3,
        };
        let mut w16 = [0u16; 4];
        u16::scale_to_words(scale, &mut w16);
        assert_eq!(u16::scale_from_words(&w16), Some(scale));
        let mut w8 = [0u8; 8];
        u8::scale_to_words(scale, &mut w8);
        assert_eq!(w8, scale.to_le_bytes(), "u8 words are the saved bytes");
        assert_eq!(u8::scale_from_words(&w8), Some(scale));
        assert_eq!(u8::scale_from_words(&w8[..7]), None);
        assert_eq!(f32::scale_from_words(&[]), Some(()));
    }

    #[test]
    fn names_and_sizes() {
        for q in Quantization::ALL {
            assert_eq!(Quantization::from_name(q.name()), Some(q));
        }
        assert_eq!(Quantization::from_name("u4"), None);
        // ESF (640 bins): 2 560 bytes in full precision, 648 at u8, 1 288 at u16.
        assert_eq!(Quantization::Off.record_len(640), Some(2560));
        assert_eq!(Quantization::U8.record_len(640), Some(648));
        assert_eq!(Quantization::U16.record_len(640), Some(1288));
        assert_eq!(Quantization::U8.record_len(usize::MAX), None);
    }
}
