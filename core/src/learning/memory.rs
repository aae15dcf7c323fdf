//! Instance memories: the stored views of every category for one representation
//! (paper §3.2, `../shared/spec/protocol.md` §3.1).
//!
//! The learning logic (k-NN, voting, the agent) is written once over the [`Storage`] trait.
//! [`FixedMemory`] is the heap-free implementation with const-generic capacity `N`,
//! dimension `D` and code `C` (full-precision `f32`, or `u16`/`u8` quantised,
//! [`crate::learning::quantize`]), for firmware; the std adapter adds a Vec-backed one for
//! hosts.

use crate::{
    Error,
    learning::{
        distance::LANES,
        labels::CategoryId,
        quantize::{Code, Features, Quantization, decode_record},
    },
};

/// A store of (category, feature vector) instances, all of dimension [`Storage::dim`], in
/// insertion order.
pub trait Storage {
    /// Dimension of every stored vector.
    fn dim(&self) -> usize;
    /// How the vectors are stored: full precision or quantised (the memory quantises what
    /// [`Storage::push`] gives it).
    fn quantization(&self) -> Quantization;
    /// Number of stored instances.
    fn len(&self) -> usize;
    /// True when nothing is stored.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Maximum number of instances, `None` when only the host's memory limits it.
    fn capacity(&self) -> Option<usize>;
    /// The instance at `index` (insertion order), as stored.
    fn instance(&self, index: usize) -> Option<(CategoryId, Features<'_>)>;
    /// Instances `index`, `index + stride`, `index + 2·stride` and `index + 3·stride` as
    /// stored, when all of them exist: each one's [`Storage::instance`], which is what this
    /// default returns. The k-NN scan reads a memory so, [`LANES`] quarters side by side;
    /// a memory can override it to cut the four out with fewer checks.
    fn lanes(&self, index: usize, stride: usize) -> Option<[(CategoryId, Features<'_>); LANES]> {
        let lane = |j: usize| self.instance(index.checked_add(stride.checked_mul(j)?)?);
        Some([lane(0)?, lane(1)?, lane(2)?, lane(3)?])
    }
    /// Appends an instance, quantised as the memory stores it. Fails, changing nothing, with
    /// [`Error::DimensionMismatch`] on a wrong length or [`Error::CapacityExceeded`] when
    /// full.
    fn push(&mut self, label: CategoryId, features: &[f32]) -> Result<(), Error>;
    /// Appends an instance from a saved state's record in this memory's quantisation
    /// ([`Quantization::record_len`] bytes: scale, then codes, little endian), exactly as it
    /// was stored. Fails like [`Storage::push`], and on a wrong byte length.
    fn push_le_bytes(&mut self, label: CategoryId, bytes: &[u8]) -> Result<(), Error>;
    /// Removes the instance at `index`, keeping the order of the others.
    fn remove(&mut self, index: usize) -> Result<(), Error>;
    /// Keeps only the first `len` instances (used to roll back a failed multi-view teach).
    fn truncate(&mut self, len: usize);
    /// Removes every instance of `label` and returns how many there were.
    fn forget_category(&mut self, label: CategoryId) -> usize {
        let mut removed = 0;
        let mut i = 0;
        while let Some((l, _)) = self.instance(i) {
            if l == label && self.remove(i).is_ok() {
                removed += 1;
            } else {
                i += 1;
            }
        }
        removed
    }
    /// Number of stored instances of `label`.
    fn count(&self, label: CategoryId) -> usize {
        self.count_before(label, self.len())
    }
    /// Number of instances of `label` among the first `end` stored (all of them if `end` is
    /// past the last).
    fn count_before(&self, label: CategoryId, end: usize) -> usize {
        (0..end.min(self.len()))
            .filter(|&i| matches!(self.instance(i), Some((l, _)) if l == label))
            .count()
    }
    /// Free slots left, `None` when unbounded.
    fn remaining(&self) -> Option<usize> {
        self.capacity().map(|c| c.saturating_sub(self.len()))
    }
}

/// What to do when a bounded memory is full and a new instance arrives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum EvictionPolicy {
    /// Refuse the new instance with [`Error::CapacityExceeded`]; nothing is lost.
    #[default]
    Never,
    /// Drop the oldest instance of the category that has the most instances, then store.
    OldestOfLargestCategory,
}

impl EvictionPolicy {
    /// Stores `features` under `label` in `storage`, evicting first if the policy says so.
    pub fn push<S: Storage + ?Sized>(
        self,
        storage: &mut S,
        label: CategoryId,
        features: &[f32],
    ) -> Result<(), Error> {
        if features.len() != storage.dim() {
            return Err(Error::DimensionMismatch {
                expected: storage.dim(),
                got: features.len(),
            });
        }
        if self == EvictionPolicy::OldestOfLargestCategory
            && storage.remaining() == Some(0)
            && let Some(victim) = oldest_of_largest(storage)
        {
            storage.remove(victim)?;
        }
        storage.push(label, features)
    }
}

/// Index of the oldest instance of the most populous category (lowest id on ties).
fn oldest_of_largest<S: Storage + ?Sized>(storage: &S) -> Option<usize> {
    let mut best: Option<(usize, CategoryId, usize)> = None; // (count, label, first index)
    for i in 0..storage.len() {
        let Some((label, _)) = storage.instance(i) else {
            continue;
        };
        let is_first = (0..i).all(|j| !matches!(storage.instance(j), Some((l, _)) if l == label));
        if !is_first {
            continue;
        }
        let count = storage.count(label);
        if best.is_none_or(|(c, l, _)| count > c || (count == c && label < l)) {
            best = Some((count, label, i));
        }
    }
    best.map(|(_, _, index)| index)
}

/// A heap-free memory of at most `N` instances of dimension `D`, each bin stored as a `C`
/// (`f32`, or quantised as `u16`/`u8` with an 8-byte scale per instance):
/// `N · (size_of::<C>()·D + 2)` bytes, plus `10·N` when quantised (scale and alignment),
/// plus two lengths, all inline.
#[derive(Debug, Clone)]
pub struct FixedMemory<const N: usize, const D: usize, C: Code = f32> {
    /// Category and scale of every instance (the scale is `()` at full precision).
    entries: heapless::Vec<(CategoryId, C::Scale), N>,
    codes: heapless::Vec<[C; D], N>,
}

impl<const N: usize, const D: usize, C: Code> FixedMemory<N, D, C> {
    /// An empty memory.
    pub const fn new() -> Self {
        FixedMemory {
            entries: heapless::Vec::new(),
            codes: heapless::Vec::new(),
        }
    }

    /// Stores one encoded row; both vectors have equal lengths before and after.
    fn push_row(&mut self, label: CategoryId, row: [C; D], scale: C::Scale) -> Result<(), Error> {
        let full = Error::CapacityExceeded { capacity: N };
        if self.entries.is_full() {
            return Err(full);
        }
        self.codes.push(row).map_err(|_| full)?;
        self.entries.push((label, scale)).map_err(|_| full)
    }
}

impl<const N: usize, const D: usize, C: Code> Default for FixedMemory<N, D, C> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize, const D: usize, C: Code> Storage for FixedMemory<N, D, C> {
    fn dim(&self) -> usize {
        D
    }
    fn quantization(&self) -> Quantization {
        C::QUANTIZATION
    }
    fn len(&self) -> usize {
        self.entries.len()
    }
    fn capacity(&self) -> Option<usize> {
        Some(N)
    }
    fn instance(&self, index: usize) -> Option<(CategoryId, Features<'_>)> {
        let (label, scale) = *self.entries.get(index)?;
        Some((label, C::features(self.codes.get(index)?, scale)))
    }
    fn push(&mut self, label: CategoryId, features: &[f32]) -> Result<(), Error> {
        if features.len() != D {
            return Err(Error::DimensionMismatch {
                expected: D,
                got: features.len(),
            });
        }
        let mut row = [C::default(); D];
        let scale = C::encode(features, &mut row);
        self.push_row(label, row, scale)
    }
    fn push_le_bytes(&mut self, label: CategoryId, bytes: &[u8]) -> Result<(), Error> {
        let mut row = [C::default(); D];
        let scale = decode_record(bytes, &mut row)?;
        self.push_row(label, row, scale)
    }
    fn remove(&mut self, index: usize) -> Result<(), Error> {
        if index >= self.entries.len() {
            return Err(Error::InvalidParameter("instance index out of range"));
        }
        self.entries.remove(index);
        self.codes.remove(index);
        Ok(())
    }
    fn truncate(&mut self, len: usize) {
        self.entries.truncate(len);
        self.codes.truncate(len);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: CategoryId = CategoryId(0);
    const B: CategoryId = CategoryId(1);

    #[test]
    fn full_memory_refuses_and_changes_nothing() {
        let mut m: FixedMemory<2, 2> = FixedMemory::new();
        m.push(A, &[1.0, 0.0]).unwrap();
        m.push(B, &[0.0, 1.0]).unwrap();
        assert_eq!(
            m.push(A, &[0.5, 0.5]),
            Err(Error::CapacityExceeded { capacity: 2 })
        );
        assert_eq!(m.len(), 2);
        assert_eq!(m.instance(0), Some((A, Features::F32(&[1.0f32, 0.0]))));
        assert_eq!(m.instance(1), Some((B, Features::F32(&[0.0f32, 1.0]))));
        let never = EvictionPolicy::Never;
        assert_eq!(
            never.push(&mut m, A, &[0.5, 0.5]),
            Err(Error::CapacityExceeded { capacity: 2 })
        );
        assert_eq!(m.len(), 2);
    }

    #[test]
    fn wrong_dimension_is_refused() {
        let mut m: FixedMemory<2, 3> = FixedMemory::new();
        assert_eq!(
            m.push(A, &[1.0]),
            Err(Error::DimensionMismatch {
                expected: 3,
                got: 1
            })
        );
        assert!(m.is_empty());
    }

    #[test]
    fn forget_instance_and_category() {
        let mut m: FixedMemory<4, 1> = FixedMemory::new();
        for (l, v) in [(A, 1.0), (B, 2.0), (A, 3.0), (B, 4.0)] {
            m.push(l, &[v]).unwrap();
        }
        m.remove(0).unwrap();
        assert_eq!(m.instance(0), Some((B, Features::F32(&[2.0f32]))));
        assert!(m.remove(9).is_err());
        assert_eq!(m.forget_category(B), 2);
        assert_eq!(m.len(), 1);
        assert_eq!(m.instance(0), Some((A, Features::F32(&[3.0f32]))));
        assert_eq!(m.count(A), 1);
    }

    #[test]
    fn quantised_memory_stores_codes_and_reloads_them_exactly() {
        let mut m: FixedMemory<2, 3, u8> = FixedMemory::new();
        assert_eq!(m.quantization(), Quantization::U8);
        m.push(A, &[0.0, 0.6, 1.0]).unwrap();
        let Some((A, Features::U8(codes, scale))) = m.instance(0) else {
            panic!("stored as u8: {:?}", m.instance(0));
        };
        assert_eq!(codes, &[0, 153, 255]);
        assert_eq!((scale.min, scale.step), (0.0, 1.0 / 255.0));
        // A saved record (scale, then codes) reloads to the same codes.
        let mut record = [0u8; 11];
        record[..8].copy_from_slice(&scale.to_le_bytes());
        record[8..].copy_from_slice(codes);
        m.push_le_bytes(B, &record).unwrap();
        assert_eq!(m.instance(1).map(|(_, f)| f), m.instance(0).map(|(_, f)| f));
        assert!(matches!(
            m.push_le_bytes(B, &record[..10]),
            Err(Error::DimensionMismatch { .. })
        ));
        assert_eq!(
            m.push(B, &[0.0; 3]),
            Err(Error::CapacityExceeded { capacity: 2 })
        );
        m.remove(0).unwrap();
        assert_eq!(m.len(), 1);
        assert_eq!(m.instance(0).map(|(l, _)| l), Some(B));
    }

    #[test]
    fn eviction_policy_drops_oldest_of_largest_category() {
        let mut m: FixedMemory<3, 1> = FixedMemory::new();
        for (l, v) in [(B, 1.0), (A, 2.0), (A, 3.0)] {
            m.push(l, &[v]).unwrap();
        }
        EvictionPolicy::OldestOfLargestCategory
            .push(&mut m, B, &[4.0])
            .unwrap();
        // A had two instances: its oldest (2.0) went.
        let values: heapless::Vec<f32, 3> = (0..3)
            .filter_map(|i| m.instance(i))
            .filter_map(|(_, f)| f.bins().next())
            .collect();
        assert_eq!(values.as_slice(), &[1.0, 3.0, 4.0]);
    }
}
