//! Instance memories kept where firmware keeps them: in flash, read in place
//! (`../shared/spec/protocol.md` §3.1 for what a memory stores).
//!
//! A microcontroller's RAM is too small for the instances of three members (ESF, GOOD and
//! VFH: 1 191 floats, 4 764 bytes, per view), its flash is not. [`FlashMemory`] is a
//! [`Storage`] whose feature vectors live in a [`FlashRegion`] the firmware provides: the
//! k-NN reads them in place, teaching appends by programming the region, and RAM holds only
//! one category id per instance (a quantised memory keeps each vector's scale in the region
//! too, before its codes). The region
//! is a small trait so that a firmware can back it by its flash controller; `&mut [W]`
//! implements it for memory-mapped writable storage (RAM, or the SSRAM an emulator maps
//! where a part has flash). Its word type is the memory's code: `f32`, or `u16`/`u8` for a
//! quantised memory ([`crate::learning::quantize`]), a half or a quarter of the flash.

use crate::{
    Error,
    learning::{
        labels::CategoryId,
        memory::Storage,
        quantize::{Code, Features, Quantization},
    },
};

/// Words programmed per step when moving or decoding records, so no record is ever copied
/// whole into RAM.
const CHUNK: usize = 16;

/// A flash-like region of words of type `W` (`f32` by default): read in place like memory,
/// changed only by programming words.
pub trait FlashRegion<W = f32> {
    /// The region's words, read in place.
    fn words(&self) -> &[W];
    /// Programs `words` at word offset `at`. Fails, changing nothing, when they do not fit
    /// or the region cannot be written. A driver for NOR flash, which programs only erased
    /// words, implements rewriting (used by [`Storage::remove`]) with its sector buffer.
    fn program(&mut self, at: usize, words: &[W]) -> Result<(), Error>;
}

impl<W: Copy> FlashRegion<W> for &mut [W] {
    fn words(&self) -> &[W] {
        self
    }
    fn program(&mut self, at: usize, words: &[W]) -> Result<(), Error> {
        let got = self.len();
        let end = at.checked_add(words.len()).ok_or(Error::BufferTooSmall {
            needed: usize::MAX,
            got,
        })?;
        self.get_mut(at..end)
            .ok_or(Error::BufferTooSmall { needed: end, got })?
            .copy_from_slice(words);
        Ok(())
    }
}

/// A memory of at most `N` instances of dimension `dim` whose features live in the region
/// `F`, words of type `C`, and whose category ids, `2 · N` bytes, live in RAM. Each
/// instance takes [`FlashMemory::stride`] words of the region: a quantised one its scale
/// ([`Code::SCALE_WORDS`] words, the 8 bytes a saved record starts with) then its codes, a
/// full-precision one its `dim` values.
#[derive(Debug)]
pub struct FlashMemory<F, const N: usize, C: Code = f32> {
    region: F,
    dim: usize,
    labels: heapless::Vec<CategoryId, N>,
    code: core::marker::PhantomData<C>,
}

impl<F: FlashRegion<C>, const N: usize, C: Code> FlashMemory<F, N, C> {
    /// An empty memory over `region` (whatever it held is ignored). Fails when `dim` is zero
    /// or the region has fewer than [`FlashMemory::words_needed`] words.
    pub fn new(region: F, dim: usize) -> Result<Self, Error> {
        if dim == 0 {
            return Err(Error::InvalidParameter("dimension must be positive"));
        }
        let got = region.words().len();
        let needed = Self::words_needed(dim);
        if needed == usize::MAX || got < needed {
            return Err(Error::BufferTooSmall { needed, got });
        }
        Ok(FlashMemory {
            region,
            dim,
            labels: heapless::Vec::new(),
            code: core::marker::PhantomData,
        })
    }

    /// Words of the region one instance of dimension `dim` takes: its scale, then its codes.
    pub const fn stride(dim: usize) -> usize {
        dim.saturating_add(C::SCALE_WORDS)
    }

    /// Words of `region` that `N` instances of dimension `dim` occupy (`usize::MAX` on
    /// overflow).
    pub const fn words_needed(dim: usize) -> usize {
        N.saturating_mul(Self::stride(dim))
    }

    /// Gives the region back.
    pub fn into_region(self) -> F {
        self.region
    }

    /// Checks that one more instance fits and returns the word where it starts.
    fn next_slot(&self) -> Result<usize, Error> {
        if self.labels.is_full() {
            Err(Error::CapacityExceeded { capacity: N })
        } else {
            Ok(self.labels.len() * Self::stride(self.dim))
        }
    }

    /// Programs the scale of the instance starting at word `base`.
    fn program_scale(&mut self, base: usize, scale: C::Scale) -> Result<(), Error> {
        let mut words = [C::default(); 8];
        let words = words
            .get_mut(..C::SCALE_WORDS)
            .ok_or(Error::Malformed("scale words"))?;
        C::scale_to_words(scale, words);
        self.region.program(base, words)
    }

    /// Records the label of the instance just programmed (room was checked).
    fn push_label(&mut self, label: CategoryId) -> Result<(), Error> {
        self.labels
            .push(label)
            .map_err(|_| Error::CapacityExceeded { capacity: N })
    }
}

impl<F: FlashRegion<C>, const N: usize, C: Code> Storage for FlashMemory<F, N, C> {
    fn dim(&self) -> usize {
        self.dim
    }
    fn quantization(&self) -> Quantization {
        C::QUANTIZATION
    }
    fn len(&self) -> usize {
        self.labels.len()
    }
    fn capacity(&self) -> Option<usize> {
        Some(N)
    }
    fn instance(&self, index: usize) -> Option<(CategoryId, Features<'_>)> {
        let label = *self.labels.get(index)?;
        let stride = Self::stride(self.dim);
        let start = index.checked_mul(stride)?;
        let record = self.region.words().get(start..start.checked_add(stride)?)?;
        let (scale, codes) = record.split_at_checked(C::SCALE_WORDS)?;
        Some((label, C::features(codes, C::scale_from_words(scale)?)))
    }
    fn push(&mut self, label: CategoryId, features: &[f32]) -> Result<(), Error> {
        if features.len() != self.dim {
            return Err(Error::DimensionMismatch {
                expected: self.dim,
                got: features.len(),
            });
        }
        let base = self.next_slot()?;
        // Encoded a chunk at a time (no whole record in RAM), with the scale of the whole
        // vector: the encoding of a piece is that piece of the whole encoding.
        let scale = C::fit(features);
        self.program_scale(base, scale)?;
        let mut chunk = [C::default(); CHUNK];
        for (i, block) in features.chunks(CHUNK).enumerate() {
            let codes = chunk
                .get_mut(..block.len())
                .ok_or(Error::Malformed("chunk"))?;
            C::encode_with(block, scale, codes);
            self.region
                .program(base + C::SCALE_WORDS + i * CHUNK, codes)?;
        }
        self.push_label(label)
    }
    fn push_le_bytes(&mut self, label: CategoryId, bytes: &[u8]) -> Result<(), Error> {
        let q = C::QUANTIZATION;
        if Some(bytes.len()) != q.record_len(self.dim) {
            return Err(Error::DimensionMismatch {
                expected: self.dim,
                got: bytes.len().saturating_sub(q.scale_bytes()) / q.code_bytes(),
            });
        }
        let base = self.next_slot()?;
        let (scale, body) = bytes.split_at(q.scale_bytes());
        let scale = C::scale_from_le(scale).ok_or(Error::Malformed("record scale"))?;
        self.program_scale(base, scale)?;
        let mut chunk = [C::default(); CHUNK];
        for (i, block) in body.chunks(q.code_bytes() * CHUNK).enumerate() {
            let mut n = 0;
            for (slot, word) in chunk.iter_mut().zip(block.chunks_exact(q.code_bytes())) {
                *slot = C::from_le(word).ok_or(Error::Malformed("record code"))?;
                n += 1;
            }
            let words = chunk.get(..n).ok_or(Error::Malformed("record"))?;
            self.region
                .program(base + C::SCALE_WORDS + i * CHUNK, words)?;
        }
        self.push_label(label)
    }
    fn remove(&mut self, index: usize) -> Result<(), Error> {
        let len = self.labels.len();
        if index >= len {
            return Err(Error::InvalidParameter("instance index out of range"));
        }
        // Moves the later records down one slot, a chunk at a time.
        let stride = Self::stride(self.dim);
        let (from, end) = ((index + 1) * stride, len * stride);
        let mut chunk = [C::default(); CHUNK];
        let mut at = from;
        while at < end {
            let n = CHUNK.min(end - at);
            let src = self
                .region
                .words()
                .get(at..at + n)
                .ok_or(Error::Malformed("flash region shrank"))?;
            let dst = chunk.get_mut(..n).ok_or(Error::Malformed("chunk"))?;
            dst.copy_from_slice(src);
            self.region.program(at - stride, dst)?;
            at += n;
        }
        self.labels.remove(index);
        Ok(())
    }
    fn truncate(&mut self, len: usize) {
        self.labels.truncate(len);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: CategoryId = CategoryId(0);
    const B: CategoryId = CategoryId(1);

    #[test]
    fn reads_in_place_what_was_programmed() {
        let mut words = [0.0f32; 6];
        let mut m: FlashMemory<&mut [f32], 3> = FlashMemory::new(&mut words[..], 2).unwrap();
        m.push(A, &[1.0, 2.0]).unwrap();
        m.push_le_bytes(B, &[0, 0, 64, 64, 0, 0, 128, 64]).unwrap();
        assert_eq!(m.instance(0), Some((A, Features::F32(&[1.0f32, 2.0]))));
        assert_eq!(m.instance(1), Some((B, Features::F32(&[3.0f32, 4.0]))));
        assert_eq!(m.instance(2), None);
        let region = m.into_region();
        // The features are in the region itself, not in a copy.
        assert_eq!(&region[..4], &[1.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn full_or_wrong_length_is_refused_and_changes_nothing() {
        let mut words = [0.0f32; 2];
        let mut m: FlashMemory<&mut [f32], 1> = FlashMemory::new(&mut words[..], 2).unwrap();
        assert_eq!(
            m.push(A, &[1.0]),
            Err(Error::DimensionMismatch {
                expected: 2,
                got: 1
            })
        );
        m.push(A, &[1.0, 2.0]).unwrap();
        assert_eq!(
            m.push(B, &[5.0, 6.0]),
            Err(Error::CapacityExceeded { capacity: 1 })
        );
        assert_eq!(
            m.push_le_bytes(B, &[0; 8]),
            Err(Error::CapacityExceeded { capacity: 1 })
        );
        assert_eq!(m.len(), 1);
        assert_eq!(m.instance(0), Some((A, Features::F32(&[1.0f32, 2.0]))));
    }

    #[test]
    fn a_quantised_flash_memory_keeps_scale_and_codes_in_the_region() {
        use crate::learning::quantize::Affine;
        // Longer than a chunk, so encoding and decoding cross chunk boundaries.
        const D: usize = CHUNK + 5;
        let mut values = [0.0f32; D];
        for (i, v) in values.iter_mut().enumerate() {
            *v = i as f32 / (D - 1) as f32;
        }
        let mut bytes = [0u8; 2 * (8 + D)];
        assert_eq!(
            FlashMemory::<&mut [u8], 2, u8>::words_needed(D),
            bytes.len()
        );
        let mut m: FlashMemory<&mut [u8], 2, u8> = FlashMemory::new(&mut bytes[..], D).unwrap();
        assert_eq!(m.quantization(), Quantization::U8);
        m.push(A, &values).unwrap();
        let Some((A, Features::U8(codes, scale))) = m.instance(0) else {
            panic!("stored as u8");
        };
        let mut whole = [0u8; D];
        let whole_scale = u8::encode(&values, &mut whole);
        assert_eq!((codes, scale), (&whole[..], whole_scale), "chunked = whole");
        // A saved record reloads into the second slot unchanged.
        let mut record = [0u8; 8 + D];
        record[..8].copy_from_slice(&scale.to_le_bytes());
        record[8..].copy_from_slice(codes);
        m.push_le_bytes(B, &record).unwrap();
        assert_eq!(m.instance(1).map(|(_, f)| f), m.instance(0).map(|(_, f)| f));
        assert_eq!(
            m.push_le_bytes(B, &record),
            Err(Error::CapacityExceeded { capacity: 2 })
        );
        assert!(matches!(
            m.push_le_bytes(B, &record[1..]),
            Err(Error::DimensionMismatch { .. })
        ));
        m.remove(0).unwrap();
        assert_eq!(m.instance(0).map(|(l, _)| l), Some(B));
        let region = m.into_region();
        // The region holds the saved record itself: scale, then codes.
        assert_eq!(
            &region[..8 + D],
            &record[..],
            "scale and codes live in the region"
        );
        assert_eq!(Affine::from_le_bytes(&region[..8]), Some(whole_scale));
    }

    #[test]
    fn a_region_too_small_for_the_capacity_is_refused() {
        let mut words = [0.0f32; 5];
        let got = FlashMemory::<&mut [f32], 3>::new(&mut words[..], 2);
        assert!(matches!(
            got,
            Err(Error::BufferTooSmall { needed: 6, got: 5 })
        ));
        assert_eq!(FlashMemory::<&mut [f32], 3>::words_needed(2), 6);
    }

    #[test]
    fn remove_and_forget_keep_the_order_of_the_others() {
        // Records longer than a chunk, so the move crosses chunk boundaries.
        const D: usize = CHUNK + 3;
        let mut words = [0.0f32; 4 * D];
        let mut m: FlashMemory<&mut [f32], 4> = FlashMemory::new(&mut words[..], D).unwrap();
        for (l, v) in [(A, 1.0), (B, 2.0), (A, 3.0), (B, 4.0)] {
            m.push(l, &[v; D]).unwrap();
        }
        m.remove(0).unwrap();
        assert_eq!(m.instance(0), Some((B, Features::F32(&[2.0f32; D]))));
        assert_eq!(m.instance(1), Some((A, Features::F32(&[3.0f32; D]))));
        assert!(m.remove(9).is_err());
        assert_eq!(m.forget_category(B), 2);
        assert_eq!(m.len(), 1);
        assert_eq!(m.instance(0), Some((A, Features::F32(&[3.0f32; D]))));
        m.truncate(0);
        assert!(m.is_empty());
    }
}
