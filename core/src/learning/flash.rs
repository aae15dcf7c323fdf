//! Instance memories kept where firmware keeps them: in flash, read in place
//! (`../shared/spec/protocol.md` §3.1 for what a memory stores).
//!
//! A microcontroller's RAM is too small for the instances of three members (ESF, GOOD and
//! VFH: 1 191 floats, 4 764 bytes, per view), its flash is not. [`FlashMemory`] is a
//! [`Storage`] whose feature vectors live in a [`FlashRegion`] the firmware provides: the
//! k-NN reads them in place, teaching appends by programming the region, and RAM holds only
//! one category id per instance. The region is a small trait so that a firmware can back it
//! by its flash controller; `&mut [f32]` implements it for memory-mapped writable storage
//! (RAM, or the SSRAM an emulator maps where a part has flash).

use crate::{
    Error,
    learning::{labels::CategoryId, memory::Storage},
};

/// Words programmed per step when moving or decoding records, so no record is ever copied
/// whole into RAM.
const CHUNK: usize = 16;

/// A flash-like region of `f32` words: read in place like memory, changed only by
/// programming words.
pub trait FlashRegion {
    /// The region's words, read in place.
    fn words(&self) -> &[f32];
    /// Programs `words` at word offset `at`. Fails, changing nothing, when they do not fit
    /// or the region cannot be written. A driver for NOR flash, which programs only erased
    /// words, implements rewriting (used by [`Storage::remove`]) with its sector buffer.
    fn program(&mut self, at: usize, words: &[f32]) -> Result<(), Error>;
}

impl FlashRegion for &mut [f32] {
    fn words(&self) -> &[f32] {
        self
    }
    fn program(&mut self, at: usize, words: &[f32]) -> Result<(), Error> {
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
/// `F` (`N · dim` words of it) and whose category ids, `2 · N` bytes, live in RAM.
#[derive(Debug)]
pub struct FlashMemory<F, const N: usize> {
    region: F,
    dim: usize,
    labels: heapless::Vec<CategoryId, N>,
}

impl<F: FlashRegion, const N: usize> FlashMemory<F, N> {
    /// An empty memory over `region` (whatever it held is ignored). Fails when `dim` is zero
    /// or the region has fewer than `N · dim` words.
    pub fn new(region: F, dim: usize) -> Result<Self, Error> {
        if dim == 0 {
            return Err(Error::InvalidParameter("dimension must be positive"));
        }
        let needed = N.checked_mul(dim).ok_or(Error::BufferTooSmall {
            needed: usize::MAX,
            got: region.words().len(),
        })?;
        let got = region.words().len();
        if got < needed {
            return Err(Error::BufferTooSmall { needed, got });
        }
        Ok(FlashMemory {
            region,
            dim,
            labels: heapless::Vec::new(),
        })
    }

    /// Words of `region` that `N` instances of dimension `dim` occupy.
    pub const fn words_needed(dim: usize) -> usize {
        N.saturating_mul(dim)
    }

    /// Gives the region back.
    pub fn into_region(self) -> F {
        self.region
    }

    /// Checks that one more instance fits.
    fn check_room(&self) -> Result<(), Error> {
        if self.labels.is_full() {
            Err(Error::CapacityExceeded { capacity: N })
        } else {
            Ok(())
        }
    }
}

impl<F: FlashRegion, const N: usize> Storage for FlashMemory<F, N> {
    fn dim(&self) -> usize {
        self.dim
    }
    fn len(&self) -> usize {
        self.labels.len()
    }
    fn capacity(&self) -> Option<usize> {
        Some(N)
    }
    fn instance(&self, index: usize) -> Option<(CategoryId, &[f32])> {
        let label = *self.labels.get(index)?;
        let start = index.checked_mul(self.dim)?;
        let features = self
            .region
            .words()
            .get(start..start.checked_add(self.dim)?)?;
        Some((label, features))
    }
    fn push(&mut self, label: CategoryId, features: &[f32]) -> Result<(), Error> {
        if features.len() != self.dim {
            return Err(Error::DimensionMismatch {
                expected: self.dim,
                got: features.len(),
            });
        }
        self.check_room()?;
        self.region
            .program(self.labels.len() * self.dim, features)?;
        self.labels
            .push(label)
            .map_err(|_| Error::CapacityExceeded { capacity: N })
    }
    fn push_le_bytes(&mut self, label: CategoryId, bytes: &[u8]) -> Result<(), Error> {
        if bytes.len() != 4 * self.dim {
            return Err(Error::DimensionMismatch {
                expected: self.dim,
                got: bytes.len() / 4,
            });
        }
        self.check_room()?;
        let base = self.labels.len() * self.dim;
        let mut chunk = [0.0f32; CHUNK];
        for (i, block) in bytes.chunks(4 * CHUNK).enumerate() {
            let mut n = 0;
            for (slot, word) in chunk.iter_mut().zip(block.chunks_exact(4)) {
                let word: [u8; 4] = word
                    .try_into()
                    .map_err(|_| Error::Malformed("f32 record"))?;
                *slot = f32::from_le_bytes(word);
                n += 1;
            }
            let words = chunk.get(..n).ok_or(Error::Malformed("f32 record"))?;
            self.region.program(base + i * CHUNK, words)?;
        }
        self.labels
            .push(label)
            .map_err(|_| Error::CapacityExceeded { capacity: N })
    }
    fn remove(&mut self, index: usize) -> Result<(), Error> {
        let len = self.labels.len();
        if index >= len {
            return Err(Error::InvalidParameter("instance index out of range"));
        }
        // Moves the later records down one slot, a chunk at a time.
        let (from, end) = ((index + 1) * self.dim, len * self.dim);
        let mut chunk = [0.0f32; CHUNK];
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
            self.region.program(at - self.dim, dst)?;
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
        assert_eq!(m.instance(0), Some((A, &[1.0f32, 2.0][..])));
        assert_eq!(m.instance(1), Some((B, &[3.0f32, 4.0][..])));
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
        assert_eq!(m.instance(0), Some((A, &[1.0f32, 2.0][..])));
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
        assert_eq!(m.instance(0), Some((B, &[2.0f32; D][..])));
        assert_eq!(m.instance(1), Some((A, &[3.0f32; D][..])));
        assert!(m.remove(9).is_err());
        assert_eq!(m.forget_category(B), 2);
        assert_eq!(m.len(), 1);
        assert_eq!(m.instance(0), Some((A, &[3.0f32; D][..])));
        m.truncate(0);
        assert!(m.is_empty());
    }
}
